"""The sketch's canvas: the drawing in model units (pyqtgraph: y up, aspect locked), a
grid, pan (middle drag) and zoom (wheel), fit-all, snapping to the grid and to points,
and the mouse handed to the current tool (:mod:`.tools`).

Pixels and model units meet here only: ``to_model(pixel)`` and ``to_pixel(x, y)``;
tools see model coordinates and ask the canvas what is under them (``point_at``,
``link_at``) and where a click snaps (``snap``).
"""
from __future__ import annotations

import math

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QPoint, QPointF, Qt, Signal

from .drawing import MechanismDrawing

#: how near (pixels) a click must be to pick a point or a link, or to snap to a point
PICK_PX = 10
#: the grid's spacing is the "nice" step (1, 2 or 5 times a power of ten) nearest this
#: many pixels at the current zoom
GRID_PX = 24


def nice_step(raw: float) -> float:
    """The step 1, 2 or 5 x 10^k next above ``raw`` (> 0)."""
    k = math.floor(math.log10(raw))
    for m in (1, 2, 5, 10):
        if m * 10 ** k >= raw * (1 - 1e-12):
            return m * 10.0 ** k
    return 10.0 ** (k + 1)


def _segment_distance(p, a, b) -> float:
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    d = b - a
    t = 0.0 if not d.any() else float(np.clip(np.dot(p - a, d) / np.dot(d, d), 0, 1))
    return float(np.hypot(*(p - (a + t * d))))


