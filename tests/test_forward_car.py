"""Thesis Example 3 (car on a rough road) against an independent two-degree-of-freedom model.

The reference is written here from scratch: body pitch theta and the spring lengths
s1 = phi6, s2 = phi7; the rear wheel A moves on the road at x = 550 t - 108, the front
wheel E = A + (s1 - s2) n + 108 e must stay on the road (one rheonomic constraint with a
Lagrange multiplier), and Lagrange's equations come from sympy.  The springs and
dampers are generalized forces on s1 and s2.
"""
import numpy as np
import pytest
import sympy as sy
from scipy.integrate import solve_ivp

from dames_core import api

EX3 = "examples/ex3-car-rough-road.dames"
M, I, G, K, CD = 647.67, 12000.0, 386.0, 32500.0, 1000.0
T_REAR = 108.0 / 550.0          # the rear wheel reaches the start of the curve
FLAT_USCONS = """ntc=3
nsc=0
if(nst=2)
goto 10
endif
tc(1)=550.*tm-108.-ti(1)
ptc(1,1)=-1.
pttc(1)=550.
tc(2)=-ti(2)
ptc(2,2)=-1.
tc(3)=-ti(5)
ptc(3,5)=-1.
10:
return
"""


def _reference_rhs(rear_on_curve: bool):
    """z = (s1, s2, theta): M zdd + h = Q + G^T lam, G zdd = -gamma, lambdified."""
    t = sy.Symbol("t")
    z = sy.symbols("s1 s2 th")
    zd = sy.symbols("s1d s2d thd")
    s1, s2, th = z
    c = 2 * sy.pi / 360
    road = lambda x: 6 * (1 - sy.cos(c * x))  # noqa: E731
    xa = 550 * t - 108
    A = sy.Matrix([xa, road(xa) if rear_on_curve else 0])
    e = sy.Matrix([sy.cos(th), sy.sin(th)])
    n = sy.Matrix([-sy.sin(th), sy.cos(th)])
    C = A + s1 * n + 54 * e
    E = A + (s1 - s2) * n + 108 * e
    q = sy.Matrix(z)
    qd = sy.Matrix(zd)

    def ddt(expr):
        return (sy.Matrix([expr]).jacobian(q) * qd)[0] + sy.diff(expr, t)

    Cd = C.jacobian(q) * qd + sy.diff(C, t)
    T = sy.Rational(1, 2) * M * (Cd.T * Cd)[0] + sy.Rational(1, 2) * I * zd[2] ** 2
    V = M * G * C[1]
    L = T - V
    dL_dqd = sy.Matrix([sy.diff(L, v) for v in zd])
    Mmat = dL_dqd.jacobian(qd)
    h = sy.Matrix([ddt(dL_dqd[i]) - sy.diff(L, z[i]) for i in range(3)])   # with zdd = 0
    Q = sy.Matrix([K * (20 - s1) - CD * zd[0], K * (20 - s2) - CD * zd[1], 0])
    g = E[1] - road(E[0])
    Gm = sy.Matrix([g]).jacobian(q)
    gamma = ddt(ddt(g))                                                      # with zdd = 0
    f = sy.lambdify((t, z, zd), [Mmat, h, Q, Gm, gamma], "numpy")

    def rhs(tt, y):
        Mm, hh, QQ, GG, gg = (np.array(a, dtype=float) for a in f(tt, y[:3], y[3:]))
        aug = np.zeros((4, 4))
        aug[:3, :3], aug[:3, 3], aug[3, :3] = Mm, -GG.ravel(), GG.ravel()
        sol = np.linalg.solve(aug, np.concatenate([(QQ - hh).ravel(), -gg.ravel()]))
        return np.concatenate([y[3:], sol[:3]])
    return rhs


def reference(times, y0):
    """The reference motion at ``times``, the road switching at T_REAR exactly."""
    out = []
    t0, y = 0.0, np.array(y0, float)
    for t1, curve in ((T_REAR, False), (times[-1], True)):
        sel = times[(times >= t0) & (times <= t1)]
        sol = solve_ivp(_reference_rhs(curve), (t0, t1), y, method="DOP853", rtol=1e-12,
                        atol=1e-12, dense_output=True)
        out += [sol.sol(s) for s in sel if not out or s > t0]
        t0, y = t1, sol.y[:, -1]
    return np.array(out)


@pytest.fixture(scope="module")
def car():
    m = api.load(EX3)
    m.char.tt = 0.35
    return m


