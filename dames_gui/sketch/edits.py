"""The sketch's gestures as edits of a mechanism description (the plain dict of a
``*.toml`` mechanism file, docs/mechanism.md).

Each function changes ``data`` in place (the caller edits a copy: the undo command
keeps the before and after dicts, :mod:`.commands`) and returns what it made, or
raises :class:`EditError` saying why the gesture cannot be done.  No Qt here: the
canvas and the tools call these, and so can a test.
"""
from __future__ import annotations

import copy
import math

GROUND = "ground"


class EditError(ValueError):
    """A gesture that cannot be done; the message says what and why."""


def empty(units: str = "SI") -> dict:
    """The description of a new sketch: no points yet, a kinematic analysis."""
    return {"title": "", "units": units,
            "analysis": {"kind": "kinematic", "dt": 0.01, "duration": 1.0},
            "points": {}}


def copy_of(data: dict) -> dict:
    return copy.deepcopy(data)


# -- names -------------------------------------------------------------------------

def _next_name(taken, letters: bool) -> str:
    if letters:
        for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZ":
            if c not in taken:
                return c
        prefix = "P"
    else:
        prefix = "L"
    n = 1
    while f"{prefix}{n}" in taken:
        n += 1
    return f"{prefix}{n}"


def points(data) -> dict:
    return data.setdefault("points", {})


def links(data) -> dict:
    return data.setdefault("links", {})


def ground(data) -> dict:
    return data.setdefault("ground", {})


def _list(data, key) -> list:
    return data.setdefault(key, [])


def _tidy(data) -> None:
    """Drop the empty optional tables an edit left (the file stays as a user writes it)."""
    g = data.get("ground")
    if g is not None:
        for k in ("pins", "clamps"):
            if k in g and not g[k]:
                del g[k]
        if not g:
            del data["ground"]
    for k in ("links", "sliders", "drivers", "springs", "loads"):
        if k in data and not data[k]:
            del data[k]


def _need_point(data, name) -> tuple:
    if name not in data.get("points", {}):
        raise EditError(f"there is no point {name}")
    x, y = data["points"][name]
    return float(x), float(y)


def links_at(data, name) -> list:
    return [n for n, L in data.get("links", {}).items() if name in L.get("points", [])]


def slider_at(data, name):
    return next((s for s in data.get("sliders", []) if s.get("point") == name), None)


def is_fixed(data, name) -> bool:
    g = data.get("ground", {})
    return name in g.get("pins", []) or name in g.get("clamps", [])


# -- points and links ----------------------------------------------------------------

def new_point(data, x: float, y: float) -> str:
    name = _next_name(points(data), letters=True)
    points(data)[name] = [float(x), float(y)]
    return name


def move_point(data, name: str, x: float, y: float) -> None:
    """The drawn position: the links' lengths follow it."""
    _need_point(data, name)
    data["points"][name] = [float(x), float(y)]


def add_link(data, a: str, b: str) -> str:
    pa, pb = _need_point(data, a), _need_point(data, b)
    if a == b:
        raise EditError(f"a link joins two points: drag from {a} to another point")
    if math.dist(pa, pb) == 0:
        raise EditError(f"points {a} and {b} coincide: a link between them has no direction")
    for name, L in data.get("links", {}).items():
        if {a, b} <= set(L.get("points", [])):
            raise EditError(f"link {name} already holds {a} and {b}")
    name = _next_name(links(data), letters=False)
    links(data)[name] = {"points": [a, b]}
    return name


def add_point_to_link(data, link: str, name: str) -> None:
    """A point dropped on a link rides on it: the link becomes a plate."""
    L = data.get("links", {}).get(link)
    if L is None:
        raise EditError(f"there is no link {link}")
    _need_point(data, name)
    if name in L["points"]:
        raise EditError(f"point {name} is already on link {link}")
    L["points"].append(name)


def delete_point(data, name: str) -> None:
    """The point, and everything that needs it (a link left with one point, its
    slider, drivers, springs and loads)."""
    _need_point(data, name)
    del data["points"][name]
    for ln in list(data.get("links", {})):
        pts = data["links"][ln]["points"]
        if name in pts:
            pts.remove(name)
            if len(pts) < 2:
                delete_link(data, ln)
    g = data.get("ground", {})
    for k in ("pins", "clamps"):
        if name in g.get(k, []):
            g[k].remove(name)
    data["sliders"] = [s for s in data.get("sliders", []) if s.get("point") != name]
    data["drivers"] = [d for d in data.get("drivers", [])
                       if name not in (d.get("from"), d.get("to"), d.get("slider"))]
    data["springs"] = [s for s in data.get("springs", []) if name not in s.get("between", [])]
    data["loads"] = [ld for ld in data.get("loads", []) if ld.get("point") != name]
    _tidy(data)


