"""The Pyslvs / PMKS mechanism expression reader: joints, positions and links read from
the published examples and checked by hand against the expressions; the description the
builder reads (pins, links, sliders with their angles); every error with its exact line,
column and message."""
from __future__ import annotations

import pytest

from dames_core.errors import FileFormatError
from dames_core.mechanism.pyslvs import PyslvsError, PyslvsJoint, parse, to_description

# Jansen's linkage (Single), pyslvs example.py, as laid out in the brief (four lines).
JANSEN = """\
M[J[R, color[Green], P[0.0, 0.0], L[ground, L1]], J[R, color[Green], P[9.61, 11.52], L[L1, L2, L4]],
  J[R, color[Blue], P[-38.0, -7.8], L[ground, L3, L5]], J[R, color[Green], P[-35.24, 33.61], L[L2, L3]],
  J[R, color[Green], P[-77.75, -2.54], L[L3, L6]], J[R, color[Green], P[-20.1, -42.79], L[L4, L5, L7]],
  J[R, color[Green], P[-56.05, -35.42], L[L6, L7]], J[R, color[Green], P[-22.22, -91.74], L[L7]]]
"""

# Further examples from pyslvs example.py (KmolYuan/pyslvs), each one line as there.
CRANK_SLIDER_RP = (
    "M["
    "J[R, color[Green], P[-67.38, 36.13], L[ground, L1]],"
    "J[R, color[Green], P[-68.925, 55.925], L[L1, L2]],"
    "J[RP, A[0.0], color[Green], P[11.88, 0.0], L[ground, L2, L3]],"
    "J[R, color[Green], P[50.775, 24.7908], L[L3, L4]],"
    "J[R, color[Green], P[74.375, 7.625], L[ground, L4]],"
    "J[R, color[Green], P[95.1972, 52.8805], L[L3]]"
    "]")
STEPHENSON_III_SLIDER = (
    "M["
    "J[R, color[Green], P[0, 0], L[ground, link_1]],"
    "J[R, color[Green], P[-24, 20], L[link_1, link_3]],"
    "J[R, color[Green], P[80, -58], L[ground, link_2]],"
    "J[R, color[Green], P[44, 16], L[link_2, link_3]],"
    "J[R, color[Green], P[68, 36], L[link_3, link_4]],"
    "J[RP, A[0.0], color[Green], P[136, 28], L[ground, link_4]]"
    "]")
SLIDER_LIFTER = (
    "M["
    "J[RP, A[0.0], color[Green], P[0.0, 0.0], L[ground, L2]],"
    "J[R, color[Green], P[50.0, 0.0], L[ground, L1]],"
    "J[R, color[Green], P[25.0, 27.0], L[L1, L2]],"
    "J[R, color[Green], P[1.0, 54.0], L[L1]],"
    "J[R, color[Green], P[50.0, 53.0], L[L2]]"
    "]")
WATT_II_SLIDER = (
    "M["
    "J[R, color[Blue], P[0, 0], L[ground, link_3]],"
    "J[R, color[Green], P[-4.1011, -49.6944], L[link_1, link_3]],"
    "J[R, color[Green], P[-151.1537, -50.2107], L[link_1, link_2]],"
    "J[RP, A[45.0], color[Blue], P[-139.0458, 20.2296], L[ground, link_2]],"
    "J[P, A[45.0], color[Green], P[-47.356, -102.562], L[link_1, link_4]],"
    "J[R, color[Blue], P[15.3065, -161.8204], L[ground, link_4]]"
    "]")
CRANK_SLIDER_THREE_BAR = (
    "M["
    "J[R, color[Green], P[-30.0, -10.0], L[ground, L1]],"
    "J[R, color[Green], P[-9.9986, 4.999], L[L1, L2]],"
    "J[RP, A[0.0], color[Green], P[65.0, -45.0], L[L2, ground]]"
    "]")

BRIEF_SLIDER_CRANK = ("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], "
                      "J[RP, A[0], P[3,0], L[ground, L2]]]")


