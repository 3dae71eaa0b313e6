"""Reader of the mechanism expressions of Pyslvs and PMKS.

An expression such as ``M[J[R, P[0, 0], L[ground, L1]], J[RP, A[0], P[3, 0], L[ground,
L2]], ...]`` lists the joints of a planar linkage, each with its type, drawn position and
the links it belongs to.  ``parse`` reads it into ``PyslvsJoint`` records (the grammar of
pyslvs ``expression_parser.py``, read by a small recursive-descent parser so that every
error names its line and column); ``to_description`` turns them into the mechanism
description the builder reads (the keys of a mechanism TOML file).  docs/pyslvs.md says
what is read, how names map and what is not supported.

Grammar (white space and comments between any two tokens; ``M[``, ``J[``, ``A[``,
``P[``, ``L[`` and ``color[`` are single tokens, as in pyslvs)::

    mechanism: "M[" joint ("," joint)* ","? "]"          (at least one joint)
    joint:     "J[" type ("," angle)? ("," color)? "," point "," link "]"
    type:      "RP" | "R" | "P"          angle: "A[" number "]"   (degrees)
    point:     "P[" number "," number "]"
    link:      "L[" name ("," name)* ","? "]"              (at least one name)
    color:     "color[" ( "(" int "," int "," int ")" | colorname ) "]"
    comment:   "#" to the end of the line, or "#[" ... "#]" (then to the end of that line)

The angle and the colour may come in either order (pyslvs writes the angle first).
"""
from __future__ import annotations

import bisect
import math
import re
from dataclasses import dataclass

from dames_core.errors import FileFormatError

GROUND = "ground"   # the frame's link name in Pyslvs; never a link of the description

_NUMBER = re.compile(r"[+-]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][+-]?\d+)?\Z")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_COLOR_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_-]*")   # pyslvs colours: 'dark-red', ...
_INT = re.compile(r"\d+")
# What an error shows as "got": a word (name or number-like run) or else one character.
_WORD = re.compile(r"[A-Za-z0-9_.+-]+")
# The run of characters a number is read from: up to a separator, so that '1.2.3' or
# '12abc' is reported whole as not a number.
_NUMBER_RUN = re.compile(r"[^\s,\[\]()#]+")


class PyslvsError(FileFormatError, ValueError):
    """A Pyslvs expression that cannot be read, or that DAMES cannot build.

    ``line`` and ``column`` are 1-based (the column counts characters); the text reads
    ``"line L, column C: <what>"``.  It is a ``FileFormatError`` (exit code 1 like any
    unreadable input) and, for callers that expect it, a ``ValueError``."""

    def __init__(self, line: int, column: int, what: str):
        super().__init__(what, line=line, column=column)
        self.what = what
        self.args = (f"line {line}, column {column}: {what}",)

    def __str__(self) -> str:
        return self.args[0]


@dataclass(frozen=True)
class PyslvsJoint:
    name: str               # "J0", "J1", ... in expression order
    type: str               # "R", "P" or "RP"
    angle: float | None     # degrees, absolute from +x (P, RP); None for R
    x: float
    y: float
    links: tuple[str, ...]  # as written, in order; for P/RP the first carries the slot
    column: int             # 1-based column of the joint's "J[" in its line
    line: int               # 1-based line in the text


class _Reader:
    """A cursor over the text: skips white space and comments, reads tokens, and raises
    PyslvsError at the current position."""

    def __init__(self, text: str):
        self.text = text
        self.pos = 0
        self._line_starts = [0] + [m.end() for m in re.finditer(r"\n", text)]

    # -- positions and errors ---------------------------------------------------------
    def where(self, pos: int) -> tuple[int, int]:
        i = bisect.bisect_right(self._line_starts, pos) - 1
        return i + 1, pos - self._line_starts[i] + 1

    def error(self, what: str, pos: int | None = None) -> PyslvsError:
        line, column = self.where(self.pos if pos is None else pos)
        return PyslvsError(line, column, what)

    def got(self) -> str:
        """What stands at the cursor, for "expected ..., got ..." messages."""
        if self.pos >= len(self.text):
            return "the end of the text"
        m = _WORD.match(self.text, self.pos)
        word = m.group() if m else self.text[self.pos]
        if len(word) > 20:
            word = word[:20] + "..."
        return repr(word)

    def expected(self, what: str) -> PyslvsError:
        return self.error(f"expected {what}, got {self.got()}")

    # -- tokens -----------------------------------------------------------------------
    def skip(self) -> None:
        """Skip white space and comments."""
        text, n = self.text, len(self.text)
        while self.pos < n:
            c = text[self.pos]
            if c.isspace():
                self.pos += 1
            elif c == "#":
                end = -1
                if text.startswith("#[", self.pos):
                    end = text.find("#]", self.pos + 2)
                    end = -1 if end < 0 else end + 2
                start = self.pos if end < 0 else end
                nl = text.find("\n", start)
                self.pos = n if nl < 0 else nl
            else:
                return

    def at(self, literal: str) -> bool:
        self.skip()
        return self.text.startswith(literal, self.pos)

    def take(self, literal: str) -> bool:
        if self.at(literal):
            self.pos += len(literal)
            return True
        return False

    def need(self, literal: str, what: str) -> int:
        """Read ``literal`` or raise "expected <what>"; returns its position."""
        if not self.at(literal):
            raise self.expected(what)
        start = self.pos
        self.pos += len(literal)
        return start

    def name(self, pattern: re.Pattern, what: str) -> tuple[str, int]:
        self.skip()
        m = pattern.match(self.text, self.pos)
        if not m:
            raise self.expected(what)
        self.pos = m.end()
        return m.group(), m.start()

    def number(self, what: str) -> float:
        self.skip()
        m = _NUMBER_RUN.match(self.text, self.pos)
        if not m:
            raise self.expected(what)
        word = m.group()
        if not _NUMBER.match(word):
            raise self.error(f"{word!r} is not a number (expected {what})")
        value = float(word)
        if not math.isfinite(value):
            raise self.error(f"{word!r} is out of range (expected {what})")
        self.pos = m.end()
        return value


