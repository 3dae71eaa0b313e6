"""Soak: every example run many times in one process must not grow the memory, and a
10^6-step run must fit a fixed memory budget when its output is decimated.

    python3 bench/soak.py                 # 100 runs of every example + the 10^6-step run
    python3 bench/soak.py --runs 3 --steps 20000
    python3 bench/soak.py --gui           # a desktop session: 100 runs of Example 5, each
                                          # followed by opening both result windows

Memory is measured with tracemalloc (Python allocations, numpy arrays included): the
traced size after the first traced pass (after an untraced warm-up) is the baseline, and every later run must end within
``--growth`` bytes of it.  The long run is measured by the process's peak resident size
(tracemalloc would slow it fourfold), first, so the soak's peak does not hide it.  ``tests/test_soak.py`` runs a short version.

The desktop session (``--gui``, offscreen unless QT_QPA_PLATFORM says otherwise) runs in
the application's event loop, as a user's clicks do: each run is followed by opening both
windows, and after each the process's resident size and the number of top-level widgets
are taken.  The resident size after ``--warmup`` runs (imports, pyqtgraph's and Qt's
first allocations) is the baseline; the last must be within ``--gui-growth`` of it, and
the widget count must not change after the first run.  ``tests/test_gui_sessions.py``
checks the widget count and the freeing over a few runs (no memory numbers there).
"""
from __future__ import annotations

import argparse
import gc
import os
import resource
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dames_core import api  # noqa: E402

EXAMPLES = ROOT / "examples"
#: a kinematic model whose steps are cheap: the long run
LONG_MODEL = EXAMPLES / "fourbar.dames"
#: the desktop session's model: thesis Example 5, inverse dynamics (81 output steps)
GUI_MODEL = EXAMPLES / "ex5-3r-robot.dames"


def example_models(max_steps: int | None = None) -> dict:
    """name -> Model of every shipped example; time histories cut to ``max_steps``."""
    out = {}
    for path in sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat")):
        m = api.load(path)
        if max_steps and m.char.kd in (0, 1) and m.char.dt > 0:
            m.char.tt = min(m.char.tt, max_steps * m.char.dt)
        out[path.name] = m
    return out


def run_all(models: dict) -> None:
    for m in models.values():
        api.run(m.copy())


def traced_after_runs(models: dict, runs: int) -> list[int]:
    """Traced memory (bytes) after each of ``runs - 1`` passes over all models.

    The first pass is a warm-up outside tracing (imports, sympy's caches); what the
    later passes leave alive and growing is a leak.
    """
    run_all(models)
    tracemalloc.start()
    sizes = []
    try:
        for _ in range(runs - 1):
            run_all(models)
            gc.collect()
            sizes.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    return sizes


def kept_rows(n_steps: int, every: int) -> int:
    """Rows of a decimated run of ``n_steps`` output steps: 0, N, 2N, ... and the last."""
    return len(range(0, n_steps, every)) + ((n_steps - 1) % every != 0)


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # Linux: kB


def long_run(steps: int, every: int):
    """(results, seconds, peak RSS growth in bytes) of a ``steps``-step kinematic run."""
    m = api.load(LONG_MODEL)
    m.char.dt = m.char.tt / steps
    api.run(api.load(LONG_MODEL))          # imports and caches before the baseline
    before = peak_rss_bytes()
    start = time.perf_counter()
    r = api.run(m, output_every=every)
    return r, time.perf_counter() - start, peak_rss_bytes() - before


