"""Diagrams on the structure (the "Structure" presentation): normal force, shear and
bending moment drawn along every elastic element, the deflected shape, the reactions.

The numbers are :mod:`dames_core.diagrams`' (one home); this module only draws them.
Conventions (docs/theory.md, "Diagrams on the structure"): N and V are drawn on the
side of the element's normal n where they are positive; M on the side of its
stretched fibres (the tension side), whichever way the element runs.  A diagram's
largest ordinate is an eighth of the structure's size (times the size factor), the
deflected shape is drawn at a scale factor (default: the largest deflection a tenth
of the structure's size, a 1-2-5 number).

Large frames stay fast: every kind of thing is one pyqtgraph item (or a few: one
fill per colour), built from whole arrays, never one item per element; only the
reaction values and the two extremes carry text items (at most MAX_LABELS).
"""
from __future__ import annotations

import html

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor, QPainterPath, QPen
from PySide6.QtWidgets import (QCheckBox, QComboBox, QDoubleSpinBox, QGraphicsPathItem,
                               QHBoxLayout, QLabel, QSizePolicy, QSpinBox, QVBoxLayout, QWidget)

from dames_core.diagrams import FORCES, StructureDiagrams, has_diagrams
from dames_core.errors import DamesError

from . import result_series as rs

#: the presentation's key in the results window
STRUCTURE = "structure"
#: what the page can draw: key -> title
KINDS = {"M": "Bending moment M", "V": "Shear force V", "N": "Normal force N",
         "deflected": "Deflected shape"}
POSITIVE, NEGATIVE = (0, 114, 178), (213, 94, 0)       # Okabe-Ito blue, vermillion
STRUCTURE_PEN = pg.mkPen((60, 60, 60), width=2)
UNDEFORMED_PEN = pg.mkPen((150, 150, 150), width=1, style=Qt.DashLine)
DEFLECTED_PEN = pg.mkPen((213, 94, 0), width=2.5)
REACTION_PEN = pg.mkPen((0, 130, 60), width=2)
FILL_ALPHA = 120
MAGNITUDE_BINS = 6          # colour by magnitude: this many classes (one fill item each)
MAX_LABELS = 24             # reaction values written on the drawing (the largest first)
DIAGRAM_SIZE = 0.125        # largest ordinate / structure size
SAMPLES = 9                 # points of the deflected shape per element (3 above LARGE)
LARGE = 20000


def nice_scale(biggest: float, extent: float, fraction: float = 0.1) -> float:
    """A 1-2-5 scale factor that draws ``biggest`` as about ``fraction`` of ``extent``
    (1 when either is not positive)."""
    if not biggest > 0 or not extent > 0:
        return 1.0
    raw = fraction * extent / biggest
    decade = 10.0 ** np.floor(np.log10(raw))
    return float(max(m for m in (1, 2, 5, 10) if m * decade <= raw * 1.0000001) * decade)


def structure_presentation(presentations: list, results, model) -> None:
    """Add the Structure presentation to a results window's list when the results have
    element loads to draw: first for a static analysis (one output step: nothing to
    chart against time), else after the element forces."""
    if not has_diagrams(results, model):
        return
    p = rs.Presentation(STRUCTURE, "Structure: diagrams, deflected shape, reactions",
                        equal_axes=True)
    if results.n == 1:
        presentations.insert(0, p)
        return
    keys = [q.key for q in presentations]
    presentations.insert(keys.index("forces") + 1 if "forces" in keys else 0, p)


def _extent(d) -> float:
    pts = np.concatenate([d.start, d.end])
    span = float(np.ptp(pts, axis=0).max()) if len(pts) else 0.0
    return span if span > 0 else float(np.max(d.length, initial=1.0))


def default_scale(d) -> float:
    """The deflection scale that draws the largest deflection (ends and quarter
    points) as a tenth of the structure's size."""
    u = d.deflection(np.linspace(0, 1, 5)).reshape(-1, 2)
    return nice_scale(float(np.nanmax(np.hypot(u[:, 0], u[:, 1]), initial=0.0)), _extent(d))


def _colour(rgb, alpha=255) -> QColor:
    return QColor(int(rgb[0]), int(rgb[1]), int(rgb[2]), alpha)


