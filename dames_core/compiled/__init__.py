"""Machine-compiled (numba) kernels for the hottest loops, with the numpy path as fallback.

numba is imported only when a kernel is first asked for (``import dames_core`` and the
GUI's start stay light) and the compiled code is cached on disk, so the compile cost
(seconds) is paid once per installation, not per run.  Set the environment variable
``DAMES_JIT=0`` to run the numpy path everywhere (the tests compare the two).
"""
from __future__ import annotations

import os


def enabled() -> bool:
    """True when compiled kernels may be used (numba importable, not switched off)."""
    if os.environ.get("DAMES_JIT", "1").strip().lower() in ("0", "no", "off", "false"):
        return False
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True
