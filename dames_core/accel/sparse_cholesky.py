"""A multifrontal sparse Cholesky factorization K = L L^T along a nested-dissection tree.

SuperLU (``scipy.sparse.linalg.splu``) factors the stiffness matrix of a large frame
with level-2 kernels and its minimum-degree fill grows faster than N log N
(docs/performance.md, case 5).  K is symmetric
positive definite whenever the structure is not a mechanism, so a Cholesky along the
dissection tree of ``ordering.nested_dissection`` does: every tree node (a separator
or a leaf part) gathers a dense *front* (its own freedoms, then the later freedoms
they couple to), adds K's entries and its children's update matrices, and factors it
with LAPACK/BLAS level-3 calls (potrf, trsm, syrk through scipy's cython bindings),
compiled with numba and cached on disk (import this module only when it is needed:
it imports numba; :mod:`dames_core.accel.cholesky` does so at a structure's first
accelerated solve).

``analyse`` does the pattern-only part once (None when the tree does not separate K's
pattern or a front would exceed MAX_FRONT); ``Symbolic.factor`` then factors any K of
that pattern (None when K is not positive definite in working precision: a pivot <= 0).
On None the caller takes the general path.
"""
from __future__ import annotations

import numba as nb
import numpy as np

#: fronts larger than this (a part the dissection could not split) are not worth it:
#: a dense front costs m^3 / 3 flops and 8 m^2 bytes, SuperLU stays sparse inside it
MAX_FRONT = 3000


class CholeskyFactor:
    """L of K[order][:, order] front by front; ``solve(b)`` solves K x = b."""

    def __init__(self, order, tree, upd_ptr, upd_idx, l_ptr, l_val, pivots):
        self.order, self.tree = order, tree
        self.upd_ptr, self.upd_idx = upd_ptr, upd_idx
        self.l_ptr, self.l_val = l_ptr, l_val
        #: the pivots L_kk^2 (the U diagonal of an LU without pivoting), in ``order``
        self.pivots = pivots

    def solve(self, b):
        y = np.asarray(b, float)[self.order].copy()
        _solve(self.tree, self.upd_ptr, self.upd_idx, self.l_ptr, self.l_val, y)
        x = np.empty_like(y)
        x[self.order] = y
        return x


class Symbolic:
    """What depends on K's pattern only, once per structure: the permutation of K's
    entries into ``order`` and the update rows of every front."""

    def __init__(self, K, order, tree, upd_ptr, upd_idx, indptr, indices, take):
        self.order, self.tree = order, tree
        self.pattern = (K.shape, K.indptr.copy(), K.indices.copy())
        self.upd_ptr, self.upd_idx = upd_ptr, upd_idx
        self.indptr, self.indices, self.take = indptr, indices, take
        sizes = tree[:, 1] - tree[:, 0]
        self.l_ptr = np.concatenate([[0], np.cumsum((sizes + np.diff(upd_ptr)) * sizes)])

    def fits(self, K):
        shape, indptr, indices = self.pattern
        return (K.shape == shape and np.array_equal(K.indptr, indptr)
                and np.array_equal(K.indices, indices))

    def factor(self, K):
        """The CholeskyFactor of K (of this pattern), or None if K is not positive definite."""
        l_val = np.empty(int(self.l_ptr[-1]))
        pivots = np.empty(K.shape[0])
        if not _numeric(self.tree, self.upd_ptr, self.upd_idx, self.indptr, self.indices,
                        K.data[self.take], self.l_ptr, l_val, pivots):
            return None
        return CholeskyFactor(self.order, self.tree, self.upd_ptr, self.upd_idx,
                              self.l_ptr, l_val, pivots)


def analyse(K, order, tree):
    """The Symbolic of the sparse CSC ``K`` (symmetric, canonical) in ``order`` along
    ``tree``, or None when the tree does not separate K's pattern or a front would
    exceed MAX_FRONT."""
    # K[order][:, order] of the entry numbers 1..nnz: where each entry of K goes
    numbered = K.copy()
    numbered.data = np.arange(1.0, K.nnz + 1.0)
    Kp = numbered[order][:, order].tocsc()
    Kp.sort_indices()
    take = Kp.data.astype(np.int64) - 1
    indptr, indices = Kp.indptr.astype(np.int64), Kp.indices.astype(np.int64)
    upd_ptr, upd_idx, ok = _symbolic(tree, indptr, indices, K.shape[0])
    fronts = tree[:, 1] - tree[:, 0] + np.diff(upd_ptr)
    if not ok or fronts.max(initial=0) > MAX_FRONT:
        return None
    return Symbolic(K, order, tree, upd_ptr, upd_idx, indptr, indices, take)


def factor(K, order, tree):
    """The CholeskyFactor of the symmetric sparse ``K`` in ``order``, or None (see above)."""
    symbolic = analyse(K, order, tree)
    return None if symbolic is None else symbolic.factor(K)


