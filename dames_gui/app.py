"""``dames-gui [MODEL] [--run] [--screenshots DIR]``: the desktop program.

With ``--screenshots`` it runs headless: opens the model, runs the analysis to the
end when ``--run`` is given, saves PNGs of every window and page into DIR, and
exits (1 when the model could not be opened or the run failed).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from PySide6.QtCore import QEventLoop
from PySide6.QtWidgets import QApplication

from . import messages

ORGANIZATION = APPLICATION = "DAMES"


def configure_application(app) -> None:
    from .main_window import icon
    app.setOrganizationName(ORGANIZATION)
    app.setApplicationName(APPLICATION)
    app.setWindowIcon(icon("simulation"))


def use_private_settings() -> Path:
    """Headless runs start from the default layout and leave the user's settings alone."""
    import tempfile
    from PySide6.QtCore import QSettings
    folder = Path(tempfile.mkdtemp(prefix="dames-gui-"))
    QSettings.setDefaultFormat(QSettings.IniFormat)
    QSettings.setPath(QSettings.IniFormat, QSettings.UserScope, str(folder))
    return folder


def install_error_hook(window) -> None:
    """The last safety net: an error no code caught becomes a message (the traceback
    goes to stderr for a bug report), never a silent failure or a crash."""
    import traceback

    def hook(kind, value, tb):
        traceback.print_exception(kind, value, tb, file=sys.stderr)
        messages.show_error(window, "Unexpected error", value)
    sys.excepthook = hook


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="dames-gui", description="DAMES desktop program")
    p.add_argument("model", nargs="?", help="a project (.dames) or a deck (.dat)")
    p.add_argument("--run", action="store_true", help="run the analysis after opening")
    p.add_argument("--screenshots", metavar="DIR", type=Path,
                   help="save PNGs of the windows into DIR and exit")
    return p


def exit_at_first_paint(app) -> None:
    """DAMES_GUI_FIRST_PAINT=1: print the wall time of the first painted widget and quit
    (the start-up benchmark, bench case 7, measures from the process start to it)."""
    import os
    import time
    from PySide6.QtCore import QEvent, QObject, QTimer
    if os.environ.get("DAMES_GUI_FIRST_PAINT") != "1":
        return

    class FirstPaint(QObject):
        def eventFilter(self, obj, event):
            if event.type() == QEvent.Paint and self.parent() is not None:
                print(f"first-paint {time.time():.6f}", flush=True)
                app.removeEventFilter(self)
                self.setParent(None)
                QTimer.singleShot(0, app.quit)
            return False
    app.installEventFilter(FirstPaint(app))


def run_to_end(window) -> None:
    """Start the run and turn the event loop until it is done."""
    loop = QEventLoop()
    window.run_finished.connect(loop.quit)
    window.start_run()
    if window.worker is not None:
        loop.exec()
    window.run_finished.disconnect(loop.quit)


def main(argv=None) -> int:
    from dames_core.api import limit_blas_threads
    limit_blas_threads()   # a time step's systems are small: BLAS threads slow them
    args = build_parser().parse_args(argv)
    if args.screenshots is not None and QApplication.instance() is None:
        use_private_settings()
    app = QApplication.instance() or QApplication(sys.argv[:1])
    configure_application(app)
    exit_at_first_paint(app)
    from .main_window import MainWindow
    window = MainWindow()
    if args.screenshots is None:
        install_error_hook(window)
        window.project.offer_recovery()
    ok = True
    if args.model:
        ok = window.project.open_path(args.model, ask=False)
    window.show()
    if args.run and ok:
        run_to_end(window)
        ok = window.last_run_error is None
    if args.screenshots is None:
        return app.exec()
    from .screenshots import save_screenshots
    for path in save_screenshots(window, args.screenshots):
        print(path)
    if messages.last_error:
        print(f"{messages.last_error[0]}: {messages.last_error[1]}", file=sys.stderr)
    window.close_without_asking()
    window.deleteLater()
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
