"""The editor's view of the thesis's records: one table per record kind.

Each kind lists its columns (the thesis's field names, a tooltip with the field's
meaning and unit, and the value type) and knows how to read, write, create and
find its rows in a :class:`dames_core.model.Model`.  Pure Python: the Qt table
model and the undo commands both build on it, so the rules live in one place.
"""
from __future__ import annotations

from dataclasses import dataclass

from dames_core.model import (Characteristic, Element, Joint, Loop, Model,
                              PrimaryCoordinate, VariableMass)

INT, FLOAT, INTS = "int", "float", "ints"

#: unit names per unit system (labels only: DAMES never converts values)
UNITS = {
    "SI": {"length": "m", "time": "s", "angle": "degrees", "coord": "rad or m",
           "mass": "kg", "inertia": "kg·m²", "accel": "m/s²", "modulus": "N/m²",
           "area": "m²", "moment": "m⁴", "density": "kg/m", "velocity": "rad/s or m/s"},
    "IPS": {"length": "in", "time": "s", "angle": "degrees", "coord": "rad or in",
            "mass": "lbf·s²/in", "inertia": "lbf·s²·in", "accel": "in/s²",
            "modulus": "psi", "area": "in²", "moment": "in⁴", "density": "lbf·s²/in²",
            "velocity": "rad/s or in/s"},
}


@dataclass(frozen=True)
class Column:
    name: str          # the thesis's field name
    kind: str          # INT, FLOAT or INTS (a signed list of element numbers)
    tip: str           # what the field means
    unit: str = ""     # key into UNITS, '' when dimensionless

    def tooltip(self, units: str = "SI") -> str:
        unit = UNITS.get(units, UNITS["SI"]).get(self.unit, "")
        return f"{self.name}: {self.tip}" + (f" [{unit}]" if unit else "")


def _c(name, kind, tip, unit=""):
    return Column(name, kind, tip, unit)


_SIGNED = "signed coordinate number of the varying part (0: none; -k: minus phi k)"

CHARACTERISTIC = (
    _c("nel", INT, "number of elements"),
    _c("nl", INT, "number of independent closed loops"),
    _c("nco", INT, "number of varying coordinates (M)"),
    _c("nj", INT, "number of joints"),
    _c("dt", FLOAT, "time increment", "time"),
    _c("tt", FLOAT, "total time of the analysis", "time"),
    _c("kd", INT, "analysis: 0 kinematic, 1 dynamic, 2 static, 3 static equilibrium"),
    _c("ntf", INT, "number of elastic freedoms (Np)"),
    _c("gr", FLOAT, "local acceleration of gravity (acts in -y)", "accel"),
    _c("el", FLOAT, "modulus of elasticity E", "modulus"),
    _c("nvm", INT, "number of variable masses"),
    _c("npc", INT, "number of primary coordinates"),
)

ELEMENT = (
    _c("ne", INT, "element number"),
    _c("cl", FLOAT, "constant component of length", "length"),
    _c("ivl", INT, "length: " + _SIGNED),
    _c("alc", FLOAT, "constant component of orientation", "angle"),
    _c("ialv", INT, "orientation: " + _SIGNED),
    _c("nii", INT, "number of the initial joint"),
    _c("nti", INT, "number of the terminal joint"),
    *(_c(f"N{i}", INT, f"global freedom number N{i} ("
         + ("rotation, x', y' at the initial end" if i <= 3 else
            "rotation, x', y' at the terminal end") + ")") for i in range(1, 7)),
    _c("gic", FLOAT, "constant orientation of the initial joint's freedom axes", "angle"),
    _c("igiv", INT, "initial freedom axes: " + _SIGNED),
    _c("gtc", FLOAT, "constant orientation of the terminal joint's freedom axes", "angle"),
    _c("igtv", INT, "terminal freedom axes: " + _SIGNED),
    _c("ar", FLOAT, "cross-section area (0 with ami = 0: a virtual element)", "area"),
    _c("ami", FLOAT, "cross-section area moment of inertia", "moment"),
)

LOOP = (
    _c("ln", INT, "loop number"),
    _c("lpe", INTS, "elements of the loop traced clockwise, e.g. '1 2 -7' "
                    "(negative: traced against the element's direction)"),
)

