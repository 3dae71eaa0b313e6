"""The expression editor: errors marked where the language says, as you type;
syntax colours; the derive switch and code edits are undoable."""
import pytest
from PySide6.QtCore import QEvent, QPoint
from PySide6.QtGui import QFont, QHelpEvent
from PySide6.QtWidgets import QApplication, QToolTip

from dames_gui.editors.code_editor import CodeEditor
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              # offscreen platform notes, not our warnings (the tooltip raises a window)
              pytest.mark.qt_log_ignore("propagateSizeHints", "does not support raise")]

GOOD = "tc(1)=2*pi*sin(.3927*tm)"
BAD = "tc(1)=2*pi*sin(.3927*tm"


def _open_ex5(win, deck):
    assert win.project.open_path(deck("ex5"), ask=False)
    win.show_code_editor()
    return win.code_editor.editors["uscons"]


def _type_over(editor, old, new):
    """Select ``old`` in the editor and type ``new`` in its place, like a user."""
    doc = editor.document()
    cur = doc.find(old)
    assert not cur.isNull(), old
    editor.setTextCursor(cur)
    editor.insertPlainText(new)


def test_a_broken_expression_is_marked_at_its_line_and_column(main_window, deck, qtbot):
    editor = _open_ex5(main_window, deck)
    line = next(i for i, t in enumerate(editor.toPlainText().splitlines(), 1) if GOOD in t)
    assert editor.errors == [] and editor.extraSelections() == []
    _type_over(editor, GOOD, BAD)
    qtbot.waitUntil(lambda: bool(editor.errors), timeout=3000)   # debounced, no explicit call
    err = editor.errors[0]
    assert (err.section, err.line) == ("uscons", line)
    marks = editor.extraSelections()
    assert {m.cursor.blockNumber() for m in marks} == {line - 1}
    underline = [m for m in marks if m.cursor.hasSelection()][0]
    text = underline.cursor.block().text()
    # at the column given, or on the last character when the error is the line's end
    assert underline.cursor.selectionStart() - underline.cursor.block().position() == \
        min(err.column - 1, len(text) - 1)
    assert "expected" in editor.errors_at_line(line)[0].message
    # hovering the line shows the message
    rect = editor.cursorRect(underline.cursor)
    where = rect.center() + QPoint(editor.line_number_width(), 0)
    QApplication.sendEvent(editor, QHelpEvent(QEvent.ToolTip, where, editor.mapToGlobal(where)))
    assert err.message in QToolTip.text()
    QToolTip.hideText()
    panel = main_window.problems
    texts = panel.texts()
    assert any(f"#uscons, line {line}" in t for t in texts)
    assert "error" in main_window.code_editor.tabs.tabText(0)
    # clicking it in the problems panel puts the cursor there
    main_window.show_data_editor()
    row = next(i for i, t in enumerate(texts) if "#uscons" in t)
    panel.clicked.emit(panel.problems_model.index(row))
    assert main_window.pages.currentWidget() is main_window.code_editor
    assert editor.textCursor().blockNumber() == line - 1
    # fixing it clears the marks
    _type_over(editor, BAD, GOOD)
    qtbot.waitUntil(lambda: not editor.errors, timeout=3000)
    assert editor.extraSelections() == []
    assert main_window.code_editor.tabs.tabText(0) == "#uscons"


def test_code_edits_are_one_undo_step_per_pause(main_window, deck, qtbot):
    editor = _open_ex5(main_window, deck)
    original = main_window.doc.model.code.uscons
    _type_over(editor, GOOD, BAD)
    qtbot.waitUntil(lambda: main_window.doc.model.code.uscons != original, timeout=3000)
    assert main_window.doc.dirty
    main_window.act_undo.trigger()
    assert main_window.doc.model.code.uscons == original
    assert editor.toPlainText() == original
    assert not main_window.doc.dirty
    main_window.act_redo.trigger()
    assert BAD in editor.toPlainText()


def test_derive_switch_is_the_model_setting_and_undoable(main_window, deck):
    _open_ex5(main_window, deck)
    box = main_window.code_editor.derive
    assert box.isChecked() == main_window.doc.model.settings.derive
    was = box.isChecked()
    box.click()
    assert main_window.doc.model.settings.derive is (not was)
    main_window.act_undo.trigger()
    assert main_window.doc.model.settings.derive is was and box.isChecked() is was


def test_variables_list_follows_the_section(main_window, deck):
    _open_ex5(main_window, deck)
    ce = main_window.code_editor
    names = lambda: {ce.variables.topLevelItem(i).text(0)  # noqa: E731
                     for i in range(ce.variables.topLevelItemCount())}
    assert {"tc(i)", "ptc(i,j)", "nst", "ti(i)", "tm"} <= names()
    ce.show_section("usload")
    assert "usl(i)" in names() and "tc(i)" not in names()
    ce.show_section("drive")
    assert "fpc(i)" in names()


def test_highlighter_colours_keywords_numbers_and_comments(qtbot):
    ed = CodeEditor()
    qtbot.addWidget(ed)
    ed.setPlainText("if(nst=2) ; a comment\ntc(1)=1.5e3*sin(tm)\n10:")
    ed.highlighter.rehighlight()

    def fmt_at(line, col):
        block = ed.document().findBlockByNumber(line)
        for r in block.layout().formats():
            if r.start <= col < r.start + r.length:
                f = r.format
                return (f.fontWeight() == QFont.Bold, f.fontItalic(),
                        f.foreground().color().name())
        return None

    assert fmt_at(0, 0)[0]                                # if: bold
    assert fmt_at(0, 13)[1]                               # ; a comment: italic
    assert fmt_at(0, 3) == fmt_at(1, 0)                   # nst and tc: variables
    number, function = fmt_at(1, 7), fmt_at(1, 13)
    assert number and function and number[2] != function[2] != fmt_at(0, 3)[2]
    assert fmt_at(1, 5) is None                           # '=' is plain
    assert fmt_at(2, 0)[1]                                # a goto label


def test_line_numbers_fit_the_longest_number(qtbot):
    ed = CodeEditor()
    qtbot.addWidget(ed)
    w_small = ed.line_number_width()
    ed.setPlainText("\n" * 12000)
    assert ed.line_number_width() > w_small


def test_a_problem_goes_where_its_fields_say(main_window, deck):
    """The place is the Problem's fields (section, line, column), never parsed text."""
    from dames_core.errors import Problem
    _open_ex5(main_window, deck)
    main_window.show_data_editor()
    main_window.show_problem(Problem("code", None, None, "a mistake", section="usload",
                                     line=2, column=7))
    assert main_window.pages.currentWidget() is main_window.code_editor
    assert main_window.code_editor.tabs.currentIndex() == 1
    cur = main_window.code_editor.editors["usload"].textCursor()
    assert (cur.blockNumber(), cur.positionInBlock()) == (1, 6)
    # a record problem's line and column are the deck's: it goes to its cell
    main_window.show_problem(Problem("element", 3, "nti", "a mistake", line=40, column=9))
    assert main_window.pages.currentWidget() is main_window.data_editor
    page = main_window.data_editor.pages["elements"]
    cur = page.view.currentIndex()
    assert (cur.row(), page.kind.columns[cur.column()].name) == (2, "nti")
    # the panel lists it at its where()
    problem = Problem("code", None, None, "a mistake", section="drive", line=4)
    main_window.doc.problems = [problem]
    main_window.doc.problems_changed.emit()
    texts = main_window.problems.texts()
    assert f"error: {problem.where()}: a mistake" in texts
