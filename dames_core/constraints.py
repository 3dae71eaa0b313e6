"""The constraint system of thesis 3.1, in the thesis's order.

Rows: the loop equations (x then y of each loop, eq. 1-2), the time-dependent
motion generators tc(1..ntc), the path and length constraints sc(1..nsc).

    F(q, t) = 0,    J = dF/dq,    F_t = dF/dt
    J qd = -F_t                                  (velocity, eq. 17)
    J qdd = -(J-dot qd) - d/dt(F_t)              (acceleration, eq. 19)

The loop rows come from :mod:`dames_core.geometry` (exact), the user rows from the
compiled #uscons (hand-written or sympy-derived derivatives).
"""
from __future__ import annotations

import numpy as np

from .geometry import Geometry


class ConstraintSystem:
    """F, J, F_t and the acceleration right-hand side of a model."""

    def __init__(self, model, usercode, geometry: Geometry | None = None):
        self.model = model
        self.uc = usercode
        self.geom = geometry or Geometry(model)
        self.M = self.geom.M
        self.n_loop = 2 * self.geom.nl
        self.ntc = int(usercode.ntc)
        self.nsc = int(usercode.nsc)
        self.m = self.n_loop + self.ntc + self.nsc

    def labels(self) -> list:
        """A name for every equation, for messages ('loop 2 x', 'tc(1)', 'sc(1)')."""
        out = []
        for lp in self.model.loops:
            out += [f"loop {lp.ln} x", f"loop {lp.ln} y"]
        out += [f"tc({i})" for i in range(1, self.ntc + 1)]
        out += [f"sc({i})" for i in range(1, self.nsc + 1)]
        return out

    def evaluate(self, t, q, qd):
        """F (m,), J (m, M) and F_t (m,) at one state (one pass of #uscons, nst = 1).

        ``q`` and ``qd`` may be changed in place by the user code (clamps of ti).
        """
        g, G, gt = self.uc.position(t, q, qd)
        n = self.n_loop
        F = np.empty(self.m)
        J = np.empty((self.m, self.M))
        Ft = np.zeros(self.m)
        if n:
            F[:n], J[:n] = self.geom.loop_terms(q)
        F[n:] = g
        J[n:] = G
        Ft[n:] = gt
        return F, J, Ft

    def acceleration_rhs(self, t, q, qd):
        """r with J qdd = r: -(J-dot qd) - d/dt(F_t) (runs #uscons with nst = 2)."""
        r = np.empty(self.m)
        n = self.n_loop
        if n:
            r[:n] = -self.geom.loop_jdot_qd(q, qd)
        if self.m > n:
            Gdot, gtdot = self.uc.acceleration_terms(t, q, qd)
            r[n:] = -(np.asarray(Gdot) @ qd) - gtdot
        return r
