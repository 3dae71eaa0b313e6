"""Results on disk: the thesis's FNAME.BK1..BK6 files, CSV tables and an NPZ archive.

The six BK files follow thesis section 4.3: 1-3 positions, velocities and
accelerations of the coordinates, 4 the joints' x and y (positions, then
velocities, then accelerations), 5 the elastic displacements X, 6 the element
loads Pe (a table per step for a static analysis).  For kd = 3 the time column
is the iteration number and only BK1 and BK4 (positions) are written, as in the
thesis.  Columns that hold only NaN (not computed) are left out of BK and CSV
files; the NPZ keeps every array as it is and reads back with :func:`read_npz`.
An extra has one name everywhere: ``Results.extras["driving_loads"]``, the NPZ array
``driving_loads``, the CSV file ``FNAME_driving_loads.csv``.  Every file is written
atomically.
"""
from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np

from ..errors import UsageError
from ..results import ARRAYS, Results
from .atomic import atomic_open

FORMATS = ("bk", "csv", "npz")
_META = ("kind", "partial", "message", "joint_numbers", "element_numbers", "extra_labels",
         "warnings", "info", "joint_names", "coordinate_names")
#: the quantities in BK order: (CSV name, BK number, what the file holds)
QUANTITIES = (("positions", 1, "positions of the coordinates"),
              ("velocities", 2, "velocities of the coordinates"),
              ("accelerations", 3, "accelerations of the coordinates"),
              ("joints", 4, "x and y of the joints: positions, then velocities, "
                          "then accelerations"),
              ("displacements", 5, "elastic displacements X of the active freedoms"),
              ("element_loads", 6, "element loads Pe (N1..N6 order) of the elastic elements"))


def write_results(results: Results, out_dir, fname: str, formats=FORMATS, model=None) -> list:
    """Write ``results`` in the chosen formats into ``out_dir``; the paths written.

    ``model`` (optional) tells the virtual elements, which BK6 and the CSV leave out.
    """
    unknown = [f for f in formats if f not in FORMATS]
    if unknown:
        raise UsageError(f"unknown results format(s) {', '.join(unknown)} (known: "
                         f"{', '.join(FORMATS)})")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    texts = _Texts(results, model) if {"bk", "csv"} & set(formats) else None
    if "bk" in formats:
        paths += _write_bk(texts, out, fname)
    if "csv" in formats:
        paths += _write_csv(texts, out, fname)
    if "npz" in formats:
        paths.append(write_npz(results, out / f"{fname}.npz"))
    return paths


def tables(results: Results, model=None) -> dict:
    """quantity name -> (column labels, (n, k) array), time column first, NaN columns dropped.

    The one home of the column layout, shared by the BK and CSV writers.
    """
    r = results
    n = r.n
    elements = _numbers(r.element_numbers, r.element_loads.shape[1])
    joints = _names(r)
    q_labels = (list(r.coordinate_names) if len(r.coordinate_names) == r.q.shape[1] else
                [f"phi{k}" for k in range(1, r.q.shape[1] + 1)])
    out = {
        "positions": (q_labels, r.q),
        "velocities": (q_labels, r.qd),
        "accelerations": (q_labels, r.qdd),
        "joints": ([f"{p}{a}_{j}" for p in ("", "v", "a") for j in joints for a in "xy"],
                   np.concatenate([a.reshape(n, -1) for a in (r.joint_pos, r.joint_vel,
                                                                r.joint_acc)], axis=1)),
        "displacements": ([f"X{i}" for i in r.extra_labels.get("X", range(1, r.X.shape[1] + 1))],
                          r.X),
    }
    keep = _elastic(elements, model)
    loads = r.element_loads[:, keep, :]
    out["element_loads"] = ([f"P{i}_e{e}" for e, k in zip(elements, keep) if k
                             for i in range(1, 7)], loads.reshape(n, -1))
    if r.kind == "equilibrium":
        # thesis 4.3: for kd = 3 only the coordinates and the joint positions are saved
        labels, data = out["joints"]
        nj2 = 2 * len(joints)
        out = {"positions": out["positions"], "joints": (labels[:nj2], data[:, :nj2])}
    for name, arr in r.extras.items():
        arr = np.asarray(arr, dtype=float).reshape(n, -1)
        labels = list(r.extra_labels.get(name, []))
        if len(labels) != arr.shape[1]:
            labels = [name] if arr.shape[1] == 1 else [f"{name}{i}" for i in
                                                      range(1, arr.shape[1] + 1)]
        out.setdefault(name, (labels, arr))
    time = r.time_label
    result = {}
    for name, (labels, data) in out.items():
        data = np.asarray(data, dtype=float).reshape(n, -1)
        cols = np.flatnonzero(~np.all(np.isnan(data), axis=0))
        if cols.size:
            kept = labels if cols.size == len(labels) else [labels[i] for i in cols.tolist()]
            result[name] = ([time] + list(kept), np.column_stack([r.t, data[:, cols]]))
    return result


