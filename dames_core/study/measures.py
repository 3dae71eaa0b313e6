"""A study's measures: one number per run, from the run's result series.

A measure is an expression of reductions of series (``max``, ``min``, ``mean``, ``rms``,
``absmax``, ``final``, ``range``) combined with ``+ - * /``, unary minus, parentheses and
numbers: ``max(y_P) - min(y_P)``, ``absmax(driver_1) / 2``.

A series is named as its column in DAMES's CSV files: the labels of
:func:`dames_core.io.results_files.tables` (the one naming of files, plots and studies;
docs/studies.md has the table).  A name is looked up in the tables in their file order
(positions first), so ``crank.angle`` is the position; ``velocities.crank.angle`` names
the column of another table.  A column whose label is no identifier (``R13 (rotation
at O)``) is written as a string: ``absmax("R13 (rotation at O)")``.

The text is parsed with Python's :mod:`ast` and only the nodes above are accepted;
nothing is ever evaluated as Python.
"""
from __future__ import annotations

import ast
import math
import operator

import numpy as np

from ..errors import UsageError

#: the reductions of a series, name -> function of a 1-d float array
REDUCTIONS = {
    "max": np.max,
    "min": np.min,
    "mean": np.mean,
    "rms": lambda a: np.sqrt(np.mean(np.square(a))),
    "absmax": lambda a: np.max(np.abs(a)),
    "final": lambda a: a[-1],
    "range": lambda a: np.max(a) - np.min(a),
}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv}


class MeasureError(UsageError):
    """A measure's text is wrong, or names a series the run does not have."""


class Measure:
    """A parsed measure: ``series`` the names it reads, ``value(lookup)`` its number."""

    def __init__(self, name: str, text: str):
        self.name, self.text = name, text
        if not isinstance(text, str) or not text.strip():
            raise MeasureError(f"measure {name}: expected an expression string, got "
                               f"{text!r}")
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise MeasureError(f"measure {name}: {text!r} is no expression "
                               f"({exc.msg} at column {exc.offset})") from None
        self.series: list[str] = []
        self._tree = self._checked(tree.body)

    def _fail(self, what: str):
        raise MeasureError(f"measure {self.name} = {self.text!r}: {what}; a measure combines "
                           f"{', '.join(REDUCTIONS)} of a series with + - * / and numbers")

    def _checked(self, node):
        """The tree as nested tuples of the accepted nodes (anything else an error)."""
        if isinstance(node, ast.Constant) and type(node.value) in (int, float):
            return ("num", float(node.value))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
            return ("neg" if sign < 0 else "pos", self._checked(node.operand))
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return ("bin", _BINARY[type(node.op)], self._checked(node.left),
                    self._checked(node.right))
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in REDUCTIONS:
                name = node.func.id if isinstance(node.func, ast.Name) else ast.unparse(
                    node.func)
                self._fail(f"unknown function '{name}'")
            if len(node.args) != 1 or node.keywords:
                self._fail(f"{node.func.id}() takes one series")
            series = _series_name(node.args[0])
            if series is None:
                self._fail(f"{node.func.id}() takes a series name, got "
                           f"'{ast.unparse(node.args[0])}'")
            self.series.append(series)
            return ("call", node.func.id, series)
        if isinstance(node, (ast.Name, ast.Attribute)):
            self._fail(f"the series '{_series_name(node) or ast.unparse(node)}' needs a "
                       f"reduction, e.g. max({_series_name(node) or ast.unparse(node)})")
        self._fail(f"'{ast.unparse(node)}' is not allowed")

    def value(self, lookup) -> float:
        """The measure's number; ``lookup(name)`` gives a series as a 1-d array."""
        def ev(t):
            kind = t[0]
            if kind == "num":
                return t[1]
            if kind == "neg":
                return -ev(t[1])
            if kind == "pos":
                return ev(t[1])
            if kind == "bin":
                a, b = ev(t[2]), ev(t[3])
                if t[1] is operator.truediv and b == 0:
                    return math.copysign(math.inf, a) if a != 0 else math.nan
                return t[1](a, b)
            try:
                series = np.asarray(lookup(t[2]), dtype=float)
            except MeasureError as exc:      # (the lookup's message: which measure asks)
                raise MeasureError(f"measure {self.name}: {exc}") from None
            if series.size == 0:
                raise MeasureError(f"measure {self.name}: the series '{t[2]}' is empty")
            return float(REDUCTIONS[t[1]](series))
        with np.errstate(all="ignore"):
            return float(ev(self._tree))


def _series_name(node) -> str | None:
    """A series named by an identifier, a dotted name (``crank.angle``) or a string."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        head = _series_name(node.value) if isinstance(node.value, (ast.Name, ast.Attribute)) \
            else None
        return None if head is None else f"{head}.{node.attr}"
    return None


class Series:
    """The series of one run by their CSV column names (``lookup(name)``), from
    :func:`dames_core.io.results_files.tables`: each table's columns, the time
    column excluded; the first table holding a name wins (file order), and
    ``TABLE.COLUMN`` names another table's column."""

    def __init__(self, results, model=None):
        from ..io.results_files import tables
        self.tables = tables(results, model)
        self.first = {}
        for table, (labels, _) in self.tables.items():
            for k, label in enumerate(labels[1:], 1):
                self.first.setdefault(label, (table, k))

    def names(self) -> list:
        """Every series name, in file order."""
        return list(self.first)

    def __call__(self, name: str) -> np.ndarray:
        where = self.first.get(name)
        if where is None:
            table, _, label = name.partition(".")
            labels = self.tables.get(table, ((),))[0]
            if label and label in labels[1:]:
                where = (table, labels.index(label))
        if where is None:
            import difflib
            near = difflib.get_close_matches(name, self.names(), n=3, cutoff=0.6)
            hint = f" (did you mean {', '.join(near)}?)" if near else ""
            raise MeasureError(f"the run has no series '{name}'{hint}; its series: "
                               f"{_listing(self.names())}")
        table, k = where
        return self.tables[table][1][:, k]


def _listing(names: list, limit: int = 40) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" ... ({len(names)} in all)" if len(names) > limit else "")


def parse_measures(table: dict) -> dict:
    """name -> Measure of a study's ``[measures]`` table."""
    return {name: Measure(name, text) for name, text in table.items()}
