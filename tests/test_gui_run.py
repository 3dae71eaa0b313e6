"""Run analysis in the worker: the window keeps turning, the results are the
thesis's motion, a cancel keeps the partial results, a failure is a message."""
import numpy as np
import pytest
from PySide6.QtCore import QTimer

from dames_core.errors import AnalysisFailure, Cancelled, ModelError
from dames_gui import messages
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


def _kinematic_ex5(win, deck):
    """Thesis Example 5's robot, analysed kinematically (its motion is all tc/sc)."""
    assert win.project.open_path(deck("ex5"), ask=False)
    win.doc.model.char.kd = 0
    return win.doc.model


def test_run_in_the_worker_gives_the_prescribed_motion(main_window, deck, qtbot):
    model = _kinematic_ex5(main_window, deck)
    ticks, shown_while_running = [], []
    ticker = QTimer(main_window, interval=5)
    ticker.timeout.connect(lambda: ticks.append(1))
    ticker.start()
    main_window.run_panel.bar.valueChanged.connect(
        lambda v: shown_while_running.append(main_window.worker is not None))
    with qtbot.waitSignal(main_window.run_finished, timeout=30000) as blocker:
        main_window.act_run.trigger()
        assert main_window.worker is not None and not main_window.act_run.isEnabled()
        assert main_window.run_panel.isVisible()
    ticker.stop()
    results, error = blocker.args
    assert error is None and main_window.worker is None
    assert results is main_window.doc.results and not results.partial
    n = int(round(model.char.tt / model.char.dt)) + 1
    assert results.n == n and main_window.run_panel.bar.value() == n
    # the GUI thread handled progress (and timers) while the worker was still running
    assert any(shown_while_running) and ticks, "the event loop did not turn during the run"
    # tc(1): phi3 = 6.2832 sin(.3927 t) + 1.5708 (thesis 4.2.1 and Example 5)
    t = results.t
    assert np.allclose(results.q[:, 2], 2 * np.pi * np.sin(.3927 * t) + 1.5708, atol=1e-9)
    assert np.allclose(results.qd[:, 2], 2 * np.pi * .3927 * np.cos(.3927 * t), atol=1e-7)
    assert main_window.act_run.isEnabled() and not main_window.run_panel.isVisible()
    assert "finished" in main_window.status_label.text()


def test_cancel_a_long_run_keeps_the_partial_results(main_window, deck, qtbot):
    model = _kinematic_ex5(main_window, deck)
    model.char.dt, model.char.tt = 1e-3, 200.0      # 200 001 steps: minutes of work
    main_window.start_run()
    bar = main_window.run_panel.bar
    qtbot.waitUntil(lambda: bar.value() >= 2, timeout=10000)
    assert bar.maximum() == 200001
    assert main_window.run_panel.elapsed_label.text().endswith(" s")
    with qtbot.waitSignal(main_window.run_finished, timeout=10000) as blocker:
        main_window.run_panel.cancel_button.click()
    results, error = blocker.args
    assert results is None and isinstance(error, Cancelled)
    partial = main_window.doc.results
    assert partial is not None and partial.partial and 1 <= partial.n < 200001
    assert np.allclose(partial.q[:, 2], 2 * np.pi * np.sin(.3927 * partial.t) + 1.5708)
    assert messages.last_error is None         # a cancel is no error
    assert "cancelled" in main_window.status_label.text()


def test_a_model_error_is_a_message_that_says_where(main_window, deck, qtbot):
    _kinematic_ex5(main_window, deck)
    main_window.doc.model.elements[2].nti = 99
    with qtbot.waitSignal(main_window.run_finished, timeout=10000) as blocker:
        main_window.start_run()
    assert isinstance(blocker.args[1], ModelError)
    title, text = messages.last_error
    assert "element 3" in text and "nti" in text and "Traceback" not in text


def test_a_failed_analysis_is_a_message_with_the_time(main_window, deck, qtbot):
    model = _kinematic_ex5(main_window, deck)
    # a crank as long as the frame is wide cannot close loop 1 at every time step
    model.elements[0].cl = 500.0
    with qtbot.waitSignal(main_window.run_finished, timeout=20000) as blocker:
        main_window.start_run()
    assert isinstance(blocker.args[1], AnalysisFailure)
    title, text = messages.last_error
    assert "t = " in text and "Traceback" not in text


def test_results_and_simulation_open_after_a_run(main_window, deck, qtbot):
    _kinematic_ex5(main_window, deck)
    assert not main_window.act_results.isEnabled()
    assert "run an analysis first" in main_window.act_results.toolTip()
    with qtbot.waitSignal(main_window.run_finished, timeout=30000):
        main_window.start_run()
    for act in (main_window.act_results, main_window.act_simulation):
        assert act.isEnabled()
        before = len(main_window.child_windows)
        act.trigger()
        assert len(main_window.child_windows) == before + 1, messages.last_error
        assert main_window.child_windows[-1].isVisible()


def test_equilibrium_progress_counts_iterations(main_window, qtbot):
    from dames_gui.project_actions import EXAMPLES
    assert main_window.project.open_path(EXAMPLES / "ex6-slider-crank-equilibrium.dames",
                                         ask=False)
    formats = []
    main_window.run_panel.bar.valueChanged.connect(
        lambda _v: formats.append(main_window.run_panel.bar.format()))
    with qtbot.waitSignal(main_window.run_finished, timeout=30000) as blocker:
        main_window.start_run()
    results, error = blocker.args
    assert error is None and results.kind == "equilibrium"
    assert formats and all(f.startswith("iteration") for f in formats if "%v" in f)
    # thesis Example 6: phi1 = 0.510528 at the stable equilibrium (thesis-notes)
    assert results.q[-1, 0] == pytest.approx(0.510528, abs=1e-5)


def test_a_run_starts_from_the_live_checks_assembly_only_when_it_is_the_models(
        main_window, deck, qtbot, monkeypatch):
    from dames_core import api
    from dames_core.assembly import Assembly
    seen = []
    real_run = api.run
    monkeypatch.setattr(api, "run", lambda m, **kw: seen.append(m) or real_run(m, **kw))
    assert main_window.project.open_path(deck("ex5"), ask=False)
    doc = main_window.doc
    doc.checked()                                   # the live check has run
    for edit in (lambda: None, lambda: setattr(doc.model.char, "kd", 0)):
        edit()                                      # kd = 0 bypasses the undo stack
        with qtbot.waitSignal(main_window.run_finished, timeout=60000) as blocker:
            main_window.start_run()
        results, error = blocker.args
        assert error is None and results.kind == doc.model.kind
    assert isinstance(seen[0], Assembly) and seen[0] is doc.assembly
    assert not isinstance(seen[1], Assembly)        # not the stale one: the model, copied
    assert seen[1] is not doc.model and seen[1] == doc.model