class StructureDrawing:
    """The items of the diagrams on a PlotWidget (one per kind; see the module
    docstring).  ``undeformed``: draw the structure's lines too (not over a mechanism
    drawing that has its own)."""

    def __init__(self, plot: pg.PlotWidget, undeformed: bool = True):
        self.plot = plot
        self.frame = pg.PlotCurveItem(connect="pairs", pen=STRUCTURE_PEN) if undeformed \
            else None
        self.outline = pg.PlotCurveItem(connect="pairs", pen=pg.mkPen((40, 40, 40), width=1))
        self.deflected = pg.PlotCurveItem(pen=DEFLECTED_PEN)
        self.undeformed = pg.PlotCurveItem(connect="pairs", pen=UNDEFORMED_PEN)
        self.arrows = pg.PlotCurveItem(connect="pairs", pen=REACTION_PEN)
        self.marks = pg.ScatterPlotItem(size=9, brush=pg.mkBrush(20, 20, 20),
                                        pen=pg.mkPen("w", width=1))
        self.fills: list[QGraphicsPathItem] = []
        self.labels: list[pg.TextItem] = []
        for z, item in enumerate((self.frame, self.undeformed, self.outline, self.deflected,
                                  self.arrows, self.marks)):
            if item is not None:
                item.setZValue(10 + z)
                plot.addItem(item)
        self.diagrams = None
        self.kind = "M"
        self.scale = 1.0                # of the deflected shape
        self.factor = 0.0               # of the diagram shown: length per unit of value
        self.legend_rows: list[tuple] = []   # (rgb or None, text), what the legend says

    # -- drawing ----------------------------------------------------------------------
    def clear(self) -> None:
        for item in (self.outline, self.deflected, self.undeformed, self.arrows):
            item.setData([], [])
        self.marks.setData([], [])
        if self.frame is not None:
            self.frame.setData([], [])
        self._set_fills([])
        self._set_labels([])
        self.legend_rows = []

    def draw(self, d, kind: str, units: str, *, scale: float | None = None,
             magnitude: bool = False, reactions: bool = True, size: float = 1.0) -> None:
        """Draw the Diagrams ``d``: a force diagram (``kind`` 'N', 'V', 'M') or the
        deflected shape ('deflected', at ``scale``); coloured by sign, or by magnitude."""
        self.clear()
        self.diagrams, self.kind = d, kind
        if self.frame is not None:
            self._pairs(self.frame, np.stack([d.start, d.end], axis=1))
        labels = []
        if kind == "deflected":
            self.scale = float(scale if scale is not None else default_scale(d))
            self._draw_deflected(d, units)
        else:
            labels += self._draw_forces(d, kind, units, magnitude, size)
        if reactions:
            labels += self._draw_reactions(d, units)
        self._set_labels(labels)

    def _draw_forces(self, d, kind, units, magnitude, size) -> list:
        v = d.ends(kind)
        name, dim = FORCES[kind]
        u = rs.unit(units, dim)
        biggest = float(np.abs(v).max(initial=0.0))
        self.factor = f = size * DIAGRAM_SIZE * _extent(d) / biggest if biggest > 0 else 0.0
        side = -d.n if kind == "M" else d.n                 # M on the tension side
        a, b, v0, v1 = d.start, d.end, v[:, 0], v[:, 1]
        cross = v0 * v1 < 0                                 # split where the sign changes
        t = np.where(cross, v0 / np.where(cross, v0 - v1, 1.0), 1.0)
        z = a + t[:, None] * (b - a)
        p0 = np.concatenate([a, z[cross]])
        p1 = np.concatenate([np.where(cross[:, None], z, b), b[cross]])
        w0 = np.concatenate([v0, np.zeros(int(cross.sum()))])
        w1 = np.concatenate([np.where(cross, 0.0, v1), v1[cross]])
        s = np.concatenate([side, side[cross]])
        q0, q1 = p0 + (f * w0)[:, None] * s, p1 + (f * w1)[:, None] * s
        quads = np.stack([p0, p1, q1, q0], axis=1)          # (k, 4, 2)
        value = np.where(np.abs(w0) >= np.abs(w1), w0, w1)  # the piece's largest value
        self._pairs(self.outline, np.concatenate(
            [np.stack([q0, q1], axis=1),
             np.stack([a, a + (f * v0)[:, None] * side], axis=1),
             np.stack([b, b + (f * v1)[:, None] * side], axis=1)]))
        symbol = kind
        title = f"{name} {symbol}" + (f" ({u})" if u else "")
        rows = [(None, title + (", drawn on the tension side" if kind == "M" else
                                ", drawn positive on the side of n"))]
        if magnitude and biggest > 0:
            edges = np.linspace(0.0, biggest, MAGNITUDE_BINS + 1)
            cls = np.minimum((np.abs(value) / biggest * MAGNITUDE_BINS).astype(int),
                             MAGNITUDE_BINS - 1)
            cmap = pg.colormap.get("viridis")
            groups = []
            for k in range(MAGNITUDE_BINS):
                rgb = cmap.map(0.15 + 0.8 * k / max(MAGNITUDE_BINS - 1, 1), mode="byte")[:3]
                groups.append((rgb, quads[cls == k]))
                rows.append((rgb, f"|{symbol}| {edges[k]:.3g} to {edges[k + 1]:.3g}"))
        else:
            groups = [(POSITIVE, quads[value >= 0]), (NEGATIVE, quads[value < 0])]
            rows += [(POSITIVE, f"{symbol} > 0"), (NEGATIVE, f"{symbol} < 0")]
        self._set_fills(groups)
        (hi_e, hi_end, hi), (lo_e, lo_end, lo) = d.extreme(kind)
        labels, marks = [], []
        for e, end, val, what in ((hi_e, hi_end, hi, "max"), (lo_e, lo_end, lo, "min")):
            if (val <= 0) if what == "max" else (val >= 0):
                continue            # the largest positive and the most negative value
            base = d.start[e] if end == 0 else d.end[e]
            at = base + f * val * side[e]
            marks.append(at)
            labels.append((at, f"{what} {symbol} = {val:.4g} {u}\n"
                               f"element {int(d.numbers[e])}, "
                               f"{'initial' if end == 0 else 'terminal'} end", (0, 0, 0)))
        self.marks.setData(pos=np.array(marks) if marks else np.zeros((0, 2)))
        rows.append((None, f"max {symbol} = {hi:.4g}, min {symbol} = {lo:.4g} {u}"))
        self.legend_rows = rows
        return labels

    def _draw_deflected(self, d, units) -> None:
        k = SAMPLES if d.numbers.size <= LARGE else 3
        xi = np.linspace(0.0, 1.0, k)
        pts = d.deflected(self.scale, xi).reshape(-1, 2)
        connect = np.ones(len(pts), dtype=bool)
        connect[k - 1::k] = False
        self.deflected.setData(pts[:, 0], pts[:, 1], connect=connect)
        if self.frame is not None:      # the structure as it was: dashed under the shape
            self.frame.setData([], [])
            self._pairs(self.undeformed, np.stack([d.start, d.end], axis=1))
        u = np.hypot(*d.displacement.reshape(-1, 2).T)
        i = int(np.argmax(u))
        lu = rs.unit(units, "length")
        self.legend_rows = [
            (None, f"deflected shape x {self.scale:g} (cubic between the ends)"),
            (DEFLECTED_PEN.color().getRgb()[:3], "deflected"),
            ((150, 150, 150), "undeformed"),
            (None, f"largest end displacement {u[i]:.4g} {lu}, element "
                   f"{int(d.numbers[i // 2])}")]

    def _draw_reactions(self, d, units) -> list:
        R = d.reactions
        if not len(R.value):
            return []
        ext = _extent(d)
        fu, mu = rs.unit(units, "force"), rs.unit(units, "moment")
        force = ~R.moment & (np.abs(R.value) > 0)
        segs = []
        big = float(np.abs(R.value[force]).max(initial=0.0))
        if force.any():
            dirn = R.direction[force] * np.sign(R.value[force])[:, None]
            length = 0.1 * ext * (0.4 + 0.6 * np.abs(R.value[force]) / big)
            head = R.position[force]
            tail = head - length[:, None] * dirn
            h = 0.025 * ext
            for ang in (0.4, -0.4):
                c, s = np.cos(ang), np.sin(ang)
                rot = np.stack([c * dirn[:, 0] - s * dirn[:, 1],
                                s * dirn[:, 0] + c * dirn[:, 1]], axis=1)
                segs.append(np.stack([head, head - h * rot], axis=1))
            segs.append(np.stack([tail, head], axis=1))
        mom = R.moment & (np.abs(R.value) > 0)
        r = 0.045 * ext
        for p, val in zip(R.position[mom], R.value[mom]):
            ang = np.linspace(0.3, 5.2, 16) * (1 if val > 0 else -1)
            arc = p + r * np.stack([np.cos(ang), np.sin(ang)], axis=1)
            segs.append(np.stack([arc[:-1], arc[1:]], axis=1))
            end, before = arc[-1], arc[-3]
            dirn = (end - before) / np.hypot(*(end - before))
            for a2 in (2.6, -2.6):
                c, s = np.cos(a2), np.sin(a2)
                segs.append(np.array([[end, end + 0.5 * r * np.array(
                    [c * dirn[0] - s * dirn[1], s * dirn[0] + c * dirn[1]])]]))
        if segs:
            self._pairs(self.arrows, np.concatenate(segs))
        labels = []
        order = np.argsort(-np.abs(R.value), kind="stable")[:MAX_LABELS]
        for i in order:
            if R.value[i] == 0:
                continue
            if R.moment[i]:
                at = R.position[i] + np.array([r, -r])
                text = f"{R.value[i]:.4g} {mu}"
            else:
                length = 0.1 * ext * (0.4 + 0.6 * abs(R.value[i]) / big)
                at = R.position[i] - length * R.direction[i] * np.sign(R.value[i])
                text = f"{abs(R.value[i]):.4g} {fu}"
            labels.append((at, text, REACTION_PEN.color().getRgb()[:3]))
        self.legend_rows = self.legend_rows + [
            (REACTION_PEN.color().getRgb()[:3], f"reactions ({fu}, {mu})")]
        return labels

    # -- items ------------------------------------------------------------------------------
    @staticmethod
    def _pairs(item, segments) -> None:
        pts = np.asarray(segments, float).reshape(-1, 2)
        item.setData(pts[:, 0], pts[:, 1])

    def _set_fills(self, groups) -> None:
        """One filled path per colour: the quads (k, 4, 2) of each group, all wound the
        same way (so a fill rule never cuts holes where diagrams overlap)."""
        while len(self.fills) < len(groups):
            item = QGraphicsPathItem()
            item.setPen(QPen(Qt.NoPen))
            item.setZValue(8)
            self.plot.addItem(item)
            self.fills.append(item)
        for k, item in enumerate(self.fills):
            if k >= len(groups) or not len(groups[k][1]):
                item.setPath(QPainterPath())
                continue
            rgb, quads = groups[k]
            x, y = quads[..., 0], quads[..., 1]
            area = (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)
            quads = np.where((area < 0)[:, None, None], quads[:, ::-1], quads)
            closed = np.concatenate([quads, quads[:, :1]], axis=1)     # (k, 5, 2)
            connect = np.ones(closed.shape[:2], dtype=bool)
            connect[:, -1] = False
            path = pg.arrayToQPath(closed[..., 0].ravel(), closed[..., 1].ravel(),
                                   connect=connect.ravel())
            path.setFillRule(Qt.WindingFill)
            item.setPath(path)
            item.setBrush(QBrush(_colour(rgb, FILL_ALPHA)))

    def _set_labels(self, labels) -> None:
        for item in self.labels:
            self.plot.removeItem(item)
        self.labels = []
        for at, text, rgb in labels:
            item = pg.TextItem(text, color=rgb, anchor=(0.5, 1.1),
                               fill=pg.mkBrush(255, 255, 255, 200))
            item.setZValue(30)
            item.setPos(float(at[0]), float(at[1]))
            self.plot.addItem(item)
            self.labels.append(item)

    # -- reading --------------------------------------------------------------------------
    def nearest(self, x: float, y: float):
        """(element index, x / L) of the element nearest the point, or None."""
        d = self.diagrams
        if d is None or not d.numbers.size:
            return None
        p = np.array([x, y]) - d.start
        xi = np.clip((p * d.e).sum(axis=1) / d.length, 0.0, 1.0)
        gap = np.hypot(*(p - (xi * d.length)[:, None] * d.e).T)
        i = int(np.argmin(gap))
        return i, float(xi[i])

    def read_out(self, x: float, y: float, units: str) -> str:
        """What the element nearest the point carries: its end values and the value
        under the cursor."""
        hit = self.nearest(x, y)
        if hit is None:
            return ""
        i, xi = hit
        d = self.diagrams
        lu, fu, mu = (rs.unit(units, k) for k in ("length", "force", "moment"))
        L = float(d.length[i])
        lines = [f"element {int(d.numbers[i])}: x = {xi * L:.4g} of {L:.4g} {lu}",
                 f"N = {d.N[i]:.6g} {fu}, V = {d.V[i]:.6g} {fu}",
                 f"M = {d.M[i, 0]:.6g} (initial end) to {d.M[i, 1]:.6g} {mu} (terminal "
                 f"end); here {float(d.moment([xi])[i, 0]):.6g} {mu}"]
        u = d.deflection([xi])[i, 0]
        lines.append(f"deflection here ({u[0]:.4g}, {u[1]:.4g}) {lu}")
        return "\n".join(lines)


