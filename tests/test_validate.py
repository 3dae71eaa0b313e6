"""validate(): the thesis decks are clean; each kind of problem, planted in a copy of a
thesis deck, is reported exactly once, where it is."""
from __future__ import annotations

import json
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from dames_core.api import load
from dames_core.model import Loop, VariableMass
from dames_core.validate import validate

from conftest import EXAMPLES, THESIS_DECKS, thesis_deck
from models import problem_rows, slip_cases

DECKS = sorted(p.stem for p in THESIS_DECKS.glob("*.dat"))


@lru_cache(maxsize=None)
def _loaded(name):
    return load(thesis_deck(name))


def deck(name):
    """A fresh copy of a thesis deck, free to break."""
    return _loaded(name).copy()


def where(problems, severity="error"):
    return [(p.record, p.number, p.field) for p in problems if p.severity == severity]


def errors(model):
    return where(validate(model))


def only_error(model, record, number, field):
    """Exactly one error, at that place; returns its message."""
    problems = validate(model)
    assert where(problems) == [(record, number, field)], [str(p) for p in problems]
    return next(p.message for p in problems if p.severity == "error")


# -- the thesis decks ------------------------------------------------------------------------
def test_all_eleven_thesis_decks_are_found():
    assert len(DECKS) == 11


@pytest.mark.parametrize("name", DECKS)
def test_thesis_deck_validates_without_errors(name):
    problems = validate(deck(name))
    assert where(problems) == [], [str(p) for p in problems]


def test_example7_npf_zero_is_only_a_warning():
    problems = validate(deck("ex7"))
    assert where(problems, "warning") == [("primary", 3, "npf")]
    assert "npf = 0" in problems[0].message


def test_example8_warnings_name_the_known_thesis_slips():
    warnings = where(validate(deck("ex8a")), "warning")
    # contact elements start at length 0 (kd = 3 never builds the structure) ...
    assert [w for w in warnings if w[2] == "ivl"] == [("element", n, "ivl") for n in (2, 8, 14, 20)]
    # ... and joint 27's axes: element 27 at 265.12 deg + phi5, element 28 at 265.00 deg + phi5
    assert [w for w in warnings if w[2] != "ivl"] == [("element", 28, "N2"), ("element", 28, "N3")]


def test_ntf_is_never_checked():
    m = deck("ex1a")
    for ntf in (0, 5, 99):
        m.char.ntf = ntf
        assert errors(m) == []


# -- the characteristic record ---------------------------------------------------------------
@pytest.mark.parametrize("field, value", [("nel", 10), ("nj", 9), ("nvm", 1), ("nl", 3)])
def test_counts_must_match_the_records(field, value):
    m = deck("ex5")
    setattr(m.char, field, value)
    msg = only_error(m, "characteristic", None, field)
    assert f"{field} = {value} but there are" in msg


def test_negative_nco_is_reported_once():
    m = deck("ex5")
    m.char.nco = -1
    assert only_error(m, "characteristic", None, "nco") == "nco = -1 cannot be negative"


def test_half_virtual_element_is_a_warning():
    m = deck("ex1a")
    m.elements[0].ami = 0.0                   # a bar: area but no bending stiffness
    problems = validate(m)
    assert where(problems) == [] and where(problems, "warning") == [("element", 1, "ami")]


def test_estimates_count():
    m = deck("ex5")
    m.estimates.pop()
    msg = only_error(m, "estimates", None, None)
    assert "5 initial estimates but nco - npc = 6 - 0 = 6" in msg


def test_kd_must_name_an_analysis():
    m = deck("ex1a")
    m.char.kd = 5
    only_error(m, "characteristic", None, "kd")


@pytest.mark.parametrize("dt, tt, field", [(0.0, 2.5, "dt"), (-0.1, 2.5, "dt"),
                                           (0.01, 0.005, "tt")])
def test_time_steps_for_a_time_history(dt, tt, field):
    m = deck("ex1a")
    m.char.dt, m.char.tt = dt, tt
    only_error(m, "characteristic", None, field)


def test_equilibrium_needs_no_time_steps():
    m = deck("ex6")
    assert (m.char.dt, m.char.tt) == (0.0, 0.0)
    assert errors(m) == []


def test_modulus_of_elasticity_for_elastic_dynamic_analysis():
    m = deck("ex1a")
    m.char.el = 0.0
    only_error(m, "characteristic", None, "el")
    m = deck("ex7")       # kd = 3 never builds the structure
    m.char.el = 0.0
    assert errors(m) == []


