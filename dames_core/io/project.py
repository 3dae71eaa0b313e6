"""The native project file (``.dames``): human-readable JSON with named fields.

Layout (``format_version`` 1)::

    {"format_version": 1, "title": "...", "comments": "..." or ["line", ...],
     "characteristic": {"nel": 1, ... "npc": 1},
     "elements": [{"ne": 1, "cl": 1.0, ..., "N": [4, 5, 5, 1, 2, 3], ..., "ami": 1.0}],
     "loops": [{"ln": 1, "elements": [3, 4, 5, -7]}],
     "joints": [{"jn": 2, "xma": 1.0, "xmoi": 0.0, "path": [1]}],
     "variable_masses": [{"mnv": .., "im1": .., "im2": .., "den": ..}],
     "primaries": [{"k": 1, "ti": -1.4, "tiv": 0.0, "npf": 4, "elements": [1]}],
     "estimates": [3.5174, 2.6174],
     "code": {"uscons": [...lines...], "usload": "...", "drive": "..."},
     "settings": {"tolerance": 1e-10, ...},
     "mechanism": {...}}         (a model built from a mechanism description: its data,
                                  the source of truth; the records are derived from it)

Texts with several lines are written as lists of lines (readable, diffable);
either form is read.  Records must have every field; top-level sections and
settings that are missing take their defaults, but a missing ``settings.units`` is
inferred from gr as for a deck (:func:`dames_core.io.deck.infer_units`): the unit
system a project stores is the user's choice and wins.  Unknown keys, wrong types and a
newer ``format_version`` are errors naming the JSON path.  A record's keys are its
class's attributes (``ATTRIBUTES`` in :mod:`dames_core.model`), in order.
"""
from __future__ import annotations

import dataclasses
import json
import math
from collections import deque
from itertools import chain, repeat
from operator import attrgetter, itemgetter
from pathlib import Path

import numpy as np

from .. import collector
from ..errors import FileFormatError, ModelError, Problem
from ..model import (BOOL, INT, INTS, OBJECT, REAL, RECORD_LISTS, SECTION_NAMES, TEXT,
                     Characteristic, CodeSections, Model, Settings)
from .atomic import atomic_write_text
from .deck import apply_inferred_units

FORMAT_VERSION = 1


def _layout(cls) -> dict:
    """A record's layout: JSON key -> (kind, size); kind INT (a count too), REAL or INTS,
    size the length of a tuple attribute's list (Element.N: 6), else None."""
    return {a.attr: (INTS, len(a.parts)) if a.parts else
            (INTS if a.kind == INTS else REAL if a.kind == REAL else INT, None)
            for a in cls.ATTRIBUTES}


_CHAR = _layout(Characteristic)
#: top-level list sections: JSON key -> (record class, layout)
_LISTS = {key: (cls, _layout(cls)) for key, (cls, _) in RECORD_LISTS.items()}
_TOP = ("format_version", "title", "comments", "characteristic", *_LISTS, "estimates", "code",
        "settings", "mechanism")


# -- writing ----------------------------------------------------------------------------------

def model_to_dict(model: Model) -> dict:
    """The project's JSON object (plain Python values, in the documented key order)."""
    d = _document(model)
    for key in _LISTS:
        d[key] = d[key].records()
    return d


def _document(model: Model) -> dict:
    """:func:`model_to_dict` with each list section as its :class:`_Columns`."""
    d = {"format_version": FORMAT_VERSION, "title": model.title,
         "comments": _text_out(model.comments),
         "characteristic": {f: getattr(model.char, f) for f in _CHAR}}
    for key, (_, layout) in _LISTS.items():
        d[key] = _Columns(getattr(model, key), layout)
    d["estimates"] = [float(x) for x in model.estimates]
    d["code"] = {name: _text_out(model.code.get(name)) for name in SECTION_NAMES}
    d["settings"] = dataclasses.asdict(model.settings)
    if model.mechanism is not None:   # the source of truth; the records above are derived
        d["mechanism"] = model.mechanism.data
    return d