def delete_link(data, link: str) -> None:
    if link not in data.get("links", {}):
        raise EditError(f"there is no link {link}")
    pts = data["links"].pop(link)["points"]
    data["sliders"] = [s for s in data.get("sliders", []) if s.get("on") != link]
    for d in data.get("drivers", []):
        if d.get("relative_to") == link:
            del d["relative_to"]
    data["drivers"] = [d for d in data.get("drivers", [])
                       if not ("from" in d and {d["from"], d["to"]} <= set(pts)
                               and not any({d["from"], d["to"]} <= set(L["points"])
                                           for L in data["links"].values()))]
    _tidy(data)


def merge_points(data, keep: str, drop: str) -> None:
    """``drop`` becomes ``keep`` everywhere (a point dragged onto another): the links
    of both are pinned there."""
    _need_point(data, keep)
    _need_point(data, drop)
    if keep == drop:
        return
    for ln in list(data.get("links", {})):
        pts = data["links"][ln]["points"]
        if drop in pts:
            if keep in pts:
                raise EditError(f"{keep} and {drop} are both points of link {ln}: merging "
                                f"them would make it lose a point")
            pts[pts.index(drop)] = keep
    g = data.get("ground", {})
    for k in ("pins", "clamps"):
        if drop in g.get(k, []):
            g[k].remove(drop)
            if keep not in g[k]:
                g[k].append(keep)
    if slider_at(data, drop) is not None and slider_at(data, keep) is not None:
        raise EditError(f"{keep} and {drop} both carry a slider")
    for s in data.get("sliders", []):
        if s.get("point") == drop:
            s["point"] = keep
    for d in data.get("drivers", []):
        for k in ("from", "to", "slider"):
            if d.get(k) == drop:
                d[k] = keep
    for s in data.get("springs", []):
        s["between"] = [keep if n == drop else n for n in s["between"]]
    data["springs"] = [s for s in data.get("springs", []) if s["between"][0] != s["between"][1]]
    for ld in data.get("loads", []):
        if ld.get("point") == drop:
            ld["point"] = keep
    del data["points"][drop]
    _tidy(data)


def split_point(data, name: str) -> list:
    """A point shared by several links: each link after the first gets a point of its
    own at the same place (the pin is cut).  Returns the new points."""
    x, y = _need_point(data, name)
    at = links_at(data, name)
    if len(at) < 2:
        raise EditError(f"point {name} is on {len(at)} link{'s' if len(at) != 1 else ''}: "
                        f"only a point shared by links can be split")
    made = []
    for ln in at[1:]:
        new = _next_name(points(data), letters=True)
        points(data)[new] = [x, y]
        pts = data["links"][ln]["points"]
        pts[pts.index(name)] = new
        made.append(new)
    return made


# -- ground, sliders, springs, loads, drivers -------------------------------------------

def _toggle_ground(data, name: str, key: str, other: str, verb: str) -> bool:
    """Put the point in the ground's ``key`` list ("pins" or "clamps"), taking it out of
    ``other``, or take it out of ``key``; True when it is in ``key`` now."""
    _need_point(data, name)
    g = ground(data)
    held = g.setdefault(key, [])
    if name in held:
        held.remove(name)
        _tidy(data)
        return False
    if name in g.get(other, []):
        g[other].remove(name)
    if slider_at(data, name) is not None:
        raise EditError(f"point {name} is a slider: remove the slider before {verb} it")
    held.append(name)
    return True


def toggle_pin(data, name: str) -> bool:
    """Pin the point to the ground, or take its pin off; True when it is pinned now."""
    return _toggle_ground(data, name, "pins", "clamps", "pinning")


def toggle_clamp(data, name: str) -> bool:
    """Clamp the point to the ground (its links cannot turn there), or unclamp it."""
    return _toggle_ground(data, name, "clamps", "pins", "clamping")


def add_slider(data, name: str, on: str = GROUND, angle: float = 0.0) -> dict:
    """A slider at the point, on the ground or on a link, along ``angle`` degrees
    (from +x on the ground, from the link's direction on a link)."""
    _need_point(data, name)
    if slider_at(data, name) is not None:
        raise EditError(f"point {name} already has a slider")
    if is_fixed(data, name):
        raise EditError(f"point {name} is fixed to the ground: unpin it to make it a slider")
    if not links_at(data, name):
        raise EditError(f"point {name} is on no link: a slider carries a link")
    if on != GROUND:
        if on not in data.get("links", {}):
            raise EditError(f"there is no link {on}")
        if name in data["links"][on]["points"]:
            raise EditError(f"point {name} is a point of link {on}: it cannot slide on it")
    s = {"point": name, "on": on, "angle": float(angle)}
    _list(data, "sliders").append(s)
    return s


