"""What an analysis returns: numpy arrays, one row per output step.

Shapes (n output steps, M coordinates, nj joints, Np active freedoms, nel elements):

* ``t`` (n,): the time, or the iteration number for kd = 3
* ``q``, ``qd``, ``qdd`` (n, M): coordinates phi1..phiM and their derivatives
* ``joint_pos``, ``joint_vel``, ``joint_acc`` (n, nj, 2): x and y of every joint
* ``X`` (n, Np): elastic displacements of the active freedoms 1..Np
* ``element_loads`` (n, nel, 6): Pe of every element in N1..N6 order (0 for virtual)
* ``joint_deflection`` (n, nj, 2): the elastic translation of every joint in global x, y
  (NaN where the analysis has no structure); ``joint_names``, ``coordinate_names``
* ``extras``: what the analysis adds, each a numpy array with its first axis n
  (e.g. ``reactions``, ``driving_loads``, ``energy``, ``residual``), with
  ``extra_labels[name]`` naming the columns.

Missing quantities (velocities in kd = 3, X in kd = 0) are arrays of NaN of the
right shape, so every consumer can rely on the shapes.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: the per-step arrays every Results has (first axis: the output steps)
ARRAYS = ("t", "q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc", "X", "element_loads")


def _rows(source, n, partial, message, copy=False, handover=False) -> "Results":
    """Results of the first n rows of a Results or a ResultsBuilder; ``handover``: the
    builder is done with and filled to the end, so its arrays are the Results' own (no
    views, no copies)."""
    if handover:
        arrays = [getattr(source, name) for name in ARRAYS]
        extras = source.extras
    elif copy:
        arrays = [getattr(source, name)[:n].copy() for name in ARRAYS]
        extras = {k: v[:n].copy() for k, v in source.extras.items()}
    else:
        arrays = [getattr(source, name)[:n] for name in ARRAYS]
        extras = {k: v[:n] for k, v in source.extras.items()}
    return Results(
        kind=source.kind, **dict(zip(ARRAYS, arrays)), extras=extras,
        extra_labels=dict(source.extra_labels), joint_numbers=list(source.joint_numbers),
        element_numbers=list(source.element_numbers), partial=partial, message=message,
        warnings=list(source.warnings), info=dict(source.info),
        joint_names=list(getattr(source, "joint_names", ())),
        coordinate_names=list(getattr(source, "coordinate_names", ())),
        joint_deflection=(None if getattr(source, "joint_deflection", None) is None
                          else source.joint_deflection[:n]))


def _nans(shape) -> np.ndarray:
    """An array of NaN (what a row not computed holds)."""
    a = np.empty(shape)
    a.fill(np.nan)
    return a


@dataclass
class Progress:
    """What an analysis reports as it goes (one per output step or iteration)."""

    step: int            # output steps done (or iteration number for kd = 3)
    total: int | None    # expected number of steps, None when unknown
    time: float | None   # the current time (None for kd = 3)
    note: str = ""       # what the user should know of the run as it goes (one sentence)


@dataclass
class Results:
    kind: str                      # 'kinematic', 'inverse', 'forward', 'static', 'equilibrium'
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_acc: np.ndarray
    X: np.ndarray
    element_loads: np.ndarray
    extras: dict = field(default_factory=dict)
    extra_labels: dict = field(default_factory=dict)
    joint_numbers: list = field(default_factory=list)    # jn of joint axis 1
    element_numbers: list = field(default_factory=list)  # ne of element axis 1
    partial: bool = False          # True when the run stopped early (failure, cancel)
    message: str = ""              # why it stopped early, or a summary
    warnings: list = field(default_factory=list)
    info: dict = field(default_factory=dict)  # scalars: converged, stable, eigenvalues...
    #: names of the joints of axis 1 (a mechanism file's point names; a deck's numbers)
    joint_names: list = field(default_factory=list)
    #: names of the coordinates ('crank.angle', 'C.travel'; a deck's 'phi1' ...)
    coordinate_names: list = field(default_factory=list)
    #: (n, nj, 2) the elastic translation of each joint in global x, y (NaN: no structure)
    joint_deflection: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.t.shape[0])

    @property
    def time_label(self) -> str:
        return "iteration" if self.kind == "equilibrium" else "t"

    def truncated(self, n: int, message: str = "") -> "Results":
        """The first ``n`` rows, marked partial (used when a run stops early)."""
        return _rows(self, n, True, message or self.message)


class ResultsBuilder:
    """Preallocates the arrays of a run and fills them row by row.

    Analyses call ``add(...)`` once per output step; ``build()`` returns the
    Results of the rows filled so far (partial when asked), so a failure or a
    cancel keeps everything computed up to that point.

    ``every = N`` decimates: only steps 0, N, 2N, ... are kept, plus the latest
    step offered (so the end state, or the last state before a failure, is never
    lost); memory is then about n / N rows.
    """

    def __init__(self, kind: str, n: int, M: int, nj: int, Np: int, nel: int,
                 joint_numbers=(), element_numbers=(), every: int = 1):
        self.kind = kind
        self.every = max(1, int(every))
        n = -(-n // self.every) + (self.every > 1)   # kept rows + the latest one's slot
        self.capacity = n
        self.count = 0          # rows kept
        self.offered = 0        # rows offered by add()
        self.pending = False    # slot ``count`` holds the latest, not (yet) kept, row
        self.t = _nans(n)
        self.q = _nans((n, M))
        self.qd = _nans((n, M))
        self.qdd = _nans((n, M))
        self.joint_pos = _nans((n, nj, 2))
        self.joint_vel = _nans((n, nj, 2))
        self.joint_acc = _nans((n, nj, 2))
        self.X = _nans((n, Np))
        self.element_loads = _nans((n, nel, 6))
        self.extras: dict = {}
        self.extra_labels: dict = {}
        self.joint_numbers = list(joint_numbers)
        self.element_numbers = list(element_numbers)
        self.warnings: list = []
        self.info: dict = {}

    def _grow(self):
        extra = max(16, self.capacity)
        for name in ARRAYS:
            a = getattr(self, name)
            pad = _nans((extra,) + a.shape[1:])
            setattr(self, name, np.concatenate([a, pad]))
        for k, a in self.extras.items():
            pad = _nans((extra,) + a.shape[1:])
            self.extras[k] = np.concatenate([a, pad])
        self.capacity += extra

    def add(self, t, q=None, qd=None, qdd=None, joint_pos=None, joint_vel=None,
            joint_acc=None, X=None, element_loads=None, **extras):
        if self.count >= self.capacity:
            self._grow()
        i = self.count
        if self.pending:   # the slot holds a skipped row: none of its values may stay
            for name in ARRAYS[1:]:
                getattr(self, name)[i] = np.nan
            for a in self.extras.values():
                a[i] = np.nan
        self.t[i] = t
        for a, val in ((self.q, q), (self.qd, qd), (self.qdd, qdd), (self.joint_pos, joint_pos),
                       (self.joint_vel, joint_vel), (self.joint_acc, joint_acc), (self.X, X),
                       (self.element_loads, element_loads)):
            if val is not None:
                a[i] = val
        for k, v in extras.items():
            a = self.extras.get(k)
            if a is None:   # the first row of an extra gives its shape
                v = np.asarray(v, dtype=float)
                a = self.extras[k] = _nans((self.capacity,) + v.shape)
            a[i] = v
        # a row between kept ones stays in the next free slot until the next row
        keep = self.offered % self.every == 0
        self.offered += 1
        self.pending = not keep
        self.count += keep

    def add_rows(self, t, **arrays):
        """``add`` for K rows at once (each array has K leading entries); the same rows
        as K calls of ``add``, in one copy per array when nothing is decimated."""
        K = len(t)
        if self.every > 1 or self.pending or self.extras or K == 0:
            for k in range(K):
                self.add(t[k], **{name: a[k] for name, a in arrays.items()})
            return
        while self.count + K > self.capacity:
            self._grow()
        i = self.count
        self.t[i:i + K] = t
        for name, a in arrays.items():
            getattr(self, name)[i:i + K] = a
        self.count += K
        self.offered += K

    def build(self, partial: bool = False, message: str = "", last: bool = False) -> Results:
        """The rows so far as Results.  ``last``: the builder is done with, so arrays
        it has filled to the end are handed over, not copied."""
        n = self.count + self.pending
        if last and n == self.capacity:
            return _rows(self, n, partial, message, handover=True)
        return _rows(self, n, partial, message, copy=True)
