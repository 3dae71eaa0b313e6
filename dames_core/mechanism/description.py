"""The mechanism description: a mechanism file's points, links, joints, drivers, springs
and loads, read and checked (docs/mechanism.md).

:func:`read_description` parses a ``*.toml`` mechanism file (``tomllib``) or the
``mechanism`` object of a project and returns a :class:`Description`, or raises
:class:`MechanismFileError` listing every problem, each with the file's line and the
key (``links.crank.mass``) and the point or link it names.  Nothing here knows the
thesis's records: :mod:`dames_core.mechanism.build` derives those.
"""
from __future__ import annotations

import math
import re
import tomllib
from dataclasses import dataclass, field

from ..errors import FileFormatError, Problem
from ..model import UNIT_SYSTEMS, Settings

GROUND = "ground"
KINDS = {"kinematic": 0, "inverse": 1, "forward": 1, "static": 2, "equilibrium": 3}
#: the settings an [analysis] table may set besides kind, dt and duration
_SETTINGS = {f for f in Settings.__dataclass_fields__ if f not in ("units", "gui")}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Link:
    name: str
    points: tuple            # point names; the first two give the link's direction
    mass: float = 0.0
    com: tuple | None = None  # (x, y) as drawn; None: the centroid of the points
    inertia: float = 0.0      # about the centre of mass
    EA: float | None = None
    EI: float | None = None

    @property
    def elastic(self) -> bool:
        return self.EA is not None


@dataclass(frozen=True)
class Slider:
    point: str
    on: str                  # GROUND or a link
    angle: float             # degrees: from +x (ground) or from the link's direction
    mass: float = 0.0        # a block at the point


@dataclass(frozen=True)
class Driver:
    kind: str                # 'angle', 'torque' (a link) or 'position', 'force' (a slider)
    expression: str
    link: str | None = None  # angle, torque: the link of `from` and `to`
    start: str | None = None  # `from`
    end: str | None = None    # `to`
    relative_to: str | None = None
    slider: str | None = None  # position, force: the slider's point

    @property
    def kinematic(self) -> bool:
        return self.kind in ("angle", "position")


@dataclass(frozen=True)
class Spring:
    between: tuple           # two point names
    k: float
    c: float = 0.0
    length: float | None = None


@dataclass(frozen=True)
class Load:
    point: str
    force: tuple             # (fx, fy): numbers or expressions


@dataclass
class Description:
    """A checked mechanism description; ``data`` is the plain (JSON/TOML) object it was
    read from, which a project stores as the source of truth."""

    title: str
    units: str
    gravity: float
    kind: str
    dt: float
    duration: float
    settings: dict
    points: dict             # name -> (x, y)
    pins: tuple
    clamps: tuple
    links: dict              # name -> Link, in file order
    sliders: tuple
    drivers: tuple
    springs: tuple
    loads: tuple
    data: dict = field(repr=False, default_factory=dict)
    lines: dict = field(repr=False, default_factory=dict)   # key path -> line

    def line(self, *path):
        return _line_of(self.lines, path)

    @property
    def kd(self) -> int:
        return KINDS[self.kind]

    def slider_at(self, point: str) -> Slider | None:
        return next((s for s in self.sliders if s.point == point), None)

    def links_at(self, point: str) -> list:
        return [L for L in self.links.values() if point in L.points]


class MechanismFileError(FileFormatError):
    """A mechanism description is wrong: ``problems`` lists every problem found."""

    def __init__(self, problems: list, path: str | None = None):
        self.problems = list(problems)
        first = self.problems[0]
        text = "\n".join(_problem_text(p) for p in self.problems)
        head = (f"{len(self.problems)} problems in the mechanism:\n" if len(self.problems) > 1
                else "")
        super().__init__(head + text if len(self.problems) > 1 else _problem_text(first, False),
                         path=path, line=first.line if len(self.problems) == 1 else None)


def _problem_text(p: Problem, with_line: bool = True) -> str:
    where = f"line {p.line}: " if with_line and p.line is not None else ""
    key = f"{p.field}: " if p.field else ""
    return f"{where}{key}{p.message}"


# -- where keys stand in the file -------------------------------------------------------------

_HEADER = re.compile(r"^\s*(\[\[?)\s*([^\]]+?)\s*\]\]?\s*(#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-\"'.]+)\s*=")


