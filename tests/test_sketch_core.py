"""The sketch editor's headless core (issue 17): writing a mechanism file (to_toml), the
status line, move mode (Poser) against closed forms, the templates, ``dames convert``
to a mechanism file.
"""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

import dames_core
from dames_core.cli import main
from dames_core.mechanism import model_of, parse_toml
from dames_core.mechanism.pose import Poser
from dames_core.mechanism.status import status
from dames_core.mechanism.templates import TEMPLATES, template_data, templates
from dames_core.mechanism.write import to_toml

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def data_of(name):
    return parse_toml((EXAMPLES / name).read_text())[0]


# -- to_toml ------------------------------------------------------------------------------------

@pytest.mark.parametrize("path", sorted(EXAMPLES.glob("*.toml")), ids=lambda p: p.name)
def test_to_toml_round_trips_every_example(path):
    data = parse_toml(path.read_text())[0]
    assert parse_toml(to_toml(data))[0] == data


@pytest.mark.parametrize("name", list(TEMPLATES))
def test_to_toml_round_trips_every_template_as_the_sketch_edits_it(name):
    data = template_data(name)
    assert "pyslvs" not in data and data["points"]
    assert parse_toml(to_toml(data))[0] == data


def test_to_toml_writes_the_value_kinds_exactly():
    data = {"title": 'a "quoted"\\ title\twith\u0001 control', "gravity": 0.1 + 0.2,
            "pyslvs": "M[\n  J[R, P[0.0, 0.0], L[ground, L1]]\n]",
            "analysis": {"kind": "static", "max_iterations": 7, "derive": False},
            "points": {"A": [1e-300, -2.5e17], "B": [float("inf"), 3]},
            "links": {"a b": {"points": ["A", "B"], "com": [0.25, 1 / 3]}},
            "loads": [{"point": "B", "force": ["-500*sin(tm)", 0.0]}], "springs": [],
            "extra": [{"inline": {"x": 1}}, {}], "empty": {}}
    text = to_toml(data)
    assert parse_toml(text)[0] == data
    assert text.index("gravity") < text.index("[analysis]")   # top-level keys first


def test_to_toml_refuses_what_toml_cannot_hold():
    from dames_core.mechanism.write import TomlWriteError
    with pytest.raises(TomlWriteError, match="points.A"):
        to_toml({"points": {"A": None}})


# -- status ---------------------------------------------------------------------------------------

def fourbar():
    return data_of("fourbar.toml")


def test_status_of_an_exactly_driven_mechanism_is_ready():
    s = status(fourbar())
    assert (s.dof, s.drivers, s.ready, s.problems) == (1, 1, True, [])
    assert s.text == "1 degree of freedom, 1 driver: ready"


def test_status_of_an_under_constrained_mechanism():
    d = fourbar()
    d["drivers"] = []
    s = status(d)
    assert s.text == "1 degree of freedom, 0 drivers: add a driver or a link"
    assert not s.ready and s.problems[0][0] == ("drivers",)
    # a five-bar: 2 degrees of freedom, 1 driver
    d = fourbar()
    d["points"]["E"] = [0.45, 0.3]
    d["links"]["rocker"]["points"] = ["D", "E"]
    d["links"]["link"] = {"points": ["C", "E"]}
    s = status(d)
    assert (s.dof, s.drivers) == (2, 1)
    assert s.text == "2 degrees of freedom, 1 driver: add a driver or a link"


def test_status_of_an_over_constrained_mechanism():
    d = fourbar()
    d["links"]["brace"] = {"points": ["B", "D"]}
    s = status(d)
    assert s.text == "0 degrees of freedom, 1 driver: remove a driver or a link"
    d["links"]["brace2"] = {"points": ["A", "C"]}
    s = status(d)
    assert s.dof == -1
    assert s.text == ("-1 degrees of freedom, 1 driver: over-constrained: remove a link or "
                      "a pin, or make a joint a slider")


def test_status_of_half_drawn_sketches_names_what_to_do():
    assert status({}).text == "nothing drawn yet: click to place a point"
    s = status({"points": {"A": [0.0, 0.0], "B": [1.0, 0.0]}})
    assert s.text == "no links yet: drag from a point to a point to make a link"
    assert s.dof is None and not s.ready
    s = status({"points": {"A": [0.0, 0.0], "B": [1.0, 0.0]},
                "links": {"a": {"points": ["A", "B"]}}})
    assert s.text == "nothing is pinned to the ground yet: pin a point to the ground"
    # a stray point: the count still reads (without it), the problem names it
    d = fourbar()
    d["points"]["Z"] = [1.0, 1.0]
    s = status(d)
    assert s.dof == 1 and not s.ready
    assert s.problems == [(("points", "Z"), "point Z is on no link and is not fixed to the "
                                            "ground: it anchors nothing; remove it or add "
                                            "it to a link")]
    assert s.text.startswith("1 degree of freedom, 1 driver: fix: point Z is on no link")


