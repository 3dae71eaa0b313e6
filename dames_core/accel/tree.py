"""The compiled tree integrator: when it applies, and building it.

It integrates the equations of motion of a model whose coordinates are all primary,
with constant masses and constant user loads (:meth:`EquationsOfMotion.free_accelerations
<dames_core.dynamics.EquationsOfMotion.free_accelerations>` under scipy's DOP853, the
reference), compiled together (:mod:`dames_core.accel.tree_dop853`, imported with
numba only when an integrator is built).
"""
from __future__ import annotations

import numpy as np


def applies(assembly, opts, eom) -> bool:
    """Whether the run of ``assembly`` with ``opts`` and its equations of motion ``eom``
    can take the compiled integrator: the reduced formulation, the adaptive integrator
    with DOP853 at finite tolerances (scipy's own checks report others), every
    coordinate primary with constant masses (``eom.free``), no constraint equations,
    and #usload / #drive whose parts of C are constant (``eom.fixed_user_parts``)."""
    if not (eom.free and opts.get("formulation", "reduced") == "reduced"
            and opts.get("integrator", "adaptive") == "adaptive"
            and opts.get("method", "DOP853") == "DOP853"):
        return False
    rtol, atol = float(opts.get("rtol", 1e-10)), float(opts.get("atol", 1e-10))
    if not (np.isfinite(rtol) and np.isfinite(atol) and rtol > 0 and atol >= 0):
        return False
    if assembly.geometry.nl or assembly.counts != (0, 0):
        return False
    return _fixed(assembly, eom) is not None


def _fixed(assembly, eom):
    """The constant usl and fpc parts of C, or None (run at the start, at rest)."""
    return eom.fixed_user_parts(0.0, np.array(assembly.model.initial_coordinates(), float))


def integrator(assembly, eom):
    """The :class:`~dames_core.accel.tree_dop853.TreeIntegrator` of ``eom`` (where
    :func:`applies`; numba is imported here)."""
    from .tree_dop853 import TreeIntegrator
    return TreeIntegrator(eom, _fixed(assembly, eom))
