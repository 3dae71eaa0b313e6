"""The simulation window: it draws the joints of Results frame by frame, plays on its
timer at the chosen speed, loops, steps, seeks; traces, fit-all view, exaggerated
deflections; GIF/MP4/PNG export with the expected frames."""
import numpy as np
import pytest
from PySide6.QtGui import QImage

from dames_core.geometry import Geometry
from dames_gui.views import result_series as rs
from dames_gui.views.simulation_window import SPEEDS, SimulationWindow

from gui_support import KINDS, example, ink as _ink

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


@pytest.fixture
def sim(qtbot):
    made = []

    def make(kind):
        model, results = example(kind)
        w = SimulationWindow(results, model)
        qtbot.addWidget(w)
        w.resize(700, 500)
        w.show()
        made.append(w)
        return w, model, results

    yield make
    for w in made:
        w.close()
        assert not w.timer.isActive()


def _drawn_joints(w):
    x, y = w.view.joints.getData()
    return np.column_stack([x, y])


@pytest.mark.parametrize("kind", list(KINDS))
def test_the_animation_advances_frames_on_its_timer(sim, qtbot, kind):
    w, model, results = sim(kind)
    np.testing.assert_array_equal(_drawn_joints(w), results.joint_pos[0])
    w.set_speed(10.0)
    w.play()
    assert w.playing and w.play_button.text() == "Pause"
    qtbot.waitUntil(lambda: w.frame >= 2, timeout=5000)
    w.pause()
    assert not w.playing
    i = w.frame
    np.testing.assert_array_equal(_drawn_joints(w), results.joint_pos[i])
    assert w.slider.value() == i
    if kind == "equilibrium":
        assert w.time_label.text() == f"iteration {i} of {results.n - 1}"
    else:
        assert w.time_label.text() == f"t = {results.t[i]:.4g} s"
    assert w.time_text.toPlainText() == w.time_label.text()   # no deflections shown


def test_play_runs_at_the_chosen_speed_of_real_time(sim):
    w, model, results = sim("kinematic")
    t = results.t
    for speed, wall in ((0.1, 2.0), (2.0, 0.37), (10.0, 0.011)):
        w.seek(0.0)
        w.set_speed(speed)
        w.advance(wall)
        # the frame shown is the last output step at or before speed * wall
        assert t[w.frame] <= speed * wall + 1e-12 < t[w.frame + 1]
    assert SPEEDS[0] == 0.1 and SPEEDS[-1] == 10.0


def test_the_end_stops_or_loops(sim):
    w, model, results = sim("kinematic")
    t = results.t
    w.play()
    w.advance(2 * t[-1])                 # past the end: stop at the last frame
    assert w.frame == results.n - 1 and not w.playing
    w.loop_box.setChecked(True)
    w.seek(0.0)
    w.play()
    span = t[-1] - t[0]
    w.advance(span + 0.25 * span)        # past the end: wrap around
    assert w.playing
    assert t[w.frame] <= 0.25 * span + 1e-9 < t[w.frame + 1]
    w.pause()


def test_the_slider_and_the_steps_move_to_a_chosen_time(sim, qtbot):
    w, model, results = sim("inverse")
    target = 1.234
    w.seek(target)
    i = int(np.argmin(np.abs(results.t - target)))
    assert w.slider.value() == i == w.frame
    np.testing.assert_array_equal(_drawn_joints(w), results.joint_pos[i])
    w.step_button.click()
    assert w.frame == i + 1 and w.slider.value() == i + 1
    w.back_button.click()
    w.back_button.click()
    assert w.frame == i - 1
    w.slider.setValue(5)               # dragging the slider
    np.testing.assert_array_equal(_drawn_joints(w), results.joint_pos[5])
    assert w.clock == results.t[5]
    w.seek(1e9)
    assert w.frame == results.n - 1
    w.step(1)                          # no step past the end
    assert w.frame == results.n - 1


def test_traces_follow_the_chosen_joints_up_to_now(sim):
    w, model, results = sim("kinematic")
    moving = [j.jn for j in model.joints][-2:]
    w.set_traces(moving)
    w.seek(results.t[40])
    for jn in moving:
        j = [jj.jn for jj in model.joints].index(jn)
        x, y = w.traces[j].getData()
        np.testing.assert_array_equal(x, results.joint_pos[:41, j, 0])
        np.testing.assert_array_equal(y, results.joint_pos[:41, j, 1])
    assert w.trace_model.is_checked(len(model.joints) - 1)
    w.set_traces([])
    assert not w.traces


def test_the_view_fits_the_whole_motion(sim):
    w, model, results = sim("inverse")
    (x0, x1), (y0, y1) = w.view.viewRange()
    pts = results.joint_pos.reshape(-1, 2)
    assert x0 < pts[:, 0].min() and pts[:, 0].max() < x1
    assert y0 < pts[:, 1].min() and pts[:, 1].max() < y1
    before = w.view.viewRange()
    for i in (10, 40, results.n - 1):
        w.set_frame(i)
        assert w.view.viewRange() == before   # fitted once, not per frame