@pytest.mark.parametrize("bad", [None, 5, {"points": 3, "links": 4},
                                 {"points": {"A": "x"}, "links": {"a": {"points": "A"}}},
                                 {"points": {"A": [0, 0]}, "links": {"a": []}}])
def test_status_never_raises(bad):
    s = status(bad)
    assert not s.ready and s.problems and s.text


def test_status_of_templates():
    texts = {n: status(template_data(n)).text for n in TEMPLATES}
    assert texts["four-bar"] == "1 degree of freedom, 1 driver: ready"
    assert texts["Jansen leg"] == "1 degree of freedom, 1 driver: ready"
    assert texts["double pendulum"] == ("2 degrees of freedom, 0 drivers: ready (2 free to "
                                        "move under the loads)")
    assert texts["portal frame"] == "0 degrees of freedom, 0 drivers: ready (a structure)"


# -- move mode: the four-bar against Freudenstein ------------------------------------------------

def rocker_angles(a, b, c, d, theta):
    """Both rocker angles phi (at D, from +x) of the four-bar A(0,0)-B-C-D(d,0) with
    crank angle theta, from Freudenstein's equation K1 cos phi - K2 cos theta + K3 =
    cos(theta - phi) (K1 = d/a, K2 = d/c, K3 = (a^2 - b^2 + c^2 + d^2)/(2 a c)): with
    t = tan(phi/2), (R - P) t^2 + 2 Q t + (P + R) = 0, P = K1 - cos theta, Q = -sin theta,
    R = K3 - K2 cos theta."""
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)
    P, Q, R = K1 - math.cos(theta), -math.sin(theta), K3 - K2 * math.cos(theta)
    disc = Q * Q - (R - P) * (R + P)
    return [2 * math.atan((-Q + s * math.sqrt(disc)) / (R - P)) for s in (1, -1)]


def fourbar_points(a, b, c, d, theta, branch):
    phi = rocker_angles(a, b, c, d, theta)[branch]
    B = (a * math.cos(theta), a * math.sin(theta))
    C = (d + c * math.cos(phi), c * math.sin(phi))
    return B, C


def lengths(data):
    P = data["points"]
    return (math.dist(P["A"], P["B"]), math.dist(P["B"], P["C"]), math.dist(P["D"], P["C"]),
            math.dist(P["A"], P["D"]))


def drawn_branch(data, theta0):
    a, b, c, d = lengths(data)
    C = data["points"]["C"]
    return min((0, 1), key=lambda k: math.dist(fourbar_points(a, b, c, d, theta0, k)[1], C))


def test_poser_on_the_four_bar_follows_freudenstein_through_a_full_turn():
    data = fourbar()
    a, b, c, d = lengths(data)
    assert a + b < c + d      # Grashof, crank the shortest: a crank-rocker
    poser = Poser(data)
    (h,) = poser.drivers
    assert (h.kind, h.name, h.driver, h.pivot, h.points) == ("angle", "crank", 0, "A", ("B",))
    theta0 = h.value
    assert theta0 == pytest.approx(0.5, abs=1e-15)
    branch = drawn_branch(data, theta0)
    P0 = data["points"]
    # the coupler point P rides the coupler B-C at its drawn offset
    off = math.atan2(P0["P"][1] - P0["B"][1], P0["P"][0] - P0["B"][0]) - \
        math.atan2(P0["C"][1] - P0["B"][1], P0["C"][0] - P0["B"][0])
    bp = math.dist(P0["B"], P0["P"])
    for i in range(1, 121):             # 3 degrees a frame, one turn and a bit
        theta = theta0 + math.radians(3.0) * i
        pose = poser.move(0, theta)
        assert pose.ok and pose.message == "" and pose.value_reached == theta
        B, C = fourbar_points(a, b, c, d, theta, branch)
        np.testing.assert_allclose(pose.points["B"], B, atol=1e-9)
        np.testing.assert_allclose(pose.points["C"], C, atol=1e-9)
        g = math.atan2(C[1] - B[1], C[0] - B[0]) + off
        np.testing.assert_allclose(pose.points["P"], (B[0] + bp * math.cos(g),
                                                      B[1] + bp * math.sin(g)), atol=1e-9)
        np.testing.assert_allclose(pose.points["A"], (0, 0), atol=1e-15)
        np.testing.assert_allclose(pose.points["D"], P0["D"], atol=1e-15)
    assert poser.points() == pose.points


