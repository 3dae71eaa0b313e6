"""A fill-reducing ordering of a sparse symmetric matrix: geometric nested dissection.

The structure's stiffness matrix K couples freedoms of neighbouring joints, and the
joints' positions are known.  Split the freedoms at the median of their longer
coordinate extent, take the freedoms of one half that touch the other half as the
separator, order the two halves (recursively) first and the separator last.  Elimination
in this order keeps the fill inside the halves until the separators, which for a planar
frame (a 2-D mesh) gives a factor with O(N log N) entries, against the ~N^1.3 growth of
the minimum-degree orderings of SuperLU at 1e5 freedoms (docs/performance.md, case 5).
"""
from __future__ import annotations

import numpy as np

#: parts this small are not split further (their natural order is kept)
LEAF = 64


def nested_dissection(indptr, indices, xy, leaf: int | None = None):
    """(order, tree) of a symmetric sparsity pattern by geometric nested dissection.

    ``indptr``, ``indices``: the pattern in CSR (or CSC) form; ``xy`` (n, 2): a position
    per row; ``leaf``: parts up to this size are not split (default LEAF).  ``order``
    is the elimination order (a permutation of 0..n-1: row ``order[k]`` is eliminated
    k-th).  ``tree`` (nodes, 3) holds per node of the
    dissection tree (a separator or a leaf part) the range [lo, hi) of places in
    ``order`` it occupies and its parent node (-1 for a root), sorted by hi: children
    come before their parent.  Parts whose positions cannot be split (all equal) stay
    whole, in natural order.
    """
    leaf = LEAF if leaf is None else leaf
    xy = np.asarray(xy, float)
    n = xy.shape[0]
    order = np.empty(n, dtype=np.int64)
    side = np.zeros(n, dtype=np.int64)      # stamp of the left half being split
    stamp = 0
    nodes = []                               # [lo, hi, parent]
    stack = [(np.arange(n), 0, -1)]          # (rows of a part, its first place, parent node)
    while stack:
        part, lo, parent = stack.pop()
        if part.size == 0:
            continue
        split = None if part.size <= leaf else _split(part, xy)
        if split is None:
            order[lo:lo + part.size] = part
            nodes.append((lo, lo + part.size, parent))
            continue
        left, right = split
        stamp += 1
        side[left] = stamp
        touches = _touching(right, indptr, indices, side, stamp)
        sep, right = right[touches], right[~touches]
        hi = lo + part.size
        if sep.size:                          # else the halves were apart already
            order[hi - sep.size:hi] = sep
            nodes.append((hi - sep.size, hi, parent))
            parent = len(nodes) - 1
        stack.append((left, lo, parent))
        stack.append((right, lo + left.size, parent))
    tree = np.array(nodes, dtype=np.int64).reshape(-1, 3)
    by_hi = np.argsort(tree[:, 1], kind="stable")
    renumber = np.empty_like(by_hi)
    renumber[by_hi] = np.arange(by_hi.size)
    tree = tree[by_hi]
    tree[:, 2] = np.where(tree[:, 2] >= 0, renumber[np.maximum(tree[:, 2], 0)], -1)
    return order, tree


def _split(part, xy):
    """(left, right) halves of a part at the median of its longer extent, or None."""
    pts = xy[part]
    extent = pts.max(axis=0) - pts.min(axis=0)
    for axis in np.argsort(-extent):
        if extent[axis] <= 0.0:
            break
        c = pts[:, axis]
        m = np.partition(c, c.size // 2)[c.size // 2]
        below = c < m
        if not below.any():                  # ties at the low end: split above them
            below = c <= m
        if below.any() and not below.all():
            return part[below], part[~below]
    return None


def _touching(rows, indptr, indices, side, stamp):
    """Mask of ``rows`` with a neighbour stamped ``stamp`` in the pattern."""
    start, count = indptr[rows], indptr[rows + 1] - indptr[rows]
    owner = np.repeat(np.arange(rows.size), count)
    offset = np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)
    hit = side[indices[np.repeat(start, count) + offset]] == stamp
    return np.bincount(owner[hit], minlength=rows.size) > 0
