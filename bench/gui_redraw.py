"""Case 7, run in its own process (``python -m bench.gui_redraw ...``).

``redraw POINTS REPEATS`` (also the old form ``POINTS REPEATS``): redraw time of a
pyqtgraph plot of POINTS points.  Each redraw gives the curve new data and repaints the
plot synchronously (``viewport().repaint()``: the view's own widget, where the items are
drawn), the work of one animation frame.  Prints JSON seconds.

``large PROJECT``: what a user does with a large model in the desktop program, each step
timed to its end (the widgets painted synchronously): the core's own reading and check
of the file (the part of the opening that is not the GUI's), opening the project (read,
check, the data editor and its picture), the main window's first paint, every data page, the
run (the analysis thread and the results handed back), the results window's opening
and first paint, switching to each of its presentations (each painted), and the
simulation window's opening.  Prints one JSON line per step as it ends
(``{"step": ..., "s": ..., "cpu_s": ..., "rss_mb": ...}``: wall and CPU seconds, the
CPU time the process's, all its threads'; the peak resident memory so far), so a step
that hangs leaves the ones before it to read.  On a machine shared with other work the
wall time of a step grows and its CPU time much less: both are reported.
"""
from __future__ import annotations

import json
import os
import resource
import sys
import time


def redraw(points=100_000, repeats=5):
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


def peak_rss_mb() -> float:
    """The process's peak resident memory (Linux reports KiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def large(path):
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtWidgets import QApplication
    from dames_gui import records as rk
    from dames_gui.app import configure_application, run_to_end, use_private_settings
    use_private_settings()
    app = QApplication.instance() or QApplication([])
    configure_application(app)
    from dames_gui.main_window import MainWindow
    import pyqtgraph  # noqa: F401  (imported by the views on first use: not timed)

    def painted(widget):
        app.processEvents()
        widget.repaint()
        app.processEvents()
        return widget

    def step(name, fn):
        t0, c0 = time.perf_counter(), time.process_time()
        value = fn()
        print(json.dumps({"step": name, "s": time.perf_counter() - t0,
                          "cpu_s": time.process_time() - c0, "rss_mb": peak_rss_mb()}),
              flush=True)
        return value

    from dames_core import api, prepare
    # the core's part of opening, alone (the file read, the check), to read "open" by
    model = step("open: the core reads the file", lambda: api.load(path))
    step("open: the core checks the model", lambda: prepare(model))
    del model
    window = MainWindow()
    window.resize(1280, 800)
    ok = step("open", lambda: window.project.open_path(path, ask=False))
    if not ok:
        raise SystemExit(f"cannot open {path}")
    step("first paint", lambda: (window.show(), painted(window)))
    for kind in rk.KINDS:
        step(f"data page {kind.key}", lambda: (window.show_page(kind.key), painted(window)))
    step("run", lambda: run_to_end(window))

    def child(opener):
        w = opener()
        w.resize(1100, 750)
        return painted(w)
    results = step("results window", lambda: child(window.show_results))
    for key in results.presentation_keys():
        step(f"presentation {key}", lambda: (results.set_presentation(key),
                                              painted(results)))
    step("simulation window", lambda: child(window.show_simulation))
    window.close_without_asking()


def main(argv):
    if argv and argv[0] == "large":
        return large(argv[1])
    if argv and argv[0] == "redraw":
        argv = argv[1:]
    return redraw(int(argv[0]), int(argv[1]))


if __name__ == "__main__":
    main(sys.argv[1:])