JOINT = (
    _c("jn", INT, "joint number"),
    _c("xma", FLOAT, "mass lumped at the joint", "mass"),
    _c("xmoi", FLOAT, "mass moment of inertia lumped at the joint", "inertia"),
    _c("mpe", INTS, "elements of the path from the origin to the joint, e.g. '1 2' "
                    "(negative: against the element's direction; empty: at the origin)"),
)

VARIABLE_MASS = (
    _c("mnv", INT, "joint at which the variable mass is lumped"),
    _c("im1", INT, "element on one side of the variable mass"),
    _c("im2", INT, "element on the other side of the variable mass"),
    _c("den", FLOAT, "linear density of the moving slider path", "density"),
)

PRIMARY = (
    _c("k", INT, "number of the primary coordinate"),
    _c("ti", FLOAT, "its initial position", "coord"),
    _c("tiv", FLOAT, "its initial velocity", "velocity"),
    _c("npf", INT, "global freedom of its driving force or torque"),
    _c("nedec", INTS, "elements joined at that freedom, e.g. '1 4'"),
)

ESTIMATE = (
    _c("phi", FLOAT, "initial estimate of an ordinary coordinate "
                     "(the coordinates not named by a primary record, in order)", "coord"),
)


#: a list's count names the list itself (validation speaks of 'nle' for a loop's lpe)
FIELD_ALIASES = {"nle": "lpe", "npe": "mpe", "nedc": "nedec"}
#: kinds whose problems are numbered by position (1..), not by a record number
NUMBERED_BY_POSITION = ("estimates", "variable_masses")


@dataclass(frozen=True)
class RecordKind:
    key: str            # attribute of Model holding the rows ('char' is the single row)
    title: str          # page title
    problem_record: str  # Problem.record naming this kind
    columns: tuple
    factory: type | None  # record class; None for the plain float estimates
    attrs: tuple = ()     # model attribute per column, when it differs from the name

    @property
    def tab(self) -> str:
        """A short page label."""
        return {"char": "Characteristic", "primaries": "Primaries",
                "variable_masses": "Var. masses", "estimates": "Estimates"}.get(self.key,
                                                                                self.title)

    def attr(self, col: int) -> str:
        return self.attrs[col] if self.attrs else self.columns[col].name

    def column_index(self, name: str) -> int | None:
        name = FIELD_ALIASES.get(name, name)
        for i, c in enumerate(self.columns):
            if c.name == name or (self.attrs and self.attrs[i] == name):
                return i
        return None


KINDS = (
    RecordKind("char", "Characteristic data", "characteristic", CHARACTERISTIC, Characteristic),
    RecordKind("elements", "Elements", "element", ELEMENT, Element),
    RecordKind("loops", "Loops", "loop", LOOP, Loop, ("ln", "elements")),
    RecordKind("joints", "Joints", "joint", JOINT, Joint, ("jn", "xma", "xmoi", "path")),
    RecordKind("variable_masses", "Variable masses", "variable mass", VARIABLE_MASS,
               VariableMass),
    RecordKind("primaries", "Primary coordinates", "primary", PRIMARY, PrimaryCoordinate,
               ("k", "ti", "tiv", "npf", "elements")),
    RecordKind("estimates", "Initial estimates", "estimates", ESTIMATE, None),
)
KIND = {k.key: k for k in KINDS}
#: the characteristic field that counts the rows of a kind
COUNT_FIELD = {"elements": "nel", "loops": "nl", "joints": "nj", "variable_masses": "nvm",
               "primaries": "npc"}


def rows(model: Model, kind: RecordKind) -> list:
    """The records of a kind (the characteristic data is a list of one)."""
    return [model.char] if kind.key == "char" else getattr(model, kind.key)


def get_value(model: Model, kind: RecordKind, row: int, col: int):
    rec = rows(model, kind)[row]
    if kind.factory is None:
        return rec
    name = kind.attr(col)
    if kind.key == "elements" and name.startswith("N") and name[1:].isdigit():
        return rec.N[int(name[1:]) - 1]
    value = getattr(rec, name)
    return list(value) if isinstance(value, list) else value


def set_value(model: Model, kind: RecordKind, row: int, col: int, value) -> None:
    if kind.factory is None:
        model.estimates[row] = value
        return
    rec = rows(model, kind)[row]
    name = kind.attr(col)
    if kind.key == "elements" and name.startswith("N") and name[1:].isdigit():
        N = list(rec.N)
        N[int(name[1:]) - 1] = value
        rec.N = tuple(N)
    else:
        setattr(rec, name, list(value) if isinstance(value, list) else value)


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
