"""The "Tables" presentation (dames_gui/views/tables_view): sorted largest first, the
names, copy and CSV export giving back the numbers, a static frame's page first, and a
table of 10^5 rows held as arrays."""
import numpy as np
import pytest
from PySide6.QtCore import QItemSelectionModel, Qt
from PySide6.QtWidgets import QApplication

from dames_core import api, envelopes as ev
from dames_core.geometry import Geometry
from dames_gui.views import tables_view as tv
from dames_gui.views.results_window import ResultsWindow

from conftest import EXAMPLES
from gui_support import example, run_example

pytestmark = [pytest.mark.qt_log_level_fail("WARNING"),
              pytest.mark.qt_log_ignore("propagateSizeHints")]


@pytest.fixture
def window(qtbot):
    made = []

    def make(model, results):
        w = ResultsWindow(results, model)
        qtbot.addWidget(w)
        w.show()
        made.append(w)
        w.set_presentation("tables")
        return w

    yield make
    for w in made:
        w.close()


def _shown(view, column):
    m = view.table_model
    return np.array([m.value(r, column) for r in range(m.rowCount())])


def test_example5_tables_sorted_largest_first_as_numpy_sorts_the_envelope(window):
    model, results = example("inverse")
    w = window(model, results)
    assert w.chart.currentWidget() is w.tables
    elements = w.tables.show_table("Element end loads")
    m = elements.table_model
    headers = m.table.headers
    assert headers[:4] == ["element", "name", "|M| max (lbf·in)", "t (s) of |M| max"]
    env = ev.element_envelope(results, Geometry(model))
    order = np.argsort(-env.moment.abs_max, kind="stable")
    np.testing.assert_array_equal(_shown(elements, 0), env.ne[order])
    np.testing.assert_array_equal(_shown(elements, 2), env.moment.abs_max[order])
    np.testing.assert_array_equal(_shown(elements, 3), results.t[env.moment.abs_row[order]])
    assert list(_shown(elements, 1)) == [f"element {ne}" for ne in env.ne[order]]
    # |N| first: the header sorts it largest first at the first click
    col = headers.index("|N| max (lbf)")
    elements.horizontalHeader().setSortIndicator(col, Qt.AscendingOrder)
    assert m.sorted_by == (col, Qt.DescendingOrder)
    v = _shown(elements, col)
    assert (np.diff(v) <= 0).all()
    np.testing.assert_array_equal(np.sort(v), np.sort(env.components["axial"].abs_max))
    # the min of N over the run, and when
    col = headers.index("N min (lbf)")
    m.sort(col, Qt.AscendingOrder)
    np.testing.assert_array_equal(_shown(elements, col), np.sort(env.components["axial"].min))
    joints = w.tables.show_table("Joint deflections")
    u = np.hypot(results.joint_deflection[..., 0], results.joint_deflection[..., 1])
    shown = _shown(joints, 2)
    finite = np.isfinite(shown)
    assert not finite[-1] and finite[:-1].all()            # the ground joint 8: last, empty
    np.testing.assert_array_equal(shown[finite], -np.sort(-np.nanmax(u[:, :-1], axis=0)))
    assert joints.table_model.data(joints.table_model.index(7, 2)) == ""


def test_portal_frame_tables_come_after_the_structure_largest_moment_first(qtbot):
    model = api.load(EXAMPLES / "portal-frame.dat")
    results = api.run(model)
    w = ResultsWindow(results, model)
    qtbot.addWidget(w)
    # a static analysis opens on the structure, the tables next
    assert w.presentation_keys()[:2] == ["structure", "tables"]
    w.set_presentation("tables")
    assert w.chart.currentWidget() is w.tables
    view = w.tables.show_table("Element end loads")
    m = view.table_model
    assert m.table.headers[:3] == ["element", "name", "|M| (N·m)"]
    M = np.maximum(np.abs(results.element_loads[0, :, 0]), np.abs(results.element_loads[0, :, 3]))
    assert m.value(0, 2) == M.max() == pytest.approx(3 * (10e3 - 4997.46), rel=2e-6)
    assert list(_shown(view, 0)) == [1, 2, 3]   # columns 1 and beam 2 share corner 2's moment
    w.close()


