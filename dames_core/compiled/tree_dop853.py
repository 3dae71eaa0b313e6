"""Forward dynamics of an all-primary model under constant loads, compiled with numba.

The right-hand side is :meth:`dames_core.dynamics.EquationsOfMotion.free_accelerations`
written as loops over the selector rows (each element's length and angle move with at
most one coordinate), so one evaluation costs O(nel^2) flops and no Python calls.  The
integrator is scipy's DOP853 (``scipy.integrate.DOP853``: the same tableau, error norm,
step-size control, initial step and 7th-order dense output, ported line by line), so a
run gives scipy's steps to rounding; the tests compare both paths.

Python calls :func:`advance` in chunks (at most ``max_evals`` evaluations or a full
output buffer per call) so that progress, cancel and Ctrl+C keep working; the kernels
release the GIL (``nogil``), so the desktop program paints while its worker integrates.
"""
from __future__ import annotations

import functools

import numpy as np
from numba import njit

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / 8.0          # DOP853: error estimator of order 7
N_STAGES, N_EXTENDED = 12, 16

# status codes of advance()
RUNNING, DONE, NOT_POSITIVE, TOO_SMALL, CRAWLING, NOT_FINITE = 0, 1, 2, 3, 4, 5


@functools.cache
def coefficients():
    """DOP853's tableau from scipy (A, B, C, E3, E5, D), as contiguous arrays."""
    from scipy.integrate._ivp import dop853_coefficients as co
    return tuple(np.ascontiguousarray(a, dtype=float)
                 for a in (co.A, co.B, co.C, co.E3, co.E5, co.D))


def workspace(n, M, nel):
    """The scratch array of :func:`rhs` (one per model: no allocation per evaluation)."""
    return np.zeros(2 * M + 12 * nel + M + M * M + n * n + n)


@njit(cache=True, nogil=True)
def _cholesky_solve(A, x, n):
    """A x = b in place (x holds b): Cholesky A = C C^T, C in A's lower triangle.
    False when A is not positive definite (or not finite)."""
    if n > 32:      # LAPACK's blocked potrf pays off
        try:
            C = np.linalg.cholesky(A)
        except Exception:
            return False
        A[:, :] = C
    else:
        for j in range(n):
            d = A[j, j]
            for k in range(j):
                d -= A[j, k] * A[j, k]
            if not d > 0.0:
                return False
            d = np.sqrt(d)
            A[j, j] = d
            for i in range(j + 1, n):
                v = A[i, j]
                for k in range(j):
                    v -= A[i, k] * A[j, k]
                A[i, j] = v / d
    for i in range(n):            # C x' = b
        acc = x[i]
        for j in range(i):
            acc -= A[i, j] * x[j]
        x[i] = acc / A[i, i]
    for i in range(n - 1, -1, -1):  # C^T x = x'
        acc = x[i]
        for j in range(i + 1, n):
            acc -= A[j, i] * x[j]
        x[i] = acc / A[i, i]
    return True