def key_lines(text: str) -> dict:
    """(table, ..., key) -> 1-based line of every table header and ``key =`` line of a
    TOML text; arrays of tables are indexed (``("drivers", 0, "angle")``).  tomllib
    keeps no positions, and a message without its line sends the user searching."""
    lines, table, counts = {}, (), {}
    for n, raw in enumerate(text.splitlines(), 1):
        m = _HEADER.match(raw)
        if m:
            path = tuple(p.strip().strip("\"'") for p in m.group(2).split("."))
            if m.group(1) == "[[":
                i = counts.get(path, -1) + 1
                counts[path] = i
                path = path + (i,)
            table = path
            lines.setdefault(table, n)
            continue
        m = _KEY.match(raw)
        if m:
            key = tuple(p.strip("\"'") for p in m.group(1).split("."))
            lines.setdefault(table + key, n)
    return lines


def _line_of(lines: dict, path: tuple):
    path = tuple(path)
    while path:
        if path in lines:
            return lines[path]
        path = path[:-1]
    return None


# -- reading ----------------------------------------------------------------------------------

def parse_toml(text: str, path: str | None = None) -> tuple:
    """(data, key lines) of a mechanism file's text; a TOML syntax error is a
    FileFormatError with its line and column."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(exc))
        msg = re.sub(r"\s*\(at line \d+, column \d+\)", "", str(exc))
        raise FileFormatError(f"TOML syntax: {msg}", path=path,
                              line=int(m.group(1)) if m else None,
                              column=int(m.group(2)) if m else None) from None
    return data, key_lines(text)


class _Reader:
    """Reads the plain data into a Description, collecting every problem."""

    def __init__(self, data: dict, lines: dict):
        self.data, self.lines = data, lines
        self.problems: list[Problem] = []

    def fail(self, path: tuple, message: str) -> None:
        key = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in path)
        key = key.replace(".[", "[")
        self.problems.append(Problem("mechanism", None, key or None, message,
                                     line=_line_of(self.lines, path)))

    # typed getters: a wrong type is a problem, the default is returned
    def table(self, obj, path, known: tuple) -> dict:
        if not isinstance(obj, dict):
            self.fail(path, f"expected a table, got {_show(obj)}")
            return {}
        for k in obj:
            if k not in known:
                near = _nearest(k, known)
                self.fail(path + (k,), f"unknown key '{k}'" + (f" (did you mean '{near}'?)"
                                                               if near else "")
                          + f"; known: {', '.join(known)}")
        return obj

    def number(self, obj, key, path, default=None, *, positive=False, nonnegative=False):
        if key not in obj:
            return default
        v = obj[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.fail(path + (key,), f"expected a number, got {_show(v)}")
            return default
        if positive and v <= 0:
            self.fail(path + (key,), f"must be positive, got {v:g}")
        if nonnegative and v < 0:
            self.fail(path + (key,), f"must not be negative, got {v:g}")
        return float(v)

    def text(self, obj, key, path, default=None):
        if key not in obj:
            return default
        v = obj[key]
        if not isinstance(v, str):
            self.fail(path + (key,), f"expected a string, got {_show(v)}")
            return default
        return v

    def expression(self, obj, key, path):
        """An expression: a string of the DAMES language, or a number."""
        v = obj.get(key)
        if isinstance(v, bool) or not isinstance(v, (str, int, float)):
            self.fail(path + (key,), f"expected a number or an expression string, got "
                                     f"{_show(v)}")
            return "0"
        return v if isinstance(v, str) else repr(float(v))

    def pair(self, v, path):
        if (not isinstance(v, list) or len(v) != 2
                or any(isinstance(c, bool) or not isinstance(c, (int, float))
                       or not math.isfinite(c) for c in v)):
            self.fail(path, f"expected [x, y], two numbers, got {_show(v)}")
            return None
        return float(v[0]), float(v[1])

    def names(self, obj, key, path, default=()):
        if key not in obj:
            return tuple(default)
        v = obj[key]
        if not isinstance(v, list) or any(not isinstance(n, str) for n in v):
            self.fail(path + (key,), f"expected a list of names, got {_show(v)}")
            return ()
        return tuple(v)

    # the parts
    def read(self) -> Description:
        d = self.table(self.data, (), ("title", "units", "gravity", "analysis", "points",
                                       "ground", "links", "sliders", "drivers", "springs",
                                       "loads", "pyslvs"))
        title = self.text(d, "title", (), "")
        units = self.text(d, "units", (), "SI")
        if units not in UNIT_SYSTEMS:
            self.fail(("units",), f"units must be one of {', '.join(UNIT_SYSTEMS)}, "
                                  f"got {units!r}")
            units = "SI"
        gravity = self.number(d, "gravity", (), 9.81 if units == "SI" else 386.09)
        a = self.table(d.get("analysis", {}), ("analysis",),
                       ("kind", "dt", "duration") + tuple(sorted(_SETTINGS)))
        kind = self.text(a, "kind", ("analysis",), "kinematic")
        if kind not in KINDS:
            self.fail(("analysis", "kind"), f"kind must be one of {' | '.join(KINDS)}, "
                                            f"got {kind!r}")
            kind = "kinematic"
        dt = self.number(a, "dt", ("analysis",), 0.01, positive=True)
        duration = self.number(a, "duration", ("analysis",), 1.0, nonnegative=True)
        if KINDS[kind] in (0, 1) and dt > 0 and duration is not None and 0 <= duration < dt:
            self.fail(("analysis", "duration"), f"the {kind} analysis runs at least one output "
                                                f"interval: the duration {duration:g} is "
                                                f"shorter than dt = {dt:g}")
        settings = {k: v for k, v in a.items() if k in _SETTINGS}
        if "pyslvs" in d:
            self.merge_pyslvs(d)
        points = self.points(d.get("points", {}))
        g = self.table(d.get("ground", {}), ("ground",), ("pins", "clamps"))
        pins = self.names(g, "pins", ("ground",))
        clamps = self.names(g, "clamps", ("ground",))
        links = self.links(d.get("links", {}))
        sliders = tuple(self.each(d, "sliders", self.slider))
        drivers = tuple(self.each(d, "drivers", self.driver))
        springs = tuple(self.each(d, "springs", self.spring))
        loads = tuple(self.each(d, "loads", self.load))
        desc = Description(title, units, gravity, kind, dt, duration, settings, points, pins,
                           clamps, links, sliders, drivers, springs, loads, self.data,
                           self.lines)
        if not self.problems:
            _check_names(desc, self)
        return desc

    def merge_pyslvs(self, d):
        """``pyslvs = "M[...]"``: its points, ground pins, links and sliders, merged
        with the file's own [links.X] data (masses ...)."""
        from . import pyslvs
        text = d["pyslvs"]
        if not isinstance(text, str):
            self.fail(("pyslvs",), f"expected the expression as a string, got {_show(text)}")
            return
        for key in ("points", "ground", "sliders"):
            if key in d:
                self.fail((key,), f"[{key}] and pyslvs describe the same thing: keep one")
        try:
            desc = pyslvs.to_description(pyslvs.parse(text))
        except pyslvs.PyslvsError as exc:
            self.fail(("pyslvs",), f"the Pyslvs expression: {exc}")
            return
        own = d.get("links", {}) if isinstance(d.get("links", {}), dict) else {}
        links = {}
        for name, link in desc["links"].items():
            extra = own.get(name, {})
            if isinstance(extra, dict) and "points" in extra:
                self.fail(("links", name, "points"), f"link {name}'s points come from the "
                                                     f"Pyslvs expression")
            links[name] = {**link, **(extra if isinstance(extra, dict) else {})}
        for name in own:
            if name not in links:
                self.fail(("links", name), f"link {name} is not in the Pyslvs expression "
                                           f"(its links: {', '.join(links)})")
        d.update(points=desc["points"], ground=desc["ground"], links=links,
                 sliders=desc["sliders"])

    def points(self, obj) -> dict:
        if not isinstance(obj, dict):
            self.fail(("points",), f"expected a table of name = [x, y], got {_show(obj)}")
            return {}
        out = {}
        for name, v in obj.items():
            if not _NAME.match(name) or name == GROUND:
                self.fail(("points", name), f"'{name}' is not a point name (letters, digits "
                                            f"and _, not 'ground')")
                continue
            p = self.pair(v, ("points", name))
            if p is not None:
                out[name] = p
        return out

    def links(self, obj) -> dict:
        if not isinstance(obj, dict):
            self.fail(("links",), f"expected [links.NAME] tables, got {_show(obj)}")
            return {}
        out = {}
        for name, v in obj.items():
            path = ("links", name)
            if not _NAME.match(name) or name == GROUND:
                self.fail(path, f"'{name}' is not a link name (letters, digits and _, not "
                                f"'ground')")
                continue
            t = self.table(v, path, ("points", "mass", "com", "inertia", "EA", "EI"))
            com = self.pair(t["com"], path + ("com",)) if "com" in t else None
            EA = self.number(t, "EA", path, None, positive=True)
            EI = self.number(t, "EI", path, None, positive=True)
            if (EA is None) != (EI is None):
                self.fail(path, f"link {name}: give EA and EI together (both make it "
                                f"elastic; neither keeps it rigid)")
            out[name] = Link(name, self.names(t, "points", path),
                             self.number(t, "mass", path, 0.0, nonnegative=True), com,
                             self.number(t, "inertia", path, 0.0, nonnegative=True), EA, EI)
        return out

    def each(self, d, key, read):
        items = d.get(key, [])
        if not isinstance(items, list):
            self.fail((key,), f"expected [[{key}]] tables, got {_show(items)}")
            return []
        return [read(item, (key, i)) for i, item in enumerate(items)]

    def slider(self, obj, path):
        t = self.table(obj, path, ("point", "on", "angle", "mass"))
        return Slider(self.text(t, "point", path, ""), self.text(t, "on", path, GROUND),
                      self.number(t, "angle", path, 0.0),
                      self.number(t, "mass", path, 0.0, nonnegative=True))

    def driver(self, obj, path):
        t = self.table(obj, path, ("from", "to", "angle", "torque", "relative_to", "slider",
                                   "position", "force"))
        given = [k for k in ("angle", "torque", "position", "force") if k in t]
        if len(given) != 1:
            self.fail(path, "a driver gives one of angle, torque (with from and to) or "
                            "position, force (with slider)"
                      + (f", not {' and '.join(given)}" if given else ""))
            return Driver("angle", "0")
        kind = given[0]
        expr = self.expression(t, kind, path)
        if kind in ("angle", "torque"):
            for k in ("from", "to"):
                if k not in t:
                    self.fail(path, f"an {kind} driver needs `from` and `to`: two points of "
                                    f"one link")
            if "slider" in t:
                self.fail(path + ("slider",), f"an {kind} driver turns a link: `slider` "
                                              f"belongs to position and force drivers")
            return Driver(kind, expr, start=self.text(t, "from", path),
                          end=self.text(t, "to", path),
                          relative_to=self.text(t, "relative_to", path))
        if "slider" not in t:
            self.fail(path, f"a {kind} driver needs `slider`: the point of a [[sliders]]")
        for k in ("from", "to", "relative_to"):
            if k in t:
                self.fail(path + (k,), f"a {kind} driver moves a slider: `{k}` belongs to "
                                       f"angle and torque drivers")
        return Driver(kind, expr, slider=self.text(t, "slider", path))

    def spring(self, obj, path):
        t = self.table(obj, path, ("between", "k", "c", "length"))
        between = self.names(t, "between", path)
        if len(between) != 2:
            self.fail(path + ("between",), f"a spring is between two points, got "
                                           f"{list(between)}")
            between = ("", "")
        length = self.number(t, "length", path, None)
        if length is not None and length <= 0:
            self.fail(path + ("length",), f"the free length must be positive, got {length:g}")
        if "k" not in t:
            self.fail(path, "a spring needs its stiffness k")
        return Spring(between, self.number(t, "k", path, 0.0, nonnegative=True),
                      self.number(t, "c", path, 0.0, nonnegative=True), length)

    def load(self, obj, path):
        t = self.table(obj, path, ("point", "force"))
        f = t.get("force")
        if not isinstance(f, list) or len(f) != 2:
            self.fail(path + ("force",), f"expected force = [fx, fy] (numbers or "
                                         f"expressions), got {_show(f)}")
            f = [0.0, 0.0]
        force = tuple(self.expression({"c": c}, "c", path + ("force",)) for c in f)
        return Load(self.text(t, "point", path, ""), force)


