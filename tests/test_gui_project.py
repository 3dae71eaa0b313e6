"""Projects: save and reopen, unsaved changes asked about, crash recovery offered,
settings kept, the toolbar of thesis 4.3, and the headless screenshot command."""
from pathlib import Path

import pytest
from PySide6.QtCore import QSettings
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QMessageBox

from dames_gui import messages
from dames_gui import project_actions
from dames_gui.document import pending_recoveries
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


def _answer(monkeypatch, button):
    asked = []

    def ask(parent, title, text, buttons, default):
        asked.append(text)
        return button
    monkeypatch.setattr(messages, "ask", ask)
    return asked


def _cl_cell(win):
    page = win.data_editor.pages["elements"]
    return page.table_model, page.table_model.index(0, page.kind.column_index("cl"))


def test_save_reopen_compare(make_window, deck, tmp_path):
    win = make_window()
    assert win.project.open_path(deck("ex5"), ask=False)
    tm, idx = _cl_cell(win)
    tm.setData(idx, "9.25")
    win.code_editor.editors["drive"].setPlainText("fpc(1)=2\nreturn\n")  # committed on save
    target = tmp_path / "robot.dames"
    assert win.project.save_to(target)
    assert target.exists() and not win.doc.dirty and not win.isWindowModified()
    assert "robot.dames" in win.windowTitle()
    other = make_window()
    assert other.project.open_path(target, ask=False)
    assert other.doc.model.to_dict() == win.doc.model.to_dict()
    assert other.doc.model.elements[0].cl == 9.25
    assert other.doc.model.code.drive == "fpc(1)=2\nreturn\n"
    assert project_actions.recent_files()[0] == str(target.resolve())
    other.recent_menu.aboutToShow.emit()
    assert other.recent_menu.actions()[0].text() == str(target.resolve())


def test_export_and_import_a_deck(main_window, deck, tmp_path):
    assert main_window.project.open_path(deck("ex6"), ask=False)
    before = main_window.doc.model.to_dict()
    out = tmp_path / "slider.dat"
    assert main_window.project.export_to(out)
    assert main_window.project.open_path(out, ask=False)
    assert main_window.doc.path is None      # a deck is imported: Save asks for a name
    after = main_window.doc.model.to_dict()
    for key in ("char", "elements", "loops", "joints", "primaries", "estimates"):
        assert after[key] == before[key], key


def test_unsaved_changes_are_asked_about(main_window, deck, monkeypatch):
    assert main_window.project.open_path(deck("ex5"), ask=False)
    tm, idx = _cl_cell(main_window)
    tm.setData(idx, "11")
    asked = _answer(monkeypatch, QMessageBox.Cancel)
    assert not main_window.project.open_path(deck("ex6"))
    assert asked and "unsaved changes" in asked[0]
    assert main_window.doc.model.elements[0].cl == 11
    main_window.close()                      # closing asks too, and Cancel keeps it open
    assert main_window.isVisible() and len(asked) == 2
    _answer(monkeypatch, QMessageBox.Discard)
    assert main_window.project.open_path(deck("ex6"))
    assert main_window.doc.model.char.kd == 3 and not main_window.doc.dirty


def test_a_crash_leaves_a_recovery_file_that_is_offered(make_window, deck, tmp_path,
                                                        monkeypatch):
    win = make_window()
    saved = tmp_path / "robot.dames"
    assert win.project.open_path(deck("ex5"), ask=False) and win.project.save_to(saved)
    tm, idx = _cl_cell(win)
    tm.setData(idx, "12.5")
    recovery = win.doc.autosave_now()            # what the autosave timer does
    assert recovery.exists()
    win.doc.shutdown()                           # then the program dies: no clean close
    assert [p for p, _ in pending_recoveries()] == [recovery]
    asked = _answer(monkeypatch, QMessageBox.Yes)
    fresh = make_window()
    assert fresh.project.offer_recovery()
    assert asked and "robot.dames" in asked[0]
    assert fresh.doc.model.elements[0].cl == 12.5
    assert fresh.doc.path == saved and fresh.doc.dirty   # the changes are still unsaved
    assert pending_recoveries() == []
    assert fresh.project.save_to(saved) and not fresh.doc.dirty


def _edited_with_recovery(win, deck):
    win.project.open_path(deck("ex5"), ask=False)
    tm, idx = _cl_cell(win)
    tm.setData(idx, "3")
    return win.doc.autosave_now()


def test_recovery_declined_is_removed(make_window, deck, monkeypatch):
    win = make_window()
    _edited_with_recovery(win, deck)
    win.doc.shutdown()
    _answer(monkeypatch, QMessageBox.No)
    assert not make_window().project.offer_recovery()
    assert pending_recoveries() == []


