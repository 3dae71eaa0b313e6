"""Static equilibrium position analysis (kd = 3, thesis 3.5).

The primary coordinates are the independent ones (thesis-notes); for given
independent values the ordinary coordinates are re-solved by Newton (step 2),
then D = B^T C (eq. 50) is the generalized force on the independent coordinates
and the equilibrium is D = 0 (eq. 45), solved by Newton on the independent
coordinates (steps 4-6).

The Jacobian of D along the constraint manifold (``equilibrium_derivatives``):

* ``'exact'`` (default): with the multipliers lambda = -J_o^-T C_o,
  dD/dq_d = B^T (dC/dq + sum_l lambda_l d2f_l/dq2) B  (docs/theory.md, "Static equilibrium position analysis");
* ``'thesis'``: the sixth-order central differences of step 4, each D value with
  the ordinary coordinates re-solved.

``equilibrium_line_search`` (default on) backtracks along the Newton step on
|D|^2 (Armijo), and when a trial position cannot be assembled, so sketched
guesses converge.  Stability: the reduced stiffness -dD/dq_d (exact) has a
positive definite symmetric part.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import modes
from ..dynamics import EquationsOfMotion
from ..errors import AnalysisFailure, EvaluationError, UsageError
from ..geometry import dense
from ..virtual_work import GeneralizedForces, element_hessian
from .common import Setup, keeping_partial

T_STATIC = 0.0            # the time at which the (static) user code is evaluated
_ARMIJO = 1e-4
_MIN_STEP = 2.0 ** -12    # smallest line-search fraction before giving up
_THESIS_STEP = 1e-3       # step 4's delta q, relative to max(1, |q_j|)


@dataclass
class Point:
    """One configuration on the constraint manifold and its virtual-work terms."""

    q: np.ndarray     # all coordinates (ordinary re-solved)
    C: np.ndarray     # eq. 46, on all coordinates
    B: np.ndarray     # eq. 49, (M, m)
    D: np.ndarray     # eq. 50, (m,)
    lam: np.ndarray   # multipliers of the constraints, C + J^T lam = 0 on the ordinary rows

    @property
    def norm(self) -> float:
        return float(np.linalg.norm(self.D))


class Equilibrium:
    """D(q_d) and its Jacobian for one model (the pieces are built once)."""

    def __init__(self, setup: Setup):
        model = setup.model
        self.setup = setup
        self.geom = setup.geom
        self.system = setup.system
        self.forces = GeneralizedForces(model, setup.geom, setup.uc,
                                        setup.assembly.masses(), setup.roles)
        M = setup.geom.M
        self.independent = np.array(sorted({int(p.k) - 1 for p in model.primaries}), int)
        mask = np.ones(M, bool)
        mask[self.independent] = False
        self.ordinary = np.flatnonzero(mask)
        self.kin = setup.kinematics(unknown=self.ordinary)
        self.kin.check_counts()
        self.zero = np.zeros(M)

    # -- D = B^T C -------------------------------------------------------------------
    def point(self, q_guess) -> Point:
        """Re-solve the ordinary coordinates (step 2), then B, C, D (step 3)."""
        t = T_STATIC
        q, J, _ = self.kin.solve_configuration(t, np.array(q_guess, float), self.zero.copy())
        self.kin.factor(t, J)      # a singular position fails here, with its diagnosis
        B = self.kin.variation_matrix(t, q, J=J)
        C = self.forces.applied(t, q, self.zero.copy())
        lam = np.zeros(self.system.m)
        if len(self.ordinary):
            lam = -np.linalg.solve(J[:, self.ordinary].T, C[self.ordinary])
        return Point(q, C, B, B.T @ C, lam)

    def moved(self, pt: Point, dq_ind) -> Point:
        """The point with the independent coordinates moved by dq_ind.

        The ordinary ones start from the first-order prediction q + B dq_ind, which
        keeps the assembly branch the guesses chose.
        """
        return self.point(pt.q + pt.B @ dq_ind)

    # -- dD/dq_d ------------------------------------------------------------------------
    def exact_jacobian(self, pt: Point) -> np.ndarray:
        """B^T (dC/dq + sum lambda_l Hessian(f_l)) B, on the manifold (theory part 40)."""
        t, q, B = T_STATIC, pt.q, pt.B
        KB = self.forces.derivative(t, q, self.zero.copy(), B)
        nl2 = self.system.n_loop
        if nl2:
            Cinc = dense(self.geom.C)
            lx, ly = pt.lam[0:nl2:2], pt.lam[1:nl2:2]
            KB += element_hessian(self.geom, q, Cinc.T @ lx, Cinc.T @ ly) @ B
        if self.system.m > nl2:
            # user rows: Gdot(v) - Gdot(0) = (d G / d q) v  (the time part cancels)
            lu = pt.lam[nl2:]
            G0, _ = self.setup.uc.acceleration_terms(t, q.copy(), self.zero.copy())
            for j in range(B.shape[1]):
                Gv, _ = self.setup.uc.acceleration_terms(t, q.copy(), B[:, j].copy())
                KB[:, j] += (np.asarray(Gv) - np.asarray(G0)).T @ lu
        return B.T @ KB

    def thesis_jacobian(self, pt: Point) -> np.ndarray:
        """Step 4: (D3 - 9 D2 + 45 D1 - 45 D-1 + 9 D-2 - D-3) / (60 dq_j)."""
        m = len(self.independent)
        Jd = np.empty((m, m))
        weights = {3: 1.0, 2: -9.0, 1: 45.0, -1: -45.0, -2: 9.0, -3: -1.0}
        for j, k in enumerate(self.independent):
            h = _THESIS_STEP * max(1.0, abs(pt.q[k]))
            acc = np.zeros(m)
            for s, w in weights.items():
                e = np.zeros(m)
                e[j] = s * h
                acc += w * self.moved(pt, e).D
            Jd[:, j] = acc / (60.0 * h)
        return Jd

    def stability(self, pt: Point) -> dict:
        """Reduced stiffness -dD/dq_d: its symmetric part's eigenvalues decide stability."""
        K = -self.exact_jacobian(pt)
        sym = 0.5 * (K + K.T)
        eig = np.linalg.eigvalsh(sym) if K.size else np.zeros(0)
        scale = max(np.abs(K).max(initial=0.0), 1e-300)
        return {"stable": bool(eig.size == 0 or eig.min() > 1e-10 * scale),
                "eigenvalues": [float(e) for e in eig],
                "stiffness": K.tolist(),
                "asymmetry": float(np.abs(K - K.T).max(initial=0.0) / scale)}


    def oscillations(self, pt: Point, b, k: int) -> None:
        """The small oscillations about the equilibrium (issue 19): H v = w^2 M_red v,
        H the reduced stiffness of :meth:`stability`, M_red = B^T Mq B; their
        frequencies in ``info['small_oscillation_frequencies']`` (Hz, NaN: unstable)
        and, with ``modes = k``, the first k as ``extras['frequencies']`` at the last
        iteration."""
        H = np.asarray(b.info["stiffness"], float).reshape(pt.B.shape[1], pt.B.shape[1])
        eom = EquationsOfMotion(self.geom, self.forces.masses, self.forces, self.kin,
                                self.independent)
        M_red = pt.B.T @ eom.mass_matrix(pt.q) @ pt.B
        f, V = modes.small_oscillations(H, M_red)
        b.info["small_oscillation_frequencies"] = [float(x) for x in f]
        b.info["small_oscillation_modes"] = V.tolist()
        if k:
            row = np.full((b.capacity, k), np.nan)
            row[b.count + b.pending - 1, :min(k, f.size)] = f[:k]
            b.extras["frequencies"] = row
            b.extra_labels["frequencies"] = [f"f{j}" for j in range(1, k + 1)]