@pytest.fixture(scope="module")
def run_reduced(car):
    return api.run(car, rtol=1e-10, atol=1e-10)


def test_motion_matches_the_independent_lagrange_model(run_reduced):
    r = run_reduced
    ref = reference(r.t, [r.q[0, 5], r.q[0, 6], r.q[0, 2], 0.0, 0.0, r.qd[0, 2]])
    assert ref.shape[0] == r.n
    assert np.abs(r.q[:, [5, 6, 2]] - ref[:, :3]).max() < 1e-6
    assert np.abs(r.qd[:, [5, 6, 2]] - ref[:, 3:]).max() < 1e-4


def test_wheels_meet_the_curve_at_zero_and_at_108_over_550(run_reduced):
    r = run_reduced
    front, rear = r.q[:, 4], r.q[:, 1]
    assert front[0] == pytest.approx(0.0, abs=1e-12) and np.all(front[1:] > 0)
    assert np.abs(rear[r.t <= T_REAR]).max() < 1e-12
    assert np.all(rear[r.t > T_REAR + 1e-9] > 1e-12)
    # the rear road height follows the curve from 108/550 s on
    x = r.q[:, 0]
    on = r.t > T_REAR
    assert np.allclose(rear[on], 6 * (1 - np.cos(2 * np.pi / 360 * x[on])), atol=1e-10)


def test_outputs_joint5_path_spring_forces_and_constraints(run_reduced, car):
    r = run_reduced
    j5 = r.joint_numbers.index(5)
    path = r.joint_pos[:, j5]
    assert np.all(np.isfinite(path)) and path[0, 0] == pytest.approx(-54.0, abs=1e-9)
    assert r.info["max_constraint_residual"] < 1e-9
    # fpc are the spring + damper laws at every output step
    law = K * (20 - r.q[:, [5, 6]]) - CD * r.qd[:, [5, 6]]
    assert np.allclose(r.extras["drives"], law, rtol=1e-12, atol=1e-9)
    # the axial forces of the spring struts 3 and 8 (thesis Figures 23, 24): compression
    assert r.extra_labels["axial_drive_loads"] == ["N e3 (phi6)", "N e8 (phi7)"]
    assert np.allclose(r.extras["axial_drive_loads"], -law, rtol=1e-12, atol=1e-9)
    assert r.X.shape == (r.n, 9) and np.all(np.isfinite(r.X))
    assert r.element_loads.shape == (r.n, 8, 6)


def test_starts_in_equilibrium_and_stays_at_rest_on_a_flat_road(car):
    m = car.copy()
    m.code.uscons = FLAT_USCONS
    m.char.tt, m.char.dt = 1.0, 0.05
    r = api.run(m)
    assert np.abs(r.q[:, 5] - r.q[0, 5]).max() < 1e-4
    assert np.abs(r.q[:, 6] - r.q[0, 6]).max() < 1e-4
    assert np.abs(r.q[:, 2]).max() < 1e-9
    # the printed 16.1538 is the static sag 20 - m g / (2 K) to its rounding
    assert r.q[0, 5] == pytest.approx(20 - M * G / (2 * K), abs=5e-5)


def test_thesis_formulation_depends_on_the_strut_stiffness(car, run_reduced):
    """The struts are rigidly joined to the body: with the primary freedoms held the
    structure is statically indeterminate, so the element loads at freedoms 7 and 8
    (eq. 37) are not the generalized forces, and the motion depends on EI."""
    m = car.copy()
    m.char.tt = 0.15
    m.char.dt = 0.05
    a = api.run(m, formulation="thesis", rtol=1e-9, atol=1e-9)
    stiff = m.copy()
    for ne in (3, 8):
        stiff.element(ne).ami = 100.0
    b = api.run(stiff, formulation="thesis", rtol=1e-9, atol=1e-9)
    red = run_reduced
    k = [int(np.argmin(np.abs(red.t - s))) for s in a.t]
    # in the thesis formulation the element loads at the primary freedoms are fpc exactly
    assert np.allclose(a.extras["primary_loads"], a.extras["drives"], rtol=1e-9, atol=1e-6)
    assert np.abs(a.qdd[1:, 5] - b.qdd[1:, 5]).max() > 1.0
    assert np.abs(a.q[1:, 5] - red.q[k[1:], 5]).max() > 1e-4
    # the reduced motion does not depend on the stiffness at all
    r2 = api.run(stiff.copy(), rtol=1e-10, atol=1e-10)
    assert np.abs(r2.q[:, 5] - red.q[k, 5]).max() < 1e-8