@njit(cache=True, nogil=True)
def rhs(t, y, ip, fp, out):
    """dy = (qd_p, qdd_p, power of the loads, 0); returns False when Mq is not positive."""
    prim, lr, lc, ar, ac = ip
    cl, alc, ls, sa, W, wx, wy, rot, applied, fail, ws = fp
    n = prim.size
    M = applied.size
    nel = cl.size
    o = 0
    q = ws[o:o + M]; o += M
    qd = ws[o:o + M]; o += M
    L = ws[o:o + nel]; o += nel
    th = ws[o:o + nel]; o += nel
    Ld = ws[o:o + nel]; o += nel
    thd = ws[o:o + nel]; o += nel
    c = ws[o:o + nel]; o += nel
    s = ws[o:o + nel]; o += nel
    vx = ws[o:o + nel]; o += nel
    vy = ws[o:o + nel]; o += nel
    zr = ws[o:o + nel]; o += nel
    zi = ws[o:o + nel]; o += nel
    lc_ = ws[o:o + nel]; o += nel
    ls_ = ws[o:o + nel]; o += nel
    f = ws[o:o + M]; o += M
    Mq = ws[o:o + M * M].reshape((M, M)); o += M * M
    A = ws[o:o + n * n].reshape((n, n)); o += n * n
    x = ws[o:o + n]
    q[:] = 0.0
    qd[:] = 0.0
    for k in range(n):
        q[prim[k]] = y[k]
        qd[prim[k]] = y[n + k]
    for e in range(nel):
        L[e] = cl[e]
        th[e] = alc[e]
        Ld[e] = 0.0
        thd[e] = 0.0
    for i in range(lr.size):
        L[lr[i]] += ls[i] * q[lc[i]]
        Ld[lr[i]] += ls[i] * qd[lc[i]]
    for i in range(ar.size):
        th[ar[i]] += sa[i] * q[ac[i]]
        thd[ar[i]] += sa[i] * qd[ac[i]]
    for e in range(nel):
        ce, se = np.cos(th[e]), np.sin(th[e])
        c[e], s[e] = ce, se
        lc_[e], ls_[e] = L[e] * ce, L[e] * se
        # the element's acceleration with qdd_p = 0: (-L thd^2 + 2i Ld thd) e
        ae = -L[e] * thd[e] * thd[e]
        an = 2.0 * Ld[e] * thd[e]
        vx[e] = ae * ce - an * se
        vy[e] = ae * se + an * ce
    # the load each element carries: its weight beyond less W times those
    # accelerations, in the element's frame (along, across)
    for e in range(nel):
        ux = 0.0
        uy = 0.0
        for j in range(nel):
            ux += W[e, j] * vx[j]
            uy += W[e, j] * vy[j]
        fx = wx[e] - ux
        fy = wy[e] - uy
        zr[e] = c[e] * fx + s[e] * fy
        zi[e] = c[e] * fy - s[e] * fx
    for k in range(M):
        f[k] = applied[k]
    for i in range(lr.size):
        f[lc[i]] += ls[i] * zr[lr[i]]
    for i in range(ar.size):
        f[ac[i]] += sa[i] * L[ar[i]] * zi[ar[i]]
    # Mq = rot + S_A^T (W o K_AA) S_A + S_L^T (W o K_LL) S_L + (cross + cross^T)
    Mq[:, :] = rot
    for i in range(ar.size):
        a = ar[i]
        for j in range(ar.size):
            b = ar[j]
            Mq[ac[i], ac[j]] += sa[i] * sa[j] * W[a, b] * (lc_[a] * lc_[b] + ls_[a] * ls_[b])
    for i in range(lr.size):
        a = lr[i]
        for j in range(lr.size):
            b = lr[j]
            Mq[lc[i], lc[j]] += ls[i] * ls[j] * W[a, b] * (c[a] * c[b] + s[a] * s[b])
        for j in range(ar.size):
            b = ar[j]
            v = ls[i] * sa[j] * W[a, b] * (s[a] * lc_[b] - c[a] * ls_[b])
            Mq[lc[i], ac[j]] += v
            Mq[ac[j], lc[i]] += v
    for i in range(n):
        x[i] = f[prim[i]]
        for j in range(n):
            A[i, j] = Mq[prim[i], prim[j]]
    ok = _cholesky_solve(A, x, n)
    if not ok:
        fail[0] = t                        # where, for the caller's message
        fail[1:] = y
    power = 0.0
    for k in range(M):
        power += applied[k] * qd[k]
    for k in range(n):
        out[k] = y[n + k]
        out[n + k] = x[k]
    out[2 * n] = power
    for k in range(2 * n + 1, out.size):
        out[k] = 0.0
    return ok


@njit(cache=True, nogil=True)
def _rms(x):
    return np.sqrt(np.sum(x * x) / x.size)


@njit(cache=True, nogil=True)
def initial_step(t0, y0, f0, t_bound, rtol, atol, ip, fp, work):
    """scipy's select_initial_step (Hairer, Norsett, Wanner II.4) for DOP853."""
    interval = abs(t_bound - t0)
    if interval == 0.0:
        return 0.0, True
    scale = atol + np.abs(y0) * rtol
    d0 = _rms(y0 / scale)
    d1 = _rms(f0 / scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    ok = rhs(t0 + h0, y0 + h0 * f0, ip, fp, work)
    d2 = _rms((work - f0) / scale) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval), ok


@njit(cache=True, nogil=True)
def _dense_coefficients(K, y_old, y, f, h, t_old, A, C, D, F, ip, fp):
    """The 7th-order interpolant's coefficients F (7, n) of the last step (3 more stages)."""
    ok = True
    for s in range(N_STAGES + 1, N_EXTENDED):
        dy = np.zeros(y.size)
        for r in range(s):
            if A[s, r] != 0.0:
                dy += A[s, r] * K[r]
        ok = rhs(t_old + C[s] * h, y_old + h * dy, ip, fp, K[s]) and ok
    delta = y - y_old
    F[0] = delta
    F[1] = h * K[0] - delta
    F[2] = 2.0 * delta - h * (f + K[0])
    for p in range(D.shape[0]):
        acc = np.zeros(y.size)
        for r in range(N_EXTENDED):
            if D[p, r] != 0.0:
                acc += D[p, r] * K[r]
        F[3 + p] = h * acc
    return ok