def format_project(model: Model) -> str:
    """JSON text with one record per line, so a project reads like a deck."""
    with collector.paused():   # (millions of objects, no cycles)
        return _formatted(_document(model))


def _formatted(d: dict) -> str:
    try:
        parts = []
        for key, value in d.items():
            if key in _LISTS:
                text = "[\n" + ",\n".join(value.lines()) + "\n  ]" if value.n else "[]"
            elif isinstance(value, dict) or (value and isinstance(value, list)
                                             and isinstance(value[0], str)):
                text = json.dumps(value, indent=2, allow_nan=False).replace("\n", "\n  ")
            else:
                text = json.dumps(value, allow_nan=False)
            parts.append(f"  {json.dumps(key)}: {text}")
    except ValueError:
        raise ModelError([Problem("model", None, None, "a number is NaN or infinite; a "
                                  "project file can hold finite numbers only")]) from None
    return "{\n" + ",\n".join(parts) + "\n}\n"


def write_project(model: Model, path) -> None:
    atomic_write_text(path, format_project(model))


class _Columns:
    """A list section's records as columns: per key of the layout, the JSON values of
    all the records (ints, floats, lists of ints), converted a column at a time (a
    10^5-freedom frame's 1.5 million values)."""

    def __init__(self, records: list, layout: dict):
        self.keys, self.n = tuple(layout), len(records)
        self.columns = [_column_out(kind, list(map(attrgetter(key), records)))
                        for key, (kind, _) in layout.items()]

    def records(self) -> list:
        """The records as JSON objects."""
        return [dict(zip(self.keys, row)) for row in zip(*self.columns)]

    def lines(self) -> list:
        """Each record's line, as ``"    " + json.dumps(record)`` writes it: a number's
        text is its repr (json's), a list of ints' its repr too.  ValueError for a
        number that is NaN or infinite (json.dumps's allow_nan=False)."""
        texts = []
        for column in self.columns:
            if column and type(column[0]) is float and \
                    not np.isfinite(np.array(column, np.float64)).all():
                raise ValueError("a number is NaN or infinite")
            texts.append(list(map(repr, column)))
        template = "    {" + ", ".join(f"{json.dumps(k)}: %s" for k in self.keys) + "}"
        return list(map(template.__mod__, zip(*texts)))


def _column_out(kind, values: list) -> list:
    """A field's values of all the records as the project writes them: ints (INT), floats
    (REAL), lists of ints (INTS: a list or a tuple attribute)."""
    if kind == REAL:
        return list(map(float, values))
    if kind == INT:
        return values if set(map(type, values)) <= {int} else list(map(int, values))
    if set(map(type, chain.from_iterable(values))) <= {int}:
        return list(map(list, values))
    return [[int(x) for x in v] for v in values]


def _text_out(text: str):
    return text.split("\n") if "\n" in text else text


# -- reading ----------------------------------------------------------------------------------

def read_project(path) -> Model:
    path = Path(path)
    data = path.read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        start = exc.start + (3 if data.startswith(b"\xef\xbb\xbf") else 0)
        line = data.count(b"\n", 0, start) + 1
        column = start - (data.rfind(b"\n", 0, start) + 1) + 1
        raise FileFormatError(f"the file is not UTF-8 text ({exc.reason} at byte {start})",
                              path=str(path), line=line, column=column) from None
    model = parse_project(text, path=str(path))
    model.source = str(path)
    return model


def parse_project(text: str, path: str | None = None) -> Model:
    with collector.paused():   # (millions of objects, no cycles)
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FileFormatError(f"not valid JSON: {exc.msg}", path=path, line=exc.lineno,
                                  column=exc.colno) from None
        return _Reader(path).model(data)


