"""The code sections of a built mechanism: drivers, loads and springs in the DAMES
language (docs/mechanism.md, "Expressions").

A mechanism file's expressions read the state by name: ``x(C)``, ``y(C)``, ``vx(C)``,
``vy(C)`` of a point, ``angle(crank)`` and ``omega(crank)`` of a link (the direction of
its first-to-second point line), ``travel(C)`` and ``speed(C)`` of a slider, and
``tm``.  Each name becomes the DAMES expression of that quantity in ``ti``/``tiv``
(a point's position is the sum of its path's element vectors), so the sections are
ordinary thesis sections that every analysis, the checks and the derivation read.

* ``#uscons``: ``tc(i) = angle - (current angle)`` per angle driver, ``tc(i) =
  position - travel`` per position driver (their derivatives are derived by sympy);
* ``#usload``: point loads, springs (a force along the line between their points:
  ``k (l - l0) + c dl/dt``, tension pulling the points together) and torque drivers
  (a moment on the driven link's rotation, its opposite on the reference link's),
  each resolved on the freedom axes at its point; a load on a point held by the
  ground acts on the ground and is left out;
* ``#drive``: ``fpc(k)``, the generalized force of a force driver on its slider's
  travel (a primary coordinate), 0 for the other primaries.
"""
from __future__ import annotations

import math
import re

from ..errors import LanguageError
from ..lang import compile_section
from .build import GROUND, DriverLoad

#: a named quantity of an expression: x(C), angle(crank) ...
_FUNC = re.compile(r"\b(vx|vy|x|y|angle|omega|travel|speed)\s*\(\s*([A-Za-z_][A-Za-z0-9_.]*)"
                   r"\s*\)")

_RESTRAINED = "restrained"


def _num(v: float) -> str:
    return repr(float(v))


def _signed(k: int) -> str:
    return f"+ti({k})" if k > 0 else f"-ti({-k})"


class _Expressions:
    """The DAMES text of the named quantities of a built mechanism."""

    def __init__(self, b, model):
        self.b, self.model = b, model
        self.jn = {name: n for n, name in enumerate(b.joints, 1)}

    def _length(self, e) -> tuple:
        """(L text, dL/dt text or None)."""
        if e.ivl == 0:
            return _num(e.cl), None
        k = e.ivl
        return f"({_num(e.cl)}{_signed(k)})", (f"tiv({k})" if k > 0 else f"(-tiv({-k}))")

    def _angle(self, e) -> tuple:
        a = math.radians(e.alc)
        if e.ialv == 0:
            return _num(a), None
        k = e.ialv
        return f"({_num(a)}{_signed(k)})", (f"tiv({k})" if k > 0 else f"(-tiv({-k}))")

    def point(self, name, what) -> str:
        """x, y, vx or vy of a joint, from its path."""
        joint = self.model.joints[self.jn[name] - 1]
        terms = []
        for signed in joint.path:
            e = self.model.elements[abs(signed) - 1]
            s = "+" if signed > 0 else "-"
            L, Ld = self._length(e)
            th, thd = self._angle(e)
            c, sn = (f"cos({th})", f"sin({th})") if what in ("x", "vx") else \
                (f"sin({th})", f"cos({th})")
            if what in ("x", "y"):
                terms.append(f"{s}{L}*{c}")
                continue
            parts = []
            if Ld is not None:
                parts.append(f"{Ld}*{c}")
            if thd is not None:    # d/dt (L cos th) = -L sin th th'; (L sin th)' = L cos th th'
                parts.append(f"{'-' if what == 'vx' else '+'}{L}*{sn}*{thd}")
            if parts:
                terms.append(f"{s}({' '.join(parts)})")
        return "(" + (" ".join(terms) if terms else "0") + ")"

    def link(self, name, rate=False) -> str:
        if name == GROUND:
            return "0"
        k = self.b.coord.get(name)
        if k:
            return f"tiv({k})" if rate else f"ti({k})"
        if rate:
            return "0"
        L = self.b.d.links[name]
        p = self.b.pos
        return _num(math.atan2(p[L.points[1]][1] - p[L.points[0]][1],
                               p[L.points[1]][0] - p[L.points[0]][0]))

    def substitute(self, text: str, path: tuple) -> str:
        """``text`` with the named quantities replaced; an unknown name is a problem."""
        d = self.b.d

        def one(m):
            f, name = m.group(1), m.group(2)
            if f in ("x", "y", "vx", "vy"):
                if name not in self.jn:
                    self.b.fail(path, f"{f}({name}): unknown point '{name}'")
                    return "0"
                return self.point(name, f)
            if f in ("angle", "omega"):
                if name != GROUND and name not in d.links:
                    self.b.fail(path, f"{f}({name}): unknown link '{name}'")
                    return "0"
                return f"({self.link(name, f == 'omega')})"
            k = self.b.coord.get(("travel", name))
            if k is None:
                self.b.fail(path, f"{f}({name}): '{name}' is no slider")
                return "0"
            return f"{'tiv' if f == 'speed' else 'ti'}({k})"

        return _FUNC.sub(one, text)


