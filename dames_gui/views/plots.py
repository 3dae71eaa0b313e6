"""The chart of the results window: several curves, a legend, a crosshair read-out.

Curves are pyqtgraph PlotDataItems with automatic peak downsampling and clipping
to the view, so 10^5 points per curve stay fluid.  The read-out shows, for the x
under the cursor, every curve's value at its nearest point (for an XY path, the
point of the path nearest to the cursor).
"""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt

from .result_series import Series

#: distinct colours of a colour-blind-safe palette (Okabe-Ito), then pyqtgraph's hues
PALETTE = [(0, 114, 178), (213, 94, 0), (0, 158, 115), (204, 121, 167), (86, 180, 233),
           (230, 159, 0), (0, 0, 0), (240, 228, 66)]


def colour(i: int):
    return PALETTE[i] if i < len(PALETTE) else pg.intColor(i, hues=12)


class CurvePlot(pg.PlotWidget):
    """``set_series(list[Series], title)`` replaces the curves; ``read_out_at(x, y)``
    gives the text the crosshair shows (also called on every mouse move)."""

    def __init__(self, parent=None):
        super().__init__(parent, background="w")
        self.plotItem.showGrid(x=True, y=True, alpha=0.2)
        for side in ("left", "bottom"):   # the label has the unit: no '(x0.001)' added
            self.getAxis(side).enableAutoSIPrefix(False)
        self.legend = self.plotItem.addLegend(offset=(10, 10), labelTextColor=(20, 20, 20),
                                              brush=pg.mkBrush(255, 255, 255, 210))
        self.series: list[Series] = []
        self.curves: list[pg.PlotDataItem] = []
        pen = pg.mkPen((120, 120, 120), width=1, style=Qt.DashLine)
        self.vline = pg.InfiniteLine(angle=90, movable=False, pen=pen)
        self.hline = pg.InfiniteLine(angle=0, movable=False, pen=pen)
        for line in (self.vline, self.hline):
            line.setVisible(False)
            self.addItem(line, ignoreBounds=True)
        self.readout = pg.TextItem(color=(20, 20, 20), anchor=(0, 0),
                                   fill=pg.mkBrush(255, 255, 255, 220))
        self.readout.setZValue(20)
        self.readout.setVisible(False)
        self.addItem(self.readout, ignoreBounds=True)
        self.scene().sigMouseMoved.connect(self._mouse_moved)

    def set_series(self, series: list[Series], title: str = "", equal_axes: bool = False):
        for c in self.curves:
            self.removeItem(c)
        self.legend.clear()
        self.series, self.curves = list(series), []
        for i, s in enumerate(self.series):
            c = pg.PlotDataItem(s.x, s.y, name=s.name, pen=pg.mkPen(colour(i), width=2),
                                connect="finite", skipFiniteCheck=False)
            self.addItem(c)   # first: clipping asks the item's view box for the range
            if s.t is None:   # an XY path is not ordered in x: no clipping or decimation
                c.setDownsampling(auto=True, method="peak")
                c.setClipToView(True)
            self.curves.append(c)
        self.setTitle(title)
        first = self.series[0] if self.series else None
        self.setLabel("bottom", first.x_label if first else "")
        ylabels = sorted({s.y_label for s in self.series})
        self.setLabel("left", " / ".join(ylabels))
        self.setAspectLocked(equal_axes)
        self.enableAutoRange()
        self.autoRange()

    # -- the crosshair -----------------------------------------------------------------
    def _mouse_moved(self, scene_pos):
        vb = self.plotItem.vb
        if not self.series or not vb.sceneBoundingRect().contains(scene_pos):
            for item in (self.vline, self.hline, self.readout):
                item.setVisible(False)
            return
        p = vb.mapSceneToView(scene_pos)
        self.show_read_out(p.x(), p.y())

    def show_read_out(self, x: float, y: float) -> str:
        text = self.read_out_at(x, y)
        self.vline.setPos(x)
        self.hline.setPos(y)
        (x0, x1), (y0, y1) = self.plotItem.vb.viewRange()
        self.readout.setText(text)
        self.readout.setPos(x0, y1)
        for item in (self.vline, self.hline, self.readout):
            item.setVisible(True)
        return text

    def read_out_at(self, x: float, y: float) -> str:
        """The values under the cursor, one line per curve."""
        lines = []
        for s in self.series:
            if s.t is None:
                i = nearest_index(s.x, x)
                if i is None:
                    continue
                lines.append(f"{s.name}: {s.y_label.split(' (')[0]} = {s.y[i]:.6g} "
                             f"at {s.x_label.split(' (')[0]} = {s.x[i]:.6g}")
            else:
                d = np.hypot(s.x - x, s.y - y)
                if not np.isfinite(d).any():
                    continue
                i = int(np.nanargmin(d))
                lines.append(f"{s.name}: x = {s.x[i]:.6g}, y = {s.y[i]:.6g} "
                             f"at t = {s.t[i]:.6g}")
        return "\n".join(lines)


def nearest_index(xs: np.ndarray, x: float) -> int | None:
    """Index of the sample nearest x (xs ascending, as a time axis is)."""
    n = len(xs)
    if n == 0:
        return None
    i = int(np.searchsorted(xs, x))
    if i <= 0:
        return 0
    if i >= n:
        return n - 1
    return i if abs(xs[i] - x) < abs(xs[i - 1] - x) else i - 1
