"""The "write it yourself" route for case 2: sympy.physics.mechanics + solve_ivp.

Kane's equations of the chain in absolute angles (the same coordinates as DAMES),
mass matrix and forcing lambdified to numpy once; the generation time is reported
apart from the integration because it grows steeply with N.
"""
from __future__ import annotations

import time

import numpy as np

from .chain import G, LENGTH, MASS, PHI0


def generate(n):
    """(rhs(t, y), seconds spent deriving and lambdifying)."""
    import sympy as sm
    import sympy.physics.mechanics as me
    t0 = time.perf_counter()
    q = me.dynamicsymbols(f"q1:{n + 1}")
    u = me.dynamicsymbols(f"u1:{n + 1}")
    N = me.ReferenceFrame("N")
    O = me.Point("O")
    O.set_vel(N, 0)
    prev, particles, forces = O, [], []
    for i in range(n):
        A = N.orientnew(f"A{i}", "Axis", [q[i], N.z])
        A.set_ang_vel(N, u[i] * N.z)
        P = prev.locatenew(f"P{i}", LENGTH * A.x)
        P.v2pt_theory(prev, N, A)
        particles.append(me.Particle(f"m{i}", P, MASS))
        forces.append((P, -MASS * G * N.y))
        prev = P
    kane = me.KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[qi.diff() - ui for qi, ui in zip(q, u)])
    kane.kanes_equations(particles, forces)
    qs, us = sm.symbols(f"x0:{n}"), sm.symbols(f"v0:{n}")
    subs = dict(zip(q + u, qs + us))
    mass = me.msubs(kane.mass_matrix, subs)
    forcing = me.msubs(kane.forcing, subs)
    f_mass = sm.lambdify([qs, us], mass, "numpy", cse=True)
    f_force = sm.lambdify([qs, us], forcing, "numpy", cse=True)
    seconds = time.perf_counter() - t0

    def rhs(t, y):
        x, v = y[:n], y[n:]
        acc = np.linalg.solve(np.asarray(f_mass(x, v), float),
                              np.asarray(f_force(x, v), float).ravel())
        return np.concatenate([v, acc])
    return rhs, seconds


def simulate(rhs, n, tt, tol, method="DOP853"):
    """(angles at tt, seconds) of solve_ivp at rtol = atol = tol."""
    from scipy.integrate import solve_ivp
    y0 = np.concatenate([np.full(n, PHI0), np.zeros(n)])
    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, tt), y0, method=method, rtol=tol, atol=tol)
    return sol.y[:n, -1], time.perf_counter() - t0


def simulate_rk4(rhs, n, tt, steps):
    """(angles at tt, seconds) of the classical fixed-step Runge-Kutta at tt/steps (the
    issue's orientation figures use dt = 1e-3, i.e. 2000 steps for 2 s)."""
    y = np.concatenate([np.full(n, PHI0), np.zeros(n)])
    h = tt / steps
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        k1 = rhs(t, y)
        k2 = rhs(t + 0.5 * h, y + 0.5 * h * k1)
        k3 = rhs(t + 0.5 * h, y + 0.5 * h * k2)
        k4 = rhs(t + h, y + h * k3)
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        t += h
    return y[:n], time.perf_counter() - t0
