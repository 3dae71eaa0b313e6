"""The reduced equations of motion of forward dynamics (thesis 3.4 steps 1-3 and 3.5).

d'Alembert's principle in virtual work: for every admissible variation
``delta q = B delta q_p`` (eq. 49) the inertial, weight, usl and fpc loads do no work:

    B^T (f_in - C) = 0,    f_in = sum_j m_j (Jx_j^T ax_j + Jy_j^T ay_j) + I_j R_j^T thdd_j

with C the generalized applied forces (eq. 46, :mod:`dames_core.virtual_work`).  The
accelerations of all coordinates in terms of the primary ones (eq. 26-27) are
``qdd = qdd0 + B qdd_p``, qdd0 the accelerations with ``qdd_p = 0``, so f_in is
linear in qdd_p (eq. 28): ``f_in = Mq B qdd_p + f0`` and

    (B^T Mq B) qdd_p = B^T (C - f0)

with the coordinate-space mass matrix ``Mq = sum_j m_j (Jx^T Jx + Jy^T Jy) + I_j R^T R``.
Mq is formed without the (nj, M) joint Jacobians: with ``W = P^T diag(m) P``
(nel x nel, constant unless masses vary) and the element terms of
:mod:`dames_core.geometry` it is ``sum_ab S_a^T (W o K_ab) S_b`` (``a, b`` in length,
angle; K_LL = cos(th_i - th_j), K_LA = L_j sin(th_i - th_j), K_AA = L_i L_j
cos(th_i - th_j)), which costs O(nel^2) instead of O(nj nel M).

Energy: ``T = 1/2 qd^T Mq qd`` and ``V = g sum m_j y_j``; the loads (usl, fpc) and the
rheonomic constraints do work at the rates ``DynState.power_loads`` and
``power_constraints``, so that ``T + V - W_loads - W_constraints`` stays constant
(docs/theory.md, "Forward dynamics").
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import AnalysisFailure
from .lapack import lapack     # (scipy.linalg's routines without its package's import)
from .geometry import dense


@dataclass
class DynState:
    """One evaluated state of the equations of motion."""

    t: float
    q: np.ndarray          # (M,) all coordinates, constraints satisfied
    qd: np.ndarray         # (M,)
    qdd: np.ndarray        # (M,)
    B: np.ndarray          # (M, np) dq = B dq_p
    qdd0: np.ndarray       # (M,) accelerations with the primary accelerations zero
    parts: dict            # generalized applied forces by source, each (M,)
    f_in: np.ndarray       # (M,) generalized inertial force sum m J^T a (+ I R^T thdd)
    power_loads: float     # rate of work of usl and fpc
    power_constraints: float  # rate of work of the rheonomic constraints


class _Selector:
    """A (nel, M) matrix with at most one +-1 per row, kept as its used rows only.

    When no two used rows share a column (every chain, most models) the products
    ``S^T K S`` and ``S^T x`` are scatters into the used columns (an identity when the
    rows map onto 0..M-1 in order): one numpy call instead of two matrix products.
    """

    def __init__(self, entries, M):
        """``entries``: (rows ascending, cols, signs) as :class:`Geometry` keeps them for
        SL and SA (lists for few elements, arrays otherwise)."""
        rows, cols, signs = entries
        if isinstance(cols, list):   # few: Python's checks cost less than numpy calls
            self.injective = len(set(cols)) == len(cols)
            self.identity = (self.injective and cols == list(range(M))
                             and all(s == 1.0 for s in signs))
        else:
            self.injective = np.unique(cols).size == cols.size
            self.identity = (self.injective and cols.size == M
                             and np.array_equal(cols, np.arange(M))
                             and bool(np.all(signs == 1.0)))
        self.rows = np.asarray(rows, dtype=np.intp)
        self.cols = np.asarray(cols, dtype=np.intp)
        self.signs = np.asarray(signs, dtype=float)
        self.M = M
        self._matrix_t = None   # S^T over the used rows: only a non-injective S needs it

    @property
    def matrix_t(self):
        if self._matrix_t is None:
            n = self.rows.size
            import scipy.sparse as sp   # (only for a large S: scipy's import is 0.3 s)
            m = sp.csr_array((self.signs, (self.cols, np.arange(n))), shape=(self.M, n))
            self._matrix_t = m.toarray() if n * self.M <= 4096 else m  # small: dense is faster
        return self._matrix_t

    def spread(self, x):
        """S^T x (M,) for x over the used rows."""
        if self.identity:
            return x
        if self.injective:
            out = np.zeros(self.M)
            out[self.cols] = self.signs * x
            return out
        return self.matrix_t @ x

    def add_quadratic(self, out, K, other=None):
        """out += S^T K T (T = ``other`` selector or S itself), K over the used rows."""
        other = self if other is None else other
        if self.identity and other.identity:
            out += K
        elif self.injective and other.injective:
            out[np.ix_(self.cols, other.cols)] += np.outer(self.signs, other.signs) * K
        else:
            out += self.matrix_t @ (other.matrix_t @ K.T).T


class EquationsOfMotion:
    """Mq, f0, the reduced equations and the energy of a model, coordinate-partitioned.

    ``kin`` solves the ordinary coordinates with the primary ones held (``None``
    when every coordinate is primary); ``forces`` is a
    :class:`~dames_core.virtual_work.GeneralizedForces`.
    """

    def __init__(self, geom, masses, forces, kin, primary):
        self.geom = geom
        self.masses = masses
        self.forces = forces
        self.kin = kin
        self.M = geom.M
        self.primary = np.asarray(primary, dtype=int)
        self.n = self.primary.size
        self.gravity = masses.gravity
        self._selectors = None  # (SL, SA) as _Selector, when the numpy path first needs them
        #: (nj, nel) the joint-path incidence, dense
        self.P = dense(geom.P)
        self._R_dense = None    # d theta_joint / d phi, when the numpy path first needs it
        # W, R^T I R and the weights beyond each element of constant masses: built when
        # the numpy path first needs them (the compiled path forms its own)
        self._constant = {}
        self._W_blocks = None   # the blocks of a constant W, at the first mass_matrix()
        self._pp_index = None   # np.ix_ of the primaries, when first needed
        # every coordinate primary (a chain): B is a permutation, no product needed
        self._all_primary = kin is None or kin.unknown.size == 0
        # no ordinary coordinates and constant masses: free_accelerations() applies
        self.free = self._all_primary and not masses.has_variable
        #: the primaries are the coordinates in order (then B is the identity)
        self.identity = self.free and self.primary.tolist() == list(range(self.M))
        self._fixed = None     # (loads, drives) parts of C when #usload/#drive are constant
        self.q_last = None     # the last solution: the next Newton's starting point
        self._last = None      # (t, q, qd, qdd, B) of the last evaluation, for predict()

    def _constant_part(self, name, build):
        """A part of constant masses (None with variable masses), built once."""
        if self.masses.has_variable:
            return None
        if name not in self._constant:
            self._constant[name] = build()
        return self._constant[name]

    #: W = P^T diag(m) P of constant masses (None: variable masses)
    _W = property(lambda self: self._constant_part("W", lambda: self._weights(self.masses.m0)))
    #: R^T diag(I) R of constant inertias
    _rot = property(lambda self: self._constant_part(
        "rot", lambda: self.masses.rotation_inertia(self.masses.I0)))

    def _selector_pair(self):
        """(SL, SA) as :class:`_Selector` (the compiled path reads Geometry's entries)."""
        if self._selectors is None:
            g = self.geom
            self._selectors = (_Selector(g.SL_entries, self.M), _Selector(g.SA_entries, self.M))
        return self._selectors

    _SL = property(lambda self: self._selector_pair()[0])
    _SA = property(lambda self: self._selector_pair()[1])

    @property
    def _R(self):
        """(nj, M) d theta_joint / d phi (the compiled path never needs it)."""
        if self._R_dense is None:
            self._R_dense = self.masses.rotation_jacobian()
        return self._R_dense

    @property
    def _pp(self):
        """The (primary, primary) block's index of Mq."""
        if self._pp_index is None:
            self._pp_index = np.ix_(self.primary, self.primary)
        return self._pp_index

    def _weights(self, m):
        return self.P.T @ (m[:, None] * self.P)

    # -- Mq and f0 -----------------------------------------------------------------------
    def mass_matrix(self, q, trig=None) -> np.ndarray:
        """Mq (M, M) = sum_j m_j (Jx_j^T Jx_j + Jy_j^T Jy_j) + I_j R_j^T R_j.

        ``trig`` = ``geom.trig(q)`` (L, cos th, sin th) when the caller has it."""
        if self._W is None:
            m, I = self.masses.masses(q)
            blocks = self._blocks(self._weights(m))
            rot = self.masses.rotation_inertia(I)
        else:
            if self._W_blocks is None:
                self._W_blocks = self._blocks(self._W)
            blocks, rot = self._W_blocks, self._rot
        W_aa, W_ll, W_la = blocks
        L, c, s = self.geom.trig(q) if trig is None else trig
        out = rot.copy()
        SL, SA = self._SL, self._SA
        a, r = SA.rows, SL.rows
        # cos(th_i - th_j) = c_i c_j + s_i s_j: outer products, no (n, n) cosines
        if a.size:
            Lc, Ls = L[a] * c[a], L[a] * s[a]
            SA.add_quadratic(out, W_aa * (Lc[:, None] * Lc + Ls[:, None] * Ls))
        if r.size:
            cr, sr = c[r], s[r]
            SL.add_quadratic(out, W_ll * (cr[:, None] * cr + sr[:, None] * sr))
            if a.size:
                # K_LA = L_j sin(th_i - th_j) = s_i (L c)_j - c_i (L s)_j
                cross = np.zeros_like(out)
                SL.add_quadratic(cross, W_la * (sr[:, None] * Lc - cr[:, None] * Ls), SA)
                out += cross + cross.T
        return out

    def _blocks(self, W):
        """The sub-blocks of W = P^T diag(m) P over the angle and length rows."""
        a, r = self._SA.rows, self._SL.rows
        return W[np.ix_(a, a)], W[np.ix_(r, r)], W[np.ix_(r, a)]

    def inertial_force(self, q, qd, qdd) -> np.ndarray:
        """f_in (M,) = sum_j m_j J_j^T a_j + I_j R_j^T thdd_j at the accelerations qdd."""
        m, I = self.masses.masses(q)
        _, _, acc = self.geom.joint_kinematics(q, qd, qdd)
        # J^T (m a) through the element terms: P^T first, then d v / d phi^T
        u = self.P.T @ (m[:, None] * acc)           # (nel, 2)
        L, c, s = self.geom.trig(q)
        along = c * u[:, 0] + s * u[:, 1]            # d v/d L . u
        across = L * (c * u[:, 1] - s * u[:, 0])      # d v/d th . u
        return (self._spread(along, across)
                + self._R.T @ (I * (self._R @ qdd)))

    def _spread(self, along, across):
        """SL^T along + SA^T across (M,), both given per element."""
        f = np.zeros(self.M)
        if self._SL.rows.size:
            f = f + self._SL.spread(along[self._SL.rows])
        if self._SA.rows.size:
            f = f + self._SA.spread(across[self._SA.rows])
        return f

    # -- one evaluation --------------------------------------------------------------------
    def kinematic_state(self, t, q_guess, qd_p):
        """Coordinate partitioning: q, qd, qdd0 and B with the primaries' q and qd given."""
        M = self.M
        qd_full = np.zeros(M)
        qd_full[self.primary] = qd_p
        if self._all_primary:
            return (np.array(q_guess, float), qd_full, np.zeros(M), self._full_identity())
        kin = self.kin
        # J and F_t of Newton's confirming evaluation: no second pass of the constraints
        q, J, Ft = kin.solve_configuration(t, q_guess, qd_full)
        qd = kin.solve_velocity(t, q, qd_full, J=J, Ft=Ft)     # factors J_o once
        qdd0 = kin.solve_acceleration(t, q, qd, None, J=J)
        B = kin.variation_matrix(t, q, qd, J=J)
        return q, qd, qdd0, B

    def free_accelerations(self, t, y_q, y_qd):
        """(qdd_p, power of usl and fpc) of a model whose coordinates are all primary:
        :meth:`evaluate`'s reduced equations with no constraint to solve (B selects the
        primaries, qdd0 = 0), without Newton and without a DynState."""
        if self.identity:
            q, qd = np.array(y_q, float), np.array(y_qd, float)
        else:
            q, qd = np.zeros(self.M), np.zeros(self.M)
            q[self.primary], qd[self.primary] = y_q, y_qd
        parts = self.forces.load_parts(t, q, qd.copy())
        applied = parts["loads"] + parts["drives"]
        f0 = self.inertial_force(q, qd, np.zeros(self.M))
        qdd_p, _ = self.reduced_accelerations(t, q, None, parts["weights"] + applied - f0)
        return qdd_p, float(applied @ qd)

    def fixed_user_parts(self, t, q):
        """The usl and fpc parts of C (M,) when they are constant (both sections
        constant and #usload sets nothing), else None; ``t``, ``q``: a state to run the
        sections at (at rest)."""
        self._user_parts(t, np.asarray(q, float), np.zeros(self.M))
        return self._fixed

    def _user_parts(self, t, q, qd):
        """The usl and fpc parts of C (M,); kept once when both sections are constant
        and #usload sets nothing (usl loads follow the joints, fpc does not)."""
        if self._fixed is not None:
            return self._fixed
        values = self.forces.user_values(t, q, qd.copy())
        parts = self.forces.load_parts(t, q, qd, weights=False, values=values)
        out = parts["loads"] + parts["drives"]
        uc = self.forces.uc
        if uc.constant("usload") and uc.constant("drive") and not values[0]:
            self._fixed = out     # (values[0]: the usl values that are not zero)
        return out

    def _full_identity(self):
        B = np.zeros((self.M, self.n))
        B[self.primary, np.arange(self.n)] = 1.0
        return B

    def predict(self, t, y_q):
        """Newton's starting point: the last state's second-order Taylor step to ``t``
        (q0 + h qd0 + h^2/2 qdd0: on the motion, the constraints hold to O(h^3)),
        moved along B0 to the primaries asked for (first order in the distance of
        ``y_q`` from that step: an integrator's stages lie close to the motion), so one
        correction usually suffices."""
        if self._last is None:   # the first call: the caller's q_last (the estimates)
            guess = np.zeros(self.M) if self.q_last is None else np.array(self.q_last, float)
        else:
            t0, q0, qd0, qdd0, B0 = self._last
            p = self.primary
            h = t - t0
            step = q0 + h * qd0 + (0.5 * h * h) * qdd0
            guess = step + B0 @ (y_q - step[p])
        guess[self.primary] = y_q
        return guess

    def evaluate(self, t, y_q, y_qd, q_guess=None, accelerations=None) -> DynState:
        """The state at (t, q_p, qd_p); ``accelerations(t, q, qd, qdd0, B, parts) -> qdd_p``
        overrides the reduced solve (the thesis formulation)."""
        if q_guess is None:
            guess = self.predict(t, np.asarray(y_q, float))
        else:
            guess = np.array(q_guess, float)
            guess[self.primary] = y_q
        q, qd, qdd0, B = self.kinematic_state(t, guess, y_qd)
        self.q_last = q.copy()
        parts = self.forces.load_parts(t, q, qd.copy())
        C = parts["weights"] + parts["loads"] + parts["drives"]
        f0 = self.inertial_force(q, qd, qdd0)
        if accelerations is None:
            qdd_p, Mq = self.reduced_accelerations(t, q, B, C - f0)
            dqdd = B @ qdd_p
            f_in = f0 + Mq @ dqdd          # f_in is linear in the accelerations
        else:
            qdd_p = accelerations(t, q, qd, qdd0, B, parts)
            dqdd = B @ qdd_p
            f_in = self.inertial_force(q, qd, qdd0 + dqdd)
        qdd = qdd0 + dqdd
        self._last = (t, self.q_last, qd, qdd, B)
        # the rheonomic constraints work only through the velocity they prescribe
        qd_rheo = qd - B @ qd[self.primary]
        p_cons = float(qd_rheo @ (f_in - C)) if np.any(qd_rheo) else 0.0
        return DynState(t, q, qd, qdd, B, qdd0, parts, f_in,
                        float((parts["loads"] + parts["drives"]) @ qd), p_cons)

    def reduced_accelerations(self, t, q, B, rhs) -> np.ndarray:
        """(qdd_p, Mq): (B^T Mq B) qdd_p = B^T rhs by Cholesky (every coordinate primary:
        B selects them, and may be None); a primary without inertia fails with the
        coordinates that carry none."""
        Mq = self.mass_matrix(q)
        if self._all_primary:
            return self._cholesky_solve(t, Mq[self._pp], rhs[self.primary]), Mq
        return self._cholesky_solve(t, B.T @ Mq @ B, B.T @ rhs), Mq

    def _cholesky_solve(self, t, Mr, b):
        """Mr x = b by Cholesky; a primary without inertia fails with its coordinates."""
        # LAPACK directly: the scipy wrappers cost more than a small factorisation
        c, info = lapack.dpotrf(Mr, lower=False, clean=False)
        if info == 0:
            x, info = lapack.dpotrs(c, b, lower=False)
            if info == 0:
                return x
        w = np.linalg.eigvalsh(Mr) if np.all(np.isfinite(Mr)) else np.array([np.nan])
        null = [f"phi{self.primary[i] + 1}" for i in
                np.flatnonzero(np.abs(np.diag(Mr)) <= 1e-12 * max(1.0, np.abs(Mr).max()))]
        raise AnalysisFailure(
            "the reduced mass matrix is singular: some primary motion moves no mass or "
            f"inertia ({', '.join(null) or 'a combination of primaries'}; smallest "
            f"eigenvalue {w.min():.3g})", time=t, details={"coordinates": null})

    # -- energy ----------------------------------------------------------------------------
    def energy(self, q, qd, qdd=None):
        """(kinetic, potential) of the lumped masses and inertias; with ``qdd`` (which
        they do not depend on) the joints' terms are those an output row shares."""
        m, I = self.masses.masses(q)
        if qdd is None:
            v, vd, _ = self.geom.element_derivatives(q, qd)
            pos, vel = self.P @ v, self.P @ vd
        else:
            pos, vel, _ = self.geom.joint_kinematics(q, qd, qdd)
        thd = self._R @ qd
        T = 0.5 * float(m @ (vel[:, 0] ** 2 + vel[:, 1] ** 2) + I @ (thd ** 2))
        V = self.gravity * float(m @ pos[:, 1])
        return T, V
