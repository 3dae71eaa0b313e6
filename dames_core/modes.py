"""Natural frequencies and mode shapes (issue 19; docs/theory.md, "Natural frequencies
and mode shapes").

* **The elastic structure at a configuration**: K u = w^2 M u over the active elastic
  freedoms, K the static solve's (:class:`~dames_core.structure.Structure`: the same
  restraints, the same diagnosis of a mechanism), M diagonal: each joint's lumped mass
  on the translations of its first elastic element end (element order: the end its
  mass rides, as the joint deflection reads it), its moment of inertia on the rotation
  of the element its inertia turns with (:class:`~dames_core.inertia.MassModel`) or,
  when that one is not elastic at the joint, of that first end.  The mechanism
  builder's link masses sit at their centre-of-mass joints on stiff elastic arms, so
  they act as any joint mass.  Freedoms without mass are condensed statically (Guyan,
  exact for massless freedoms): dense for small structures, and implicitly by the
  shift-invert Lanczos iteration (:func:`scipy.sparse.linalg.eigsh`, sigma = 0, M
  positive semi-definite) for large ones.
* **Along a run** (option ``modes = K``): at every output step, the K lowest
  frequencies (Hz) and their mass-normalized shapes, continued from step to step (order
  by the modal assurance criterion's best matching, sign by the product with the
  previous step's shape); then the quasi-static check against the run's own motion.
* **Small oscillations about an equilibrium** (kd = 3): H v = w^2 M_red v with H the
  reduced stiffness of the stability test and M_red = B^T Mq B.

:func:`eigenpairs` is the one home of the eigenproblem (with its condensation).
"""
from __future__ import annotations

import math
import re

import numpy as np

from .errors import AnalysisFailure, UsageError

#: a freedom (or coordinate) whose mass is at most this times the largest is massless
MASSLESS = 1e-14
#: w^2 at most this times the largest stiffness-to-mass ratio is a rigid-body mode
RIGID = 1e-10
#: a spectral line of a coordinate counts when its amplitude is at least this fraction
#: of that coordinate's largest line
SIGNIFICANT = 0.02
#: a coordinate takes part in the spectrum when it moves (apart from its mean speed)
#: by more than this times max(1, its largest magnitude)
MOVES = 1e-6
#: a coordinate is a constant-speed crank when it departs from its straight line by
#: less than this times the angle it turns
STEADY = 1e-6
#: mode shapes along a run are kept up to this many numbers (n * K * Np)
MAX_SHAPE_VALUES = 5 * 10**7
#: the Lanczos iteration's relative accuracy of the eigenvalues (the shapes' residuals
#: |K u - w^2 M u| / |K u| come out near 1e-10 on a 10^4-freedom frame)
EIGSH_TOL = 1e-10
#: the default ratio f1 / (highest motion frequency) below which the check warns
DEFAULT_RATIO = 5.0


def requested(opts) -> int:
    """The ``modes`` run option: how many modes each output step gets (0: none)."""
    k = opts.get("modes", 0) or 0
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
        raise UsageError(f"modes must be a whole number >= 0 (how many natural frequencies "
                         f"each output step gets), not {k!r}")
    return int(k)


def ratio_setting(opts) -> float:
    """The ``quasi_static_ratio`` run option (> 0)."""
    r = opts.get("quasi_static_ratio", DEFAULT_RATIO)
    try:
        r = float(r)
    except (TypeError, ValueError):
        r = float("nan")
    if not r > 0 or not math.isfinite(r):
        raise UsageError(f"quasi_static_ratio must be a number > 0 (the factor f1 must keep "
                         f"above the motion's highest frequency), not "
                         f"{opts.get('quasi_static_ratio')!r}")
    return r