# -- the compiled kernels ---------------------------------------------------------------------
def _external(module, name, nargs):
    """scipy's BLAS/LAPACK routine as a numba external function (by symbol name, so that
    the compiled kernels can be cached on disk: a ctypes pointer cannot)."""
    import llvmlite.binding as llvm
    from numba import types
    from numba.extending import get_cython_function_address
    symbol = f"dames_{name}"
    llvm.add_symbol(symbol, get_cython_function_address(f"scipy.linalg.cython_{module}", name))
    return types.ExternalFunction(symbol, types.void(*([types.voidptr] * nargs)))


# Fortran calling convention: every argument by pointer (1-element arrays below)
dpotrf = _external("lapack", "dpotrf", 5)
dtrsm = _external("blas", "dtrsm", 11)
dsyrk = _external("blas", "dsyrk", 10)
dtrsv = _external("blas", "dtrsv", 8)
dgemv = _external("blas", "dgemv", 11)
CH_L, CH_R, CH_T, CH_N = (np.array([ord(c)], np.int8) for c in "LRTN")   # character args
ONE, MINUS, ZERO = (np.array([v]) for v in (1.0, -1.0, 0.0))
INC = np.array([1], np.int32)


@nb.njit(cache=True)
def _children(tree):
    """First child and next sibling of every tree node (-1: none)."""
    nn = tree.shape[0]
    first_child = np.full(nn, -1, np.int64)
    next_sib = np.full(nn, -1, np.int64)
    for k in range(nn - 1, -1, -1):
        p = tree[k, 2]
        if p >= 0:
            next_sib[k] = first_child[p]
            first_child[p] = k
    return first_child, next_sib

@nb.njit(cache=True)
def _symbolic(tree, indptr, indices, n):
    """Update rows of every front: the later rows its freedoms couple to, sorted."""
    nn = tree.shape[0]
    first_child, next_sib = _children(tree)
    mark = np.full(n, -1, np.int64)
    ptr = np.zeros(nn + 1, np.int64)
    cap = max(16, 4 * n)
    idx = np.empty(cap, np.int64)
    buf = np.empty(n, np.int64)
    for k in range(nn):
        lo, hi = tree[k, 0], tree[k, 1]
        m = 0
        for c in range(lo, hi):
            for q in range(indptr[c], indptr[c + 1]):
                r = indices[q]
                if r >= hi and mark[r] != k:
                    mark[r] = k
                    buf[m] = r
                    m += 1
        ch = first_child[k]
        while ch >= 0:
            for q in range(ptr[ch], ptr[ch + 1]):
                r = idx[q]
                if r < lo:                    # the tree does not separate K's pattern
                    return ptr, idx, False
                if r >= hi and mark[r] != k:
                    mark[r] = k
                    buf[m] = r
                    m += 1
            ch = next_sib[ch]
        if m and tree[k, 2] < 0:
            return ptr, idx, False
        if ptr[k] + m > cap:
            cap = 2 * (ptr[k] + m)
            grown = np.empty(cap, np.int64)
            grown[:ptr[k]] = idx[:ptr[k]]
            idx = grown
        idx[ptr[k]:ptr[k] + m] = np.sort(buf[:m])
        ptr[k + 1] = ptr[k] + m
    return ptr, idx[:ptr[nn]], True


@nb.njit(cache=True)
def _numeric(tree, uptr, uidx, indptr, indices, data, l_ptr, l_val, pivots):
    """Fronts in tree order: assemble, potrf, trsm, syrk; False if not SPD."""
    nn = tree.shape[0]
    n = pivots.size
    first_child, next_sib = _children(tree)
    loc = np.empty(n, np.int64)
    update = [np.empty(0) for _ in range(nn)]     # a child's Schur complement
    info = np.zeros(1, np.int32)
    dims = np.zeros(3, np.int32)                  # s, u = m - s, m (the leading dimension)
    for k in range(nn):
        lo, hi = tree[k, 0], tree[k, 1]
        s = hi - lo
        u = uptr[k + 1] - uptr[k]
        m = s + u
        for i in range(s):
            loc[lo + i] = i
        for i in range(u):
            loc[uidx[uptr[k] + i]] = s + i
        f = np.zeros(m * m)                        # column-major front, lower part
        for c in range(lo, hi):
            col = (c - lo) * m
            for q in range(indptr[c], indptr[c + 1]):
                r = indices[q]
                if r >= c:
                    f[loc[r] + col] += data[q]
        ch = first_child[k]
        while ch >= 0:
            cu = uptr[ch + 1] - uptr[ch]
            upd = update[ch]
            for j in range(cu):
                gj = loc[uidx[uptr[ch] + j]] * m
                for i in range(j, cu):
                    f[loc[uidx[uptr[ch] + i]] + gj] += upd[i + j * cu]
            update[ch] = np.empty(0)
            ch = next_sib[ch]
        dims[0], dims[1], dims[2] = s, u, m
        dpotrf(CH_L.ctypes, dims[0:].ctypes, f.ctypes, dims[2:].ctypes, info.ctypes)
        if info[0] != 0:
            return False
        for i in range(s):
            pivots[lo + i] = f[i + i * m] ** 2
        if u:
            f21 = f[s:]
            dtrsm(CH_R.ctypes, CH_L.ctypes, CH_T.ctypes, CH_N.ctypes, dims[1:].ctypes,
                  dims[0:].ctypes, ONE.ctypes, f.ctypes, dims[2:].ctypes, f21.ctypes,
                  dims[2:].ctypes)
            f22 = f[s + s * m:]
            dsyrk(CH_L.ctypes, CH_N.ctypes, dims[1:].ctypes, dims[0:].ctypes, MINUS.ctypes,
                  f21.ctypes, dims[2:].ctypes, ONE.ctypes, f22.ctypes, dims[2:].ctypes)
            upd = np.empty(u * u)
            for j in range(u):
                for i in range(j, u):
                    upd[i + j * u] = f22[i + j * m]
            update[k] = upd
        l_val[l_ptr[k]:l_ptr[k] + m * s] = f[:m * s]
    return True


