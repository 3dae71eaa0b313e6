"""The inverted slider-crank of thesis Figure 3 (examples/inverted-slider-crank.dat):
driving torque with variable masses against an independent Newton-Euler calculation."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from dames_core import api
from dames_core.geometry import Geometry
from dames_core.inertia import MassModel

from conftest import EXAMPLES
from checks import assert_results_equilibrium

G, R_CRANK, O4, LINK, RHO, M_BLOCK = 9.81, 0.1, (0.3, 0.0), 0.6, 2.0, 0.5


def independent_torque(times):
    """Closed-form kinematics (sympy) and the virtual power of the lumped loads.

    The link is one rigid body: under a virtual motion its *material* points at the
    midpoints move with psi' k x (r - O4), while the lumped masses are accelerated
    with the midpoints' geometric accelerations (the thesis's lumping).  The block
    moves with the crank pin B.
    """
    t = sp.Symbol("t")
    p1 = 1 + 6 * t + 3 * t ** 2
    B = sp.Matrix([R_CRANK * sp.cos(p1), R_CRANK * sp.sin(p1)])
    o4 = sp.Matrix(O4)
    s = sp.sqrt(((B - o4).T * (B - o4))[0])           # |O4 B|
    u = (B - o4) / s
    psi = sp.atan2(u[1], u[0])
    mid1 = o4 + s / 2 * u
    mid2 = B + (LINK - s) / 2 * u
    m1, m2 = RHO * s, RHO * (LINK - s)
    I1, I2 = m1 * s ** 2 / 12, m2 * (LINK - s) ** 2 / 12
    f = sp.lambdify(t, [B.diff(t), B.diff(t, 2), mid1, mid1.diff(t, 2), mid2,
                        mid2.diff(t, 2), psi.diff(t), psi.diff(t, 2), p1.diff(t), m1, m2,
                        I1, I2, mid1.diff(t), mid2.diff(t)], "numpy")
    out, naive = [], []
    gy = np.array([0.0, G])
    for tk in times:
        vB, aB, r1, a1, r2, a2, w, al, w1, m1k, m2k, I1k, I2k, v1, v2 = (
            np.asarray(x, float).ravel() for x in f(tk))
        w, al, w1 = w[0], al[0], w1[0]
        m1k, m2k, Ik = m1k[0], m2k[0], I1k[0] + I2k[0]
        rot = lambda r: w * np.array([-(r[1] - O4[1]), r[0] - O4[0]])  # noqa: E731
        power = (M_BLOCK * (aB + gy) @ vB + m1k * (a1 + gy) @ rot(r1)
                 + m2k * (a2 + gy) @ rot(r2) + Ik * al * w)
        out.append(power / w1)
        wrong = (M_BLOCK * (aB + gy) @ vB + m1k * (a1 + gy) @ v1 + m2k * (a2 + gy) @ v2
                 + Ik * al * w)
        naive.append(wrong / w1)
    return np.array(out), np.array(naive), f


@pytest.fixture(scope="module")
def solved():
    model = api.load(EXAMPLES / "inverted-slider-crank.dat")
    res = api.run(model)
    return (model, res) + independent_torque(res.t)


def test_inverted_slider_crank_torque_with_variable_masses(solved):
    model, res, torque, naive, _ = solved
    assert res.n == 51 and not res.partial
    got = res.extras["driving_loads"][:, 0]
    scale = np.abs(torque).max()
    assert np.abs(got - torque).max() <= 1e-8 * scale
    # the geometric (sliding) velocity of the midpoints would be wrong by far more
    assert np.abs(naive - torque).max() > 1e-3 * scale
    # the variable masses really vary, and are re-evaluated at every step
    mm = MassModel(model, Geometry(model))
    m3 = np.array([mm.masses(q)[0][2] for q in res.q])
    assert np.allclose(m3, RHO * (res.q[:, 2] + res.q[:, 3]), rtol=1e-12)
    assert np.ptp(m3) > 0.05 * m3.max()
    assert_results_equilibrium(model, res)


def test_inverted_slider_crank_slider_transmits_only_normal_force(solved):
    """The block slides: the crank's own x' at B carries only the block's own load."""
    _, res, _, _, f = solved
    for i, tk in enumerate(res.t[::10]):
        vB, aB = (np.asarray(x, float).ravel() for x in f(tk)[:2])
        psi = res.q[10 * i, 1]
        along = np.array([np.cos(psi), np.sin(psi)])
        # load on the crank at its x' freedom 2 = the block's d'Alembert force and weight
        expect = -M_BLOCK * (aB + [0, G]) @ along
        assert np.isclose(res.element_loads[10 * i, 0, 4], expect, rtol=1e-9, atol=1e-12)