def _checked(b, text, section, path, M, npc) -> None:
    """Compile one expression alone so that its error names its key."""
    try:
        compile_section(text, section, M, npc)
    except LanguageError as exc:
        b.fail(path, f"{exc.message}")


def code_sections(b, model):
    """(CodeSections, [DriverLoad per driver]) of a built mechanism."""
    from ..model import CodeSections
    d = b.d
    ex = _Expressions(b, model)
    M, npc = model.char.nco, model.char.npc
    jn = ex.jn
    cons, loads, drivers = [], [], []

    def expr(text, path):
        out = ex.substitute(text, path)
        _checked(b, f"usl(1) = {out}\nreturn", "usload", path, M, npc)
        return f"({out})"

    # #uscons: one tc per kinematic driver
    for i, x in enumerate(d.drivers):
        if not x.kinematic:
            continue
        path = ("drivers", i, x.kind)
        value = expr(x.expression, path)
        if x.kind == "angle":
            off = _line_offset(b, x.link, x.start, x.end)
            current = f"{ex.link(x.link)}{'+' if off >= 0 else '-'}{_num(abs(off))}"
            if x.relative_to not in (None, GROUND):
                current += f"-{ex.link(x.relative_to)}"
            cons.append(f"tc({len(cons) + 1}) = {value} - ({current})")
        else:
            cons.append(f"tc({len(cons) + 1}) = {value} - ti({b.coord[('travel', x.slider)]})")

    # #usload: loads, springs, torques
    def force_at(point, fx, fy, path):
        """usl lines of a global force (fx, fy texts) at a point: on its freedom axes."""
        j = jn[point]
        e, end = _first_end(model, j)
        if e is None:
            return
        N = e.N[:3] if end == 0 else e.N[3:]
        gamma, k = (e.gic, e.igiv) if end == 0 else (e.gtc, e.igtv)
        g = f"({_num(math.radians(gamma))}{_signed(k) if k else ''})"
        restrained = b.restrained
        if k == 0 and gamma == 0.0:
            comps = ((N[1], fx), (N[2], fy))
        else:
            comps = ((N[1], f"({fx})*cos({g})+({fy})*sin({g})"),
                     (N[2], f"-({fx})*sin({g})+({fy})*cos({g})"))
        slider = d.slider_at(point)
        for axis, (n, text) in enumerate(comps):
            if n != restrained:
                loads.append((n, text))
            elif not (slider is not None and slider.on == GROUND and axis == 1):
                # (the normal of a ground slot: the ground takes it)
                b.fail(path, f"a load at {point} along its slot, which its position driver "
                             f"holds: DAMES cannot pass it to the driver; put the load on "
                             f"another point of the link")

    for i, ld in enumerate(d.loads):
        path = ("loads", i, "force")
        if ld.point in b.grounded:
            continue
        fx, fy = (expr(c, path) for c in ld.force)
        force_at(ld.point, fx, fy, path)
    for i, sp in enumerate(d.springs):
        path = ("springs", i)
        p, q = sp.between
        if p in b.grounded and q in b.grounded:
            continue
        dx = f"({ex.point(q, 'x')}-{ex.point(p, 'x')})"
        dy = f"({ex.point(q, 'y')}-{ex.point(p, 'y')})"
        length = f"sqrt({dx}*{dx}+{dy}*{dy})"
        free = sp.length if sp.length is not None else math.dist(b.pos[p], b.pos[q])
        f = f"{_num(sp.k)}*({length}-{_num(free)})"
        if sp.c:
            dvx = f"({ex.point(q, 'vx')}-{ex.point(p, 'vx')})"
            dvy = f"({ex.point(q, 'vy')}-{ex.point(p, 'vy')})"
            f += f"+{_num(sp.c)}*({dx}*{dvx}+{dy}*{dvy})/{length}"
        ux, uy = f"{dx}/{length}", f"{dy}/{length}"
        for point, s in ((p, ""), (q, "-")):
            if point not in b.grounded:
                force_at(point, f"{s}({f})*{ux}", f"{s}({f})*{uy}", path)
    for i, x in enumerate(d.drivers):
        if x.kind != "torque":
            continue
        path = ("drivers", i, "torque")
        T = expr(x.expression, path)
        loads.append((_rotation_of(b, model, x.link), T))
        if x.relative_to not in (None, GROUND):
            loads.append((_rotation_of(b, model, x.relative_to), f"-{T}"))

    # #drive: fpc per primary
    prim_of = {p.k: i for i, p in enumerate(model.primaries, 1)}
    fpc = {i: "0" for i in prim_of.values()}
    for i, x in enumerate(d.drivers):
        if x.kind == "force":
            k = b.coord[("travel", x.slider)]
            fpc[prim_of[k]] = expr(x.expression, ("drivers", i, "force"))

    # what each driver's load is read from
    for i, x in enumerate(d.drivers):
        drivers.append(_driver_load(b, model, i, x, ex))

    code = CodeSections(
        uscons="\n".join([f"ntc={len(cons)}", "nsc=0"] + cons + ["return"]),
        usload="\n".join(_summed(loads) + ["return"]),
        drive="\n".join([f"fpc({i})={fpc[i]}" for i in sorted(fpc)] + ["return"]))
    return code, drivers


