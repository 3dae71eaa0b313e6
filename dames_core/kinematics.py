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

from .constraints import ConstraintSystem
from .errors import AnalysisFailure
# the LAPACK routines themselves: scipy.linalg's wrappers cost more than the 3x3 to 30x30
# solves of a time step (and its package import more than a small run)
from .lapack import lapack

#: reciprocal condition number (of the row- and column-equilibrated Jacobian) below
#: which a position counts as singular.  1e-8 is a velocity amplification of 1e8: no
#: mechanism is usable there.  It is raised to 100 * tolerance because Newton converges
#: only linearly into a toggle (a double root) and stops within about a tolerance of it,
#: where the reciprocal condition number is of the order of the tolerance itself.
RCOND_SINGULAR = 1e-8


@dataclass
class State:
    """One solved configuration: coordinates and their first two derivatives."""

    t: float
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    iterations: int = 0

    def predict(self, t):
        """q at time t by the second-order Taylor step from this state: a Newton start
        that keeps the geometric inversion."""
        h = t - self.t
        return self.q + h * self.qd + 0.5 * h * h * self.qdd


def prescribed_states(kin, times, q, prev=None):
    """The kinematic State at every time of ``times``; each Newton starts from the state
    before, extrapolated (:meth:`State.predict`): at the first time from ``q``, or from
    ``prev`` (the State before it) when given."""
    for t in times:
        q = prev.predict(t) if prev is not None else np.array(q, dtype=float)
        prev = kin.solve_state(t, q)
        yield prev


# -- the pieces of Newton and of the conditioning test, for one matrix (m, n) or a stack
# of K matrices (K, m, n) and their vectors (K, m): the batched kinematics
# (accel/batch.py) uses these same functions ------------------------------------------

#: up to this length a last axis is reduced by one elementwise operation per entry (numpy
#: reduces a short last axis row by row, which is slow for a stack of many rows)
_SHORT = 16


def largest(a):
    """The largest entry of a (>= 0 entries) along its last axis: 0 where the axis is
    empty, NaN where an entry is NaN."""
    n = a.shape[-1]
    if n == 0 or n > _SHORT or a.size <= 64 * n:
        return a.max(axis=-1, initial=0.0)
    out = a[..., 0].copy()
    for j in range(1, n):
        np.maximum(out, a[..., j], out=out)
    return out


def norm1(A):
    """The 1-norm (the largest column sum of |entries|) of a matrix, or of each of a stack."""
    return largest(np.abs(A).sum(axis=-2))


def _inverse_max(m):
    """1/m, with 1 where m is 0 (an all-zero row or column stays as it is: singular)."""
    m[m == 0] = 1.0
    return 1.0 / m


def equilibrated(J):
    """(Js, r, c) with Js = diag(r) J diag(c): rows, then columns, scaled to unit max
    (of J (m, n), or of each matrix of a stack (K, m, n))."""
    a = np.abs(J)
    r = _inverse_max(largest(a))
    c = _inverse_max(largest(np.swapaxes(a * r[..., None], -1, -2)))
    return J * r[..., None] * c[..., None, :], r, c


