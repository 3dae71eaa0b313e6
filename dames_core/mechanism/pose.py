"""Move mode: drag a mechanism through its motion, keeping the drawn assembly branch
(docs/mechanism.md, "Move mode (Poser)").

A :class:`Poser` holds one configuration of a mechanism description: the coordinates
of the model :func:`~dames_core.mechanism.model_of` builds from it (link directions,
slider travels).  Its handles (:attr:`Poser.drivers`) are what the user may drag: each
kinematic driver (an angle of a link's ``from -> to`` line, relative to ``relative_to``
when given, or a slider's travel from its drawn position), and, in a forward or
equilibrium description, each free (primary) coordinate, by the torque or force driver
on it when there is one.  :meth:`Poser.move` sets one handle's value with the others
held and solves the position problem: the model's own loop equations
(:class:`~dames_core.constraints.ConstraintSystem` over its
:class:`~dames_core.geometry.Geometry`) with one row per handle, by the kinematics'
Newton (:class:`~dames_core.kinematics.Kinematics`), continued from the last solution
in sub-steps of at most MAX_STEP_DEG (MAX_STEP_TRAVEL of the drawing's size for a
travel), each sub-step halved when Newton fails, the Jacobian's determinant changes
sign (a toggle passed, or a hop to another assembly branch), or a coordinate jumps more
than MAX_JUMP.  So the branch of the drawing is kept; where no sub-step of
MIN_STEP survives, the mechanism stops at its last good position and says why: links
in line at a toggle, or a loop that does not close.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..constraints import ConstraintSystem
from ..errors import AnalysisFailure
from ..geometry import Geometry
from ..kinematics import Kinematics, equilibrated
from .description import GROUND, MechanismFileError, read_description

MAX_STEP_DEG = 3.0        # the largest sub-step of an angle, degrees
MAX_STEP_TRAVEL = 0.03    # the largest sub-step of a travel, of the drawing's size
MIN_STEP = 1e-10          # radians (or size units): the bisection's end at a stop
MAX_JUMP = 0.5            # radians (or sizes) a coordinate may move in one sub-step
#: the smallest singular value (of the row- and column-equilibrated Jacobian, its
#: largest 1) below which a stop is a toggle: at MIN_STEP from a fold it is ~1e-5
SINGULAR = 1e-3
NEWTON_ITERATIONS = 10    # per sub-step: a sub-step that needs more is halved


@dataclass(frozen=True)
class Handle:
    """What the user can drag."""

    index: int              # its place in Poser.drivers: move()'s driver_index
    kind: str               # 'angle' | 'travel'
    name: str               # the link (angle) or the slider's point (travel)
    value: float            # radians (the from -> to line's direction, from +x or from
    #                         relative_to's direction) or the travel from the drawing
    driver: int | None      # its index in the description's [[drivers]]; None: a free
    #                         coordinate with no driver (a pendulum's angle)
    pivot: str | None       # the point the link turns about (None for a travel)
    points: tuple           # the points whose drag moves it (drag_point)


@dataclass(frozen=True)
class Pose:
    points: dict            # point name -> (x, y)
    value_reached: float    # the handle's value where the mechanism is now
    ok: bool                # the asked value was reached
    message: str            # why not ('' when ok)
    driver: int | None = None      # the handle moved (None: none could be)
    values: tuple = field(default=())   # every handle's value, in Poser.drivers order


class _HandleRows:
    """The handles as the constraint rows of a ConstraintSystem (in place of a model's
    #uscons): row i is a_i . q + c_i - value_i, linear, so G = A and its derivatives
    vanish."""

    def __init__(self, A, c):
        self.A, self.c = A, c
        self.values = A @ np.zeros(A.shape[1]) + c
        self.ntc, self.nsc = len(A), 0

    def position(self, t, q, qd):
        return self.A @ q + self.c - self.values, self.A, np.zeros(len(self.A))

    def acceleration_terms(self, t, q, qd):
        return np.zeros_like(self.A), np.zeros(len(self.A))


class Poser:
    """Move mode on a mechanism description's plain data (raises MechanismFileError
    when it does not build; a kinematic description short of drivers is posed as a
    forward one: its undriven freedoms become handles)."""

    def __init__(self, data: dict):
        self.data = data
        from . import model_of
        try:
            model = model_of(data)
        except MechanismFileError:
            kind = (data.get("analysis") or {}).get("kind", "kinematic")
            if kind not in ("kinematic", "inverse"):
                raise
            try:      # (free freedoms are primaries of a forward build)
                model = model_of({**data, "analysis": {**data.get("analysis", {}),
                                                      "kind": "forward"}})
            except MechanismFileError:
                model_of(data)     # the description's own problems
                raise
        self.model = model
        mech = model.mechanism
        self.desc = desc = read_description(data)
        self.geometry = Geometry(model)
        self.M = self.geometry.M
        self._joint = {n: i for i, n in enumerate(mech.joint_names)}
        self._coord = {}
        for k, name in enumerate(mech.coordinate_names):
            base, _, what = name.rpartition(".")
            self._coord[("travel", base) if what == "travel" else base] = k
        pts = list(desc.points.values())
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        self.size = max(max(xs) - min(xs), max(ys) - min(ys), 1e-12)
        self._weights = np.array([1.0 / self.size if n.endswith(".travel") else 1.0
                                  for n in mech.coordinate_names])
        self.q = np.array(model.initial_coordinates(), float)
        rows, offsets, handles = [], [], []
        for i, x in enumerate(desc.drivers):
            if x.kinematic:
                self._add(handles, rows, offsets, x, i)
        for p in model.primaries:
            k = int(p.k) - 1
            x, i = self._driver_on(k)
            self._add(handles, rows, offsets, x, i, k)
        self._spec = handles
        A = np.array(rows, float).reshape(len(rows), self.M)
        self.rows = _HandleRows(A, np.array(offsets, float))
        self.rows.values = A @ self.q + self.rows.c
        self.system = ConstraintSystem(model, self.rows, self.geometry)
        s = model.settings
        self.kin = Kinematics(self.system, tolerance=s.tolerance,
                              max_iterations=NEWTON_ITERATIONS)
        self.square = self.system.m == self.M and bool(handles)
        self._J = self._jacobian(self.q)
        self._sign = self._det_sign(self._J) if self.square else 1.0
        self._stop = None      # (handle, direction, message) of the last stop

    # -- the handles --------------------------------------------------------------------------
    def _driver_on(self, k):
        """(the torque or force driver on coordinate k, its index) or (None, None)."""
        for i, x in enumerate(self.desc.drivers):
            if x.kind == "torque" and self._coord.get(x.link) == k:
                return x, i
            if x.kind == "force" and self._coord.get(("travel", x.slider)) == k:
                return x, i
        return None, None

    def _add(self, handles, rows, offsets, x, i, k=None):
        desc, row = self.desc, np.zeros(self.M)
        P = desc.points
        if x is None:               # a free coordinate: a link's direction, a travel
            name = self.model.mechanism.coordinate_names[k]
            base, _, what = name.rpartition(".")
            row[k] = 1.0
            if what == "travel":
                handles.append(("travel", base, i, None, (base,)))
            else:
                L = desc.links[base]
                pivot = self._pivot(base, GROUND)
                handles.append(("angle", base, i, pivot,
                                tuple(p for p in L.points if p != pivot)))
            rows.append(row)
            offsets.append(0.0)
            return
        if x.kind in ("angle", "torque"):
            L = desc.links[x.link]
            off = _line_angle(P, x.start, x.end) - _line_angle(P, *L.points[:2])
            off = math.remainder(off, 2 * math.pi)
            if x.link in self._coord:
                row[self._coord[x.link]] = 1.0
            else:
                off += _line_angle(P, *L.points[:2])
            ref = x.relative_to if x.relative_to not in (None, GROUND) else None
            if ref is not None:
                if ref in self._coord:
                    row[self._coord[ref]] -= 1.0
                else:
                    off -= _line_angle(P, *desc.links[ref].points[:2])
            pivot = self._pivot(x.link, ref or GROUND)
            handles.append(("angle", x.link, i, pivot,
                            tuple(p for p in L.points if p != pivot)))
        else:
            row[self._coord[("travel", x.slider)]] = 1.0
            off = 0.0
            handles.append(("travel", x.slider, i, None, (x.slider,)))
        rows.append(row)
        offsets.append(off)

    def _pivot(self, link, ref):
        """The point a link turns about: its ground pin, or the pin it shares with
        ``ref`` (a link), else any pin it shares with another link, else its first."""
        d = self.desc
        L = d.links[link]
        if ref == GROUND:
            at = next((p for p in L.points if p in d.pins), None)
        else:
            at = next((p for p in L.points if p in d.links[ref].points), None)
        return at or next((p for p in L.points if len(d.links_at(p)) > 1), L.points[0])

    @property
    def drivers(self) -> list:
        """The handles with their current values."""
        return [Handle(n, kind, name, float(v), i, pivot, pts) for n, (
            (kind, name, i, pivot, pts), v) in enumerate(zip(self._spec, self.rows.values))]

    def handle_of(self, point: str) -> int | None:
        """The handle a drag of ``point`` moves (drag_point), or None."""
        for n, (_, _, _, _, pts) in enumerate(self._spec):
            if point in pts:
                return n
        return None

    # -- positions ----------------------------------------------------------------------------
    def points(self) -> dict:
        """Point name -> (x, y) of the current configuration (the description's points)."""
        xy = self.geometry.joint_positions(self.q)
        return {n: (float(xy[self._joint[n], 0]), float(xy[self._joint[n], 1]))
                for n in self.desc.points}

    def _pose(self, ok, message, n=None) -> Pose:
        v = float(self.rows.values[n]) if n is not None else math.nan
        return Pose(self.points(), v, ok, message, n,
                    tuple(float(x) for x in self.rows.values))

    def _jacobian(self, q):
        return self.system.evaluate(0.0, q.copy(), np.zeros(self.M))[1]

    @staticmethod
    def _det_sign(J) -> float:
        return float(np.linalg.slogdet(J)[0])

    def _predict(self, q, J, e, dv):
        """The tangent predictor q + (dq/dvalue) dv from the last solved position (q
        itself where the tangent is steep: near a toggle)."""
        try:
            dq = np.linalg.solve(J, e * dv)
        except np.linalg.LinAlgError:
            return q
        if not np.all(np.isfinite(dq)) or \
                float(np.max(np.abs(dq) * self._weights, initial=0.0)) > 0.5 * MAX_JUMP:
            return q
        return q + dq

    def _try(self, values, q):
        """The solved q at these handle values from q, or None (Newton failed)."""
        saved = self.rows.values
        self.rows.values = values
        try:
            qn, J, _ = self.kin.solve_configuration(0.0, q)
        except AnalysisFailure:
            return None, None
        finally:
            self.rows.values = saved
        return qn, J

    def move(self, driver_index: int, value: float) -> Pose:
        """Set handle ``driver_index`` to ``value`` (the others held): the pose reached,
        stopped before a toggle or where the loops no longer close."""
        n = int(driver_index)
        if not 0 <= n < len(self._spec):
            raise IndexError(f"no handle {driver_index}: the mechanism has "
                             f"{len(self._spec)} (Poser.drivers)")
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"the value must be a finite number, got {value!r}")
        if not self.square:
            return self._pose(False, "the mechanism cannot be moved here: its constraints "
                                     "do not fix its position", n)
        v = float(self.rows.values[n])
        direction = math.copysign(1.0, value - v)
        if value == v:
            return self._pose(True, "", n)
        if self._stop is not None and self._stop[:2] == (n, direction):
            return self._pose(False, self._stop[2], n)
        q, J = self.q, self._J
        if self._stop is not None and self._stop[0] == n:
            # back from a stop at a fold, where both branches meet: from the last
            # position of the way in, which is on the drawn branch
            v, q, J = self._stop[3]
            direction = math.copysign(1.0, value - v)
        self._stop = None
        travel = self._spec[n][0] == "travel"
        hmax = MAX_STEP_TRAVEL * self.size if travel else math.radians(MAX_STEP_DEG)
        hmin = MIN_STEP * (self.size if travel else 1.0)
        h = hmax
        way_in = (v, q, J)    # the last position before the bisection began
        # bisection: ``bad`` is the nearest value known to fail from ``bad_step`` away; a
        # failure of a large step is tried again from nearer (it may have failed by
        # its size alone), one of a small step stands
        bad = bad_step = None
        values = self.rows.values.copy()
        e = np.zeros(self.M)
        e[self.system.n_loop + n] = 1.0
        while v != value:
            if bad is None:
                step = min(h, abs(value - v))
                trial = value if step == abs(value - v) else v + direction * step
            else:
                gap = abs(bad - v)
                if gap < hmin:
                    break
                if gap <= 0.5 * bad_step and bad_step >= hmax / 64:
                    trial, step = bad, gap
                else:
                    step = 0.5 * gap
                    trial = v + direction * step
            values[n] = trial
            qn, Jn = self._try(values, self._predict(q, J, e, trial - v))
            if qn is not None and self._det_sign(Jn) == self._sign and \
                    float(np.max(np.abs(qn - q) * self._weights, initial=0.0)) <= MAX_JUMP:
                v, q, J = trial, qn, Jn
                if bad is None:
                    way_in = (v, q, J)
                if trial == bad:
                    bad, h = None, step
                elif bad is None:
                    h = min(hmax, 2.0 * h)
                continue
            if trial == bad:
                bad_step = step
            else:
                bad, bad_step = trial, step
        values[n] = v
        self.q, self._J = q, J
        values[n] = v
        self.rows.values = values
        if v == value:
            return self._pose(True, "", n)
        message = self._why(n, v, value)
        self._stop = (n, direction, message, way_in)
        return self._pose(False, message, n)

    def drag_point(self, name: str, x: float, y: float) -> Pose:
        """Drag point ``name`` towards (x, y): the handle it belongs to (handle_of) turns
        by the angle of the drag about its pivot, or a slider travels by the drag's
        component along its slot."""
        n = self.handle_of(name)
        if n is None:
            movable = [f"{'slider ' if k == 'travel' else 'link '}{nm} ({', '.join(p)})"
                       for k, nm, _, _, p in self._spec]
            return self._pose(False, f"point {name} is on no driven link or slider"
                              + (f": drag a point of {' or '.join(movable)}" if movable
                                 else ": the mechanism has nothing to drag"))
        kind, link, _, pivot, _ = self._spec[n]
        pts = self.points()
        cx, cy = pts[name]
        v = float(self.rows.values[n])
        if kind == "angle":
            px, py = pts[pivot]
            if math.hypot(x - px, y - py) <= 1e-12 * self.size:
                return self._pose(True, "", n)
            d = math.atan2(y - py, x - px) - math.atan2(cy - py, cx - px)
            return self.move(n, v + math.remainder(d, 2 * math.pi))
        e = self._slot_direction(link)
        return self.move(n, v + (x - cx) * e[0] + (y - cy) * e[1])

    def _slot_direction(self, point):
        s = self.desc.slider_at(point)
        a = math.radians(s.angle)
        if s.on != GROUND:
            L = self.desc.links[s.on]
            pts = self.points()
            a += _line_angle(pts, *L.points[:2])
        return math.cos(a), math.sin(a)

    # -- why it stopped -----------------------------------------------------------------------
    def _why(self, n, v, value) -> str:
        kind, name, _, _, _ = self._spec[n]
        if kind == "angle":
            what = f"the {name} cannot turn past {_degrees(v)}°"
            unreachable = f"the {name} cannot reach {_degrees(value)}°"
        else:
            what = f"slider {name} cannot travel past {v:.6g}"
            unreachable = f"slider {name} cannot reach {value:.6g}"
        Js, _, c = equilibrated(self._jacobian(self.q))
        U, sv, Vt = np.linalg.svd(Js)
        if sv.size and sv[-1] <= SINGULAR * sv[0]:
            null = np.abs(c * Vt[-1] / self._weights)
            names = [self.model.mechanism.coordinate_names[k]
                     for k in np.flatnonzero(null > 0.2 * null.max())]
            parts = [f"slider {b}" if w == "travel" else b
                     for b, _, w in (nm.rpartition(".") for nm in names)]
            links = [p for p in parts if not p.startswith("slider ")]
            if len(parts) == 2 and len(links) == 2:
                return f"{what}: links {links[0]} and {links[1]} are in line (a toggle position)"
            return f"{what}: {_and(parts)} lock (a toggle position: the loops lose a " \
                   f"freedom there)"
        return f"{unreachable}: the loop {self._loop_of(name)} does not close"

    def _loop_of(self, name) -> str:
        """The links of the first loop through ``name`` (a link or a slider), joined
        by dashes."""
        mech, links = self.model.mechanism, self.desc.links
        for lp in self.model.loops:
            bodies = []
            for e in lp.elements:
                b = mech.element_names[abs(e) - 1].split(".")[0]
                if b in links and b not in bodies:
                    bodies.append(b)
            slider_links = [L.name for L in self.desc.links_at(name)] if name not in links \
                else [name]
            if any(b in bodies for b in slider_links):
                return "–".join(bodies)
        return name


def _line_angle(points, a, b) -> float:
    pa, pb = points[a], points[b]
    return math.atan2(pb[1] - pa[1], pb[0] - pa[0])


def _degrees(rad: float) -> str:
    d = math.degrees(math.remainder(rad, 2 * math.pi))
    return f"{d:.1f}"


def _and(names) -> str:
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
