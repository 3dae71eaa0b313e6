"""Batched time steps for kinematic analysis (a fast path; docs/performance.md, issue 10).

Used only when it applies; otherwise, and from the first step it cannot vouch
for, the sequential loop (:func:`~dames_core.analyses.common.prescribed_states`)
runs, so results, failure messages and partial results are those of that loop.

1. Step 0 is solved sequentially (from the estimates, derivative check on).
2. The other steps in chunks (FIRST_CHUNK steps, then CHUNK), each from Newton
   guesses of one of two kinds:
   a. once the solved motion repeats (:func:`_period`: after a time T, fitted and
      interpolated between the solved steps, q has moved by one constant D, a
      crank's 2 pi, and qd is the same, at every one of the last WINDOW solved
      steps), the last period again plus D per period: a periodic drive (the
      bench: 100 steps a crank turn) needs no sequential solve after the first
      chunk;
   b. otherwise, and for a chunk whose repeat guesses are not all vouched for
      (then never again in that run), a coarse pass with the sequential solver on
      an adaptive sub-grid of the chunk (every 1st to 256th step; the stride halves
      when the Taylor prediction of a node is off by more than 1e-2 (1 + |q|),
      doubles when it is within 1e-4), check off, and cubic Hermite interpolation
      of (q, qd) between its nodes.
   Either kind only supplies guesses: what is kept is what is vouched for (below).
3. Newton on the chunk at once (batched residuals, Jacobians and
   np.linalg.solve), with the sequential loop's convergence test per step.
4. Velocities and accelerations by batched solves; joint kinematics batched.

A step is vouched for when Newton converged there, everything is finite, the
(exact, 1-norm) reciprocal condition number of the equilibrated Jacobian is
above RCOND_MARGIN times the singular limit, and the solution lies within 1e-3 (1 + |q|) of the
sequential loop's own Taylor prediction from the previous step (so the
sequential Newton would find the same root: the inversion is kept).  A step that
is not (from coarse-pass guesses), or a coarse pass that fails -> the run starts
again with the sequential loop from step 0 (:func:`batched_states`).

The user code runs in "array mode": the generated fast #uscons function is
called with numpy arrays for ti, tiv, tm (one entry per step) and numpy's
functions in place of math's.  Conditions on nst only work there (nst is a
scalar); a condition on the state or the time raises (truth value of an array)
and the fast path is not used.  Sections that write ti/tiv are not batched.

Derivative check: with check on and derived derivatives, the hand-written
entries are compared (vectorised) at the converged states of every batched
step; at the first chunk where one differs the sequential loop takes over from
that chunk's start (and warns exactly as it does).  The sequential loop compares
at its first Newton iterate of a step, the batch at the converged state: both
within the tolerances ATOL/RTOL.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import AnalysisFailure, EvaluationError
from ..kinematics import State
from ..lang.usercode import ATOL, RTOL, _SPATIAL
from .common import prescribed_states

#: runs shorter than this many steps use the sequential loop (nothing to gain)
MIN_STEPS = 2000
CHUNK = 4096
#: the first chunk is short: it only has to show whether the motion repeats (_period)
FIRST_CHUNK = 512
#: the solved motion repeats when it does so to this (relative) at every step; loose
#: enough for the interpolation between steps (~1e-7 at 100 steps a turn): only guesses
REPEAT_TOL = 1e-5
#: solved steps the period search looks at (periods up to half of it)
WINDOW = 8192
#: steps are batched only this far (in reciprocal condition) from a singular position:
#: near one Newton converges slowly and where it stops depends on its start
RCOND_MARGIN = 1e4
MAX_STRIDE = 256
#: what the last run batched (for tests and measurements): {"batched": steps, "why": ...}
LAST: dict = {}

_NP_FUNCS = {"_f_cos": np.cos, "_f_sin": np.sin, "_f_tan": np.tan, "_f_acos": np.arccos,
             "_f_asin": np.arcsin, "_f_atan": np.arctan, "_f_power": np.power,
             "_f_log": np.log, "_f_sqr": np.square, "_f_sqrt": np.sqrt, "_f_exp": np.exp,
             "_f_abs": np.abs}


class Block:
    """K consecutive solved steps: t (K,), q, qd, qdd (K, M), joints (K, nj, 2) x 3,
    Newton corrections (K,)."""

    def __init__(self, t, q, qd, qdd, joints, iterations):
        self.t, self.q, self.qd, self.qdd = t, q, qd, qdd
        self.joints = joints
        self.iterations = iterations

    def __len__(self):
        return len(self.t)

    def last(self) -> State:
        return State(float(self.t[-1]), self.q[-1], self.qd[-1], self.qdd[-1],
                     int(self.iterations[-1]))


class _NotBatchable(Exception):
    pass


class _ArrayUser:
    """#uscons on arrays of K states: (g, G, gt) and (Gdot, gtdot) batched."""

    def __init__(self, uc):
        self.uc = uc
        self.cons = uc._cons
        self.n, self.M, self.ntc, self.nsc = uc.n, uc.M, uc.ntc, uc.nsc
        if self.cons.writes_state:
            raise _NotBatchable("#uscons writes ti/tiv")
        self.der = None
        if uc.derivatives is not None:
            self.der = _array_derivatives(uc.derivatives)

    def _run(self, t, Q, Qd, nst):
        K = Q.shape[0]
        ti = [Q[:, j] for j in range(self.M)]
        tiv = [Qd[:, j] for j in range(self.M)]
        tia = [np.zeros(K)] * self.M
        try:
            with np.errstate(all="ignore"):
                return self.cons._fast(ti, tiv, tia, t, float(nst), **_NP_FUNCS)
        except Exception as e:   # a condition on an array, an index from the state ...
            raise _NotBatchable(f"#uscons in array mode: {type(e).__name__}") from None

    def _out(self, out, name):
        k = self.cons.slot.get(name)
        return out[k] if k is not None else {}

    def _rows(self, out, name, count, offset, K, vec=None, mat=None):
        for key, v in self._out(out, name).items():
            i = key[0] if mat is not None else key
            if i > count:
                raise _NotBatchable("row beyond the count")   # the sequential loop reports it
            v = np.broadcast_to(np.asarray(v, dtype=float), (K,))
            if mat is None:
                vec[:, offset + i - 1] = v
            else:
                mat[:, offset + i - 1, key[1] - 1] = v

    def _matrix(self, out, K, names):
        G, gv = np.zeros((K, self.n, self.M)), np.zeros((K, self.n))
        self._rows(out, names[0], self.ntc, 0, K, mat=G)
        self._rows(out, names[1], self.nsc, self.ntc, K, mat=G)
        self._rows(out, names[2], self.ntc, 0, K, vec=gv)
        return G, gv

    def position(self, t, Q, Qd):
        K = Q.shape[0]
        out = self._run(t, Q, Qd, 1.0)
        g = np.zeros((K, self.n))
        self._rows(out, "tc", self.ntc, 0, K, vec=g)
        self._rows(out, "sc", self.nsc, self.ntc, K, vec=g)
        if self.der is None:
            G, gt = self._matrix(out, K, ("ptc", "psc", "pttc"))
        else:
            G, gt = self.der[0](t, Q, Qd, K, self.n, self.M)
        return g, G, gt, out

    def acceleration(self, t, Q, Qd):
        K = Q.shape[0]
        if self.der is None:
            out = self._run(t, Q, Qd, 2.0)
            G, gt = self._matrix(out, K, ("dptc", "dpsc", "dpttc"))
            return G, gt, None
        G, gt = self.der[1](t, Q, Qd, K, self.n, self.M)
        out = self._run(t, Q, Qd, 2.0) if self.uc.check else None
        return G, gt, out

    def differs(self, out, G, gv, names) -> bool:
        """Whether a hand-written entry differs from the derived one at some step."""
        for name, arr in zip(names, (G, G, gv)):
            offset = self.ntc if name in _SPATIAL else 0
            for key, u in self._out(out, name).items():
                two = isinstance(key, tuple)
                i = key[0] if two else key
                d = arr[:, offset + i - 1, key[1] - 1] if two else arr[:, offset + i - 1]
                u = np.broadcast_to(np.asarray(u, dtype=float), d.shape)
                with np.errstate(all="ignore"):
                    bad = ~(np.abs(u - d) <= ATOL + RTOL * np.maximum(np.abs(u), np.abs(d)))
                if bad.any():
                    return True
        return False