def test_names_of_a_mechanism_file_in_both_tables():
    model, results = run_example("ex5-3r-robot.toml")     # Example 5 as a mechanism file
    model = model.copy()
    tables = {t.title: t for t in tv.tables(results, model)}
    t = tables["Element end loads"]
    env = ev.element_envelope(results, Geometry(model))
    names = [model.mechanism.element_names[i] for i in env.index]
    assert list(t.columns[1]) == names and all(n and not n.startswith("element ") for n in names)
    t = tables["Joint deflections"]
    assert list(t.columns[1]) == list(model.mechanism.joint_names) == list(results.joint_names)


def test_copy_and_csv_export_round_trip(window, tmp_path):
    model, results = example("inverse")
    w = window(model, results)
    view = w.tables.show_table("Element end loads")
    m = view.table_model
    view.selectionModel().select(m.index(1, 0), QItemSelectionModel.Select)
    view.selectionModel().select(m.index(1, 2), QItemSelectionModel.Select)
    text = w.copy_table()                       # the window's Copy: the shown table's cells
    assert QApplication.clipboard().text() == text
    head, row = text.splitlines()
    assert head == "element\t|M| max (lbf·in)"
    ne, M = row.split("\t")
    assert int(ne) == m.value(1, 0) and float(M) == m.value(1, 2)   # full precision
    path = w.export(tmp_path / "elements.csv")
    header = path.read_text(encoding="utf-8").splitlines()[0]
    assert header.split(",") == m.table.headers
    back = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=float)
    assert back.shape == (m.rowCount(), m.columnCount())
    for c in range(m.columnCount()):
        if m.numeric[c]:
            np.testing.assert_array_equal(back[:, c], _shown(view, c).astype(float))
    names = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=str, usecols=1)
    assert list(names) == list(_shown(view, 1))
    # a failed export leaves the old file as it was (atomic)
    before = path.read_bytes()
    with pytest.raises(Exception):
        tv.exporting.write_csv(path, ["a"], [np.array([1.0]), object()])
    assert path.read_bytes() == before


def test_the_tables_page_renders(window, tmp_path):
    model, results = example("inverse")
    w = window(model, results)
    w.resize(1200, 600)
    shots = w.save_screenshots(tmp_path)
    assert tmp_path / "results-tables.png" in shots
    assert (tmp_path / "results-tables.png").stat().st_size > 5000


def test_a_table_of_100000_rows_holds_arrays_and_answers_without_row_objects(qtbot):
    n = 100_000
    rng = np.random.default_rng(1)
    M = rng.normal(size=n)
    ne = np.arange(1, n + 1)
    table = tv.Table("Element end loads", ["element", "name", "|M|"],
                     [ne, np.char.add("element ", ne.astype(str)), np.abs(M)], sort_column=2)
    view = tv.TableView()
    qtbot.addWidget(view)
    view.set_table(table)
    m = view.table_model
    assert m.rowCount() == n and m.columnCount() == 3
    # the model holds the columns as numpy arrays and the order as one permutation
    assert all(isinstance(c, np.ndarray) and len(c) == n for c in m.columns)
    assert isinstance(m.order, np.ndarray) and m.order.shape == (n,)
    assert not any(isinstance(v, (list, tuple)) and len(v) >= n for v in vars(m).values())
    top = int(np.argmax(np.abs(M)))
    assert m.data(m.index(0, 0)) == str(top + 1)
    assert m.data(m.index(0, 1)) == f"element {top + 1}"
    assert m.data(m.index(n - 1, 2)) == f"{np.abs(M).min():.6g}"
    m.sort(0, Qt.DescendingOrder)
    assert m.data(m.index(0, 0)) == str(n)