# -- the eigenproblem ------------------------------------------------------------------------
def eigenpairs(K, M, k, sparse=False, singular=None):
    """The k lowest (w^2 (k',), shapes (k', n)) of K u = w^2 M u, shapes M-normalized,
    k' = min(k, number of freedoms with mass).

    ``M``: (n,) a diagonal, or (n, n) dense.  Freedoms without mass are condensed
    statically (Guyan: K_r = K_mm - K_ms K_ss^-1 K_sm, u_s = -K_ss^-1 K_sm u_m), exact
    for massless freedoms; ``sparse`` (K a scipy sparse matrix, M a diagonal): the
    shift-invert Lanczos iteration at sigma = 0, whose operator K^-1 M does the same.
    ``singular()``: raises the diagnosis of a singular K (a mechanism), called when K
    cannot be factored or a rigid-body mode (w^2 ~ 0) shows."""
    diagonal = np.ndim(M) == 1
    d = np.asarray(M, float) if diagonal else np.diag(np.asarray(M, float))
    n = d.size
    massive = d > MASSLESS * max(d.max(initial=0.0), 1e-300)
    if not diagonal:   # a coordinate is massless when its whole row is
        Mf = np.asarray(M, float)
        massive = np.abs(Mf).max(axis=1, initial=0.0) > \
            MASSLESS * max(np.abs(Mf).max(initial=0.0), 1e-300)
    nm = int(massive.sum())
    k = min(int(k), nm)
    if k <= 0 or n == 0:
        return np.zeros(0), np.zeros((0, n))
    kd = K.diagonal()
    scale = max(float(np.max(np.abs(kd[massive]) / np.where(massive, d, 1.0)[massive])),
                1e-300)
    import scipy.sparse as sp      # (scipy's modules: only runs that ask for modes)
    if sparse and diagonal and k < nm - 1 and nm > 1:
        w2, U = _shift_invert(K, d, k, singular)
    else:
        w2, U = _dense(K.toarray() if sp.issparse(K) else np.asarray(K, float),
                       d if diagonal else np.asarray(M, float), massive, k, singular)
    if w2.size and w2[0] <= RIGID * scale and singular is not None:
        singular()
    return w2, U