def test_clean_close_removes_the_recovery_and_keeps_the_layout(make_window, deck,
                                                               fresh_settings, monkeypatch):
    win = make_window()
    assert _edited_with_recovery(win, deck).exists()
    win.problems_dock.hide()
    _answer(monkeypatch, QMessageBox.Discard)
    assert win.close()
    assert pending_recoveries() == []
    assert Path(QSettings().fileName()).is_relative_to(fresh_settings)
    assert QSettings().value("window/state") is not None
    again = make_window()
    assert not again.problems_dock.isVisible()   # the layout came back


def test_toolbar_has_the_thesis_seven_actions(main_window):
    acts = [a for a in main_window.toolbar.actions() if not a.isSeparator()]
    assert [a.text().replace("&", "") for a in acts] == [
        "Open...", "Save", "Numerical data editor", "Expression editor", "Run analysis",
        "Results", "Simulation"]
    assert all(not a.icon().isNull() and a.toolTip() for a in acts)
    for a in acts[-2:]:                          # nothing to show before a run
        assert not a.isEnabled() and "run an analysis" in a.toolTip()
    menus = [m.title().replace("&", "") for m in
             (a.menu() for a in main_window.menuBar().actions()) if m]
    assert menus[:3] == ["File", "Edit", "View"] and menus[-1] == "Help"


def test_guide_links_open_the_right_page(main_window):
    dlg = main_window.show_guide()
    assert "Step 12" in dlg.browser.toPlainText()
    dlg.page_requested.emit("joints")
    assert main_window.data_editor.tabs.currentWidget() is main_window.data_editor.pages[
        "joints"]
    dlg.page_requested.emit("code:drive")
    assert main_window.pages.currentWidget() is main_window.code_editor
    assert main_window.code_editor.tabs.currentIndex() == 2


def test_a_file_that_cannot_be_read_is_a_message(main_window, tmp_path):
    bad = tmp_path / "broken.dat"
    bad.write_text("1 0 1 2 0.005 2.5 x\n")
    assert not main_window.project.open_path(bad, ask=False)
    title, text = messages.last_error
    assert "broken.dat" in text and "line 1" in text and "Traceback" not in text


def test_headless_run_then_screenshots_of_every_page(qapp, fresh_settings, deck, tmp_path):
    from dames_core import api
    from dames_gui import app
    model = api.load(deck("ex5"))
    model.char.kd = 0
    project = tmp_path / "kinematic.dames"
    api.save(model, project)
    out = tmp_path / "shots"
    assert app.main([str(project), "--run", "--screenshots", str(out)]) == 0
    from threadpoolctl import threadpool_info          # the program runs with one BLAS thread
    assert {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == {1}
    names = {p.name for p in out.glob("*.png")}
    assert {"main-window.png", "expression-editor.png", "data-elements.png",
            "data-estimates.png"} <= names and len(names) >= 9
    img = QImage(str(out / "data-elements.png"))
    assert img.width() >= 800 and img.height() >= 500
    model.elements[0].cl = 500.0             # cannot be assembled: the run fails
    api.save(model, project)
    assert app.main([str(project), "--run", "--screenshots", str(tmp_path / "f")]) == 1
    assert "t = " in messages.last_error[1]


def test_print_renders_the_picture_to_a_page(main_window, deck, tmp_path):
    from PySide6.QtPrintSupport import QPrinter
    assert main_window.project.open_path(deck("ex5"), ask=False)
    printer = QPrinter(QPrinter.HighResolution)
    printer.setOutputFormat(QPrinter.PdfFormat)
    out = tmp_path / "picture.pdf"
    printer.setOutputFileName(str(out))
    main_window.project.render_picture(printer)
    assert out.read_bytes().startswith(b"%PDF") and out.stat().st_size > 2000


def test_menus_list_the_examples_and_headers_explain_fields(main_window):
    shipped = {p.name for p in project_actions.shipped_examples()}
    listed = {a.text() for a in main_window.examples_menu.actions()}
    assert shipped and listed == shipped
    tm = main_window.data_editor.pages["elements"].table_model
    from PySide6.QtCore import Qt
    tip = tm.headerData(1, Qt.Horizontal, Qt.ToolTipRole)
    assert tip.startswith("cl: constant component of length") and "[m]" in tip


def test_an_imported_deck_is_named_and_saved_beside_itself(main_window, deck, tmp_path,
                                                           monkeypatch):
    import shutil
    copy = tmp_path / "robot.dat"
    shutil.copy(deck("ex5"), copy)
    assert main_window.project.open_path(copy, ask=False)
    assert main_window.windowTitle().startswith("robot.dat (deck)")
    offered = []

    def fake_dialog(parent, caption, start, filters):
        offered.append(start)
        return str(tmp_path / "robot.dames"), filters
    monkeypatch.setattr(project_actions.QFileDialog, "getSaveFileName", fake_dialog)
    assert main_window.project.save()                    # no project yet: Save As
    assert offered == [str(tmp_path / "robot.dames")]
    assert main_window.doc.path == tmp_path / "robot.dames"
    assert main_window.windowTitle().startswith("robot.dames")
