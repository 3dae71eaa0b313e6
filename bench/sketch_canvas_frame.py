"""Case 12 on the desktop: one frame of a drag in the sketch's move mode on the 21-link
ladder (bench/sketch_drag.py), as the user sees it: the mouse move given to the canvas
(QTest on its viewport), ``Poser.drag_point`` solving the pose, the drawing moved, the
traced paths extended, and the canvas painted: the events Qt then runs (it paints what
changed), and apart a forced repaint of the whole canvas (axes and grid too).

``QT_QPA_PLATFORM=offscreen python3 -m bench.sketch_canvas_frame``: one JSON line, the
median and the worst of the frames of one turn of the crank, in milliseconds (the
issue's budget is 16 ms a frame); bench case 12 runs it in a process of its own.  A
benchmark, not a test.
"""
from __future__ import annotations

import json
import math
import statistics
import time


def main(frames: int = 120) -> dict:
    from PySide6.QtCore import Qt
    from PySide6.QtTest import QTest
    from PySide6.QtWidgets import QApplication

    from dames_gui.document import Document
    from dames_gui.sketch.page import SketchPage
    from bench.sketch_drag import ladder

    app = QApplication.instance() or QApplication([])
    doc = Document()
    page = SketchPage(doc)
    page.resize(1200, 800)
    page.show()
    page.sketch.apply(ladder(20))
    page.canvas.fit_all()
    app.processEvents()
    page.set_tool("move")
    canvas, vp = page.canvas, page.canvas.viewport()
    (x0, y0), (px, py) = page.sketch.data["points"]["U0"], page.sketch.data["points"]["X0"]
    r, a0 = math.hypot(x0 - px, y0 - py), math.atan2(y0 - py, x0 - px)
    QTest.mousePress(vp, Qt.LeftButton, Qt.NoModifier, canvas.to_pixel(x0, y0))
    times, full = [], []
    for k in range(1, frames + 1):
        a = a0 + 2 * math.pi * k / frames
        pixel = canvas.to_pixel(px + r * math.cos(a), py + r * math.sin(a))
        t = time.perf_counter()
        QTest.mouseMove(vp, pixel)
        app.processEvents()
        times.append(1e3 * (time.perf_counter() - t))
        t = time.perf_counter()
        vp.repaint()
        full.append(1e3 * (time.perf_counter() - t))
    QTest.mouseRelease(vp, Qt.LeftButton, Qt.NoModifier, pixel)
    out = {"links": len(page.sketch.data["links"]), "frames": frames,
           "median_ms": statistics.median(times), "worst_ms": max(times),
           "full_repaint_median_ms": statistics.median(full),
           "stopped": page.tools["move"].stopped, "message": page.message.text()}
    return out


if __name__ == "__main__":
    print(json.dumps(main()))
