"""Analysis > Run settings: every run setting of the core in one form, each change one undo step,
and the next run uses it."""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from dames_core import integrators
from dames_core.model import OBJECT, Settings
from dames_gui.testing import fresh_settings, make_window  # noqa: F401



def test_every_setting_has_a_field_and_edits_are_undoable(qtbot, make_window):
    w = make_window()
    d = w.show_run_settings()
    assert set(d.editors) == {a.attr for a in Settings.ATTRIBUTES if a.kind != OBJECT}
    combo = d.editors["integrator"]
    assert tuple(combo.itemText(i) for i in range(combo.count())) == integrators.INTEGRATORS
    d.editors["modes"].setValue(3)
    combo.setCurrentText("rk4")
    s = w.doc.model.settings
    assert (s.modes, s.integrator) == (3, "rk4")
    w.doc.undo_stack.undo()
    assert s.integrator == "adaptive" and combo.currentText() == "adaptive"
    w.doc.undo_stack.undo()
    assert s.modes == 0 and d.editors["modes"].value() == 0
    w.doc.undo_stack.redo()
    assert s.modes == 3 and d.editors["modes"].value() == 3


def test_a_bad_number_is_refused_with_its_reason(qtbot, make_window):
    w = make_window()
    d = w.show_run_settings()
    e = d.editors["rtol"]
    e.setText("1e-x")
    QTest.keyClick(e, Qt.Key_Return)
    assert w.doc.model.settings.rtol == 1e-10
    assert d.error.text() == "rtol: '1e-x' is not a finite number; the setting stays 1e-10"
    assert e.text() == "1e-10"
    e.setText("1e-8")
    QTest.keyClick(e, Qt.Key_Return)
    assert w.doc.model.settings.rtol == 1e-8 and d.error.text() == ""