def error(text: str) -> PyslvsError:
    with pytest.raises(PyslvsError) as caught:
        parse(text)
    return caught.value


def description_error(text: str) -> PyslvsError:
    joints = parse(text)
    with pytest.raises(PyslvsError) as caught:
        to_description(joints)
    return caught.value


# -- reading ------------------------------------------------------------------------------
def test_jansen_joints_positions_links_and_places():
    joints = parse(JANSEN)
    assert [j.name for j in joints] == [f"J{i}" for i in range(8)]
    assert all(j.type == "R" and j.angle is None for j in joints)
    assert [(j.x, j.y) for j in joints] == [
        (0.0, 0.0), (9.61, 11.52), (-38.0, -7.8), (-35.24, 33.61),
        (-77.75, -2.54), (-20.1, -42.79), (-56.05, -35.42), (-22.22, -91.74)]
    assert [j.links for j in joints] == [
        ("ground", "L1"), ("L1", "L2", "L4"), ("ground", "L3", "L5"), ("L2", "L3"),
        ("L3", "L6"), ("L4", "L5", "L7"), ("L6", "L7"), ("L7",)]
    # Two joints a line; each "J[" at the column counted in the text above.
    assert [(j.line, j.column) for j in joints] == [
        (1, 3), (1, 51), (2, 3), (2, 57), (3, 3), (3, 52), (4, 3), (4, 53)]
    assert joints[0] == PyslvsJoint("J0", "R", None, 0.0, 0.0, ("ground", "L1"), 3, 1)


def test_jansen_description():
    d = to_description(parse(JANSEN))
    assert d["points"]["J3"] == [-35.24, 33.61] and len(d["points"]) == 8
    assert d["ground"] == {"pins": ["J0", "J2"], "clamps": []}
    # By hand from the expression: each link's joints in the order they are written.
    assert d["links"] == {
        "L1": {"points": ["J0", "J1"]},
        "L2": {"points": ["J1", "J3"]},
        "L4": {"points": ["J1", "J5"]},
        "L3": {"points": ["J2", "J3", "J4"]},
        "L5": {"points": ["J2", "J5"]},
        "L6": {"points": ["J4", "J6"]},
        "L7": {"points": ["J5", "J6", "J7"]},
    }
    assert list(d["links"]) == ["L1", "L2", "L4", "L3", "L5", "L6", "L7"]  # first mention
    assert d["sliders"] == []


def test_slider_crank_with_an_rp_joint_on_ground():
    d = to_description(parse(BRIEF_SLIDER_CRANK))
    assert d["ground"]["pins"] == ["J0"]
    assert d["links"] == {"L1": {"points": ["J0", "J1"]}, "L2": {"points": ["J1", "J2"]}}
    assert d["sliders"] == [{"point": "J2", "on": "ground", "angle": 0.0}]
    assert d["points"]["J2"] == [3.0, 0.0]


def test_rp_on_a_moving_link_gets_the_angle_from_the_links_first_line():
    # L2 runs from J1 (1, 1) to J2 (4, 4): drawn at 45 degrees.  J3's slot on L2 is at
    # 120 degrees absolute, so 120 - 45 = 75 from L2's line.  J3 is pinned to L3 only.
    text = """M[
      J[R, P[0, 0], L[ground, L1]],
      J[R, P[1, 1], L[L1, L2]],
      J[R, P[4, 4], L[L2]],
      J[RP, A[120], P[2, 5], L[L2, L3]],
      J[R, P[6, 0], L[L3, ground]],
    ]"""
    d = to_description(parse(text))
    assert d["ground"]["pins"] == ["J0", "J4"]
    assert d["links"] == {"L1": {"points": ["J0", "J1"]}, "L2": {"points": ["J1", "J2"]},
                          "L3": {"points": ["J3", "J4"]}}
    [slider] = d["sliders"]
    assert slider["point"] == "J3" and slider["on"] == "L2"
    assert slider["angle"] == pytest.approx(75.0, abs=1e-12)


@pytest.mark.parametrize("slot, line_end, relative", [
    (-150.0, "4, 4", 165.0),    # -150 - 45 = -195 -> 165
    (0.0, "-2, 1", 180.0),      # the line points along -x: 0 - 180 = -180 -> 180, not -180
    (200.0, "1, 3", 110.0),     # line at 90: 200 - 90 = 110
    (30.0, "1, -2", 120.0),     # line at -90: 30 + 90 = 120
])
def test_the_relative_angle_is_normalised_to_minus_180_exclusive_180_inclusive(
        slot, line_end, relative):
    text = (f"M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], J[R, P[{line_end}], "
            f"L[L2]], J[RP, A[{slot}], P[2,5], L[L2, L3]], J[R, P[6,0], L[L3, ground]]]")
    [slider] = to_description(parse(text))["sliders"]
    assert slider["angle"] == pytest.approx(relative, abs=1e-12)


def test_crank_slider_rp_example():
    d = to_description(parse(CRANK_SLIDER_RP))
    assert d["ground"]["pins"] == ["J0", "J4"]
    assert d["links"] == {"L1": {"points": ["J0", "J1"]}, "L2": {"points": ["J1", "J2"]},
                          "L3": {"points": ["J2", "J3", "J5"]},
                          "L4": {"points": ["J3", "J4"]}}
    assert d["sliders"] == [{"point": "J2", "on": "ground", "angle": 0.0}]
    assert d["points"]["J3"] == [50.775, 24.7908]


def test_stephenson_iii_slider_example():
    d = to_description(parse(STEPHENSON_III_SLIDER))
    assert d["ground"]["pins"] == ["J0", "J2"]
    assert d["links"] == {"link_1": {"points": ["J0", "J1"]},
                          "link_3": {"points": ["J1", "J3", "J4"]},
                          "link_2": {"points": ["J2", "J3"]},
                          "link_4": {"points": ["J4", "J5"]}}
    assert d["sliders"] == [{"point": "J5", "on": "ground", "angle": 0.0}]
    assert d["points"]["J5"] == [136.0, 28.0]


def test_slider_lifter_example_starts_with_its_slider():
    d = to_description(parse(SLIDER_LIFTER))
    assert d["ground"]["pins"] == ["J1"]
    assert d["links"] == {"L2": {"points": ["J0", "J2", "J4"]},
                          "L1": {"points": ["J1", "J2", "J3"]}}
    assert d["sliders"] == [{"point": "J0", "on": "ground", "angle": 0.0}]


def test_watt_ii_slider_example_reads_but_its_p_joint_is_refused():
    joints = parse(WATT_II_SLIDER)
    assert [(j.type, j.angle) for j in joints[3:5]] == [("RP", 45.0), ("P", 45.0)]
    assert joints[4].links == ("link_1", "link_4")
    e = description_error(WATT_II_SLIDER)
    assert str(e) == ("line 1, column 241: joint J4 is a P joint (a slider that keeps its "
                      "angle); DAMES builds RP sliders and pins only: write RP if the "
                      "attached link may turn")
    assert (e.line, e.column) == (1, 241)


def test_three_bar_example_slot_on_a_link_of_one_point_is_refused():
    # The slot is on L2 (J1 only: J2 slides in it), the block is pinned to ground.
    joints = parse(CRANK_SLIDER_THREE_BAR)
    assert joints[2].links == ("L2", "ground")
    e = description_error(CRANK_SLIDER_THREE_BAR)
    assert str(e) == ("line 1, column 103: joint J2 slides on link L2, which has only the "
                      "point J1 of its own: the slot's angle is measured from the line of "
                      "the link's first two points")


def test_a_block_pinned_to_ground_makes_a_ground_pin():
    text = ("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,0], L[L1, L2]], J[R, P[1,2], L[L2]],"
            "J[RP, A[30], P[5,0], L[L2, ground]]]")
    d = to_description(parse(text))
    assert d["ground"]["pins"] == ["J0", "J3"]
    assert d["links"]["L2"] == {"points": ["J1", "J2"]}
    [slider] = d["sliders"]
    assert slider["on"] == "L2" and slider["angle"] == pytest.approx(30.0 - 90.0)


def test_comments_trailing_commas_colors_and_newlines():
    text = """# a four-bar, written loosely
    M[   # the mechanism
      J[ R , color[ ( 255 , 0 ,12 ) ] , P[ -1.5e1 , +2. ], L[ ground , L1 , ] ],
      J[R,color[dark-red],P[.5,-3E-1],L[L1,L2]],#[ a block
      comment #] rest of that line is a comment too
      J[R, P[1e0, 2], L[L2, L3,]], J[R, color[GREEN], P[4,0], L[ground,L3]],
    ]   # done
    """
    joints = parse(text)
    assert [(j.x, j.y) for j in joints] == [(-15.0, 2.0), (0.5, -0.3), (1.0, 2.0), (4.0, 0.0)]
    assert [j.links for j in joints] == [("ground", "L1"), ("L1", "L2"), ("L2", "L3"),
                                         ("ground", "L3")]
    assert [(j.line, j.column) for j in joints] == [(3, 7), (4, 7), (6, 7), (6, 36)]
    d = to_description(joints)
    assert d["ground"]["pins"] == ["J0", "J3"]
    assert d["links"] == {"L1": {"points": ["J0", "J1"]}, "L2": {"points": ["J1", "J2"]},
                          "L3": {"points": ["J2", "J3"]}}


def test_angle_may_follow_the_color_and_crlf_is_white_space():
    joints = parse("M[\r\nJ[RP, color[Blue], A[-90], P[0, 0], L[ground, L1]],\r\n"
                   "J[R, P[0, 1], L[L1]]]")
    assert joints[0].angle == -90.0 and (joints[1].line, joints[1].column) == (3, 1)


