"""Time integration of a first-order state y' = f(t, y), output on a fixed time grid.

The state of forward dynamics is ``y = (x, v, w)``: ``n`` positions, their ``n``
velocities (so f gives ``(v, a, p)``) and any number of quadrature states ``w``
(work integrals).  Three methods, chosen per run:

* ``thesis``: the thesis's own update (eq. 40-41), one evaluation per step,
  ``x += dt v + dt^2/2 a``, ``v += dt a`` (and ``w += dt p``);
* ``rk4``: classical fourth-order Runge-Kutta at the fixed step dt;
* ``adaptive``: scipy's error-controlled ``OdeSolver`` classes (DOP853 by default,
  Radau/BDF/LSODA for stiff models), stepped one step at a time so that every
  output time is reported as soon as it is passed (dense output), which keeps
  the caller's generator able to show progress and to be cancelled;
* ``radau``, ``bdf``: ``adaptive`` with scipy's implicit Radau IIA (order 5) or BDF
  (orders 1-5) for stiff models (a stiff spring, the car's tyres), given the
  Jacobian of the state's structure (:func:`state_jacobian`).

``integrate`` is a generator of ``(t, y)`` at the grid times, the first one being
``(grid[0], y0)``.
"""
from __future__ import annotations

import numpy as np

from .errors import UsageError

INTEGRATORS = ("adaptive", "rk4", "thesis", "radau", "bdf")
#: the implicit integrators: their scipy method (``adaptive`` with it and the Jacobian)
IMPLICIT = {"radau": "Radau", "bdf": "BDF"}
#: an adaptive step below this fraction of the output interval is a failure
MIN_STEP_FRACTION = 1e-10
#: solve_ivp's methods, by their scipy.integrate class names
ADAPTIVE_METHODS = ("DOP853", "RK45", "RK23", "Radau", "BDF", "LSODA")


class IntegrationError(RuntimeError):
    """The adaptive solver gave up (step size too small); the caller names the time."""

    def __init__(self, message, t):
        self.t = t
        super().__init__(message)


def not_finite(method, t) -> IntegrationError:
    """The failure of a state or right-hand side that is no longer finite."""
    return IntegrationError(
        f"the {method} integrator stopped at t = {t:.9g}: the state or its derivative is "
        f"not finite (a velocity, acceleration or load beyond floating point)", t)


def crawling(method, rtol, atol, h, t) -> IntegrationError:
    """The failure of an adaptive step below MIN_STEP_FRACTION of the output interval."""
    return IntegrationError(
        f"the {method} integrator cannot meet its tolerance (rtol {rtol:g}, atol "
        f"{atol:g}): its step fell to {h:.3g} at t = {t:.9g}, "
        f"{MIN_STEP_FRACTION:g} of the output interval; the motion is probably "
        f"singular there (a load or a velocity without bound)", t)


def thesis_step(f, t, y, dt, n, dy=None):
    """One step of eq. 40-41 from (t, y); ``dy = f(t, y)`` may be passed when known."""
    dy = f(t, y) if dy is None else dy
    out = y + dt * dy
    out[:n] += 0.5 * dt * dt * dy[n:2 * n]   # positions take the acceleration term too
    return out


def rk4_step(f, t, y, dt, dy=None):
    """One classical Runge-Kutta step."""
    k1 = f(t, y) if dy is None else dy
    k2 = f(t + 0.5 * dt, y + 0.5 * dt * k1)
    k3 = f(t + 0.5 * dt, y + 0.5 * dt * k2)
    k4 = f(t + dt, y + dt * k3)
    return y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def check_choice(integrator: str, method: str = "DOP853"):
    """A clear UsageError for an unknown integrator or solve_ivp method."""
    if integrator not in INTEGRATORS:
        raise UsageError(f"unknown integrator '{integrator}'; choose one of "
                         f"{', '.join(INTEGRATORS)}")
    if integrator == "adaptive" and method not in ADAPTIVE_METHODS:
        raise UsageError(f"unknown adaptive method '{method}'; choose one of "
                         f"{', '.join(ADAPTIVE_METHODS)}")