# -- numbering -----------------------------------------------------------------------------
def test_duplicate_element_number_is_reported_once():
    m = deck("ex5")
    m.elements[8].ne = 8            # a second element 8; the loop still names element 9
    assert errors(m) == [("element", 8, "ne"), ("loop", 1, "lpe(5)")]


def test_element_number_out_of_range():
    m = deck("ex5")
    m.elements[8].ne = 10                     # element 9 renumbered; loop 1 still names 9
    problems = validate(m)
    assert where(problems) == [("element", 10, "ne"), ("loop", 1, "lpe(5)")]
    assert problems[0].message == "element number 10 is outside 1..nel (= 9)"


def test_duplicate_joint_and_loop_numbers():
    m = deck("ex5")
    m.joints[7].jn = 7                        # joint 8 is gone: elements 8, 9 lose an end
    m.loops[1].ln = 1
    assert errors(m) == [("joint", 7, "jn"), ("loop", 1, "ln"),
                         ("element", 8, "nti"), ("element", 9, "nii")]


# -- element records -------------------------------------------------------------------------
def test_element_names_a_missing_joint():
    m = deck("ex1a")
    m.elements[0].nti = 3
    msg = only_error(m, "element", 1, "nti")
    assert "joint 3" in msg and "no joint 3" in msg


def test_element_from_a_joint_to_itself():
    m = deck("ex2")
    m.elements[1].nti = 2
    assert only_error(m, "element", 2, "nti") == "element 2 starts and ends at joint 2"


@pytest.mark.parametrize("field", ["ivl", "ialv", "igiv", "igtv"])
def test_coordinate_numbers_within_nco(field):
    m = deck("ex5")
    setattr(m.elements[2], field, -7)
    msg = only_error(m, "element", 3, field)
    assert "phi7" in msg and "nco = 6" in msg


@pytest.mark.parametrize("field", ["ar", "ami"])
def test_negative_section_properties(field):
    m = deck("ex1a")
    setattr(m.elements[0], field, -1.0)
    only_error(m, "element", 1, field)


def test_elastic_element_length_must_be_positive():
    m = deck("ex1a")
    m.elements[0].cl = -1.0
    msg = only_error(m, "element", 1, "cl")
    assert "length -1" in msg


def test_element_length_by_coordinate_at_the_initial_estimates():
    m = deck("ex3")               # element 3 is phi6 long: primary, ti = 16.1538
    m.primaries[0].ti = -2.0
    msg = only_error(m, "element", 3, "ivl")
    assert "length -2" in msg


def test_virtual_elements_may_have_any_length():
    m = deck("ex3")               # virtual element 1 is phi1 = -108 long
    assert m.elements[0].is_virtual and m.estimates[0] == -108.0
    assert errors(m) == []


# -- loops and joint paths ---------------------------------------------------------------------
def test_loop_that_does_not_close():
    m = deck("ex5")
    m.loops[1].elements = [3, 4, 5, 7]      # element 7 traversed the wrong way
    problems = validate(m)
    assert where(problems) == [("loop", 2, "lpe(4)"), ("loop", 2, "lpe(4)")]
    assert problems[0].message == ("loop 2 does not close: element 5 ends at joint 6 but "
                                   "element 7 starts at joint 3")
    assert problems[1].message == ("loop 2 does not close: its last element 7 ends at joint 6 "
                                   "but its first element 3 starts at joint 3")


def test_loop_names_a_missing_element():
    m = deck("ex5")
    m.loops[0].elements[2] = 12
    assert errors(m) == [("loop", 1, "lpe(3)")]


def test_loop_closure_follows_the_signs():
    m = deck("ex5")
    m.loops[0].elements = [-e for e in reversed(m.loops[0].elements)]   # traced backwards
    assert errors(m) == []


def test_joint_path_must_end_at_its_joint():
    m = deck("ex5")
    m.joints[5].path = [1, 2, 3, 4]           # joint 6 stops at joint 5
    msg = only_error(m, "joint", 6, "mpe(4)")
    assert msg == "the path of joint 6 ends at joint 5, not at joint 6"


def test_joint_path_must_start_at_the_base():
    m = deck("ex5")
    m.joints[7].path = [-9]                   # element 9 backwards runs 7 -> 8
    msg = only_error(m, "joint", 8, "mpe(1)")
    assert "start at the base joint 1" in msg and "starts at joint 7" in msg


