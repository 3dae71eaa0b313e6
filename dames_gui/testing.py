"""pytest fixtures for the GUI tests (import them into a test module).

* ``fresh_settings``: QSettings in INI format under the test's tmp_path, set before
  any use, so no test reads or writes the user's settings (or recovery files).
* ``main_window``: a shown MainWindow; at teardown it is closed, and the test
  fails if it left an analysis thread or one of the window's timers running.
"""
from __future__ import annotations

import pytest
from PySide6.QtCore import QSettings, QTimer
from PySide6.QtWidgets import QApplication, QMessageBox

from . import messages
from .run_worker import live_workers


@pytest.fixture
def fresh_settings(tmp_path):
    folder = tmp_path / "settings"
    QSettings.setDefaultFormat(QSettings.IniFormat)
    for scope in (QSettings.UserScope, QSettings.SystemScope):
        QSettings.setPath(QSettings.IniFormat, scope, str(folder))
    messages.last_error = None
    yield folder
    messages.last_error = None


@pytest.fixture
def make_window(qtbot, fresh_settings):
    """A factory of shown main windows; each is checked and closed at teardown."""
    from .app import configure_application
    from .main_window import MainWindow
    configure_application(QApplication.instance())
    made = []

    def make():
        win = MainWindow()
        win.show()
        qtbot.waitExposed(win)
        made.append(win)
        return win

    yield make
    for box in QApplication.topLevelWidgets():
        if isinstance(box, QMessageBox):
            box.close()
    left_running = live_workers()
    for win in made:
        if win.worker is not None:
            win.worker.cancel()
            win.worker.wait(5000)
        win.close_without_asking()
        active = [t for t in win.findChildren(QTimer) if t.isActive()]
        assert not active, f"timers still running after close: {active}"
        win.deleteLater()
    QApplication.processEvents()
    assert not left_running, f"the test left analysis threads running: {left_running}"


@pytest.fixture
def main_window(make_window):
    return make_window()

