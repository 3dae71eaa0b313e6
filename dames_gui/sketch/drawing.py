"""How a mechanism description is drawn, for the sketch and for the animation (one home):
two-point links as bars, plates as filled polygons, ground pins and clamps hatched,
sliders as blocks on their guides, springs as zigzags, loads as arrows, drivers as a
turning arrow at the motor.

:class:`MechanismDrawing` owns a few graphics items (one path item per kind, one
scatter of the points) added to a pyqtgraph view box; ``set_data`` takes a description
(the topology, once per edit) and ``set_positions`` the points' places (every frame of a
drag or an animation).  Sizes of the symbols are in model units, a share of the
drawing's size, so they zoom with it; the pens are cosmetic (pixels).
"""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPointF, QRectF, Qt
from PySide6.QtGui import QBrush, QColor, QPainterPath, QPen, QPolygonF
from PySide6.QtWidgets import QGraphicsItem, QGraphicsPathItem

GROUND = "ground"

#: the ground mark of a point at (0, 0), in units of its size s: two legs, the base,
#: four hatches (pairs of points, as ``connect="pairs"`` draws them)
GROUND_MARK = np.array([(0, 0), (-1, -1.5), (0, 0), (1, -1.5), (-1.6, -1.5), (1.6, -1.5)]
                       + [p for k in range(4) for p in ((-1.4 + 0.9 * k, -1.5),
                                                        (-2.0 + 0.9 * k, -2.2))])

LINK_COLOR = QColor(30, 60, 140)
PLATE_FILL = QColor(30, 60, 140, 60)
GROUND_COLOR = QColor(60, 60, 60)
SPRING_COLOR = QColor(0, 120, 60)
LOAD_COLOR = QColor(200, 30, 30)
DRIVER_COLOR = QColor(230, 90, 0)
HIGHLIGHT_COLOR = QColor(230, 90, 0)


def pen(color, width=2.0, style=Qt.SolidLine) -> QPen:
    p = QPen(color, width, style)
    p.setCosmetic(True)
    p.setCapStyle(Qt.RoundCap)
    p.setJoinStyle(Qt.RoundJoin)
    return p


# -- the shapes (numpy, model units) ---------------------------------------------------

#: the size of the ground marks, blocks and arrows, a share of the drawing's size
SYMBOL_SHARE = 0.03


def symbol_size(data) -> float:
    """The size of the ground marks, blocks and arrows (SYMBOL_SHARE of the drawing)."""
    pts = np.array(list(data.get("points", {}).values()), dtype=float).reshape(-1, 2)
    span = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 1.0
    return SYMBOL_SHARE * (span or 1.0)


def ground_mark(at, s) -> np.ndarray:
    """Pairs of points: the hatched mark under a ground point."""
    return np.asarray(at, dtype=float) + s * GROUND_MARK


def zigzag(p, q, amplitude, turns: int = 6) -> np.ndarray:
    """A polyline from p to q: straight ends, ``turns`` zigzags between."""
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    d = q - p
    length = float(np.hypot(*d))
    if length == 0:
        return np.array([p, q])
    u, n = d / length, np.array([-d[1], d[0]]) / length
    t = np.concatenate(([0.0, 0.2], 0.2 + 0.6 * (np.arange(2 * turns) + 0.5) / (2 * turns),
                        [0.8, 1.0]))
    side = np.concatenate(([0, 0], np.where(np.arange(2 * turns) % 2 == 0, 1, -1), [0, 0]))
    return p + np.outer(t * length, u) + np.outer(side * amplitude, n)


def block(at, angle, s) -> np.ndarray:
    """The closed outline of a slider block at ``at`` along ``angle`` (rad)."""
    c, sn = math.cos(angle), math.sin(angle)
    corners = np.array([(-1.2, -0.7), (1.2, -0.7), (1.2, 0.7), (-1.2, 0.7), (-1.2, -0.7)]) * s
    rot = np.array([[c, -sn], [sn, c]])
    return np.asarray(at, dtype=float) + corners @ rot.T


