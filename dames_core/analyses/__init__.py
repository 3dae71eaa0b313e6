"""The analyses.  Each module has ``solve(assembly, options) -> generator``.

The generator yields :class:`dames_core.results.Progress` objects as it goes and
returns its :class:`~dames_core.results.Results` (``StopIteration.value``).  On a
failure it raises :class:`~dames_core.errors.AnalysisFailure` with the partial
results attached.  ``dames_core.api.run`` drives it; so can a Qt worker.
"""
from __future__ import annotations

from ..errors import NotImplementedAnalysis
from . import equilibrium, forward, inverse, kinematic, static

#: model.kind -> the analysis's solve(assembly, options)
SOLVERS = {
    "kinematic": kinematic.solve,
    "inverse": inverse.solve,
    "static": static.solve,
    "forward": forward.solve,
    "equilibrium": equilibrium.solve,
}


def solver_for(kind: str):
    """The ``solve`` function of an analysis kind, or NotImplementedAnalysis for an unknown kind."""
    solve = SOLVERS.get(kind)
    if solve is None:
        raise NotImplementedAnalysis(f"there is no analysis of kind '{kind}'")
    return solve
