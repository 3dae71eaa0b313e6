"""The numerical data editor: every example opens, edits are undoable, problems
point to their cells, and the picture is the solved configuration."""
import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtGui import QValidator

from dames_gui import messages
from dames_gui.project_actions import shipped_examples
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


def _page(win, key):
    return win.data_editor.pages[key]


def _cell(win, key, row, name):
    page = _page(win, key)
    return page.table_model.index(row, page.kind.column_index(name))


def test_every_example_and_thesis_deck_opens(main_window, deck):
    paths = shipped_examples() + sorted(deck("ex1a").parent.glob("*.dat"))
    assert len(paths) >= 11
    for path in paths:
        assert main_window.project.open_path(path, ask=False), messages.last_error
        m = main_window.doc.model
        assert _page(main_window, "elements").table_model.rowCount() == len(m.elements)
        assert _page(main_window, "joints").table_model.rowCount() == len(m.joints)
        assert _page(main_window, "estimates").table_model.rowCount() == len(m.estimates)
        assert not main_window.doc.dirty
    assert messages.last_error is None


def test_edit_a_cell_then_undo_and_redo(main_window, deck):
    main_window.project.open_path(deck("ex5"), ask=False)
    tm = _page(main_window, "elements").table_model
    idx = _cell(main_window, "elements", 0, "cl")
    before = main_window.doc.model.elements[0].cl
    assert tm.setData(idx, "10.5")
    assert main_window.doc.model.elements[0].cl == 10.5
    assert tm.data(idx) == "10.5"
    assert main_window.isWindowModified() and "[*]" in main_window.windowTitle()
    main_window.act_undo.trigger()
    assert main_window.doc.model.elements[0].cl == before
    assert not main_window.isWindowModified()
    main_window.act_redo.trigger()
    assert main_window.doc.model.elements[0].cl == 10.5
    # a freedom number lives in the N tuple
    assert tm.setData(_cell(main_window, "elements", 1, "N5"), "42")
    assert main_window.doc.model.elements[1].N[4] == 42
    main_window.act_undo.trigger()
    assert main_window.doc.model.elements[1].N[4] != 42


def test_integral_fields_refuse_decimals(main_window, deck):
    main_window.project.open_path(deck("ex5"), ask=False)
    page = _page(main_window, "elements")
    idx = _cell(main_window, "elements", 0, "nii")
    depth = main_window.doc.undo_stack.count()
    assert not page.table_model.setData(idx, "1.5")
    assert "whole number" in page.table_model.last_error
    assert main_window.doc.undo_stack.count() == depth
    editor = page.view.itemDelegate().createEditor(page.view, None, idx)
    assert editor.validator().validate("1.5", 0)[0] == QValidator.Invalid
    assert editor.validator().validate("-7", 0)[0] == QValidator.Acceptable
    lpe = _page(main_window, "loops").view.itemDelegate().createEditor(
        page.view, None, _cell(main_window, "loops", 0, "lpe"))
    assert lpe.validator().validate("1 2 -7", 0)[0] == QValidator.Acceptable
    assert lpe.validator().validate("1 2.", 0)[0] == QValidator.Invalid
    loops = _page(main_window, "loops").table_model
    assert loops.setData(_cell(main_window, "loops", 0, "lpe"), "1 2 -7")
    assert main_window.doc.model.loops[0].elements == [1, 2, -7]


def test_rows_added_removed_and_moved_keep_their_count(main_window, deck):
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    page = _page(main_window, "joints")
    nj = doc.model.char.nj
    page.select(1, 0)
    page.add_row()
    assert len(doc.model.joints) == nj + 1 and doc.model.char.nj == nj + 1
    assert doc.model.joints[2].jn == max(j.jn for j in doc.model.joints)
    main_window.act_undo.trigger()     # one step undoes the row and its count
    assert len(doc.model.joints) == nj and doc.model.char.nj == nj
    first, second = doc.model.joints[0].jn, doc.model.joints[1].jn
    page.select(0, 0)
    page.move_row(+1)
    assert [j.jn for j in doc.model.joints[:2]] == [second, first]
    assert page.current_row() == 1
    main_window.act_undo.trigger()
    assert [j.jn for j in doc.model.joints[:2]] == [first, second]
    page.select(0, 0)
    page.remove_row()
    assert doc.model.char.nj == nj - 1 and doc.model.joints[0].jn == second
    main_window.act_undo.trigger()
    assert doc.model.joints[0].jn == first and doc.model.char.nj == nj