def plate_order(xy: dict, names) -> list:
    """A plate's points in order around their centroid (its outline as drawn)."""
    pts = np.array([xy[n] for n in names], dtype=float)
    c = pts.mean(axis=0)
    ang = np.arctan2(pts[:, 1] - c[1], pts[:, 0] - c[0])
    return [names[i] for i in np.argsort(ang, kind="stable")]


def slide_angle(data, slider, xy) -> float:
    """A slider's direction (rad) at the points' places ``xy``."""
    a = math.radians(float(slider.get("angle", 0.0)))
    on = slider.get("on", GROUND)
    if on == GROUND:
        return a
    pts = data.get("links", {}).get(on, {}).get("points", [])
    if len(pts) >= 2 and pts[0] in xy and pts[1] in xy:
        (xa, ya), (xb, yb) = xy[pts[0]], xy[pts[1]]
        return a + math.atan2(yb - ya, xb - xa)
    return a


def _number(v):
    try:
        return float(v)
    except (TypeError, ValueError):
        return None


# -- the items --------------------------------------------------------------------------

class _PathItem(QGraphicsPathItem):
    """A path whose data bounds (what a view box's auto-range fits) are its path's: a
    cosmetic pen's width is pixels, not the model units its bounding rect counts."""

    def dataBounds(self, ax, frac=1.0, orthoRange=None):
        r = self.path().boundingRect()
        if self.path().isEmpty():
            return None, None
        return (r.left(), r.right()) if ax == 0 else (r.top(), r.bottom())


def _path_item(stroke: QPen, fill=None, z=0.0) -> QGraphicsPathItem:
    item = _PathItem()
    item.setPen(stroke)
    item.setBrush(QBrush(fill) if fill is not None else QBrush(Qt.NoBrush))
    item.setZValue(z)
    return item


def _polyline(path: QPainterPath, pts) -> None:
    pts = np.asarray(pts, dtype=float).tolist()   # (plain floats: numpy's are slow here)
    if len(pts) < 2:
        return
    path.moveTo(*pts[0])
    for x, y in pts[1:]:
        path.lineTo(x, y)


def _pairs(path: QPainterPath, pts) -> None:
    flat = np.asarray(pts, dtype=float).reshape(-1, 4).tolist()
    for xa, ya, xb, yb in flat:
        path.moveTo(xa, ya)
        path.lineTo(xb, yb)


class PointLabels(QGraphicsItem):
    """The points' names, one item painting them all in pixels beside their points
    (a text item per point costs a transform and a bounds update each frame)."""

    def __init__(self):
        super().__init__()
        self.xy: dict = {}
        self._rect = QRectF()

    def set_positions(self, xy: dict) -> None:
        self.prepareGeometryChange()
        self.xy = xy
        if xy:
            pts = np.array(list(xy.values()), dtype=float)
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            pad = 0.2 * max(float((hi - lo).max()), 1e-9)   # (room for the text)
            self._rect = QRectF(lo[0] - pad, lo[1] - pad, hi[0] - lo[0] + 2 * pad,
                                hi[1] - lo[1] + 2 * pad)
        else:
            self._rect = QRectF()
        self.update()

    def boundingRect(self):
        return self._rect

    def paint(self, painter, option, widget=None):
        to_pixels = painter.transform()
        painter.save()
        painter.resetTransform()
        painter.setPen(QColor(0, 0, 0))
        for name, (x, y) in self.xy.items():
            p = to_pixels.map(QPointF(x, y))
            painter.drawText(QPointF(p.x() + 6, p.y() - 6), name)
        painter.restore()