def _array_derivatives(der):
    """(position, acceleration) evaluators of the derived entries on arrays."""
    import sympy as sp_
    from ..lang.derive import T, phi, phid
    M = der.M
    n = der.ntc + der.nsc
    args = (T, [phi(k) for k in range(1, M + 1)], [phid(k) for k in range(1, M + 1)])

    def build(parts):
        entries = []
        for kind, name in parts:
            for key, ex in der.exprs[name].items():
                row = der._row(name, key[0] if kind == "G" else key)
                entries.append((kind, row, key[1] - 1 if kind == "G" else None, ex))
        fn = sp_.lambdify(args, [e[3] for e in entries], modules="numpy", cse=False) \
            if entries else None

        def evaluate(t, Q, Qd, K, n_, M_):
            G, gv = np.zeros((K, n, M)), np.zeros((K, n))
            if fn is None:
                return G, gv
            with np.errstate(all="ignore"):
                vals = fn(t, [Q[:, j] for j in range(M)], [Qd[:, j] for j in range(M)])
            for (kind, row, col, _), v in zip(entries, vals):
                v = np.broadcast_to(np.asarray(v, dtype=float), (K,))
                if kind == "G":
                    G[:, row, col] = v
                else:
                    gv[:, row] = v
            return G, gv
        return evaluate

    return (build([("G", "ptc"), ("G", "psc"), ("gt", "pttc")]),
            build([("G", "dptc"), ("G", "dpsc"), ("gt", "dpttc")]))


