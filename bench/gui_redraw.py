"""Case 7b, run in its own process: redraw time of a pyqtgraph plot of 1e5 points.

Each redraw gives the curve new data and repaints the plot synchronously
(``viewport().repaint()``: the view's own widget, where the items are drawn), the work of one animation frame.  Prints JSON seconds.
"""
from __future__ import annotations

import json
import sys
import time


def main(points=100_000, repeats=5):
    import numpy as np
    import pyqtgraph as pg
    from PySide6.QtWidgets import QApplication
    app = QApplication.instance() or QApplication([])
    w = pg.PlotWidget()
    w.resize(1000, 700)
    w.show()
    x = np.linspace(0.0, 100.0, points)
    curve = w.plot(x, np.sin(x))
    app.processEvents()
    times = []
    for r in range(repeats):
        y = np.sin(x + 0.1 * (r + 1))
        t0 = time.perf_counter()
        curve.setData(x, y)
        w.viewport().repaint()
        times.append(time.perf_counter() - t0)
    print(json.dumps({"points": points, "times": times}))


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]))