def newton_scale(q):
    """1 + the largest |q|: the scale of Newton's tests (of q (M,), or per row of (K, M))."""
    return 1.0 + largest(np.abs(q))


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
        self.rcond_min = max(RCOND_SINGULAR, 100.0 * self.tol)  # (see RCOND_SINGULAR)
        self.rcond = None   # of the last factor(), for reports
        self.labels = system.labels()
        self._lu = None

    # -- Newton's convergence test (scalars, or arrays of K steps) ---------------------
    def small_step(self, step, scale):
        """Whether Newton's correction ``step`` (its largest entry) is small."""
        return step <= self.tol * scale

    def converged(self, small_step, residual, scale):
        """Newton has converged: the last correction was small and the residual (its
        largest entry) is below 1e3 tolerance (or 1e-8), at ``scale``
        (:func:`newton_scale`)."""
        return small_step & (residual <= np.maximum(1e3 * self.tol * scale, 1e-8))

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
        q, its, _ = self._newton(t, q_guess, qd)
        return q, its

    def solve_configuration(self, t, q_guess, qd=None):
        """(q, J, F_t) at the solved position: J and F_t are those of the evaluation that
        confirmed convergence, so the velocity, acceleration and B solves that follow
        (pass ``J=``) need no further evaluation of the constraints."""
        q, _, (_, J, Ft) = self._newton(t, q_guess, qd)
        return q, J, Ft

    def _newton(self, t, q_guess, qd=None):
        """Newton (eq. 15-16) until the correction is below the tolerance and the residual
        is small.  Returns q, the number of corrections and (F, J, F_t) evaluated at the
        returned q: the evaluation that confirms convergence also serves the velocity and
        acceleration solves, so no step evaluates the constraints twice at one position."""
        q = np.array(q_guess, dtype=float)
        qd = np.zeros_like(q) if qd is None else np.array(qd, dtype=float)
        u = self.unknown
        history = []
        scale = newton_scale(q)
        small_step = False
        F = np.zeros(0)
        for it in range(self.max_iter + 1):
            F, J, Ft = self.sys.evaluate(t, q, qd)
            Ju = J[:, u]
            if not np.all(np.isfinite(F)) or not np.all(np.isfinite(Ju)):
                bad = [self.labels[i] for i in np.flatnonzero(~np.isfinite(F))]
                raise AnalysisFailure(
                    f"the constraint equations gave NaN or inf ({', '.join(bad) or 'Jacobian'})"
                    f" at Newton iteration {it}", time=t, details={"equations": bad})
            residual = float(largest(np.abs(F)))
            if self.converged(small_step, residual, scale):
                return q, it, (F, J, Ft)
            if it == self.max_iter:
                break
            if Ju.shape[0] != Ju.shape[1] or not Ju.size:
                self.check_counts()          # a non-square system is a counting error
                dq, info = np.zeros(0), 0    # nothing to solve: every coordinate is known
            else:
                _, _, dq, info = lapack.dgesv(Ju, -F)
            if info > 0:
                raise self._singular(t, Ju, "the Jacobian is singular during the position "
                                     "solve")
            q[u] += dq
            step = float(largest(np.abs(dq)))
            history.append((it + 1, residual, step))
            small_step = self.small_step(step, scale)
            if not np.isfinite(step) or step > 1e12 * scale:
                break
        worst = int(np.argmax(np.abs(F))) if F.size else 0
        worst_label = self.labels[worst] if F.size else None
        hist = "; ".join(f"it {i}: |F| {f:.3g}, |dq| {s:.3g}" for i, f, s in history[-6:])
        raise AnalysisFailure(
            f"Newton did not converge in {len(history)} iterations (tolerance {self.tol:g}); "
            f"worst equation {worst_label or '-'} with residual "
            f"{abs(F[worst]) if F.size else 0:.3g}. History: {hist}. The mechanism may not "
            f"be assemblable here, or the estimates are too far off.",
            time=t, details={"history": history, "worst_equation": worst_label})

    # -- velocities and accelerations (eq. 17, 19) ------------------------------------
    def factor(self, t, J):
        """LU of J[:, unknown], equilibrated; a singular (toggle, dead-centre) position
        fails here.

        Rows and columns are scaled to unit largest entry first, so the reciprocal
        condition number measures the geometry, not the units (metres against
        millimetres, lengths against angles)."""
        Ju = J[:, self.unknown]
        if Ju.shape[0] != Ju.shape[1]:
            self.check_counts()
        Js, r, c = equilibrated(Ju)
        if not Js.size:                      # every coordinate is known
            self._lu = None
            self.rcond = 1.0
            return self._lu
        lu, piv, _ = lapack.dgetrf(Js)
        anorm = norm1(Js)
        rcond = lapack.dgecon(lu, anorm, norm="1")[0]
        if not np.isfinite(rcond) or rcond < self.rcond_min:
            raise self._singular(t, Ju, "the position is singular (a toggle or dead-centre "
                                 "position: the constraints lose rank)")
        self._lu = (lu, piv, r, c)
        self.rcond = float(rcond)
        return self._lu

    def _lu_solve(self, rhs):
        """x with J[:, unknown] x = rhs, from the last factor() (rhs (m,) or (m, k))."""
        if self._lu is None:
            return np.zeros((0,) + rhs.shape[1:])
        lu, piv, r, c = self._lu
        # (one dgetrs call serves all columns: api.iterate runs every analysis with one
        # BLAS thread, docs/performance.md)
        scale_r = r if rhs.ndim == 1 else r[:, None]
        scale_c = c if rhs.ndim == 1 else c[:, None]
        return scale_c * lapack.dgetrs(lu, piv, scale_r * rhs)[0]

    def solve_velocity(self, t, q, qd_known=None, J=None, Ft=None):
        """qd with the known coordinates' velocities given (0 when None)."""
        qd = np.zeros(self.sys.M)
        if qd_known is not None:
            qd[self.known] = np.asarray(qd_known, dtype=float)[self.known]
        if J is None:
            _, J, Ft = self.sys.evaluate(t, q.copy(), qd)
        self.factor(t, J)
        rhs = -Ft - J[:, self.known] @ qd[self.known]
        qd[self.unknown] = self._lu_solve(rhs)
        return qd

    def solve_acceleration(self, t, q, qd, qdd_known=None, J=None):
        """qdd with the known coordinates' accelerations given (0 when None).

        With ``J`` given, the factorisation of the last solve_velocity() is reused."""
        qdd = np.zeros(self.sys.M)
        if qdd_known is not None:
            qdd[self.known] = np.asarray(qdd_known, dtype=float)[self.known]
        if J is None:
            _, J, _ = self.sys.evaluate(t, q.copy(), qd.copy())
            self.factor(t, J)
        r = self.sys.acceleration_rhs(t, q, qd)
        rhs = r - J[:, self.known] @ qdd[self.known]
        qdd[self.unknown] = self._lu_solve(rhs)
        return qdd

    def solve_state(self, t, q_guess, qd_known=None, qdd_known=None) -> State:
        """Positions by Newton, then velocities and accelerations (one LU, and the
        constraints evaluated once at the solved position)."""
        q, its, (_, J, Ft) = self._newton(t, q_guess, qd_known)
        qd = self.solve_velocity(t, q, qd_known, J=J, Ft=Ft)
        qdd = self.solve_acceleration(t, q, qd, qdd_known, J=J)
        return State(t, q, qd, qdd, its)

    def variation_matrix(self, t, q, qd=None, J=None):
        """B (M, n_known): dq = B dq_known on the constraint manifold (thesis eq. 49).

        With ``J`` given, the factorisation of the last solve_velocity() is reused."""
        qd = np.zeros(self.sys.M) if qd is None else qd
        if J is None:
            _, J, _ = self.sys.evaluate(t, q.copy(), qd.copy())
            self.factor(t, J)
        B = np.zeros((self.sys.M, len(self.known)))
        B[self.known, np.arange(len(self.known))] = 1.0
        if len(self.unknown):
            B[self.unknown] = -self._lu_solve(J[:, self.known])
        return B

    # -- diagnostics -----------------------------------------------------------------
    def _singular(self, t, Ju, why):
        """An AnalysisFailure naming the condition number and the coordinates involved.

        Both come from the SVD of the equilibrated Jacobian (the same scaling as the
        test in factor()); the null vector, mapped back to the coordinates, says which
        coordinates can move without violating the constraints to first order, the left
        null vector which equations have become dependent."""
        Js, _, c = equilibrated(Ju)
        U, sv, Vt = np.linalg.svd(Js)
        cond = sv[0] / sv[-1] if sv.size and sv[-1] > 0 else np.inf
        null = c * Vt[-1] if sv.size else np.zeros(0)
        left = U[:, -1] if sv.size else np.zeros(0)
        coords = [f"phi{self.unknown[i] + 1}" for i in _dominant(null)]
        eqs = [self.labels[i] for i in _dominant(left)]
        return AnalysisFailure(
            f"{why}: condition number {cond:.3g}; the coordinates involved "
            f"(null vector) are {', '.join(coords) or '-'}; the equations that lose rank are "
            f"{', '.join(eqs) or '-'}",
            time=t, details={"condition": cond, "coordinates": coords, "equations": eqs})


def _dominant(v, share=0.2):
    """Indices of the entries of v larger than ``share`` of its largest entry."""
    a = np.abs(v)
    return np.flatnonzero(a > share * a.max(initial=0.0)) if a.size else np.zeros(0, int)