def state_jacobian(f, n):
    """``jac(t, y)``: df/dy of a forward state ``y = (x, v, w)`` (n positions, n
    velocities, quadratures w), for the implicit integrators.

    Its structure is exact: d(x')/dv = I, d(x')/dx = 0, and nothing depends on w (the
    work integrals are read by nobody), so only the acceleration and power rows'
    x and v columns are differenced (forward differences, step sqrt(eps) max(1, |y_j|)):
    2n evaluations of f, where scipy's own difference Jacobian takes 2n + len(w) and
    its step-size search."""
    eps = np.sqrt(np.finfo(float).eps)

    def jac(t, y):
        y = np.asarray(y, dtype=float)
        size = y.size
        J = np.zeros((size, size))
        J[:n, n:2 * n] = np.eye(n)
        f0 = np.asarray(f(t, y), dtype=float)
        for j in range(2 * n):
            h = eps * max(1.0, abs(y[j]))
            yj = y.copy()
            yj[j] += h
            h = yj[j] - y[j]               # the step as represented
            J[n:, j] = (np.asarray(f(t, yj), dtype=float)[n:] - f0[n:]) / h
        return J
    return jac


def integrate(f, grid, y0, *, integrator="adaptive", n=None, method="DOP853", rtol=1e-10,
              atol=1e-10, max_step=np.inf):
    """Yield ``(t, y)`` at every time of ``grid``, starting with ``(grid[0], y0)``.

    ``n`` (the number of positions) is needed by ``thesis``, ``radau`` and ``bdf``
    (``method`` is then theirs).  Fixed-step methods take the grid spacing as their step.
    """
    check_choice(integrator, method)
    grid = np.asarray(grid, dtype=float)
    y = np.array(y0, dtype=float)
    yield float(grid[0]), y.copy()
    if grid.size < 2:
        return
    if integrator == "adaptive":
        yield from _adaptive(f, grid, y, method, rtol, atol, max_step)
        return
    if integrator in IMPLICIT:
        if n is None:
            raise UsageError(f"the {integrator} integrator needs the number of positions n")
        yield from _adaptive(f, grid, y, IMPLICIT[integrator], rtol, atol, max_step,
                             jac=state_jacobian(f, n))
        return
    if integrator == "thesis" and n is None:
        raise UsageError("the thesis integrator needs the number of positions n")
    for t0, t1 in zip(grid[:-1], grid[1:]):
        h = t1 - t0
        y = thesis_step(f, t0, y, h, n) if integrator == "thesis" else rk4_step(f, t0, y, h)
        if not np.all(np.isfinite(y)):
            raise not_finite(integrator, float(t1))
        yield float(t1), y.copy()


def _adaptive(f, grid, y0, method, rtol, atol, max_step, jac=None):
    # scipy.integrate is heavy (scipy.optimize comes with it) and only a forward run on
    # the numpy path uses it: imported here, not when dames_core is; and only its
    # solver classes (scipy_ode: the rest of the package costs a new process 0.7 s)
    from . import scipy_ode as integrate
    extra = {} if jac is None else {"jac": jac}   # (the explicit methods take none)
    solver = getattr(integrate, method)(f, grid[0], y0, grid[-1], rtol=rtol, atol=atol,
                                      max_step=max_step, **extra)
    # (BDF keeps no f: its first step h_abs, from f, is NaN then)
    if not (np.all(np.isfinite(getattr(solver, "f", 0.0))) and np.isfinite(solver.h_abs)):
        # a NaN first step would make solve_ivp's step loop spin for ever
        raise not_finite(method, float(grid[0]))
    i = 1
    tiny = MIN_STEP_FRACTION * float(np.min(np.diff(grid)))
    while i < grid.size:
        if solver.status != "running":
            raise IntegrationError(f"the {method} integrator stopped: "
                                   f"{solver.status}", solver.t)
        message = solver.step()
        if solver.status == "failed":
            raise IntegrationError(f"the {method} integrator failed: {message}", solver.t)
        if not (np.all(np.isfinite(solver.y)) and np.isfinite(solver.h_abs)):
            raise not_finite(method, float(solver.t))
        if solver.step_size is not None and solver.step_size < tiny and solver.t < grid[-1]:
            # steps this small crawl towards a singularity for minutes and gain nothing
            raise crawling(method, rtol, atol, solver.step_size, solver.t)
        # every output time passed by this step comes from its dense output
        if i < grid.size and grid[i] <= solver.t:
            dense = solver.dense_output()
            while i < grid.size and grid[i] <= solver.t:
                yield float(grid[i]), (solver.y.copy() if grid[i] == solver.t
                                       else np.asarray(dense(grid[i]), dtype=float))
                i += 1
