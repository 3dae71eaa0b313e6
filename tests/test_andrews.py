"""Andrews' squeezing mechanism (examples/andrews-squeezer.toml) against the IVP test
set's problem "andrews" (Mazzia et al.; Hairer & Wanner, Solving ODEs II, VII.7): the
file is the test set's geometry and masses, its accelerations at rest are the test set's
consistent initial ones, and its seven angles at t = 0.03 s are the published reference
solution (bench/closed_loop.py holds the reference and the map of the link directions to
the test set's angles; bench case 11 times the run)."""
import math
import tomllib

import numpy as np
import pytest

from bench import closed_loop
from dames_core import api

#: the test set's parameters (m, kg m^2)
P = dict(xa=-.06934, ya=-.00227, xb=-0.03635, yb=.03273, xc=.014, yc=.072,
         d=28e-3, da=115e-4, e=2e-2, ea=1421e-5, rr=7e-3, ra=92e-5, l0=7785e-5,
         ss=35e-3, sa=1874e-5, sb=1043e-5, sc=18e-3, sd=2e-2, ta=2308e-5, tb=916e-5,
         u=4e-2, ua=1228e-5, ub=449e-5, zf=2e-2, zt=4e-2, fa=1421e-5)
MASS = dict(crank=(.04325, 2.194e-6), rod=(.00365, 4.410e-7), plate=(.02373, 5.255e-6),
            rod4=(.00706, 5.667e-7), plate5=(.07050, 1.169e-5), rod6=(.00706, 5.667e-7),
            plate7=(.05498, 1.912e-5))
#: the test set's consistent initial angles (beta .. epsilon) and accelerations
Q0 = [-0.0617138900142764496358948458001, 0.0, 0.455279819163070380255912382449,
      0.222668390165885884674473185609, 0.487364979543842550225598953530,
      -0.222668390165885884674473185609, 1.23054744454982119249735015568]
QDD0 = [14222.4439199541138705911625887, -10666.8329399655854029433719415, 0, 0, 0, 0, 0]


def _file():
    with open(closed_loop.ANDREWS, "rb") as f:
        return tomllib.load(f)


def test_the_file_is_the_test_sets_mechanism():
    data = _file()
    pt = {k: np.array(v) for k, v in data["points"].items()}

    def dist(a, b):
        return float(np.hypot(*(pt[a] - pt[b])))
    assert pt["O"].tolist() == [0, 0]
    for name, x, y in (("A", "xa", "ya"), ("B", "xb", "yb"), ("C", "xc", "yc")):
        assert pt[name].tolist() == [P[x], P[y]]
    for (a, b), length in {("O", "F"): "rr", ("F", "E"): "d", ("B", "E"): "ss",
                           ("A", "D"): "zt", ("D", "E"): "e", ("A", "H"): "u",
                           ("H", "E"): "zf"}.items():
        assert dist(a, b) == pytest.approx(P[length], rel=1e-14), (a, b)
    # the spring's end S on the plate: sd along e(gamma), sc along e(gamma - pi/2) from B
    g = Q0[2]
    s = pt["B"] + P["sd"] * np.array([math.cos(g), math.sin(g)]) \
        + P["sc"] * np.array([math.sin(g), -math.cos(g)])
    np.testing.assert_allclose(pt["S"], s, rtol=0, atol=1e-17)
    assert data["springs"] == [dict(between=["S", "C"], k=4530.0, length=P["l0"])]
    assert data["drivers"][0]["torque"] == "0.033" and data["gravity"] == 0
    # the centres of mass at the test set's distances (no gravity: only they matter)
    com = {k: np.array(v["com"]) for k, v in data["links"].items()}
    for link, point, r in (("crank", "O", P["ra"]), ("rod", "F", P["da"]),
                           ("plate", "B", math.hypot(P["sa"], P["sb"])),
                           ("rod4", "D", P["e"] - P["ea"]),
                           ("plate5", "A", math.hypot(P["ta"], P["tb"])),
                           ("rod6", "H", P["zf"] - P["fa"]),
                           ("plate7", "A", math.hypot(P["ua"], P["ub"]))):
        assert float(np.hypot(*(com[link] - pt[point]))) == pytest.approx(r, rel=1e-13), link
    assert {k: (v["mass"], v["inertia"]) for k, v in data["links"].items()} == MASS


def test_at_rest_the_accelerations_are_the_test_sets_consistent_ones():
    model = api.load(closed_loop.ANDREWS)
    model.char.tt = model.char.dt = 1e-6
    res = api.run(model)
    np.testing.assert_allclose(closed_loop.andrews_angles(res.q[0]), Q0, rtol=0, atol=1e-13)
    # (the angles' second derivatives: linear in the coordinates' by the map)
    qdd = closed_loop.andrews_angles(res.qdd[0]) - closed_loop.andrews_angles(np.zeros(7))
    np.testing.assert_allclose(qdd, QDD0, rtol=0, atol=1e-8 * abs(QDD0[0]))


def test_the_angles_at_three_hundredths_are_the_published_reference():
    model = closed_loop.andrews_model()
    err, *_ = closed_loop.andrews_simulate(model, 1e-9)
    # 1.4e-8 rad at rtol = atol = 1e-9 (1.4e-9 at 1e-11: the reference's own digits are
    # PSIDE's at 1e-14)
    assert err < 1e-7
