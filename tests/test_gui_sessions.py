"""A long desktop session: each run followed by opening the results and simulation
windows leaves one window of each kind, showing the latest results; the earlier
windows and results are freed (issue 23, "Long sessions"; the 100-run soak with its
memory numbers is bench/soak.py --gui)."""
import gc
import weakref

import numpy as np
import pytest
import shiboken6
from PySide6.QtCore import QCoreApplication, QEvent
from PySide6.QtWidgets import QApplication

from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401
from dames_gui.views import result_series as rs

from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints", "raise")]

EX5 = EXAMPLES / "ex5-3r-robot.dames"
RUNS = 6     # each builds two windows: enough to see a count that grows


def _open_ex5(win, steps=6):
    """Thesis Example 5's robot (inverse dynamics), cut to a few output steps."""
    assert win.project.open_path(EX5, ask=False)
    win.doc.model.char.tt = (steps - 1) * win.doc.model.char.dt
    return win.doc.model


def _run(win, qtbot):
    with qtbot.waitSignal(win.run_finished, timeout=30000) as blocker:
        win.start_run()
    results, error = blocker.args
    assert error is None and results is win.doc.results
    return results


def _settle():
    """Run Qt's pending deletions (closed windows): a desktop session's event loop does
    this between two user actions; a test has no outer loop to return to."""
    QCoreApplication.sendPostedEvents(None, QEvent.DeferredDelete)
    gc.collect()


def _kinds(win):
    return sorted(type(w).__name__ for w in win.child_windows)


def test_runs_with_both_windows_keep_the_widgets_and_free_the_old_results(
        main_window, qtbot):
    win = main_window
    _open_ex5(win)
    counts, old_results, old_windows = [], [], []
    for _ in range(RUNS):
        results = _run(win, qtbot)
        res, sim = win.show_results(), win.show_simulation()
        assert res.results is results and sim.results is results
        old_results.append(weakref.ref(results))
        old_windows += [weakref.ref(res), weakref.ref(sim)]
        del results, res, sim
        _settle()
        counts.append(len(QApplication.topLevelWidgets()))
    assert counts == [counts[0]] * RUNS, counts
    assert _kinds(win) == ["ResultsWindow", "SimulationWindow"]
    assert [r() is None for r in old_results] == [True] * (RUNS - 1) + [False]
    # the windows of the first nine runs are gone, Qt's widgets and Python's objects (a
    # plot's menus are parentless widgets that the plot's Python object owns)
    assert [w() is not None for w in old_windows] == [False] * 2 * (RUNS - 1) + [True, True]


def test_a_run_while_the_windows_are_open_shows_its_results_in_their_place(
        main_window, qtbot):
    win = main_window
    model = _open_ex5(win)
    _run(win, qtbot)
    res, sim = win.show_results(), win.show_simulation()
    res.move(40, 30)
    res.resize(900, 640)
    res.set_presentation("forces")
    res.set_chosen([1, 2])
    res.tabs.setCurrentWidget(res.table)
    sim.set_traces([model.joints[-1].jn])
    sim.set_speed(2.0)
    sim.seek(0.1)
    geometry = res.geometry()
    old_columns = [c.copy() for c in res.table_model.columns]
    model.elements[1].cl *= 1.5           # the user changes the design, and runs again
    results = _run(win, qtbot)
    assert _kinds(win) == ["ResultsWindow", "SimulationWindow"]
    res2, sim2 = (next(w for w in win.child_windows if type(w) is type(old))
                  for old in (res, sim))
    assert res2 is not res and res2.isVisible() and res2.results is results
    assert res2.geometry() == geometry
    assert res2.presentation.key == "forces" and res2.chosen["forces"] == [1, 2]
    assert res2.tabs.currentWidget() is res2.table
    # the table is the new run's element loads (and they differ from the old run's)
    headers, columns = rs.table(rs.series(results, model, "forces", [1, 2], res2.component))
    assert res2.table_model.headers == list(headers) and len(columns) == 3
    for shown, expected in zip(res2.table_model.columns, columns):
        np.testing.assert_array_equal(shown, expected)
    assert not np.allclose(res2.table_model.columns[1], old_columns[1])
    assert sim2.results is results and list(sim2.traces) == [len(model.joints) - 1]
    assert sim2.speed == 2.0 and sim2.t[sim2.frame] == pytest.approx(0.1)
    np.testing.assert_array_equal(sim2.view.positions, sim2.pos[sim2.frame])
    # the new windows are what the toolbar raises: no third window
    assert win.show_results() is res2 and win.show_simulation() is sim2
    assert len(win.child_windows) == 2


def test_a_window_the_user_closed_stays_closed_and_reopens_on_the_latest_results(
        main_window, qtbot):
    win = main_window
    _open_ex5(win)
    first = _run(win, qtbot)
    res = win.show_results()
    res.close()
    _settle()
    assert not shiboken6.isValid(res) and win.child_windows == []
    del res
    second = _run(win, qtbot)
    assert win.child_windows == []        # a run does not open what the user closed
    first_ref = weakref.ref(first)
    del first
    gc.collect()
    assert first_ref() is None
    again = win.show_results()
    assert again.isVisible() and again.results is second
    assert win.child_windows == [again]


def test_opening_a_window_twice_raises_the_one_open(main_window, qtbot):
    win = main_window
    _open_ex5(win)
    _run(win, qtbot)
    sim = win.show_simulation()
    sim.showMinimized()
    assert win.show_simulation() is sim and not sim.isMinimized()
    guide = win.show_guide()
    assert win.show_guide() is guide
    assert _kinds(win) == ["GuideDialog", "SimulationWindow"]
    guide.close()                         # closed: the next one is new, the old one deleted
    again = win.show_guide()
    assert again is not guide and again.isVisible()
    _settle()
    assert not shiboken6.isValid(guide) and _kinds(win) == ["GuideDialog", "SimulationWindow"]


def test_another_model_closes_the_windows_of_the_old_ones_results(main_window, qtbot):
    win = main_window
    _open_ex5(win)
    _run(win, qtbot)
    win.show_results()
    win.show_simulation()
    assert win.project.open_path(EXAMPLES / "fourbar.dames", ask=False)
    _settle()
    assert win.child_windows == [] and win.doc.results is None
    assert not win.act_results.isEnabled()