def write_bk(results: Results, out_dir, fname: str, model=None) -> list:
    """FNAME.BK1..BK6 as in thesis 4.3 (only the files that have data)."""
    return _write_bk(_Texts(results, model), out_dir, fname)


class _Texts:
    """The tables of :func:`tables` and their numbers' texts, each table's formatted once
    for both the BK and the CSV files (the CSV writer, last, lets them go)."""

    def __init__(self, results: Results, model=None):
        self.results, self.tables, self._cells = results, tables(results, model), {}

    def cells(self, name: str, keep: bool = True) -> list:
        """Each row of table ``name`` as texts: repr of every number (exact), the
        iteration numbers of kd = 3 as integers."""
        cells = self._cells.pop(name, None)
        if cells is None:
            count = self.results.time_label == "iteration"
            cells = [[str(int(row[0])) if count and float(row[0]).is_integer()
                      else repr(row[0]), *map(repr, row[1:])]
                     for row in self.tables[name][1].tolist()]
        if keep:
            self._cells[name] = cells
        return cells


def _write_bk(texts: _Texts, out_dir, fname: str) -> list:
    results, tabs, paths = texts.results, texts.tables, []
    for name, number, what in QUANTITIES:
        if name not in tabs:
            continue
        path = Path(out_dir) / f"{fname}.BK{number}"
        labels, data = tabs[name]
        lines = [f"; {line}" for line in _partial_note(results)]
        lines.append(f"; DAMES {results.kind} analysis, file {number}: {what}")
        if number == 6 and results.kind == "static":
            lines += _static_table(labels, data, texts.cells(name))
        else:
            lines.append("; " + " ".join(labels))
            lines += map(" ".join, texts.cells(name))
        _write_lines(path, lines)
        paths.append(path)
    return paths


def _static_table(labels, data, cells) -> list:
    """Static analysis: one line per element (number and its six loads), a block per step."""
    elements = [lab.split("_e", 1)[1] for lab in labels[1::6]]
    lines = ["; element P1 P2 P3 P4 P5 P6"]
    for t, row in zip(data[:, 0].tolist(), cells):
        lines.append(f"; t = {float(t)!r}")
        lines += [" ".join([e, *row[1 + 6 * k: 7 + 6 * k]]) for k, e in enumerate(elements)]
    return lines


def write_csv(results: Results, out_dir, fname: str, model=None) -> list:
    """One CSV per quantity (and per extra): FNAME_<quantity>.csv with a header row."""
    return _write_csv(_Texts(results, model), out_dir, fname)


