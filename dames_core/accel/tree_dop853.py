"""Forward dynamics of an all-primary model under constant loads, compiled with numba
(the kernels of the tree-dop853 accelerator, :mod:`dames_core.accel.tree`).

Each kernel mirrors one reference function, named in its docstring ("Mirrors"), and
tests/test_accelerators.py checks it against that function at random states:

* :func:`rhs`: :meth:`dames_core.dynamics.EquationsOfMotion.free_accelerations` (the
  loads each element carries, C, Mq as in ``mass_matrix``, the Cholesky solve) written
  as loops over the elements and selector rows (each element's length and angle move
  with at most one coordinate) in the primaries' order, the reduced mass matrix's lower
  triangle built in place: O(nel^2) flops, no Python calls and no allocation;
* :func:`mass_terms`: the constant mass terms of ``EquationsOfMotion`` (W, the weights
  beyond each element, R^T diag(I) R);
* :func:`element_terms`: :meth:`dames_core.geometry.Geometry.element_terms`;
* :func:`_energy`: :meth:`dames_core.dynamics.EquationsOfMotion.energy`;
* the integrator: scipy's DOP853 (``scipy.integrate.DOP853``: the same tableau, error
  norm, step-size control, initial step and 7th-order dense output, ported line by
  line), so a run gives scipy's steps to rounding (solve_ivp's own per-step Python work
  is what this port avoids).

Python calls :func:`start` once and :func:`advance` in chunks (at most ``max_evals``
evaluations or a full output buffer per call) so that progress, cancel and Ctrl+C keep
working; the rows come back with their derivative and energy (one more evaluation each,
as the numpy path's output step), so a short run is two compiled calls.  The kernels
release the GIL (``nogil``), so the desktop program paints while its worker integrates.
"""
from __future__ import annotations

import functools

import numpy as np
from numba import njit

from ..errors import AnalysisFailure
from ..integrators import IntegrationError, MIN_STEP_FRACTION, crawling, not_finite

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
ERROR_EXPONENT = -1.0 / 8.0          # DOP853: error estimator of order 7
N_STAGES, N_EXTENDED = 12, 16

_EPS = float(np.finfo(float).eps)

# status codes of advance()
RUNNING, DONE, NOT_POSITIVE, TOO_SMALL, CRAWLING, NOT_FINITE = 0, 1, 2, 3, 4, 5


@functools.cache
def coefficients():
    """DOP853's tableau from scipy (A, B, C, E3, E5, D), as contiguous arrays.

    Read as :mod:`dames_core.scipy_ode` reads scipy's solver files: without importing
    the rest of ``scipy.integrate``, which a compiled run never needs."""
    from ..scipy_ode import ivp_module
    co = ivp_module("dop853_coefficients")
    return tuple(np.ascontiguousarray(a, dtype=float)
                 for a in (co.A, co.B, co.C, co.E3, co.E5, co.D))


#: rows of the element scratch array: cos th, sin th, L, L cos, L sin, the acceleration
#: with qdd_p = 0 (x, y) and W times it (x, y)
_C, _S, _L, _LC, _LS, _VX, _VY, _UX, _UY = range(9)
#: from this size on LAPACK's blocked potrf beats the loop below
LAPACK_FROM = 48


def workspace(n, nel):
    """The scratch arrays of :func:`rhs` (one set per model: no allocation per
    evaluation): the element terms (9, nel), Mq's lower triangle (n, n), a column and C's reciprocal
    diagonal (2, n)."""
    return np.zeros((9, nel)), np.zeros((n, n)), np.zeros((2, n))


@njit(cache=True, nogil=True)
def _lapack_cholesky(A):
    """C in A's lower triangle (LAPACK's potrf reads the lower triangle of a C array)."""
    try:
        C = np.linalg.cholesky(A)
    except Exception:
        return False
    A[:, :] = C
    return True


