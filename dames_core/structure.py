"""The line-element structure (thesis 3.2.1-3.2.3, 3.3): Ke = A S A^T, K X = P, Pe.

Every non-virtual element is an Euler-Bernoulli beam with axial stiffness.  Its
six freedoms (N1..N6) are the rotation (CCW positive) and the translations along
the x', y' axes of its initial end (axes at angle gamma_i from global x), then the
same at its terminal end (gamma_t).  With the element direction e = (cos a, sin a),
its normal n = (-sin a, cos a) and the end displacements u = X_x' c(gamma) +
X_y' c(gamma + 90 deg), the natural deformations are

    d   = (u_t - u_i) . e             axial extension
    b_i = X1 - psi,  b_t = X4 - psi   end rotations relative to the chord,
    psi = (u_t - u_i) . n / L         chord rotation,

so (d, b_i, b_t) = A^T Xe, and the natural loads (axial force N, initial and terminal
moments M_i, M_t) = S (d, b_i, b_t) with S = diag(EA/L, EI/L [[4, 2], [2, 4]]).
Virtual work gives Pe = A (N, M_i, M_t) = A S A^T Xe = Ke Xe: the loads acting *on
the element* at its six freedoms (docs/theory.md, "The line-element structure" derives it).

``Structure`` builds the index arrays once (active rows of every element slot,
the groups of held slots that make the reactions) and then, per configuration,
the element matrices for all elements at once, K over the active freedoms (dense
when small, scipy.sparse CSC when large), the solve, Pe and the reactions.  Large K
that are positive definite are factored by the sparse-cholesky accelerator
(:mod:`dames_core.accel.cholesky`) when the registry chooses it; any other K (a
mechanism, an indefinite one, odd geometry) goes to SuperLU, the reference, which
diagnoses it.
"""
from __future__ import annotations

from dataclasses import dataclass
from operator import attrgetter

import numpy as np

from . import accel
from .accel import cholesky
from .errors import AnalysisFailure
from .freedoms import KIND_TEXT, SLOTS, freedom_roles
from .geometry import Geometry, is_sparse, read_only, value_rows
from .lapack import lapack     # (scipy.linalg's routines without its package's import)

_SECTION = attrgetter("ar", "ami")   # an element's cross-section values

#: above this many active freedoms K is assembled and factored as a sparse matrix
SPARSE_FROM = 200
#: reciprocal condition number (of the diagonally scaled K) below which K is singular
RCOND_SINGULAR = 1e-12


# -- the element ------------------------------------------------------------------------
def statics_matrix(L, alpha, gamma_i, gamma_t):
    """A (n, 6, 3): column j maps natural load j (N, M_i, M_t) to the six end loads."""
    L = np.asarray(L, float)
    ci, si = np.cos(alpha - gamma_i), np.sin(alpha - gamma_i)
    ct, st = np.cos(alpha - gamma_t), np.sin(alpha - gamma_t)
    # the 18 entries flat, row by row (entry 3 i + j is A[i, j]): plain integer indices
    # cost a fraction of the list indices and stacks of a (6, 3) fill, once per row
    A = np.zeros(L.shape + (18,))
    A[..., 3], A[..., 6] = -ci, -si                  # d = (u_t - u_i) . e
    A[..., 12], A[..., 15] = ct, st
    # -psi per X2 X3 X5 X6, in both moment columns
    A[..., 4] = A[..., 5] = -si / L
    A[..., 7] = A[..., 8] = ci / L
    A[..., 13] = A[..., 14] = st / L
    A[..., 16] = A[..., 17] = -ct / L
    A[..., 1] = 1.0                                  # b_i = X1 - psi
    A[..., 11] = 1.0                                 # b_t = X4 - psi
    return A.reshape(L.shape + (6, 3))


def natural_stiffness(E, area, inertia, L):
    """S (n, 3, 3): (N, M_i, M_t) = S (d, b_i, b_t), Euler-Bernoulli with axial stiffness."""
    L = np.asarray(L, float)
    ea, ei = E * np.asarray(area, float) / L, E * np.asarray(inertia, float) / L
    S = np.zeros(ea.shape + (9,))                    # flat, as statics_matrix's A
    S[..., 0] = ea
    S[..., 4] = S[..., 8] = 4.0 * ei
    S[..., 5] = S[..., 7] = 2.0 * ei
    return S.reshape(ea.shape + (3, 3))