@njit(cache=True, nogil=True)
def _dense_value(F, t_old, h, y_old, t, out):
    x = (t - t_old) / h
    y = np.zeros(y_old.size)
    for i in range(F.shape[0]):
        y += F[F.shape[0] - 1 - i]
        if i % 2 == 0:
            y *= x
        else:
            y *= 1.0 - x
    out[:] = y + y_old


@njit(cache=True, nogil=True)
def advance(st, y, f, y_old, K, F, grid, i, out, max_evals, ip, fp, A, B, C, E3, E5, D):
    """Integrate on from st = [t, h_abs, t_old, h_prev, rtol, atol, tiny, pending]
    and fill ``out`` with the states at grid[i], grid[i+1], ...

    Returns (i, rows filled, status, evaluations).  ``pending`` = 1 while the
    interpolant F of the last step still has grid times to give.
    """
    t, h_abs, t_old, h_prev = st[0], st[1], st[2], st[3]
    rtol, atol, tiny = st[4], st[5], st[6]
    t_bound = grid[grid.size - 1]
    k = 0
    nev = 0
    status = RUNNING
    cap = out.shape[0]
    N = y.size
    ys = np.empty(N)          # a stage's state
    y_new = np.empty(N)
    while True:
        # the grid times the last step passed
        while st[7] == 1.0 and i < grid.size and grid[i] <= t and k < cap:
            if grid[i] == t:
                out[k] = y
            else:
                _dense_value(F, t_old, t - t_old, y_old, grid[i], out[k])
            i += 1
            k += 1
        if i < grid.size and grid[i] <= t:
            break                          # the buffer is full: the caller drains it
        st[7] = 0.0
        if i >= grid.size:
            status = DONE
            break
        if nev >= max_evals:
            break
        if t == t_bound:
            status = DONE
            break
        # one step (scipy's RungeKutta._step_impl)
        min_step = 10.0 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        t_new = t
        while not accepted:
            if not np.isfinite(h_abs):
                status = NOT_FINITE
                break
            if h_abs < min_step:
                status = TOO_SMALL
                break
            t_new = t + h_abs
            if t_new - t_bound > 0.0:
                t_new = t_bound
            h = t_new - t
            h_abs = abs(h)
            K[0] = f
            for s in range(1, N_STAGES):
                for m in range(N):
                    acc = 0.0
                    for r in range(s):
                        acc += A[s, r] * K[r, m]
                    ys[m] = y[m] + h * acc
                if not rhs(t + C[s] * h, ys, ip, fp, K[s]):
                    status = NOT_POSITIVE
            for m in range(N):
                acc = 0.0
                for r in range(N_STAGES):
                    acc += B[r] * K[r, m]
                y_new[m] = y[m] + h * acc
            if not rhs(t + h, y_new, ip, fp, K[N_STAGES]):
                status = NOT_POSITIVE
            nev += N_STAGES
            if status == NOT_POSITIVE:
                break
            n5 = 0.0
            n3 = 0.0
            finite = True
            for m in range(N):
                finite = finite and np.isfinite(y_new[m])
                scale = atol + max(abs(y[m]), abs(y_new[m])) * rtol
                a5 = 0.0
                a3 = 0.0
                for r in range(N_STAGES + 1):
                    a5 += E5[r] * K[r, m]
                    a3 += E3[r] * K[r, m]
                a5 /= scale
                a3 /= scale
                n5 += a5 * a5
                n3 += a3 * a3
            if n5 == 0.0 and n3 == 0.0:
                err = 0.0
            else:
                err = abs(h) * n5 / np.sqrt((n5 + 0.01 * n3) * N)
            if err < 1.0:
                if err == 0.0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                factor = SAFETY * err ** ERROR_EXPONENT
                if not factor > MIN_FACTOR:     # Python's max(0.2, nan) is 0.2
                    factor = MIN_FACTOR
                h_abs *= factor
                rejected = True
        if status != RUNNING:
            break
        if not (finite and np.isfinite(h_abs)):
            status = NOT_FINITE          # as the Python loop checks after each step
            t = t_new
            break
        t_old = t
        h_prev = h
        y_old[:] = y
        t = t_new
        y[:] = y_new
        f[:] = K[N_STAGES]
        if abs(h_prev) < tiny and t < t_bound:
            status = CRAWLING
            break
        if grid[i] <= t:
            if not _dense_coefficients(K, y_old, y, f, h_prev, t_old, A, C, D, F, ip, fp):
                status = NOT_POSITIVE
                break
            nev += N_EXTENDED - N_STAGES - 1
            st[7] = 1.0
    st[0], st[1], st[2], st[3] = t, h_abs, t_old, h_prev
    return i, k, status, nev