def parse(text: str) -> list[PyslvsJoint]:
    """The joints of a Pyslvs mechanism expression, named J0, J1, ... in order.

    Raises PyslvsError (line, column, what was expected) for anything else, including
    an empty mechanism, an R joint with an angle, a P/RP joint without one, a second
    angle or colour, an empty or repeated link list entry, and text after the end."""
    if not isinstance(text, str):
        raise PyslvsError(1, 1, f"the expression must be text, not {type(text).__name__}")
    r = _Reader(text)
    r.need("M[", "'M[' to start the mechanism")
    joints: list[PyslvsJoint] = []
    while True:
        if r.at("]"):
            if not joints:
                raise r.expected("a joint 'J[' (the mechanism has no joints)")
            break
        joints.append(_joint(r, f"J{len(joints)}"))
        if not r.take(","):
            if not r.at("]"):
                raise r.expected(f"',' or ']' after joint {joints[-1].name}")
            break
    r.need("]", "']'")
    r.skip()
    if r.pos < len(text):
        raise r.expected("the end of the text after the mechanism's closing ']'")
    return joints


def _joint(r: _Reader, name: str) -> PyslvsJoint:
    start = r.need("J[", "a joint 'J['" if name == "J0" else "a joint 'J[' or ']'")
    line, column = r.where(start)
    kind, kind_pos = r.name(_NAME, f"the type of joint {name}: 'R', 'P' or 'RP'")
    if kind not in ("R", "P", "RP"):
        raise r.error(f"joint {name} has an unknown type {kind!r}: expected 'R', 'P' or "
                      "'RP'", kind_pos)
    angle: float | None = None
    color_pos: int | None = None
    last = "type"
    while True:
        r.need(",", f"',' after the {last} of joint {name}")
        if r.at("A["):
            if angle is not None:
                raise r.error(f"joint {name} has a second angle")
            if kind == "R":
                raise r.error(f"joint {name} is an R joint: an angle A[...] belongs to P "
                              "and RP joints only")
            r.need("A[", "'A['")
            angle = r.number(f"the slot angle of joint {name} in degrees")
            r.need("]", f"']' after the angle of joint {name}")
            last = "angle"
        elif r.at("color["):
            if color_pos is not None:
                line_c, col_c = r.where(color_pos)
                raise r.error(f"joint {name} has a second color (the first is at line "
                              f"{line_c}, column {col_c})")
            color_pos = r.need("color[", "'color['")
            _color(r, name)
            last = "color"
        else:
            break
    needs_angle = kind != "R" and angle is None
    if not r.at("P["):
        options = (["'A['"] if needs_angle else []) + (
            ["'color['"] if color_pos is None else []) + ["'P['"]
        listed = ", ".join(options[:-1]) + " or " + options[-1] if len(options) > 1 \
            else options[0]
        raise r.expected(f"{listed} in joint {name}")
    if needs_angle:
        article = "an" if kind == "RP" else "a"
        raise r.error(f"joint {name} is {article} {kind} joint and needs its slot angle "
                      "'A[degrees]' before the point", kind_pos)
    r.need("P[", "'P['")
    x = r.number(f"the x coordinate of joint {name}")
    r.need(",", f"',' after the x coordinate of joint {name}")
    y = r.number(f"the y coordinate of joint {name}")
    r.need("]", f"']' after the y coordinate of joint {name}")
    r.need(",", f"',' after the point of joint {name}")
    r.need("L[", f"'L[' (the links of joint {name})")
    links: list[str] = []
    while True:
        if r.at("]"):
            if not links:
                raise r.expected(f"a link name (joint {name} has no links)")
            break
        link, link_pos = r.name(_NAME, f"a link name in joint {name}")
        if link in links:
            raise r.error(f"link {link!r} is listed twice in joint {name}", link_pos)
        links.append(link)
        if not r.take(","):
            if not r.at("]"):
                raise r.expected(f"',' or ']' after link {link!r} of joint {name}")
            break
    r.need("]", "']'")
    r.need("]", f"']' to close joint {name}")
    return PyslvsJoint(name, kind, angle, x, y, tuple(links), column, line)


