"""The kinematic-batch accelerator: many time steps of a kinematic analysis at once.

The reference is the sequential loop (:func:`dames_core.kinematics.prescribed_states`);
the batch computes every term with the reference's own functions, on K states at once
(:class:`~dames_core.geometry.Geometry`'s loop and joint terms,
:meth:`~dames_core.lang.usercode.UserCode.position_batch`, Newton's test and the
equilibration of :mod:`dames_core.kinematics`).  Used only when it applies; otherwise,
and from the first step it cannot vouch for, the sequential loop runs, so results,
failure messages and partial results are those of that loop.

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

The user code runs in "array mode" (:meth:`CompiledSection.run_on_arrays
<dames_core.lang.codegen.CompiledSection.run_on_arrays>`): conditions on nst only work
there (nst is a scalar); a condition on the state or the time raises and the batch is
not used.  Sections that write ti/tiv are not batched.

Derivative check: with check on and derived derivatives, the hand-written
entries are compared (vectorised) at the converged states of every batched
step; at the first chunk where one differs the sequential loop takes over from
that chunk's start (and warns exactly as it does).  The sequential loop compares
at its first Newton iterate of a step, the batch at the converged state: both
within the tolerances ATOL/RTOL.
"""
from __future__ import annotations

import numpy as np

from ..errors import AnalysisFailure, EvaluationError
from ..kinematics import State, equilibrated, largest, newton_scale, norm1, prescribed_states
from ..lang.usercode import ArrayModeUnavailable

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


def applies(assembly, steps: int) -> bool:
    """Whether a kinematic run of ``assembly`` over ``steps`` time steps may be batched:
    long enough, and #uscons does not write ti/tiv (whether it runs on arrays is
    found at its first steps: the run then says why not, ``info["batch"]["why"]``)."""
    return steps >= MIN_STEPS and not assembly.topology.sections["uscons"].writes_state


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


class Report:
    """What a batched run did, for its ``info["batch"]``: steps batched, those from
    the previous period's guesses, the period found, the chunks whose repeat guesses
    were not vouched for, whether it started again sequentially, why it stopped
    batching (empty: it did not)."""

    def __init__(self):
        self.steps, self.repeated, self.misses = 0, 0, 0
        self.period, self.restarted, self.why = None, False, ""

    def info(self) -> dict:
        return {"steps": self.steps, "repeated": self.repeated, "misses": self.misses,
                "period": self.period, "restarted": self.restarted, "why": self.why}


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


#: yielded by batched_states when it starts again from step 0 with the sequential loop
RESTART = object()


def batched_states(setup, kin, times, q0, report: Report):
    """Like prescribed_states(kin, times, q0), batched where it can be: States and
    Blocks of states; ``report`` says what was batched.

    When the batch meets a step it cannot vouch for before the last one (a failure
    ahead, a singular position, a jump), it yields RESTART and then the sequential
    loop's states from step 0: failure messages and partial results are exactly the
    sequential loop's (near a singular position Newton's stopping point, and so the
    reported condition number, depends on rounding-level differences of its start)."""
    uc = setup.uc
    saved = uc.checkpoint()
    first = kin.solve_state(times[0], np.array(q0, dtype=float))
    yield first
    if len(times) == 1:
        return
    user = uc if kin.sys.m > kin.sys.n_loop else None
    try:
        if user is not None:      # probe the array mode on two states
            Q = np.vstack([first.q, first.q])
            t2 = np.array([times[0]] * 2)
            uc.position_batch(t2, Q, np.zeros_like(Q))
            uc.acceleration_batch(t2, Q, np.zeros_like(Q))
    except (ArrayModeUnavailable, EvaluationError) as e:
        report.why = str(e)
        yield from prescribed_states(kin, times[1:], None, prev=first)
        return
    geom = setup.geom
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
                report.repeated += len(states)
            elif not vouched:       # not a failure yet: guesses from the coarse pass next
                states, period = None, None
                report.misses += 1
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
                report.why = str(e)
                states, vouched = [], True
            if not vouched:
                break
        if not len(states):         # the derivative check differs: sequential from here
            yield from prescribed_states(kin, times[done:], None, prev=prev)
            return
        yield states
        done += len(states)
        report.steps += len(states)
        prev = states.last()
        recent.add(states)
        if period is None and not report.misses and done < end:
            period = _period(recent.t, recent.q, recent.qd, recent.qdd)
            report.period = None if period is None else period[0]
    if done == end:
        return
    report.steps, report.repeated, report.restarted = 0, 0, True
    uc.rollback(saved)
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
            pred = prev.predict(times[j])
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


