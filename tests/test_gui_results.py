"""The results window: its plots and tables hold exactly the numbers of Results, for a
kinematic, an inverse, a forward and an equilibrium example; curves can be chosen;
the read-out, copy, print to PDF and the exports give those same numbers."""
import csv
import datetime
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PySide6.QtCore import QItemSelectionModel, QPointF, Qt
from PySide6.QtGui import QImage
from PySide6.QtWidgets import QApplication

from dames_core.geometry import Geometry
from dames_gui.app import run_to_end
from dames_gui.document import Document
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401
from dames_gui.views import result_series as rs
from dames_gui.views.plots import CurvePlot
from dames_gui.views.results_window import ResultsWindow

from conftest import EXAMPLES
from gui_support import KINDS, example, ink as _ink, run_example as _run

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


@pytest.fixture
def window(qtbot):
    made = []

    def make(kind, **kw):
        model, results = example(kind)
        w = ResultsWindow(results, model, **kw)
        qtbot.addWidget(w)
        w.show()
        made.append(w)
        return w, model, results

    yield make
    for w in made:
        w.close()


def _shown(w):
    """(x, y) of every curve of the chart: the full data, not the downsampled view."""
    return [(c.xData, c.yData) for c in w.plot.curves]


def _expected(results, model, key, i, component="axial"):
    """What curve i of a presentation must be, read straight from Results."""
    t = results.t
    if key == "positions":
        return t, results.q[:, i]
    if key == "velocities":
        return t, results.qd[:, i]
    if key == "accelerations":
        return t, results.qdd[:, i]
    if key == "deflections":
        return t, results.X[:, i]
    if key == "joints":
        return t, results.joint_pos[:, i // 2, i % 2]
    if key == "paths":
        return results.joint_pos[:, i, 0], results.joint_pos[:, i, 1]
    if key in ("extras", "driving"):
        driving = ("driving_loads", "drives")    # their page, in this order
        names = ([n for n in driving if n in results.extras] if key == "driving" else
                 [n for n in results.extras if n not in driving])
        cols = [np.asarray(results.extras[n], float).reshape(results.n, -1).T for n in names]
        return t, np.concatenate(cols)[i]
    if key == "forces":
        e = [k for k, el in enumerate(model.elements) if not el.is_virtual][i]
        slot = {"N1": 0, "N4": 3, "N5": 4}.get(component)
        if slot is not None:
            return t, results.element_loads[:, e, slot]
        nat = results.extras["natural_loads"].reshape(results.n, -1, 3)
        if component == "axial":
            return t, nat[:, e, 0]
        L = np.array([Geometry(model).lengths_angles(q)[0][e] for q in results.q])
        return t, -(nat[:, e, 1] + nat[:, e, 2]) / L     # shear = -(Mi + Mt) / L
    raise KeyError(key)


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_presentation_plots_exactly_the_results(window, kind):
    w, model, results = window(kind)
    keys = w.presentation_keys()
    assert {"positions", "joints", "paths"} <= set(keys)
    if kind != "equilibrium":
        assert {"velocities", "accelerations"} <= set(keys)
    if kind in ("inverse", "forward"):
        assert {"forces", "deflections", "extras", "driving"} <= set(keys)
    for key in keys:
        w.set_presentation(key)
        if key in ("configurations", "tables", "structure"):   # drawings, tables: no curves
            continue
        n = len(rs.choices(results, model, key))
        picked = sorted(set(np.linspace(0, n - 1, min(n, 10)).round().astype(int)))
        w.set_chosen(picked)
        shown = _shown(w)
        assert len(shown) == len(picked) and len(w.plot.legend.items) == len(picked)
        for i, (x, y) in zip(picked, shown):
            ex, ey = _expected(results, model, key, i)
            np.testing.assert_array_equal(x, ex)
            if key == "forces":   # derived from Pe and the geometry: a round-off apart
                scale = np.abs(results.element_loads).max()
                np.testing.assert_allclose(y, ey, rtol=1e-9, atol=1e-12 * scale)
            else:
                np.testing.assert_array_equal(y, ey)
        # the table holds the same numbers as the chart
        cols = w.table_model.columns
        if key == "paths":
            np.testing.assert_array_equal(cols[0], results.t)
            for i, (x, y) in enumerate(shown):
                np.testing.assert_array_equal(cols[1 + 2 * i], x)
                np.testing.assert_array_equal(cols[2 + 2 * i], y)
        else:
            np.testing.assert_array_equal(cols[0], shown[0][0])
            for i, (_x, y) in enumerate(shown):
                np.testing.assert_array_equal(cols[1 + i], y)


def test_element_force_components_follow_the_element_loads(window):
    w, model, results = window("inverse")
    w.set_presentation("forces")
    for comp in ("axial", "shear", "N1", "N4", "N5"):
        w.set_component(comp)
        w.set_chosen([0, 3, 6])
        for j, (x, y) in zip([0, 3, 6], _shown(w)):
            ey = _expected(results, model, "forces", j, comp)[1]
            scale = np.abs(results.element_loads[:, j]).max()   # this element's loads
            np.testing.assert_allclose(y, ey, rtol=1e-9, atol=1e-12 * scale)
        # Example 5 is an inch-pound-second project
        assert model.settings.units == "IPS"
        unit = "lbf·in" if comp in ("N1", "N4") else "lbf"
        assert w.plot.getAxis("left").labelText.endswith(f"({unit})")


def test_for_kd3_the_axis_is_the_iteration_and_both_configurations_are_drawn(window,
                                                                              tmp_path):
    w, model, results = window("equilibrium")
    w.set_presentation("positions")
    assert w.plot.getAxis("bottom").labelText == "iteration"
    np.testing.assert_array_equal(w.plot.curves[0].xData, np.arange(results.n))
    w.set_presentation("configurations")
    assert w.chart.currentWidget() is w.pair
    first, last = w.pair.views
    np.testing.assert_array_equal(first.positions, results.joint_pos[0])
    np.testing.assert_array_equal(last.positions, results.joint_pos[-1])
    assert "iteration 0" in w.pair.captions[0].text()
    assert f"iteration {results.n - 1}" in w.pair.captions[1].text()
    # the pair prints and exports like a chart
    root = ET.parse(w.export(tmp_path / "pair.svg")).getroot()
    texts = {"".join(t.itertext()).strip() for t in root.iter("{http://www.w3.org/2000/svg}text")}
    assert {"initial guess (iteration 0)", f"equilibrium (iteration {results.n - 1})"} <= texts
    assert w.export(tmp_path / "pair.pdf").read_bytes().startswith(b"%PDF")


def test_choosing_curves_changes_them(window):
    w, model, results = window("kinematic")
    w.set_presentation("positions")
    assert len(w.plot.curves) == 3
    w.set_chosen([1])
    (x, y), = _shown(w)
    np.testing.assert_array_equal(y, results.q[:, 1])
    # ticking an item in the list adds its curve
    w.curve_model.setData(w.curve_model.index(2), Qt.Checked, Qt.CheckStateRole)
    assert [c.name() for c in w.plot.curves] == ["phi2", "phi3"]
    np.testing.assert_array_equal(w.plot.curves[1].yData, results.q[:, 2])
    w.curve_model.setData(w.curve_model.index(1), Qt.Unchecked, Qt.CheckStateRole)
    assert [c.name() for c in w.plot.curves] == ["phi3"]
    # each presentation keeps its own choice
    w.set_presentation("velocities")
    w.set_presentation("positions")
    assert [c.name() for c in w.plot.curves] == ["phi3"]


def test_axis_labels_carry_the_units_and_the_choice_is_an_undoable_change(
        qtbot, fresh_settings):
    model, results = example("kinematic")
    slider_model, slider_results = _run("slider-crank.dames")
    doc = Document(slider_model.copy())
    w = ResultsWindow(slider_results, doc.model, document=doc)
    qtbot.addWidget(w)
    length_k = next(abs(e.ivl) for e in doc.model.elements if e.ivl)   # the slider's phi
    w.set_presentation("positions")
    w.set_chosen([length_k - 1])
    assert w.plot.getAxis("left").labelText == "position (m)"
    w.set_presentation("velocities")
    w.set_chosen([length_k - 1])
    assert w.plot.getAxis("left").labelText == "velocity (m/s)"
    w.set_units("IPS")
    assert doc.model.settings.units == "IPS" and doc.dirty
    assert w.plot.getAxis("left").labelText == "velocity (in/s)"
    assert w.table_model.headers[1].endswith("(in/s)")
    assert w.plot.getAxis("bottom").labelText == "t (s)"
    doc.undo_stack.undo()
    assert doc.model.settings.units == "SI" and not doc.dirty
    assert w.plot.getAxis("left").labelText == "velocity (m/s)"
    assert w.units_box.currentData() == "SI"
    # an angle is in radians in both systems
    w.set_chosen([0] if length_k != 1 else [1])
    assert w.plot.getAxis("left").labelText == "velocity (rad/s)"
    doc.shutdown()


def test_the_crosshair_reads_the_values_under_the_cursor(window, qtbot):
    w, model, results = window("kinematic")
    w.set_presentation("positions")
    w.set_chosen([0, 2])
    i = 37
    x = results.t[i] + 0.2 * (results.t[i + 1] - results.t[i])   # nearest sample: i
    text = w.plot.show_read_out(x, 0.0)
    assert f"phi1: position = {results.q[i, 0]:.6g} at t = {results.t[i]:.6g}" in text
    assert f"phi3: position = {results.q[i, 2]:.6g}" in text
    assert w.plot.vline.isVisible() and w.plot.readout.isVisible()
    # a real mouse move over the plot shows the values at the cursor
    qtbot.waitExposed(w)
    vb = w.plot.plotItem.vb
    scene = vb.mapViewToScene(QPointF(results.t[60], float(results.q[60, 0])))
    w.plot.readout.setVisible(False)
    w.plot._mouse_moved(scene)   # what the scene's sigMouseMoved calls
    assert w.plot.readout.isVisible()
    assert f"{results.q[60, 0]:.6g}" in w.plot.readout.textItem.toPlainText()
    # an XY path: the point of the path nearest the cursor
    w.set_presentation("paths")
    j = w.chosen["paths"][0]
    p = results.joint_pos[50, j]
    text = w.plot.read_out_at(p[0] + 1e-9, p[1])
    assert f"x = {p[0]:.6g}, y = {p[1]:.6g} at t = {results.t[50]:.6g}" in text


def test_copy_puts_the_selected_numbers_on_the_clipboard(window):
    w, model, results = window("inverse")
    w.set_presentation("joints")
    w.set_chosen([10, 11])           # joint 6 x and y
    w.tabs.setCurrentWidget(w.table)
    sel = w.table.selectionModel()
    m = w.table_model
    for r in (3, 4, 5):
        for c in (0, 2):
            sel.select(m.index(r, c), QItemSelectionModel.Select)
    text = w.copy_table()
    assert QApplication.clipboard().text() == text
    rows = [line.split("\t") for line in text.splitlines()]
    assert rows[0] == [m.headers[0], m.headers[2]]
    got = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(got[:, 0], results.t[3:6])
    np.testing.assert_array_equal(got[:, 1], results.joint_pos[3:6, 5, 1])
    # nothing selected: the whole table
    sel.clearSelection()
    whole = np.array([r.split("\t") for r in w.copy_table().splitlines()[1:]], dtype=float)
    assert whole.shape == (results.n, 3)


def test_export_csv_round_trips_the_numbers(window, tmp_path):
    w, model, results = window("forward")
    w.set_presentation("positions")
    w.set_chosen(range(results.q.shape[1]))
    path = w.export(tmp_path / "positions.csv")
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t (s)", "phi1 position (rad)"]
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(data[:, 0], results.t)
    np.testing.assert_array_equal(data[:, 1:], results.q)
    w.set_presentation("paths")
    with w.export(tmp_path / "paths.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    j = w.chosen["paths"][0]
    np.testing.assert_array_equal(data[:, 1:3], results.joint_pos[:, j])


def test_export_png_and_svg_of_the_chart(window, tmp_path):
    w, model, results = window("kinematic")
    w.resize(900, 600)
    png = w.export(tmp_path / "chart.png")
    img = QImage(str(png))
    assert (img.width(), img.height()) == (w.plot.width(), w.plot.height())
    svg = w.export(tmp_path / "chart.svg")
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    ns = "{http://www.w3.org/2000/svg}"
    assert len(list(root.iter(ns + "polyline"))) >= 3      # vectors: curves, axes, grid
    texts = {"".join(t.itertext()).strip() for t in root.iter(ns + "text")}
    assert {"phi1", "phi2", "phi3"} <= texts               # the legend
    with pytest.raises(Exception, match="unknown export format"):
        w.export(tmp_path / "chart.bmp")


def _first_page_png(pdf, tmp_path):
    if shutil.which("pdftoppm") is None:
        pytest.skip("pdftoppm (poppler-utils) is not installed")
    out = tmp_path / "page"
    subprocess.run(["pdftoppm", "-f", "1", "-l", "1", "-r", "50", "-png", str(pdf), str(out)],
                   check=True, capture_output=True, timeout=60)
    page = QImage(str(next(tmp_path.glob("page*.png"))))
    assert not page.isNull() and page.width() > page.height()   # landscape A4
    return page


@pytest.mark.parametrize("what", ["chart", "table"])
def test_print_to_pdf_has_the_title_block_and_a_first_page_that_renders(window, tmp_path,
                                                                        what):
    from dames_gui import printing
    w, model, results = window("inverse")
    w.set_presentation("positions")
    pdf = tmp_path / f"{what}.pdf"
    pages = printing.print_to_pdf(pdf, w.print_job(what))
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF") and len(data) > 2000
    page = _first_page_png(pdf, tmp_path)
    assert 0.002 < _ink(page) < 0.5
    info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True).stdout
    assert f"Pages:          {pages}" in " ".join(info.split("\n")) or \
        int(info.split("Pages:")[1].split()[0]) == pages
    text = subprocess.run(["pdftotext", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout
    first = text.split("\f")[0]
    assert "ex5-3r-robot.dames" in first
    assert "dynamic analysis (inverse)" in first
    assert datetime.date.today().isoformat() in first
    assert "Coordinates: positions" in first
    if what == "table":   # 81 rows over several pages, each with the title block
        assert pages >= 2 and text.count("ex5-3r-robot.dames") == pages
        for i in (0, 40, 80):
            assert f"{results.q[i, 0]:.6g}" in text
    else:
        assert pages == 1


def test_print_preview_shows_the_pages_of_the_job(window, qtbot, tmp_path):
    from PySide6.QtPrintSupport import QPrintPreviewWidget
    from dames_gui import printing
    w, model, results = window("inverse")
    job = w.print_job("table")
    dialog = printing.print_with_preview(w, job)
    qtbot.addWidget(dialog)
    dialog.show()
    preview = dialog.findChild(QPrintPreviewWidget)
    preview.updatePreview()
    assert preview.pageCount() == printing.print_to_pdf(tmp_path / "t.pdf", job) >= 2
    dialog.close()


def test_plots_stay_fluid_with_1e5_points(qtbot):
    n = 100_000
    t = np.linspace(0.0, 100.0, n)
    series = [rs.Series(f"c{k}", t, np.sin(t * (k + 1)) + 0.01 * np.cos(37 * t), "t (s)",
                        "y (m)") for k in range(3)]
    plot = CurvePlot()
    qtbot.addWidget(plot)
    plot.resize(900, 500)
    plot.show()
    qtbot.waitExposed(plot)
    start = time.perf_counter()
    plot.set_series(series, "fluid")
    plot.grab()
    first = time.perf_counter() - start
    start = time.perf_counter()
    for k in range(10):   # pan and zoom: each a re-render
        plot.setXRange(k * 5.0, k * 5.0 + 40.0, padding=0)
        plot.grab()
    per_frame = (time.perf_counter() - start) / 10
    assert first < 2.0 and per_frame < 0.25, (first, per_frame)
    shown_x, shown_y = plot.curves[0].getData()
    vis = (t >= 45.0) & (t <= 85.0)
    # clipped to the view and downsampled to a few points per pixel...
    assert shown_x.min() >= 44.9 and shown_x.max() <= 85.1
    assert len(shown_x) < min(vis.sum() / 4, 12 * plot.width())
    assert plot.curves[0].xData.size == n  # ...from the full data
    # peak downsampling keeps the extremes of the visible part
    assert shown_y.max() == pytest.approx(series[0].y[vis].max(), abs=2e-3)
    assert shown_y.min() == pytest.approx(series[0].y[vis].min(), abs=2e-3)


def test_screenshots_one_per_presentation(window, tmp_path):
    w, model, results = window("kinematic")
    shots = w.save_screenshots(tmp_path)
    assert [p.name for p in shots] == [f"results-{k}.png" for k in w.presentation_keys()]
    sizes = set()
    for p in shots:
        img = QImage(str(p))
        assert not img.isNull() and _ink(img) > 0.01
        sizes.add((img.width(), img.height()))
    assert len(sizes) == 1


def test_the_main_window_opens_the_results_and_simulation_windows(main_window):
    from dames_gui.views.simulation_window import SimulationWindow
    assert main_window.project.open_path(EXAMPLES / KINDS["kinematic"], ask=False)
    run_to_end(main_window)
    assert main_window.act_results.isEnabled() and main_window.act_simulation.isEnabled()
    main_window.act_results.trigger()
    child = main_window.child_windows[-1]
    assert isinstance(child, ResultsWindow) and child.results is main_window.doc.results
    child.set_units("IPS")              # an undoable change of the project
    assert main_window.doc.dirty and main_window.doc.model.settings.units == "IPS"
    main_window.doc.undo_stack.undo()
    assert child.units_box.currentData() == "SI" and not main_window.doc.dirty
    np.testing.assert_array_equal(child.plot.curves[0].yData, child.results.q[:, 0])
    main_window.act_simulation.trigger()
    sim = main_window.child_windows[-1]
    assert isinstance(sim, SimulationWindow)
    np.testing.assert_array_equal(sim.view.positions, sim.results.joint_pos[0])


def test_an_unwritable_export_is_a_message_not_a_traceback(window, tmp_path, monkeypatch,
                                                           fresh_settings):  # noqa: F811
    from dames_core.errors import DamesError
    from dames_gui import messages
    w, model, results = window("kinematic")
    missing = tmp_path / "no such folder"
    for suffix in (".png", ".svg", ".pdf", ".csv"):
        with pytest.raises(DamesError, match="cannot write .*no such folder"):
            w.export(missing / f"chart{suffix}")
    assert not missing.exists()
    # through the dialog: the user is told, the window stays
    monkeypatch.setattr("dames_gui.views.results_window.QFileDialog.getSaveFileName",
                        lambda *a, **k: (str(missing / "chart.csv"), ""))
    w.export_dialog()
    title, text = messages.last_error
    assert title == "Export failed" and "no such folder" in text
    assert w.isVisible()
    for box in QApplication.topLevelWidgets():
        if box.inherits("QMessageBox"):
            box.close()


def test_a_window_of_1e5_output_steps_stays_quick(qtbot):
    from dames_core.results import ResultsBuilder
    model, base = example("kinematic")
    n = 100_000
    b = ResultsBuilder("kinematic", n, base.q.shape[1], base.joint_pos.shape[1], 0,
                       base.element_loads.shape[1], base.joint_numbers, base.element_numbers)
    t = np.linspace(0.0, 100.0, n)
    b.t[:] = t
    b.q[:] = np.sin(np.outer(t, [1.0, 2.0, 3.0]))
    b.qd[:] = b.q
    b.qdd[:] = b.q
    b.joint_pos[:] = np.cos(t)[:, None, None]
    b.count = n
    results = b.build()
    start = time.perf_counter()
    w = ResultsWindow(results, model)
    qtbot.addWidget(w)
    w.show()
    for key in ("velocities", "paths", "positions"):
        w.set_presentation(key)
    w.tabs.setCurrentWidget(w.table)
    w.grab()
    elapsed = time.perf_counter() - start
    assert elapsed < 5.0, elapsed
    assert w.table_model.rowCount() == n
    last = w.table_model.index(n - 1, 1)
    assert w.table_model.data(last) == f"{results.q[-1, 0]:.10g}"


@pytest.mark.parametrize("kind", list(KINDS))
def test_each_kind_prints_to_pdf_and_round_trips_csv(window, tmp_path, kind):
    from dames_gui import printing
    w, model, results = window(kind)
    w.set_presentation("joints")
    w.set_chosen(range(2 * len(results.joint_numbers)))
    pdf = tmp_path / "chart.pdf"
    assert printing.print_to_pdf(pdf, w.print_job("chart")) == 1
    assert pdf.read_bytes().startswith(b"%PDF")
    assert 0.002 < _ink(_first_page_png(pdf, tmp_path)) < 0.5
    with w.export(tmp_path / "joints.csv").open(newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == ("iteration" if kind == "equilibrium" else "t (s)")
    data = np.array(rows[1:], dtype=float)
    np.testing.assert_array_equal(data[:, 0], results.t)
    np.testing.assert_array_equal(data[:, 1:], results.joint_pos.reshape(results.n, -1))


@pytest.mark.parametrize("kind", list(KINDS))
def test_the_series_from_an_assembly_are_those_from_the_model(kind):
    """An Assembly's geometry and freedom roles give every presentation's numbers and
    names exactly as the model's own (built again) do."""
    from dames_core.assembly import prepare
    model, results = example(kind)
    _problems, assembly = prepare(model)
    assert assembly is not None
    for p in rs.presentations(results, model):
        names = rs.choices(results, model, p.key)
        assert rs.choices(results, model, p.key, assembly) == names
        assert rs.default_choice(results, model, p.key, assembly) == \
            rs.default_choice(results, model, p.key)
        for component in (rs.FORCE_COMPONENTS if p.key == "forces" else ["axial"]):
            every = range(len(names))
            mine = rs.series(results, model, p.key, every, component, {}, assembly)
            theirs = rs.series(results, model, p.key, every, component, {})
            assert [(s.name, s.x_label, s.y_label) for s in mine] == \
                [(s.name, s.x_label, s.y_label) for s in theirs]
            for a, b in zip(mine, theirs):
                np.testing.assert_array_equal(a.x, b.x)
                np.testing.assert_array_equal(a.y, b.y)
    defl = rs.joint_deflections(results, model)
    if defl is None:
        assert rs.joint_deflections(results, model, assembly) is None
    else:
        np.testing.assert_array_equal(rs.joint_deflections(results, model, assembly), defl)


def test_the_window_takes_the_documents_assembly_while_it_is_current(qtbot, fresh_settings,
                                                                     monkeypatch):
    import dames_core.freedoms
    import dames_core.geometry
    model, results = example("inverse")
    doc = Document(model)
    doc.validate()
    assert doc.assembly is not None

    def not_built(*_args, **_kw):
        raise AssertionError("built again: the document's Assembly has it")
    monkeypatch.setattr(dames_core.geometry, "Geometry", not_built)
    monkeypatch.setattr(dames_core.freedoms, "freedom_roles", not_built)
    w = ResultsWindow(results, doc.model, document=doc)
    qtbot.addWidget(w)
    assert w.assembly() is doc.assembly
    for key in ("forces", "deflections"):
        w.set_presentation(key)
        assert w.plot.curves
    monkeypatch.undo()
    other = "SI" if doc.model.settings.units == "IPS" else "IPS"
    w.set_units(other)          # a change the document has not checked yet: built again
    assert w.assembly() is None and w.plot.curves
    assert f"({rs.unit(other, 'length')})" in w.plot.getAxis("left").labelText
    doc.validate()
    assert w.assembly() is doc.assembly and doc.assembly.model.settings.units == other
    doc.shutdown()


def test_driving_loads_have_their_own_page_with_units(window):
    """Inverse dynamics (Example 5, inch-pound-second): the motor torque T1 on a page of
    its own, right after the coordinates, in lbf·in; not repeated under "Other results"."""
    w, model, results = window("inverse")
    keys = w.presentation_keys()
    assert keys.index("driving") == keys.index("accelerations") + 1
    assert w.presentation_box.itemText(keys.index("driving")) == "Driving loads"
    w.set_presentation("driving")
    assert rs.choices(results, model, "driving") == results.extra_labels["driving_loads"]
    (s,) = w.current_series()
    np.testing.assert_array_equal(s.y, results.extras["driving_loads"][:, 0])
    assert s.y_label == "torque (lbf·in)"
    assert w.table_model.headers == ["t (s)", f"{s.name} torque (lbf·in)"]
    assert not any(c.startswith("driving_loads") for c in rs.choices(results, model, "extras"))
    w.set_units("SI")
    assert w.current_series()[0].y_label == "torque (N·m)"


def test_forward_drives_are_forces_or_torques_by_their_freedom(window):
    """Forward dynamics: fpc(i) of a rotation is a torque, of a translation a force."""
    w, model, results = window("forward")       # ex1b: fpc(1) turns the pendulum
    w.set_presentation("driving")
    (s,) = w.current_series()
    assert s.name == "fpc(1) on phi1 at freedom 4" and s.y_label == "torque (N·m)"
    np.testing.assert_array_equal(s.y, results.extras["drives"][:, 0])
    ex3 = example_model("ex3-car-rough-road.dames")
    labels = [x.y_label for x in rs.series(*ex3, "driving", [0, 1])]
    assert labels == ["force (lbf)", "force (lbf)"]     # the car's two suspension drives


def example_model(name):
    from gui_support import run_example
    model, results = run_example(name)
    return results, model
