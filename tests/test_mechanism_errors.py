"""Bad mechanism files (issue 22, "Bad input"): every malformed or impossible
description gives one clear error naming its line, its key and the point or link, and
nothing crashes: the only exceptions are MechanismFileError (a FileFormatError) and,
for TOML syntax, FileFormatError; ``dames check`` exits 1 and prints the line."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from dames_core.assembly import prepare
from dames_core.cli import main
from dames_core.errors import FileFormatError
from dames_core.mechanism import MechanismFileError, parse_mechanism

ROOT = Path(__file__).resolve().parents[1]

# a crank-rocker four-bar; the line numbers below count from its first line
BASE = """\
title = "four-bar"
[analysis]
kind = "kinematic"
[points]
A = [0.0, 0.0]
B = [0.1, 0.05]
C = [0.33, 0.29]
D = [0.4, 0.0]
[ground]
pins = ["A", "D"]
[links.crank]
points = ["A", "B"]
[links.coupler]
points = ["B", "C"]
[links.rocker]
points = ["D", "C"]
[[drivers]]
from = "A"
to = "B"
angle = "0.5 + 2*pi*tm"
"""
assert BASE.splitlines()[15] == 'points = ["D", "C"]'    # line 16


def edit(old: str, new: str, text: str = BASE) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


# (id, text, line, key, message): the one problem each file has
CASES = [
    ("unknown point", edit('["D", "C"]', '["D", "Q"]'), 16, "links.rocker.points",
     "unknown point 'Q'"),
    ("unknown point, near", edit('["D", "C"]', '["D", "CC"]'), 16, "links.rocker.points",
     "unknown point 'CC' (did you mean 'C'?)"),
    ("point on nothing", edit("D = [0.4, 0.0]\n", "D = [0.4, 0.0]\nE = [1.0, 1.0]\n"), 9,
     "points.E", "point E is on no link and is not fixed to the ground: it anchors nothing; "
                 "remove it or add it to a link"),
    ("anchor on nothing", edit("D = [0.4, 0.0]\n", "D = [0.4, 0.0]\nE = [1.0, 1.0]\n")
     + '[[loads]]\npoint = "E"\nforce = [0.0, 1.0]\n', 9, "points.E",
     "point E is on no link and is not fixed to the ground: add it to a link or pin it to "
     "the ground"),
    ("two drivers on one body", BASE + '[[drivers]]\nfrom = "B"\nto = "A"\nangle = "tm"\n', 21,
     "drivers[1]", "two drivers on one body: drivers 1 and 2 both drive link crank"),
    ("free length zero", BASE + '[[springs]]\nbetween = ["B", "D"]\nk = 10.0\nlength = 0.0\n',
     24, "springs[0].length", "the free length must be positive, got 0"),
    ("free length negative",
     BASE + '[[springs]]\nbetween = ["B", "D"]\nk = 10.0\nlength = -0.2\n', 24,
     "springs[0].length", "the free length must be positive, got -0.2"),
    ("slider on itself", BASE + '[[sliders]]\npoint = "C"\non = "rocker"\n', 23, "sliders[0].on",
     "point C is a point of link rocker: a slider on itself cannot slide (remove C from "
     "rocker's points, or slide it on another link)"),
    ("fewer drivers than degrees of freedom",
     edit('[links.rocker]\npoints = ["D", "C"]\n',
          '[links.rocker]\npoints = ["D", "E"]\n[links.extra]\npoints = ["E", "C"]\n',
          edit("D = [0.4, 0.0]\n", "D = [0.4, 0.0]\nE = [0.5, 0.2]\n")), 20, "drivers",
     "2 degrees of freedom, 1 driver: add a driver or a link "
     "(4 links, 5 pins, 0 sliders: 3*4 - 2*5 - 0 = 2)"),
    ("no driver at all", BASE.split("[[drivers]]")[0], 3, "drivers",
     "1 degree of freedom, 0 drivers: add a driver or a link "
     "(3 links, 4 pins, 0 sliders: 3*3 - 2*4 - 0 = 1)"),
    ("more drivers than degrees of freedom",
     edit("[[drivers]]", '[links.brace]\npoints = ["B", "D"]\n[[drivers]]'), 19, "drivers",
     "0 degrees of freedom, 1 driver: remove a driver "
     "(4 links, 6 pins, 0 sliders: 3*4 - 2*6 - 0 = 0)"),
    ("over-constrained",
     edit("[[drivers]]", '[links.brace]\npoints = ["B", "D"]\n[links.strut]\n'
                         'points = ["A", "C"]\n[[drivers]]'), 19, "links",
     "the mechanism is over-constrained (-1 degrees of freedom; 5 links, 8 pins, 0 sliders: "
     "3*5 - 2*8 - 0 = -1): it cannot move. Its loops are made of links brace, coupler, "
     "crank, rocker, strut; remove a link or a pin, or make a joint a slider"),
    ("disconnected part",
     edit("D = [0.4, 0.0]\n", "D = [0.4, 0.0]\nE = [1.0, 1.0]\nF = [1.5, 1.0]\n")
     + '[links.loose]\npoints = ["E", "F"]\n', 23, "links",
     "points E, F (links loose) are not connected to the ground: pin one of them to the "
     "ground or join them to a link that is"),
    ("expression names an unknown point", edit('"0.5 + 2*pi*tm"', '"0.5 + x(Z)"'), 20,
     "drivers[0].angle", "x(Z): unknown point 'Z'"),
    ("expression names an unknown link", edit('"0.5 + 2*pi*tm"', '"0.5 + angle(rod)"'), 20,
     "drivers[0].angle", "angle(rod): unknown link 'rod'"),
    ("expression does not parse", edit('"0.5 + 2*pi*tm"', '"0.5 + * tm"'), 20,
     "drivers[0].angle", "expected a number, a name or '(', found '*'"),
    ("pyslvs expression does not parse",
     'title = "x"\npyslvs = "M[J[R, P[0.0, 0.0], L[ground, L1]], J[R, P[1.0, L[L1]]]"\n', 2,
     "pyslvs", "the Pyslvs expression: line 1, column 49: 'L' is not a number (expected the "
               "y coordinate of joint J1)"),
    ("wrong type", edit('points = ["A", "B"]\n', 'points = ["A", "B"]\nmass = "heavy"\n'), 13,
     "links.crank.mass", "expected a number, got 'heavy'"),
    ("wrong type of point", edit("B = [0.1, 0.05]", 'B = [0.1, "x"]'), 6, "points.B",
     "expected [x, y], two numbers, got [0.1, 'x']"),
    ("negative mass", edit('points = ["A", "B"]\n', 'points = ["A", "B"]\nmass = -1.0\n'), 13,
     "links.crank.mass", "must not be negative, got -1"),
    ("unknown key with a suggestion",
     edit('points = ["A", "B"]\n', 'points = ["A", "B"]\nmas = 1.0\n'), 13, "links.crank.mas",
     "unknown key 'mas' (did you mean 'mass'?); known: points, mass, com, inertia, EA, EI"),
    ("unknown analysis kind", edit('kind = "kinematic"', 'kind = "kinematics"'), 3,
     "analysis.kind",
     "kind must be one of kinematic | inverse | forward | static | equilibrium, got "
     "'kinematics'"),
    ("elastic link with EA alone", edit('points = ["A", "B"]\n', 'points = ["A", "B"]\n'
                                                               'EA = 1e6\n'), 11, "links.crank",
     "link crank: give EA and EI together (both make it elastic; neither keeps it rigid)"),
    ("driver between two links", edit('to = "B"', 'to = "C"'), 17, "drivers[0]",
     "the driver's `from` A and `to` C are not points of one link"),
    ("duration shorter than dt", edit('kind = "kinematic"\n', 'kind = "kinematic"\ndt = 0.1\n'
                                                             'duration = 0.0\n'), 5,
     "analysis.duration", "the kinematic analysis runs at least one output interval: the "
                          "duration 0 is shorter than dt = 0.1"),
]


@pytest.mark.parametrize("text, line, key, message", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_each_bad_description_gives_one_error_at_its_line(text, line, key, message):
    with pytest.raises(MechanismFileError) as info:
        parse_mechanism(text, "m.toml")
    err = info.value
    assert len(err.problems) == 1, [p.message for p in err.problems]
    p = err.problems[0]
    assert (p.line, p.field, p.message) == (line, key, message)
    assert err.line == line
    assert str(err) == f"m.toml, line {line}: {key}: {message}"


def test_toml_syntax_error_names_line_and_column():
    with pytest.raises(FileFormatError) as info:
        parse_mechanism(edit("[links.rocker]", "[links.rocker"), "m.toml")
    err = info.value
    assert not isinstance(err, MechanismFileError)
    assert (err.line, err.column) == (15, 14)
    assert str(err) == ("m.toml, line 15, col 14: TOML syntax: Expected ']' at the end of a "
                        "table declaration")


def test_several_problems_are_listed_each_with_its_line():
    text = edit('["D", "C"]', '["D", "C"]\nmass = "heavy"',
                edit('points = ["A", "B"]\n', 'points = ["A", "B"]\nmas = 1.0\n'))
    with pytest.raises(MechanismFileError) as info:
        parse_mechanism(text, "m.toml")
    assert [(p.line, p.field) for p in info.value.problems] == [
        (13, "links.crank.mas"), (18, "links.rocker.mass")]
    assert str(info.value).splitlines() == [
        "m.toml: 2 problems in the mechanism:",
        "line 13: links.crank.mas: unknown key 'mas' (did you mean 'mass'?); known: points, "
        "mass, com, inertia, EA, EI",
        "line 18: links.rocker.mass: expected a number, got 'heavy'"]


@pytest.mark.parametrize("case", [c for c in CASES if c[0] in (
    "unknown point", "fewer drivers than degrees of freedom", "expression names an unknown link",
    "disconnected part")], ids=lambda c: c[0])
def test_dames_check_exits_1_and_prints_the_line(tmp_path, capsys, case):
    name, text, line, key, message = case
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr()
    assert f"{path}:{line}: error: {key}: {message}" in out.out.splitlines()
    assert "Traceback" not in out.out + out.err


def test_dames_check_in_a_process_prints_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(edit("[links.rocker]", "[links.rocker"))
    proc = subprocess.run([sys.executable, "-m", "dames_core", "check", str(path)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 1
    assert proc.stderr.strip() == (f"dames: error: {path}, line 15, col 14: TOML syntax: "
                                   f"Expected ']' at the end of a table declaration")
    assert proc.stdout == ""


# -- nothing crashes: every line removed, every value replaced ------------------------------------

FULL = """\
title = "everything"
gravity = 9.81
[analysis]
kind = "forward"
dt = 0.01
duration = 0.1
[points]
A = [0.0, 0.0]
B = [1.0, 0.0]
C = [1.5, 0.5]
S = [0.0, 1.0]
[ground]
pins = ["A", "S"]
[links.a]
points = ["A", "B"]
mass = 1.0
com = [0.5, 0.0]
inertia = 0.1
[links.b]
points = ["B", "C"]
mass = 1.0
EA = 1e7
EI = 1e4
[[sliders]]
point = "C"
on = "a"
angle = 10.0
mass = 0.5
[[drivers]]
from = "A"
to = "B"
torque = "-0.1*omega(a) + x(C)"
[[springs]]
between = ["S", "C"]
k = 10.0
c = 1.0
length = 0.9
[[loads]]
point = "C"
force = [0.0, "-sin(tm)"]
"""
VALUES = ['"x"', "[]", "{}", "-1.0", "0.0", "1e400", "true", '["A"]', "[1, 2, 3]", '"A"',
          '"ground"', '"sin("', "nan", '"B"', "[0.0, 0.0]"]


def variants():
    lines = FULL.splitlines()
    for i, line in enumerate(lines):
        yield lines[:i] + lines[i + 1:]
        if "=" in line and not line.startswith("["):
            key = line.split("=")[0]
            for v in VALUES:
                yield lines[:i] + [f"{key}= {v}"] + lines[i + 1:]


def test_full_description_builds():
    model = parse_mechanism(FULL)
    problems, assembly = prepare(model)
    assert assembly is not None, problems
    assert model.mechanism.dof == 1     # b is held to a by its pin and the slot


def test_no_variant_of_a_description_crashes():
    """Each line removed, each value replaced by a wrong one: either the model builds
    and validates, or one FileFormatError says why (no other exception)."""
    built = failed = 0
    for lines in variants():
        try:
            model = parse_mechanism("\n".join(lines) + "\n", "m.toml")
        except MechanismFileError as exc:
            assert exc.problems and all(p.message for p in exc.problems)
            failed += 1
            continue
        except FileFormatError:
            failed += 1
            continue
        problems, assembly = prepare(model)
        errors = [p for p in problems if p.severity == "error"]
        assert assembly is not None and not errors, (lines, errors)
        built += 1
    assert built > 20 and failed > 200
