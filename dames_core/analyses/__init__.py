"""The analyses.  Each module has ``solve(assembly, options) -> generator``.

The generator yields :class:`dames_core.results.Progress` objects as it goes and
returns its :class:`~dames_core.results.Results` (``StopIteration.value``).  On a
failure it raises :class:`~dames_core.errors.AnalysisFailure` with the partial
results attached.  ``dames_core.api.run`` drives it; so can a Qt worker.
"""
from __future__ import annotations

import importlib

from ..errors import NotImplementedAnalysis


class _Solvers(dict):
    """model.kind -> the analysis's solve(assembly, options), its module imported when
    first asked: a run imports its own analysis only (a forward run never loads the
    equilibrium's scipy.linalg, a kinematic one never the integrators).  A value may
    be set to any solve function (the tests put their own)."""

    def __getitem__(self, kind):
        v = dict.__getitem__(self, kind)
        if isinstance(v, str):       # the module's name: imported now
            v = importlib.import_module(f"{__name__}.{v}").solve
            dict.__setitem__(self, kind, v)
        return v

    def get(self, kind, default=None):
        return self[kind] if kind in self else default

    def values(self):
        return [self[k] for k in self]

    def items(self):
        return [(k, self[k]) for k in self]


#: model.kind -> the analysis's solve(assembly, options)
SOLVERS = _Solvers(kinematic="kinematic", inverse="inverse", static="static",
                   forward="forward", equilibrium="equilibrium")


def solver_for(kind: str):
    """The ``solve`` function of an analysis kind, or NotImplementedAnalysis for an unknown kind."""
    solve = SOLVERS.get(kind)
    if solve is None:
        raise NotImplementedAnalysis(f"there is no analysis of kind '{kind}'")
    return solve
