"""From a mechanism description to the thesis's model (docs/mechanism.md, "What DAMES
derives").

:func:`build` turns a checked :class:`~.description.Description` into a
:class:`~dames_core.model.Model` whose records are the thesis's (coordinates, elements,
loops, joint paths, freedom numbers and axes, masses, primaries, the code sections),
so every analysis, file and view works on it unchanged, plus a :class:`Mechanism`
that names what the records number (points, coordinates, drivers).

The derivation, in order:

* joints: the base origin (a ground point at (0, 0), else an added ``origin``), every
  point, then the points DAMES adds (``C.slot`` anchors, ``crank.com`` centres of mass);
* coordinates: the direction of each link's first-to-second point line (a clamped
  link has none), then each slider's travel from its drawn position;
* elements: each link a star from its first point (a plate's other points ride on its
  coordinate at the drawn offsets), an arm to its centre of mass, each slot (a moving
  link's line through the slider, of length ``D + travel``), and the ground's virtual
  elements from the origin;
* loops and joint paths from a spanning tree of the joint graph (breadth first from
  the origin): each element off the tree closes one loop;
* freedom numbers: a body's element ends at a joint are welded; bodies pinned at a
  joint share its translations; a slider's ends take axes along its slot, share the
  normal and (driven) the along-slot translation; the ground, clamps and motors hold
  theirs (:class:`_Freedoms`).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from ..errors import Problem
from ..geometry import Geometry
from ..model import (Characteristic, Element, Joint, Loop, Model,
                     PrimaryCoordinate, Settings)
from .description import GROUND, Description, MechanismFileError

DEG = 180.0 / math.pi
#: a rigid link's stiffness: EA and EI this many times the stiffest elastic link's
#: (or, with none elastic, RIGID_EA and RIGID_EA (size/10)^2); the forces of a
#: statically determinate structure do not depend on it, its deflections are then ~0
RIGID_FACTOR = 1e6
RIGID_EA = 1e12


@dataclass(frozen=True)
class DriverLoad:
    """How a driver's load is read from a run's results (:mod:`.annotate`).

    ``how``: 'reaction' (the support's load at ``key`` = (joint number, kind, axes));
    'elements' (``sign`` times the sum of the element loads at ``slots`` = ((element
    index, slot), ...)) for an actuator between two bodies, the load on the driven side
    (+1: a motor's torque on the driven link's elements; -1: a slot actuator's force on
    the slider point, the opposite of its load on the slotted link); 'given'
    (the driver's own expression, ``expression`` in the DAMES language)."""

    label: str
    unit: str                 # 'moment' or 'force'
    how: str
    key: tuple = ()
    slots: tuple = ()
    sign: float = 1.0
    expression: str = ""


@dataclass(frozen=True)
class Mechanism:
    """What a model built from a mechanism description knows of its names."""

    data: dict                 # the description's plain data: the source of truth
    joint_names: tuple         # per joint record, in order
    coordinate_names: tuple    # per coordinate 1..M
    element_names: tuple       # per element record ('crank', 'crank.com', 'ground', ...)
    drivers: tuple             # DriverLoad per [[drivers]], in the file's order
    dof: int
    explanation: str           # the Grubler count, in words


class _Fail:
    def __init__(self, desc: Description):
        self.desc, self.problems = desc, []

    def __call__(self, path, message, at=()):
        """A problem of the key ``path``; its line is the first of the paths ``at`` (the
        links or drivers it names) that the file has, else ``path``'s: a whole-mechanism
        problem still points the user at a line."""
        key = ".".join(str(p) if not isinstance(p, int) else f"[{p}]" for p in path)
        line = next((n for n in (self.desc.line(*a) for a in (*at, path)) if n is not None),
                    None)
        self.problems.append(Problem("mechanism", None, key.replace(".[", "[") or None,
                                    message, line=line))

    def near_drivers(self) -> tuple:
        """Where "add/remove a driver" points: the last [[drivers]], else the analysis
        kind, else the last link."""
        d = self.desc
        return ((("drivers", len(d.drivers) - 1),) if d.drivers else ()) + (
            ("analysis", "kind"),) + tuple(("links", n) for n in reversed(list(d.links)))


# -- the geometry of the description ----------------------------------------------------------

def _angle(a, b) -> float:
    return math.atan2(b[1] - a[1], b[0] - a[0])


def _deg(rad: float) -> float:
    """Degrees in (-180, 180], rounded off the noise of atan2."""
    d = round(math.degrees(math.remainder(rad, 2 * math.pi)), 12)
    return 180.0 if d == -180.0 else d + 0.0


class _Builder:
    def __init__(self, desc: Description):
        self.d = desc
        self.fail = _Fail(desc)
        P = desc.points
        xs = [p[0] for p in P.values()]
        ys = [p[1] for p in P.values()]
        self.size = max(max(xs) - min(xs), max(ys) - min(ys), 1e-12)
        self.tol = 1e-9 * max(self.size, max(abs(v) for v in xs + ys))
        self.pos = dict(P)
        self.grounded = set(desc.pins) | set(desc.clamps)
        self.clamped = {L.name for L in desc.links.values()
                        if any(p in desc.clamps for p in L.points)}
        # joints: name -> number; elements: dicts in creation order
        self.joints: list[str] = []
        self.elements: list[dict] = []

    # -- joints and coordinates ---------------------------------------------------------------
    def joint(self, name, xy=None) -> str:
        if name not in self.joints:
            self.joints.append(name)
            if xy is not None:
                self.pos[name] = xy
        return name

    def coordinates(self):
        d = self.d
        self.coord, self.coord_names, self.start = {}, [], []
        for L in d.links.values():
            if L.name in self.clamped:
                continue
            self.coord[L.name] = len(self.coord_names) + 1
            self.coord_names.append(f"{L.name}.angle")
            self.start.append(_angle(self.pos[L.points[0]], self.pos[L.points[1]]))
        for s in d.sliders:
            self.coord[("travel", s.point)] = len(self.coord_names) + 1
            self.coord_names.append(f"{s.point}.travel")
            self.start.append(0.0)

    def direction(self, link) -> tuple:
        """(constant radians, coordinate number) of a link's direction (ground: 0, 0)."""
        if link == GROUND:
            return 0.0, 0
        L = self.d.links[link]
        drawn = _angle(self.pos[L.points[0]], self.pos[L.points[1]])
        k = self.coord.get(link, 0)
        return (0.0, k) if k else (drawn, 0)

    # -- elements ------------------------------------------------------------------------------
    def element(self, a, b, body, *, angle_of=None, length=None, travel=0, virtual=False,
                name=None, rigid=False):
        """An element from joint a to b on ``body`` ('ground' or a link): its direction
        rides ``angle_of``'s coordinate at the drawn offset; ``length``: its constant
        length (default the drawn distance), ``travel``: a coordinate added to it."""
        pa, pb = self.pos[a], self.pos[b]
        L = math.dist(pa, pb) if length is None else length
        theta = _angle(pa, pb)
        base, k = self.direction(angle_of) if angle_of is not None else (0.0, 0)
        if k:    # rides the link's coordinate at the drawn offset from its direction
            L0 = self.d.links[angle_of]
            alc, ialv = _deg(theta - _angle(self.pos[L0.points[0]], self.pos[L0.points[1]])), k
        else:
            alc, ialv = _deg(theta), 0
        self.elements.append(dict(a=a, b=b, body=body, cl=L, ivl=travel, alc=alc,
                                  ialv=ialv, virtual=virtual, rigid=rigid,
                                  name=name or body))
        return len(self.elements) - 1

    def derive_elements(self):
        d = self.d
        origin = next((p for p in list(d.pins) + list(d.clamps)
                       if math.hypot(*self.pos[p]) <= self.tol), None)
        self.origin = self.joint(origin or "origin", (0.0, 0.0))
        for name in d.points:
            self.joint(name)
        # links: stars from their first point
        for L in d.links.values():
            hub = L.points[0]
            for p in L.points[1:]:
                self.element(hub, p, L.name, angle_of=L.name)
        # centres of mass
        self.com_joint = {}
        for L in d.links.values():
            if L.mass <= 0 and L.inertia <= 0:
                continue
            com = L.com if L.com is not None else tuple(
                np.mean([self.pos[p] for p in L.points], axis=0).tolist())
            j = self.joint(f"{L.name}.com", tuple(float(c) for c in com))
            root = L.points[0] if math.dist(self.pos[L.points[0]], com) > self.tol \
                else L.points[1]
            self.element(root, j, L.name, angle_of=L.name, name=f"{L.name}.com", rigid=True)
            self.com_joint[L.name] = j
        # slots: each slot's line through its slider, from an anchor on it
        self.slot_element = {}
        for s in d.sliders:
            base, km = self.direction(s.on)
            if s.on == GROUND:
                root, body = self.origin, GROUND
                rel = math.radians(s.angle)
            else:
                M = d.links[s.on]
                root, body = M.points[0], M.name
                rel = math.radians(s.angle)
            slot = rel + (base if s.on == GROUND or not km else
                          _angle(self.pos[M.points[0]], self.pos[M.points[1]]))
            anchor_xy, length, back = self.slot_anchor(self.pos[root], self.pos[s.point], slot)
            virtual = s.on == GROUND
            if anchor_xy is None:
                anchor = root
            else:
                anchor = self.joint(f"{s.point}.slot", anchor_xy)
                self.element(root, anchor, body, angle_of=None if virtual else body,
                             virtual=virtual, rigid=True, name=f"{s.point}.slot")
            k = self.coord[("travel", s.point)]
            i = self.element(anchor, s.point, body, angle_of=None if virtual else body,
                             length=length, travel=-k if back else k, virtual=virtual,
                             name=f"{s.point}.slot")
            # its direction exactly the slot's (not atan2 of the drawn points)
            e = self.elements[i]
            e["alc"] = _deg(rel + (base if not km else 0.0) + (math.pi if back else 0.0))
            e["ialv"] = km
            if not virtual:
                self.slot_element[s.point] = i
        # the ground: virtual elements from the origin to its points
        for p in list(d.pins) + list(d.clamps):
            if p != self.origin:
                self.element(self.origin, p, GROUND, virtual=True)

    def slot_anchor(self, root, c0, slot):
        """(anchor (x, y) or None for ``root`` itself, the slot element's length at the
        drawing, whether it runs against the slot's direction): the anchor is the foot of
        the perpendicular from ``root`` on the slot's line, or, when the slider is drawn
        there, a point twice the drawing's size before it (a line element needs a length)."""
        e = (math.cos(slot), math.sin(slot))
        t = (c0[0] - root[0]) * e[0] + (c0[1] - root[1]) * e[1]
        foot = (c0[0] - t * e[0], c0[1] - t * e[1])
        if abs(t) >= 0.05 * self.size:
            on_root = math.dist(foot, root) <= self.tol
            return (None if on_root else foot), abs(t), t < 0
        reach = 2.0 * self.size
        return (c0[0] - reach * e[0], c0[1] - reach * e[1]), reach, False

    # -- loops and paths -------------------------------------------------------------------------
    def tree(self):
        """Joint paths along a breadth-first spanning tree from the origin, and one loop
        per element off the tree; a part the tree does not reach is an error."""
        adj = {j: [] for j in self.joints}
        for i, e in enumerate(self.elements):
            adj[e["a"]].append((i, +1, e["b"]))
            adj[e["b"]].append((i, -1, e["a"]))
        path = {self.origin: []}
        used = set()
        queue = deque([self.origin])
        while queue:
            j = queue.popleft()
            for i, sign, other in adj[j]:
                if other in path:
                    continue
                path[other] = path[j] + [sign * (i + 1)]
                used.add(i)
                queue.append(other)
        lost = [j for j in self.joints if j not in path]
        if lost:
            links = sorted({e["body"] for e in self.elements
                            if e["a"] in lost or e["b"] in lost} - {GROUND})
            self.fail(("links",), f"points {', '.join(lost)}"
                      + (f" (links {', '.join(links)})" if links else "")
                      + " are not connected to the ground: pin one of them to the ground "
                        "or join them to a link that is",
                      at=[("links", n) for n in links] + [("points", n) for n in lost])
            return
        self.paths = path
        self.loops = []
        for i, e in enumerate(self.elements):
            if i in used:
                continue
            pa, pb = path[e["a"]], path[e["b"]]
            n = 0
            while n < min(len(pa), len(pb)) and pa[n] == pb[n]:
                n += 1
            self.loops.append(pa[n:] + [i + 1] + [-x for x in reversed(pb[n:])])

    # -- degrees of freedom ------------------------------------------------------------------------
    def count(self):
        d = self.d
        M = len(self.coord_names)
        self.dof = M - 2 * len(self.loops)
        n = len(d.links)
        pins = sum(max(len(d.links_at(p)) + (p in d.pins) - 1, 0) for p in d.points
                   if p not in d.clamps)
        welds = sum(len(d.links_at(p)) for p in d.clamps)
        grubler = 3 * n - 2 * pins - len(d.sliders) - 3 * welds
        words = (f"{n} link{'s' * (n != 1)}, {pins} pin{'s' * (pins != 1)}, "
                 f"{len(d.sliders)} slider{'s' * (len(d.sliders) != 1)}"
                 + (f", {welds} clamped" if welds else "")
                 + f": 3*{n} - 2*{pins} - {len(d.sliders)}"
                 + (f" - 3*{welds}" if welds else "") + f" = {grubler}")
        self.explanation = words
        kinematic = sum(1 for x in d.drivers if x.kinematic)
        self.n_kin = kinematic
        dofs = f"{self.dof} degree{'s' * (self.dof != 1)} of freedom"
        drv = f"{kinematic} driver{'s' * (kinematic != 1)}"
        kind = d.kind
        if self.dof < 0:
            in_loops = {self.elements[abs(x) - 1]["body"] for lp in self.loops for x in lp}
            loops = ", ".join(sorted(in_loops - {GROUND}))
            if kind != "static":     # the line: the last link of the loops in the file
                self.fail(("links",), f"the mechanism is over-constrained ({dofs}; {words}): "
                                      f"it cannot move. Its loops are made of links {loops}; "
                                      f"remove a link or a pin, or make a joint a slider",
                          at=[("links", n) for n in reversed(list(d.links)) if n in in_loops])
        if kind in ("kinematic", "inverse"):
            if self.dof > kinematic:
                self.fail(("drivers",), f"{dofs}, {drv}: add a driver or a link ({words})",
                          at=self.fail.near_drivers())
            elif 0 <= self.dof < kinematic:
                self.fail(("drivers",), f"{dofs}, {drv}: remove a driver ({words})",
                          at=self.fail.near_drivers())
        elif kind == "static":
            if self.dof > kinematic:
                self.fail(("ground",), f"{dofs}, {drv}: a static structure must not move; "
                                       f"clamp or pin it, or add a driver ({words})",
                          at=[("ground",)] + [("links", n) for n in d.links])
        else:
            free = self.dof - kinematic
            if free <= 0 and self.dof >= 0:
                self.fail(("analysis", "kind"), f"{dofs}, {drv}: nothing is free to move in a "
                                                f"{kind} analysis; use kind = \"inverse\"")

    # -- drivers, primaries and the motors ----------------------------------------------------------
    def motors(self):
        """Where each kinematic driver holds the structure, and the primaries."""
        d = self.d
        self.held_rotation = {}     # (joint, link) -> 'restrained' | ('shared', key) | 'primary'
        self.slider_x = {}          # slider point -> 'restrained' | 'shared' | 'primary'
        self.primary_at = {}        # primary coordinate -> (joint, link) of its rotation
        for i, x in enumerate(d.drivers):
            path = ("drivers", i)
            if x.kind in ("angle", "torque"):
                L = d.links[x.link]
                if x.link in self.clamped:
                    self.fail(path, f"link {x.link} is clamped: it cannot be driven")
                    continue
                ref = x.relative_to or GROUND
                if ref == GROUND:
                    at = next((p for p in L.points if p in d.pins), None)
                else:
                    at = next((p for p in L.points if p in d.links[ref].points), None)
                if at is None and x.kind == "angle":
                    self.fail(path, f"the driver turns link {x.link} against "
                                    + ("the ground" if ref == GROUND else f"link {ref}")
                                    + f", but {x.link} has no pin "
                                    + ("to the ground" if ref == GROUND else f"shared with {ref}")
                                    + ": pin it there, or give relative_to the link it turns "
                                      "against")
                    continue
                if x.kind == "angle":
                    if ref == GROUND:
                        self.hold(at, (x.link,), "restrained")
                    else:
                        self.hold(at, (x.link, ref), ("motor", at, x.link, ref))
            else:
                s = d.slider_at(x.slider)
                if x.kind == "position":
                    self.slider_x[s.point] = "restrained" if s.on == GROUND else "shared"
        # primaries: one per free degree of freedom (forward and equilibrium)
        self.primary = []
        if d.kind in ("forward", "equilibrium") and not self.fail.problems:
            self.choose_primaries()

    def hold(self, at, links, key) -> None:
        """Hold the rotations of ``links`` at joint ``at`` as one (``key``), merged with
        what other motors at ``at`` already hold them with: two motors on one reference
        link at one joint (an elbow driving two links) share one rotation, and a motor
        relative to a link that a ground motor holds there is held too."""
        old = {self.held_rotation.get((at, L)) for L in links} - {None}
        if "restrained" in old:
            key = "restrained"
        for k, v in list(self.held_rotation.items()):
            if k[0] == at and v in old:
                self.held_rotation[k] = key
        for L in links:
            self.held_rotation[(at, L)] = key

    def constraint_jacobian(self, model) -> np.ndarray:
        q = np.array(self.start, float)
        J = Geometry(model).loop_jacobian(q) if self.loops else np.zeros((0, len(q)))
        rows = []
        for x in self.d.drivers:
            if not x.kinematic:
                continue
            r = np.zeros(len(q))
            if x.kind == "angle":
                r[self.coord[x.link] - 1] = 1.0
                if x.relative_to not in (None, GROUND) and x.relative_to in self.coord:
                    r[self.coord[x.relative_to] - 1] -= 1.0
            else:
                r[self.coord[("travel", x.slider)] - 1] = 1.0
            rows.append(r)
        return np.vstack([J] + rows) if rows else J

    def choose_primaries(self):
        """The primary coordinates: the coordinates of force drivers first, then torque
        drivers', then the others (last links first), each taken when the remaining
        (ordinary) coordinates still solve the constraints (full rank at the drawing)."""
        d = self.d
        model = self.records(primaries=False)
        J = self.constraint_jacobian(model)
        M = len(self.coord_names)
        want = []
        for x in d.drivers:
            if x.kind == "force":
                want.append(self.coord[("travel", x.slider)])
        for x in d.drivers:
            if x.kind == "torque":
                want.append(self.coord[x.link])
        for k in range(M, 0, -1):
            if k not in want and not any(
                    x.kinematic and ((x.kind == "angle" and self.coord.get(x.link) == k) or
                                     (x.kind == "position" and
                                      self.coord.get(("travel", x.slider)) == k))
                    for x in d.drivers):
                want.append(k)
        rank = np.linalg.matrix_rank(J) if J.size else 0
        chosen = []
        for k in want:
            if len(chosen) == self.dof - self.n_kin:
                break
            rest = [c for c in range(M) if c + 1 not in chosen + [k]]
            sub = J[:, rest] if J.size else J
            if (np.linalg.matrix_rank(sub) if sub.size else 0) == rank:
                chosen.append(k)
        if len(chosen) != self.dof - self.n_kin:
            self.fail(("links",), f"DAMES found only {len(chosen)} independent coordinates of "
                                  f"the {self.dof - self.n_kin} free degrees of freedom at the "
                                  f"drawn position: is the drawing at a singular position?",
                      at=[("links", n) for n in d.links])
            return
        for i, x in enumerate(d.drivers):
            if x.kind == "force":
                s = d.slider_at(x.slider)
                if self.coord[("travel", s.point)] not in chosen:
                    self.fail(("drivers",), f"the force on slider {s.point} needs its travel "
                                            f"as a free coordinate, and here it is not",
                              at=[("drivers", i)])
        self.primary = sorted(chosen)
        inv = {v: k for k, v in self.coord.items()}
        for k in self.primary:
            what = inv[k]
            if isinstance(what, tuple):      # a slider's travel: its along-slot freedom
                self.slider_x[what[1]] = "primary"
            else:
                L = d.links[what]
                at = next((p for p in L.points if p in d.pins), None) or next(
                    (p for p in L.points if len(d.links_at(p)) > 1), L.points[0])
                self.held_rotation[(at, what)] = "primary"
                self.primary_at[k] = (at, what)

    # -- freedom numbers --------------------------------------------------------------------------
    def freedoms(self):
        """N1..N6 and the axes of every element end (see the module docstring)."""
        ids, order, kinds = {}, [], {}
        R = "restrained"

        def number(key, primary=False):
            if key == R:
                return R
            if key not in ids:
                ids[key] = len(order)
                order.append(key)
                kinds[key] = "primary" if primary else "active"
            return key

        ends = []
        for i, e in enumerate(self.elements):
            if e["virtual"]:
                ends.append(None)
                continue
            row = []
            for j in (e["a"], e["b"]):
                row.append(self.end_keys(j, e["body"], i, number))
            ends.append(row)
        active = [k for k in order if kinds[k] == "active"]
        primary = [k for k in order if kinds[k] == "primary"]
        num = {k: n for n, k in enumerate(active + primary, 1)}
        restrained = len(num) + 1
        self.freedom_number = num
        self.restrained = restrained
        self.N, self.axes = [], []
        for i, row in enumerate(ends):
            if row is None:
                self.N.append((0,) * 6)
                self.axes.append(((0.0, 0), (0.0, 0)))
                continue
            N, axes = [], []
            for keys, axis in row:
                N += [restrained if k == R else num[k] for k in keys]
                axes.append(axis)
            self.N.append(tuple(N))
            self.axes.append(tuple(axes))

    def end_keys(self, j, body, element, number):
        """((rotation, x', y') freedom keys, (gamma degrees, coordinate)) of an element
        end of ``body`` at joint ``j``."""
        d = self.d
        R = "restrained"
        held = self.held_rotation.get((j, body))
        if j in d.clamps:
            rot = R
        elif held == "restrained":
            rot = R
        elif held == "primary":
            rot = number(("primary-rotation", j, body), primary=True)
        elif isinstance(held, tuple):
            rot = number(held)
        else:
            rot = number(("rotation", j, body))
        s = d.slider_at(j)
        if j in self.grounded:
            return (rot, R, R), (0.0, 0)
        if s is None:
            return (rot, number(("x", j)), number(("y", j))), (0.0, 0)
        # a slider's point: axes along the slot
        base, km = self.direction(s.on)
        gamma = (_deg(math.radians(s.angle) + base), km)
        own_slot = s.on != GROUND and element == self.slot_element.get(j)
        mode = self.slider_x.get(j)
        if own_slot:      # the slotted link's end at the slider
            if mode in ("shared", "primary"):
                x = number(("slide", j), primary=mode == "primary")
            else:
                x = number(("slot-x", j))
            return (rot, x, number(("normal", j))), gamma
        if mode == "restrained":
            x = R
        else:
            x = number(("slide", j), primary=mode == "primary")
        y = R if s.on == GROUND else number(("normal", j))
        return (rot, x, y), gamma

    # -- stiffness ------------------------------------------------------------------------------------
    def stiffness(self, e) -> tuple:
        """(ar, ami) with el = 1: EA and EI of the element's link, or rigid values."""
        if e["virtual"]:
            return 0.0, 0.0
        L = self.d.links.get(e["body"])
        if L is not None and L.elastic and not e["rigid"]:
            return L.EA, L.EI
        elastic = [x for x in self.d.links.values() if x.elastic]
        if elastic:
            return (RIGID_FACTOR * max(x.EA for x in elastic),
                    RIGID_FACTOR * max(x.EI for x in elastic))
        return RIGID_EA, RIGID_EA * (self.size / 10) ** 2

    # -- the records -----------------------------------------------------------------------------------
    def records(self, primaries=True) -> Model:
        d = self.d
        jn = {name: n for n, name in enumerate(self.joints, 1)}
        elements = []
        for i, e in enumerate(self.elements):
            N = self.N[i] if hasattr(self, "N") else (0,) * 6
            (gic, igiv), (gtc, igtv) = self.axes[i] if hasattr(self, "axes") else \
                ((0.0, 0), (0.0, 0))
            ar, ami = self.stiffness(e)
            elements.append(Element(ne=i + 1, cl=float(e["cl"]), ivl=int(e["ivl"]),
                                    alc=float(e["alc"]), ialv=int(e["ialv"]),
                                    nii=jn[e["a"]], nti=jn[e["b"]], N=tuple(N),
                                    gic=float(gic), igiv=int(igiv), gtc=float(gtc),
                                    igtv=int(igtv), ar=float(ar), ami=float(ami)))
        loops = [Loop(ln=n, elements=list(lp)) for n, lp in enumerate(self.loops, 1)]
        mass = {self.com_joint[L.name]: (L.mass, L.inertia) for L in d.links.values()
                if L.name in self.com_joint}
        for s in d.sliders:
            if s.mass:
                mass[s.point] = (mass.get(s.point, (0.0, 0.0))[0] + s.mass, 0.0)
        joints = [Joint(jn=jn[name], xma=float(mass.get(name, (0.0, 0.0))[0]),
                        xmoi=float(mass.get(name, (0.0, 0.0))[1]),
                        path=list(self.paths[name])) for name in self.joints]
        prim = []
        if primaries:
            for k in self.primary:
                what = {v: kk for kk, v in self.coord.items()}[k]
                key = ("slide", what[1]) if isinstance(what, tuple) else \
                    ("primary-rotation", *self.primary_at[k])
                npf = self.freedom_number[key]
                els = [e.ne for e in elements if npf in e.N]   # the elements joined there
                prim.append(PrimaryCoordinate(k=k, ti=float(self.start[k - 1]), tiv=0.0,
                                              npf=npf, elements=els))
        estimates = [float(self.start[k - 1]) for k in range(1, len(self.start) + 1)
                     if k not in {p.k for p in prim}]
        char = Characteristic(nel=len(elements), nl=len(loops), nco=len(self.coord_names),
                              nj=len(joints), dt=float(d.dt), tt=float(d.duration),
                              kd=d.kd, ntf=max(getattr(self, "restrained", 1) - 1, 0),
                              gr=float(d.gravity), el=1.0, nvm=0, npc=len(prim))
        settings = Settings(units=d.units)
        for k, v in d.settings.items():
            setattr(settings, k, v)
        return Model(title=d.title, char=char, elements=elements, loops=loops, joints=joints,
                     primaries=prim, estimates=estimates, settings=settings)


def build(desc: Description, source: str | None = None) -> Model:
    """The thesis model of a checked description; a MechanismFileError lists what the
    description cannot build (with its lines)."""
    from .code import code_sections
    b = _Builder(desc)
    b.coordinates()
    b.derive_elements()
    b.tree()
    if not b.fail.problems:
        b.count()
    if not b.fail.problems:
        b.motors()
    if b.fail.problems:
        raise MechanismFileError(b.fail.problems, source)
    b.freedoms()
    model = b.records()
    model.code, drivers = code_sections(b, model)
    if b.fail.problems:
        raise MechanismFileError(b.fail.problems, source)
    model.source = source
    model.comments = (f"built by DAMES from the mechanism description"
                      f"{' ' + source if source else ''}: {b.dof} degree"
                      f"{'s' * (b.dof != 1)} of freedom ({b.explanation})")
    model.mechanism = Mechanism(
        data=desc.data, joint_names=tuple(b.joints), coordinate_names=tuple(b.coord_names),
        element_names=tuple(e["name"] for e in b.elements), drivers=tuple(drivers),
        dof=b.dof, explanation=b.explanation)
    return model

