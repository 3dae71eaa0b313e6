"""Where is the worst: per element the extremes of its end loads over a run, per joint
those of its deflection, and rankings of them (headless; numpy over all elements and
steps at once, no loop over either).

* :func:`extremes` - max and min of every column over the rows, and the row of each;
* :func:`element_envelope` - of every elastic element: the axial force N, the shear V
  and the end moments Mi, Mt (:mod:`dames_core.internal_forces`), and the largest
  magnitudes |N|, |V|, |M| (|M| = the larger of |Mi|, |Mt|);
* :func:`joint_envelope` - of every joint: the deflection's x, y and magnitude |u|;
* :func:`ranking` - the order of a column, largest first, NaN last.

The rows an envelope runs over are :func:`result_rows`: every output step of a run over
time; for an equilibrium search (kd = 3) only the last one, the equilibrium (the rows
before are iterations, not states of the structure).  A row index says when an extreme
occurs (``Results.t[row]``); -1 where a column holds no number at all.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .internal_forces import element_angles, internal_force

#: the element quantities of an envelope, in the order they are presented
ELEMENT_COMPONENTS = ("axial", "shear", "Mi", "Mt")


@dataclass
class Extremes:
    """Over the rows of a (rows, k) array: per column the max and min and their rows,
    and the largest magnitude max |v| and its row (NaN and row -1 where a column has
    no number)."""

    max: np.ndarray
    max_row: np.ndarray
    min: np.ndarray
    min_row: np.ndarray
    abs_max: np.ndarray
    abs_row: np.ndarray


def extremes(values) -> Extremes:
    """:class:`Extremes` of ``values`` (rows, k) over its rows (axis 0), NaN ignored;
    the first row of a tie."""
    v = np.asarray(values, dtype=float)
    if v.ndim == 1:
        v = v[:, None]
    if v.shape[0] == 0:
        empty = np.full(v.shape[1], np.nan)
        none = np.full(v.shape[1], -1)
        return Extremes(empty, none, empty.copy(), none.copy(), empty.copy(), none.copy())
    missing = np.isnan(v)
    some = ~missing.all(axis=0)
    cols = np.arange(v.shape[1])

    def pick(score):
        row = np.argmax(score, axis=0)
        value = np.where(some, v[row, cols], np.nan)
        return value, np.where(some, row, -1)

    mx, imx = pick(np.where(missing, -np.inf, v))
    mn, imn = pick(np.where(missing, -np.inf, -v))
    _, iab = pick(np.where(missing, -np.inf, np.abs(v)))
    ab = np.where(some, np.abs(v[np.maximum(iab, 0), cols]), np.nan)
    return Extremes(mx, imx, mn, imn, ab, iab)


def result_rows(results) -> np.ndarray:
    """The rows an envelope of ``results`` runs over (module docstring)."""
    if results.kind == "equilibrium" and results.n:
        return np.array([results.n - 1])
    return np.arange(results.n)


def row_times(results, rows) -> np.ndarray:
    """``Results.t`` at these rows; NaN at row -1."""
    rows = np.asarray(rows)
    t = np.asarray(results.t, dtype=float)
    if not t.size:
        return np.full(rows.shape, np.nan)
    return np.where(rows >= 0, t[np.clip(rows, 0, None)], np.nan)


@dataclass
class ElementEnvelope:
    """The envelope of the elastic elements (virtual ones carry no loads): ``index``
    into the model's elements (axis 1 of ``Results.element_loads``), their numbers
    ``ne``, per quantity of :data:`ELEMENT_COMPONENTS` its :class:`Extremes`, and
    ``moment``: the Extremes of max(|Mi|, |Mt|) per row (its ``abs_max`` is |M| max).
    Rows are rows of the Results."""

    index: np.ndarray
    ne: np.ndarray
    components: dict
    moment: Extremes

    def __len__(self):
        return len(self.index)


def element_envelope(results, geometry, rows=None) -> ElementEnvelope | None:
    """:class:`ElementEnvelope` of ``results`` over ``rows`` (default
    :func:`result_rows`); ``geometry`` a :class:`dames_core.geometry.Geometry` of the
    model (the element angles at every row).  None when the results hold no element
    loads (a kinematic analysis)."""
    Pe = np.asarray(results.element_loads, dtype=float)
    rows = result_rows(results) if rows is None else np.asarray(rows, dtype=int)
    if Pe.ndim != 3 or not Pe.shape[1] or not np.isfinite(Pe[rows]).any():
        return None
    elastic = np.flatnonzero(~np.asarray(geometry.virtual, dtype=bool))
    Pe = Pe[rows][:, elastic]
    alpha, _gi, gamma_t = element_angles(geometry, np.asarray(results.q)[rows])
    alpha, gamma_t = alpha[:, elastic], gamma_t[:, elastic]
    comps = {}
    for name in ELEMENT_COMPONENTS:
        ex = extremes(internal_force(Pe, name, alpha, gamma_t))
        comps[name] = _to_rows(ex, rows)
    both = np.fmax(np.abs(Pe[:, :, 0]), np.abs(Pe[:, :, 3]))
    numbers = np.asarray(results.element_numbers, dtype=int)
    if len(numbers) != len(geometry.virtual):
        numbers = np.asarray(geometry.element_numbers, dtype=int)
    return ElementEnvelope(elastic, numbers[elastic], comps, _to_rows(extremes(both), rows))


@dataclass
class JointEnvelope:
    """The envelope of the joints' elastic translations: ``x``, ``y`` and the magnitude
    ``u`` = |(x, y)|, each :class:`Extremes` per joint (axis 1 of
    ``Results.joint_deflection``); rows are rows of the Results."""

    x: Extremes
    y: Extremes
    u: Extremes

    def __len__(self):
        return len(self.u.max)


def joint_envelope(results, deflection=None, rows=None) -> JointEnvelope | None:
    """:class:`JointEnvelope` over ``rows`` (default :func:`result_rows`) of
    ``deflection`` (n, nj, 2; default ``Results.joint_deflection``); None when there is
    none (no structure)."""
    d = results.joint_deflection if deflection is None else deflection
    if d is None:
        return None
    d = np.asarray(d, dtype=float)
    rows = result_rows(results) if rows is None else np.asarray(rows, dtype=int)
    d = d[rows]
    if not np.isfinite(d).any():
        return None
    return JointEnvelope(_to_rows(extremes(d[:, :, 0]), rows),
                         _to_rows(extremes(d[:, :, 1]), rows),
                         _to_rows(extremes(np.hypot(d[:, :, 0], d[:, :, 1])), rows))


def _to_rows(ex: Extremes, rows) -> Extremes:
    """The Extremes with their row positions among ``rows`` made rows of the Results."""
    rows = np.asarray(rows)

    def back(i):
        return np.where(i >= 0, rows[np.clip(i, 0, None)], -1) if rows.size else i

    return Extremes(ex.max, back(ex.max_row), ex.min, back(ex.min_row), ex.abs_max,
                    back(ex.abs_row))


def ranking(values, descending: bool = True) -> np.ndarray:
    """Indices that order ``values`` (k,), largest first (smallest first when not
    ``descending``); NaN last either way; ties keep their order (a stable sort)."""
    v = np.asarray(values)
    if v.dtype.kind not in "fiub":       # text: alphabetical, by its rank
        v = np.unique(v, return_inverse=True)[1].reshape(-1)
    v = v.astype(float)
    nan = np.isnan(v)
    key = np.where(nan, 0.0, -v if descending else v)
    return np.lexsort((key, nan))          # the last key first: NaN after the numbers


def largest(values, k: int) -> np.ndarray:
    """Indices of the k largest of ``values`` (NaN never), largest first."""
    return ranking(values)[:max(0, min(int(k), int(np.isfinite(np.asarray(values,
                                                                           float)).sum())))]