class _Reader:
    """Checks the JSON object field by field; errors name the JSON path."""

    def __init__(self, path):
        self.path = path

    def fail(self, where: str, message: str):
        return FileFormatError(message, path=self.path, record=where or "the top level")

    def model(self, data) -> Model:
        if not isinstance(data, dict):
            raise self.fail("", "expected a JSON object (is this a DAMES project?)")
        version = data.get("format_version")
        if version is None:
            raise self.fail("format_version", "missing (is this a DAMES project?)")
        if not isinstance(version, int) or isinstance(version, bool) or version < 1:
            raise self.fail("format_version", f"expected a positive integer, got {_show(version)}")
        if version > FORMAT_VERSION:
            raise self.fail("format_version",
                            f"the project was written by a newer DAMES (format_version "
                            f"{version}); this version reads format_version {FORMAT_VERSION} "
                            f"and older")
        self.keys(data, "", _TOP, required=())
        m = Model()
        m.title = self.text(data.get("title", ""), "title")
        m.comments = self.text(data.get("comments", ""), "comments")
        if "characteristic" in data:
            m.char = Characteristic(**self.record(data["characteristic"], "characteristic", _CHAR))
        for key, (cls, layout) in _LISTS.items():
            items = self.array(data.get(key, []), key)
            records = _records_at_once(cls, layout, items)
            if records is None:   # the reference reading, record by record: names the error
                records = [self.build(cls, self.record(r, f"{key}[{i}]", layout))
                           for i, r in enumerate(items)]
            setattr(m, key, records)
        est = self.array(data.get("estimates", []), "estimates")
        m.estimates = _column(REAL, None, est)
        if m.estimates is None:
            m.estimates = [self.value(x, f"estimates[{i}]", (REAL, None))
                           for i, x in enumerate(est)]
        code = data.get("code", {})
        self.keys(code, "code", SECTION_NAMES, required=())
        m.code = CodeSections(**{k: self.text(v, f"code.{k}") for k, v in code.items()})
        m.settings = self.settings(data.get("settings", {}))
        if "units" not in data.get("settings", {}):   # a stored unit system wins
            apply_inferred_units(m)
        if "mechanism" in data:    # the description wins: the records are built from it
            from ..mechanism import model_of
            built = model_of(data["mechanism"], path=self.path)
            built.settings = m.settings
            if "units" not in data.get("settings", {}):
                built.settings.units = built.mechanism.data.get("units", "SI")
            return built
        return m

    def keys(self, obj, where: str, known, required):
        if not isinstance(obj, dict):
            raise self.fail(where, f"expected an object, got {_show(obj)}")
        unknown = [k for k in obj if k not in known]
        if unknown:
            raise self.fail(f"{where}.{unknown[0]}" if where else unknown[0],
                            f"unknown key (known here: {', '.join(known)})")
        missing = [k for k in required if k not in obj]
        if missing:
            raise self.fail(where, f"missing field(s) {', '.join(missing)}")

    def record(self, obj, where: str, layout: dict) -> dict:
        self.keys(obj, where, layout, required=layout)
        return {k: self.value(obj[k], f"{where}.{k}", kind) for k, kind in layout.items()}

    @staticmethod
    def build(cls, values: dict):
        for a in cls.ATTRIBUTES:
            if a.parts:
                values[a.attr] = tuple(values[a.attr])
        return cls(**values)

    def array(self, obj, where: str) -> list:
        if not isinstance(obj, list):
            raise self.fail(where, f"expected a list, got {_show(obj)}")
        return obj

    def value(self, v, where: str, layout: tuple):
        """``v`` as the ``layout``'s (kind, size) says."""
        kind, size = layout
        if kind == INTS:
            if not isinstance(v, list) or (size is not None and len(v) != size) or \
                    not all(_integral(x) for x in v):
                want = f"{size} integers" if size is not None else "a list of integers"
                raise self.fail(where, f"expected {want}, got {_show(v)}")
            return [int(x) for x in v]
        if kind == INT:
            if not _integral(v):
                raise self.fail(where, f"expected an integer, got {_show(v)}")
            return int(v)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v):
            raise self.fail(where, f"expected a finite number, got {_show(v)}")
        return float(v)

    def text(self, v, where: str) -> str:
        if isinstance(v, str):
            return v
        if isinstance(v, list) and all(isinstance(s, str) for s in v):
            return "\n".join(v)
        raise self.fail(where, f"expected a text or a list of lines, got {_show(v)}")

    def settings(self, obj) -> Settings:
        kinds = {a.attr: a.kind for a in Settings.ATTRIBUTES}
        self.keys(obj, "settings", list(kinds), required=())
        out = {}
        for k, v in obj.items():
            kind = kinds[k]
            ok = (isinstance(v, bool) if kind == BOOL else
                  _integral(v) if kind == INT else
                  isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
                  if kind == REAL else isinstance(v, _KIND_TYPES[kind]))
            if not ok:
                raise self.fail(f"settings.{k}", f"expected {_KIND_NAMES[kind]}, got {_show(v)}")
            out[k] = int(v) if kind == INT else float(v) if kind == REAL else v
        return Settings(**out)