def _newton_step(Jd, D, it):
    """Solve Jd p = -D; least squares when Jd is singular."""
    if Jd.size == 0:
        return np.zeros(0)
    if not (np.all(np.isfinite(Jd)) and np.all(np.isfinite(D))):
        raise AnalysisFailure(f"iteration {it + 1}: the generalized forces D or their "
                              f"Jacobian overflowed (not finite numbers); check the loads' "
                              f"magnitudes", time=float(it))
    import scipy.linalg as sla    # (an equilibrium run only: scipy's import is 0.3 s)
    try:
        lu = sla.lu_factor(Jd, check_finite=True)
        rcond = sla.lapack.dgecon(lu[0], np.abs(Jd).sum(axis=0).max(), norm="1")[0]
        if rcond > 1e-14:
            return sla.lu_solve(lu, -D)
    except (ValueError, np.linalg.LinAlgError):
        pass
    return np.linalg.lstsq(Jd, -D, rcond=None)[0]


def _try(eq: Equilibrium, pt: Point, dq):
    """(moved point, None), or (None, why) when the mechanism cannot be assembled there."""
    try:
        return eq.moved(pt, dq), None
    except (AnalysisFailure, EvaluationError) as exc:
        return None, str(exc)


#: the values of the setting ``equilibrium_derivatives``
DERIVATIVES = ("exact", "thesis")