def _check_names(desc: Description, r: _Reader) -> None:
    """Every name known, every point on something, each link a rigid body."""
    pts = desc.points
    if not pts:
        r.fail(("points",), "the mechanism has no points: give [points] (name = [x, y]) or "
                            "pyslvs")
        return

    def known(name, path, what="point"):
        if name not in pts:
            near = _nearest(name, tuple(pts))
            r.fail(path, f"unknown {what} '{name}'" + (f" (did you mean '{near}'?)" if near
                                                       else ""))
            return False
        return True

    for i, n in enumerate(desc.pins):
        known(n, ("ground", "pins"))
    for n in desc.clamps:
        known(n, ("ground", "clamps"))
        if n in desc.pins:
            r.fail(("ground", "clamps"), f"point {n} is both a ground pin and a clamp")
    size = _size(pts)
    for name, L in desc.links.items():
        path = ("links", name)
        if len(L.points) < 2:
            r.fail(path + ("points",), f"link {name} needs at least two points to be a rigid "
                                       f"body, got {list(L.points)}")
            continue
        if len(set(L.points)) != len(L.points):
            r.fail(path + ("points",), f"link {name} lists a point twice: {list(L.points)}")
        if all(known(n, path + ("points",)) for n in L.points):
            a, b = pts[L.points[0]], pts[L.points[1]]
            if math.dist(a, b) <= 1e-9 * size:
                r.fail(path + ("points",), f"link {name}: its first two points "
                                           f"{L.points[0]} and {L.points[1]} coincide, so "
                                           f"they give it no direction")
    sliders_at = {}
    for i, s in enumerate(desc.sliders):
        path = ("sliders", i)
        if not known(s.point, path + ("point",)):
            continue
        if s.point in sliders_at:
            r.fail(path + ("point",), f"point {s.point} has two sliders")
        sliders_at[s.point] = s
        if s.on != GROUND and s.on not in desc.links:
            r.fail(path + ("on",), f"unknown link '{s.on}' (a slider is on 'ground' or a link)")
        elif s.on != GROUND and s.point in desc.links[s.on].points:
            r.fail(path + ("on",), f"point {s.point} is a point of link {s.on}: a slider on "
                                   f"itself cannot slide (remove {s.point} from {s.on}'s "
                                   f"points, or slide it on another link)")
        if not desc.links_at(s.point):
            r.fail(path + ("point",), f"slider {s.point} is on no link: add it to the points "
                                      f"of the link that it carries")
        if s.point in desc.pins or s.point in desc.clamps:
            r.fail(path + ("point",), f"slider {s.point} is also fixed to the ground")
    anchors = set()
    for i, sp in enumerate(desc.springs):
        for n in sp.between:
            if known(n, ("springs", i, "between")):
                anchors.add(n)
        if sp.between[0] == sp.between[1] and sp.between[0]:
            r.fail(("springs", i, "between"), f"a spring between {sp.between[0]} and itself")
        elif all(n in pts for n in sp.between):
            if sp.length is None and math.dist(*(pts[n] for n in sp.between)) <= 1e-9 * size:
                r.fail(("springs", i, "length"), "the spring's points coincide as drawn: "
                                                 "give its free length")
    for i, ld in enumerate(desc.loads):
        if known(ld.point, ("loads", i, "point")):
            anchors.add(ld.point)
    on_body = {n for L in desc.links.values() for n in L.points} | set(desc.pins) | \
        set(desc.clamps)
    for name in pts:
        if name not in on_body:
            r.fail(("points", name), f"point {name} is on no link and is not fixed to the "
                                     f"ground" + (": add it to a link or pin it to the ground"
                                                  if name in anchors else
                                                  ": it anchors nothing; remove it or add it "
                                                  "to a link"))
    seen = {}
    for i, d in enumerate(desc.drivers):
        path = ("drivers", i)
        if d.kind in ("angle", "torque"):
            if not (d.start and d.end and known(d.start, path + ("from",))
                    and known(d.end, path + ("to",))):
                continue
            both = [L for L in desc.links.values() if d.start in L.points and d.end in L.points]
            if not both:
                r.fail(path, f"the driver's `from` {d.start} and `to` {d.end} are not points "
                             f"of one link")
                continue
            link = both[0].name
            if d.relative_to is not None and d.relative_to != GROUND and \
                    d.relative_to not in desc.links:
                r.fail(path + ("relative_to",), f"unknown link '{d.relative_to}'")
            if d.relative_to == link:
                r.fail(path + ("relative_to",), f"the driver turns link {link} relative to "
                                                f"itself")
            object.__setattr__(d, "link", link)
            body = link
        else:
            if not known(d.slider, path + ("slider",)):
                continue
            if d.slider not in sliders_at:
                r.fail(path + ("slider",), f"point {d.slider} is no slider: a {d.kind} driver "
                                           f"needs a [[sliders]] at it")
                continue
            body = f"slider {d.slider}"
        if body in seen:
            r.fail(path, f"two drivers on one body: drivers {seen[body] + 1} and {i + 1} both "
                         f"drive {body if body.startswith('slider') else 'link ' + body}")
        seen[body] = i


def _size(points: dict) -> float:
    xs = [p[0] for p in points.values()]
    ys = [p[1] for p in points.values()]
    return max(max(xs) - min(xs), max(ys) - min(ys), 1e-300) if xs else 1.0


def _nearest(name: str, names) -> str | None:
    import difflib
    near = difflib.get_close_matches(str(name), list(names), n=1, cutoff=0.6)
    return near[0] if near else None


def _show(v) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def read_description(data: dict, lines: dict | None = None,
                     path: str | None = None) -> Description:
    """A checked Description of a mechanism's plain data (a TOML file's or a project's)."""
    import copy
    r = _Reader(copy.deepcopy(data), lines or {})
    desc = r.read()
    if r.problems:
        raise MechanismFileError(r.problems, path)
    desc.data = data
    return desc
