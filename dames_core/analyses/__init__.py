"""The analyses.  Each module has ``solve(model, options) -> generator``.

The generator yields :class:`dames_core.api.Progress` objects as it goes and
returns its :class:`~dames_core.results.Results` (``StopIteration.value``).  On a
failure it raises :class:`~dames_core.errors.AnalysisFailure` with the partial
results attached.  ``dames_core.api.run`` drives it; so can a Qt worker.
"""
from __future__ import annotations

import importlib
import sys

from ..errors import NotImplementedAnalysis

#: model.kind -> module holding ``solve``
MODULES = {
    "kinematic": "kinematic",
    "inverse": "inverse",
    "static": "static",
    "forward": "forward",
    "equilibrium": "equilibrium",
}


def solver_for(kind: str):
    """The ``solve`` function of an analysis kind, or NotImplementedAnalysis for an unknown kind."""
    name = MODULES.get(kind)
    if name is None:
        raise NotImplementedAnalysis(f"there is no analysis of kind '{kind}'")
    name = f"{__name__}.{name}"
    # an imported module from sys.modules: import_module's checks cost more (each run)
    module = sys.modules.get(name)
    return (module if module is not None else importlib.import_module(name)).solve