@njit(cache=True, nogil=True)
def _cholesky_solve(A, x, col, n):
    """A x = b in place (x holds b; A's lower triangle only): Cholesky A = C C^T, C in
    A's lower triangle.  False when A is not positive definite (or not finite).

    The divisions by C's diagonal are products with its reciprocals (col[1]): the
    small factorisation waits on a division's latency; the loop form solves C x' = b
    row by row along with C (the same sums as column by column, overlapped)."""
    inv = col[1]
    if n >= LAPACK_FROM:
        if not _lapack_cholesky(A):
            return False
        for j in range(n):            # C x' = b, column by column
            inv[j] = 1.0 / A[j, j]
            v = x[j] * inv[j]
            x[j] = v
            for i in range(j + 1, n):
                x[i] -= A[i, j] * v
    else:
        for j in range(n):
            d = A[j, j]
            v = x[j]                  # C x' = b along with row j of C
            for k in range(j):
                c = A[j, k]
                d -= c * c
                v -= c * x[k]
            if not d > 0.0:
                return False
            d = np.sqrt(d)
            A[j, j] = d
            r = 1.0 / d
            inv[j] = r
            x[j] = v * r
            for i in range(j + 1, n):
                w = A[i, j]
                for k in range(j):
                    w -= A[i, k] * A[j, k]
                A[i, j] = w * r
    for j in range(n - 1, -1, -1):    # C^T x = x', row j of C at a time
        v = x[j] * inv[j]
        x[j] = v
        for i in range(j):
            x[i] -= A[j, i] * v
    return True


@njit(cache=True, nogil=True, inline="always")
def _add_lower(A, p, r, v, same_row):
    """A term v of the pair of selector rows at positions (p, r), into A's lower
    triangle; a pair of two rows on one coordinate adds v and its mirror (v twice),
    a row with itself once."""
    if p > r:
        A[p, r] += v
    elif p < r:
        A[r, p] += v
    else:
        A[p, p] += v if same_row else v + v


@njit(cache=True, nogil=True, inline="always")
def _add_quadratic(A, rows, pos, signs, W, X, Y):
    """A += S^T (W o K) S over one selector's rows (rows, their positions among the
    primaries, signs), K_ab = X_a X_b + Y_a Y_b, into A's lower triangle."""
    for i in range(rows.size):
        a, p, si = rows[i], pos[i], signs[i]
        xa, ya = X[a], Y[a]
        for j in range(i + 1):
            b = rows[j]
            _add_lower(A, p, pos[j], si * signs[j] * W[a, b] * (xa * X[b] + ya * Y[b]),
                       j == i)


