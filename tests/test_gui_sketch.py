"""The sketch editor (issue 17), drawn with real mouse events on the canvas's viewport:
a four-bar built by clicks and drags, driven, run and checked against Freudenstein's
closed form; a slider-crank with its slider from the context menu; a plate made by
dropping a point on a link; every gesture one undo step that undo and redo restore
exactly; a drag in move mode that stops at a toggle and says why; the screenshots."""
import copy
import math

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QFormLayout

from dames_gui import messages
from dames_core.mechanism.pyslvs import explicit
from dames_core.mechanism.templates import templates
from dames_gui.sketch import edits
from dames_gui.sketch.tools import find_action
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


# -- the mouse on the canvas ---------------------------------------------------------------

def _view(win, x0=-0.2, x1=0.6, y0=-0.2, y1=0.45):
    """The sketch page shown with a known range (a grid step that divides 0.05)."""
    page = win.sketch_page
    win.show_sketch()
    page.canvas.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0)
    page.canvas._fitted = True
    QTest.qWait(0)
    step = page.canvas.grid_step()
    assert round(0.05 / step, 9).is_integer(), step
    return page


def click(page, x, y):
    c = page.canvas
    QTest.mouseClick(c.viewport(), Qt.LeftButton, Qt.NoModifier, c.to_pixel(x, y))


def drag(page, a, b, steps=5):
    c = page.canvas
    vp = c.viewport()
    QTest.mousePress(vp, Qt.LeftButton, Qt.NoModifier, c.to_pixel(*a))
    for k in range(1, steps + 1):
        QTest.mouseMove(vp, c.to_pixel(a[0] + (b[0] - a[0]) * k / steps,
                                       a[1] + (b[1] - a[1]) * k / steps))
    QTest.mouseRelease(vp, Qt.LeftButton, Qt.NoModifier, c.to_pixel(*b))


class Steps:
    """Each gesture must be exactly one undo step: its before and after are kept, and
    ``check`` undoes them all (the dict equal to each before) and redoes them all (equal
    to each after)."""

    def __init__(self, page):
        self.page, self.stack = page, page.doc.undo_stack
        self.log = []

    def __call__(self, gesture, *args):
        before = copy.deepcopy(self.page.sketch.data)
        n = self.stack.count()
        gesture(*args)
        assert self.stack.count() == n + 1, (gesture, args, self.page.message.text())
        self.log.append((before, copy.deepcopy(self.page.sketch.data)))

    def check(self, built=True):
        sk = self.page.sketch
        for before, after in reversed(self.log):
            assert sk.data == after
            self.stack.undo()
            assert sk.data == before
        for before, after in self.log:
            assert sk.data == before
            self.stack.redo()
            assert sk.data == after
        mech = self.page.doc.model.mechanism
        if built:     # the document's model is rebuilt from the description
            assert mech is not None and mech.data == sk.data
        else:         # (a floating drawing builds no model: an empty one stands in)
            assert mech is None and not self.page.doc.model.elements


def set_field(page, label, text):
    w = page.properties.editors[label]
    w.setText(text)
    w.editingFinished.emit()
    QTest.qWait(0)


# -- closed forms ------------------------------------------------------------------------

def freudenstein_rocker(a, b, c, d, th2, near):
    """The rocker angle th4 of a four-bar (ground d along +x from A to D, crank a at A,
    coupler b, rocker c at D) from Freudenstein's equation
    K1 cos th4 - K2 cos th2 + K3 = cos(th2 - th4), K1 = d/a, K2 = d/c,
    K3 = (a^2 - b^2 + c^2 + d^2) / (2 a c): written P cos th4 + Q sin th4 = R with
    P = K1 - cos th2, Q = -sin th2, R = K2 cos th2 - K3, so
    th4 = atan2(Q, P) +- acos(R / hypot(P, Q)); the branch is the one nearest ``near``
    (the previous step's, from the drawing)."""
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)
    P, Q, R = K1 - np.cos(th2), -np.sin(th2), K2 * np.cos(th2) - K3
    base, half = math.atan2(Q, P), math.acos(R / math.hypot(P, Q))
    roots = (base + half, base - half)
    return min(roots, key=lambda r: abs(math.remainder(r - near, 2 * math.pi)))


# -- tests -------------------------------------------------------------------------------

