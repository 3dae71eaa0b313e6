"""The desktop program survives every bad input and loses nothing: wrong values in every
table column and broken text in the expression editor leave it responsive; the autosave
brings the edits back after the process is killed; Cancel stops a run within a second
and keeps the partial results.  (The ``make_window`` fixture fails a test that leaves a
thread or a timer running.)"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QApplication, QMessageBox

from dames_core.errors import Cancelled
from dames_gui import messages
from dames_gui.document import pending_recoveries
from dames_gui.records import KINDS
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
WRONG_VALUES = ["", " ", "abc", "nan", "NaN", "inf", "-inf", "1e309", "1e308", "-1e308",
                "-1", "0", "1.5", "-0.5", "9" * 400, "1,2", "1;2", "1 2", "\x00", "é",
                "999999999", "-999999999999", "1e-320", "=1+1", "__import__('os')",
                "1" * 5000, "3 -4 x", "[1, 2]", "0x1f"]
BROKEN_CODE = ["tc(1)=", "if(tm>0\ntc(1)=1", "goto 99", "tc(1)=__import__('os')",
               "tc(1)=" + "(" * 500 + "1", "endif\nelse", "\x00\x01", "ntc=1e400",
               "tc(1)=1/0", "10:\ngoto 10", "é=1", "tc(1)=" + "+".join(["ti(1)"] * 3000),
               "#end\n#uscons", "'string'"]


def _responsive(qtbot, win, seconds=1.0):
    """The event loop turns and a validation finishes within ``seconds``."""
    start = time.monotonic()
    win.doc.validate()
    QApplication.processEvents()
    assert time.monotonic() - start < seconds
    assert win.isVisible() and messages.last_error is None


def test_wrong_values_in_every_table_column_are_refused_or_reported(main_window, qtbot):
    win = main_window
    assert win.project.open_path(EXAMPLES / "ex5-3r-robot.dames", ask=False)
    tested = 0
    for kind in KINDS:
        page = win.data_editor.pages[kind.key]
        tm = page.table_model
        if tm.rowCount() == 0:
            tm.add_row()
        for col in range(tm.columnCount()):
            idx = tm.index(0, col)
            for text in WRONG_VALUES:
                before = tm.data(idx)
                if not tm.setData(idx, text):           # refused: the cell is unchanged
                    assert tm.data(idx) == before and tm.last_error
                tested += 1
            _responsive(qtbot, win)
            while win.doc.undo_stack.canUndo() and win.doc.dirty:
                win.doc.undo_stack.undo()
    assert tested >= 19 * len(WRONG_VALUES)
    assert not win.doc.dirty


def test_typing_into_the_cell_editors_key_by_key(main_window, qtbot):
    # the delegate's editor with its validator, as a user types into a cell
    from PySide6.QtWidgets import QStyleOptionViewItem
    win = main_window
    assert win.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    for kind in KINDS:
        page = win.data_editor.pages[kind.key]
        tm, delegate = page.table_model, page.view.itemDelegate()
        if tm.rowCount() == 0:
            continue
        for col in range(tm.columnCount()):
            idx = tm.index(0, col)
            before = rk_value(win, kind, col)
            for text in ("abc", "1e999", "-", "nan", "1..2", "9" * 40):
                editor = delegate.createEditor(page.view.viewport(), QStyleOptionViewItem(), idx)
                delegate.setEditorData(editor, idx)
                editor.selectAll()
                qtbot.keyClicks(editor, text)
                delegate.setModelData(editor, tm, idx)
                editor.deleteLater()
            QApplication.processEvents()
            while win.doc.undo_stack.canUndo() and win.doc.dirty:
                win.doc.undo_stack.undo()
            assert rk_value(win, kind, col) == before
        _responsive(qtbot, win)


def rk_value(win, kind, col):
    from dames_gui import records
    return records.get_value(win.doc.model, kind, 0, col)


def test_broken_text_in_the_expression_editor_gives_errors_not_crashes(main_window, qtbot):
    win = main_window
    assert win.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    win.show_code_editor()
    ce = win.code_editor
    for name, ed in ce.editors.items():
        original = ed.toPlainText()
        for text in BROKEN_CODE:
            ed.setPlainText(text)
            ce.commit(name)
            _responsive(qtbot, win)
            errors = [e for e in win.doc.code_errors if (e.section or "").lstrip("#") == name]
            if text in ("tc(1)=", "goto 99", "tc(1)=__import__('os')", "'string'"):
                assert errors and all(e.line is not None for e in errors), (name, text)
        ed.setPlainText("")
        qtbot.keyClicks(ed, "tc(1)=((((ti(1)")        # typed, key by key
        ce.commit(name)
        _responsive(qtbot, win)
        ed.setPlainText(original)
        ce.commit(name)
    win.doc.validate()
    assert not win.doc.code_errors


CHILD = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from PySide6.QtCore import QSettings
    from PySide6.QtWidgets import QApplication
    QSettings.setDefaultFormat(QSettings.IniFormat)
    for scope in (QSettings.UserScope, QSettings.SystemScope):
        QSettings.setPath(QSettings.IniFormat, scope, sys.argv[1])
    from dames_gui import document
    document.AUTOSAVE_INTERVAL_MS = 200          # the real timer, only sooner
    app = QApplication([])
    from dames_gui.app import configure_application
    configure_application(app)
    from dames_gui.main_window import MainWindow
    win = MainWindow()
    win.show()
    assert win.project.open_path(sys.argv[2], ask=False)
    page = win.data_editor.pages["elements"]
    page.table_model.setData(page.table_model.index(0, page.kind.column_index("cl")), "0.125")
    deadline = time.monotonic() + 30
    while not document.pending_recoveries() and time.monotonic() < deadline:
        app.processEvents()
        time.sleep(0.02)
    print("autosaved", flush=True)
    while True:                                  # mid-edit, until killed
        app.processEvents()
        time.sleep(0.02)
""")