def test_joint_path_must_chain():
    m = deck("ex7")
    m.joints[6].path = [1, 2, 3, 6]           # element 3 ends at 4, element 6 starts at 6
    msg = only_error(m, "joint", 7, "mpe(4)")
    assert msg == ("the path of joint 7 is broken: element 3 ends at joint 4 but element 6 "
                   "starts at joint 6")


def test_exactly_one_base_joint():
    m = deck("ex5")
    m.joints[7].path = []
    only_error(m, "joint", 8, "npe")
    m = deck("ex1a")
    m.joints[0].path = [1]
    assert errors(m) == [("joint", None, "npe"), ("joint", 1, "mpe(1)")]


def test_negative_lumped_mass():
    m = deck("ex6")
    m.joints[1].xma = -5.0
    only_error(m, "joint", 2, "xma")


# -- variable masses ------------------------------------------------------------------------
def with_variable_mass(**kw):
    m = deck("ex2")                   # rods 1 (joint 1 -> 2) and 2 (joint 2 -> 3)
    m.variable_masses.append(VariableMass(**{"mnv": 2, "im1": 1, "im2": 2, "den": 0.5, **kw}))
    m.char.nvm = 1
    return m


def test_variable_mass_between_its_elements_is_clean():
    assert errors(with_variable_mass()) == []


@pytest.mark.parametrize("kw, field", [({"mnv": 7}, "mnv"), ({"im2": 5}, "im2"),
                                       ({"mnv": 3}, "im1"), ({"den": -1.0}, "den")])
def test_variable_mass_problems(kw, field):
    msg = only_error(with_variable_mass(**kw), "variable mass", 1, field)
    if field == "im1":
        assert msg == ("element 1 (joints 1 -> 2) does not meet joint 3 where variable "
                       "mass 1 is lumped")


# -- primary coordinates ---------------------------------------------------------------------
def test_primary_coordinate_out_of_range():
    m = deck("ex1a")
    m.primaries[0].k = 2
    only_error(m, "primary", 2, "k")


def test_primary_coordinate_named_twice():
    m = deck("ex2")
    m.primaries[1].k = 1
    only_error(m, "primary", 1, "k")


def test_primary_freedom_must_be_used_by_its_elements():
    m = deck("ex1a")
    m.primaries[0].npf = 6
    msg = only_error(m, "primary", 1, "nedec(1)")
    assert msg == ("element 1 does not use the primary freedom 6 of phi1 "
                   "(its freedoms are 4 5 5 1 2 3)")


def test_primary_freedom_cannot_be_the_restrained_number():
    m = deck("ex6")
    m.primaries[0].npf = 13          # the prose of chapter V says 13
    msg = only_error(m, "primary", 3, "npf")
    assert "restrained" in msg


@pytest.mark.parametrize("ne", [1, 99])
def test_primary_names_a_virtual_or_missing_element(ne):
    m = deck("ex3")
    m.primaries[0].elements = [ne]
    only_error(m, "primary", 6, "nedec(1)")


def test_primary_coordinates_not_numbered_last_is_a_warning():
    # Example 6 with phi1 and phi3 exchanged: the slider phi3 becomes phi1
    m = deck("ex6")
    swap = {1: 3, 3: 1}
    for e in m.elements:
        for f in ("ivl", "ialv", "igiv", "igtv"):
            n = getattr(e, f)
            setattr(e, f, (1 if n > 0 else -1) * swap.get(abs(n), abs(n)) if n else 0)
    m.primaries[0].k = 1
    m.estimates = [m.estimates[1], m.estimates[0]]
    m.code.uscons = m.code.uscons.replace("ti(3)", "ti(1)")
    m.code.drive = m.code.drive.replace("ti(3)", "ti(1)")
    problems = validate(m)
    assert where(problems) == []
    assert where(problems, "warning") == [("primary", None, "k")]


# -- freedom numbers -------------------------------------------------------------------------
def test_freedom_at_two_joints():
    m = deck("ex2")
    m.elements[1].N = (7, 2, 3, 4, 2, 6)      # translation 2 also at joint 3
    msg = only_error(m, "element", 2, "N5")
    assert "freedom 2 (active) is used at joints 2 and 3" in msg


def test_freedom_both_rotation_and_translation():
    m = deck("ex2")
    m.elements[1].N = (7, 1, 3, 4, 5, 6)      # 1 is the rotation of rod 1 at joint 2
    msg = only_error(m, "element", 2, "N2")
    assert "both as a rotation and as a translation" in msg


def test_shared_translation_with_crossed_axes():
    m = deck("ex2")
    m.elements[1].gic = 45.0                  # rod 2's initial axes turn away from rod 1's
    assert errors(m) == [("element", 2, "N2"), ("element", 2, "N3")]


