"""CI: the installed wheel works outside the source tree (run by .ci/run in a fresh venv).

``python -I wheel_check.py SOURCE_TREE OUT_DIR``: the packages are the venv's (not the
source tree's), the toolbar has its icons, File > Open example lists the shipped
examples, and ``dames-gui EXAMPLE --run --screenshots OUT_DIR`` opens and runs one.
Exit 0 when all holds, else 1 with what failed.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path


def main(source: Path, out: Path) -> list[str]:
    failed = []
    import dames_core
    import dames_gui
    for pkg in (dames_core, dames_gui):
        where = Path(pkg.__file__).resolve()
        if source in where.parents or sys.prefix not in str(where):
            failed.append(f"{pkg.__name__} is imported from {where}, not from the venv")

    from PySide6.QtWidgets import QApplication
    app = QApplication.instance() or QApplication([])
    from dames_gui.app import configure_application, use_private_settings
    use_private_settings()
    configure_application(app)
    from dames_gui.main_window import MainWindow
    from dames_gui.project_actions import shipped_examples
    window = MainWindow()
    no_icon = [a.text() for a in window.toolbar.actions() if a.icon().pixmap(32, 32).isNull()]
    if no_icon:
        failed.append(f"toolbar actions without an icon: {', '.join(no_icon)}")
    shipped = sorted(p.name for p in shipped_examples())
    expected = sorted(p.name for p in (source / "examples").iterdir()
                      if p.suffix in (".dames", ".dat", ".toml"))
    if shipped != expected:
        failed.append(f"shipped examples {shipped} differ from the source tree's {expected}")
    menu = [a.text() for a in window.examples_menu.actions()]
    if menu != sorted(menu) or set(menu) != set(expected):
        failed.append(f"File > Open example lists {menu}")
    window.close_without_asking()

    example = next((p for p in shipped_examples() if p.name == "fourbar.dames"), None)
    if example is None:
        return failed + ["fourbar.dames is not among the installed examples"]
    gui = Path(sys.executable).with_name("dames-gui")
    proc = subprocess.run([str(gui), str(example), "--run", "--screenshots", str(out)],
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "QT_QPA_PLATFORM": "offscreen"})
    shots = {p.name for p in out.glob("*.png")}
    if proc.returncode != 0 or not {"main-window.png", "results.png"} <= shots:
        failed.append(f"dames-gui --screenshots: exit {proc.returncode}, pictures "
                      f"{sorted(shots)}, stderr {proc.stderr[-500:]!r}")
    return failed


if __name__ == "__main__":
    problems = main(Path(sys.argv[1]).resolve(), Path(sys.argv[2]))
    for p in problems:
        print(f"wheel check: FAILED: {p}", file=sys.stderr)
    if not problems:
        print("wheel check: the installed wheel has its icons and examples and runs one")
    sys.exit(1 if problems else 0)