def test_exaggerated_deflections_stretch_each_element_by_its_axial_force(sim):
    """The joints' elastic translations give each element the extension N L / (E A)."""
    w, model, results = sim("inverse")
    assert w.deflection_box.isEnabled()
    defl = rs.joint_deflections(results, model)
    nat = results.extras["natural_loads"].reshape(results.n, -1, 3)
    geom = Geometry(model)
    index = {jn: i for i, jn in enumerate(results.joint_numbers)}
    checked = 0
    for k, e in enumerate(model.elements):
        if e.is_virtual:
            continue
        for i in (0, 33, 80):
            L, theta = geom.lengths_angles(results.q[i])
            du = defl[i, index[e.nti]] - defl[i, index[e.nii]]
            stretch = du @ np.array([np.cos(theta[k]), np.sin(theta[k])])
            N = model.char.el * e.ar / L[k] * stretch
            assert N == pytest.approx(nat[i, k, 0], rel=1e-7, abs=1e-9 * np.nanmax(np.abs(nat)))
            checked += 1
    assert checked == 21
    # the overlay is the rigid drawing plus scale times the deflections
    w.deflection_box.setChecked(True)
    w.scale_box.setValue(7.0)
    w.set_frame(33)
    assert w.time_text.toPlainText().endswith("deflections x 7")
    x, y = w.view.deflected.getData()
    expected = results.joint_pos[33] + 7.0 * defl[33]
    first = model.elements[0]
    np.testing.assert_allclose([x[0], y[0]], expected[index[first.nii]], rtol=1e-12)
    np.testing.assert_allclose([x[1], y[1]], expected[index[first.nti]], rtol=1e-12)
    w.deflection_box.setChecked(False)
    assert w.view.deflected.getData()[0] is None or len(w.view.deflected.getData()[0]) == 0


def test_no_deflections_for_a_kinematic_analysis(sim):
    w, model, results = sim("kinematic")
    assert not w.deflection_box.isEnabled() and w.defl is None


def test_gif_export_has_the_expected_frame_count(sim, tmp_path):
    from PIL import Image
    w, model, results = sim("kinematic")
    w.seek(results.t[17])
    w.set_speed(2.0)
    n = w.export_animation(tmp_path / "motion.gif", stride=10)
    assert n == len(range(0, results.n, 10)) == 11
    with Image.open(tmp_path / "motion.gif") as gif:
        assert gif.n_frames == 11
        assert gif.size == (w.view.width(), w.view.height())
        dt = results.t[1] - results.t[0]
        assert gif.info["duration"] == round(1000 * 10 * dt / 2.0)   # 2x real time
    assert w.frame == 17          # the window shows what it showed before


def test_mp4_export_and_frame_png(sim, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    import imageio.v2 as imageio
    w, model, results = sim("forward")
    n = w.export_animation(tmp_path / "motion.mp4", stride=50)
    assert n == len(range(0, results.n, 50))
    reader = imageio.get_reader(tmp_path / "motion.mp4")
    try:
        assert reader.count_frames() == n
    finally:
        reader.close()
    assert imageio_ffmpeg.get_ffmpeg_exe()
    png = w.save_frame(tmp_path / "frame.png")
    img = QImage(str(png))
    assert (img.width(), img.height()) == (w.view.width(), w.view.height())
    assert _ink(img) > 0.005


def test_screenshots_at_three_times(sim, tmp_path):
    w, model, results = sim("kinematic")
    w.set_traces([model.joints[-1].jn])
    shots = w.save_screenshots(tmp_path)
    assert [p.name for p in shots] == ["simulation-start.png", "simulation-middle.png",
                                       "simulation-end.png"]
    images = [QImage(str(p)) for p in shots]
    assert all(not im.isNull() and _ink(im) > 0.01 for im in images)
    assert images[0] != images[1] != images[2]     # the mechanism moved


def test_an_unwritable_or_unknown_animation_file_is_a_clear_error(sim, tmp_path):
    from dames_core.errors import DamesError
    w, model, results = sim("kinematic")
    for name in ("motion.gif", "motion.mp4", "frame.png"):
        target = tmp_path / "no such folder" / name
        with pytest.raises(DamesError, match="cannot write"):
            (w.save_frame if name.endswith(".png") else w.export_animation)(target)
    with pytest.raises(DamesError, match="use .gif or .mp4"):
        w.export_animation(tmp_path / "motion.avi")
    assert not (tmp_path / "motion.avi").exists()
    assert w.frame == 0


@pytest.mark.parametrize("kind", list(KINDS))
def test_each_kind_seeks_and_exports_its_frames(sim, tmp_path, kind):
    from PIL import Image
    w, model, results = sim(kind)
    target = results.t[results.n // 3]
    w.seek(target)
    assert results.t[w.frame] == target and w.slider.value() == w.frame
    np.testing.assert_array_equal(_drawn_joints(w), results.joint_pos[w.frame])
    stride = max(1, results.n // 6)
    n = w.export_animation(tmp_path / "a.gif", stride=stride)
    assert n == len(range(0, results.n, stride))
    with Image.open(tmp_path / "a.gif") as gif:
        assert gif.n_frames == n


def test_results_without_steps_are_refused_with_a_reason():
    from dames_core.errors import DamesError
    from dames_gui.views.results_window import ResultsWindow
    model, results = example("kinematic")
    empty = results.truncated(0, "cancelled at once")
    for cls in (ResultsWindow, SimulationWindow):
        with pytest.raises(DamesError, match="no output steps"):
            cls(empty, model)
