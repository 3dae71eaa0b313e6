"""The three time integrators against the harmonic oscillator x'' = -w^2 x (closed form)."""
import numpy as np
import pytest

from dames_core.errors import UsageError
from dames_core.integrators import integrate, rk4_step, thesis_step

W = 2.0


def oscillator(t, y):
    # state (x, v, work): the quadrature state integrates v^2 (closed form below)
    return np.array([y[1], -W * W * y[0], y[1] ** 2])


def exact(t):
    x, v = np.cos(W * t), -W * np.sin(W * t)
    work = W * W * (t / 2 - np.sin(2 * W * t) / (4 * W))   # int_0^t v^2
    return np.array([x, v, work])


def run(integrator, dt, tt=2.0, **kw):
    grid = dt * np.arange(int(round(tt / dt)) + 1)
    out = list(integrate(oscillator, grid, [1.0, 0.0, 0.0], integrator=integrator, n=1, **kw))
    t = np.array([o[0] for o in out])
    y = np.array([o[1] for o in out])
    return t, y


def test_every_grid_time_is_reported_once_in_order():
    for name in ("adaptive", "rk4", "thesis"):
        t, y = run(name, 0.1)
        assert np.allclose(t, 0.1 * np.arange(21))
        assert y.shape == (21, 3)


def test_adaptive_dense_output_matches_the_closed_form():
    t, y = run("adaptive", 0.05, rtol=1e-12, atol=1e-12)
    err = np.abs(y - np.array([exact(s) for s in t])).max()
    assert err < 1e-10


@pytest.mark.parametrize("method", ["Radau", "RK45"])
def test_other_solve_ivp_methods(method):
    t, y = run("adaptive", 0.25, method=method, rtol=1e-9, atol=1e-11)
    assert np.abs(y[-1] - exact(t[-1])).max() < 1e-6


def test_rk4_is_fourth_order():
    errs = [np.abs(run("rk4", dt)[1][-1] - exact(2.0)).max() for dt in (0.04, 0.02)]
    assert 14.0 < errs[0] / errs[1] < 18.0


def test_thesis_update_is_first_order_and_follows_eq_40_41():
    errs = [np.abs(run("thesis", dt)[1][-1, :2] - exact(2.0)[:2]).max() for dt in (0.004, 0.002)]
    assert 1.8 < errs[0] / errs[1] < 2.2
    # one step by hand: x1 = x0 + dt v0 + dt^2/2 a0, v1 = v0 + dt a0
    y1 = thesis_step(oscillator, 0.0, np.array([1.0, 0.5, 0.0]), 0.1, 1)
    a0 = -W * W
    assert np.allclose(y1, [1.0 + 0.1 * 0.5 + 0.005 * a0, 0.5 + 0.1 * a0, 0.1 * 0.25])


def test_rk4_step_is_exact_for_a_cubic():
    f = lambda t, y: np.array([3 * t * t])  # noqa: E731
    assert rk4_step(f, 1.0, np.array([1.0]), 0.5)[0] == pytest.approx(1.5 ** 3)


def test_unknown_choices_are_usage_errors():
    with pytest.raises(UsageError, match="integrator"):
        run("euler", 0.1)
    with pytest.raises(UsageError, match="method"):
        run("adaptive", 0.1, method="Magic")