class _ArrayGeometry:
    """Loop terms and joint kinematics of K coordinate vectors at once.

    Element terms are (K, 2, nel) arrays (x then y); each sum over elements is one
    matrix product of the (2K, nel) stack (einsum and stacked matmul loop over K)."""

    def __init__(self, g):
        def dense(m):
            return m.toarray() if sp.issparse(m) else np.asarray(m)
        self.g = g
        self.cl, self.alc = g.cl, g.alc
        self.SL, self.SA = dense(g.SL), dense(g.SA)
        self.C, self.P = dense(g.C), dense(g.P)
        self.nl, self.M = g.nl, g.M
        self.nel = len(self.cl)
        # the loop Jacobian's rows are [cos, -L sin] (x) and [sin, L cos] (y) times this
        Cx = self.C[:, :, None]
        B = np.concatenate([Cx * self.SL[None], Cx * self.SA[None]], axis=1)   # (nl, 2 nel, M)
        self.B = B.transpose(1, 0, 2).reshape(2 * self.nel, self.nl * self.M)

    def _sum(self, X, W):
        """(K, 2, nel) element terms summed with W (rows, nel) -> (K, rows, 2)."""
        K = X.shape[0]
        return (X.reshape(2 * K, self.nel) @ W.T).reshape(K, 2, -1).transpose(0, 2, 1)

    def loop_terms(self, Q):
        K = Q.shape[0]
        L = self.cl + Q @ self.SL.T
        th = self.alc + Q @ self.SA.T
        c, s = np.cos(th), np.sin(th)
        Lc, Ls = L * c, L * s
        F = self._sum(np.stack([Lc, Ls], axis=1), self.C).reshape(K, 2 * self.nl)
        A = np.empty((K, 2, 2 * self.nel))
        A[:, 0, :self.nel], A[:, 0, self.nel:] = c, -Ls
        A[:, 1, :self.nel], A[:, 1, self.nel:] = s, Lc
        J = (A.reshape(2 * K, 2 * self.nel) @ self.B).reshape(K, 2, self.nl, self.M)
        return F, J.transpose(0, 2, 1, 3).reshape(K, 2 * self.nl, self.M)

    def _derivatives(self, Q, Qd, Qdd):
        L = self.cl + Q @ self.SL.T
        th = self.alc + Q @ self.SA.T
        Ld, thd = Qd @ self.SL.T, Qd @ self.SA.T
        c, s = np.cos(th), np.sin(th)
        w = L * thd
        v = np.stack([L * c, L * s], axis=1)
        vd = np.stack([Ld * c - w * s, Ld * s + w * c], axis=1)
        a_e = -L * thd * thd
        a_n = 2.0 * Ld * thd
        if Qdd is not None:
            a_e += Qdd @ self.SL.T
            a_n += L * (Qdd @ self.SA.T)
        vdd = np.stack([a_e * c - a_n * s, a_e * s + a_n * c], axis=1)
        return v, vd, vdd

    def loop_jdot_qd(self, Q, Qd):
        _, _, vdd = self._derivatives(Q, Qd, None)
        return self._sum(vdd, self.C).reshape(Q.shape[0], 2 * self.nl)

    def joint_kinematics(self, Q, Qd, Qdd):
        return tuple(self._sum(a, self.P) for a in self._derivatives(Q, Qd, Qdd))


