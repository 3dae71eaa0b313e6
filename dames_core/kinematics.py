"""Position, velocity and acceleration analysis (thesis 3.1.4-3.1.6).

``Kinematics`` solves the constraint system for the *unknown* coordinates while
the others are held: all coordinates in kinematic and inverse analysis, the
ordinary ones (primary held) in forward dynamics and equilibrium analysis
(coordinate partitioning).  Newton-Raphson (eq. 15-16) for positions; one LU
factorisation of the converged Jacobian serves the velocity (eq. 17) and the
acceleration (eq. 19) solves.  Failures say when, which equation, which
coordinates and why.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .constraints import ConstraintSystem
from .errors import AnalysisFailure

#: reciprocal condition number below which a position counts as singular
RCOND_SINGULAR = 1e-13


@dataclass
class State:
    """One solved configuration: coordinates and their first two derivatives."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    iterations: int = 0


class Kinematics:
    """Solves F(q, t) = 0 and its derivatives for ``unknown`` coordinates."""

    def __init__(self, system: ConstraintSystem, unknown=None, *, tolerance=1e-10,
                 max_iterations=50):
        self.sys = system
        M = system.M
        self.unknown = np.arange(M) if unknown is None else np.asarray(unknown, dtype=int)
        mask = np.ones(M, bool)
        mask[self.unknown] = False
        self.known = np.flatnonzero(mask)
        self.tol = float(tolerance)
        self.max_iter = int(max_iterations)
        self.labels = system.labels()
        self._lu = None

    # -- counts ----------------------------------------------------------------------
    def check_counts(self):
        """The equations must match the unknowns (thesis eq. 14)."""
        m, n = self.sys.m, len(self.unknown)
        if m != n:
            what = "too few" if m < n else "too many"
            raise AnalysisFailure(
                f"{what} constraints: {m} equations ({self.sys.n_loop} loop, {self.sys.ntc} "
                f"tc, {self.sys.nsc} sc) for {n} unknown coordinates; "
                f"M = 2q + h + w must hold (here {n} vs {m})",
                time=0.0, details={"equations": m, "unknowns": n})

    # -- positions (eq. 15-16) -------------------------------------------------------
    def solve_position(self, t, q_guess, qd=None):
        """Newton-Raphson on the unknown coordinates; returns (q, iterations)."""
        q = np.array(q_guess, dtype=float)
        qd = np.zeros_like(q) if qd is None else np.array(qd, dtype=float)
        u = self.unknown
        history = []
        scale = 1.0 + np.abs(q).max(initial=0.0)
        for it in range(1, self.max_iter + 1):
            F, J, _ = self.sys.evaluate(t, q, qd)
            Ju = J[:, u]
            if not np.all(np.isfinite(F)) or not np.all(np.isfinite(Ju)):
                bad = [self.labels[i] for i in np.flatnonzero(~np.isfinite(F))]
                raise AnalysisFailure(
                    f"the constraint equations gave NaN or inf ({', '.join(bad) or 'Jacobian'})"
                    f" at Newton iteration {it}", time=t, details={"equations": bad})
            try:
                dq = np.linalg.solve(Ju, -F)
            except np.linalg.LinAlgError:
                raise self._singular(t, Ju, "the Jacobian is singular during the position "
                                     "solve") from None
            q[u] += dq
            step = float(np.abs(dq).max(initial=0.0))
            history.append((it, float(np.abs(F).max(initial=0.0)), step))
            if step <= self.tol * scale and np.isfinite(step):
                F2, _, _ = self.sys.evaluate(t, q, qd)
                if np.abs(F2).max(initial=0.0) <= max(1e3 * self.tol * scale, 1e-8):
                    return q, it
            if not np.isfinite(step) or step > 1e12 * scale:
                break
        F, J, _ = self.sys.evaluate(t, q, qd)
        worst = int(np.argmax(np.abs(F))) if F.size else 0
        hist = "; ".join(f"it {i}: |F| {f:.3g}, |dq| {s:.3g}" for i, f, s in history[-6:])
        raise AnalysisFailure(
            f"Newton did not converge in {len(history)} iterations (tolerance {self.tol:g}); "
            f"worst equation {self.labels[worst] if F.size else '-'} with residual "
            f"{abs(F[worst]) if F.size else 0:.3g}. History: {hist}. The mechanism may not "
            f"be assemblable here, or the estimates are too far off.",
            time=t, details={"history": history,
                             "worst_equation": self.labels[worst] if F.size else None})

    # -- velocities and accelerations (eq. 17, 19) ------------------------------------
    def factor(self, t, J):
        """LU of J[:, unknown]; a singular (toggle, dead-centre) position fails here."""
        Ju = J[:, self.unknown]
        lu, piv = sla.lu_factor(Ju, check_finite=False)
        anorm = np.abs(Ju).sum(axis=0).max(initial=0.0)
        rcond = sla.lapack.dgecon(lu, anorm, norm="1")[0] if Ju.size else 1.0
        if not np.isfinite(rcond) or rcond < RCOND_SINGULAR:
            raise self._singular(t, Ju, "the position is singular (a toggle or dead-centre "
                                 "position: the constraints lose rank)")
        self._lu = (lu, piv)
        return self._lu

    def solve_velocity(self, t, q, qd_known=None, J=None, Ft=None):
        """qd with the known coordinates' velocities given (0 when None)."""
        qd = np.zeros(self.sys.M)
        if qd_known is not None:
            qd[self.known] = np.asarray(qd_known, dtype=float)[self.known]
        if J is None:
            _, J, Ft = self.sys.evaluate(t, q.copy(), qd)
        lu = self.factor(t, J)
        rhs = -Ft - J[:, self.known] @ qd[self.known]
        qd[self.unknown] = sla.lu_solve(lu, rhs, check_finite=False)
        return qd

    def solve_acceleration(self, t, q, qd, qdd_known=None, J=None):
        """qdd with the known coordinates' accelerations given (0 when None)."""
        qdd = np.zeros(self.sys.M)
        if qdd_known is not None:
            qdd[self.known] = np.asarray(qdd_known, dtype=float)[self.known]
        if J is None:
            _, J, _ = self.sys.evaluate(t, q.copy(), qd.copy())
            self.factor(t, J)
        r = self.sys.acceleration_rhs(t, q, qd)
        rhs = r - J[:, self.known] @ qdd[self.known]
        qdd[self.unknown] = sla.lu_solve(self._lu, rhs, check_finite=False)
        return qdd

    def solve_state(self, t, q_guess, qd_known=None, qdd_known=None) -> State:
        """Positions by Newton, then velocities and accelerations (one LU)."""
        q, its = self.solve_position(t, q_guess, qd_known)
        qd0 = np.zeros(self.sys.M) if qd_known is None else np.asarray(qd_known, float)
        _, J, Ft = self.sys.evaluate(t, q, qd0.copy())
        qd = self.solve_velocity(t, q, qd_known, J=J, Ft=Ft)
        qdd = self.solve_acceleration(t, q, qd, qdd_known, J=J)
        return State(t, q, qd, qdd, its)

    def variation_matrix(self, t, q, qd=None):
        """B (M, n_known): dq = B dq_known on the constraint manifold (thesis eq. 49)."""
        qd = np.zeros(self.sys.M) if qd is None else qd
        _, J, _ = self.sys.evaluate(t, q.copy(), qd.copy())
        lu = self.factor(t, J)
        B = np.zeros((self.sys.M, len(self.known)))
        B[self.known, np.arange(len(self.known))] = 1.0
        if len(self.unknown):
            B[self.unknown] = -sla.lu_solve(lu, J[:, self.known], check_finite=False)
        return B

    # -- diagnostics -----------------------------------------------------------------
    def _singular(self, t, Ju, why):
        """An AnalysisFailure naming the condition number and the coordinates involved."""
        s = np.linalg.svd(Ju, compute_uv=True)
        U, sv, Vt = s
        cond = sv[0] / sv[-1] if sv.size and sv[-1] > 0 else np.inf
        null = Vt[-1] if sv.size else np.zeros(0)
        big = np.flatnonzero(np.abs(null) > 0.2 * np.abs(null).max(initial=0.0)) \
            if null.size else []
        coords = [f"phi{self.unknown[i] + 1}" for i in big]
        left = U[:, -1] if sv.size else np.zeros(0)
        eqs = [self.labels[i] for i in np.flatnonzero(np.abs(left) > 0.2 *
                                                       np.abs(left).max(initial=0.0))]
        return AnalysisFailure(
            f"{why}: condition number {cond:.3g}; the coordinates involved "
            f"(null vector) are {', '.join(coords) or '-'}; the equations that lose rank are "
            f"{', '.join(eqs) or '-'}",
            time=t, details={"condition": cond, "coordinates": coords, "equations": eqs})