def _summed(loads) -> list:
    """One usl(n) per freedom: the sum of the loads on it."""
    by = {}
    for n, text in loads:
        by.setdefault(n, []).append(text)
    return [f"usl({n})=" + "+".join(texts) for n, texts in sorted(by.items())]


def _line_offset(b, link, start, end) -> float:
    """The drawn angle of the line start -> end minus the link's direction (radians)."""
    p = b.pos
    L = b.d.links[link]
    a = math.atan2(p[end][1] - p[start][1], p[end][0] - p[start][0])
    ref = math.atan2(p[L.points[1]][1] - p[L.points[0]][1],
                     p[L.points[1]][0] - p[L.points[0]][0])
    return math.remainder(a - ref, 2 * math.pi)


def _first_end(model, jn):
    """(element, 0 initial | 1 terminal) of the first non-virtual element end at a joint."""
    for e in model.elements:
        if e.is_virtual:
            continue
        if e.nii == jn:
            return e, 0
        if e.nti == jn:
            return e, 1
    return None, None


def _rotation_of(b, model, link) -> int:
    """A rotation freedom number of a link's elements (not the restrained one)."""
    for i, e in enumerate(b.elements):
        if e["body"] != link or e["virtual"]:
            continue
        for n in (model.elements[i].N[0], model.elements[i].N[3]):
            if n != b.restrained:
                return n
    b.fail(("drivers",), f"link {link} has no free rotation to apply a torque on")
    return 1


def _driver_load(b, model, i, x, ex) -> DriverLoad:
    if x.kind in ("torque", "force"):
        what = f"{x.link} torque" if x.kind == "torque" else f"{x.slider} force"
        text = ex.substitute(x.expression, ("drivers", i, x.kind))
        return DriverLoad(what, "moment" if x.kind == "torque" else "force", "given",
                          expression=text)
    if x.kind == "angle":
        at = next(p for p in b.d.links[x.link].points
                  if (x.relative_to in (None, GROUND) and p in b.d.pins) or
                  (x.relative_to not in (None, GROUND) and p in b.d.links[x.relative_to].points))
        slots = tuple((k, 0 if e["a"] == at else 3) for k, e in enumerate(b.elements)
                      if e["body"] == x.link and not e["virtual"] and at in (e["a"], e["b"]))
        how = "reaction" if x.relative_to in (None, GROUND) else "elements"
        return DriverLoad(f"{x.link} torque", "moment", how, slots=slots[:1] if how ==
                          "reaction" else slots, sign=1.0)
    s = b.d.slider_at(x.slider)
    if s.on == GROUND:
        k = next(k for k, e in enumerate(b.elements)
                 if not e["virtual"] and x.slider in (e["a"], e["b"]))
        e = b.elements[k]
        return DriverLoad(f"{x.slider} force", "force", "reaction",
                          slots=((k, 1 if e["a"] == x.slider else 4),))
    k = b.slot_element[x.slider]
    return DriverLoad(f"{x.slider} force", "force", "elements", slots=((k, 4),), sign=-1.0)