class SketchCanvas(pg.PlotWidget):
    """The canvas of a :class:`~.state.Sketch`; ``tool`` gets the left button."""

    #: (x, y) of the mouse in model units, or None when it left
    hovered = Signal(object)
    context_requested = Signal(object, QPoint)   # (model xy, global pixel)

    def __init__(self, sketch, parent=None):
        super().__init__(parent, background="w")
        self.sketch = sketch
        self.setAspectLocked(True)
        self.showGrid(x=True, y=True, alpha=0.25)
        self.setMenuEnabled(False)
        self.hideButtons()
        self.drawing = MechanismDrawing(self.plotItem)
        self.traces = pg.PlotCurveItem(pen=pg.mkPen((200, 0, 160), width=1.5), connect="finite")
        self.preview = pg.PlotCurveItem(pen=pg.mkPen((120, 120, 120), width=1.5,
                                                     style=Qt.DashLine))
        self.addItem(self.traces)
        self.addItem(self.preview)
        self.tool = None
        self.snapping = True
        self._left = False
        self._fitted = False
        self.setMouseTracking(True)
        sketch.changed.connect(self.redraw)
        self.setRange(xRange=(-1, 1), yRange=(-1, 1), padding=0)
        # the range is the user's (pan, zoom, fit all), never the items': a moving item
        # then does not make the view box recompute every item's bounds each frame
        self.disableAutoRange()
        self.redraw()

    # -- drawing ------------------------------------------------------------------------
    def redraw(self) -> None:
        data = self.sketch.data
        if data is None:
            self.drawing.set_data({"points": {}})
            return
        self.drawing.set_data(data)
        if not self._fitted and len(data.get("points", {})) > 1:
            self.fit_all()

    def show_positions(self, xy: dict) -> None:
        """Draw the points at ``xy`` (a drag's preview or a pose), the description unchanged."""
        self.drawing.set_positions(xy)

    def set_traces(self, paths) -> None:
        """The traced joint paths: a list of (k, 2) arrays."""
        parts = [np.vstack([p, [np.nan, np.nan]]) for p in paths if len(p)]
        arr = np.vstack(parts) if parts else np.zeros((0, 2))
        self.traces.setData(arr[:, 0], arr[:, 1])

    def set_preview_line(self, a=None, b=None) -> None:
        if a is None or b is None:
            self.preview.setData([], [])
        else:
            self.preview.setData([a[0], b[0]], [a[1], b[1]])

    def fit_all(self) -> None:
        """Show the whole drawing (as it is drawn now) and the traced paths."""
        pts = np.array(list(self.drawing.xy.values()), dtype=float).reshape(-1, 2)
        tx, ty = self.traces.getData()
        if tx is not None and len(tx):
            traced = np.column_stack([tx, ty])
            pts = np.vstack([pts, traced[np.isfinite(traced).all(axis=1)]])
        if not len(pts):
            return
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = max(float((hi - lo).max()), 1e-9)
        pad = 0.25 * span
        self.setRange(xRange=(lo[0] - pad, hi[0] + pad), yRange=(lo[1] - pad, hi[1] + pad),
                      padding=0)
        self._fitted = True

    # -- coordinates -------------------------------------------------------------------
    @property
    def vb(self):
        return self.plotItem.vb

    def to_model(self, pixel) -> tuple:
        p = self.vb.mapSceneToView(self.mapToScene(QPoint(int(pixel.x()), int(pixel.y()))))
        return p.x(), p.y()

    def to_pixel(self, x: float, y: float) -> QPoint:
        return self.mapFromScene(self.vb.mapViewToScene(QPointF(x, y)))

    def pixel_size(self) -> float:
        """Model units per pixel."""
        w = max(self.vb.width(), 1.0)
        (x0, x1), _ = self.vb.viewRange()
        return (x1 - x0) / w

    def grid_step(self) -> float:
        return nice_step(GRID_PX * self.pixel_size())

    # -- what is where ----------------------------------------------------------------
    def point_at(self, xy, exclude=()) -> str | None:
        r = PICK_PX * self.pixel_size()
        best, name = r, None
        for n, p in self.drawing.xy.items():
            if n in exclude:
                continue
            d = math.dist(p, xy)
            if d <= best:
                best, name = d, n
        return name

    def link_at(self, xy) -> str | None:
        """The link whose bar (or plate's outline or inside) is under ``xy``."""
        r = PICK_PX * self.pixel_size()
        data, pos = self.sketch.data or {}, self.drawing.xy
        best, found = r, None
        for name, L in data.get("links", {}).items():
            pts = [pos[p] for p in L.get("points", []) if p in pos]
            if len(pts) < 2:
                continue
            order = self.drawing._plates.get(name)
            if order:
                ring = [pos[p] for p in order]
                segs = list(zip(ring, ring[1:] + ring[:1]))
                if _inside(xy, ring):
                    return name
            else:
                segs = [(pts[0], p) for p in pts[1:]]
            for a, b in segs:
                d = _segment_distance(xy, a, b)
                if d <= best:
                    best, found = d, name
        return found

    def spring_at(self, xy) -> int | None:
        r = PICK_PX * self.pixel_size()
        pos = self.drawing.xy
        for i, s in enumerate((self.sketch.data or {}).get("springs", [])):
            a, b = s.get("between", [None, None])[:2]
            if a in pos and b in pos and _segment_distance(xy, pos[a], pos[b]) <= r:
                return i
        return None

    def snap(self, xy, exclude=()) -> tuple:
        """(x, y, point): onto a point within reach (its name), else onto the grid."""
        if self.snapping:
            name = self.point_at(xy, exclude)
            if name is not None:
                x, y = self.drawing.xy[name]
                return x, y, name
            step = self.grid_step()
            return round(xy[0] / step) * step + 0.0, round(xy[1] / step) * step + 0.0, None
        return xy[0], xy[1], None

    # -- the mouse ----------------------------------------------------------------------
    def mousePressEvent(self, ev):
        if ev.button() == Qt.LeftButton and self.tool is not None:
            self._left = True
            self.tool.press(self, self.to_model(ev.position()), ev.modifiers())
            ev.accept()
            return
        if ev.button() == Qt.RightButton:
            self.context_requested.emit(self.to_model(ev.position()),
                                        ev.globalPosition().toPoint())
            ev.accept()
            return
        super().mousePressEvent(ev)

    def mouseMoveEvent(self, ev):
        xy = self.to_model(ev.position())
        self.hovered.emit(xy)
        if self._left and self.tool is not None:
            self.tool.move(self, xy, ev.modifiers())
            ev.accept()
            return
        super().mouseMoveEvent(ev)

    def mouseReleaseEvent(self, ev):
        if ev.button() == Qt.LeftButton and self._left:
            self._left = False
            if self.tool is not None:
                self.tool.release(self, self.to_model(ev.position()), ev.modifiers())
            ev.accept()
            return
        if ev.button() == Qt.RightButton:
            ev.accept()
            return
        super().mouseReleaseEvent(ev)

    def leaveEvent(self, ev):
        self.hovered.emit(None)
        super().leaveEvent(ev)


def _inside(p, ring) -> bool:
    """Whether p is inside the polygon ``ring`` (even-odd)."""
    x, y = p
    inside = False
    for (x1, y1), (x2, y2) in zip(ring, ring[1:] + ring[:1]):
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside
