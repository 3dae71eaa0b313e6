"""A study's model and its parameters: dotted paths into the model file's own keys.

Mechanism files (``*.toml``): the path walks the file's tables -- ``points.NAME.x|y``,
``links.NAME.FIELD`` (``links.NAME.com.x|y``), ``sliders.N.FIELD``, ``springs.N.FIELD``,
``drivers.N.FIELD``, ``loads.N.force.x|y``, ``gravity``, ``analysis.FIELD`` -- where N
counts an array of tables' entries from 1 and ``x|y`` picks a pair's number.  A key the
file leaves out but the mechanism description knows (``links.crank.mass`` of a massless
crank) may be varied: the description's reader decides (one home of the known keys).

Projects (``.dames``) and decks (``.dat``): ``characteristic.FIELD``, ``elements.N.FIELD``,
``loops.N.FIELD``, ``joints.N.FIELD``, ``variable_masses.N.FIELD``, ``primaries.N.FIELD``
(N the record's place in its list, from 1: a deck's record number), ``estimates.N``,
``settings.FIELD``; FIELD a record's numeric attribute (:mod:`dames_core.model`).

A path that names nothing is a :class:`ParameterError` naming the path and what exists
there.  A :class:`ModelSource` carries the model as content (bytes and a hash), so a
study's model travels to the workers as content, never as a path.
"""
from __future__ import annotations

import copy
import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import UsageError

_PAIR = {"x": 0, "y": 1}
_RECORD_LISTS = ("elements", "loops", "joints", "variable_masses", "primaries")


class ParameterError(UsageError):
    """A parameter path names nothing varied-able in the model."""


@dataclass(frozen=True)
class ModelSource:
    """A model file as content: ``name`` (the file's name, for its format and messages),
    ``content`` (its bytes) and ``sha256`` (its hash: the workers' cache key and what a
    resume compares)."""

    name: str
    content: bytes

    @classmethod
    def from_path(cls, path) -> "ModelSource":
        path = Path(path)
        return cls(path.name, path.read_bytes())

    @property
    def sha256(self) -> str:
        return hashlib.sha256(self.content).hexdigest()

    @property
    def kind(self) -> str:
        from ..io import model_format
        return model_format(self.name)

    def base(self):
        """The plain data of a mechanism file (a dict), else the Model read."""
        from ..io.deck import parse_deck
        from ..io.project import parse_project
        from ..mechanism import parse_toml
        text = _text(self.content, self.name)
        if self.kind == "mechanism":
            return parse_toml(text, self.name)[0]
        return (parse_deck if self.kind == "deck" else parse_project)(text, self.name)

    def model(self, base, parameters, values):
        """The Model of one variant: ``base`` (from :meth:`base`) with each parameter set
        to its value (``base`` is not changed)."""
        if self.kind == "mechanism":
            from ..mechanism import model_of
            model = model_of(self.data(base, parameters, values), None, self.name)
        else:
            from ..assembly import snapshot
            model = snapshot(base)
            for p, v in zip(parameters, values):
                p.set_model(model, v)
        model.source = self.name
        return model

    def data(self, base, parameters, values) -> dict:
        """A mechanism file's plain data of one variant: ``base`` (from :meth:`base`,
        not changed) with each parameter set to its value."""
        data = copy.deepcopy(base)
        for p, v in zip(parameters, values):
            p.set_data(data, v)
        return data

    def model_to_save(self, base, parameters, values):
        """:meth:`model` for a file: a project's records varied while a mechanism
        description built them are detached from it (a project read back builds its
        records from the description, which would undo the values)."""
        model = self.model(base, parameters, values)
        if self.kind != "mechanism" and parameters and model.mechanism is not None:
            model.mechanism = None
        return model


def _text(content: bytes, name: str) -> str:
    try:
        return content.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        from ..errors import FileFormatError
        raise FileFormatError(f"the file is not UTF-8 text ({exc.reason} at byte "
                              f"{exc.start})", path=name) from None


@dataclass(frozen=True)
class Parameter:
    """A resolved path: ``steps`` the keys, list indices (0-based) and pair indices
    that reach the number from the file's top (a mechanism file), or (section, index
    or None, attribute) (a project or a deck)."""

    path: str
    steps: tuple

    def set_data(self, data: dict, value: float) -> None:
        obj = data
        for s in self.steps[:-1]:
            obj = obj[s]
        obj[self.steps[-1]] = float(value)

    def set_model(self, model, value: float) -> None:
        section, index, attr = self.steps
        if section == "estimates":
            model.estimates[index] = float(value)
            return
        rec = {"characteristic": model.char, "settings": model.settings}.get(section)
        if rec is None:
            rec = getattr(model, section)[index]
        old = getattr(rec, attr)
        setattr(rec, attr, int(value) if isinstance(old, int) and float(value).is_integer()
                else float(value))