def test_fourbar_drawn_driven_run_matches_freudenstein(main_window, qtbot):
    win = main_window
    page = _view(win)
    sk = page.sketch
    step = Steps(page)
    A, B, C, D = (0.0, 0.0), (0.1, 0.1), (0.4, 0.3), (0.4, 0.0)
    page.set_tool("point")
    for p in (A, B, C, D):
        step(click, page, *p)
    assert list(sk.data["points"]) == ["A", "B", "C", "D"]
    for name, p in zip("ABCD", (A, B, C, D)):
        assert sk.data["points"][name] == pytest.approx(list(p), abs=1e-12)
    assert not sk.status.ready
    page.set_tool("link")
    for a, b in ((A, B), (B, C), (D, C)):
        step(drag, page, a, b)
    assert {n: L["points"] for n, L in sk.data["links"].items()} == {
        "L1": ["A", "B"], "L2": ["B", "C"], "L3": ["D", "C"]}
    page.set_tool("pin")
    step(click, page, *A)
    step(click, page, *D)
    assert sk.data["ground"]["pins"] == ["A", "D"]
    assert sk.status.text == "1 degree of freedom, 0 drivers: add a driver or a link"
    # a coupler point dropped on the coupler: the coupler becomes a plate
    page.set_tool("point")
    step(click, page, 0.25, 0.2)
    assert sk.data["links"]["L2"]["points"] == ["B", "C", "E"]
    page.set_tool("driver")
    step(click, page, 0.05, 0.05)           # on the crank, away from its points
    (drv,) = sk.data["drivers"]
    assert drv["from"] == "A" and drv["to"] == "B"
    assert sk.status.text == "1 degree of freedom, 1 driver: ready", sk.status
    assert sk.status.ready and page.status_label.text() == sk.status.text
    page.select(None)
    step(set_field, page, "duration", "0.25")
    assert sk.data["analysis"]["duration"] == 0.25
    step.check()

    with qtbot.waitSignal(win.run_finished, timeout=30000) as run:
        win.start_run()
    results, error = run.args
    assert error is None, error
    P = {n: np.array(xy, float) for n, xy in sk.data["points"].items()}
    a, b = np.hypot(*(P["B"] - P["A"])), np.hypot(*(P["C"] - P["B"]))
    c, d = np.hypot(*(P["C"] - P["D"])), np.hypot(*(P["D"] - P["A"]))
    th0 = math.atan2(*(P["B"] - P["A"])[::-1])
    names = list(results.joint_names)
    near = math.atan2(*(P["C"] - P["D"])[::-1])
    # the coupler point E: fixed in the coupler frame (B, B->C) at its drawn place
    u0 = (P["C"] - P["B"]) / b
    r0 = P["E"] - P["B"]
    local = np.array([np.dot(r0, u0), u0[0] * r0[1] - u0[1] * r0[0]])
    assert len(results.t) == 26
    for i, t in enumerate(results.t):
        th2 = th0 + 2 * math.pi * t
        th4 = near = freudenstein_rocker(a, b, c, d, th2, near)
        Bx = P["A"] + a * np.array([math.cos(th2), math.sin(th2)])
        Cx = P["D"] + c * np.array([math.cos(th4), math.sin(th4)])
        u = (Cx - Bx) / b
        Ex = Bx + local[0] * u + local[1] * np.array([-u[1], u[0]])
        for name, want in (("B", Bx), ("C", Cx), ("E", Ex)):
            got = results.joint_pos[i, names.index(name)]
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f"{name} t={t}")


def test_slider_crank_with_the_slider_from_the_menu(main_window):
    win = main_window
    page = _view(win)
    sk = page.sketch
    step = Steps(page)
    page.set_tool("link")
    step(drag, page, (0.0, 0.0), (0.1, 0.1))        # new points at both ends
    step(drag, page, (0.1, 0.1), (0.4, 0.0))        # from B to a new point C
    assert sk.data["points"] == pytest.approx({"A": [0.0, 0.0], "B": [0.1, 0.1],
                                               "C": [0.4, 0.0]})
    page.set_tool("pin")
    step(click, page, 0.0, 0.0)
    menu = page.menu_at(0.4, 0.0)
    assert find_action(menu, "Make C a slider on link L1") is not None
    step(find_action(menu, "Make C a slider on the ground").trigger)
    assert sk.data["sliders"] == [{"point": "C", "on": "ground", "angle": 0.0}]
    page.set_tool("driver")
    step(click, page, 0.05, 0.05)
    assert sk.status.text == "1 degree of freedom, 1 driver: ready", sk.status
    # the slider's direction typed in the properties panel (its unit named)
    page.set_tool("select")
    click(page, 0.4, 0.0)                          # a selection: no undo step
    assert page.selection == ("point", "C")
    assert "slider angle" in page.properties.editors
    labels = [page.properties.form.itemAt(i, QFormLayout.LabelRole).widget().text()
              for i in range(page.properties.form.rowCount())]
    assert "C x (m)" in labels and "slider angle (degrees)" in labels
    step(set_field, page, "slider angle", "10")
    assert sk.data["sliders"][0]["angle"] == 10.0
    n = win.doc.undo_stack.count()
    set_field(page, "slider angle", "ten")          # refused, with what and which value
    assert win.doc.undo_stack.count() == n
    assert page.message.text() == "slider angle: 'ten' is not a number"
    # the units of the fields follow the project's unit system
    page.select(None)
    step(page.properties.editors["units"].setCurrentText, "IPS")
    QTest.qWait(0)
    page.select("point", "C")
    labels = [page.properties.form.itemAt(i, QFormLayout.LabelRole).widget().text()
              for i in range(page.properties.form.rowCount())]
    assert "C x (in)" in labels and "slider mass (lbf·s²/in)" in labels
    # a drag of a point is one step; the lengths follow
    step(drag, page, (0.1, 0.1), (0.1, 0.15))
    assert sk.data["points"]["B"] == pytest.approx([0.1, 0.15])
    step.check()
    model = win.doc.model
    assert model.mechanism.coordinate_names == ("L1.angle", "L2.angle", "C.travel")