def test_autosave_recovers_the_edits_after_the_process_is_killed(make_window, fresh_settings,
                                                                  tmp_path, monkeypatch):
    project = tmp_path / "fourbar.dames"
    project.write_bytes((EXAMPLES / "fourbar.dames").read_bytes())
    env = dict(os.environ, PYTHONPATH=str(ROOT), QT_QPA_PLATFORM="offscreen")
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(fresh_settings), str(project)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    try:
        line = child.stdout.readline().decode()
        assert line.strip() == "autosaved", child.stderr.read().decode()
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
    assert child.returncode == -signal.SIGKILL
    assert (EXAMPLES / "fourbar.dames").read_bytes() == project.read_bytes()  # not saved
    assert len(pending_recoveries()) == 1
    asked = []
    monkeypatch.setattr(messages, "ask", lambda *a: asked.append(a[2]) or QMessageBox.Yes)
    win = make_window()
    assert win.project.offer_recovery()
    assert asked and "fourbar.dames" in asked[0]
    assert win.doc.model.elements[0].cl == 0.125
    assert win.doc.path == project and win.doc.dirty
    assert pending_recoveries() == []


def test_cancel_stops_a_run_within_a_second_and_keeps_the_partial_results(main_window,
                                                                          qtbot):
    win = main_window
    assert win.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    win.doc.model.char.dt = 1e-5                       # 10^5 steps: a minute of work
    win.start_run()
    bar = win.run_panel.bar
    qtbot.waitUntil(lambda: bar.value() >= 5, timeout=20000)
    start = time.monotonic()
    with qtbot.waitSignal(win.run_finished, timeout=5000) as blocker:
        win.run_panel.cancel_button.click()
    stopped = time.monotonic() - start
    results, error = blocker.args
    assert stopped < 1.0, stopped
    assert results is None and isinstance(error, Cancelled)
    partial = win.doc.results
    assert partial is not None and partial.partial and 5 <= partial.n < 100_001
    assert win.worker is None and messages.last_error is None
    _responsive(qtbot, win)
