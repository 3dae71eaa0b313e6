"""Machine-compiled (numba) kernels for the hottest loops, with the numpy path as fallback.

numba is imported only when a kernel is first asked for (``import dames_core`` and the
GUI's start stay light) and the compiled code is cached on disk, so the compile cost
(seconds) is paid once per installation, not per run.  Set the environment variable
``DAMES_JIT=0`` to run the numpy path everywhere (the tests compare the two).
"""
from __future__ import annotations

import functools
import os

_OFF = ("0", "no", "off", "false")
# os.environ.get of an unset variable raises and catches KeyError in Python code (~10 us
# of a short run, cold): its mapping is read directly where it has one
_DATA = getattr(os.environ, "_data", None)
_KEY = os.environ.encodekey("DAMES_JIT") if _DATA is not None else None
_numba = None   # True / False once numba's import was tried


def enabled() -> bool:
    """True when compiled kernels may be used (numba importable, not switched off)."""
    global _numba
    if _DATA is not None:
        raw = _DATA.get(_KEY)
        value = os.environ.decodevalue(raw) if raw is not None else "1"
    else:
        value = os.environ.get("DAMES_JIT", "1")
    if value.strip().lower() in _OFF:
        return False
    if _numba is None:
        try:
            import numba  # noqa: F401
            _numba = True
        except ImportError:
            _numba = False
    return _numba


@functools.cache
def tree_integrator():
    """:class:`~dames_core.compiled.tree_dop853.TreeIntegrator`, imported (numba) on
    first use and kept (an import statement costs ~10 us of a short run, cold)."""
    from .tree_dop853 import TreeIntegrator
    return TreeIntegrator