def resolve(source: ModelSource, base, path: str, trial: float | None = None) -> Parameter:
    """The Parameter of ``path`` in the model ``base`` (:meth:`ModelSource.base`);
    ``trial``: a value to try a key the file leaves out with (the study's first)."""
    if not isinstance(path, str) or not path:
        raise ParameterError(f"a parameter is a dotted path, got {path!r}")
    if source.kind == "mechanism":
        return _resolve_data(base, path, trial, source.name)
    return _resolve_model(base, path)


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _resolve_data(data: dict, path: str, trial, name: str) -> Parameter:
    tokens = path.split(".")
    obj, steps = data, []
    for i, tok in enumerate(tokens):
        here = ".".join(tokens[:i]) or "the file's top level"
        if isinstance(obj, dict):
            if tok in obj:
                steps.append(tok)
                obj = obj[tok]
                continue
            if i == len(tokens) - 1:        # a key the file leaves out: may the file give it?
                _try_absent(data, steps + [tok], path, trial, name, obj)
                return Parameter(path, tuple(steps + [tok]))
            raise ParameterError(f"parameter {path}: {here} has no '{tok}'; there: "
                                 f"{_keys(obj)}")
        if isinstance(obj, list):
            if len(obj) == 2 and all(_is_number(v) for v in obj):
                if tok not in _PAIR:
                    raise ParameterError(f"parameter {path}: {here} is a pair [x, y]: "
                                         f"name .x or .y, not '{tok}'")
                steps.append(_PAIR[tok])
                obj = obj[_PAIR[tok]]
                continue
            n = len(obj)
            if not tok.isdigit() or not 1 <= int(tok) <= n:
                raise ParameterError(f"parameter {path}: {here} has entries 1..{n} (counted "
                                     f"from 1), not '{tok}'" if n else
                                     f"parameter {path}: {here} is empty")
            steps.append(int(tok) - 1)
            obj = obj[int(tok) - 1]
            continue
        raise ParameterError(f"parameter {path}: {here} is the value {obj!r}; it has no "
                             f"'{tok}'")
    _check_leaf(obj, path)
    return Parameter(path, tuple(steps))


def _check_leaf(obj, path: str) -> None:
    if _is_number(obj):
        return
    if isinstance(obj, list) and len(obj) == 2:
        raise ParameterError(f"parameter {path} is a pair [x, y]: vary {path}.x or {path}.y")
    if isinstance(obj, dict):
        raise ParameterError(f"parameter {path} is a table; vary one of its keys: "
                             f"{_keys(obj)}")
    if isinstance(obj, list):
        raise ParameterError(f"parameter {path} is a list of {len(obj)} entries; name one "
                             f"by its number, counted from 1")
    raise ParameterError(f"parameter {path} is {obj!r}, not a number (a study varies "
                         f"numbers; an expression stays as the file gives it)")


def _try_absent(data, steps, path, trial, name, where) -> None:
    """A key the file leaves out: the mechanism description's reader says whether it
    knows it (its "unknown key ... known: ..." message is the error)."""
    from ..mechanism import read_description
    from ..mechanism.description import MechanismFileError
    trial_data = copy.deepcopy(data)
    obj = trial_data
    for s in steps[:-1]:
        obj = obj[s]
    obj[steps[-1]] = float(1.0 if trial is None else trial)
    try:
        read_description(trial_data, None, name)
    except MechanismFileError as exc:
        for p in exc.problems:
            if p.message.startswith(f"unknown key '{steps[-1]}'"):
                raise ParameterError(f"parameter {path}: {p.message}; the file gives: "
                                     f"{_keys(where)}") from None


def _keys(obj) -> str:
    return ", ".join(str(k) for k in obj) if obj else "nothing"


def _numeric_fields(rec) -> list:
    return [k for k, v in vars(rec).items() if _is_number(v)]


def _resolve_model(model, path: str) -> Parameter:
    tokens = path.split(".")
    sections = ("characteristic", *_RECORD_LISTS, "estimates", "settings")
    section = tokens[0]
    if section not in sections:
        raise ParameterError(f"parameter {path}: the model has no '{section}'; there: "
                             f"{', '.join(sections)}")
    if section in ("characteristic", "settings"):
        rec = model.char if section == "characteristic" else model.settings
        return _field(path, tokens[1:], rec, (section, None), section)
    items = model.estimates if section == "estimates" else getattr(model, section)
    n = len(items)
    if len(tokens) < 2 or not tokens[1].isdigit() or not 1 <= int(tokens[1]) <= n:
        got = f"'{tokens[1]}'" if len(tokens) > 1 else "nothing"
        raise ParameterError(f"parameter {path}: {section} has entries 1..{n} (counted from "
                             f"1), got {got}" if n else
                             f"parameter {path}: the model has no {section}")
    index = int(tokens[1]) - 1
    if section == "estimates":
        if len(tokens) > 2:
            raise ParameterError(f"parameter {path}: estimates.{tokens[1]} is a number; it "
                                 f"has no '{tokens[2]}'")
        return Parameter(path, ("estimates", index, None))
    return _field(path, tokens[2:], items[index], (section, index),
                  f"{section}.{tokens[1]}")


def _field(path, rest, rec, head, here) -> Parameter:
    known = _numeric_fields(rec)
    if len(rest) != 1 or rest[0] not in known:
        got = f"'{'.'.join(rest)}'" if rest else "no field"
        raise ParameterError(f"parameter {path}: {here} has no number {got}; its numbers: "
                             f"{', '.join(known)}")
    return Parameter(path, (*head, rest[0]))


def finite(value) -> bool:
    return _is_number(value) and math.isfinite(value)