def test_negative_and_zero_freedom_numbers():
    m = deck("ex2")
    m.elements[0].N = (8, 9, -9, 1, 2, 3)
    only_error(m, "element", 1, "N3")
    m = deck("ex2")
    m.elements[0].N = (8, 0, 9, 1, 2, 3)     # an elastic element needs all six numbers
    only_error(m, "element", 1, "N2")


def test_unused_freedom_number_is_a_warning():
    m = deck("ex2")
    m.elements[1].N = (7, 2, 3, 4, 5, 9)      # nobody uses 6 any more
    problems = validate(m)
    assert where(problems) == []
    # (and the tip is held in y: a redundant, tests/test_indeterminacy.py)
    assert where(problems, "warning") == [("element", None, None), ("element", 1, None)]
    assert "freedom number 6 below the restrained number 9" in problems[0].message


# -- independence and counts --------------------------------------------------------------------
def test_dependent_loop_is_named():
    m = deck("ex5")
    m.loops[1].elements = [-e for e in reversed(m.loops[0].elements)]   # loop 1 again
    msg = only_error(m, "loop", 2, None)
    assert msg.startswith("loop 2 is not independent together with loop 1")


def test_loop_without_enough_varying_coordinates():
    m = deck("ex6")                           # one loop: phi1 (crank), phi2 (rod), phi3
    for e in m.elements:
        e.ialv = 0                            # nothing turns any more: only phi3 is left
    msg = only_error(m, "loop", 1, None)
    assert "add 1 instead of 2" in msg


def test_count_of_equations_and_unknowns():
    m = deck("ex6")                           # kd = 3: nco - npc = 3 - 1 = 2 = 2 nl
    m.char.kd, m.char.dt, m.char.tt = 0, 0.1, 1.0   # as kinematics: 3 unknowns, 2 equations
    msg = only_error(m, "characteristic", None, "nco")
    assert "nco = 3 but 2 nl + ntc + nsc = 2*1 + 0 + 0 = 2" in msg


def test_count_uses_ntc_and_nsc_from_uscons():
    m = deck("ex5")                           # 6 = 2*2 + ntc 1 + nsc 1
    m.code.uscons = m.code.uscons.replace("nsc=1", "nsc=2")
    problems = validate(m)
    assert ("characteristic", None, "nco") in where(problems)


def test_every_compile_error_is_a_located_problem():
    m = deck("ex1a")
    m.code.uscons = "ntc=0\nnsc=0\ntm=1\ntc(1)=sqrt(\nreturn"
    problems = validate(m)
    code = [p for p in problems if p.record == "code"]
    assert where(problems) == [("code", None, None) for p in code]
    assert [(p.section, p.line) for p in code] == [("uscons", 3), ("uscons", 4)]
    assert code[0].where() == f"#uscons line 3, col {code[0].column}"
    assert "tm is read-only" in code[0].message


def test_a_static_model_reports_its_compile_errors_too():
    """kd = 2 solves no position, but runs #usload: its errors are problems as well."""
    m = load(EXAMPLES / "portal-frame.dat")
    assert m.char.kd == 2 and not validate(m)
    m.code.usload = "usl(4)=*2\nreturn\n"
    msg = only_error(m, "code", None, None)
    assert "*" in msg
    assert [(p.section, p.line, p.column) for p in validate(m)] == [("usload", 1, 8)]


def test_evaluation_error_at_the_initial_state_is_a_problem():
    m = deck("ex1a")                           # phi1 starts at -1.4
    m.code.uscons = "ntc=1/(ti(1)+1.4)\nnsc=0\nreturn"
    msg = only_error(m, "code", None, None)
    assert "division by zero" in msg
    assert [(p.section, p.line, p.column) for p in validate(m)] == [("uscons", 1, 6)]


@pytest.mark.parametrize("field, value", [("nco", 2.0), ("nco", float("nan")),
                                          ("npc", 0.5), ("kd", True)])
def test_a_count_that_is_no_whole_number_is_a_problem_not_a_crash(field, value):
    """Models built in Python (not read from a file) may carry floats in counts."""
    m = deck("ex2-double-pendulum")
    setattr(m.char, field, value)
    msg = only_error(m, "characteristic", None, field)
    assert "must be a whole number" in msg


