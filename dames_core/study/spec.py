"""The study file (TOML, docs/studies.md): read and checked, every problem with its line.

    model = "fourbar.toml"          # relative to the study file
    [vary]                          # a grid: every combination (the first path slowest)
    "links.crank.mass" = { from = 0.1, to = 1.0, num = 10 }
    "points.D.x" = { values = [0.38, 0.40, 0.42] }
    [sample]                        # or Monte Carlo: n draws, reproducible by seed
    n = 1000
    seed = 1
    "points.B.x" = { normal = [0.08776, 0.0001] }
    [measures]
    coupler_lift = "max(y_P) - min(y_P)"
    [optimize]                      # minimise a measure within [vary]'s bounds
    minimize = "coupler_lift"

:func:`read_study` returns a :class:`Study` or raises :class:`StudyFileError` listing every
problem; the parameters are resolved against the model (:mod:`.parameters`) and the
measures parsed (:mod:`.measures`) here, so a bad path or measure stops the study before
any run.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import FileFormatError, Problem
from ..mechanism.description import _line_of, key_lines, parse_toml
from .measures import Measure, MeasureError
from .parameters import ModelSource, Parameter, ParameterError, resolve

_TOP = ("model", "vary", "sample", "measures", "optimize", "options")
_OPTIMIZE = ("minimize", "maximize", "maxiter", "popsize", "seed", "tol")
_DISTRIBUTIONS = ("normal", "uniform")


class StudyFileError(FileFormatError):
    """A study file is wrong: ``problems`` lists every problem found (each a Problem with
    the study file's line)."""

    def __init__(self, problems: list, path: str | None = None):
        self.problems = list(problems)
        text = "\n".join((f"line {p.line}: " if p.line is not None and len(problems) > 1
                          else "") + (f"{p.field}: " if p.field else "") + p.message
                         for p in self.problems)
        if len(self.problems) > 1:
            text = f"{len(self.problems)} problems in the study:\n" + text
        super().__init__(text, path=path,
                         line=self.problems[0].line if len(self.problems) == 1 else None)


@dataclass
class Study:
    """A checked study.  ``parameters`` in the file's order; ``grid`` (one array of values
    per parameter) for a grid or an optimisation (its bounds: each grid's min and max),
    ``distributions`` ((kind, a, b) per parameter), ``n`` and ``seed`` for a sample."""

    data: dict                      # the study file's plain data (study.json keeps it)
    path: str | None
    source: ModelSource
    model_path: Path
    mode: str                       # 'grid', 'sample' or 'optimize'
    parameters: tuple
    measures: dict                  # name -> Measure
    grid: tuple = ()
    distributions: tuple = ()
    n: int = 0
    seed: int | None = None
    optimize: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)   # run options (dames run's keywords)

    @property
    def names(self) -> list:
        return [p.path for p in self.parameters]

    def count(self) -> int:
        """The number of variants (a grid's or a sample's; an optimisation's is open)."""
        if self.mode == "grid":
            return math.prod(len(g) for g in self.grid)
        return self.n

    def values(self, start: int = 0, stop: int | None = None):
        """(index, values tuple) of the variants start..stop (lazily for a grid: a
        10^5-variant study holds no list of them)."""
        stop = self.count() if stop is None else stop
        if self.mode == "grid":
            shape = [len(g) for g in self.grid]
            for i in range(start, stop):
                idx = np.unravel_index(i, shape)
                yield i, tuple(float(g[k]) for g, k in zip(self.grid, idx))
        else:
            draws = self.draws()
            for i in range(start, stop):
                yield i, tuple(float(v) for v in draws[i])

    def draws(self) -> np.ndarray:
        """The sample's (n, parameters) draws: one generator seeded by ``seed``, each
        parameter's n draws in turn (so a parameter's draws do not depend on n of the
        others)."""
        rng = np.random.default_rng(self.seed)
        cols = []
        for kind, a, b in self.distributions:
            cols.append(rng.normal(a, b, self.n) if kind == "normal" else
                        rng.uniform(a, b, self.n))
        return np.column_stack(cols) if cols else np.zeros((self.n, 0))

    def bounds(self) -> list:
        return [(float(np.min(g)), float(np.max(g))) for g in self.grid]