def test_plate_merge_split_and_refusals(main_window):
    win = main_window
    page = _view(win)
    sk = page.sketch
    step = Steps(page)
    page.set_tool("link")
    step(drag, page, (0.0, 0.0), (0.3, 0.0))
    page.set_tool("point")
    step(click, page, 0.15, 0.0)                  # dropped on the link: a plate
    assert sk.data["links"]["L1"]["points"] == ["A", "B", "C"]
    page.set_tool("link")
    step(drag, page, (0.3, 0.0), (0.3, 0.2))
    step(drag, page, (0.0, 0.2), (0.1, 0.3))
    # a point dragged onto another merges them (one step)
    page.set_tool("select")
    step(drag, page, (0.1, 0.3), (0.3, 0.2))
    assert "F" not in sk.data["points"]
    assert sk.data["links"]["L3"]["points"] == ["E", "D"]
    # split the shared point again from the menu
    menu = page.menu_at(0.3, 0.2)
    step(find_action(menu, "Split D (one point per link)").trigger)
    assert len(sk.data["points"]) == 6
    n = win.doc.undo_stack.count()
    page.set_tool("link")
    drag(page, (0.0, 0.0), (0.3, 0.0))            # A and B are already on L1: refused
    assert win.doc.undo_stack.count() == n
    assert page.message.text() == "link L1 already holds A and B"
    # a lone point is a problem; the problem selects it; the Delete key's action
    # removes it (one step)
    page.set_tool("point")
    step(click, page, -0.1, 0.35)
    lone = page.selection[1]
    page.select(None)
    texts = [page.problem_list.item(i).text() for i in range(page.problem_list.count())]
    assert any(t.startswith(f"points.{lone}: point {lone} is on no link") for t in texts), texts
    page.show_problem(page.problem_list.item(next(
        i for i, t in enumerate(texts) if t.startswith(f"points.{lone}"))))
    assert page.selection == ("point", lone)
    step(page.delete_selection)
    assert lone not in sk.data["points"]
    assert sk.status.problems            # nothing is pinned: the list says so
    assert page.problem_list.count() == len(sk.status.problems)
    step.check(built=False)


TOGGLE = """
title = "Non-Grashof four-bar (triple rocker)"
[analysis]
kind = "kinematic"
[points]
A = [0.0, 0.0]
B = [0.0, 0.3]
C = [{cx!r}, {cy!r}]
D = [0.4, 0.0]
[ground]
pins = ["A", "D"]
[links.crank]
points = ["A", "B"]
[links.coupler]
points = ["B", "C"]
[links.rocker]
points = ["D", "C"]
[[drivers]]
from = "A"
to = "B"
angle = "pi/2 + tm"
"""


