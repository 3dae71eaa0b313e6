"""`dames check` finds what the first step of a run would (issue 20), and the checks and
advice of the freedom numbers, loose elements, loops and mechanisms that came with it."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_core.errors import AnalysisFailure, ModelError
from dames_core.structure import Structure
from dames_core.validate import validate

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
FOURBAR_CODE = ("ntc=1\nnsc=0\nif(nst=2)\ngoto 10\nendif\n{tc}\nptc(1,1)=-1\npttc(1)=2*pi\n"
                "goto 20\n10:\ndpttc(1)=0\n20:\nreturn\n")


def fourbar(**changes):
    m = api.load(EXAMPLES / "fourbar.dames")
    for name, value in changes.items():
        setattr(m.code, name, value)
    return m


def check(m, tmp_path, capsys):
    p = tmp_path / "m.dames"
    api.save(m, p)
    code = dames(["check", str(p)])
    return code, capsys.readouterr().out


# -- 1. the first step's code problems are errors of the model (exit 1) --------------------
@pytest.mark.parametrize("row", ["99999999999999999999", "2"])
def test_a_row_beyond_ntc_is_a_model_error(row, tmp_path, capsys):
    m = fourbar(uscons=FOURBAR_CODE.format(tc=f"tc({row})=2*pi*tm+0.5-ti(1)"))
    code, out = check(m, tmp_path, capsys)
    assert code == 1
    assert f":#uscons:6:1: error: tc({int(float(row)) if len(row) < 5 else '1' + '0' * 20}) " \
           f"is assigned but ntc = 1" in out
    with pytest.raises(ModelError, match="is assigned but ntc = 1"):
        api.run(m)                       # the run refuses it before its first step


def test_a_row_never_assigned_at_t0_is_named_with_the_line_of_ntc(tmp_path, capsys):
    m = fourbar(uscons=FOURBAR_CODE.format(tc="if(tm>5)\ntc(1)=2*pi*tm+0.5-ti(1)\nendif"))
    code, out = check(m, tmp_path, capsys)
    assert code == 1
    assert ":#uscons:1:1: error: ntc = 1 but tc(1) is never assigned on the path taken at " \
           "t = 0" in out
    assert "derivative" not in out          # not two misleading derivative warnings


def test_sc_rows_too():
    m = fourbar(uscons="ntc=1\nnsc=2\ntc(1)=2*pi*tm+0.5-ti(1)\nsc(1)=0\nreturn\n")
    m.char.nco = 5
    m.estimates += [0.0, 0.0]
    msgs = [p.message for p in validate(m) if p.severity == "error"]
    assert "nsc = 2 but sc(2) is never assigned on the path taken at t = 0" in msgs


def test_usload_and_drive_run_once_at_the_initial_state():
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")      # forward: #usload and #drive
    m.code.drive = "fpc(1)=1/(ti(1)+1.4)\nreturn\n"            # ti(1) = -1.4 at the start
    problems = [p for p in validate(m) if p.severity == "error"]
    assert [(p.section, p.line) for p in problems] == [("drive", 1)]
    assert "division by zero" in problems[0].message or "zero" in problems[0].message
    m = api.load(EXAMPLES / "fourbar.dames")                   # kinematic: no #usload run
    m.code.usload = "usl(1)=1/(ti(1)-0.5)\nreturn\n"
    assert not [p for p in validate(m) if p.severity == "error"]


def test_the_shipped_examples_still_check_clean(capsys):
    for path in sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat")):
        assert dames(["check", str(path)]) == 0, path
    capsys.readouterr()


# -- 2. a number above the restrained one ----------------------------------------------------
def test_a_number_above_the_restrained_one_names_both():
    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    m.elements[0].N = (4, 5, 5, 1, 2, 6)     # 6 meant as the y' of the bob, ntf = 3
    msgs = [p.message for p in validate(m) if p.severity == "warning"]
    assert ("freedom 6 is the largest number used, so it is the restrained number; 5 (used "
            "by element 1) is then an active freedom: ntf = 3 with 1 primary freedom leaves "
            "5 as the restrained number, not 6") in msgs[0]
    m = api.load(EXAMPLES / "fourbar.dames")
    m.elements[1].N = (4, 1, 2, 11, 5, 6)    # 11 meant as active: 10 restrained 4 times
    w = [p.message for p in validate(m) if p.severity == "warning"][0]
    assert w.startswith("freedom 11 is the largest number used, so it is the restrained "
                        "number; 10 (used by elements 1, 3) is then an active freedom: it is "
                        "used at joints 1 and 4")


# -- 3. an element in no loop and no path ----------------------------------------------------
def test_an_element_outside_loops_and_paths_is_checked_against_its_joints():
    m = api.load(EXAMPLES / "fourbar.dames")
    brace = copy.copy(m.elements[4])         # joint 2 -> coupler point 5, virtual
    brace.ne = 6
    m.elements.append(brace)
    m.char.nel = 6
    assert not validate(m)                   # at 30 degrees it ends at joint 5
    brace.alc = 45.0
    (p,) = validate(m)
    assert (p.severity, p.record, p.number) == ("warning", "element", 6)
    d = 2 * 0.2 * np.sin(np.radians(15) / 2)   # the chord of 15 degrees on 0.2
    assert p.message.startswith(f"element 6 ends at (0.08484, 0.2479), {d:.3g} from joint 5 "
                                "at (0.1367, 0.2419), where its path puts it")
    assert "check its cl, alc" in p.message


# -- 4. a dependent loop or a singular start -------------------------------------------------
def test_all_zero_estimates_are_a_singular_start_not_a_dependent_loop(tmp_path, capsys):
    m = api.load(EXAMPLES / "fourbar.dames")
    m.estimates = [0.0, 0.0, 0.0]
    code, out = check(m, tmp_path, capsys)
    assert code == 1
    assert "the initial estimates put loop 1 in a singular position" in out
    assert "not independent" not in out


def test_a_repeated_loop_is_dependent_at_any_configuration():
    m = api.load(EXAMPLES / "ex5-3r-robot.dames")
    m.loops[1].elements = [-e for e in reversed(m.loops[0].elements)]
    msgs = [p.message for p in validate(m) if p.severity == "error"]
    assert msgs == ["loop 2 is not independent together with loop 1: its two closure "
                    "equations add 0 instead of 2 to the rank of the loop Jacobian at any "
                    "configuration (tested at random coordinates): it repeats another loop, "
                    "or too few of its elements have a varying length or angle"]


# -- 5. the mechanism names the freedom to restrain ------------------------------------------
def _solve_at_start(m):
    from dames_core.assembly import prepare
    asm = prepare(m)[1]
    st = asm.structure()
    q = asm.start_position()
    return st.solve(q, np.zeros(st.n_active), np.zeros(st.n_reactions), t=0.0)


@pytest.mark.parametrize("name, change, freedom, label", [
    ("fourbar.dames", {0: (10, 11, 11, 3, 1, 2), 2: (9, 11, 11, 8, 5, 6)}, 10,
     "rotation of element 1 at joint 1"),
    ("slider-crank.dames", {0: (7, 8, 8, 3, 1, 2), 1: (4, 1, 2, 5, 6, 8)}, 7,
     "rotation of element 1 at joint 1")])
def test_a_free_motor_rotation_is_the_one_freedom_named(name, change, freedom, label):
    m = api.load(EXAMPLES / name)
    for i, N in change.items():
        m.elements[i].N = N                  # the crank's rotation left active
    with pytest.raises(AnalysisFailure) as info:
        _solve_at_start(m)
    assert info.value.details["restrain"] == [[freedom]]
    assert f"To hold it, restrain {freedom} ({label})" in str(info.value)
    assert "1 mode of motion is not restrained" in str(info.value)


def test_labels_are_unique_and_name_the_element_of_a_pin():
    from dames_core.freedoms import freedom_roles
    r = freedom_roles(api.load(EXAMPLES / "fourbar.dames"))
    labels = [r.label(n) for n in r.active]
    assert len(set(labels)) == len(labels)
    assert r.label(3) == "rotation of element 1 at joint 2"     # the pin at joint 2:
    assert r.label(4) == "rotation of element 2 at joint 2"     # one rotation an element
    assert r.label(1) == "x' at joint 2"                        # shared by both
    m = api.load(EXAMPLES / "portal-frame.dat")
    for e in m.elements:
        e.ami = 0.0
    st = Structure(m)
    with pytest.raises(AnalysisFailure) as info:
        st.solve(np.array(m.initial_coordinates(), float), np.zeros(st.n_active),
                 np.zeros(st.n_reactions), t=0.0)
    assert info.value.details["restrain"] == [[1], [8], [2], [5]]
    assert "2 (rotation at joint 2)" in str(info.value)       # a weld: shared by all
