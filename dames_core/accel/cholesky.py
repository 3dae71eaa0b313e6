"""The sparse Cholesky of large structures: when it applies, and the solve.

K X = P of a large positive definite stiffness matrix along a nested dissection of the
freedoms' positions (:mod:`dames_core.accel.ordering`) by a multifrontal Cholesky
(:mod:`dames_core.accel.sparse_cholesky`, imported with numba only when a structure
first needs it).  The reference is SuperLU (:meth:`dames_core.structure.Structure.solve`);
where the Cholesky cannot vouch for its answer it returns None and SuperLU, with its
diagnosis of a mechanism, runs instead.
"""
from __future__ import annotations

from .ordering import nested_dissection

#: from this many active freedoms: below, SuperLU's fill is small enough that the
#: ordering and the fronts do not pay (docs/performance.md, case 5)
CHOLESKY_FROM = 20_000


def applies(n_active: int) -> bool:
    """Whether a (sparse) stiffness matrix of ``n_active`` freedoms takes the Cholesky."""
    return n_active >= CHOLESKY_FROM


class Solver:
    """The Cholesky of one structure's K: the pattern-only work (the dissection and the
    symbolic analysis) done at the first solve and kept for the next."""

    def __init__(self):
        self.dissection = None     # (order, tree), or False: no usable positions
        self.symbolic = None       # sparse_cholesky.Symbolic of K's pattern

    def solve(self, Ks, Ps, positions, singular):
        """X with Ks X = Ps (Ks symmetric, sparse CSC, diagonally scaled), or None
        where the Cholesky does not apply: the freedoms have no usable positions
        (``positions()`` gives (n, 2) or None), a front would be too large (a cluster
        the dissection cannot split), or K is not positive definite by a margin (a
        pivot <= ``singular`` of the largest: the threshold the LU path applies to U's
        diagonal)."""
        if self.dissection is None:
            xy = positions()
            self.dissection = False if xy is None else \
                nested_dissection(Ks.indptr, Ks.indices, xy)
        if self.dissection is False:
            return None
        from . import sparse_cholesky      # numba: loaded by the first large structure
        if self.symbolic is None or not self.symbolic.fits(Ks):
            self.symbolic = sparse_cholesky.analyse(Ks, *self.dissection)
            if self.symbolic is None:
                return None
        f = self.symbolic.factor(Ks)
        if f is None or f.pivots.min() < singular * f.pivots.max():
            return None
        # one step of refinement: the dissection order loses a few digits against
        # SuperLU's on slender members (a cantilever of 80 elements: 4e-9 vs 3e-10
        # relative)
        X = f.solve(Ps)
        return X + f.solve(Ps - Ks @ X)
