"""What DAMES generates and keeps between runs, so that a new process need not make it
again: the on-disk cache (:mod:`~dames_core.compiled.cache`) and the derived
derivatives of a #uscons as Python code (:mod:`~dames_core.compiled.derivatives`,
made by sympy in :mod:`dames_core.lang.derive`, evaluated and cached without it).

Nothing here imports sympy, scipy or numba.
"""
