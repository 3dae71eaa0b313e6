"""The study's plots (pyqtgraph): a measure against a parameter (a line), against two
parameters (a heat map), and a Monte Carlo sample's histogram and scatter."""
from __future__ import annotations

import numpy as np
import pyqtgraph as pg
from PySide6.QtWidgets import QComboBox, QHBoxLayout, QLabel, QVBoxLayout, QWidget

KINDS = ("line", "heat map", "histogram", "scatter")


class StudyPlot(QWidget):
    def __init__(self, parent=None):
        super().__init__(parent)
        self.study = self.table = None
        self.kind = QComboBox()
        self.kind.addItems(KINDS)
        self.x = QComboBox()
        self.x2 = QComboBox()
        self.y = QComboBox()
        row = QHBoxLayout()
        for label, w in (("plot:", self.kind), ("parameter:", self.x),
                         ("second parameter:", self.x2), ("measure:", self.y)):
            row.addWidget(QLabel(label))
            row.addWidget(w)
            w.currentIndexChanged.connect(self.redraw)
        row.addStretch()
        self.view = pg.PlotWidget()
        self.note = QLabel()
        layout = QVBoxLayout(self)
        layout.addLayout(row)
        layout.addWidget(self.view, 1)
        layout.addWidget(self.note)

    def set_study(self, study, table) -> None:
        self.study, self.table = study, table
        for box, names in ((self.x, study.names), (self.x2, study.names),
                           (self.y, list(study.measures))):
            box.blockSignals(True)
            box.clear()
            box.addItems(names)
            box.blockSignals(False)
        if len(study.names) > 1:
            self.x2.setCurrentIndex(1)
        self.kind.blockSignals(True)
        self.kind.setCurrentText("histogram" if study.mode == "sample" else
                                 "heat map" if len(study.names) > 1 else "line")
        self.kind.blockSignals(False)
        self.redraw()

    def redraw(self) -> None:
        """Draw the chosen plot; ``self.note`` says what (or why nothing)."""
        self.view.clear()
        t = self.table
        if t is None or not len(t) or not self.y.currentText():
            self.note.setText("no results yet")
            return
        ok = t.ok()
        y = t[self.y.currentText()][ok]
        x = t[self.x.currentText()][ok] if self.x.currentText() else None
        kind = self.kind.currentText()
        plot = self.view.getPlotItem()
        plot.setLabel("left", self.y.currentText())
        plot.setLabel("bottom", self.x.currentText())
        if kind == "histogram":
            counts, edges = np.histogram(y, bins=max(5, int(np.sqrt(max(1, y.size)))))
            self.view.addItem(pg.BarGraphItem(x0=edges[:-1], x1=edges[1:], height=counts,
                                              brush="b"))
            plot.setLabel("bottom", self.y.currentText())
            plot.setLabel("left", "variants")
        elif kind == "heat map":
            a, b = self.x.currentText(), self.x2.currentText()
            if not b or a == b:
                self.note.setText("a heat map needs two different parameters")
                return
            xs, ys = np.unique(t[a]), np.unique(t[b])
            grid = np.full((xs.size, ys.size), np.nan)
            m = t[self.y.currentText()]
            grid[np.searchsorted(xs, t[a]), np.searchsorted(ys, t[b])] = m
            self.heat = grid
            img = pg.ImageItem(np.nan_to_num(grid, nan=np.nanmin(grid) if np.isfinite(
                grid).any() else 0.0))
            img.setColorMap(pg.colormap.get("viridis"))
            w = (xs[-1] - xs[0]) or 1.0
            h = (ys[-1] - ys[0]) or 1.0
            img.setRect(float(xs[0]), float(ys[0]), float(w), float(h))
            self.view.addItem(img)
            plot.setLabel("left", b)
        elif kind == "scatter":
            self.view.addItem(pg.ScatterPlotItem(x=x, y=y, size=6))
        else:
            order = np.argsort(x, kind="stable")
            self.view.plot(x[order], y[order], symbol="o")
        self.note.setText(f"{kind}: {int(ok.sum())} variant(s) ok of {len(t)}")