def _shift_invert(K, d, k, singular):
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla
    K = sp.csc_array(K)
    try:
        # K^-1 by SuperLU in its symmetric mode (a symmetric ordering, diagonal pivots:
        # K is positive definite unless a mechanism, which fails here or shows as a
        # rigid-body mode); about half the time of eigsh's own general LU
        lu = spla.splu(K, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
        op = spla.LinearOperator(K.shape, matvec=lambda x: lu.solve(np.asarray(x, float)),
                                 dtype=float)
        w2, V = spla.eigsh(K, k=k, M=sp.diags_array(d).tocsc(), sigma=0.0, which="LM",
                           OPinv=op, tol=EIGSH_TOL)
    except RuntimeError:   # splu: K is exactly singular
        if singular is not None:
            singular()
        raise AnalysisFailure("the stiffness matrix is singular: no natural frequencies") \
            from None
    except spla.ArpackNoConvergence as exc:
        raise AnalysisFailure(f"the eigenvalue iteration did not converge ({exc}); ask for "
                              f"fewer modes") from None
    order = np.argsort(w2)
    V = V[:, order].T
    V /= np.sqrt(np.einsum("ij,j,ij->i", V, d, V))[:, None]
    return w2[order], V


def _dense(K, M, massive, k, singular):
    m, s = np.flatnonzero(massive), np.flatnonzero(~massive)
    diagonal = M.ndim == 1
    Kmm = K[np.ix_(m, m)]
    if s.size:
        try:        # (numpy's solvers: scipy's wrappers cost more than a small solve)
            X = np.linalg.solve(K[np.ix_(s, s)], K[np.ix_(s, m)])
        except np.linalg.LinAlgError:
            X = None
        if X is None or not np.all(np.isfinite(X)):
            if singular is not None:
                singular()
            raise AnalysisFailure("the freedoms without mass form a mechanism: no natural "
                                  "frequencies")
        Kr = Kmm - K[np.ix_(m, s)] @ X
    else:
        Kr, X = Kmm, None
    Kr = 0.5 * (Kr + Kr.T)
    if diagonal:    # M_mm diagonal: the standard problem of D^-1/2 K_r D^-1/2
        r = 1.0 / np.sqrt(M[m])
        w2, V = np.linalg.eigh(r[:, None] * Kr * r)
        w2, Um = w2[:k], r[:, None] * V[:, :k]
    else:
        import scipy.linalg as sla
        Mmm = M[np.ix_(m, m)]
        w2, Um = sla.eigh(Kr, 0.5 * (Mmm + Mmm.T), subset_by_index=[0, k - 1])
    U = np.zeros((K.shape[0], k))
    U[m] = Um
    if X is not None:
        U[s] = -X @ Um
    return w2, U.T


def hertz(w2) -> np.ndarray:
    """f = sqrt(w^2) / 2 pi (round-off below zero: 0 Hz)."""
    return np.sqrt(np.maximum(np.asarray(w2, float), 0.0)) / (2.0 * np.pi)


# -- the structure's mass ------------------------------------------------------------------------
class StructureModes:
    """The modes of an assembly's structure at any configuration."""

    def __init__(self, structure, masses):
        self.structure, self.masses = structure, masses
        st = structure
        ends = st.end_joint.ravel()                      # element order, i then t
        joints, first = np.unique(ends, return_index=True)
        e, end = first // 2, first % 2
        self.joints = joints                             # joint rows reached
        self.tx = st.rows[e, 1 + 3 * end]                # K rows (-1: held) of the
        self.ty = st.rows[e, 2 + 3 * end]                # representative end
        rot = st.rows[e, 3 * end]
        # the inertia turns with its path's last element: its rotation at the joint
        pos = np.full(st.geom.nel, -1)
        pos[st.elastic] = np.arange(st.elastic.size)
        r = masses.rot_element[joints]
        p = np.where(r >= 0, pos[np.maximum(r, 0)], -1)
        at_i = (p >= 0) & (st.end_joint[np.maximum(p, 0), 0] == joints)
        at_t = (p >= 0) & (st.end_joint[np.maximum(p, 0), 1] == joints)
        own = np.where(at_i, st.rows[np.maximum(p, 0), 0],
                       np.where(at_t, st.rows[np.maximum(p, 0), 3], -1))
        # (held there, the inertia turns with the support: it takes no freedom)
        self.rot = np.where(at_i | at_t, own, rot)

    def mass(self, q) -> np.ndarray:
        """(Np,) the diagonal of M at q (variable masses included)."""
        m, I = self.masses.masses(q)
        n = self.structure.n_active
        out = np.zeros(n)
        for rows, values in ((self.tx, m), (self.ty, m), (self.rot, I)):
            ok = rows >= 0
            np.add.at(out, rows[ok], values[self.joints][ok])
        return out

    def at(self, q, k, t=None):
        """(frequencies (k',) Hz, shapes (k', Np), the mass diagonal) at q."""
        st = self.structure
        Ke, _, _ = st.element_matrices(q, t)
        K = st.stiffness(Ke)
        d = self.mass(q)

        def singular():    # the static solve's diagnosis of a mechanism
            st._solve_linear(K, np.zeros(st.n_active), t, q)
            raise AnalysisFailure("the stiffness matrix is singular: the structure has a "
                                  "rigid-body mode", time=t)
        w2, U = eigenpairs(K, d, k, sparse=st.sparse, singular=singular)
        return hertz(w2), U, d


class Continuation:
    """Mode shapes followed from step to step.  Each step is given one mode more than it
    keeps (a mode from above may cross into the K followed).  Shapes of (nearly) equal
    frequencies span one eigenspace: they are first turned within it to the previous
    shapes they overlap most (the orthogonal Procrustes rotation); then the previous
    step's K modes are matched to this step's by the modal assurance criterion (MAC,
    the best assignment) and each sign follows its M-product with the previous shape.
    The first step keeps the K lowest, ascending, each shape's largest component
    positive."""

    #: frequencies within this relative distance make one eigenspace
    CLUSTER = 1e-6

    def __init__(self, k: int):
        self.k = k
        self.prev = None

    def follow(self, f, U, d):
        """(f (k',), U (k', Np)) kept of the modes found (f ascending, k + 1 of them
        where the structure has them)."""
        k = min(self.k, f.size)
        P = self.prev
        if P is None or P.shape[0] != k:
            f, U = f[:k], U[:k]
            big = np.argmax(np.abs(U), axis=1)
            U = U * np.sign(U[np.arange(len(U)), big])[:, None]
        else:
            from scipy.optimize import linear_sum_assignment   # (only a run with modes)
            U = self._turned(f, U.copy(), d, P)
            C = P @ (d * U).T
            norm = np.outer(np.einsum("ij,j,ij->i", P, d, P), np.einsum("ij,j,ij->i", U, d, U))
            _, col = linear_sum_assignment(-(C ** 2 / np.maximum(norm, 1e-300)))
            f, U = f[col], U[col]
            s = np.sign(np.einsum("ij,j,ij->i", P, d, U))
            U = U * np.where(s == 0, 1.0, s)[:, None]
        self.prev = U
        return f, U

    def _turned(self, f, U, d, P):
        start = 0
        while start < f.size:
            end = start + 1
            while end < f.size and f[end] - f[start] <= self.CLUSTER * max(f[start], 1e-300):
                end += 1
            c = end - start
            if c > 1:
                W = U[start:end] @ (d * P).T                     # (c, K) overlaps
                near = np.argsort(-np.linalg.norm(W, axis=0))[:c]
                A, _, Bt = np.linalg.svd(W[:, near])
                U[start:end] = (A @ Bt).T @ U[start:end]
            start = end
        return U


# -- along a run -------------------------------------------------------------------------------
def add_to_run(setup, b) -> None:
    """``extras['frequencies']`` (n, K) Hz and ``extras['mode_shapes']`` (n, K, Np) of the
    rows of builder ``b`` (kinematic, inverse, forward, static runs), the quasi-static
    check's warning and ``info['motion_frequencies']``.  A step whose structure has no
    modes (a mechanism there) gets NaN and one warning."""
    k = requested(setup.opts)
    if not k or setup.kind == "equilibrium":
        return
    ratio = ratio_setting(setup.opts)
    asm = setup.assembly
    st = asm.structure()
    if not st.elastic.size:
        b.warnings.append("no natural frequencies: every element is virtual (ar = ami = 0), "
                          "there is no structure")
        return
    model = StructureModes(st, asm.masses())
    n, cap, Np = b.count + b.pending, b.capacity, st.n_active
    keep_shapes = n * k * Np <= MAX_SHAPE_VALUES
    freqs = np.full((cap, k), np.nan)
    shapes = np.full((cap, k, Np), np.nan) if keep_shapes else None
    cont, failed = Continuation(k), None
    for i in range(n):
        q, t = b.q[i], float(b.t[i])
        if not np.all(np.isfinite(q)):
            continue
        try:
            f, U, d = model.at(q, k + 1, t)
        except AnalysisFailure as exc:
            failed = failed or f"no natural frequencies at t = {t:g}: {exc}"
            cont.prev = None
            continue
        f, U = cont.follow(f, U, d)
        freqs[i, :f.size] = f
        if keep_shapes:
            shapes[i, :f.size] = U
    if failed:
        b.warnings.append(failed)
    if not np.isfinite(freqs[:n]).any() and not failed:
        b.warnings.append("no natural frequencies: no freedom of the structure carries a "
                          "mass (give the joints masses xma or moments of inertia xmoi)")
    b.extras["frequencies"] = freqs
    b.extra_labels["frequencies"] = [f"f{j}" for j in range(1, k + 1)]
    if keep_shapes:
        b.extras["mode_shapes"] = shapes
        b.extra_labels["mode_shapes"] = [f"mode{j} X{num}" for j in range(1, k + 1)
                                         for num in st.roles.active]
    else:
        b.warnings.append(f"the mode shapes are not kept: {n} steps x {k} modes x {Np} "
                          f"freedoms is more than {MAX_SHAPE_VALUES:.0e} numbers (the "
                          f"frequencies are)")
    motion = motion_spectrum(b.t[:n], b.q[:n], _coordinate_names(asm.model, b.q.shape[1]),
                             _angle_coordinates(setup.geom))
    if motion is None:
        return
    b.info["motion_frequencies"] = [float(h) for h in motion["harmonics"]]
    warning = quasi_static_warning(b.t[:n], freqs[:n], motion, ratio)
    if warning:
        b.warnings.append(warning)


def _coordinate_names(model, M) -> list:
    mech = getattr(model, "mechanism", None)
    names = list(getattr(mech, "coordinate_names", ()) or ())
    return names if len(names) == M else [f"phi{k}" for k in range(1, M + 1)]


def _angle_coordinates(geom) -> set:
    """The coordinates that are element angles (0-based): those a crank can be."""
    rows, cols, _ = geom.SA_entries
    return {int(c) for c in np.asarray(cols).ravel().tolist()}


# -- the quasi-static check --------------------------------------------------------------------
def motion_spectrum(t, q, names, angles):
    """The motion's frequencies, from the coordinates' own history: None when there is
    no motion to read (fewer than 8 steps, nothing moves); else a dict with ``highest``
    (Hz), ``harmonics`` (the lines to draw, Hz) and ``source`` (what excites, for the
    message).

    A constant-speed crank (an angle on a straight line in t) gives the fundamental
    f0 = |speed| / 2 pi; every other coordinate that moves, its straight line removed,
    its amplitude spectrum (Hann window, the steps resampled evenly): the highest line
    with at least :data:`SIGNIFICANT` of the coordinate's largest.  With a crank the
    highest is rounded to a whole harmonic of f0."""
    t, q = np.asarray(t, float), np.asarray(q, float)
    ok = np.isfinite(t) & np.all(np.isfinite(q), axis=1)
    t, q = t[ok], q[ok]
    if t.size < 8 or not t[-1] > t[0]:
        return None
    grid = np.linspace(t[0], t[-1], t.size)
    dt = grid[1] - grid[0]
    crank, f0 = None, 0.0
    highest, where = 0.0, None
    window = np.hanning(t.size)
    freq = np.fft.rfftfreq(t.size, dt)
    for c in range(q.shape[1]):
        x = np.interp(grid, t, q[:, c])
        slope, icpt = np.polyfit(grid - grid[0], x, 1)
        r = x - (icpt + slope * (grid - grid[0]))
        span = abs(slope) * (grid[-1] - grid[0])
        if c in angles and span > 0 and np.abs(r).max() <= STEADY * span:
            if abs(slope) / (2 * np.pi) > f0:
                crank, f0 = c, abs(slope) / (2 * np.pi)
            continue
        if np.ptp(r) <= MOVES * max(1.0, np.abs(x).max()):
            continue
        A = np.abs(np.fft.rfft(r * window))
        A[0] = 0.0
        lines = np.flatnonzero(A >= SIGNIFICANT * A.max())
        if lines.size and freq[lines[-1]] > highest:
            highest, where = float(freq[lines[-1]]), c
    if crank is not None:
        order = max(1, int(round(highest / f0))) if highest > 0 else 1
        return dict(highest=order * f0, harmonics=f0 * np.arange(1, order + 1),
                    source=("crank", names[crank].split(".")[0], order))
    if where is None:
        return None
    return dict(highest=highest, harmonics=np.array([highest]),
                source=("spectrum", names[where], 0))


def ordinal(k: int) -> str:
    """'1st', '2nd', '3rd', '11th' ..."""
    suffix = "th" if 10 <= k % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(k % 10, "th")
    return f"{k}{suffix}"


def quasi_static_warning(t, freqs, motion, ratio=DEFAULT_RATIO):
    """The check's one warning (or None): at the step where f1 (the lowest frequency
    found) over the motion's highest frequency is least, when it is below ``ratio``."""
    f = np.asarray(freqs, float)
    if not f.size or not np.isfinite(f).any() or not motion or motion["highest"] <= 0:
        return None
    with np.errstate(all="ignore"):
        f1 = np.where(np.isfinite(f).any(axis=1), np.nanmin(np.where(np.isfinite(f), f,
                                                                     np.inf), axis=1), np.nan)
    i = int(np.nanargmin(f1))
    fm = motion["highest"]
    r = f1[i] / fm
    if not r < ratio:
        return None
    kind, name, order = motion["source"]
    if kind == "crank":
        if not re.fullmatch(r"phi\d+", name):     # a mechanism's link: "the crank's"
            name = f"the {name}"
        what = f"{name}'s speed" if order == 1 else f"{name}'s {ordinal(order)} harmonic"
        excites = f"the {fm:.3g} Hz {what} excites"
    else:
        excites = f"the {fm:.3g} Hz in the motion of {name}"
    return (f"f1 = {f1[i]:.3g} Hz at t = {float(t[i]):.3g} s is only {r:.2g}x {excites}: "
            f"the quasi-static elastic results are not reliable there")


# -- small oscillations about an equilibrium (kd = 3) ------------------------------------------
def small_oscillations(H, M_red):
    """(frequencies (m',) Hz, shapes (m', m)) of H v = w^2 M_red v about an equilibrium,
    H the reduced stiffness (its symmetric part), massless coordinates condensed; an
    unstable direction (w^2 < 0) gets NaN."""
    H = np.asarray(H, float)
    if not H.size:
        return np.zeros(0), np.zeros((0, 0))
    w2, V = eigenpairs(0.5 * (H + H.T), np.asarray(M_red, float), H.shape[0])
    scale = max(np.abs(H).max(), 1e-300)
    f = np.where(w2 < -RIGID * scale, np.nan, hertz(w2))
    return f, V