class MechanismDrawing:
    """The items of one drawn description in a pyqtgraph ViewBox (``view.addItem``)."""

    def __init__(self, view, labels: bool = True):
        self.view = view
        self.bars = _path_item(pen(LINK_COLOR, 4), z=2)
        self.plates = _path_item(pen(LINK_COLOR, 2.5), PLATE_FILL, z=1)
        self.ground = _path_item(pen(GROUND_COLOR, 1.5), z=0)
        self.sliders = _path_item(pen(GROUND_COLOR, 1.5), QColor(220, 220, 220), z=3)
        self.springs = _path_item(pen(SPRING_COLOR, 1.5), z=2)
        self.loads = _path_item(pen(LOAD_COLOR, 2), z=4)
        self.drivers = _path_item(pen(DRIVER_COLOR, 2.5), z=4)
        self.hilite = _path_item(pen(HIGHLIGHT_COLOR, 7), z=1.5)
        # the free points and the fixed ones apart: one brush each, so a frame only
        # moves them (a brush per point makes the scatter render its symbols again)
        self.points = pg.ScatterPlotItem(size=9, brush=pg.mkBrush("w"),
                                         pen=pg.mkPen((20, 20, 20), width=1.5))
        self.points.setZValue(5)
        self.fixed_points = pg.ScatterPlotItem(size=9, brush=pg.mkBrush((90, 90, 90)),
                                               pen=pg.mkPen((20, 20, 20), width=1.5))
        self.fixed_points.setZValue(5)
        self.point_hilite = pg.ScatterPlotItem(size=18, brush=None,
                                               pen=pg.mkPen(HIGHLIGHT_COLOR, width=3))
        self.point_hilite.setZValue(6)
        self.items = [self.ground, self.plates, self.hilite, self.bars, self.springs,
                      self.sliders, self.loads, self.drivers, self.points, self.fixed_points,
                      self.point_hilite]
        for item in self.items:
            view.addItem(item)
        self.with_labels = labels
        self.labels = PointLabels()
        self.labels.setZValue(7)
        self.labels.setVisible(labels)
        view.addItem(self.labels)
        self.data: dict = {}
        self.xy: dict = {}
        self.selected = (None, None)

    def set_visible(self, on: bool) -> None:
        for item in self.items:
            item.setVisible(on)
        self.labels.setVisible(on and self.with_labels)

    def set_data(self, data: dict, xy: dict | None = None) -> None:
        """Draw a description: at its drawn points unless ``xy`` gives others."""
        self.data = data
        # a rigid link of three or more points is a plate; an elastic one is the star
        # of beams from its first point that the build makes of it (a welded frame)
        self._plates = {n: plate_order(data["points"], L["points"])
                        for n, L in data.get("links", {}).items()
                        if len(L.get("points", [])) >= 3 and "EA" not in L
                        and all(p in data.get("points", {}) for p in L["points"])}
        self.s = symbol_size(data)
        self.set_positions(xy if xy is not None else
                           {n: tuple(p) for n, p in data.get("points", {}).items()})

    def set_positions(self, xy: dict) -> None:
        """Move everything to the points' places ``xy`` (name -> (x, y))."""
        d, s = self.data, self.s
        self.xy = xy
        bars, plates = QPainterPath(), QPainterPath()
        for name, L in d.get("links", {}).items():
            pts = [p for p in L.get("points", []) if p in xy]
            if name in self._plates:
                poly = QPolygonF([QPointF(*xy[p]) for p in self._plates[name]])
                plates.addPolygon(poly)
                plates.closeSubpath()
            else:
                for p in pts[1:]:
                    _polyline(bars, [xy[pts[0]], xy[p]])
        self.bars.setPath(bars)
        self.plates.setPath(plates)
        gnd = QPainterPath()
        g = d.get("ground", {})
        for p in list(g.get("pins", [])) + list(g.get("clamps", [])):
            if p in xy:
                _pairs(gnd, ground_mark(xy[p], s))
        for p in g.get("clamps", []):
            if p in xy:
                x, y = xy[p]
                gnd.addRect(x - 0.6 * s, y - 0.6 * s, 1.2 * s, 1.2 * s)
        sl = QPainterPath()
        for slider in d.get("sliders", []):
            p = slider.get("point")
            if p not in xy:
                continue
            a = slide_angle(d, slider, xy)
            u = np.array([math.cos(a), math.sin(a)])
            if slider.get("on", GROUND) == GROUND:
                base = np.asarray(d["points"].get(p, xy[p]), dtype=float)
                nu = np.array([-u[1], u[0]])
                under = base - 0.7 * s * nu          # the guide, under the block
                half = 0.5 * s / SYMBOL_SHARE        # half the drawing's size each way
                _polyline(gnd, [under - half * u, under + half * u])
                k = int(half / (1.3 * s))
                for j in range(-k, k + 1):     # the hatches under the guide
                    q = under + 1.3 * j * s * u
                    _polyline(gnd, [q, q - 0.7 * s * u - 0.9 * s * nu])
            else:
                at = np.asarray(xy[p], dtype=float)
                _polyline(gnd, [at - 3 * s * u, at + 3 * s * u])
            sl.addPolygon(QPolygonF([QPointF(*c) for c in block(xy[p], a, s)]))
            sl.closeSubpath()
        self.ground.setPath(gnd)
        self.sliders.setPath(sl)
        sp = QPainterPath()
        for spring in d.get("springs", []):
            a, b = (spring.get("between") or [None, None])[:2]
            if a in xy and b in xy:
                _polyline(sp, zigzag(xy[a], xy[b], 0.5 * s))
        self.springs.setPath(sp)
        ld = QPainterPath()
        for load in d.get("loads", []):
            p = load.get("point")
            f = [_number(c) for c in (load.get("force") or [None, None])[:2]]
            if p not in xy:
                continue
            if None in f or f == [0.0, 0.0]:
                f = [0.0, -1.0]      # an expression's direction is not known: drawn down
            u = np.array(f) / math.hypot(*f)
            tip = np.asarray(xy[p], dtype=float)
            tail = tip - 4 * s * u
            n = np.array([-u[1], u[0]])
            _polyline(ld, [tail, tip])
            _polyline(ld, [tip - s * u + 0.5 * s * n, tip, tip - s * u - 0.5 * s * n])
        self.loads.setPath(ld)
        dr = QPainterPath()
        for drv in d.get("drivers", []):
            at = xy.get(drv.get("from")) if "from" in drv else xy.get(drv.get("slider"))
            if at is None:
                continue
            x, y = at
            r = 1.8 * s
            dr.arcMoveTo(x - r, y - r, 2 * r, 2 * r, 200)
            dr.arcTo(x - r, y - r, 2 * r, 2 * r, 200, 250)
            e = dr.currentPosition()
            a = math.radians(90)   # arrow head at the arc's end (counter-clockwise)
            ex, ey = e.x(), e.y()
            dr.moveTo(ex, ey)
            dr.lineTo(ex + 0.7 * s * math.cos(a + 2.6), ey + 0.7 * s * math.sin(a + 2.6))
            dr.moveTo(ex, ey)
            dr.lineTo(ex + 0.7 * s * math.cos(a - 2.6), ey + 0.7 * s * math.sin(a - 2.6))
        self.drivers.setPath(dr)
        fixed = set(g.get("pins", [])) | set(g.get("clamps", []))
        for item, names in ((self.points, [n for n in d.get("points", {})
                                           if n in xy and n not in fixed]),
                            (self.fixed_points, [n for n in fixed if n in xy])):
            item.setData(pos=np.array([xy[n] for n in names], dtype=float).reshape(-1, 2))
        if self.with_labels:
            self.labels.set_positions({n: xy[n] for n in d.get("points", {}) if n in xy})
        self.select(*self.selected)

    def select(self, kind=None, key=None) -> None:
        """Mark a point or a link (kind 'point' or 'link', its name)."""
        self.selected = (kind, key)
        xy = self.xy
        path = QPainterPath()
        if kind == "link" and key in self.data.get("links", {}):
            pts = [p for p in self.data["links"][key]["points"] if p in xy]
            order = self._plates.get(key, pts[:2])
            _polyline(path, [xy[p] for p in order] + ([xy[order[0]]] if len(order) > 2 else []))
        self.hilite.setPath(path)
        if kind == "point" and key in xy:
            self.point_hilite.setData(pos=[xy[key]])
        else:
            self.point_hilite.setData([], [])