def _batch(kin, uc, geom, t, Q0, prev):
    """(Block of the steps ``t`` from the guesses Q0, True), or ([], True) when the
    derivative check differs (the sequential loop goes on from here), or ([], False)
    when a step is not vouched for (see the module docstring).  ``uc``: the run's
    UserCode when there are user constraints, else None."""
    K, M = Q0.shape
    m, n_loop = kin.sys.m, kin.sys.n_loop
    Q = Q0.copy()
    zero = np.zeros_like(Q)
    scale = newton_scale(Q0)
    small = np.zeros(K, bool)
    conv = np.zeros(K, bool)
    its = np.zeros(K, int)
    F = np.empty((K, m))
    J = np.empty((K, m, M))
    Ft = np.zeros((K, m))
    out = None
    try:
        for it in range(kin.max_iter + 1):
            if n_loop:
                F[:, :n_loop], J[:, :n_loop] = geom.loop_terms(Q)
            if uc is not None:
                g, G, gt, out = uc.position_batch(t, Q, zero)
                F[:, n_loop:], J[:, n_loop:], Ft[:, n_loop:] = g, G, gt
            res = largest(np.abs(F))      # NaN and inf propagate
            finite = np.isfinite(res) & np.isfinite(largest(np.abs(J).reshape(K, -1)))
            conv = kin.converged(small, res, scale) & finite
            act = ~conv & finite
            if not act.any() or it == kin.max_iter:
                break
            with np.errstate(all="ignore"):
                dq = np.linalg.solve(J[act], -F[act][:, :, None])[:, :, 0]
            Q[act] += dq
            its[act] += 1
            small[act] = kin.small_step(largest(np.abs(dq)), scale[act])
        ok = conv.copy()
        checking = uc is not None and uc.derivatives is not None and uc.check
        if checking and uc.differs(out, J[:, n_loop:], Ft[:, n_loop:], ("ptc", "psc", "pttc")):
            return [], True
        # velocities, and J's inverse for the conditioning, from one solve
        with np.errstate(all="ignore"):
            X = np.linalg.solve(J, np.concatenate(
                [-Ft[:, :, None], np.broadcast_to(np.eye(m), (K, m, m))], axis=2))
            Qd = X[:, :, 0]
            # the conditioning factor() tests (of the equilibrated J, here the exact
            # 1-norm of its inverse, with a margin): Js = diag(r) J diag(c), so
            # inv(Js) = diag(1 / c) inv(J) diag(1 / r)
            Js, rs, cs = equilibrated(J)
            Js_inv = X[:, :, 1:] / cs[:, :, None] / rs[:, None, :]
            rc = 1.0 / (norm1(Js) * norm1(Js_inv))
        ok &= np.isfinite(rc) & (rc >= RCOND_MARGIN * kin.rcond_min)
        with np.errstate(all="ignore"):
            r = np.empty((K, m))
            if n_loop:
                r[:, :n_loop] = -geom.loop_jdot_qd(Q, Qd)
            if uc is not None:       # as ConstraintSystem.acceleration_rhs
                Gd, gtd, out2 = uc.acceleration_batch(t, Q, Qd)
                r[:, n_loop:] = -np.einsum("knm,km->kn", Gd, Qd) - gtd
                if out2 is not None and uc.differs(out2, Gd, gtd, ("dptc", "dpsc", "dpttc")):
                    return [], True
            Qdd = np.linalg.solve(J, r[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        raise _NotBatchable("a singular Jacobian in the batch") from None
    except (ArrayModeUnavailable, EvaluationError) as e:
        raise _NotBatchable(str(e)) from None
    ok &= np.isfinite(largest(np.abs(Qd))) & np.isfinite(largest(np.abs(Qdd)))
    # the sequential loop's own prediction from the step before must lie close
    P = np.empty_like(Q)
    P[0] = prev.predict(t[0])
    P[1:] = State(t[:-1, None], Q[:-1], Qd[:-1], Qdd[:-1]).predict(t[1:, None])
    ok &= (np.abs(Q - P) <= 1e-3 * (1.0 + np.abs(Q))).all(axis=1)
    if not ok.all():
        return [], False
    return Block(np.asarray(t, dtype=float), Q, Qd, Qdd, geom.joint_kinematics(Q, Qd, Qdd),
                 its), True