def test_problems_are_listed_live_and_select_their_cell(main_window, deck, qtbot):
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    assert not [p for p in doc.problems if p.severity == "error"]
    with qtbot.waitSignal(doc.problems_changed, timeout=3000):
        _page(main_window, "elements").table_model.setData(
            _cell(main_window, "elements", 2, "nti"), "99")
    hits = [p for p in doc.problems if p.record == "element" and p.number == 3]
    assert hits and hits[0].field == "nti"
    panel = main_window.problems
    rows = [i for i, t in enumerate(panel.texts()) if "element 3" in t]
    assert rows
    main_window.show_code_editor()
    panel.clicked.emit(panel.problems_model.index(rows[0]))
    assert main_window.pages.currentWidget() is main_window.data_editor
    page = _page(main_window, "elements")
    assert main_window.data_editor.tabs.currentWidget() is page
    cur = page.view.currentIndex()
    assert (cur.row(), page.kind.columns[cur.column()].name) == (2, "nti")
    tm = page.table_model
    assert tm.data(cur, Qt.BackgroundRole) is not None      # the bad cell is coloured
    assert hits[0].message in tm.data(cur, Qt.ToolTipRole)


def test_picture_is_the_solved_configuration(main_window, deck):
    from dames_core.geometry import Geometry
    from dames_gui.views.mechanism_view import solve_configuration
    main_window.project.open_path(deck("ex5"), ask=False)
    model = main_window.doc.model
    config = solve_configuration(model)
    assert config.note == "" and config.positions is not None
    # ex5's tc(1) = 2 pi sin(.3927 tm) + 1.5708 - ti(3) fixes phi3 at t = 0
    assert config.q[2] == pytest.approx(1.5708, abs=1e-9)
    # the loops close: every element's drawn ends are exactly its own vector apart
    index = {j.jn: i for i, j in enumerate(model.joints)}
    pos = config.positions
    drawn = np.array([pos[index[e.nti]] - pos[index[e.nii]] for e in model.elements])
    assert np.allclose(drawn, Geometry(model).element_vectors(config.q), atol=1e-8)
    # ... which the raw estimates do not do (so the solve mattered)
    raw = Geometry(model).joint_positions(np.array(model.initial_coordinates()))
    raw_drawn = np.array([raw[index[e.nti]] - raw[index[e.nii]] for e in model.elements])
    assert not np.allclose(raw_drawn, Geometry(model).element_vectors(
        np.array(model.initial_coordinates())), atol=1e-6)
    assert np.allclose(main_window.data_editor.picture.positions, pos)


def test_selected_element_and_joint_are_highlighted(main_window, deck):
    main_window.project.open_path(deck("ex5"), ask=False)
    view = main_window.data_editor.picture
    assert view.positions is not None, view.note
    model = main_window.doc.model
    index = {j.jn: i for i, j in enumerate(model.joints)}
    main_window.data_editor.select_cell("elements", 3, 0)
    e = model.elements[3]
    x, y = view.hilite.getData()
    assert np.allclose(np.c_[x, y], view.positions[[index[e.nii], index[e.nti]]])
    main_window.data_editor.select_cell("joints", 2, 0)
    pts = np.array([[p.pos().x(), p.pos().y()] for p in view.joint_hilite.points()])
    assert np.allclose(pts, view.positions[[2]])
    main_window.data_editor.select_cell("loops", 1, 0)     # loop 2: elements 3 4 5 -7
    x, y = view.hilite.getData()
    loop = {abs(n) for n in model.loops[1].elements}
    expected = [view.positions[[index[e.nii], index[e.nti]]] for e in model.elements
                if e.ne in loop]
    assert np.allclose(np.c_[x, y], np.concatenate(expected))