def _hermite(tn, yn, ydn, tau):
    """Cubic Hermite interpolation of (y, dy/dt), given at the increasing times tn, at the
    times tau (within tn's range)."""
    seg = np.clip(np.searchsorted(tn, tau, side="right") - 1, 0, len(tn) - 2)
    t0, t1 = tn[seg], tn[seg + 1]
    h = (t1 - t0)[:, None]
    s = ((tau - t0) / (t1 - t0))[:, None]
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    return h00 * yn[seg] + h10 * h * ydn[seg] + h01 * yn[seg + 1] + h11 * h * ydn[seg + 1]


def _predict(st, t):
    h = t - st.t
    return st.q + h * st.qd + 0.5 * h * h * st.qdd


def _sequential(kin, times, start, prev):
    """The sequential loop from step ``start`` (prev: the State before it, or None)."""
    q = None
    for k in range(start, len(times)):
        t = times[k]
        q = _predict(prev, t) if prev is not None else q
        prev = kin.solve_state(t, q)
        yield prev


#: yielded by batched_states when it starts again from step 0 with the sequential loop
RESTART = object()


def batched_states(setup, kin, times, q0):
    """Like prescribed_states(kin, times, q0), batched where it applies: States and
    Blocks of states.

    When the batch meets a step it cannot vouch for before the last one (a failure
    ahead, a singular position, a jump), it yields RESTART and then the sequential
    loop's states from step 0: failure messages and partial results are exactly the
    sequential loop's (near a singular position Newton's stopping point, and so the
    reported condition number, depends on rounding-level differences of its start)."""
    uc = setup.uc
    LAST.clear()
    LAST.update(batched=0, why="", restarted=False, period=None, repeated=0, misses=0)
    saved = (list(uc.warnings), set(uc._warned), dict(uc._checked))
    first = kin.solve_state(times[0], np.array(q0, dtype=float))
    yield first
    if len(times) == 1:
        return
    try:
        user = _ArrayUser(uc) if kin.sys.m > kin.sys.n_loop else None
        geom = _ArrayGeometry(setup.geom)
        if user is not None:      # probe the array mode on two states
            Q = np.vstack([first.q, first.q])
            user.position(np.array([times[0]] * 2), Q, np.zeros_like(Q))
            user.acceleration(np.array([times[0]] * 2), Q, np.zeros_like(Q))
    except _NotBatchable as e:
        LAST["why"] = str(e)
        yield from _sequential(kin, times, 1, first)
        return
    if len(kin.unknown) != kin.sys.M:
        LAST["why"] = "coordinate partitioning"
        yield from _sequential(kin, times, 1, first)
        return

    end = len(times)
    prev, done = first, 1
    stride = 16
    recent = _Recent(first)
    period = None            # (T, D) once the solved motion repeats (see _period)
    while done < end:
        stop = min(done + (CHUNK if done > 1 else FIRST_CHUNK), end)
        states = None
        if period is not None:     # guesses from the previous period; vouched as any
            try:
                states, vouched = _batch(kin, user, geom, times[done:stop],
                                         recent.repeat(*period, times[done:stop]), prev)
            except _NotBatchable:
                states, vouched = None, False
            if vouched and states is not None and len(states):
                LAST["repeated"] += len(states)
            elif not vouched:       # not a failure yet: guesses from the coarse pass next
                states, period = None, None
                LAST["misses"] += 1
        if states is None:
            nodes, stride = _coarse_pass(kin, uc, times, done - 1, prev, stop - 1, stride)
            if nodes[-1][0] != stop - 1:
                break               # a failure ahead: restart
            idx = [k for k, _ in nodes]
            guesses = _hermite(times[idx], np.array([st.q for _, st in nodes]),
                               np.array([st.qd for _, st in nodes]), times[done:stop])
            try:
                states, vouched = _batch(kin, user, geom, times[done:stop], guesses, prev)
            except _NotBatchable as e:
                LAST["why"] = str(e)
                states, vouched = [], True
            if not vouched:
                break
        if not len(states):         # the derivative check differs: sequential from here
            yield from _sequential(kin, times, done, prev)
            return
        yield states
        done += len(states)
        LAST["batched"] += len(states)
        prev = states.last()
        recent.add(states)
        if period is None and not LAST["misses"] and done < end:
            period = _period(recent.t, recent.q, recent.qd, recent.qdd)
            LAST["period"] = None if period is None else period[0]
    if done == end:
        return
    LAST.update(batched=0, repeated=0, restarted=True)
    uc.warnings[:], uc._warned, uc._checked = saved[0], set(saved[1]), dict(saved[2])
    yield RESTART
    yield from prescribed_states(kin, times, q0)