def element_stiffness(L, alpha, gamma_i, gamma_t, E, area, inertia):
    """Ke = A S A^T (n, 6, 6) and A (n, 6, 3), for all elements at once."""
    A = statics_matrix(L, alpha, gamma_i, gamma_t)
    S = natural_stiffness(E, area, inertia, L)
    return (A @ S) @ np.swapaxes(A, -1, -2), A, S   # (batched matmul, not a 3-operand einsum)


def _apply(M, x):
    """M x over the last two axes, (..., r, c) by (..., c) -> (..., r): the products
    summed over c in order, elementwise, so each entry is rounded alike whatever the
    leading axes and memory layout (einsum's and matmul's loops are not: one state and
    K states at once would differ in the last bit)."""
    out = M[..., 0] * x[..., None, 0]
    for c in range(1, M.shape[-1]):
        out += M[..., c] * x[..., None, c]
    return out


# -- the solved structure ------------------------------------------------------------------
@dataclass
class Solution:
    """One solved configuration (arrays over all elements, NaN for virtual ones)."""

    X: np.ndarray          # (Np,) displacements of the active freedoms (roles.active order)
    Xe: np.ndarray         # (nel, 6) element displacements N1..N6 (0 at held freedoms)
    Pe: np.ndarray         # (nel, 6) loads on each element at its freedoms, Ke Xe
    natural: np.ndarray    # (nel, 3) axial force N, moments M_i, M_t
    reactions: np.ndarray  # (n_reactions,) loads of the supports on the structure


