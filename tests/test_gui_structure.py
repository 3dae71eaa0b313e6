"""The Structure presentation (dames_gui/views/structure_view.py): a static analysis
opens on it, it draws exactly the core's diagrams, reads them out under the cursor,
prints and exports them, makes the two screenshots, stays one item per kind for a
large frame, and the simulation window shows it at any frame."""
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from PySide6.QtCore import QPointF
from PySide6.QtGui import QImage

from dames_core import api
from dames_core.assembly import prepare
from dames_core.diagrams import diagrams
from dames_core.model import CodeSections
from dames_gui.views.results_window import ResultsWindow
from dames_gui.views.simulation_window import SimulationWindow
from dames_gui.views.structure_view import STRUCTURE, StructureView

from conftest import EXAMPLES
from gui_support import example, ink
from models import A, E, I, beam_model

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


@pytest.fixture
def portal(qtbot):
    model = api.load(EXAMPLES / "portal-frame.dat")
    results = api.run(model)
    w = ResultsWindow(results, model)
    qtbot.addWidget(w)
    w.resize(1100, 750)
    w.show()
    return w, model, results


def test_a_static_analysis_opens_on_the_structure_and_draws_the_core_numbers(portal):
    w, model, results = portal
    assert w.presentation.key == STRUCTURE and w.presentation_keys()[0] == STRUCTURE
    page = w.structure()
    assert w.chart.currentWidget() is page and page.kind == "M"
    d = diagrams(results, prepare(model)[1])
    # the table: per element N, V and M at both ends, the core's numbers
    cols = w.table_model.columns
    np.testing.assert_array_equal(cols[0], [1, 2, 3])
    for col, want in zip(cols[1:], (d.N, d.V, d.M[:, 0], d.M[:, 1])):
        np.testing.assert_array_equal(col, want)
    legend = page.view.legend_text()
    assert legend[0] == "bending moment M (N·m), drawn on the tension side"
    # the fills: the column tops' moments on the inner side (tension), at 1/8 of the size
    drawing = page.view.drawing
    paths = [f.path() for f in drawing.fills if not f.path().isEmpty()]
    assert len(paths) == 2                              # M > 0 and M < 0: one item each
    top = drawing.factor * d.M[0, 1]
    assert top == pytest.approx(0.125 * 4.0)
    assert paths[0].contains(QPointF(0.8 * top, 2.95))      # inside column 1, at its top
    assert not any(p.contains(QPointF(-0.2 * top, 2.95)) for p in paths)   # not outside
    text = page.view.read_out_at(0.05, 1.5)             # the middle of column 1
    assert text.startswith("element 1: x = 1.5 of 3 m")
    assert f"here {0.5 * d.M[0, 1]:.6g} N·m" in text
    assert f"N = {d.N[0]:.6g} N" in text
    # the units follow the project
    w.set_units("IPS")
    assert page.view.legend_text()[0] == "bending moment M (lbf·in), drawn on the tension side"


def test_the_structure_page_prints_and_exports_its_drawing(portal, tmp_path):
    w, model, results = portal
    page = w.structure()
    png = w.export(tmp_path / "structure.png")
    img = QImage(str(png))
    assert (img.width(), img.height()) == (page.view.width(), page.view.height())
    assert ink(img) > 0.02
    svg = w.export(tmp_path / "structure.svg")
    ns = "{http://www.w3.org/2000/svg}"
    texts = {"".join(t.itertext()).strip() for t in ET.parse(svg).getroot().iter(ns + "text")}
    assert "M > 0" in texts and "reactions (N, N·m)" in texts
    pdf = w.export(tmp_path / "structure.pdf")
    assert pdf.read_bytes().startswith(b"%PDF")
    assert w.print_job().subject == "Structure: bending moment m"
    rows = (tmp_path / "s.csv")
    w.export(rows)
    assert rows.read_text().splitlines()[0] == \
        "element,N normal force (N),V shear force (N),M initial end bending moment (N·m)," \
        "M terminal end bending moment (N·m)"


def test_screenshots_save_the_moments_and_the_deflected_shape(portal, tmp_path):
    w, model, results = portal
    shots = {p.name: p for p in w.save_screenshots(tmp_path)}
    assert {"results-structure.png", "results-deflected.png"} <= set(shots)
    a, b = QImage(str(shots["results-structure.png"])), QImage(str(shots["results-deflected.png"]))
    assert ink(a) > 0.02 and ink(b) > 0.01 and a != b
    assert w.structure().kind == "M"


def test_the_deflected_shape_is_the_hermite_cubic_at_its_scale(portal):
    w, model, results = portal
    page = w.structure()
    page.set_kind("deflected")
    d = page.diagrams()
    scale = page.scale_box.value()
    assert scale == 20.0             # 1-2-5: the largest deflection about 1/10 of 4 m
    x, y = page.view.drawing.deflected.getData()
    pts = np.stack([x, y], axis=1).reshape(3, -1, 2)
    np.testing.assert_allclose(pts, d.deflected(scale, np.linspace(0, 1, pts.shape[1])),
                               rtol=0, atol=1e-12)
    assert page.view.legend_text()[0] == "deflected shape x 20 (cubic between the ends)"


def test_a_large_frame_is_one_item_per_kind(qtbot):
    """The number of graphics items does not grow with the number of elements."""
    counts = []
    for n in (4, 400):
        model = beam_model(n, 2.0, E, A, I)
        model.char.kd, model.char.gr = 2, 0.0
        model.code = CodeSections(uscons="ntc=0\nnsc=0\nreturn\n",
                                  usload=f"usl({3 * n})=-1000\nreturn\n", drive="return\n")
        res = api.run(model)
        view = StructureView()
        qtbot.addWidget(view)
        d = diagrams(res, prepare(model)[1])
        for kind in ("M", "deflected"):
            view.show_diagrams(d, kind, "SI")
        view.show_diagrams(d, "V", "SI", magnitude=True)
        counts.append(len(view.plotItem.vb.addedItems))
    assert counts[0] == counts[1]


def test_the_simulation_shows_the_diagrams_at_the_current_frame(qtbot):
    model, results = example("inverse")
    w = SimulationWindow(results, model)
    qtbot.addWidget(w)
    assert w.diagrams_box.isEnabled()
    w.diagrams_box.setChecked(True)
    source, drawing = w.structure
    for i in (0, results.n // 2):
        w.set_frame(i)
        assert drawing.diagrams.row == i
        np.testing.assert_array_equal(drawing.diagrams.M, source.at(i).M)
    assert any(not f.path().isEmpty() for f in drawing.fills)
    w.diagrams_box.setChecked(False)
    assert all(f.path().isEmpty() for f in drawing.fills)


def test_a_kinematic_run_has_no_structure_page(qtbot):
    model, results = example("kinematic")
    w = ResultsWindow(results, model)
    qtbot.addWidget(w)
    assert STRUCTURE not in w.presentation_keys()
    s = SimulationWindow(results, model)
    qtbot.addWidget(s)
    assert not s.diagrams_box.isEnabled()