class StructureView(pg.PlotWidget):
    """The structure drawn alone, with its legend and the hover read-out."""

    def __init__(self, parent=None):
        super().__init__(parent, background="w")
        self.setAspectLocked(True)
        self.showGrid(x=True, y=True, alpha=0.12)
        self.setMenuEnabled(False)
        for side in ("left", "bottom"):
            self.getAxis(side).enableAutoSIPrefix(False)
        self.drawing = StructureDrawing(self)
        self.units = "SI"
        self.legend = None
        self.readout = pg.TextItem(color=(20, 20, 20), anchor=(0, 1),
                                   fill=pg.mkBrush(255, 255, 240, 230))
        self.readout.setZValue(40)
        self.readout.setVisible(False)
        self.addItem(self.readout, ignoreBounds=True)
        self.scene().sigMouseMoved.connect(self._mouse_moved)

    def show_diagrams(self, d, kind: str, units: str, fit: bool = True, **options) -> None:
        self.units = units
        self.drawing.draw(d, kind, units, **options)
        self._legend(self.drawing.legend_rows)
        lu = rs.unit(units, "length")
        self.setLabel("bottom", rs.labelled("x", lu))
        self.setLabel("left", rs.labelled("y", lu))
        if fit:
            self.fit(d)

    def fit(self, d) -> None:
        pts = np.concatenate([d.start, d.end])
        (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
        m = 0.22 * _extent(d)     # room for the diagrams and the arrows
        self.setRange(xRange=(x0 - m, x1 + m), yRange=(y0 - m, y1 + m), padding=0.02)

    def _legend(self, rows) -> None:
        # beside the view box, in the plot's layout: it never hides part of the drawing
        layout = self.plotItem.layout
        if self.legend is not None:
            layout.removeItem(self.legend)
            self.legend.scene().removeItem(self.legend)
        self.legend = pg.LegendItem(offset=None, labelTextColor=(20, 20, 20),
                                    brush=pg.mkBrush(255, 255, 255, 215),
                                    pen=pg.mkPen((160, 160, 160)))
        self.legend.setSizePolicy(QSizePolicy.Fixed, QSizePolicy.Fixed)
        layout.addItem(self.legend, 2, 3, alignment=Qt.AlignTop)
        for rgb, text in rows:
            if rgb is None:
                sample = pg.PlotDataItem(pen=None)
            else:
                sample = pg.PlotDataItem(pen=pg.mkPen(rgb, width=2), fillLevel=0,
                                         fillBrush=pg.mkBrush(*rgb, FILL_ALPHA))
            self.legend.addItem(sample, html.escape(text))

    def legend_text(self) -> list[str]:
        return [text for _rgb, text in self.drawing.legend_rows]

    def read_out_at(self, x: float, y: float) -> str:
        return self.drawing.read_out(x, y, self.units)

    def _mouse_moved(self, scene_pos):
        vb = self.plotItem.vb
        if self.drawing.diagrams is None or not vb.sceneBoundingRect().contains(scene_pos):
            self.readout.setVisible(False)
            return
        p = vb.mapSceneToView(scene_pos)
        self.readout.setText(self.read_out_at(p.x(), p.y()))
        self.readout.setPos(p.x(), p.y())
        self.readout.setVisible(True)


class StructurePage(QWidget):
    """The Structure presentation: what to draw, at which output step, and the drawing
    (``picture()``: what is printed and exported, without the controls)."""

    def __init__(self, results, model, assembly=None, parent=None):
        super().__init__(parent)
        self.results, self.model = results, model
        self.units = model.settings.units
        self.source = None
        self.error = ""
        try:
            if assembly is None:
                from dames_core.assembly import prepare
                assembly = prepare(model)[1]
            if assembly is None:
                raise DamesError("the model has errors: check it to draw its structure")
            self.source = StructureDiagrams(results, assembly)
        except DamesError as exc:
            self.error = str(exc)
        self.row = self._last_row()
        self._build()
        self.redraw(fit=True)

    def _last_row(self) -> int:
        ok = np.isfinite(self.results.element_loads).all(axis=(1, 2))
        rows = np.flatnonzero(ok)
        return int(rows[-1]) if rows.size else self.results.n - 1

    def _build(self):
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        bar = QHBoxLayout()
        self.kind_box = QComboBox()
        for key, title in KINDS.items():
            self.kind_box.addItem(title, key)
        self.kind_box.currentIndexChanged.connect(lambda _i: self.redraw())
        self.colour_box = QCheckBox("Colour by magnitude")
        self.colour_box.toggled.connect(lambda _on: self.redraw(fit=False))
        self.reactions_box = QCheckBox("Reactions", checked=True)
        self.reactions_box.toggled.connect(lambda _on: self.redraw(fit=False))
        self.size_box = QDoubleSpinBox(decimals=2, minimum=0.05, maximum=20.0, value=1.0,
                                       singleStep=0.25, prefix="size x ")
        self.size_box.valueChanged.connect(lambda _v: self.redraw(fit=False))
        self.scale_box = QDoubleSpinBox(decimals=3, minimum=1e-6, maximum=1e15, value=1.0,
                                        prefix="deflections x ")
        self.scale_box.setStepType(QDoubleSpinBox.AdaptiveDecimalStepType)
        if self.source is not None:
            self.scale_box.setValue(self.source_default_scale())
        self.scale_box.valueChanged.connect(lambda _v: self.redraw(fit=False))
        self.step_box = QSpinBox(minimum=1, maximum=max(self.results.n, 1),
                                 value=self.row + 1, prefix="step ")
        self.step_box.valueChanged.connect(lambda v: self.set_row(v - 1))
        self.step_label = QLabel()
        for w in (QLabel("Draw"), self.kind_box, self.colour_box, self.size_box,
                  self.scale_box, self.reactions_box, self.step_box, self.step_label):
            bar.addWidget(w)
        bar.addStretch(1)
        self.step_box.setVisible(self.results.n > 1)
        lay.addLayout(bar)
        self.view = StructureView()
        lay.addWidget(self.view, 1)
        self.message = QLabel(self.error, wordWrap=True)
        self.message.setVisible(bool(self.error))
        lay.addWidget(self.message)

    def source_default_scale(self) -> float:
        try:
            return default_scale(self.source.at(self.row))
        except DamesError:
            return 1.0

    # -- what is shown --------------------------------------------------------------------
    @property
    def kind(self) -> str:
        return self.kind_box.currentData()

    def set_kind(self, kind: str) -> None:
        self.kind_box.setCurrentIndex(list(KINDS).index(kind))   # -> redraw

    def set_units(self, units: str) -> None:
        if units != self.units:
            self.units = units
            self.redraw(fit=False)

    def set_row(self, row: int) -> None:
        self.row = int(np.clip(row, 0, self.results.n - 1))
        if self.step_box.value() != self.row + 1:
            self.step_box.setValue(self.row + 1)   # -> here again
            return
        self.redraw(fit=False)

    def diagrams(self):
        """The Diagrams shown (None, with ``error`` saying why, when there are none)."""
        if self.source is None:
            return None
        try:
            d = self.source.at(self.row)
        except DamesError as exc:
            self.error = str(exc)
            return None
        self.error = ""
        return d

    def redraw(self, fit: bool = True) -> None:
        d = self.diagrams()
        self.message.setText(self.error)
        self.message.setVisible(bool(self.error))
        if d is None:
            self.view.drawing.clear()
            return
        self.step_label.setText(rs.time_axis(self.results, self.units).split(" (")[0] +
                                f" = {d.time:.4g}")
        self.view.show_diagrams(d, self.kind, self.units, fit=fit,
                                scale=self.scale_box.value(),
                                magnitude=self.colour_box.isChecked(),
                                reactions=self.reactions_box.isChecked(),
                                size=self.size_box.value())

    def picture(self):
        """The widget printing and export draw: the drawing, not the controls."""
        return self.view

    def title(self) -> str:
        return f"Structure: {KINDS[self.kind].lower()}"

    def series(self) -> list:
        """The table of the page: per elastic element, N, V and M at both ends."""
        d = self.diagrams()
        if d is None:
            return []
        fu, mu = rs.unit(self.units, "force"), rs.unit(self.units, "moment")
        x = d.numbers.astype(float)
        cols = (("N", d.N, rs.labelled("normal force", fu)),
                ("V", d.V, rs.labelled("shear force", fu)),
                ("M initial end", d.M[:, 0], rs.labelled("bending moment", mu)),
                ("M terminal end", d.M[:, 1], rs.labelled("bending moment", mu)))
        return [rs.Series(name, x, y, "element", label) for name, y, label in cols]
