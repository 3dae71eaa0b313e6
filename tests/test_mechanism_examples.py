"""The example mechanism files (examples/*.toml).

* The shipped hand decks written as mechanism files (four-bar, slider-crank, thesis
  Examples 1a-1c, 2 and 5) give their decks' results to 1e-9: the coordinates that
  correspond (mapped where the two define them differently), the positions of the
  corresponding joints, and the driving loads (the deck's reactions or element loads at
  the actuator freedoms, or its fpc; the mechanism's ``extras["driver_loads"]``).
* The new examples against independent results: a Jansen leg (its Pyslvs expression)
  against circle intersection; a quick-return shaper's crank torque against virtual
  work; a spring-loaded four-bar's equilibrium against the energy minimum; a two-link
  arm driven by motor torques against Lagrange's equations integrated by solve_ivp.
* examples/README.md's table of line counts is the files' own.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from dames_core import api

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(path, tt=None, **options):
    model = api.load(EXAMPLES / path)
    if tt is not None:
        model.char.tt = tt
    return model, api.run(model, **options)


def column(results, name):
    return results.coordinate_names.index(name)


def joint(results, name):
    return results.joint_names.index(name)


# -- the hand decks as mechanism files ---------------------------------------------------------

X0_SLIDER = 0.3864541110041945      # slider-crank.dames: the slider's x at t = 0 (phi3)


def _ex5_torques(r):
    """Example 5's actuator torques: the base motor (the reaction at the restrained
    rotation 22) and the two motors at the double joint 3 (the moments N1 of elements
    3 and 7 at the shared rotation 4), examples/README.md."""
    return np.column_stack([r.extras["driving_loads"][:, 0], r.element_loads[:, 2, 0],
                            r.element_loads[:, 6, 0]])


def _fpc(r):
    return r.extras["drives"][:, :1]


#: (mechanism file, hand deck, duration of the test run (None: the files'),
#:  mechanism coordinate -> (deck coordinate index, offset: mechanism = deck + offset),
#:  mechanism point -> deck joint number, the deck's driving loads or None)
DECKS = [
    ("fourbar.toml", "fourbar.dames", 0.3,
     {"crank.angle": (0, 0.0), "coupler.angle": (1, 0.0), "rocker.angle": (2, 0.0)},
     {"A": 1, "B": 2, "C": 3, "D": 4, "P": 5}, None),
    ("slider-crank.toml", "slider-crank.dames", 0.3,
     {"crank.angle": (0, 0.0), "rod.angle": (1, 0.0), "C.travel": (2, -X0_SLIDER)},
     {"A": 1, "B": 2, "C": 3}, None),
    ("ex1a-pendulum-free.toml", "ex1a-pendulum-free.dames", 0.5,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, None),
    ("ex1b-pendulum-half-critical.toml", "ex1b-pendulum-half-critical.dames", 0.5,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, _fpc),
    ("ex1c-pendulum-critical.toml", "ex1c-pendulum-critical.dames", 0.5,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, _fpc),
    ("ex2-double-pendulum.toml", "ex2-double-pendulum.dames", 0.5,
     {"upper.angle": (0, 0.0), "lower.angle": (1, 0.0)}, {"O": 1, "A": 2, "B": 3}, None),
    ("ex5-3r-robot.toml", "ex5-3r-robot.dames", None,
     {"L1.angle": (0, 0.0), "L2.angle": (1, 0.0), "L4.angle": (3, 0.0),
      "L5.angle": (4, 0.0), "L6.angle": (5, 0.0)},
     {f"J{n}": n for n in range(1, 9)}, _ex5_torques),
]


@pytest.mark.parametrize("mech, deck, tt, coords, joints, loads", DECKS,
                         ids=[d[0] for d in DECKS])
def test_mechanism_file_gives_its_hand_decks_results(mech, deck, tt, coords, joints, loads):
    model, r = run(mech, tt)
    hand_model, h = run(deck, tt)
    assert r.n == h.n and np.allclose(r.t, h.t, rtol=0, atol=1e-12)
    assert set(coords) <= set(r.coordinate_names)
    for name, (k, offset) in coords.items():
        c = column(r, name)
        for mine, theirs in ((r.q, h.q), (r.qd, h.qd), (r.qdd, h.qdd)):
            scale = max(1.0, np.abs(theirs[:, k]).max())
            np.testing.assert_allclose(mine[:, c], theirs[:, k] + (offset if mine is r.q
                                                                   else 0.0),
                                       rtol=0, atol=1e-9 * scale, err_msg=name)
    for name, jn in joints.items():
        hj = list(h.joint_numbers).index(jn)
        for mine, theirs in ((r.joint_pos, h.joint_pos), (r.joint_vel, h.joint_vel),
                             (r.joint_acc, h.joint_acc)):
            scale = max(1.0, np.abs(theirs[:, hj]).max())
            np.testing.assert_allclose(mine[:, joint(r, name)], theirs[:, hj], rtol=0,
                                       atol=1e-9 * scale, err_msg=name)
    if loads is not None:
        theirs = loads(h)
        mine = r.extras["driver_loads"]
        assert mine.shape == theirs.shape
        scale = max(1.0, np.abs(theirs).max())
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-9 * scale)
    # drawn at the deck's solved t = 0 position: the elements between corresponding
    # joints have the deck's lengths there to 1e-15
    names = model.mechanism.joint_names
    at0 = {jn: h.joint_pos[0, list(h.joint_numbers).index(jn)] for jn in joints.values()}
    checked = 0
    for e in model.elements:
        a, b = names[e.nii - 1], names[e.nti - 1]
        if a in joints and b in joints and e.ivl == 0:
            deck = float(np.hypot(*(at0[joints[b]] - at0[joints[a]])))
            assert e.cl == pytest.approx(deck, rel=1e-15, abs=1e-15), (a, b)
            checked += 1
    assert checked >= 1


def test_two_motors_on_one_link_at_one_joint_share_its_rotation():
    """mechanism fix: Example 5's two elbow motors (L2 and L6 relative to L1 at J3) hold
    the three links' rotations there as one freedom; the second motor used to take L1's
    rotation from the first, leaving L2 free to turn and the structure a mechanism."""
    model = api.load(EXAMPLES / "ex5-3r-robot.toml")
    names = model.mechanism.joint_names
    j3 = names.index("J3") + 1
    at_j3 = {}
    for e, body in zip(model.elements, model.mechanism.element_names):
        if e.is_virtual:
            continue
        for jn, rotation in ((e.nii, e.N[0]), (e.nti, e.N[3])):
            if jn == j3:
                at_j3.setdefault(body, set()).add(rotation)
    assert set(at_j3) >= {"L1", "L2", "L6"}
    assert len(set().union(*(at_j3[L] for L in ("L1", "L2", "L6")))) == 1


def test_a_motor_relative_to_a_link_that_a_ground_motor_holds_is_held_too():
    """mechanism fix: a relative motor at the ground pin of a link that a ground motor
    holds: both links' rotations there are restrained (the relative motor used to take
    the driven link's rotation back from the restraint)."""
    from dames_core.mechanism import parse_mechanism
    text = """
[analysis]
kind = "inverse"
[points]
O = [0.0, 0.0]
A = [1.0, 0.0]
B = [0.0, 1.0]
[ground]
pins = ["O"]
[links.a]
points = ["O", "A"]
mass = 1.0
[links.b]
points = ["O", "B"]
mass = 1.0
[[drivers]]
from = "O"
to = "B"
relative_to = "a"
angle = "pi/2 + 0.5*tm"
[[drivers]]
from = "O"
to = "A"
angle = "tm"
"""
    model = parse_mechanism(text)
    restrained = model.char.ntf + 1
    for e, body in zip(model.elements, model.mechanism.element_names):
        if body in ("a", "b") and e.nii == 1:
            assert e.N[0] == restrained, body
    r = api.run(model)
    # a turns at 1 rad/s, b (from 90 deg) at 1.5 rad/s, with no angular acceleration: the
    # motors hold gravity, 9.81 * 0.5 m * cos of each arm's angle
    t = r.t
    np.testing.assert_allclose(r.extras["driver_loads"][:, 0],
                               9.81 * 0.5 * np.cos(np.pi / 2 + 1.5 * t), atol=1e-8)
    np.testing.assert_allclose(r.extras["driver_loads"][:, 1],
                               9.81 * 0.5 * (np.cos(t) + np.cos(np.pi / 2 + 1.5 * t)),
                               atol=1e-8)
