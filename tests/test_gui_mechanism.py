"""A mechanism file in the desktop program: its records are shown, read-only, until
detached (one undo step), and Save As keeps the description."""
import pytest
from PySide6.QtCore import Qt

from dames_core import api
from dames_gui import messages
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]

#: the shipped four-bar mechanism file, run for a tenth of a second
FOURBAR = (EXAMPLES / "fourbar.toml").read_text().replace("duration = 1.0", "duration = 0.1")


def test_mechanism_records_are_read_only_until_detached(main_window, tmp_path):
    path = tmp_path / "fourbar.toml"
    path.write_text(FOURBAR)
    win = main_window
    assert win.project.open_path(path, ask=False), messages.last_error
    doc, editor = win.doc, win.data_editor
    assert doc.model.mechanism is not None
    assert "mechanism file" in doc.name
    page = editor.pages["elements"]
    cell = page.table_model.index(0, 1)
    assert not page.table_model.flags(cell) & Qt.ItemIsEditable
    assert not editor.banner.isHidden()
    assert all(not b.isEnabled() for b in page.buttons)
    assert all(ed.isReadOnly() for ed in win.code_editor.editors.values())

    editor.detach()                       # one undo step
    assert doc.model.mechanism is None
    assert page.table_model.flags(cell) & Qt.ItemIsEditable
    assert editor.banner.isHidden()
    assert all(b.isEnabled() for b in page.buttons)
    assert not any(ed.isReadOnly() for ed in win.code_editor.editors.values())
    doc.undo_stack.undo()
    assert doc.model.mechanism is not None
    assert not page.table_model.flags(cell) & Qt.ItemIsEditable

    target = tmp_path / "fourbar.dames"
    doc.save(target)                     # the project keeps the description
    again = api.load(target)
    assert again.mechanism is not None
    assert again.mechanism.data == doc.model.mechanism.data
    assert again.elements == doc.model.elements


def test_results_read_in_the_mechanism_names(tmp_path):
    """The curves, the driving-loads page and the trace list name the file's points,
    coordinates and drivers."""
    from dames_gui.views import result_series as rs
    from dames_core.mechanism import parse_mechanism
    model = parse_mechanism(FOURBAR.replace('kind = "kinematic"', 'kind = "inverse"')
                            .replace('points = ["A", "B"]',
                                     'points = ["A", "B"]\nmass = 0.2\ninertia = 1e-4'))
    results = api.run(model)
    assert rs.choices(results, model, "positions") == ["crank.angle", "coupler.angle",
                                                       "rocker.angle"]
    assert rs.choices(results, model, "joints")[:2] == ["A x", "A y"]
    assert rs.choices(results, model, "driving") == ["crank torque"]
    (torque,) = rs.series(results, model, "driving", [0])
    assert "N·m" in torque.y_label
    assert torque.y == pytest.approx(results.extras["driver_loads"][:, 0])