class TreeIntegrator:
    """DOP853 on the compiled right-hand side of an all-primary, constant-load model.

    Built from an :class:`~dames_core.dynamics.EquationsOfMotion` whose ``free`` is true
    and whose user parts are fixed (``eom._fixed``); ``integrate`` has the protocol of
    :func:`dames_core.integrators.integrate`.
    """

    #: evaluations per compiled call: about 0.1 s of work, so cancel stays prompt
    WORK_PER_CALL = 2e7

    def __init__(self, eom):
        i64 = lambda a: np.ascontiguousarray(a, dtype=np.int64)   # noqa: E731
        f64 = lambda a: np.ascontiguousarray(a, dtype=float)      # noqa: E731
        SL, SA, g = eom._SL, eom._SA, eom.geom
        self.eom = eom
        self.n = eom.n
        self.ip = (i64(eom.primary), i64(SL.rows), i64(SL.cols), i64(SA.rows), i64(SA.cols))
        self.fail = np.zeros(2 * self.n + 3)
        self.fp = (f64(g.cl), f64(g.alc), f64(SL.signs), f64(SA.signs), f64(eom._W),
                   f64(eom._weight.real), f64(eom._weight.imag), f64(eom._rot),
                   f64(eom._fixed), self.fail, workspace(self.n, eom.M, g.nel))
        self.coef = coefficients()
        self.evaluations = 0
        nel = g.nel
        self.max_evals = int(max(64, self.WORK_PER_CALL / (nel * nel + self.n ** 3 + 100)))

    def evaluate(self, t, y):
        """One compiled evaluation (for output rows and tests)."""
        out = np.empty(y.size)
        self.evaluations += 1
        if not rhs(float(t), np.ascontiguousarray(y, dtype=float), self.ip, self.fp, out):
            self._not_positive()
        return out

    def _not_positive(self):
        """The numpy path's own message for the state where the Cholesky failed."""
        from ..errors import AnalysisFailure
        t, y = float(self.fail[0]), self.fail[1:]
        n = self.n
        self.eom.free_accelerations(t, y[:n], y[n:2 * n])   # raises with the coordinates
        raise AnalysisFailure("the reduced mass matrix is not positive definite", time=t)

    def integrate(self, grid, y0, rtol, atol, method="DOP853"):
        from ..integrators import (IntegrationError, MIN_STEP_FRACTION, crawling,
                                   not_finite)
        grid = np.ascontiguousarray(grid, dtype=float)
        y = np.array(y0, dtype=float)
        yield float(grid[0]), y.copy()
        if grid.size < 2:
            return
        rtol = max(float(rtol), 100 * np.finfo(float).eps)   # as scipy's validate_tol
        atol = float(atol)
        f = np.empty(y.size)
        if not rhs(float(grid[0]), y, self.ip, self.fp, f):
            self._not_positive()
        work = np.empty(y.size)
        h_abs, ok = initial_step(float(grid[0]), y, f, float(grid[-1]), rtol, atol,
                                 self.ip, self.fp, work)
        self.evaluations += 2
        if not (np.all(np.isfinite(f)) and np.isfinite(h_abs)):
            raise not_finite(method, float(grid[0]))
        if not ok:
            self._not_positive()
        tiny = MIN_STEP_FRACTION * float(np.min(np.diff(grid)))
        st = np.array([grid[0], h_abs, grid[0], 0.0, rtol, atol, tiny, 0.0])
        y_old = y.copy()
        K = np.zeros((N_EXTENDED, y.size))
        F = np.zeros((7, y.size))
        out = np.empty((min(grid.size, 1024), y.size))
        A, B, C, E3, E5, D = self.coef
        i = 1
        while i < grid.size:
            i, k, status, nev = advance(st, y, f, y_old, K, F, grid, i, out, self.max_evals,
                                        self.ip, self.fp, A, B, C, E3, E5, D)
            self.evaluations += nev
            first = i - k
            for r in range(k):
                yield float(grid[first + r]), out[r].copy()
            if status == NOT_POSITIVE:
                self._not_positive()
            if status == TOO_SMALL:
                raise IntegrationError(f"the {method} integrator failed: Required step size "
                                       f"is less than spacing between numbers.", st[0])
            if status == NOT_FINITE:
                raise not_finite(method, float(st[0]))
            if status == CRAWLING:
                raise crawling(method, rtol, atol, abs(st[3]), st[0])