def remove_slider(data, name: str) -> None:
    if slider_at(data, name) is None:
        raise EditError(f"point {name} has no slider")
    data["sliders"] = [s for s in data["sliders"] if s.get("point") != name]
    data["drivers"] = [d for d in data.get("drivers", []) if d.get("slider") != name]
    _tidy(data)


def add_spring(data, a: str, b: str, k: float = 100.0) -> dict:
    pa, pb = _need_point(data, a), _need_point(data, b)
    if a == b:
        raise EditError("a spring joins two points: drag from one point to another")
    s = {"between": [a, b], "k": float(k)}
    if math.dist(pa, pb) == 0:
        s["length"] = 1.0
    _list(data, "springs").append(s)
    return s


def add_load(data, name: str, force=(0.0, -1.0)) -> dict:
    _need_point(data, name)
    ld = {"point": name, "force": [float(force[0]), float(force[1])]}
    _list(data, "loads").append(ld)
    return ld


def drawn_angle(data, a: str, b: str) -> float:
    """The direction of the line a -> b as drawn (rad)."""
    (xa, ya), (xb, yb) = _need_point(data, a), _need_point(data, b)
    return math.atan2(yb - ya, xb - xa)


def add_link_driver(data, link: str, speed: str = "2*pi") -> dict:
    """An angle driver turning the link from its drawn direction at ``speed`` rad/s,
    from its ground pin (when it has one) to its next point; relative to the ground."""
    L = data.get("links", {}).get(link)
    if L is None:
        raise EditError(f"there is no link {link}")
    pts = L["points"]
    for d in data.get("drivers", []):
        if "from" in d and {d["from"], d["to"]} <= set(pts):
            raise EditError(f"link {link} already has a driver")
    start = next((p for p in pts if is_fixed(data, p)), pts[0])
    end = next(p for p in pts if p != start)
    theta = drawn_angle(data, start, end)
    d = {"from": start, "to": end, "angle": f"{theta!r} + {speed}*tm"}
    _list(data, "drivers").append(d)
    return d


def add_slider_driver(data, name: str, amplitude: float | None = None) -> dict:
    """A position driver on the slider at the point: a travel of ``amplitude``
    (a tenth of the drawing's size unless given) times sin(2 pi tm)."""
    if slider_at(data, name) is None:
        raise EditError(f"point {name} has no slider: add one before driving it")
    if any(d.get("slider") == name for d in data.get("drivers", [])):
        raise EditError(f"slider {name} already has a driver")
    a = amplitude if amplitude is not None else round(0.1 * size(data), 6) or 0.1
    d = {"slider": name, "position": f"{a!r}*sin(2*pi*tm)"}
    _list(data, "drivers").append(d)
    return d


def size(data) -> float:
    """The drawing's extent (the larger side of the points' box); 1 with none."""
    pts = list(data.get("points", {}).values())
    if len(pts) < 2:
        return 1.0
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return max(max(xs) - min(xs), max(ys) - min(ys)) or 1.0


def delete_item(data, kind: str, index: int) -> None:
    """Remove the index-th slider, driver, spring or load."""
    items = data.get(kind, [])
    if not 0 <= index < len(items):
        raise EditError(f"there is no {kind[:-1]} {index + 1}")
    del items[index]
    _tidy(data)


# -- exact values (the properties panel) -------------------------------------------------

def link_length(data, link: str) -> float:
    a, b = data["links"][link]["points"][:2]
    return math.dist(_need_point(data, a), _need_point(data, b))


def set_link_geometry(data, link: str, length: float | None = None,
                      angle_deg: float | None = None) -> None:
    """Set the distance and direction of a link's first two points: the second moves
    (with the plate's other points, rigidly, when the link is a plate)."""
    pts = data["links"][link]["points"]
    a, b = pts[0], pts[1]
    (xa, ya), (xb, yb) = _need_point(data, a), _need_point(data, b)
    L0, th0 = math.hypot(xb - xa, yb - ya), math.atan2(yb - ya, xb - xa)
    L = L0 if length is None else float(length)
    th = th0 if angle_deg is None else math.radians(float(angle_deg))
    if L <= 0:
        raise EditError(f"link {link}: the length must be positive, got {L:g}")
    scale, turn = (L / L0 if L0 else 1.0), th - th0
    c, s = math.cos(turn), math.sin(turn)
    for p in pts[1:]:
        x, y = _need_point(data, p)
        dx, dy = (x - xa), (y - ya)
        if p != b:           # the plate's other points keep their place on the link
            scale_p = 1.0
        else:
            scale_p = scale
        data["points"][p] = [xa + scale_p * (c * dx - s * dy), ya + scale_p * (s * dx + c * dy)]