def _color(r: _Reader, name: str) -> None:
    """A colour: read and checked, not kept (DAMES draws its own colours)."""
    if r.take("("):
        for i in range(3):
            if i:
                r.need(",", f"',' between the red, green and blue of joint {name}'s color")
            value, pos = r.name(_INT, f"an integer 0..255 in the color of joint {name}")
            if int(value) > 255:
                raise r.error(f"the color of joint {name} has {value}: red, green and blue "
                              "go from 0 to 255", pos)
        r.need(")", f"')' after the blue of joint {name}'s color")
    else:
        r.name(_COLOR_NAME, f"a color name or '(r, g, b)' for joint {name}")
    r.need("]", f"']' after the color of joint {name}")


# -- the description -------------------------------------------------------------------
def _error_at(joint: PyslvsJoint, what: str) -> PyslvsError:
    return PyslvsError(joint.line, joint.column, what)


def _normalised(degrees: float) -> float:
    """The angle in (-180, 180]."""
    a = math.fmod(degrees, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    return a


def to_description(joints) -> dict:
    """The mechanism description (plain dicts, the keys of a mechanism TOML file).

    ``points``: every joint's drawn position.  ``ground.pins``: the joints fixed to the
    frame (an R joint listing ``ground``, or a slider whose block is attached to
    ``ground``); ``clamps`` is empty (Pyslvs has none).  ``links``: every link but
    ``ground``, in order of first mention, with the joints fixed in it in expression
    order; an RP joint is fixed in its attached links, not in its slot link.
    ``sliders``: one per RP joint, ``on`` its slot link, ``angle`` the slot's angle in
    degrees, absolute for a slot on ground, else measured from the slot link's line from
    its first to its second point as drawn, in (-180, 180].

    Raises PyslvsError at the joint concerned for a P joint, a slider with no link
    attached, a slot on a link without two distinct points, and a link of one point
    that carries no slot."""
    joints = list(joints)
    points = {j.name: [j.x, j.y] for j in joints}
    pins: list[str] = []
    links: dict[str, dict] = {}
    first_joint: dict[str, PyslvsJoint] = {}   # a link's first joint, for its errors
    slots: list[PyslvsJoint] = []
    for j in joints:
        for link in j.links:
            if link != GROUND:
                links.setdefault(link, {"points": []})
                first_joint.setdefault(link, j)
        if j.type == "P":
            raise _error_at(j, f"joint {j.name} is a P joint (a slider that keeps its "
                               "angle); DAMES builds RP sliders and pins only: write RP if "
                               "the attached link may turn")
        if j.type == "RP":
            if len(j.links) < 2:
                raise _error_at(j, f"joint {j.name} is a slider on {j.links[0]!r} with no "
                                   "link attached: list the attached link(s) after the "
                                   "slot link")
            slots.append(j)
            fixed_in = j.links[1:]
        else:
            fixed_in = j.links
        for link in fixed_in:
            if link == GROUND:
                pins.append(j.name)
            else:
                links[link]["points"].append(j.name)
    slotted = {j.links[0] for j in slots}
    for link, body in links.items():
        if len(body["points"]) == 1 and link not in slotted:
            raise _error_at(first_joint[link],
                            f"link {link} has the single point {body['points'][0]} and no "
                            "slider: it makes no rigid body (a tracer point needs a link "
                            "of two or more points)")
    sliders = []
    for j in slots:
        on = j.links[0]
        if on == GROUND:
            angle = j.angle
        else:
            line = links[on]["points"]
            if len(line) < 2:
                has = f"only the point {line[0]}" if line else "no point"
                raise _error_at(j, f"joint {j.name} slides on link {on}, which has {has} "
                                   "of its own: the slot's angle is measured from the line "
                                   "of the link's first two points")
            (x1, y1), (x2, y2) = points[line[0]], points[line[1]]
            if x1 == x2 and y1 == y2:
                raise _error_at(j, f"joint {j.name} slides on link {on}, whose first two "
                                   f"points {line[0]} and {line[1]} coincide: the slot's "
                                   "angle has no line to be measured from")
            angle = _normalised(j.angle - math.degrees(math.atan2(y2 - y1, x2 - x1)))
        sliders.append({"point": j.name, "on": on, "angle": angle})
    return {"points": points,
            "ground": {"pins": pins, "clamps": []},
            "links": links,
            "sliders": sliders}


def explicit(data: dict) -> dict:
    """``data`` with a ``pyslvs`` expression written out as [points], [ground], the
    links' points and [[sliders]] (a copy; data without one is returned copied)."""
    import copy

    data = copy.deepcopy(data)
    text = data.pop("pyslvs", None)
    if text is None:
        return data
    desc = to_description(parse(text))
    own = data.get("links", {})
    links = {n: {**L, **own.get(n, {})} for n, L in desc["links"].items()}
    ground = {k: v for k, v in desc["ground"].items() if v}
    out = dict(data)
    out.update(points=desc["points"], ground=ground, links=links)
    if desc["sliders"]:
        out["sliders"] = desc["sliders"]
    return out
