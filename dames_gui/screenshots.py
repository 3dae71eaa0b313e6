"""PNG pictures of every window and page, for the docs and for headless checks."""
from __future__ import annotations

import math
from pathlib import Path

from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from . import records as rk


def _settle(rounds: int = 5) -> None:
    """Let layouts, timers of zero delay and repaints run before grabbing."""
    for _ in range(rounds):
        QApplication.processEvents()


def grab(widget, path: Path) -> Path:
    _settle()
    if not widget.grab().save(str(path)):
        raise OSError(f"cannot write the screenshot {path}")
    return path


def save_screenshots(window, folder, *, expression_section: str | None = None) -> list[Path]:
    """The main window, each data editor page, the expression editor, and the results
    and simulation windows when there are results (and part 2 is installed)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    window.resize(1280, 800)
    window.show()
    window.data_editor.redraw()
    shots = save_sketch_screenshots(window, folder)
    window.show_page("char")
    shots.append(grab(window, folder / "main-window.png"))
    for kind in rk.KINDS:
        window.show_page(kind.key)
        shots.append(grab(window, folder / f"data-{kind.key}.png"))
    window.show_page(f"code:{expression_section or 'uscons'}")
    shots.append(grab(window, folder / "expression-editor.png"))
    window.show_data_editor()
    for name, opener in (("results", window.show_results),
                         ("simulation", window.show_simulation)):
        if window.doc.results is None:
            continue
        before = len(window.child_windows)
        opener()
        if len(window.child_windows) > before:
            child = window.child_windows[-1]
            child.resize(1100, 750)
            shots.append(grab(child, folder / f"{name}.png"))
            shots.extend(child.save_screenshots(folder))   # every presentation
    return shots


def save_sketch_screenshots(window, folder) -> list[Path]:
    """For a mechanism: ``sketch.png`` (the sketch page) and ``sketch-moving.png`` (move
    mode in the middle of a drag of its first handle, the traced paths drawn)."""
    page = window.sketch_page
    if not page.sketch.is_mechanism or not (page.sketch.data or {}).get("points"):
        return []
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    window.show_sketch()
    page.set_tool("select")
    _settle()
    page.canvas.fit_all()
    shots = [grab(window, folder / "sketch.png")]
    poser = page.poser()
    handle = poser.drivers[0] if poser is not None and poser.drivers else None
    if handle is None:
        return shots
    page.set_tool("move")
    canvas = page.canvas
    pts = poser.points()
    name = next((p for p in handle.points if p != handle.pivot), handle.points[0])
    x0, y0 = pts[name]
    if handle.kind == "angle":     # round the pivot, half a turn
        px, py = pts[handle.pivot]
        r, a0 = math.hypot(x0 - px, y0 - py), math.atan2(y0 - py, x0 - px)
        path = [(px + r * math.cos(a0 + k * math.radians(10)),
                 py + r * math.sin(a0 + k * math.radians(10))) for k in range(1, 19)]
    else:                          # along the slot, a fifth of the drawing
        ex, ey = poser._slot_direction(name)
        step = 0.2 * poser.size / 12
        path = [(x0 + k * step * ex, y0 + k * step * ey) for k in range(1, 13)]
    viewport = canvas.viewport()
    QTest.mousePress(viewport, Qt.LeftButton, Qt.NoModifier, canvas.to_pixel(x0, y0))
    for x, y in path:
        QTest.mouseMove(viewport, canvas.to_pixel(x, y))
    canvas.fit_all()           # the mechanism where the drag took it, and its paths
    shots.append(grab(window, folder / "sketch-moving.png"))
    x, y = path[-1]
    QTest.mouseRelease(viewport, Qt.LeftButton, Qt.NoModifier, canvas.to_pixel(x, y))
    page.set_tool("select")
    return shots


def break_expression(window, section: str = "uscons") -> None:
    """Put a syntax error in a section (for the picture of an error marked)."""
    editor = window.code_editor.editors[section]
    lines = editor.toPlainText().splitlines()
    at = next((i for i, t in enumerate(lines) if "=" in t and not t.lstrip().startswith(";")),
              0)
    lines[at] = lines[at] + " *) 2"
    editor.setPlainText("\n".join(lines) + "\n")
    window.code_editor.commit(section)
    window.doc.validate()


def main(argv=None) -> int:
    """``python -m dames_gui.screenshots DIR MODEL``: the pictures in docs/screenshots."""
    import argparse
    import sys
    from .app import configure_application, run_to_end, use_private_settings
    from .main_window import MainWindow
    p = argparse.ArgumentParser(prog="python -m dames_gui.screenshots")
    p.add_argument("folder", type=Path)
    p.add_argument("model")
    p.add_argument("--run", action="store_true")
    args = p.parse_args(argv)
    if QApplication.instance() is None:
        use_private_settings()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    configure_application(app)
    window = MainWindow()
    if not window.project.open_path(args.model, ask=False):
        return 1
    window.show()
    if args.run:
        run_to_end(window)
    for path in save_screenshots(window, args.folder):
        print(path)
    break_expression(window)
    window.show_page("code:uscons")
    print(grab(window, args.folder / "expression-editor-error.png"))
    window.close_without_asking()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