def test_picture_is_redrawn_after_an_edit(main_window, deck, qtbot):
    main_window.project.open_path(deck("ex5"), ask=False)
    view = main_window.data_editor.picture
    before = None if view.positions is None else view.positions.copy()
    row = next(i for i, e in enumerate(main_window.doc.model.elements) if e.ne == 1)
    _page(main_window, "elements").table_model.setData(
        _cell(main_window, "elements", row, "cl"), "20")
    qtbot.waitUntil(lambda: view.positions is not None and (
        before is None or not np.allclose(view.positions, before)), timeout=3000)


def test_ground_is_where_no_coordinate_moves_a_joint(main_window):
    from dames_gui.views.mechanism_view import solve_configuration
    from dames_gui.project_actions import EXAMPLES
    assert main_window.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    model = main_window.doc.model
    config = solve_configuration(model)
    fixed = {j.jn for j, f in zip(model.joints, config.fixed) if f}
    # the four-bar's frame: joint 1 at the origin and joint 4 at the end of the fixed
    # element 4 (cl = 0.4, alc = 0, no coordinate)
    assert fixed == {1, 4}
    assert np.allclose(config.positions[[0, 3]], [[0, 0], [0.4, 0]])


def test_typing_in_a_cell_goes_through_the_integer_editor(main_window, deck, qtbot):
    from PySide6.QtWidgets import QLineEdit
    main_window.project.open_path(deck("ex5"), ask=False)
    page = _page(main_window, "elements")
    idx = _cell(main_window, "elements", 0, "nti")
    main_window.data_editor.select_cell("elements", 0, idx.column())   # shows the page
    page.view.edit(idx)
    editor = page.view.findChild(QLineEdit)
    assert editor is not None
    editor.selectAll()
    qtbot.keyClicks(editor, "3.5")               # the '.' is refused while typing
    assert editor.text() == "35"
    qtbot.keyClick(editor, Qt.Key_Return)            # Qt commits on the next loop turn
    qtbot.waitUntil(lambda: main_window.doc.model.elements[0].nti == 35, timeout=2000)
    main_window.act_undo.trigger()
    assert main_window.doc.model.elements[0].nti == 2


def test_a_model_built_from_nothing(main_window, qtbot):
    """Every page takes new rows on a new model; the counts follow; undo empties it."""
    doc = main_window.doc
    assert main_window.data_editor.picture.positions is None
    assert "no joints" in main_window.data_editor.caption.text()
    for key in ("elements", "loops", "joints", "variable_masses", "primaries", "estimates"):
        page = _page(main_window, key)
        main_window.data_editor.tabs.setCurrentWidget(page)
        page.add_row()
        page.add_row()
        assert page.table_model.rowCount() == 2
    c = doc.model.char
    assert (c.nel, c.nl, c.nj, c.nvm, c.npc) == (2, 2, 2, 2, 2)
    assert [j.jn for j in doc.model.joints] == [1, 2]
    _page(main_window, "elements").table_model.setData(_cell(main_window, "elements", 0,
                                                             "nti"), "2")
    _page(main_window, "joints").table_model.setData(_cell(main_window, "joints", 1, "mpe"),
                                                     "1")
    qtbot.waitUntil(lambda: doc.problems != [], timeout=3000)   # counts, lengths ...
    main_window.data_editor.redraw()                            # draws whatever it can
    while doc.undo_stack.canUndo():
        main_window.act_undo.trigger()
    assert doc.model.to_dict() == type(doc.model)().to_dict() and not doc.dirty


# -- the live check keeps one Assembly (issue 16) -------------------------------------------
def _edit(win, qtbot, key, row, name, text):
    """Type ``text`` into a cell and wait for the debounced check."""
    with qtbot.waitSignal(win.doc.problems_changed, timeout=3000):
        assert _page(win, key).table_model.setData(_cell(win, key, row, name), text)