@njit(cache=True, nogil=True)
def rhs(t, y, ip, fp, out):
    """dy = (qd_p, qdd_p, power of the loads, 0); returns False when Mq is not positive.
    Mirrors EquationsOfMotion.free_accelerations (and mass_matrix for Mq).

    Everything in the order of the primaries (all coordinates are primary here): each
    element's length and angle follow at most one of them (``eL``, ``eA``: its position
    or -1; ``lr, lp`` and ``ar, ap``: the selector rows and their positions), so the
    reduced mass matrix is built directly, its lower triangle only."""
    eL, eA, lr, lp, ar, ap = ip
    cl, alc, sL, sA, ls, sa, W, wx, wy, rot, applied, fail, E, A, col = fp
    n = applied.size
    nel = cl.size
    for e in range(nel):
        L = cl[e]
        th = alc[e]
        Ld = 0.0
        thd = 0.0
        k = eL[e]
        if k >= 0:
            L += sL[e] * y[k]
            Ld = sL[e] * y[n + k]
        k = eA[e]
        if k >= 0:
            th += sA[e] * y[k]
            thd = sA[e] * y[n + k]
        ce, se = np.cos(th), np.sin(th)
        E[_C, e], E[_S, e], E[_L, e] = ce, se, L
        E[_LC, e], E[_LS, e] = L * ce, L * se
        # the element's acceleration with qdd_p = 0: (-L thd^2 + 2i Ld thd) e
        ae = -L * thd * thd
        an = 2.0 * Ld * thd
        E[_VX, e] = ae * ce - an * se
        E[_VY, e] = ae * se + an * ce
        E[_UX, e] = 0.0
        E[_UY, e] = 0.0
    # W times those accelerations, column by column (W is symmetric): each sum in the
    # order of a row's dot product, and the inner loop runs along contiguous memory
    for j in range(nel):
        vx, vy = E[_VX, j], E[_VY, j]
        for e in range(nel):
            E[_UX, e] += W[j, e] * vx
            E[_UY, e] += W[j, e] * vy
    # the load each element carries (its weight beyond less W a), in the element's frame
    # (along, across), at the coordinates that move it
    x = out[n:2 * n]
    for k in range(n):
        x[k] = applied[k]
    for e in range(nel):
        fx = wx[e] - E[_UX, e]
        fy = wy[e] - E[_UY, e]
        ce, se = E[_C, e], E[_S, e]
        k = eL[e]
        if k >= 0:
            x[k] += sL[e] * (ce * fx + se * fy)
        k = eA[e]
        if k >= 0:
            x[k] += sA[e] * E[_L, e] * (ce * fy - se * fx)
    # Mq = rot + S_A^T (W o K_AA) S_A + S_L^T (W o K_LL) S_L + (cross + cross^T), its
    # lower triangle: the pair of selector rows i >= j once (W o K is symmetric), at
    # (max, min) of their positions; twice when both rows move one coordinate
    for i in range(n):
        for j in range(i + 1):
            A[i, j] = rot[i, j]
    _add_quadratic(A, ar, ap, sa, W, E[_LC], E[_LS])     # K_AA = L_a L_b cos(th_a - th_b)
    _add_quadratic(A, lr, lp, ls, W, E[_C], E[_S])       # K_LL = cos(th_a - th_b)
    for i in range(lr.size):                             # K_LA = L_b sin(th_a - th_b)
        a, p, si = lr[i], lp[i], ls[i]
        ca, sa_ = E[_C, a], E[_S, a]
        for j in range(ar.size):
            b, r = ar[j], ap[j]
            v = si * sa[j] * W[a, b] * (sa_ * E[_LC, b] - ca * E[_LS, b])
            _add_lower(A, p, r, v, False)
    ok = _cholesky_solve(A, x, col, n)
    if not ok:
        fail[0] = t                        # where, for the caller's message
        fail[1:] = y
    power = 0.0
    for k in range(n):
        power += applied[k] * y[n + k]
        out[k] = y[n + k]
    out[2 * n] = power
    for k in range(2 * n + 1, out.size):
        out[k] = 0.0
    return ok


@njit(cache=True, nogil=True)
def _energy(y, fp):
    """(T, V) of the state of the last :func:`rhs` call: T = 1/2 |C^T qd|^2 with its
    Cholesky factor C (Mq = C C^T), V = g sum m_j y_j = -sum_e wy_e L_e sin th_e.
    Mirrors EquationsOfMotion.energy."""
    wy, E, A = fp[8], fp[12], fp[13]
    n = A.shape[0]
    T = 0.0
    for j in range(n):
        acc = 0.0
        for i in range(j, n):
            acc += A[i, j] * y[n + i]
        T += acc * acc
    V = 0.0
    for e in range(wy.size):
        V -= wy[e] * E[_LS, e]
    return 0.5 * T, V


@njit(cache=True, nogil=True)
def _row_values(t, row, N, ip, fp):
    """An output row [y | dy | T, V] from its y: False when Mq is not positive."""
    ok = rhs(t, row[:N], ip, fp, row[N:2 * N])
    if ok:
        row[2 * N], row[2 * N + 1] = _energy(row[:N], fp)
    return ok