def solve(assembly, opts):
    model = assembly.model
    mode = opts.get("equilibrium_derivatives", "exact")
    if mode not in DERIVATIVES:
        raise UsageError(f"equilibrium_derivatives must be 'exact' or 'thesis', not '{mode}'")
    search = bool(opts.get("equilibrium_line_search", True))
    setup = Setup(assembly, opts, kind="equilibrium")
    eq = Equilibrium(setup)
    tol = float(opts.get("tolerance", 1e-10))
    max_iter = int(opts.get("max_iterations", 50))
    b = setup.builder(max_iter + 1)
    labels = [f"D(phi{k + 1})" for k in eq.independent]
    b.extra_labels.update({"residual": ["|D|"], "D": labels, "step": ["line-search fraction"]})
    b.info.update({"independent": [int(k) + 1 for k in eq.independent],
                   "derivatives": mode, "line_search": search, "converged": False})

    def record(it, pt, alpha):
        b.add(it, q=pt.q, joint_pos=setup.geom.joint_positions(pt.q),
              residual=pt.norm, D=pt.D, step=alpha)

    def fail(message, it, pt):
        b.info.update({"iterations": it, "residual": pt.norm if pt else float("nan")})
        hist = b.extras.get("residual", np.zeros(0))[:b.count]
        return AnalysisFailure(
            message, time=float(it),
            partial=b.build(partial=True, message=message),
            details={"residual_history": [float(r) for r in hist],
                     "residual": pt.norm if pt else None})

    it = 0
    pt = None
    # a user-code error keeps its type (section, line) and gets the history too
    with keeping_partial(b):
        try:
            pt = eq.point(model.initial_coordinates())
        except AnalysisFailure as exc:
            raise fail(f"the initial guesses do not assemble the mechanism: {exc}", 0,
                       None) from None
        record(0, pt, 0.0)
        force_scale = 1.0 + np.abs(pt.C).max(initial=0.0)
        yield setup.progress(0, max_iter, None)
        converged = pt.D.size == 0
        while not converged:
            if it >= max_iter:
                raise fail(f"the equilibrium iteration did not converge in {max_iter} "
                           f"iterations; last |D| = {pt.norm:.3g}", it, pt)
            Jd = eq.exact_jacobian(pt) if mode == "exact" else eq.thesis_jacobian(pt)
            p = _newton_step(Jd, pt.D, it)
            small = np.abs(p).max(initial=0.0) <= tol * (
                1.0 + np.abs(pt.q[eq.independent]).max(initial=0.0))
            # a correction below tolerance is taken whole: |D| is at round-off there
            if small or not search:
                (new, why), alpha = _try(eq, pt, p), 1.0
            else:
                new, alpha = _line_search(eq, pt, p)
                why = "no step along the Newton direction reduces |D|"
            if new is None:
                raise fail(f"iteration {it + 1}: {why} (last |D| = {pt.norm:.3g}); the "
                           f"position may be near a singular or unloaded one, or the guesses "
                           f"too far off" + ("" if search else " (the line search is off)"),
                           it, pt)
            it += 1
            pt = new
            record(it, pt, alpha)
            yield setup.progress(it, max_iter, None)
            # a tiny correction with a large |D| is a singular B (a toggle), not a root
            converged = (small and np.abs(pt.D).max() <= np.sqrt(tol) * force_scale) \
                or pt.norm == 0.0
    b.info.update({"converged": True, "iterations": it, "residual": pt.norm})
    b.info.update(eq.stability(pt))
    eq.oscillations(pt, b, modes.requested(opts))
    if not b.info["stable"]:
        b.warnings.append("the equilibrium found is not stable: the reduced stiffness has "
                          f"eigenvalues {', '.join(f'{e:.4g}' for e in b.info['eigenvalues'])}"
                          "; other guesses may lead to a stable one")
    return setup.finish(b, message=f"equilibrium after {it} iterations, |D| = {pt.norm:.3g}")


def _line_search(eq: Equilibrium, pt: Point, p):
    """(new point, fraction): Armijo backtracking on |D|^2 along the Newton step p.

    Along p the slope of |D|^2 / 2 is -|D|^2, so the test is
    |D(alpha)|^2 <= (1 - 2 c alpha) |D|^2; unassemblable trial points are halved too.
    """
    f0 = pt.norm ** 2
    alpha = 1.0
    while alpha >= _MIN_STEP:
        new, _ = _try(eq, pt, alpha * p)
        if new is not None and new.norm ** 2 <= (1.0 - 2.0 * _ARMIJO * alpha) * f0:
            return new, alpha
        alpha *= 0.5
    return None, 0.0