@pytest.mark.parametrize("value", [float("nan"), float("inf"), "9.81"])
def test_a_real_field_that_is_not_a_finite_number_is_a_problem(value):
    """A NaN gravity reached LAPACK in the equilibrium Newton step (LinAlgError)."""
    for name, place in (("ex6-slider-crank-equilibrium", ("characteristic", None, "gr")),
                        ("ex2-double-pendulum", ("joint", 3, "xma")),
                        ("ex2-double-pendulum", ("primary", 2, "tiv"))):
        m = deck(name)
        record = {"characteristic": lambda: m.char, "joint": lambda: m.joints[2],
                  "primary": lambda: m.primaries[1]}[place[0]]()
        setattr(record, place[2], value)
        assert "must be a finite number" in only_error(m, *place)
    m = deck("ex6-slider-crank-equilibrium")
    m.estimates[1] = float("nan")
    assert "finite" in only_error(m, "estimates", None, "estimate(2)")


def test_a_primary_numbered_by_a_float_runs_as_its_whole_number_or_is_reported():
    """k = 2.0 (a model built in Python) is coordinate 2 (it crashed the initial state
    once); k = 2.5 or npf = 1.5 is an error at that record, not a silent int()."""
    from bench import chain
    from dames_core import api
    m = chain.chain_model(3)
    expected = api.run(m).q
    m.primaries[1].k = 2.0
    assert not [p for p in validate(m) if p.severity == "error"]
    assert np.array_equal(api.run(m).q, expected)
    for name, value in (("k", 2.5), ("npf", 1.5)):
        b = chain.chain_model(3)
        setattr(b.primaries[1], name, value)
        errors = [(p.record, p.number, p.field) for p in validate(b) if p.severity == "error"]
        assert errors == [("primary", 2, name)]


# -- the problems a user sees of slips in many models ------------------------------------
GOLDEN = Path(__file__).resolve().parent / "validate_golden.json"


def test_the_slips_give_the_problems_of_the_golden_file():
    """validate() of the small models, of copies of them with slips (tests/models.py
    broken()) and of a grid frame with slips, against tests/validate_golden.json: every
    problem, its message, order and deck location.  After a deliberate change of a
    message, write the file again:
    ``python3 -c "import sys, json; sys.path[:0] = ['.', 'tests']; from models import *;
    from dames_core.validate import validate; print(json.dumps([problem_rows(validate(m))
    for m in slip_cases()], separators=(',', ':')))" > tests/validate_golden.json``"""
    expected = json.loads(GOLDEN.read_text())
    cases = slip_cases()
    assert len(cases) == len(expected)
    for i, (m, want) in enumerate(zip(cases, expected)):
        assert problem_rows(validate(m)) == want, (i, m.title)


def test_a_value_that_is_no_whole_number_is_reported_where_it_is():
    m = deck("ex2-double-pendulum")
    m.elements[0].nii = 2.5
    m.elements[1].N = m.elements[1].N[:5]
    m.joints[1].path = [1, [2]]
    problems = [(p.record, p.number, p.field, p.message) for p in validate(m)]
    assert problems[:2] == [
        ("element", 1, "nii", "nii = 2.5 must be a whole number"),
        ("element", 2, "N", f"N = {m.elements[1].N!r} must hold the 6 numbers N1..N6")]
    assert ("joint", 2, "mpe(2)", "mpe(2) = [2] must be a whole number") in problems
    m = deck("ex2-double-pendulum")
    m.elements[0].ivl = 2**60
    assert "is more than DAMES can hold (2**53)" in only_error(m, "element", 1, "ivl")
    m = deck("ex2-double-pendulum")
    m.elements[0].nii = float(m.elements[0].nii)
    m.elements[0].N = tuple(float(n) for n in m.elements[0].N[:5]) + (np.int64(m.elements[0].N[5]),)
    assert not errors(m)   # whole floats and numpy integers are their whole numbers


def test_a_path_that_extends_a_broken_walk_reports_each_link():
    from bench import chain
    m = chain.chain_model(4)   # joint k's path: elements 1 .. k-1
    m.joints[4].path = [1, 2, 3, 3]   # joint 4's clean walk, then a broken link
    m.joints[2].path = [1, -2]        # a broken walk ...
    m.joints[3].path = [1, -2, 3]     # ... that joint 4's path extends
    assert [(p.record, p.number, p.field) for p in validate(m) if p.record == "joint"] == \
        [("joint", 3, "mpe(2)"), ("joint", 3, "mpe(2)"), ("joint", 4, "mpe(2)"),
         ("joint", 4, "mpe(3)"), ("joint", 5, "mpe(4)"), ("joint", 5, "mpe(4)")]
