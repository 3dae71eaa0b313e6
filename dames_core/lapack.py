"""scipy's LAPACK routines (``scipy.linalg.lapack``'s f2py functions), without the
``scipy.linalg`` package.

``from .lapack import lapack`` then ``lapack.dgetrf(a)``: the very functions
``scipy.linalg.lapack.dgetrf`` is (scipy's extension module ``scipy/linalg/_flapack``),
so the same results to the bit.  Why not ``scipy.linalg``: importing it (like
``scipy.sparse``) runs scipy's array-API layer, which does ``from numpy import *`` and so
loads numpy.f2py, numpy.testing, numpy.ma and others: ~0.3 s of a new process's CPU, a
third of a small model's whole run (docs/performance.md, "First run").  The small-model
paths call only LAPACK (getrf/gecon/getrs, gesv, potrf/potrs, geqp3, trtrs); the
wrappers of ``scipy.linalg`` (lu_factor, qr, solve_triangular) cost more than these
small factorisations anyway.

The extension module is loaded under a private package name (``_dames_scipy_linalg``,
whose ``__init__`` is not run): it imports numpy only.  Where that layout is not found
(another scipy) or the load fails, ``scipy.linalg.lapack`` itself stands in.
"""
from __future__ import annotations

import importlib.machinery
import importlib.util
import sys
import types
from pathlib import Path

import numpy as np

_ALIAS = "_dames_scipy_linalg"


def _load():
    """scipy's ``linalg/_flapack`` extension under the private package, else
    ``scipy.linalg.lapack``."""
    top = importlib.util.find_spec("scipy")
    if top is not None and top.origin:
        folder = Path(top.origin).parent / "linalg"
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = folder / f"_flapack{suffix}"
            if not path.is_file():
                continue
            try:
                package = sys.modules.get(_ALIAS)
                if package is None:
                    package = types.ModuleType(_ALIAS)
                    package.__path__ = [str(folder)]
                    sys.modules[_ALIAS] = package
                spec = importlib.util.spec_from_file_location(f"{_ALIAS}._flapack", path)
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                sys.modules[spec.name] = module
                return module
            except Exception:     # another scipy's module: the package stands in
                break
    from scipy.linalg import lapack as module   # (the layout not found)
    return module


#: the LAPACK functions (``lapack.dgetrf`` and the like, as on ``scipy.linalg.lapack``)
lapack = _load()


def qr_r_pivoted(a):
    """(R, piv) of ``scipy.linalg.qr(a, mode="r", pivoting=True)`` for a real 2-D
    ``a`` with entries: dgeqp3 with its work size queried first, as scipy's ``qr``
    calls it (the same R and permutation)."""
    a = np.asarray_chkfinite(a, dtype=float)
    lwork = lapack.dgeqp3(a, lwork=-1)[-2][0].real.astype(np.int_)
    qr, jpvt, _, _, info = lapack.dgeqp3(a, lwork=lwork)
    if info < 0:
        raise ValueError(f"illegal value in {-info}th argument of internal geqp3")
    return np.triu(qr), jpvt - 1


def solve_upper(R, B):
    """X with R X = B, R upper triangular and nonsingular: ``scipy.linalg.
    solve_triangular(R, B)``'s dtrtrs call (a C-ordered R as the transposed lower system,
    as scipy passes it, for the same rounding)."""
    R, B = np.asarray_chkfinite(R, dtype=float), np.asarray_chkfinite(B, dtype=float)
    if R.flags.f_contiguous:
        x, info = lapack.dtrtrs(R, B, lower=0, trans=0)
    else:
        x, info = lapack.dtrtrs(R.T, B, lower=1, trans=1)
    if info > 0:
        raise np.linalg.LinAlgError(f"singular matrix: resolution failed at diagonal "
                                    f"{info - 1}")
    if info < 0:
        raise ValueError(f"illegal value in {-info}-th argument of internal trtrs")
    return x