def test_poser_keeps_the_branch_through_one_large_jump():
    data = fourbar()
    a, b, c, d = lengths(data)
    poser = Poser(data)
    branch = drawn_branch(data, 0.5)
    theta = 0.5 + 2 * math.pi - 0.3      # nearly a turn in one call: sub-steps
    pose = poser.move(0, theta)
    assert pose.ok
    np.testing.assert_allclose(pose.points["C"], fourbar_points(a, b, c, d, theta, branch)[1],
                               atol=1e-9)
    pose = poser.move(0, 0.5)
    np.testing.assert_allclose(pose.points["C"], data["points"]["C"], atol=1e-12)


def test_drag_point_turns_the_crank_to_the_drag_angle():
    data = fourbar()
    poser = Poser(data)
    pose = poser.drag_point("B", -0.3, 0.3)            # 135 degrees about A
    assert pose.ok and pose.driver == 0
    assert pose.value_reached == pytest.approx(math.radians(135.0), abs=1e-12)
    assert math.atan2(pose.points["B"][1], pose.points["B"][0]) == \
        pytest.approx(math.radians(135.0), abs=1e-12)
    pose = poser.drag_point("B", 0.0, -0.3)      # on by 135, past 180: 270, not -90
    assert pose.value_reached == pytest.approx(math.radians(270.0), abs=1e-12)
    assert poser.handle_of("B") == 0 and poser.handle_of("C") is None
    pose = poser.drag_point("C", 0.3, 0.3)
    assert not pose.ok and pose.driver is None
    assert pose.message == ("point C is on no driven link or slider: drag a point of link "
                            "crank (B)")


# -- move mode: a triple rocker stops at its toggle ----------------------------------------------

def triple_rocker(theta=0.5):
    a, b, c, d = 0.3, 0.35, 0.3, 0.4
    B = (a * math.cos(theta), a * math.sin(theta))
    phi = rocker_angles(a, b, c, d, theta)
    C = max(((d + c * math.cos(p), c * math.sin(p)) for p in phi), key=lambda p: p[1])
    return {"points": {"A": [0.0, 0.0], "B": list(B), "C": list(C), "D": [d, 0.0]},
            "ground": {"pins": ["A", "D"]},
            "links": {"crank": {"points": ["A", "B"]}, "coupler": {"points": ["B", "C"]},
                      "rocker": {"points": ["D", "C"]}},
            "drivers": [{"from": "A", "to": "B", "angle": "0.5 + tm"}]}


def test_a_triple_rocker_stops_at_its_toggle_and_says_why():
    a, b, c, d = 0.3, 0.35, 0.3, 0.4
    assert min(a, b, c, d) + max(a, b, c, d) > 0.65      # non-Grashof: a triple rocker
    # the toggle: coupler and rocker in line, |BD| = b + c
    toggle = math.acos((a * a + d * d - (b + c) ** 2) / (2 * a * d))
    data = triple_rocker()
    poser = Poser(data)
    pose = poser.move(0, 3.0)
    assert not pose.ok
    assert abs(pose.value_reached - toggle) < 1e-6 and pose.value_reached <= toggle
    assert pose.message == (f"the crank cannot turn past {math.degrees(toggle):.1f}°: links "
                            f"coupler and rocker are in line (a toggle position)")
    (bx, by), (cx, cy), (dx, dy) = (pose.points[n] for n in "BCD")
    assert abs((cx - bx) * (dy - cy) - (cy - by) * (dx - cx)) < 1e-4 * (b + c) ** 2  # in line
    again = poser.move(0, 3.1)             # pushing on: the same stop, at once
    assert (again.value_reached, again.message) == (pose.value_reached, pose.message)
    # back, through the drawing on its branch, to the other toggle
    pose = poser.move(0, 0.5)
    assert pose.ok
    np.testing.assert_allclose(pose.points["C"], data["points"]["C"], atol=1e-12)
    pose = poser.move(0, -3.0)
    assert not pose.ok and abs(pose.value_reached + toggle) < 1e-6
    assert "cannot turn past -136.0°" in pose.message


# -- move mode: the slider-crank -----------------------------------------------------------------

def test_poser_on_the_slider_crank_follows_the_closed_form():
    data = data_of("slider-crank.toml")
    P = data["points"]
    a, b, e = math.dist(P["A"], P["B"]), math.dist(P["B"], P["C"]), P["C"][1]
    poser = Poser(data)
    for i in range(1, 73):
        theta = 0.5 + math.radians(5.0) * i
        pose = poser.move(0, theta)
        assert pose.ok
        x = a * math.cos(theta) + math.sqrt(b * b - (e - a * math.sin(theta)) ** 2)
        np.testing.assert_allclose(pose.points["C"], (x, e), atol=1e-9)


