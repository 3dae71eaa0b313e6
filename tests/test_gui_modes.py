"""The desktop program's natural frequencies (issue 19): the results window's
"Natural frequencies" presentation with the motion's harmonics as lines, the modes run
setting, and the simulation window's "show mode k"."""
import math

import numpy as np
import pytest

from dames_core import api
from dames_gui.views.results_window import ResultsWindow
from dames_gui.views.simulation_window import SimulationWindow
from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


@pytest.fixture(scope="module")
def run():
    """The example four-bar (elastic links), with masses at B and C, 3 modes per step."""
    model = api.load(EXAMPLES / "fourbar.dames")
    model.char.tt, model.char.dt = 0.5, 0.025
    model.joints[1].xma = model.joints[2].xma = 0.5
    model.settings.modes = 3
    return model, api.run(model)


def test_frequencies_presentation_draws_the_modes_and_the_harmonics(qtbot, run):
    model, results = run
    w = ResultsWindow(results, model)
    qtbot.addWidget(w)
    assert "frequencies" in w.presentation_keys()
    w.set_presentation("frequencies")
    series = w.current_series()
    names = [s.name for s in series]
    assert names[:3] == ["f1", "f2", "f3"]
    lines = results.info["motion_frequencies"]
    assert lines[0] == pytest.approx(1.0)          # the crank turns at 2 pi rad/s
    assert len(series) == 3 + len(lines) and "harmonic" in names[3]
    np.testing.assert_array_equal(series[0].y, results.extras["frequencies"][:, 0])
    assert np.all(series[3].y == lines[0]) and series[0].y_label == "frequency (Hz)"
    assert len(w.plot.curves) == len(series)
    # the mode shapes are not repeated under "Other results"
    if "extras" in w.presentation_keys():
        w.set_presentation("extras")
        assert not any(s.name.startswith(("frequencies", "mode_shapes"))
                       for s in w.current_series())


def test_show_mode_k_swings_the_shape_at_the_frame(qtbot, run):
    model, results = run
    w = SimulationWindow(results, model)
    qtbot.addWidget(w)
    w.show()
    assert w.mode_box.isEnabled() and w.mode_number.maximum() == 3
    w.set_frame(4)
    assert w.mode_positions(4) is None
    w.mode_number.setValue(2)
    w.mode_box.setChecked(True)
    assert w.mode_timer.isActive()
    u = w.mode_translations(4, 2)
    extent = np.ptp(w.pos.reshape(-1, 2), axis=0).max()
    assert np.hypot(u[:, 0], u[:, 1]).max() == pytest.approx(0.1 * extent)
    x, _ = w.view.deflected.getData()
    assert x is not None and len(x) > 0
    f2 = results.extras["frequencies"][4, 1]
    assert f"mode 2: {f2:.4g} Hz" in w.time_text.toPlainText()
    w.mode_phase = 0.0
    w.set_frame(4)
    first = w.mode_positions(4)
    np.testing.assert_allclose(first, w.pos[4] + u)
    w.mode_phase = math.pi
    np.testing.assert_allclose(w.mode_positions(4), w.pos[4] - u)
    before = w.mode_phase
    w._mode_tick()
    assert w.mode_phase != before                  # it swings on its own timer
    w.mode_box.setChecked(False)
    assert not w.mode_timer.isActive()
    w.close()


def test_no_modes_no_mode_control(qtbot):
    model = api.load(EXAMPLES / "fourbar.dames")
    model.char.tt = 0.1
    w = SimulationWindow(api.run(model), model)
    qtbot.addWidget(w)
    assert not w.mode_box.isEnabled()
    assert "frequencies" not in ResultsWindow(api.run(model), model).presentation_keys()
