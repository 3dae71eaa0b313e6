"""Forward dynamics of thesis Examples 1 and 2 against closed forms and Lagrange's equations."""
import numpy as np
import pytest
import sympy as sy
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicHermiteSpline
from scipy.special import ellipk

from dames_core import api
from dames_core.errors import AnalysisFailure, Cancelled, ModelError, UsageError

EX = "examples/"
G1, L1 = 9.81, 1.0
DOWN = -np.pi / 2


def pendulum(name="ex1a-pendulum-free", tt=None, dt=None):
    m = api.load(EX + name + ".dames")
    if tt:
        m.char.tt = tt
    if dt:
        m.char.dt = dt
    return m


def crossings(r, k=0, level=DOWN):
    """Times where phi_k passes ``level``, from the cubic Hermite spline of (q, qd)."""
    spline = CubicHermiteSpline(r.t, r.q[:, k], r.qd[:, k])
    return np.array([x for x in spline.solve(level, extrapolate=False)])


def exact_period(theta0):
    return 4 * np.sqrt(L1 / G1) * ellipk(np.sin(theta0 / 2) ** 2)


def test_pendulum_period_is_the_elliptic_integral_period_adaptive():
    r = api.run(pendulum(tt=2.2, dt=0.01))
    c = crossings(r)
    period = 2 * (c[1] - c[0])
    assert period == pytest.approx(exact_period(-1.4 - DOWN), rel=1e-6)


def test_pendulum_thesis_integrator_is_as_accurate_as_the_thesis():
    r = api.run(pendulum(tt=2.2), integrator="thesis")
    c = crossings(r)
    period = 2 * (c[1] - c[0])
    exact = exact_period(-1.4 - DOWN)
    # the thesis read 2.01 s off its plot (exact 2.0099 s here): half a unit of 0.01
    assert abs(period - exact) < 0.005
    assert round(period, 2) == 2.01


def test_half_critical_damping_period_and_decay():
    r = api.run(pendulum("ex1b-pendulum-half-critical"))
    c = crossings(r)
    w = np.sqrt(G1 / L1)
    zeta = 0.5 * 6.264184 / (2 * w)
    damped = 2 * np.pi / (w * np.sqrt(1 - zeta ** 2))
    assert 2 * (c[1] - c[0]) == pytest.approx(damped, rel=2e-3)
    assert 2 * (c[1] - c[0]) == pytest.approx(2.32, abs=0.01)      # the thesis's value
    # -C*tiv(1) resists: every swing is smaller, by exp(-zeta w T_d / 2) per half cycle
    spline = CubicHermiteSpline(r.t, r.q[:, 0] - DOWN, r.qd[:, 0])
    turns = spline.derivative().solve(0.0, extrapolate=False)
    amp = np.abs(spline(turns[turns > 0.01]))
    assert np.all(np.diff(amp) < 0)
    assert amp[1] / amp[0] == pytest.approx(np.exp(-zeta * w * damped / 2), rel=2e-2)


def test_critical_damping_does_not_oscillate():
    r = api.run(pendulum("ex1c-pendulum-critical"))
    x = r.q[:, 0] - DOWN
    assert np.all(x > 0) and np.all(np.diff(x) <= 0)
    w = np.sqrt(G1 / L1)
    x0 = x[0]
    linear = x0 * (1 + w * r.t) * np.exp(-w * r.t)   # small-angle closed form
    assert np.abs(x - linear).max() < 2e-3 * x0


def test_thesis_damping_sign_would_pump_energy():
    m = pendulum("ex1b-pendulum-half-critical", tt=1.0, dt=0.05)
    m.code.drive = "fpc(1)=0.5*6.264184*tiv(1)\nreturn\n"    # the thesis's printed sign
    r = api.run(m)
    e = r.extras["energy"]
    assert e[-1, 0] + e[-1, 1] > e[0, 0] + e[0, 1]             # it grows: negative damping


def lagrange_double_pendulum():
    """Lagrange's equations of the double pendulum (absolute angles from +x), by sympy."""
    p1, p2, w1, w2 = sy.symbols("p1 p2 w1 w2")
    m1 = m2 = 1.0
    g, L = 9.8, 1.0
    x1, y1 = L * sy.cos(p1), L * sy.sin(p1)
    x2, y2 = x1 + L * sy.cos(p2), y1 + L * sy.sin(p2)
    q, qd = sy.Matrix([p1, p2]), sy.Matrix([w1, w2])
    vel = lambda e: (sy.Matrix([e]).jacobian(q) * qd)[0]  # noqa: E731
    T = (m1 * (vel(x1) ** 2 + vel(y1) ** 2) + m2 * (vel(x2) ** 2 + vel(y2) ** 2)) / 2
    Lag = T - g * (m1 * y1 + m2 * y2)
    p = sy.Matrix([sy.diff(Lag, v) for v in qd])
    Mm = p.jacobian(qd)
    rest = p.jacobian(q) * qd - sy.Matrix([sy.diff(Lag, v) for v in q])
    f = sy.lambdify((p1, p2, w1, w2), [Mm, rest], "numpy")

    def rhs(t, y):
        Mv, rv = (np.array(a, float) for a in f(*y))
        return np.concatenate([y[2:], np.linalg.solve(Mv, -rv.ravel())])
    return rhs


