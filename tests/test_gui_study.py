"""The Study window: "vary in a study" from the data editor, measures from the series, a
run on a local cluster (threads here: a worker process's start-up is the core tests'),
the table equal to the core's plain loop, the plots, opening a variant, the CSV."""
import numpy as np
import pytest

from dames_core.study import parse_study, plain_loop
from dames_gui import messages
from dames_gui.study.hooks import parameter_path, vary_menu
from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

from conftest import EXAMPLES

pytestmark = [pytest.mark.qt_log_ignore("propagateSizeHints")]

FOURBAR = (EXAMPLES / "fourbar.toml").read_text().replace("duration = 1.0", "duration = 0.1")


def test_study_window_runs_a_grid(main_window, qtbot, tmp_path):
    path = tmp_path / "fourbar.toml"
    path.write_text(FOURBAR)
    win = main_window
    assert win.project.open_path(path, ask=False), messages.last_error
    assert win.act_study.text() == "Design s&tudy..."

    # right-click an element's length in the data editor: "vary in a study"
    page = win.data_editor.pages["elements"]
    col = page.kind.column_index("cl")
    assert parameter_path(page.kind, 1, col) == "elements.2.cl"
    rect = page.view.visualRect(page.table_model.index(1, col))
    menu = vary_menu(page, rect.center(), win.data_editor.vary_requested.emit)
    assert menu is not None and page.vary_action.text() == "Vary elements.2.cl in a study"
    page.vary_action.trigger()
    sw = win.study_window
    assert sw is not None and sw.parameters.item(0, 0).text() == "elements.2.cl"
    sw.parameters.item(0, 2).setText("0.34")
    sw.parameters.item(0, 3).setText("0.36")
    sw.parameters.item(0, 4).setText("3")

    # a measure picked from the series of a run
    sw.list_series()
    names = [sw.series.item(i).text() for i in range(sw.series.count())]
    assert "y_P" in names and "rocker.angle" in names
    sw.series.setCurrentRow(names.index("y_P"))
    sw.reduction.setCurrentText("range")
    sw.add_measure_from_series()
    assert sw.measures.item(0, 1).text() == "range(y_P)"

    sw.processes = False          # threads: no worker process to start in a test
    sw.workers.setValue(2)
    with qtbot.waitSignal(sw.finished, timeout=60000):
        assert sw.start(), sw.last_error
    assert sw.last_error == ""
    table = sw.table_model.table
    assert len(table) == 3 and sw.table_model.rowCount() == 3
    assert list(table["elements.2.cl"]) == [0.34, 0.35, 0.36]
    # the records' path: the model went to the study as a project
    study = parse_study((sw.out / "study.toml").read_text(), sw.out, "study.toml")
    assert study.source.kind == "project"
    ref = plain_loop(study)
    assert np.array_equal(table["range_y_P"], [r[2][0] for r in ref])
    assert sw.plot.note.text() == "line: 3 variant(s) ok of 3"
    sw.plot.kind.setCurrentText("histogram")
    assert sw.plot.note.text().startswith("histogram")

    # export the CSV, open a variant as a model
    out = sw.export_csv(tmp_path / "study.csv")
    assert out.read_text().splitlines()[0].startswith("variant,elements.2.cl,range_y_P")
    sw.table.selectRow(2)
    opened = []
    sw.open_path = opened.append
    sw.open_variant()
    from dames_core import api
    assert api.load(opened[0]).elements[1].cl == 0.36


def test_study_window_heat_map_and_bad_setup(main_window, qtbot, tmp_path):
    path = tmp_path / "fourbar.toml"
    path.write_text(FOURBAR)
    win = main_window
    assert win.project.open_path(path, ask=False), messages.last_error
    win.act_study.trigger()
    sw = win.study_window
    # a bad path: the core's message, no run
    sw.add_parameter("points.Q.x", 0.4)
    sw.add_measure("lift", "range(y_P)")
    assert not sw.start()
    assert "parameter points.Q.x: points has no 'Q'" in sw.last_error
    sw.parameters.item(0, 0).setText("points.D.x")
    sw.add_parameter("points.P.y", 0.24)
    for row in (0, 1):
        sw.parameters.item(row, 4).setText("2")
    sw.processes = False
    sw.workers.setValue(1)
    with qtbot.waitSignal(sw.finished, timeout=60000):
        assert sw.start(), sw.last_error
    # a mechanism file saved and unchanged, mechanism paths: the study reads the file
    assert "fourbar.toml" in (sw.out / "study.toml").read_text()
    assert sw.plot.kind.currentText() == "heat map"
    assert sw.plot.heat.shape == (2, 2) and np.isfinite(sw.plot.heat).all()


def test_vary_from_the_sketch_properties(main_window, qtbot, tmp_path):
    """A right-click on a field of the sketch's properties panel: "Vary PATH in a study"
    with the mechanism file's path; the study of the drawn (unsaved) mechanism runs on its
    description written as a mechanism file, equal to the core's plain loop."""
    path = tmp_path / "spring.toml"
    path.write_text((EXAMPLES / "fourbar-spring-equilibrium.toml").read_text())
    win = main_window
    assert win.project.open_path(path, ask=False), messages.last_error
    page = win.sketch_page
    panel = page.properties

    def vary(selection, label):
        page.select(*selection)
        edit = panel.editors[label]
        if not hasattr(edit, "vary_menu"):       # a field with no study path
            return None
        assert edit.vary_menu() is not None
        return edit.vary_action

    assert vary(("point", "B"), "B x").text() == "Vary points.B.x in a study"
    assert vary(("link", "crank"), "mass").text() == "Vary links.crank.mass in a study"
    assert vary(("link", "crank"), "centre of mass x") is None     # no com in the file
    act = vary(("spring", 0), "stiffness k")
    assert act.text() == "Vary springs.1.k in a study"
    act.trigger()
    sw = win.study_window
    assert sw is not None and sw.parameters.item(0, 0).text() == "springs.1.k"
    assert [sw.parameters.item(0, c).text() for c in (2, 3)] == ["270", "330"]
    sw.parameters.item(0, 4).setText("3")
    sw.add_measure("angle", "final(crank.angle)")
    # an edit in the sketch: the document differs from its file
    page.select("link", "coupler")
    panel.editors["mass"].setText("1.5")
    panel.editors["mass"].editingFinished.emit()
    assert win.doc.dirty
    sw.processes = False
    sw.workers.setValue(1)
    with qtbot.waitSignal(sw.finished, timeout=60000):
        assert sw.start(), sw.last_error
    assert sw.last_error == ""
    study = parse_study((sw.out / "study.toml").read_text(), sw.out, "study.toml")
    assert study.source.kind == "mechanism" and study.model_path.name == "model.toml"
    assert study.source.base()["links"]["coupler"]["mass"] == 1.5
    table = sw.table_model.table
    assert list(table["springs.1.k"]) == [270.0, 300.0, 330.0]
    assert np.array_equal(table["angle"], [r[2][0] for r in plain_loop(study)])