def test_move_mode_stops_at_a_toggle_and_says_why(main_window, tmp_path):
    """a = b = c = 0.3, d = 0.4: s + l = 0.7 > p + q = 0.6, no link turns fully.  Dragged
    from 90 degrees, the crank stops where coupler and rocker are in line:
    |BD| = b + c, cos th = (a^2 + d^2 - (b + c)^2) / (2 a d)."""
    from dames_core.mechanism.pose import Poser
    a = b = c = 0.3
    d = 0.4
    Bp = np.array([0.0, 0.3])
    m = (Bp + [d, 0]) / 2              # C: the upper circle intersection of B and D
    h = math.sqrt(b * b - np.dot(m - Bp, m - Bp))
    v = np.array([d, 0.0]) - Bp
    C = m + h * np.array([-v[1], v[0]]) / np.hypot(*v)     # above the line BD
    path = tmp_path / "triple-rocker.toml"
    path.write_text(TOGGLE.format(cx=float(C[0]), cy=float(C[1])))
    win = main_window
    assert win.project.open_path(path, ask=False), messages.last_error
    assert win.pages.currentWidget() is win.sketch_page
    page = win.sketch_page
    win.show_sketch()
    page.canvas.fit_all()
    QTest.qWait(0)
    page.set_tool("move")
    targets = [(a * math.cos(math.radians(t)), a * math.sin(math.radians(t)))
               for t in range(95, 180, 5)]
    c_ = page.canvas
    vp = c_.viewport()
    before = copy.deepcopy(page.sketch.data)
    QTest.mousePress(vp, Qt.LeftButton, Qt.NoModifier, c_.to_pixel(0.0, 0.3))
    for x, y in targets:
        QTest.mouseMove(vp, c_.to_pixel(x, y))
    stopped_at = dict(c_.drawing.xy)
    QTest.mouseRelease(vp, Qt.LeftButton, Qt.NoModifier, c_.to_pixel(*targets[-1]))
    assert page.sketch.data == before         # moving does not edit the drawing
    th = math.degrees(math.atan2(stopped_at["B"][1], stopped_at["B"][0]))
    toggle = math.degrees(math.acos((a * a + d * d - (b + c) ** 2) / (2 * a * d)))
    assert th == pytest.approx(toggle, abs=1e-5)
    # the same drags on the core's Poser: the same stop and the same message
    poser = Poser(copy.deepcopy(before))
    for x, y in targets:
        pixel = c_.to_pixel(x, y)
        mx, my = c_.to_model(pixel)
        pose = poser.drag_point("B", mx, my)
        if not pose.ok:
            break
    assert not pose.ok
    assert page.message.text() == pose.message
    assert "toggle" in pose.message
    assert c_.traces.getData()[0] is not None and len(c_.traces.getData()[0]) > 5


@pytest.mark.parametrize("name", list(templates()))
def test_sketch_screenshots_of_the_templates(main_window, tmp_path, name):
    """File > New from template, then the two pictures (a structure has nothing to
    move: the sketch only); each was looked at when this test was written."""
    from dames_gui.screenshots import save_sketch_screenshots
    from gui_support import ink
    from PySide6.QtGui import QImage
    win = main_window
    action = find_action(win.templates_menu, name)
    action.trigger()
    assert win.pages.currentWidget() is win.sketch_page
    assert win.doc.model.mechanism is not None and win.doc.path is None
    assert win.sketch_page.sketch.status.ready, win.sketch_page.sketch.status
    shots = save_sketch_screenshots(win, tmp_path)
    moving = win.sketch_page.sketch.status.dof != 0
    assert [p.name for p in shots] == ["sketch.png"] + ["sketch-moving.png"] * moving
    for p in shots:
        img = QImage(str(p))
        assert not img.isNull() and ink(img) > 0.01
    # moving changed nothing (a Pyslvs expression is edited as the points it draws)
    assert win.sketch_page.sketch.data == explicit(win.doc.model.mechanism.data)


def test_new_is_an_empty_sketch_and_export_writes_the_description(main_window, tmp_path):
    from dames_core.mechanism import read_mechanism
    win = main_window
    assert win.project.open_path(EXAMPLES / "fourbar.toml", ask=False)
    target = tmp_path / "out.toml"
    assert win.project.export_mechanism_to(target), messages.last_error
    assert read_mechanism(target).mechanism.data == win.sketch_page.sketch.data
    win.project.new()
    assert win.pages.currentWidget() is win.sketch_page
    assert win.sketch_page.sketch.data == edits.empty()
    assert win.sketch_page.status_label.text() == "empty: click to place a point"


def test_a_sketch_that_does_not_build_neither_runs_nor_saves(main_window, tmp_path):
    win = main_window
    page = _view(win)
    page.set_tool("link")
    drag(page, (0.0, 0.0), (0.1, 0.1))         # a link, nothing pinned
    text = page.sketch.status.text
    assert not page.sketch.status.ready
    win.start_run()
    assert win.worker is None
    assert messages.last_error == ("The sketch cannot run yet",
                                   f"{text}: fix what the sketch lists")
    assert not win.project.save_to(tmp_path / "half.dames")
    assert not (tmp_path / "half.dames").exists()
    assert "File > Export mechanism file" in messages.last_error[1]


def test_the_animation_draws_a_pyslvs_mechanism_by_its_points(qtbot):
    """A mechanism file written as a Pyslvs expression (Jansen's leg) is drawn in the
    animation as the sketch draws it: every point, the plates filled."""
    from dames_core import api
    from dames_gui.views.mechanism_view import MechanismView
    from conftest import EXAMPLES
    model = api.load(EXAMPLES / "jansen-leg.toml")
    view = MechanismView()
    qtbot.addWidget(view)
    view.set_model(model)
    drawn = view.drawing
    assert set(view._points_at) == set(drawn.data["points"]) == \
        set(model.mechanism.joint_names)
    assert not drawn.bars.path().isEmpty() and not drawn.plates.path().isEmpty()