@pytest.fixture(scope="module")
def double():
    m = api.load(EX + "ex2-double-pendulum.dames")
    m.char.dt = 0.05
    return m


def test_double_pendulum_matches_lagrange_and_the_thesis_formulation(double):
    r = api.run(double)
    ref = solve_ivp(lagrange_double_pendulum(), (0, 3), [-1.0, -0.8, 0, 0], method="DOP853",
                    rtol=1e-12, atol=1e-12, t_eval=r.t)
    assert r.t[-1] == pytest.approx(3.0)
    assert np.abs(r.q - ref.y[:2].T).max() < 1e-6
    th = api.run(double, formulation="thesis")
    assert np.abs(th.q - r.q).max() < 1e-8
    # Examples 1 and 2 are statically determinate with the primaries held: the element
    # loads at freedoms 8 and 7 are fpc = 0 in both formulations
    assert np.abs(r.extras["primary_loads"]).max() < 1e-8


def test_undamped_energy_drift_adaptive(double):
    for m in (pendulum(), double):
        r = api.run(m)
        e = r.extras["energy"]
        assert r.extra_labels["energy"][-1] == "total"
        scale = max(abs(e[0, -1]), e[:, 0].max())
        assert np.abs(e[:, -1] - e[0, -1]).max() / scale < 1e-8
        assert np.allclose(e[:, 0] + e[:, 1], e[:, -1])       # no loads, no constraints


def test_thesis_and_rk4_drift_shrink_with_dt_at_their_orders(double):
    def drift(integrator, dt):
        m = double.copy()
        m.char.dt, m.char.tt = dt, 1.0
        e = api.run(m, integrator=integrator).extras["energy"][:, -1]
        return np.abs(e - e[0]).max()
    thesis = [drift("thesis", dt) for dt in (0.004, 0.002)]
    rk4 = [drift("rk4", dt) for dt in (0.04, 0.02)]
    assert 1.6 < thesis[0] / thesis[1] < 2.4       # first order
    assert rk4[0] / rk4[1] > 12                     # fourth order (energy error ~ dt^4..5)


def test_radau_and_rk4_agree_with_the_default(double):
    m = double.copy()
    m.char.tt = 1.0
    ref = api.run(m)
    rad = api.run(m, method="Radau", rtol=1e-8, atol=1e-10)
    rk4 = api.run(m, integrator="rk4")
    assert np.abs(rad.q - ref.q).max() < 1e-5
    assert np.abs(rk4.q - ref.q).max() < 5e-5      # dt = 0.05: RK4 error ~ dt^4
    assert rad.info["method"] == "Radau" and rk4.info["integrator"] == "rk4"


def test_bad_choices_are_usage_errors(double):
    with pytest.raises(UsageError, match="formulation"):
        api.run(double, formulation="magic")
    with pytest.raises(UsageError, match="integrator"):
        api.run(double, integrator="euler")


def test_massless_primary_fails_with_the_coordinate_named(double):
    m = double.copy()
    m.joint(3).xma = 0.0
    with pytest.raises(AnalysisFailure, match="phi2") as exc:
        api.run(m)
    assert exc.value.partial is not None


def test_thesis_formulation_needs_the_primary_freedom_on_a_listed_element(double):
    m = double.copy()
    m.primaries[1].npf = 8          # element 2 does not carry freedom 8
    with pytest.raises(ModelError, match="freedom 8"):
        api.run(m, formulation="thesis")


def test_cancel_keeps_the_rows_computed(double):
    calls = []
    with pytest.raises(Cancelled) as exc:
        api.run(double, progress=calls.append, cancel=lambda: len(calls) >= 5)
    assert exc.value.partial.n == 5 and exc.value.partial.partial


def test_output_every_keeps_the_structure_of_the_rows_kept(double):
    m = double.copy()
    m.char.tt = 0.5
    full = api.run(m)
    some = api.run(m, output_every=4)
    assert np.allclose(some.t, full.t[[0, 4, 8, 10]])
    assert np.allclose(some.q, full.q[[0, 4, 8, 10]], atol=1e-12)
    assert np.allclose(some.element_loads, full.element_loads[[0, 4, 8, 10]], atol=1e-9)


def test_a_usl_damper_at_the_pivot_equals_the_fpc_damper():
    """usl(4) is a moment on element 1's rotation at the pivot (freedom 4): the same
    generalized force as fpc(1), in both formulations."""
    by_fpc = api.run(pendulum("ex1b-pendulum-half-critical", tt=1.0, dt=0.05))
    m = pendulum("ex1b-pendulum-half-critical", tt=1.0, dt=0.05)
    m.code.drive = "fpc(1)=0\nreturn\n"
    m.code.usload = "usl(4)=-0.5*6.264184*tiv(1)\nreturn\n"
    for formulation in ("reduced", "thesis"):
        r = api.run(m, formulation=formulation)
        assert np.abs(r.q - by_fpc.q).max() < 1e-9
