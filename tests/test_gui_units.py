"""The unit system in the main window's status line: inferred from a deck's gr and said
so; a project's stored choice shown as it is; the user's choice in the results window
is the project's (issue 20)."""
import pytest

from dames_core.results import ResultsBuilder
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

from conftest import EXAMPLES, THESIS_DECKS

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


def test_a_deck_in_inches_says_its_units_were_inferred(main_window):
    assert main_window.project.open_path(THESIS_DECKS / "ex3-car-rough-road.dat", ask=False)
    assert "units: IPS (inferred from gr = 386)" in main_window.status_label.text()


def test_a_project_shows_its_stored_units(main_window):
    assert main_window.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    text = main_window.status_label.text()
    assert "units: SI;" in text and "inferred" not in text


def test_the_users_choice_replaces_the_inference(main_window, qtbot):
    from dames_gui.views.results_window import ResultsWindow
    win = main_window
    assert win.project.open_path(THESIS_DECKS / "ex3-car-rough-road.dat", ask=False)
    b = ResultsBuilder("kinematic", 2, win.doc.model.M, 0, 0, 0)
    b.add(0.0)
    b.add(0.1)
    results = ResultsWindow(b.build(), win.doc.model, document=win.doc)
    qtbot.addWidget(results)
    assert results.units_box.currentData() == "IPS"    # the results open in inches
    results.set_units("SI")
    win.doc.validate()
    assert "units: SI;" in win.status_label.text()
    win.doc.undo_stack.undo()
    win.doc.validate()
    assert "units: IPS (inferred from gr = 386)" in win.status_label.text()