_KIND_NAMES = {BOOL: "true or false", INT: "an integer", REAL: "a finite number",
               TEXT: "a text", OBJECT: "an object"}
_KIND_TYPES = {TEXT: str, OBJECT: dict}


def _integral(v) -> bool:
    return (isinstance(v, (int, float)) and not isinstance(v, bool) and _finite(v)
            and float(v).is_integer())


def _finite(v) -> bool:
    """A number (int or float) a float holds, finite (an integer of 400 digits is not)."""
    try:
        return math.isfinite(v)
    except OverflowError:
        return False


# -- the record lists at once ------------------------------------------------------------------
# A list section is read a field of all its records at a time (a 10^5-freedom frame's
# project holds 1.5 million values; docs/performance.md, "Opening large models"), as the
# deck reader does.  These read only what the writer writes (each record an object with
# its keys in order, integers as JSON integers): anything else, good or bad, is left to the
# record-by-record reading (_Reader.record), the reference, which reads the same records
# to the same values and names the first error.  The JSON types: int, float, bool, str,
# list, dict, None (bool is not an int here: type() is exact).

def _records_at_once(cls, layout: dict, items: list):
    """The records of ``cls`` of a list section's ``items``, or None where the columns do
    not read them all (the reference reading then does).

    Each record's JSON object, its keys the class's attributes in order, becomes the
    record's attribute dict (the parsed JSON is the reader's own, and a record's fields
    are data only, as :func:`dames_core.assembly.snapshot` copies them), a field
    converted where the reference reading converts it (an integer of a real field to a
    float, a tuple attribute's list to a tuple)."""
    if not items:
        return []
    keys = tuple(layout)
    if set(map(type, items)) != {dict} or set(map(tuple, items)) != {keys}:
        return None
    converted = []
    for key, (kind, size) in layout.items():
        values = list(map(itemgetter(key), items))
        column = _column(kind, size, values)
        if column is None:
            return None
        if column is not values:
            converted.append((key, column))
    for key, column in converted:
        deque(map(dict.__setitem__, items, repeat(key), column), 0)
    records = list(map(object.__new__, repeat(cls, len(items))))
    deque(map(setattr, records, repeat("__dict__"), items), 0)
    return records


def _column(kind, size, values: list):
    """A field's ``values`` of all the records as the reference reading gives them (floats,
    ints, tuples of ``size`` ints, lists of ints: ``values`` itself when they are so
    already), or None if one is not plainly good."""
    types = set(map(type, values))
    if kind == REAL:
        if not types <= {int, float}:
            return None
        try:
            out = values if types <= {float} else list(map(float, values))
        except OverflowError:       # (an integer too large for a float)
            return None
        return out if np.isfinite(np.array(out, np.float64)).all() else None
    if kind == INT:
        return values if types <= {int} and _float_sized(values) else None
    if not types <= {list} or (size is not None and set(map(len, values)) != {size}):
        return None
    entries = list(chain.from_iterable(values))
    if not set(map(type, entries)) <= {int} or not _float_sized(entries):
        return None
    return list(map(tuple, values)) if size is not None else values


def _float_sized(ints: list) -> bool:
    """Whether a float holds every one of these integers (:func:`_integral` refuses one
    of 400 digits)."""
    try:
        if ints:
            float(max(ints)), float(min(ints))
    except OverflowError:
        return False
    return True


def _show(v) -> str:
    s = json.dumps(v)
    return s if len(s) <= 40 else s[:37] + "..."