class _Recent:
    """The last WINDOW solved steps (t, q, qd, qdd): the period search and its guesses."""

    def __init__(self, st):
        self.t = np.array([st.t])
        self.q, self.qd, self.qdd = st.q[None].copy(), st.qd[None].copy(), st.qdd[None].copy()

    def add(self, block):
        for name in ("t", "q", "qd", "qdd"):
            both = np.concatenate([getattr(self, name), getattr(block, name)])
            setattr(self, name, both[-WINDOW:])

    def repeat(self, T, D, tau):
        """Guesses at the times tau (after the last solved step): the last period again,
        moved by D per period."""
        m = np.maximum(np.ceil((tau - self.t[-1]) / T), 1.0)
        back = np.clip(tau - m * T, self.t[0], self.t[-1])
        return _hermite(self.t, self.q, self.qd, back) + m[:, None] * D


def _period(t, Q, Qd, Qdd):
    """(T, D) when the solved motion repeats after the time T, moved by D (a crank's
    2 pi), or None: T at most half the window, and at every step of the window
    qd(t + T) = qd(t) and q(t + T) - q(t) = D to REPEAT_TOL (1 + |.|), with q and qd at
    t + T interpolated (cubic Hermite) between the solved steps.  Only a source of
    guesses: the steps solved from them are vouched for as any (module docstring)."""
    W = len(t)
    if W < 8:
        return None
    h = t[1] - t[0]
    # candidates: lags L (steps) after which qd is back to qd[0] with a shift of at
    # most a step (one Gauss-Newton step at step 0)
    L = np.arange(2, W // 2 + 1)
    dv, a = Qd[L] - Qd[0], Qdd[L]
    den = (a * a).sum(axis=1)
    with np.errstate(all="ignore"):
        s = np.where(den > 0, -(dv * a).sum(axis=1) / np.where(den > 0, den, 1.0), 0.0)
    near = (np.abs(s) <= h) & (np.abs(dv + s[:, None] * a) <=
                               1e-2 * (1.0 + np.abs(Qd).max(axis=0))).all(axis=1)
    for i in np.flatnonzero(near)[:16]:
        fit = _repeat_fit(t, Q, Qd, Qdd, L[i] * h + s[i])
        if fit is not None:
            return fit
    return None


def _repeat_fit(t, Q, Qd, Qdd, T):
    """(T, D) with T refined (Gauss-Newton on qd(t + T) = qd(t) over the window), when
    the motion repeats after it (see _period), else None."""
    for _ in range(6):
        n = int(np.searchsorted(t, t[-1] - T, side="right"))
        tau = t[:n] + T
        R = _hermite(t, Qd, Qdd, tau) - Qd[:n]
        A = np.array([np.interp(tau, t, Qdd[:, j]) for j in range(Q.shape[1])]).T
        den = float((A * A).sum())
        step = -float((R * A).sum()) / den if den > 0 else 0.0
        if not np.isfinite(step) or abs(step) > 2 * (t[1] - t[0]):
            return None
        T += step
        if abs(step) <= 1e-13 * T:
            break
    n = int(np.searchsorted(t, t[-1] - T, side="right"))
    if n < 2 or not T >= 0.5 * (t[1] - t[0]):
        return None
    tau = t[:n] + T
    R = _hermite(t, Qd, Qdd, tau) - Qd[:n]
    Dq = _hermite(t, Q, Qd, tau) - Q[:n]
    D = Dq.mean(axis=0)
    tq = REPEAT_TOL * (1.0 + np.abs(Q).max(axis=0))
    tv = REPEAT_TOL * (1.0 + np.abs(Qd).max(axis=0))
    if (np.abs(R) <= tv).all() and (np.abs(Dq - D) <= tq).all():
        return float(T), D
    return None


def _coarse_pass(kin, uc, times, k, prev, last, stride):
    """([(step index, State)] from step k (its State prev) to step ``last`` on an
    adaptive sub-grid, check off, the stride to go on with); stops at a failure."""
    nodes = [(k, prev)]
    check, uc.check = uc.check, False
    try:
        while k < last:
            j = min(k + stride, last)
            pred = _predict(prev, times[j])
            try:
                st = kin.solve_state(times[j], pred)
            except (AnalysisFailure, EvaluationError):
                if stride == 1:
                    break
                stride //= 2
                continue
            # per coordinate: a large crank angle must not hide the rocker's error
            err = (np.abs(st.q - pred) / (1.0 + np.abs(st.q))).max(initial=0.0)
            if err > 1e-2 and stride > 1:
                stride //= 2
                continue
            nodes.append((j, st))
            k, prev = j, st
            if err < 1e-4:
                stride = min(2 * stride, MAX_STRIDE)
    finally:
        uc.check = check
    return nodes, stride


def _batch(kin, user, geom, t, Q0, prev):
    """(Block of the steps ``t`` from the guesses Q0, True), or ([], True) when the
    derivative check differs (the sequential loop goes on from here), or ([], False)
    when a step is not vouched for (see the module docstring)."""
    K, M = Q0.shape
    m, n_loop = kin.sys.m, kin.sys.n_loop
    tol = kin.tol
    Q = Q0.copy()
    zero = np.zeros_like(Q)
    scale = 1.0 + _max_last(np.abs(Q0))
    small = np.zeros(K, bool)
    conv = np.zeros(K, bool)
    its = np.zeros(K, int)
    F = np.empty((K, m))
    J = np.empty((K, m, M))
    Ft = np.zeros((K, m))
    out = None
    for it in range(kin.max_iter + 1):
        if n_loop:
            F[:, :n_loop], J[:, :n_loop] = geom.loop_terms(Q)
        if user is not None:
            g, G, gt, out = user.position(t, Q, zero)
            F[:, n_loop:], J[:, n_loop:], Ft[:, n_loop:] = g, G, gt
        res = _max_last(np.abs(F))      # NaN and inf propagate
        finite = np.isfinite(res) & np.isfinite(_max_last(np.abs(J).reshape(K, -1)))
        conv = small & finite & (res <= np.maximum(1e3 * tol * scale, 1e-8))
        act = ~conv & finite
        if not act.any() or it == kin.max_iter:
            break
        with np.errstate(all="ignore"):
            try:
                dq = np.linalg.solve(J[act], -F[act][:, :, None])[:, :, 0]
            except np.linalg.LinAlgError:
                raise _NotBatchable("a singular Jacobian in the batch") from None
        Q[act] += dq
        its[act] += 1
        small[act] = _max_last(np.abs(dq)) <= tol * scale[act]
    ok = conv.copy()
    if user is not None and user.der is not None and user.uc.check:
        if user.differs(out, J[:, n_loop:], Ft[:, n_loop:], ("ptc", "psc", "pttc")):
            return [], True
    # velocities, and J's inverse for the conditioning, from one solve
    with np.errstate(all="ignore"):
        try:
            X = np.linalg.solve(J, np.concatenate(
                [-Ft[:, :, None], np.broadcast_to(np.eye(m), (K, m, m))], axis=2))
        except np.linalg.LinAlgError:
            raise _NotBatchable("a singular Jacobian in the batch") from None
        Qd = X[:, :, 0]
        # conditioning as factor() measures it (exact 1-norm here, with a margin):
        # Js = diag(r) J diag(c), so inv(Js) = diag(1 / c) inv(J) diag(1 / r)
        Js, rs, cs = _equilibrated_batch(J)
        Js_inv = X[:, :, 1:] / cs[:, :, None] / rs[:, None, :]
        rc = 1.0 / (_norm1(Js) * _norm1(Js_inv))
    ok &= np.isfinite(rc) & (rc >= RCOND_MARGIN * kin.rcond_min)
    with np.errstate(all="ignore"):
        r = np.empty((K, m))
        if n_loop:
            r[:, :n_loop] = -geom.loop_jdot_qd(Q, Qd)
        if user is not None:
            Gd, gtd, out2 = user.acceleration(t, Q, Qd)
            r[:, n_loop:] = -np.einsum("knm,km->kn", Gd, Qd) - gtd
            if out2 is not None and user.differs(out2, Gd, gtd, ("dptc", "dpsc", "dpttc")):
                return [], True
        Qdd = np.linalg.solve(J, r[:, :, None])[:, :, 0]
    ok &= np.isfinite(_max_last(np.abs(Qd))) & np.isfinite(_max_last(np.abs(Qdd)))
    # the sequential loop's own prediction from the step before must lie close
    P = np.empty_like(Q)
    P[0] = _predict(prev, t[0])
    h = (t[1:] - t[:-1])[:, None]
    P[1:] = Q[:-1] + h * Qd[:-1] + 0.5 * h * h * Qdd[:-1]
    ok &= _max_last(np.abs(Q - P) - 1e-3 * (1.0 + np.abs(Q))) <= 0.0
    bad = np.flatnonzero(~ok)
    if bad.size:
        return [], False
    return Block(np.asarray(t, dtype=float), Q, Qd, Qdd, geom.joint_kinematics(Q, Qd, Qdd),
                 its), True


def _equilibrated_batch(J):
    """(Js, r, c) of every (m, M) matrix of J, as kinematics._equilibrated."""
    a = np.abs(J)
    rmax = _max_last(a)
    rmax[rmax == 0] = 1.0
    r = 1.0 / rmax
    cmax = _max_last(np.swapaxes(a * r[:, :, None], 1, 2))
    cmax[cmax == 0] = 1.0
    c = 1.0 / cmax
    return J * r[:, :, None] * c[:, None, :], r, c


#: numpy reduces a short last axis slowly (~100 ns per row): up to this length one
#: elementwise operation per entry of the axis instead (~50x faster at 3)
_SHORT = 16


def _max_last(a):
    """The largest entry along the last axis (0 when the axis is empty; NaN
    propagates, as in ndarray.max)."""
    n = a.shape[-1]
    if n > _SHORT:
        return a.max(axis=-1)
    if n == 0:
        return np.zeros(a.shape[:-1])
    out = a[..., 0].copy()
    for j in range(1, n):
        np.maximum(out, a[..., j], out=out)
    return out


def _norm1(A):
    """The 1-norm (largest column sum of |entries|) of every (m, n) matrix of A."""
    a = np.abs(A)
    if a.shape[1] > _SHORT:
        return _max_last(a.sum(axis=1))
    col = a[:, 0].copy()
    for i in range(1, a.shape[1]):
        col += a[:, i]
    return _max_last(col)