class _Checker:
    def __init__(self, lines: dict):
        self.lines, self.problems = lines, []

    def fail(self, path: tuple, message: str) -> None:
        key = ".".join(str(p) for p in path) or None
        # key_lines splits a quoted key ("points.D.x") at its dots too
        parts = tuple(q for p in path for q in str(p).split("."))
        self.problems.append(Problem("study", None, key, message,
                                     line=_line_of(self.lines, parts)))

    def number(self, v, path, *, integer=False, positive=False):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or (integer and not float(v).is_integer()):
            self.fail(path, f"expected {'an integer' if integer else 'a number'}, got {v!r}")
            return None
        if positive and v <= 0:
            self.fail(path, f"must be positive, got {v!r}")
            return None
        return int(v) if integer else float(v)


def read_study(path) -> Study:
    """Read and check a study file; the model is read relative to it."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise FileFormatError(f"the file is not UTF-8 text ({exc.reason})",
                              path=str(path)) from None
    data, _ = parse_toml(text, str(path))
    return study_of(data, key_lines(text), path)


def parse_study(text: str, base_dir=".", path: str | None = None) -> Study:
    """A study from its TOML text; ``model`` relative to ``base_dir``."""
    data, lines = parse_toml(text, path)
    return study_of(data, lines, Path(base_dir) / (Path(path).name if path else "study.toml"),
                    named=path)


def study_of(data: dict, lines: dict, path: Path, named: str | None = None) -> Study:
    c = _Checker(lines)
    where = str(named if named is not None else path)
    for k in data:
        if k not in _TOP:
            c.fail((k,), f"unknown key '{k}'; known: {', '.join(_TOP)}")
    model = data.get("model")
    if not isinstance(model, str) or not model:
        c.fail(("model",), "give the model: model = \"FILE\" (a mechanism file, project or "
                           "deck, relative to the study file)")
        raise StudyFileError(c.problems, where)
    model_path = (path.parent / model).resolve() if not Path(model).is_absolute() \
        else Path(model)
    try:
        source = ModelSource.from_path(model_path)
        base = source.base()
    except OSError as exc:
        c.fail(("model",), f"cannot read the model {model_path}: {exc.strerror or exc}")
        raise StudyFileError(c.problems, where) from None
    except FileFormatError as exc:
        c.fail(("model",), f"the model {model_path} cannot be read: {exc}")
        raise StudyFileError(c.problems, where) from None
    except Exception as exc:   # an unknown extension (UsageError)
        c.fail(("model",), str(exc))
        raise StudyFileError(c.problems, where) from None

    given = [k for k in ("vary", "sample") if k in data]
    if len(given) != 1:
        c.fail((), "give either [vary] (a grid) or [sample] (Monte Carlo)" +
               (", not both" if len(given) == 2 else ""))
    mode = "sample" if given == ["sample"] else "grid"
    if "optimize" in data:
        if mode == "sample":
            c.fail(("optimize",), "[optimize] searches within [vary]'s bounds, not a sample")
        mode = "optimize"
    params, grid, dists, n, seed = [], [], [], 0, None

    def parameter(name, first):
        try:
            params.append(resolve(source, base, name, first))
        except ParameterError as exc:
            c.fail((table, name), exc.message)
            params.append(Parameter(name, ()))

    table = "vary" if "vary" in data else "sample"
    body = data.get(table, {})
    if not isinstance(body, dict):
        c.fail((table,), f"expected a table, got {body!r}")
        body = {}
    if table == "vary" and not body:
        c.fail(("vary",), "[vary] names no parameter")
    for name, spec in body.items():
        if table == "sample" and name in ("n", "seed"):
            continue
        p = (table, name)
        if not isinstance(spec, dict):
            c.fail(p, f"expected a table, e.g. {{ from = 0.1, to = 1.0, num = 10 }}, got "
                      f"{spec!r}")
            continue
        if table == "vary":
            values = _grid_values(c, p, spec, mode)
            if values is None:
                continue
            grid.append(values)
            parameter(name, float(values[0]))
        else:
            kinds = [k for k in spec if k in _DISTRIBUTIONS]
            extra = [k for k in spec if k not in _DISTRIBUTIONS]
            if len(kinds) != 1 or extra:
                c.fail(p, "give one distribution: normal = [mean, sd] or uniform = [low, "
                          "high]" + (f"; unknown: {', '.join(extra)}" if extra else ""))
                continue
            kind = kinds[0]
            ab = spec[kind]
            if not isinstance(ab, list) or len(ab) != 2 or \
                    any(c.number(v, p + (kind,)) is None for v in ab):
                c.fail(p + (kind,), f"expected two numbers, got {ab!r}")
                continue
            a, b = float(ab[0]), float(ab[1])
            if kind == "normal" and b < 0:
                c.fail(p + (kind,), f"the standard deviation must not be negative, got {b!r}")
                continue
            if kind == "uniform" and b < a:
                c.fail(p + (kind,), f"uniform = [low, high] needs low <= high, got {ab!r}")
                continue
            dists.append((kind, a, b))
            parameter(name, a)
    if table == "sample":
        n = c.number(body.get("n"), ("sample", "n"), integer=True, positive=True) \
            if "n" in body else (c.fail(("sample",), "give n, the number of draws") or 0)
        seed = c.number(body["seed"], ("sample", "seed"), integer=True) if "seed" in body \
            else None
        if not dists:
            c.fail(("sample",), "[sample] names no parameter")

    measures = {}
    mt = data.get("measures", {})
    if not isinstance(mt, dict) or not mt:
        c.fail(("measures",), "give [measures]: name = \"expression\", e.g. lift = "
                              "\"max(y_P) - min(y_P)\"")
        mt = {}
    for name, text in mt.items():
        try:
            measures[name] = Measure(name, text)
        except MeasureError as exc:
            c.fail(("measures", name), exc.message)

    optimize = {}
    if mode == "optimize":
        o = data["optimize"]
        if not isinstance(o, dict):
            c.fail(("optimize",), f"expected a table, got {o!r}")
            o = {}
        for k in o:
            if k not in _OPTIMIZE:
                c.fail(("optimize", k), f"unknown key '{k}'; known: {', '.join(_OPTIMIZE)}")
        goal = [k for k in ("minimize", "maximize") if k in o]
        if len(goal) != 1:
            c.fail(("optimize",), "give minimize = \"MEASURE\" or maximize = \"MEASURE\"")
        else:
            target = o[goal[0]]
            if target not in mt:
                c.fail(("optimize", goal[0]), f"'{target}' is not a measure; the measures: "
                                              f"{', '.join(mt) or 'none'}")
            optimize = {"measure": target, "sense": 1.0 if goal[0] == "minimize" else -1.0}
        for k, integer in (("maxiter", True), ("popsize", True), ("seed", True),
                           ("tol", False)):
            if k in o:
                v = c.number(o[k], ("optimize", k), integer=integer, positive=k != "seed")
                if v is not None:
                    optimize[k] = v
    options = data.get("options", {})
    if not isinstance(options, dict):
        c.fail(("options",), f"expected a table of run options, got {options!r}")
        options = {}
    if c.problems:
        raise StudyFileError(c.problems, where)
    return Study(data, where, source, model_path, mode, tuple(params), measures,
                 tuple(grid), tuple(dists), n, seed, optimize, dict(options))


def _grid_values(c: _Checker, p: tuple, spec: dict, mode: str):
    keys = set(spec)
    if keys == {"values"}:
        vals = spec["values"]
        if not isinstance(vals, list) or not vals or \
                any(c.number(v, p + ("values",)) is None for v in vals):
            c.fail(p + ("values",), f"expected a list of numbers, got {vals!r}")
            return None
        return np.array(vals, dtype=float)
    if keys <= {"from", "to", "num"} and {"from", "to"} <= keys:
        lo = c.number(spec["from"], p + ("from",))
        hi = c.number(spec["to"], p + ("to",))
        if "num" not in spec:
            if mode == "optimize":
                return None if lo is None or hi is None else np.array([lo, hi])
            c.fail(p, "a grid needs num, the number of values from `from` to `to`")
            return None
        num = c.number(spec["num"], p + ("num",), integer=True, positive=True)
        if lo is None or hi is None or num is None:
            return None
        return np.linspace(lo, hi, num)
    c.fail(p, f"expected {{ from = A, to = B, num = N }} or {{ values = [...] }}, got keys "
              f"{', '.join(spec) or 'none'}")
    return None

