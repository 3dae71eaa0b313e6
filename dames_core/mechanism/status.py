"""The sketch's status line: a mechanism description's degrees of freedom and drivers,
whether it is ready to run, and what to fix (docs/mechanism.md, "Move mode").

:func:`status` never raises for bad data: a half-drawn sketch (no links yet, a point
on nothing, a link of one point) is a status with its problems.  The degrees of freedom
are the builder's own count (coordinates - 2 loops, :mod:`.build`), so the line and the
build's messages agree; the verdict follows the analysis kind as the build's checks
do.  It costs one build of the description (about 5 ms for 20 links, bench case 12):
cheap enough after every gesture.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from ..errors import DamesError
from .build import _Builder, build
from .description import GROUND, MechanismFileError, read_description


@dataclass(frozen=True)
class Status:
    dof: int | None          # the degrees of freedom; None when the drawing cannot count
    drivers: int             # kinematic drivers (angle, position): what holds the dof
    ready: bool              # the description builds: it can run
    text: str                # "1 degree of freedom, 1 driver: ready"
    problems: list = field(default_factory=list)   # [(key path tuple, message)]


def status(data) -> Status:
    """The status of a mechanism description's plain data (a sketch's, a file's)."""
    try:
        return _status(data)
    except Exception as exc:     # (a contract: the status line never breaks the sketch)
        return Status(None, 0, False, f"the sketch cannot be read: {exc}",
                      [((), f"the sketch cannot be read: {exc}")])


def _status(data) -> Status:
    if not isinstance(data, dict):
        msg = "a mechanism description is a table of points, links and joints"
        return Status(None, 0, False, msg, [((), msg)])
    n_drivers = sum(1 for d in data.get("drivers", []) or []
                    if isinstance(d, dict) and ("angle" in d or "position" in d))
    if not data.get("points") and "pyslvs" not in data:
        return Status(None, n_drivers, False, "nothing drawn yet: click to place a point",
                      [(("points",), "the mechanism has no points")])
    if not data.get("links") and "pyslvs" not in data:
        return Status(None, n_drivers, False,
                      "no links yet: drag from a point to a point to make a link",
                      [(("links",), "the mechanism has no links")])
    problems, desc = [], None
    try:
        desc = read_description(data)
    except MechanismFileError as exc:
        problems = _pairs(exc.problems)
        desc = _counting_part(data)
    dof, grounded = None, True
    if desc is not None and not problems:
        try:
            dof = build(desc).mechanism.dof
        except MechanismFileError as exc:
            problems = _pairs(exc.problems)
        except DamesError as exc:        # (a code section the language refuses)
            problems = [((), str(exc))]
    if desc is not None:
        n_drivers = sum(1 for x in desc.drivers if x.kinematic)
        if dof is None:
            dof, grounded, more = _count(desc)
            problems = problems or more
    kind = (data.get("analysis") or {}).get("kind", "kinematic") \
        if isinstance(data.get("analysis"), dict) else "kinematic"
    return Status(dof, n_drivers, not problems,
                  _text(dof, n_drivers, kind, problems, grounded), problems)


def _text(dof, nk, kind, problems, grounded) -> str:
    if dof is None:
        if not grounded:
            return "nothing is pinned to the ground yet: pin a point to the ground"
        n = len(problems)
        return (problems[0][1] if n == 1 else
                f"{n} problems to fix; the first: {problems[0][1]}") if n else "not ready"
    dofs = f"{dof} degree{'s' * (dof != 1)} of freedom"
    drv = f"{nk} driver{'s' * (nk != 1)}"
    head = f"{dofs}, {drv}: "
    if kind in ("kinematic", "inverse"):
        if dof < 0:
            return head + "over-constrained: remove a link or a pin, or make a joint a slider"
        if dof > nk:
            return head + "add a driver or a link"
        if dof < nk:
            return head + "remove a driver or a link"
    elif kind == "static":
        if dof > nk:
            return head + "a static structure must not move: clamp or pin it, or add a driver"
    elif kind in ("forward", "equilibrium") and dof - nk <= 0 <= dof:
        return head + f"nothing is free to move in a {kind} analysis: remove a driver"
    if problems:
        n = len(problems)
        return head + (f"fix: {problems[0][1]}" if n == 1 else f"{n} problems to fix")
    if kind == "static":
        return head + "ready (a structure)"
    if kind in ("forward", "equilibrium"):
        free = dof - nk
        return head + f"ready ({free} free to move under the loads)"
    return head + "ready"


def _count(desc):
    """(dof or None, connected to the ground, problems): the builder's count."""
    b = _Builder(desc)
    b.coordinates()
    b.derive_elements()
    b.tree()
    if b.fail.problems:
        return None, False, _pairs(b.fail.problems)
    return len(b.coord_names) - 2 * len(b.loops), True, []


def _counting_part(data):
    """The description of what a half-drawn sketch already has: its points on links or
    on the ground, its links of two known points or more, its ground, sliders and
    drivers that name known things (springs, loads and the rest left out: they change
    no count), or None when even that does not read."""
    try:
        pts = data.get("points") or {}
        links = {n: dict(v) for n, v in (data.get("links") or {}).items()
                 if isinstance(v, dict)}
        for v in links.values():
            v["points"] = [p for p in v.get("points", []) if p in pts]
        links = {n: v for n, v in links.items() if len(v["points"]) >= 2}
        g = data.get("ground") or {}
        pins = [p for p in g.get("pins", []) if p in pts]
        clamps = [p for p in g.get("clamps", []) if p in pts and p not in pins]
        used = {p for v in links.values() for p in v["points"]} | set(pins) | set(clamps)
        sliders = [s for s in data.get("sliders", []) or []
                   if isinstance(s, dict) and s.get("point") in used
                   and s.get("on", GROUND) in (GROUND, *links)]
        drivers = [d for d in data.get("drivers", []) or [] if isinstance(d, dict) and (
            d.get("slider") in {s.get("point") for s in sliders} or
            any(d.get("from") in v["points"] and d.get("to") in v["points"]
                for v in links.values()))]
        part = {k: data[k] for k in ("title", "units", "gravity", "analysis") if k in data}
        part.update(points={p: pts[p] for p in pts if p in used},
                    ground={"pins": pins, "clamps": clamps}, links=links, sliders=sliders,
                    drivers=drivers)
        return read_description(part)
    except (MechanismFileError, AttributeError, TypeError, KeyError):
        return None


_KEY_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def key_path(key) -> tuple:
    """'links.crank.mass' -> ('links', 'crank', 'mass'); 'drivers[0].angle' ->
    ('drivers', 0, 'angle')."""
    if not key:
        return ()
    return tuple(int(m.group(2)) if m.group(2) is not None else m.group(1)
                 for m in _KEY_PART.finditer(str(key)))


def _pairs(problems) -> list:
    return [(key_path(p.field), p.message) for p in problems]