def _count_prepares(monkeypatch):
    """The full prepares the document runs (a with_values of the same topology is none)."""
    import dames_gui.document as document
    calls = []

    def counted(model):
        calls.append(model)
        return real(model)
    real = document.prepare
    monkeypatch.setattr(document, "prepare", counted)
    return calls


def test_a_value_edit_keeps_the_topology_of_the_documents_assembly(main_window, deck, qtbot,
                                                                   monkeypatch):
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    old = doc.assembly
    assert old is not None and doc.current_assembly() is old
    prepares = _count_prepares(monkeypatch)
    _edit(main_window, qtbot, "elements", 0, "cl", "20")
    new = doc.assembly
    assert new is not None and new is not old and new.topology is old.topology
    assert not prepares                                   # only the values were checked
    assert new.model.elements[0].cl == 20 and new.geometry.cl[0] == 20
    assert old.model.elements[0].cl != 20                 # a snapshot: edits do not reach it
    # an edit waiting for its check has no current Assembly; checked() runs the check
    assert _page(main_window, "elements").table_model.setData(
        _cell(main_window, "elements", 0, "cl"), "21")
    assert doc.current_assembly() is None
    problems, assembly = doc.checked()
    assert assembly is doc.assembly is doc.current_assembly()
    assert assembly.model.elements[0].cl == 21 and assembly.topology is old.topology
    assert not [p for p in problems if p.severity == "error"] and not prepares


def test_a_topology_edit_makes_a_new_topology(main_window, deck, qtbot):
    from dames_gui import commands
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    old = doc.assembly
    text = doc.model.code.get("usload")
    with qtbot.waitSignal(doc.problems_changed, timeout=3000):   # the code's text is topology
        doc.push(commands.SetCode(doc, "usload", text + "\n; a comment changes no value\n"))
    assert doc.assembly is not None and doc.assembly.topology is not old.topology
    # a new element row is another topology too (and its zero fields are errors)
    _page(main_window, "elements").select(0, 0)
    with qtbot.waitSignal(doc.problems_changed, timeout=3000):
        _page(main_window, "elements").add_row()
    assert doc.assembly is None and any(p.severity == "error" for p in doc.problems)


def test_an_error_drops_the_assembly_and_the_next_valid_edit_prepares_again(
        main_window, deck, qtbot, monkeypatch):
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    old = doc.assembly
    prepares = _count_prepares(monkeypatch)
    _edit(main_window, qtbot, "elements", 2, "nti", "99")
    assert doc.assembly is None and doc.current_assembly() is None
    assert any(p.record == "element" and p.number == 3 and p.field == "nti"
               for p in doc.problems)
    assert len(prepares) == 0            # from an Assembly: with_values, which found it
    with qtbot.waitSignal(doc.problems_changed, timeout=3000):
        main_window.act_undo.trigger()
    assert len(prepares) == 1            # no Assembly to start from: a full prepare
    assert doc.assembly is not None and doc.assembly.topology is not old.topology
    assert doc.assembly.model.elements[2].nti == old.model.elements[2].nti
    # the next value edit starts from the new Assembly
    _edit(main_window, qtbot, "elements", 0, "cl", "20")
    assert len(prepares) == 1 and doc.assembly.topology is not old.topology
    # a new model is prepared, whatever the last one was
    main_window.project.open_path(deck("ex5"), ask=False)
    assert len(prepares) == 2 and doc.assembly is not None


def test_a_failing_check_is_a_problem_and_the_next_check_prepares_again(
        main_window, deck, qtbot, monkeypatch):
    from dames_core.assembly import Assembly

    def broken(self, model):
        raise RuntimeError("a core bug")
    main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    monkeypatch.setattr(Assembly, "with_values", broken)
    _edit(main_window, qtbot, "elements", 0, "cl", "20")
    assert doc.assembly is None
    assert [p.message for p in doc.problems] == [
        "the checker failed (RuntimeError: a core bug)"]
    view = main_window.data_editor.picture
    assert view.positions is not None and "the checker failed" in view.note
    assert main_window.isVisible()
    monkeypatch.undo()
    prepares = _count_prepares(monkeypatch)
    _edit(main_window, qtbot, "elements", 0, "cl", "21")
    assert len(prepares) == 1 and doc.assembly is not None and view.note == ""