@njit(cache=True, nogil=True)
def evaluate_row(t, row, ip, fp):
    """:func:`_row_values` for a row outside a run (one dispatch)."""
    return _row_values(t, row, (row.size - 2) // 2, ip, fp)


@njit(cache=True, nogil=True)
def mass_terms(P, m, I, turning, turned_by, eA, g, W, wy, rot):
    """The constant mass terms of :func:`rhs`: W = P^T diag(m) P, the weight beyond each
    element wy = -g m @ P (its x part is 0), and rot = R^T diag(I) R in the primaries'
    order (the inertia of joint turning[k] turns with the angle of element
    turned_by[k], that is with primary eA[e], or with none).  Mirrors
    EquationsOfMotion's W, weight and rot (MassModel.rotation_inertia)."""
    nj, nel = P.shape
    W[:, :] = 0.0
    wy[:] = 0.0
    rot[:, :] = 0.0
    for j in range(nj):
        mj = m[j]
        for a in range(nel):
            pa = mj * P[j, a]
            if pa != 0.0:
                wy[a] -= g * pa
                for b in range(nel):
                    W[a, b] += pa * P[j, b]
    for k in range(turning.size):
        c = eA[turned_by[k]]
        if c >= 0:
            rot[c, c] += I[turning[k]]


@njit(cache=True, nogil=True)
def joint_terms(row, ip, fp, P, terms, out):
    """P @ :func:`element_terms`: the joints' positions, velocities and accelerations
    (nj, 6) of an output row."""
    element_terms(row, ip, fp, terms)
    nj, nel = P.shape
    for j in range(nj):
        for c in range(6):
            out[j, c] = 0.0
        for e in range(nel):
            p = P[j, e]
            if p != 0.0:
                for c in range(6):
                    out[j, c] += p * terms[e, c]


@njit(cache=True, nogil=True)
def element_terms(row, ip, fp, out):
    """Mirrors :meth:`dames_core.geometry.Geometry.element_terms`: (nel, 6) of an output row
    [y | dy | T, V]: v, dv/dt, d2v/dt2 of each element, each ``a e + b n`` with (a, b) =
    (L, 0), (Ld, L thd), (Ldd - L thd^2, L thdd + 2 Ld thd), e = (cos, sin),
    n = (-sin, cos)."""
    eL, eA = ip[0], ip[1]
    cl, alc, sL, sA = fp[0], fp[1], fp[2], fp[3]
    N = (row.size - 2) // 2
    n = (N - 2) // 2
    for e in range(cl.size):
        L, th = cl[e], alc[e]
        Ld = Ldd = thd = thdd = 0.0
        k = eL[e]
        if k >= 0:
            L += sL[e] * row[k]
            Ld = sL[e] * row[n + k]
            Ldd = sL[e] * row[N + n + k]
        k = eA[e]
        if k >= 0:
            th += sA[e] * row[k]
            thd = sA[e] * row[n + k]
            thdd = sA[e] * row[N + n + k]
        c, s = np.cos(th), np.sin(th)
        a1, b1 = Ld, L * thd
        a2, b2 = Ldd - L * thd * thd, L * thdd + 2.0 * Ld * thd
        out[e, 0], out[e, 1] = L * c, L * s
        out[e, 2], out[e, 3] = a1 * c - b1 * s, a1 * s + b1 * c
        out[e, 4], out[e, 5] = a2 * c - b2 * s, a2 * s + b2 * c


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
    out[:] = 0.0
    for i in range(F.shape[0]):
        out += F[F.shape[0] - 1 - i]
        if i % 2 == 0:
            out *= x
        else:
            out *= 1.0 - x
    out += y_old


@njit(cache=True, nogil=True)
def start(grid, rtol, atol, min_step_fraction, S, st, row, ip, fp):
    """The first row [y0 | dy | T, V] (y0 in S[0]), f = S[1] and the first step (scipy's
    order of checks); st = [t, h_abs, t_old, h_prev, rtol, atol, tiny, pending] for
    :func:`advance`.  Returns (status, evaluations)."""
    y, f = S[0], S[1]
    N = y.size
    row[:N] = y
    if not _row_values(grid[0], row, N, ip, fp):
        return NOT_POSITIVE, 1
    f[:] = row[N:2 * N]
    if grid.size < 2:
        return DONE, 1
    t0, t_bound = grid[0], grid[grid.size - 1]
    h_abs, ok = initial_step(t0, y, f, t_bound, rtol, atol, ip, fp, S[3])
    finite = np.isfinite(h_abs)
    for m in range(N):
        finite = finite and np.isfinite(f[m])
    if not finite:
        return NOT_FINITE, 2
    if not ok:
        return NOT_POSITIVE, 2
    tiny = np.inf
    for m in range(grid.size - 1):
        tiny = min(tiny, grid[m + 1] - grid[m])
    st[0], st[1], st[2], st[3] = t0, h_abs, t0, 0.0
    st[4], st[5], st[6], st[7] = rtol, atol, min_step_fraction * tiny, 0.0
    S[2] = y
    return RUNNING, 2


@njit(cache=True, nogil=True)
def advance(st, S, K, F, grid, i, rows, max_evals, ip, fp, co):
    """Integrate on from st (see :func:`start`; y, f, y_old in S[0], S[1], S[2]) and fill
    ``rows`` with [y | dy | T, V] at grid[i], grid[i+1], ...

    Returns (i, rows filled, status, evaluations).  ``pending`` = 1 while the
    interpolant F of the last step still has grid times to give.
    """
    A, B, C, E3, E5, D = co
    y, f, y_old = S[0], S[1], S[2]
    t, h_abs, t_old, h_prev = st[0], st[1], st[2], st[3]
    rtol, atol, tiny = st[4], st[5], st[6]
    t_bound = grid[grid.size - 1]
    k = 0
    nev = 0
    status = RUNNING
    cap = rows.shape[0]
    N = y.size
    ys = np.empty(N)          # a stage's state
    y_new = np.empty(N)
    acc = np.empty(N)
    while True:
        # the grid times the last step passed
        while st[7] == 1.0 and i < grid.size and grid[i] <= t and k < cap:
            if grid[i] == t:
                rows[k, :N] = y
            else:
                _dense_value(F, t_old, t - t_old, y_old, grid[i], rows[k, :N])
            nev += 1
            if not _row_values(grid[i], rows[k], N, ip, fp):
                status = NOT_POSITIVE
                break
            i += 1
            k += 1
        if status != RUNNING:
            break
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
        # one step (scipy's RungeKutta._step_impl); the stage sums run along the state
        # (contiguous), each in scipy's order of the stages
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
                acc[:] = 0.0
                for r in range(s):
                    a = A[s, r]
                    for m in range(N):
                        acc[m] += a * K[r, m]
                for m in range(N):
                    ys[m] = y[m] + h * acc[m]
                if not rhs(t + C[s] * h, ys, ip, fp, K[s]):
                    status = NOT_POSITIVE
            acc[:] = 0.0
            for r in range(N_STAGES):
                b = B[r]
                for m in range(N):
                    acc[m] += b * K[r, m]
            for m in range(N):
                y_new[m] = y[m] + h * acc[m]
            if not rhs(t + h, y_new, ip, fp, K[N_STAGES]):
                status = NOT_POSITIVE
            nev += N_STAGES
            if status == NOT_POSITIVE:
                break
            ys[:] = 0.0               # the errors of order 5 (ys) and 3 (acc)
            acc[:] = 0.0
            for r in range(N_STAGES + 1):
                e5, e3 = E5[r], E3[r]
                for m in range(N):
                    ys[m] += e5 * K[r, m]
                    acc[m] += e3 * K[r, m]
            n5 = 0.0
            n3 = 0.0
            finite = True
            for m in range(N):
                finite = finite and np.isfinite(y_new[m])
                scale = atol + max(abs(y[m]), abs(y_new[m])) * rtol
                a5 = ys[m] / scale
                a3 = acc[m] / scale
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


def _index(eom) -> tuple:
    """(eL, eA, lr, lp, ar, ap, sL, sA, ls, as_, P, turning, turned_by): per element the
    position of the primary its length / angle follows (-1: none) and the sign; the
    selector rows, their positions and signs (:func:`rhs`); P and the joints whose
    inertia turns with an element (:func:`mass_terms`), as copies."""
    g = eom.geom
    (lr, lc, ls), (ar, ac, as_) = g.SL_entries, g.SA_entries   # one entry a row at most
    p = eom.primary
    n, nel = p.size, g.nel
    i64 = np.int64
    lr, lp, ar, ap = (np.array(x, i64) for x in (lr, lc, ar, ac))   # (copies)
    if not eom.identity:    # coordinate -> its primary's position
        pos = np.empty(eom.M, dtype=i64)
        pos[p] = np.arange(n)
        lp, ap = pos[lp], pos[ap]
    ls, as_ = np.array(ls, float), np.array(as_, float)
    eL, eA = np.full(nel, -1, i64), np.full(nel, -1, i64)
    sL, sA = np.zeros(nel), np.zeros(nel)
    eL[lr], sL[lr], eA[ar], sA[ar] = lp, ls, ap, as_
    ms = eom.masses
    P = np.array(eom.P, float, order="C")
    return (eL, eA, lr, lp, ar, ap, sL, sA, ls, as_, P, np.array(ms.turning, i64),
            np.array(ms.turned_by, i64))


class TreeIntegrator:
    """DOP853 on the compiled right-hand side of an all-primary, constant-load model.

    Built from an :class:`~dames_core.dynamics.EquationsOfMotion` whose ``free`` is true
    and the constant user parts of C, ``fixed`` (``eom.fixed_user_parts``: the
    accelerator applies, :func:`dames_core.accel.tree.applies`); ``integrate`` has the
    protocol of
    :func:`dames_core.integrators.integrate`, and :meth:`row_values` gives the derivative
    and energy of the rows it yields (computed with them, in the compiled loop).
    """

    #: the work (flops, roughly) of one compiled call: small enough that progress and
    #: cancel stay prompt, large enough that the calls' overhead does not count
    WORK_PER_CALL = 2e7

    def __init__(self, eom, fixed):
        g = eom.geom
        p = eom.primary
        n, nel = p.size, g.nel
        # writable (numba compiles anew for read-only arrays); the kernels only read them
        (eL, eA, lr, lp, ar, ap, sL, sA, ls, as_, P, turning, turned_by) = _index(eom)
        ms = eom.masses
        W, wy, rot = np.empty((nel, nel)), np.empty(nel), np.empty((n, n))
        mass_terms(P, ms.m0, ms.I0, turning, turned_by, eA, float(eom.gravity), W, wy, rot)
        #: the constant generalized forces (usl, fpc) in the primaries' order
        self.applied = applied = np.ascontiguousarray(fixed[p], float)
        self.eom = eom
        self.n = n
        self._P, self._terms = P, np.empty((nel, 6))
        self.ip = (eL, eA, lr, lp, ar, ap)
        self.fail = np.zeros(2 * n + 3)
        # (copies of Geometry's cl and alc, which are read-only)
        self.fp = (np.array(g.cl), np.array(g.alc), sL, sA, ls, as_, W, np.zeros(nel), wy, rot, applied,
                   self.fail, *workspace(n, nel))
        self.coef = coefficients()
        self.evaluations = 0
        self.max_evals = int(max(64, self.WORK_PER_CALL / (nel * nel + n ** 3 + 100)))
        self._last = None       # (y, row) of the row integrate() yielded last

    def row_values(self, t, y):
        """(dy, T, V) at an output state: those computed with the row when ``y`` is the
        array integrate() yielded last (passed back unchanged), else one evaluation."""
        N = y.size
        row = self._row(t, y)
        return row[N:2 * N], float(row[-2]), float(row[-1])

    def joint_terms(self, t, y):
        """P @ :meth:`Geometry.element_terms`: the (nj, 6) joint positions, velocities
        and accelerations of an output state, from its row (what
        :meth:`Geometry.joint_kinematics` takes as ``joints``)."""
        P = self._P
        out = np.empty((P.shape[0], 6))
        joint_terms(self._row(t, y), self.ip, self.fp, P, self._terms, out)
        return out

    def _row(self, t, y):
        if self._last is not None and self._last[0] is y:
            return self._last[1]
        N = y.size
        row = np.empty(2 * N + 2)
        row[:N] = y
        self.evaluations += 1
        if not evaluate_row(float(t), row, self.ip, self.fp):
            self._not_positive()
        self._last = (y, row)
        return row

    def _not_positive(self):
        """The numpy path's own message for the state where the Cholesky failed."""
        t, y = float(self.fail[0]), self.fail[1:]
        n = self.n
        self.eom.free_accelerations(t, y[:n], y[n:2 * n])   # raises with the coordinates
        raise AnalysisFailure("the reduced mass matrix is not positive definite", time=t)

    def _yield_row(self, t, row, N):
        y = row[:N]
        self._last = (y, row)
        return float(t), y

    def integrate(self, grid, y0, rtol, atol, method="DOP853"):
        grid = np.ascontiguousarray(grid, dtype=float)
        N = len(y0)
        S = np.empty((4, N))          # y, f, y_old, a scratch state
        S[0] = y0
        st = np.empty(8)
        row = np.empty(2 * N + 2)
        rtol = max(float(rtol), 100 * _EPS)   # as scipy's validate_tol
        atol = float(atol)
        status, nev = start(grid, rtol, atol, MIN_STEP_FRACTION, S, st, row, self.ip,
                            self.fp)
        self.evaluations += nev
        if status == NOT_POSITIVE and nev == 1:
            self._not_positive()            # the first row itself fails
        yield self._yield_row(grid[0], row, N)
        if status == NOT_FINITE:
            raise not_finite(method, float(grid[0]))
        if status == NOT_POSITIVE:
            self._not_positive()
        if status == DONE:
            return
        K = np.zeros((N_EXTENDED, N))
        F = np.zeros((7, N))
        rows = np.empty((min(grid.size, 1024), 2 * N + 2))
        i = 1
        while i < grid.size:
            i, k, status, nev = advance(st, S, K, F, grid, i, rows, self.max_evals,
                                        self.ip, self.fp, self.coef)
            self.evaluations += nev
            first = i - k
            for r in range(k):
                yield self._yield_row(grid[first + r], rows[r].copy(), N)
            if status == NOT_POSITIVE:
                self._not_positive()
            if status == TOO_SMALL:
                raise IntegrationError(f"the {method} integrator failed: Required step size "
                                       f"is less than spacing between numbers.", st[0])
            if status == NOT_FINITE:
                raise not_finite(method, float(st[0]))
            if status == CRAWLING:
                raise crawling(method, rtol, atol, abs(st[3]), st[0])


def warm_up() -> None:
    """Compile every kernel for the types of a run (:mod:`dames_core.accel.background`):
    a forward run of a two-link pendulum chain (all primary, constant loads) through
    the analysis, so that what compiles is what a run calls."""
    from .. import api
    from ..model import (Characteristic, CodeSections, Element, Joint, Model,
                         PrimaryCoordinate)
    n = 2
    model = Model(
        title="warm-up chain",
        char=Characteristic(nel=n, nl=0, nco=n, nj=n + 1, dt=0.05, tt=0.1, kd=1, gr=9.81,
                            el=1.0, npc=n),
        elements=[Element(ne=i, cl=1.0, ialv=i, nii=i, nti=i + 1) for i in range(1, n + 1)],
        joints=[Joint(jn=1)] + [Joint(jn=i + 1, xma=1.0, path=list(range(1, i + 1)))
                                for i in range(1, n + 1)],
        primaries=[PrimaryCoordinate(k=i, ti=-1.2, elements=[i]) for i in range(1, n + 1)],
        code=CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload="return\n",
                          drive="fpc(1)=0\nfpc(2)=0\nreturn\n"))
    res = api.run(model)
    if "tree-dop853" not in (res.info.get("accelerator") or ""):
        raise RuntimeError("the warm-up run did not take the compiled integrator")
