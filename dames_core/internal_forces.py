"""Element internal forces from Pe (docs/theory.md, "Element internal forces from Pe";
thesis eq. 20-22): the one home of these formulas, for the results window's charts
(dames_gui/views/result_series), the tables and envelopes (dames_core.envelopes) and
anyone headless.

``Results.element_loads`` (n, nel, 6) holds Pe of every element, the loads acting on
the element at its freedoms N1..N6 in the end axes at gamma_i / gamma_t.  With
delta = alpha - gamma_t (alpha the element's orientation):

* the axial force N = P5 cos delta + P6 sin delta (tension positive), the terminal end
  force along e = (cos alpha, sin alpha);
* the shear V = -P5 sin delta + P6 cos delta, along n = e turned +90 deg
  (= -(Mi + Mt) / L);
* the end moments Mi = P1, Mt = P4; N1..N6 the raw loads.

Every function takes all output steps at once (first axis n, elements last).
"""
from __future__ import annotations

import numpy as np

#: the components one can ask for, in the order they are presented
COMPONENTS = ("axial", "shear", "Mi", "Mt", "N1", "N2", "N3", "N4", "N5", "N6")


def element_angles(geometry, q):
    """(alpha, gamma_i, gamma_t), each (n, nel): the element orientations and the end
    freedom-axis angles (radians) at every row of ``q`` (n, M), from a
    :class:`dames_core.geometry.Geometry` of the model (its K-state form: one
    operation over all rows)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    alpha = geometry.lengths_angles(q)[1]
    gamma_i, gamma_t = geometry.freedom_angles(q)
    shape = (q.shape[0], geometry.nel)
    return (np.broadcast_to(alpha, shape), np.broadcast_to(gamma_i, shape),
            np.broadcast_to(gamma_t, shape))


def internal_force(element_loads, component: str, alpha=None, gamma_t=None) -> np.ndarray:
    """(n, nel): one component (:data:`COMPONENTS`) of every element's internal load at
    every step; ``alpha`` and ``gamma_t`` (n, nel, from :func:`element_angles`) are
    needed for 'axial' and 'shear' only."""
    Pe = np.asarray(element_loads, dtype=float)
    if component in ("N1", "N2", "N3", "N4", "N5", "N6"):
        return Pe[:, :, int(component[1]) - 1]
    if component == "Mi":
        return Pe[:, :, 0]
    if component == "Mt":
        return Pe[:, :, 3]
    if component not in ("axial", "shear"):
        raise KeyError(f"unknown internal force component {component!r}: "
                       f"one of {', '.join(COMPONENTS)}")
    if alpha is None or gamma_t is None:
        raise ValueError(f"the {component} force needs the element angles alpha, gamma_t")
    axial, shear = end_forces(Pe, alpha, gamma_t)
    return axial if component == "axial" else shear


def end_forces(Pe, alpha, gamma_t):
    """(N, V): the normal force (tension positive) and the shear of elements with end
    loads ``Pe`` (..., 6) at orientation ``alpha`` and terminal axes ``gamma_t`` (...):
    the terminal end force f_t = P5 c(gamma_t) + P6 c(gamma_t + 90 deg) projected on
    e and on n."""
    Pe = np.asarray(Pe, float)
    rel = np.asarray(alpha, float) - np.asarray(gamma_t, float)
    c, s = np.cos(rel), np.sin(rel)
    fx, fy = Pe[..., 4], Pe[..., 5]
    return fx * c + fy * s, -fx * s + fy * c