def test_the_preview_is_the_start_position_of_the_documents_assembly(main_window, deck,
                                                                     qtbot, monkeypatch):
    from dames_core.assembly import Assembly
    from dames_gui.views.mechanism_view import solve_configuration
    main_window.project.open_path(deck("ex5"), ask=False)
    doc, view = main_window.doc, main_window.data_editor.picture
    asked = []
    real = Assembly.start_position

    def spied(self):
        asked.append(self)
        return real(self)
    monkeypatch.setattr(Assembly, "start_position", spied)
    row = next(i for i, e in enumerate(doc.model.elements) if e.ne == 1)
    _edit(main_window, qtbot, "elements", row, "cl", "20")
    assembly = doc.assembly
    assert asked == [assembly]          # the redraw followed the check, from its Assembly
    q = real(assembly)
    np.testing.assert_array_equal(view.positions, assembly.geometry.joint_positions(q))
    config = solve_configuration(doc.model, check=doc.checked)
    np.testing.assert_array_equal(config.q, q)
    assert asked == [assembly, assembly]   # the check was current: not run again
    # without a check at hand the model is prepared: the same configuration
    np.testing.assert_array_equal(solve_configuration(doc.model).q, q)
    assert "solved from the initial estimates" in main_window.data_editor.caption.text()


def test_the_preview_of_a_model_with_errors_is_at_the_estimates_with_the_reason(
        main_window, deck, qtbot):
    from dames_core.geometry import Geometry
    from dames_gui.views.mechanism_view import solve_configuration
    main_window.project.open_path(deck("ex5"), ask=False)
    doc, view = main_window.doc, main_window.data_editor.picture
    _edit(main_window, qtbot, "elements", 2, "nti", "99")
    assert doc.assembly is None
    assert view.note.startswith("drawn at the initial estimates, not solved: ")
    assert "element 3, field nti" in view.note and "joint 99" in view.note
    assert main_window.data_editor.caption.text() == view.note
    q0 = np.array(doc.model.initial_coordinates())
    np.testing.assert_allclose(view.positions, Geometry(doc.model).joint_positions(q0))
    assert solve_configuration(doc.model).note == view.note    # prepared here: the same
    # a code error: named as the problems panel names it
    from dames_gui import commands
    main_window.act_undo.trigger()
    doc.push(commands.SetCode(doc, "uscons", doc.model.code.get("uscons") + "\ntc(1)=(\n"))
    doc.validate()
    assert doc.code_errors and not [p for p in doc.problems if p.record == "code"]
    assert "#uscons, line" in view.note and view.positions is not None


def test_the_problems_listed_are_those_of_the_checks_after_a_value_edit(main_window, deck,
                                                                        qtbot):
    """The panel shows what validate and the code check find, whichever way the document
    checked (a full prepare or with_values): the deck's topology warning keeps its line."""
    from dames_core.lang import check_model_code
    from dames_core.validate import validate
    main_window.project.open_path(deck("ex7"), ask=False)
    doc = main_window.doc
    first = list(doc.problems)
    assert first == validate(doc.model) and first[0].severity == "warning"
    assert first[0].line is not None                       # at its place in the deck
    old = doc.assembly
    _edit(main_window, qtbot, "joints", 0, "xma", "2.5")
    assert doc.assembly.topology is old.topology
    assert doc.problems == validate(doc.model) == first
    texts = main_window.problems.texts()
    assert texts == [f"{p.severity}: {p.where()}: {p.message}" for p in first]
    # a compile error: listed once, as the code check's (which the expression editor marks)
    from dames_gui import commands
    doc.push(commands.SetCode(doc, "usload", doc.model.code.get("usload") + "\nfpc(1)=(\n"))
    doc.validate()
    assert [e.message for e in doc.code_errors] == \
        [e.message for e in check_model_code(doc.model)] != []
    assert doc.problems == [p for p in validate(doc.model) if p.record != "code"]
    assert doc.assembly is None