def test_a_slider_driven_slider_crank_stops_where_crank_and_rod_are_in_line():
    data = data_of("slider-crank.toml")
    data["drivers"] = [{"slider": "C", "position": "0.01*tm"}]
    P = data["points"]
    a, b, e = math.dist(P["A"], P["B"]), math.dist(P["B"], P["C"]), P["C"][1]
    poser = Poser(data)
    (h,) = poser.drivers
    assert (h.kind, h.name, h.value, h.pivot, h.points) == ("travel", "C", 0.0, None, ("C",))
    pose = poser.move(0, 1.0)
    x_far = math.sqrt((a + b) ** 2 - e * e)      # crank and rod in line, stretched
    assert not pose.ok
    assert pose.points["C"][0] == pytest.approx(x_far, abs=1e-6)
    assert pose.message.startswith("slider C cannot travel past")
    assert pose.message.endswith("links crank and rod are in line (a toggle position)")
    # a drag of C along the slot moves it by the drag's component along the slot
    poser = Poser(data)
    pose = poser.drag_point("C", P["C"][0] - 0.05, 0.3)
    assert pose.ok and pose.value_reached == pytest.approx(-0.05, abs=1e-12)
    assert pose.points["C"] == pytest.approx((P["C"][0] - 0.05, e), abs=1e-12)


def test_poser_of_a_free_mechanism_drags_its_free_coordinates():
    poser = Poser(template_data("double pendulum"))
    hs = poser.drivers
    assert [(h.kind, h.name, h.driver, h.pivot) for h in hs] == [
        ("angle", "upper", None, "O"), ("angle", "lower", None, "A")]
    pose = poser.move(1, 0.0)                      # the lower rod horizontal
    A, B = pose.points["A"], pose.points["B"]
    assert B[1] == pytest.approx(A[1], abs=1e-12)
    assert pose.values == pytest.approx((-1.0, 0.0), abs=1e-12)
    # a kinematic sketch short of a driver is posed with its free freedom as a handle
    d = fourbar()
    d["drivers"] = []
    (h,) = Poser(d).drivers
    assert h.kind == "angle" and h.driver is None


# -- templates --------------------------------------------------------------------------------------

def test_templates_are_shipped_examples_that_build_and_run():
    paths = templates()
    assert list(paths) == ["four-bar", "slider-crank", "quick return", "Jansen leg",
                           "double pendulum", "two-link arm", "portal frame"]
    for name, path in paths.items():
        assert path.parent.name == "examples" and path.exists(), name
        model = dames_core.load(path)
        if model.char.kd in (0, 1):
            model.char.tt = 5 * model.char.dt           # (a few steps: keep the test fast)
        r = dames_core.run(model)
        assert np.all(np.isfinite(r.q)), name
        assert model_of(template_data(name)).mechanism.dof == model.mechanism.dof


def test_portal_frame_deflections_by_virtual_work():
    H, V, h, b, EA, EI = 1e4, 5e4, 3.0, 4.0, 1.134e9, 7.77e6
    r = dames_core.run(dames_core.load(templates()["portal frame"]))
    defl = {n: r.joint_deflection[0, i] for i, n in enumerate(r.joint_names)}
    RD = (h * H + b * V) / b
    RA = 2 * V - RD
    # sway: the unit load at C (reactions 0.75 at D, -0.75 and -1 at A) against the
    # moments -H y (column), 7500 (x - 4) (beam) and the columns' axial forces
    beam = 7500.0 * 0.75 * b ** 3 / 3
    sway = (H * h ** 3 / 3 + beam) / EI + 0.75 * h * (RD - RA) / EA
    np.testing.assert_allclose(defl["C"], [sway, -RD * h / EA], rtol=1e-9)
    np.testing.assert_allclose(defl["B"], [sway, -RA * h / EA], rtol=1e-9)
    np.testing.assert_allclose(defl["A"], [0, 0], atol=1e-15)


# -- dames convert to a mechanism file -------------------------------------------------------------

def test_convert_to_a_mechanism_file_and_back(tmp_path, capsys):
    src = EXAMPLES / "quick-return.toml"
    project, back, again = tmp_path / "q.dames", tmp_path / "q.toml", tmp_path / "q2.toml"
    assert main(["convert", str(src), str(project)]) == 0
    assert main(["convert", str(project), str(back)]) == 0
    assert main(["convert", str(back), str(again)]) == 0
    original = parse_toml(src.read_text())[0]
    assert parse_toml(back.read_text())[0] == original
    assert again.read_text() == back.read_text()
    assert "converted" in capsys.readouterr().out
    a, b = dames_core.run(dames_core.load(src)), dames_core.run(dames_core.load(back))
    np.testing.assert_array_equal(a.q, b.q)


def test_convert_of_records_only_to_a_mechanism_file_is_a_clear_error(tmp_path, capsys):
    target = tmp_path / "f.toml"
    assert main(["convert", str(EXAMPLES / "fourbar.dames"), str(target)]) == 2
    err = capsys.readouterr().err
    assert "fourbar.dames holds records only, no mechanism description" in err
    assert not target.exists()
