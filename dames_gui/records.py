"""The editor's view of the thesis's records: one table per record kind.

Each kind's columns are its record class's schema (``SCHEMA`` in
:mod:`dames_core.model`: the thesis's field names, a tooltip with the field's meaning
and unit, the value type); a kind knows how to read, write, create and find its rows
in a :class:`dames_core.model.Model`.  Pure Python: the Qt table model and the undo
commands both build on it, so the rules live in one place.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

from dames_core.model import (ESTIMATE, INT, INTS, REAL, RECORD_LISTS, Characteristic, Model,
                              Number, unit_text)

FLOAT = "float"   # a column's kind: INT (a count too), FLOAT or INTS


@dataclass(frozen=True)
class Column:
    name: str          # the thesis's field name
    kind: str          # INT, FLOAT or INTS (a signed list of element numbers)
    tip: str           # what the field means
    unit: str = ""     # a unit name of dames_core.model.UNITS, '' when dimensionless

    def tooltip(self, units: str = "SI") -> str:
        unit = unit_text(self.unit, units)
        return f"{self.name}: {self.tip}" + (f" [{unit}]" if unit else "")


def _column(number: Number) -> Column:
    """The column of a schema field."""
    kind = INTS if number.kind == INTS else FLOAT if number.kind == REAL else INT
    return Column(number.name, kind, number.meaning, number.unit or "")


@dataclass(frozen=True)
class RecordKind:
    key: str            # attribute of Model holding the rows ('char' is the single row)
    title: str          # page title
    problem_record: str  # Problem.record naming this kind
    fields: tuple       # the schema's Numbers, one a column
    factory: type | None  # record class; None for the plain float estimates

    @cached_property
    def columns(self) -> tuple:
        return tuple(map(_column, self.fields))

    @property
    def tab(self) -> str:
        """A short page label."""
        return {"char": "Characteristic", "primaries": "Primaries",
                "variable_masses": "Var. masses", "estimates": "Estimates"}.get(self.key,
                                                                                self.title)

    def attr(self, col: int) -> str:
        """The model attribute of a column (the tuple's, ``N``, for N1..N6)."""
        return self.fields[col].attr

    def column_index(self, name: str) -> int | None:
        """The column of a Problem's field: its thesis name, the attribute of a list, or
        a list's count (validation speaks of 'nle' for a loop's lpe)."""
        name = FIELD_ALIASES.get(name, name)
        for i, f in enumerate(self.fields):
            if f.name == name or (f.index is None and f.attr == name):
                return i
        return None


def _kind(key: str, title: str, cls) -> RecordKind:
    return RecordKind(key, title, cls.RECORD, cls.SCHEMA, cls)


_TITLES = {"elements": "Elements", "loops": "Loops", "joints": "Joints",
           "variable_masses": "Variable masses", "primaries": "Primary coordinates"}
KINDS = (
    _kind("char", "Characteristic data", Characteristic),
    *(_kind(key, _TITLES[key], cls) for key, (cls, _) in RECORD_LISTS.items()),
    RecordKind("estimates", "Initial estimates", "estimates", (ESTIMATE,), None),
)
KIND = {k.key: k for k in KINDS}
#: a list's count names the list itself (validation speaks of 'nle' for a loop's lpe)
FIELD_ALIASES = {f.count: f.name for k in KINDS for f in k.fields if f.count}
#: kinds whose problems are numbered by position (1..), not by a record number
NUMBERED_BY_POSITION = ("estimates", "variable_masses")
#: the characteristic field that counts the rows of a kind
COUNT_FIELD = {key: count for key, (_, count) in RECORD_LISTS.items()}


def rows(model: Model, kind: RecordKind) -> list:
    """The records of a kind (the characteristic data is a list of one)."""
    return [model.char] if kind.key == "char" else getattr(model, kind.key)


def get_value(model: Model, kind: RecordKind, row: int, col: int):
    rec = rows(model, kind)[row]
    if kind.factory is None:
        return rec
    value = kind.fields[col].get(rec)
    return list(value) if isinstance(value, list) else value


def set_value(model: Model, kind: RecordKind, row: int, col: int, value) -> None:
    if kind.factory is None:
        model.estimates[row] = value
        return
    kind.fields[col].set(rows(model, kind)[row], list(value) if isinstance(value, list)
                         else value)


def new_record(model: Model, kind: RecordKind):
    """A fresh record numbered one past the highest number in use."""
    if kind.factory is None:
        return 0.0
    existing = rows(model, kind)
    first = kind.attr(0)
    number = max((getattr(r, first) for r in existing), default=0) + 1
    return kind.factory(**{first: number})


def parse(column: Column, text: str):
    """Text typed in a cell -> a value; ValueError with a sentence when it is not one."""
    text = text.strip()
    if column.kind == INTS:
        parts = text.replace(",", " ").split()
        try:
            return [int(p) for p in parts]
        except ValueError:
            raise ValueError(f"{column.name} takes whole numbers separated by spaces, "
                             f"e.g. '1 2 -7'; not '{text}'") from None
    if column.kind == INT:
        try:
            return int(text)
        except ValueError:
            raise ValueError(f"{column.name} takes a whole number, not '{text}'") from None
    try:
        return float(text.replace("D", "e").replace("d", "e"))
    except ValueError:
        raise ValueError(f"{column.name} takes a number, not '{text}'") from None


def display(column: Column, value) -> str:
    if column.kind == INTS:
        return " ".join(str(v) for v in value)
    if column.kind == INT:
        return str(value)
    return f"{value:.10g}"


def cell_of_problem(model: Model, problem) -> tuple[RecordKind, int, int] | None:
    """(kind, row, column) a validation Problem is about, or None if it has no cell."""
    kind = next((k for k in KINDS if k.problem_record == problem.record), None)
    if kind is None:
        return None
    col = kind.column_index(problem.field) if problem.field else 0
    col = 0 if col is None else col
    if kind.key == "char":
        return kind, 0, col
    recs = rows(model, kind)
    if kind.key in NUMBERED_BY_POSITION:
        row = (problem.number or 1) - 1
        return (kind, row, col) if 0 <= row < len(recs) else None
    first = kind.attr(0)
    for i, rec in enumerate(recs):
        if problem.number is None or getattr(rec, first) == problem.number:
            return kind, i, col
    return None