@nb.njit(cache=True, inline="always")
def _front(tree, uptr, l_ptr, l_val, y, k, dims):
    """Front k of a sweep: its rows lo:hi, sizes s (pivots) and u (update rows), its
    factor columns lk, a copy of y over its pivots; dims <- (s, u, s + u) for BLAS."""
    lo, hi = tree[k, 0], tree[k, 1]
    s, u = hi - lo, uptr[k + 1] - uptr[k]
    dims[0], dims[1], dims[2] = s, u, s + u
    return lo, hi, s, u, l_val[l_ptr[k]:l_ptr[k + 1]], y[lo:hi].copy()


@nb.njit(cache=True)
def _solve(tree, uptr, uidx, l_ptr, l_val, y):
    """y <- K^-1 y in the factor's order: L z = y front by front, then L^T x = z."""
    nn = tree.shape[0]
    dims = np.zeros(3, np.int32)
    for k in range(nn):
        lo, hi, s, u, lk, ys = _front(tree, uptr, l_ptr, l_val, y, k, dims)
        dtrsv(CH_L.ctypes, CH_N.ctypes, CH_N.ctypes, dims[0:].ctypes, lk.ctypes, dims[2:].ctypes,
              ys.ctypes, INC.ctypes)
        y[lo:hi] = ys
        if u:
            w = np.empty(u)
            l21 = lk[s:]
            dgemv(CH_N.ctypes, dims[1:].ctypes, dims[0:].ctypes, ONE.ctypes, l21.ctypes,
                  dims[2:].ctypes, ys.ctypes, INC.ctypes, ZERO.ctypes, w.ctypes,
                  INC.ctypes)
            for i in range(u):
                y[uidx[uptr[k] + i]] -= w[i]
    for k in range(nn - 1, -1, -1):
        lo, hi, s, u, lk, ys = _front(tree, uptr, l_ptr, l_val, y, k, dims)
        if u:
            xu = np.empty(u)
            for i in range(u):
                xu[i] = y[uidx[uptr[k] + i]]
            l21 = lk[s:]
            dgemv(CH_T.ctypes, dims[1:].ctypes, dims[0:].ctypes, MINUS.ctypes, l21.ctypes,
                  dims[2:].ctypes, xu.ctypes, INC.ctypes, ONE.ctypes, ys.ctypes,
                  INC.ctypes)
        dtrsv(CH_L.ctypes, CH_T.ctypes, CH_N.ctypes, dims[0:].ctypes, lk.ctypes, dims[2:].ctypes,
              ys.ctypes, INC.ctypes)
        y[lo:hi] = ys
    return y



def warm_up() -> None:
    """Compile every kernel for the types of a run (:mod:`dames_core.accel.background`):
    the solve of a small positive definite grid (a Laplacian plus the identity) along
    its nested dissection, as :class:`dames_core.accel.cholesky.Solver` solves K."""
    import scipy.sparse as sps

    from .cholesky import Solver
    m = 12
    one = sps.diags([-np.ones(m - 1), 4.0 * np.ones(m), -np.ones(m - 1)], [-1, 0, 1])
    K = (sps.kron(sps.identity(m), one) + sps.kron(sps.diags(
        [-np.ones(m - 1), -np.ones(m - 1)], [-1, 1]), sps.identity(m))).tocsc()
    K.sort_indices()
    xy = np.array([(i, j) for i in range(m) for j in range(m)], float)
    b = np.ones(m * m)
    x = Solver().solve(K, b, lambda: xy, 1e-14)
    if x is None or not np.allclose(K @ x, b):
        raise RuntimeError("the sparse Cholesky's warm-up solve failed")