# -- errors -------------------------------------------------------------------------------
@pytest.mark.parametrize("text, line, column, what", [
    ("M[]", 1, 3, "expected a joint 'J[' (the mechanism has no joints), got ']'"),
    ("  # nothing\n  M[ # still nothing\n ]", 3, 2,
     "expected a joint 'J[' (the mechanism has no joints), got ']'"),
    ("", 1, 1, "expected 'M[' to start the mechanism, got the end of the text"),
    ("# only a comment", 1, 17, "expected 'M[' to start the mechanism, got the end of the "
                                "text"),
    ("M[J[RR, P[0,0], L[a]]]", 1, 5,
     "joint J0 has an unknown type 'RR': expected 'R', 'P' or 'RP'"),
    ("M[J[R, P[0,0], L[ground, L1]],\n J[PR, P[0,0], L[L1]]]", 2, 4,
     "joint J1 has an unknown type 'PR': expected 'R', 'P' or 'RP'"),
    ("M[J[, P[0,0], L[a]]]", 1, 5, "expected the type of joint J0: 'R', 'P' or 'RP', got ','"),
    ("M[J[RP, P[0,0], L[a, b]]]", 1, 5,
     "joint J0 is an RP joint and needs its slot angle 'A[degrees]' before the point"),
    ("M[J[R, P[0,0], L[ground, a]],\n  J[P, color[Red], P[0,0], L[a, b]]]", 2, 5,
     "joint J1 is a P joint and needs its slot angle 'A[degrees]' before the point"),
    ("M[J[R, color[Red], color[Blue], P[0,0], L[a]]]", 1, 20,
     "joint J0 has a second color (the first is at line 1, column 8)"),
    ("M[J[RP, A[1], A[2], P[0,0], L[a, b]]]", 1, 15, "joint J0 has a second angle"),
    ("M[J[R, A[1], P[0,0], L[a]]]", 1, 8,
     "joint J0 is an R joint: an angle A[...] belongs to P and RP joints only"),
    ("M[J[R, P[0,0], L[]]]", 1, 18, "expected a link name (joint J0 has no links), got ']'"),
    ("M[J[R, P[0,0], L[ , a]]]", 1, 19, "expected a link name in joint J0, got ','"),
    ("M[J[R, P[0,0], L[a, a]]]", 1, 21, "link 'a' is listed twice in joint J0"),
    ("M[J[R, P[0,0], L[a b]]]", 1, 20, "expected ',' or ']' after link 'a' of joint J0, "
                                       "got 'b'"),
    ("M[J[R, P[0,1.2.3], L[a]]]", 1, 12,
     "'1.2.3' is not a number (expected the y coordinate of joint J0)"),
    ("M[J[R, P[12abc, 0], L[a]]]", 1, 10,
     "'12abc' is not a number (expected the x coordinate of joint J0)"),
    ("M[J[R, P[inf, 0], L[a]]]", 1, 10,
     "'inf' is not a number (expected the x coordinate of joint J0)"),
    ("M[J[R, P[1e999, 0], L[a]]]", 1, 10,
     "'1e999' is out of range (expected the x coordinate of joint J0)"),
    ("M[J[RP, A[x], P[0,0], L[a, b]]]", 1, 11,
     "'x' is not a number (expected the slot angle of joint J0 in degrees)"),
    ("M[J[R, P[0, ], L[a]]]", 1, 13, "expected the y coordinate of joint J0, got ']'"),
    ("M[J[R, P[0,0] Q, L[a]]]", 1, 15, "expected ',' after the point of joint J0, got 'Q'"),
    ("M[J[R, Q[0,0], L[a]]]", 1, 8, "expected 'color[' or 'P[' in joint J0, got 'Q'"),
    ("M[J[RP, Q[0,0], L[a]]]", 1, 9, "expected 'A[', 'color[' or 'P[' in joint J0, got 'Q'"),
    ("M[J[RP, A[5], color[red], Q[0,0], L[a]]]", 1, 27, "expected 'P[' in joint J0, got 'Q'"),
    ("M[J[R P[0,0], L[a]]]", 1, 7, "expected ',' after the type of joint J0, got 'P'"),
    ("M[J[R, color[red] P[0,0], L[a]]]", 1, 19,
     "expected ',' after the color of joint J0, got 'P'"),
    ("M[J[R, color[(1,2)], P[0,0], L[a]]]", 1, 18,
     "expected ',' between the red, green and blue of joint J0's color, got ')'"),
    ("M[J[R, color[(1,2,300)], P[0,0], L[a]]]", 1, 19,
     "the color of joint J0 has 300: red, green and blue go from 0 to 255"),
    ("M[J[R, color[], P[0,0], L[a]]]", 1, 14,
     "expected a color name or '(r, g, b)' for joint J0, got ']'"),
    ("M[J[R, P[0,0], L[a], 3]]", 1, 20, "expected ']' to close joint J0, got ','"),
    ("M[J[R, P[0,0], L[a]] J[R, P[0,0], L[a]]]", 1, 22,
     "expected ',' or ']' after joint J0, got 'J'"),
    ("M[J[R, P[0,0], L[a]], K[R]]", 1, 23, "expected a joint 'J[' or ']', got 'K'"),
    ("M[J [R, P[0,0], L[a]]]", 1, 3, "expected a joint 'J[', got 'J'"),
    ("M[J[R, P[0,0], L[a]]]\n\n  trailing", 3, 3,
     "expected the end of the text after the mechanism's closing ']', got 'trailing'"),
    ("M[J[R, P[0,0], L[a]]]]", 1, 22,
     "expected the end of the text after the mechanism's closing ']', got ']'"),
    ("M[J[R, P[0,0], L[a", 1, 19,
     "expected ',' or ']' after link 'a' of joint J0, got the end of the text"),
    ("M[J[R, P[0,0], L[a]]", 1, 21, "expected ',' or ']' after joint J0, got the end of the "
                                    "text"),
])
def test_parse_errors_name_line_column_and_what_was_expected(text, line, column, what):
    e = error(text)
    assert (e.line, e.column, e.what) == (line, column, what)
    assert str(e) == f"line {line}, column {column}: {what}"


def test_the_error_is_a_value_error_and_a_file_format_error():
    e = error("M[]")
    assert isinstance(e, ValueError) and isinstance(e, FileFormatError)
    assert e.exit_code == 1 and e.message == e.what