def _write_csv(texts: _Texts, out_dir, fname: str) -> list:
    results, paths = texts.results, []
    for name, (labels, _) in texts.tables.items():
        path = Path(out_dir) / f"{fname}_{name}.csv"
        lines = [f"# {line}" for line in _partial_note(results)]
        head = io.StringIO()   # (labels are names: the csv module quotes where it must)
        csv.writer(head, lineterminator="").writerow(labels)
        lines.append(head.getvalue())
        # the numbers' texts (repr, an integer) hold no comma, quote or line end: the csv
        # module would write them as they are
        lines += map(",".join, texts.cells(name, keep=False))
        _write_lines(path, lines)
        paths.append(path)
    return paths


def _write_lines(path: Path, lines: list) -> None:
    with atomic_open(path) as f:
        f.write("\n".join(lines))
        f.write("\n")


#: NPZ keys that are not extras: the Results' arrays and the metadata
_NPZ_RESERVED = frozenset(ARRAYS) | {"meta", "joint_deflection"}
#: the prefix older NPZ files put before an extra's name (``extra_driving_loads``)
_OLD_EXTRA_PREFIX = "extra_"


def write_npz(results: Results, path) -> Path:
    """Every array of the Results, each extra under its own name (``driving_loads``), and
    the metadata as JSON (its ``extras`` lists the extras' names)."""
    arrays = {name: np.asarray(getattr(results, name)) for name in ARRAYS}
    if results.joint_deflection is not None:
        arrays["joint_deflection"] = np.asarray(results.joint_deflection)
    clash = sorted(set(results.extras) & _NPZ_RESERVED)
    if clash:   # an analysis's bug, not the user's: extras must not shadow the arrays
        raise ValueError(f"extra(s) {', '.join(clash)} have the name of a Results array")
    arrays.update({k: np.asarray(v) for k, v in results.extras.items()})
    meta = {k: getattr(results, k) for k in _META}
    meta["extras"] = list(results.extras)
    arrays["meta"] = np.array(json.dumps(meta, default=_jsonable))
    path = Path(path)
    with atomic_open(path, "wb") as f:
        np.savez(f, **arrays)
    return path


def read_npz(path) -> Results:
    """A Results from :func:`write_npz`'s file, or from an older one whose extras are
    ``extra_<name>`` (read under their names: ``driving_loads``)."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        names = meta.pop("extras", None)
        if names is not None:
            extras = {k: z[k] for k in names}
        else:
            extras = {k[len(_OLD_EXTRA_PREFIX):]: z[k] for k in z.files
                      if k.startswith(_OLD_EXTRA_PREFIX)}
        joint_deflection = z["joint_deflection"] if "joint_deflection" in z.files else None
        return Results(**{k: z[k] for k in ARRAYS}, extras=extras,
                       joint_deflection=joint_deflection, **meta)


def _partial_note(results: Results) -> list:
    if not results.partial:
        return []
    return [f"PARTIAL results: {results.message or 'the run stopped early'}"]


def _names(r: Results) -> list:
    """The joints' names: the run's (a mechanism file's points), else 'j' and the number."""
    if len(r.joint_names) == r.joint_pos.shape[1]:
        return list(r.joint_names)
    return [f"j{j}" for j in _numbers(r.joint_numbers, r.joint_pos.shape[1])]


def _numbers(given, count: int) -> list:
    return list(given) if len(given) == count else list(range(1, count + 1))


def _elastic(elements: list, model) -> list:
    """Which elements get columns in BK6: all, unless the model says some are virtual."""
    if model is None:
        return [True] * len(elements)
    virtual = {e.ne for e in model.elements if e.is_virtual}
    return [e not in virtual for e in elements]


def _jsonable(o):
    """info may hold numpy scalars and arrays (eigenvalues...): store them as lists."""
    if isinstance(o, np.ndarray):
        return (o.tolist() if not np.iscomplexobj(o) else
                {"real": o.real.tolist(), "imag": o.imag.tolist()})
    if isinstance(o, np.generic):
        return _jsonable(o.item()) if isinstance(o.item(), complex) else o.item()
    if isinstance(o, complex):
        return [o.real, o.imag]
    return str(o)