class Structure:
    """The elastic model of a mechanism: index arrays once, K and Pe per configuration."""

    def __init__(self, model, geom: Geometry | None = None, roles=None, index=None):
        """``index``: the :attr:`index` of a structure of the same topology (an
        Assembly's), shared; else built."""
        self.geom = geom or Geometry(model)
        self.roles = roles or freedom_roles(model)
        self.E = float(model.char.el)
        self.n_active = self.roles.n_active
        #: the topology's index arrays and reaction groups (read-only, shareable)
        self.index = index if index is not None else read_only(self._index(model))
        (self.elastic, self.N, self.rows, self.end_joint, self.reaction_keys,
         self.reaction_labels, self.driving_labels, self.slot_group, self.n_reactions,
         self._held, self.driving_groups) = self.index
        els = [model.elements[i] for i in self.elastic.tolist()]
        self.area, self.inertia = value_rows(els, _SECTION, 2)
        self.sparse = self.n_active > SPARSE_FROM
        self._k_flat = None           # the assembly's index arrays, at the first stiffness()
        self._cholesky = None         # the accelerator's Solver, at the first solve it takes
        #: the accelerator the last solve took ("sparse-cholesky"), or None
        self.accelerator = None

    def _index(self, model) -> tuple:
        """The elastic elements, their freedom numbers, K rows and end joints, and the
        reaction groups: the topology's (and the supports' axes gic, gtc), as a tuple in
        the order :meth:`__init__` unpacks."""
        g = self.geom
        elastic = (~g.virtual).nonzero()[0]           # elements in the structure
        els = [model.elements[i] for i in elastic]
        N = np.array([e.N for e in els], dtype=int).reshape(-1, 6)
        rows = self._active_rows(N)
        end_joint = np.stack([g.nii[elastic], g.nti[elastic]], axis=1) \
            if elastic.size else np.zeros((0, 2), int)
        return (elastic, N, rows, end_joint, *self._reaction_groups(els, N, rows, elastic))

    # -- index arrays ------------------------------------------------------------------
    def _active_rows(self, numbers):
        """The K row of every freedom number (roles.index, sorted), -1 where not active."""
        active = np.asarray(self.roles.active, dtype=int)
        if not active.size:
            return np.full(numbers.shape, -1, dtype=int)
        at = np.minimum(np.searchsorted(active, numbers), active.size - 1)
        return np.where(active[at] == numbers, at, -1)

    def _build_assembly(self):
        """Flat positions of the Ke entries that land in K (both rows active); built
        when K is first formed (a run whose structure fails before never needs them)."""
        r = self.rows
        act = r >= 0
        ok = act[:, :, None] & act[:, None, :]
        self._k_sel = np.flatnonzero(ok)                    # into Ke (ne, 6, 6) raveled
        # entry (e, i, j) of Ke lands at row r[e, i], column r[e, j]
        ri = np.repeat(r, 6, axis=1).ravel()[self._k_sel]
        ci = np.tile(r, (1, 6)).ravel()[self._k_sel]
        self._k_rows, self._k_cols = ri, ci
        self._k_flat = ri * self.n_active + ci
        # and those of solve(): where X lands in Xe, the held slots' reaction groups
        self._x_act, self._x_take = r >= 0, np.maximum(r, 0)
        self._held_groups = self.slot_group.ravel()[self._held]

    def _reaction_groups(self, els, N, rows, elastic):
        """Held slots (restrained or primary) grouped by freedom, joint, kind and axes:
        (keys, labels, driving labels, slot -> group, count, the held slots, the driving
        groups).

        Slots of several elements that hold the same direction at the same joint
        make one reaction; translations with differently defined axes stay apart.
        """
        held_slots = np.nonzero(rows < 0)
        if not held_slots[0].size:   # no support (a chain of virtual elements): no reactions
            return ((), (), (), np.full(N.shape, -1, dtype=int), 0, np.zeros(0, np.intp),
                    np.zeros(0, dtype=int))
        keys, labels, group = {}, [], np.full(N.shape, -1, dtype=int)
        g = self.geom
        for k, s in zip(*held_slots):    # element order, then slot order
            e, (end, kind), n = els[k], SLOTS[s], int(N[k, s])
            j = int(e.nii if end == "i" else e.nti)
            axes = None if kind == "rotation" else (
                (float(e.gic), int(e.igiv)) if end == "i" else (float(e.gtc), int(e.igtv)))
            key = (n, j, kind, axes)
            if key not in keys:
                keys[key] = len(labels)
                labels.append(f"R{n} ({KIND_TEXT[kind]} at joint {j})")
            group[k, s] = keys[key]
        seen = {}
        for i, lab in enumerate(labels):             # same text for different axes: say so
            seen.setdefault(lab, []).append(i)
        for lab, idx in seen.items():
            if len(idx) > 1:
                for m, i in enumerate(idx):
                    labels[i] = f"{lab} #{m + 1}"
        reaction_keys = tuple(keys)
        held = (group.ravel() >= 0).nonzero()[0]
        # driving loads: held rotations of restrained number on elements turned by a coordinate
        drive, dlabels = [], []
        restrained = self.roles.restrained
        if any(kind == "rotation" and n == restrained for n, _, kind, _ in reaction_keys):
            turned = np.flatnonzero([int(e.ialv) != 0 for e in els])
            turned_groups = group[turned]
        for i, (n, j, kind, _) in enumerate(reaction_keys):
            if kind != "rotation" or n != restrained or not turned.size:
                continue
            members = turned[(turned_groups == i).any(axis=1)]
            if members.size:
                names = ", ".join(str(int(g.element_numbers[elastic[m]])) for m in members)
                drive.append(i)
                dlabels.append(f"T at joint {j} (rotation {n}, element {names})")
        return (reaction_keys, tuple(labels), tuple(dlabels), group, len(labels), held,
                np.array(drive, dtype=int))

    # -- per configuration ----------------------------------------------------------------
    def element_matrices(self, q, t=None):
        """Ke (ne, 6, 6), A (ne, 6, 3), S (ne, 3, 3) of the elastic elements at q; for K
        states q (K, M) (``t`` their K times), each with a leading axis K."""
        L, theta = self.geom.lengths_angles(q)
        gi, gt = self.geom.freedom_angles(q)
        k = self.elastic
        Lk = L[..., k]
        if np.any(Lk <= 0):
            at = np.flatnonzero((Lk <= 0).reshape(-1, k.size).any(axis=1))[0]
            bad = [self.geom.element_numbers[i] for i in k[Lk.reshape(-1, k.size)[at] <= 0]]
            raise AnalysisFailure(f"element(s) {', '.join(map(str, bad))} have zero or negative "
                                  f"length: no stiffness can be formed",
                                  time=t if np.ndim(q) == 1 or t is None else t[at],
                                  details={"elements": bad})
        return element_stiffness(Lk, theta[..., k], gi[..., k], gt[..., k], self.E, self.area,
                                 self.inertia)

    def stiffness(self, Ke):
        """K over the active freedoms: dense (Np, Np) or sparse CSC; of K states' Ke
        (K, ne, 6, 6), dense (K, Np, Np)."""
        n = self.n_active
        if self._k_flat is None:
            self._build_assembly()
        if Ke.ndim == 4:       # K states: each one's entries in bins of its own
            data = Ke.reshape(Ke.shape[0], -1)[:, self._k_sel]
            flat = self._k_flat + (n * n) * np.arange(Ke.shape[0])[:, None]
            return np.bincount(flat.ravel(), weights=data.ravel(),
                               minlength=Ke.shape[0] * n * n).reshape(Ke.shape[0], n, n)
        data = Ke.ravel()[self._k_sel]
        if self.sparse:
            import scipy.sparse as sp   # (a large K only: scipy's import is 0.3 s of CPU)
            return sp.csc_array((data, (self._k_rows, self._k_cols)), shape=(n, n))
        return np.bincount(self._k_flat, weights=data, minlength=n * n).reshape(n, n)

    def solve(self, q, P, P_held=None, t=None) -> Solution:
        """K X = P, then Xe, Pe = Ke Xe, the natural loads and the reactions.

        ``P`` (Np,) are the loads on the active freedoms, ``P_held`` (n_reactions,)
        the applied loads that fall on held freedoms (they go to the reactions).

        Of K states at once: q (K, M), P (K, Np), P_held (K, n_reactions) or None and
        ``t`` their K times; every array of the Solution then has a leading axis K.
        The same formulas over the states (one numpy call each for all of them, the
        LAPACK solve state by state): an output row costs a fraction (forward
        dynamics' rows, docs/performance.md).  A failure names a state that fails, with
        its time (not always the first: the lengths of all are checked before any
        solve; a caller that needs the first solves state by state after a failure).
        """
        many = np.ndim(q) == 2
        if many and t is None:
            t = [None] * len(q)
        if many and self.sparse:      # (large: state by state; the solve dominates)
            sols = [self.solve(qi, Pi, None if P_held is None else P_held[i], t=t[i])
                    for i, (qi, Pi) in enumerate(zip(q, P))]
            return Solution(*(np.stack([getattr(s, f) for s in sols])
                              for f in ("X", "Xe", "Pe", "natural", "reactions")))
        Ke, A, S = self.element_matrices(q, t)
        K = self.stiffness(Ke)
        P = np.asarray(P, float)
        if many:
            X = np.empty(P.shape)
            for i in range(len(X)):
                X[i] = self._finite(self._solve_linear(K[i], P[i], t[i], q[i]), t[i])
        else:
            X = self._finite(self._solve_linear(K, P, t, q), t)
        Xe = np.where(self._x_act, X[..., self._x_take] if X.size else 0.0, 0.0)
        Pe = _apply(Ke, Xe)
        nat = _apply(S, _apply(np.swapaxes(A, -1, -2), Xe))
        if many:                      # each state's reactions in bins of its own
            nr, k = self.n_reactions, len(X)
            groups = self._held_groups + nr * np.arange(k)[:, None]
            R = np.bincount(groups.ravel(), weights=Pe.reshape(k, -1)[:, self._held].ravel(),
                            minlength=k * nr).reshape(k, nr)
        else:
            R = np.bincount(self._held_groups, weights=Pe.ravel()[self._held],
                            minlength=self.n_reactions)
        if P_held is not None:
            R = R - P_held
        nel = self.geom.nel
        if self.elastic.size == nel:     # every element elastic: the arrays as they are
            return Solution(X=X, Xe=Xe, Pe=Pe, natural=nat, reactions=R)
        lead = Xe.shape[:-2]
        Xe_all, Pe_all, nat_all = (np.full(lead + (nel, w), np.nan) for w in (6, 6, 3))
        (Xe_all[..., self.elastic, :], Pe_all[..., self.elastic, :],
         nat_all[..., self.elastic, :]) = Xe, Pe, nat
        return Solution(X=X, Xe=Xe_all, Pe=Pe_all, natural=nat_all, reactions=R)

    def _finite(self, X, t):
        """X, or the failure of displacements that overflowed (not finite numbers)."""
        if np.isfinite(X).all():
            return X
        bad = [self.roles.active[i] for i in np.flatnonzero(~np.isfinite(X))]
        # an overflow: the results would be NaN or inf, silently
        raise AnalysisFailure(f"the displacements of freedoms {', '.join(map(str, bad))} "
                              f"are not finite numbers: the loads (or the displacements "
                              f"they cause) overflowed; check the loads' magnitudes",
                              time=t, details={"freedoms": bad})

    def driving_loads(self, reactions):
        """The torques of the motors at held rotations of elements turned by a coordinate
        (of each state's reactions, for K states)."""
        return np.asarray(reactions)[..., self.driving_groups]

    # -- the linear solve and its diagnosis ---------------------------------------------------
    def _solve_linear(self, K, P, t, q=None):
        n = self.n_active
        if n == 0:
            return np.zeros(0)
        d = K.diagonal()
        scale = d.max(initial=0.0)
        zero = np.flatnonzero(d <= 1e-14 * scale) if scale > 0 else np.arange(n)
        if zero.size:
            raise self._mechanism(np.eye(n)[:, zero], t, "they have no stiffness at all")
        s = 1.0 / np.sqrt(d)                 # symmetric scaling: units of rotations vs lengths
        Ps = P * s
        if self.sparse:
            Ks = K.copy()
            Ks.data *= s[Ks.indices] * np.repeat(s, np.diff(Ks.indptr))
            if accel.choose("sparse-cholesky", n):
                if self._cholesky is None:
                    self._cholesky = cholesky.Solver()
                X = self._cholesky.solve(Ks, Ps, lambda: self._freedom_positions(q),
                                         RCOND_SINGULAR)
                if X is not None:
                    self.accelerator = "sparse-cholesky"
                    return X * s
            self.accelerator = None
            import scipy.sparse.linalg as spla   # (a large K only, as stiffness())
            try:
                # K is symmetric: a symmetric ordering halves the fill; partial pivoting
                # is kept so a mechanism still shows in U
                lu = spla.splu(Ks, permc_spec="MMD_AT_PLUS_A")
            except RuntimeError:
                raise self._mechanism(self._null_space(Ks), t) from None
            u = np.abs(lu.U.diagonal())
            if u.min(initial=np.inf) < RCOND_SINGULAR * u.max(initial=0.0):
                raise self._mechanism(self._null_space(Ks), t)
            return lu.solve(Ps) * s
        Ks = K * np.outer(s, s)
        # LAPACK directly (what lu_factor and lu_solve call): their wrappers cost more
        # than the factorisation of a small K, once per output row; info > 0 is an
        # exactly singular U
        lu, piv, info = lapack.dgetrf(Ks)
        anorm = np.abs(Ks).sum(axis=0).max()
        rcond = lapack.dgecon(lu, anorm, norm="1")[0]
        if info != 0 or not np.isfinite(rcond) or rcond < RCOND_SINGULAR:
            raise self._mechanism(self._null_space(Ks), t)
        return lapack.dgetrs(lu, piv, Ps)[0] * s

    def _freedom_positions(self, q):
        """(Np, 2): the mean position of the joints where each active freedom is used."""
        if q is None or (self.end_joint < 0).any():
            return None
        xy = self.geom.joint_positions(q)
        rows = self.rows.ravel()
        joints = np.repeat(self.end_joint, 3, axis=1).ravel()
        ok = rows >= 0
        count = np.bincount(rows[ok], minlength=self.n_active)
        pos = np.stack([np.bincount(rows[ok], weights=xy[joints[ok], k],
                                    minlength=self.n_active) for k in (0, 1)], axis=1)
        pos /= np.maximum(count, 1)[:, None]
        return pos if np.isfinite(pos).all() else None

    def _null_space(self, Ks):
        """(Np, k): a basis of the near-null space of the scaled K, orthonormal columns.

        Small K: the eigenvectors of eigenvalues below 1e-11 of the largest.  Large
        (sparse) K: two steps of inverse iteration with a shift of 1e-10 (the scaled
        diagonal is 1), which leaves a random start vector in the near-null space (one
        column: the modes are not told apart there).
        """
        if not is_sparse(Ks) or Ks.shape[0] <= 2000:
            Kd = Ks.toarray() if is_sparse(Ks) else Ks
            w, V = np.linalg.eigh(0.5 * (Kd + Kd.T))
            tol = max(RCOND_SINGULAR * 10 * np.abs(w).max(initial=0.0), 1e-300)
            null = V[:, np.abs(w) <= tol]
            return null if null.shape[1] else V[:, :1]
        import scipy.sparse as sp             # (a large K only, as stiffness())
        import scipy.sparse.linalg as spla
        n = Ks.shape[0]
        lu = spla.splu((Ks + 1e-10 * sp.eye_array(n)).tocsc())
        v = np.random.default_rng(0).standard_normal(n)
        for _ in range(2):
            v = lu.solve(v)
            v /= np.abs(v).max()
        return (v / np.linalg.norm(v))[:, None]

    def _restraints(self, null) -> tuple:
        """(per mode, the rows that would hold it, best first; the modes left over) for
        the fewest freedoms whose restraint holds every mode of ``null`` (an orthonormal
        basis of the near-null space of the scaled K).

        Greedy: restraining row i leaves the null vectors with no component there,
        ``null @ (basis of the null space of null[i])``: one mode fewer whenever
        ``null[i]`` is not 0 (the rank re-tested on the basis, exactly).  Each time a row
        that moves is restrained: first those whose element end holds most of its other
        directions with the restrained number (a forgotten restraint, as a motor's
        rotation on a ground pin, sits at an end that is otherwise held), then the one
        with the largest component; the others of that rank with at least half its
        component are the alternatives ("restrain one of"), unless another mode
        restrains them."""
        held = self._held_neighbours()
        modes = []
        N = np.asarray(null, float)
        while N.shape[1] and len(modes) < 12:
            weight = np.sqrt((N ** 2).sum(axis=1))
            moving = weight > 1e-6 * weight.max(initial=0.0)
            if not moving.any():
                break
            w = np.where(moving & (held == held[moving].max()), weight, 0.0)
            order = np.argsort(-w, kind="stable")
            best = int(order[0])
            modes.append([int(i) for i in order[:4] if w[i] >= 0.5 * w[best]])
            _, _, vt = np.linalg.svd(N[best][None, :])
            N = N @ vt[1:].T   # the null vectors that do not move row ``best``
        chosen = {m[0] for m in modes}   # (an alternative another mode needs is none)
        return [m[:1] + [i for i in m[1:] if i not in chosen] for m in modes], N.shape[1]

    def _held_neighbours(self) -> np.ndarray:
        """(Np,) for each active freedom, the most directions an element end where it
        sits holds with the restrained number (0..2)."""
        ends = (self.N == self.roles.restrained).reshape(-1, 2, 3).sum(axis=2)   # (ne, 2)
        per_slot = np.repeat(ends, 3, axis=1)                                   # (ne, 6)
        out = np.zeros(self.n_active, int)
        act = self.rows >= 0
        np.maximum.at(out, self.rows[act], per_slot[act])
        return out

    def _mechanism(self, null, t, why=None):
        """The AnalysisFailure of a singular K: what to restrain, mode by mode (``null``:
        the near-null space of the scaled K, its rows the active freedoms)."""
        active, label = self.roles.active, self.roles.label
        weight = np.sqrt((np.asarray(null) ** 2).sum(axis=1))
        nums = [active[i] for i in np.flatnonzero(weight > 1e-6 * weight.max(initial=0.0))]
        modes, left = self._restraints(null)
        k = len(modes) + left
        moving = ", ".join(map(str, nums[:12])) + (f" and {len(nums) - 12} more"
                                                   if len(nums) > 12 else "")
        if all(len(m) == 1 for m in modes):
            what = "restrain " + ", ".join(f"{active[m[0]]} ({label(active[m[0]])})"
                                           for m in modes)
        else:
            what = "; and ".join("restrain one of: " + ", ".join(
                f"{active[i]} ({label(active[i])})" for i in m) for m in modes)
        if left:
            what += f" (and {left} more mode{'s' if left > 1 else ''})"
        one = len(modes) == 1
        msg = (f"{k} mode{'s' if k > 1 else ''} of motion {'are' if k > 1 else 'is'} not "
               f"restrained: the structure is a mechanism under these loads (the stiffness "
               f"matrix is singular{': ' + why if why else ''}; freedoms {moving} move). "
               f"To hold {'it' if k == 1 else 'them'}, {what} (give {'it' if one else 'each'} "
               f"the restrained number {self.roles.restrained}) or connect "
               f"{'it' if one else 'them'} to the structure")
        return AnalysisFailure(msg, time=t, details={
            "freedoms": nums, "restrain": [[active[i] for i in m] for m in modes]})