def rss_bytes() -> int:
    """The process's resident size now (Linux)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def gui_session(runs: int, path=GUI_MODEL) -> dict:
    """``runs`` runs of ``path`` in one main window, each followed by opening the results
    and the simulation windows.  Returns lists, one entry after each run (and its
    windows): ``rss`` (bytes), ``widgets`` (top-level widgets), ``windows`` (the main
    window's child windows), and ``seconds`` of the whole session."""
    os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication

    from dames_gui.app import configure_application, use_private_settings
    from dames_gui.main_window import MainWindow
    app = QApplication.instance() or QApplication([])
    use_private_settings()
    configure_application(app)
    win = MainWindow()
    win.show()
    if not win.project.open_path(path, ask=False):
        raise RuntimeError(f"cannot open {path}")
    out = {"rss": [], "widgets": [], "windows": [], "errors": []}

    def finished(_results, error):
        if error is not None:
            out["errors"].append(str(error))
        win.show_results()
        win.show_simulation()
        # measured on the loop's next turn, when Qt has deleted the windows closed in
        # this one (as between two clicks of a user)
        QTimer.singleShot(0, measure_and_go_on)

    def measure_and_go_on():
        gc.collect()
        out["rss"].append(rss_bytes())
        out["widgets"].append(len(QApplication.topLevelWidgets()))
        out["windows"].append(len(win.child_windows))
        if len(out["rss"]) >= runs or out["errors"]:
            app.quit()
        else:
            win.start_run()

    win.run_finished.connect(finished)
    start = time.perf_counter()
    QTimer.singleShot(0, win.start_run)
    app.exec()
    out["seconds"] = time.perf_counter() - start
    win.close_without_asking()
    return out


def gui_main(a) -> bool:
    s = gui_session(a.runs)
    mib = 1024**2
    base = s["rss"][min(a.warmup, len(s["rss"])) - 1]
    growth = s["rss"][-1] - base
    print(f"desktop session: {len(s['rss'])} runs of {GUI_MODEL.name} with the results and "
          f"simulation windows opened after each, in {s['seconds']:.0f} s")
    print(f"  resident size after run 1: {s['rss'][0] / mib:.0f} MiB, after run {a.warmup}: "
          f"{base / mib:.0f} MiB, after run {len(s['rss'])}: {s['rss'][-1] / mib:.0f} MiB, "
          f"largest {max(s['rss']) / mib:.0f} MiB; growth {growth / mib:.1f} MiB "
          f"(allowed {a.gui_growth / mib:.0f} MiB)")
    print(f"  top-level widgets after each run: {min(s['widgets'])}..{max(s['widgets'])}; "
          f"child windows: {min(s['windows'])}..{max(s['windows'])}")
    for e in s["errors"]:
        print("  run failed:", e)
    return (not s["errors"] and len(s["rss"]) == a.runs and growth <= a.gui_growth
            and len(set(s["widgets"])) == 1)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--growth", type=int, default=2 * 1024**2,
                   help="allowed traced-memory growth after the warm-up pass (bytes)")
    p.add_argument("--steps", type=int, default=10**6)
    p.add_argument("--every", type=int, default=1000)
    p.add_argument("--budget", type=int, default=200 * 1024**2,
                   help="allowed peak-RSS growth of the long run (bytes)")
    p.add_argument("--gui", action="store_true",
                   help="the desktop session soak instead (--runs runs of Example 5)")
    p.add_argument("--warmup", type=int, default=5,
                   help="desktop session: runs before the resident-size baseline")
    p.add_argument("--gui-growth", type=int, default=50 * 1024**2,
                   help="desktop session: allowed resident-size growth (bytes)")
    a = p.parse_args(argv)
    if a.gui:
        ok = gui_main(a)
        print("OK" if ok else "FAILED")
        return 0 if ok else 1
    ok = True
    r, secs, rss = long_run(a.steps, a.every)
    print(f"long run: {a.steps} steps (output_every={a.every}) in {secs:.0f} s, {r.n} rows "
          f"kept, peak RSS growth {rss / 1024**2:.1f} MiB (budget {a.budget / 1024**2:.0f} MiB)")
    ok &= rss <= a.budget and r.n == kept_rows(a.steps + 1, a.every)
    models = example_models()
    t0 = time.perf_counter()
    sizes = traced_after_runs(models, a.runs)
    growth = max(sizes) - sizes[0]
    print(f"soak: {len(models)} examples x {a.runs} runs in {time.perf_counter() - t0:.0f} s; "
          f"traced memory after the first traced pass {sizes[0] / 1024**2:.2f} MiB, largest growth "
          f"{growth / 1024:.0f} KiB (allowed {a.growth / 1024:.0f} KiB)")
    ok &= growth <= a.growth
    print("OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