def test_text_that_is_not_a_string_is_an_error():
    with pytest.raises(PyslvsError, match=r"^line 1, column 1: the expression must be text, "
                                          r"not bytes$"):
        parse(b"M[]")


def test_p_joint_message():
    e = description_error("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]],\n"
                          "  J[R, P[2,2], L[L2, L3]], J[P, A[0], P[3,0], L[ground, L3]]]")
    assert str(e) == ("line 2, column 28: joint J3 is a P joint (a slider that keeps its "
                      "angle); DAMES builds RP sliders and pins only: write RP if the "
                      "attached link may turn")


def test_a_link_of_one_point_without_a_slider_is_refused_at_that_point():
    e = description_error("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1]],\n"
                          "  J[R, P[5,5], L[L9]]]")
    assert str(e) == ("line 2, column 3: link L9 has the single point J2 and no slider: it "
                      "makes no rigid body (a tracer point needs a link of two or more "
                      "points)")


def test_a_slider_with_only_its_slot_link_is_refused():
    e = description_error("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], "
                          "J[R, P[2,1], L[L2, ground]], J[RP, A[0], P[3,0], L[ground]]]")
    assert str(e) == ("line 1, column 86: joint J3 is a slider on 'ground' with no link "
                      "attached: list the attached link(s) after the slot link")


def test_a_slot_on_a_link_with_no_point_of_its_own_is_refused():
    e = description_error("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], "
                          "J[R, P[2,1], L[L2, ground]], J[RP, A[0], P[3,0], L[L9, L2]]]")
    assert str(e) == ("line 1, column 86: joint J3 slides on link L9, which has no point of "
                      "its own: the slot's angle is measured from the line of the link's "
                      "first two points")


def test_a_slot_on_a_link_whose_first_two_points_coincide_is_refused():
    e = description_error("M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], "
                          "J[R, P[1,1], L[L2, ground]], J[RP, A[0], P[3,0], L[L2, L1]]]")
    assert str(e) == ("line 1, column 86: joint J3 slides on link L2, whose first two points "
                      "J1 and J2 coincide: the slot's angle has no line to be measured from")


@pytest.mark.parametrize("text", [
    "M[J[R, P[0,0], L[ground, L1]]", "M[J[R, P[0,0], L[ground, L1]]]]", "M[J[R", "M[J[RP, A[",
    "M[J[R, color[(", "M[J[R, color[(1", "M[J[R, P[", "M[J[R, P[1", "M[J[R, P[1,", "#[", "#[\n",
    "M[J[R, P[0,0], L[ground, L1]], J", "\x00", "M[J[R, P[0,0], L[é]]]", "M[J[R, P[0,0], L[1a]]]",
    "M[J[R, P[--1,0], L[a]]]", "M[J[R, P[1e,0], L[a]]]", "M[J[R, P[1_0,0], L[a]]]",
])
def test_broken_text_raises_only_pyslvs_errors(text):
    with pytest.raises(PyslvsError) as caught:
        parse(text)
    e = caught.value
    assert e.line >= 1 and e.column >= 1 and str(e).startswith(f"line {e.line}, column ")


@pytest.mark.parametrize("tail", [" #[ never closed: a line comment", " #[ x #] ]  ] ]",
                                  "#[\n ] \n #] ] # the rest of the closing line"])
def test_block_comments_end_at_the_first_close_and_take_the_rest_of_its_line(tail):
    assert len(parse("M[J[R, P[0,0], L[a]]]" + tail)) == 1


def test_every_prefix_of_an_example_raises_a_pyslvs_error():
    """Cut anywhere, an expression is an error with a place, never another traceback."""
    for n in range(len(CRANK_SLIDER_RP)):
        with pytest.raises(PyslvsError):
            parse(CRANK_SLIDER_RP[:n])


def test_angles_are_read_as_written():
    d = to_description(parse(
        "M[J[R, P[0,0], L[ground, L1]], J[R, P[1,1], L[L1, L2]], "
        "J[RP, A[405.5], P[3,0], L[ground, L2]]]"))
    assert d["sliders"][0]["angle"] == 405.5   # on ground: A as written
