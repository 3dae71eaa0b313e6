"""The "Tables" presentation of the results window: where is the worst.

Two sortable tables, largest first: the element end loads (axial force N, shear V, end
moments Mi, Mt of every elastic element; sorted by |M| by default) and the joint
deflections (x, y and the magnitude |u| of every joint's elastic translation; sorted by
|u|), with the element and joint names.  For a run over time each quantity is its
envelope: the max and min over the run and the time each occurs
(:mod:`dames_core.envelopes`, which computes every number here); a static analysis has
one value per quantity.

Large models: a table is a :class:`ArrayTableModel` over numpy columns (one array per
column, names included; no object per row), shown by a QTableView, which asks only for
the rows on screen.  Sorting is a numpy argsort of the column
(:func:`dames_core.envelopes.ranking`), not a QSortFilterProxyModel: the proxy compares
rows by calling the model's Python ``data`` twice per comparison, 3.2 million calls and
two minutes for 10^5 rows here.  The first click on a header sorts largest first.

Copy gives the selected cells (all when none is selected) as tab-separated text, CSV
export the whole table in its shown order (:func:`dames_gui.exporting.write_csv`,
atomic); both at full precision.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt
from PySide6.QtWidgets import (QAbstractItemView, QApplication, QFileDialog, QHBoxLayout,
                               QLabel, QPushButton, QTableView, QTabWidget, QVBoxLayout,
                               QWidget)

from dames_core import envelopes as ev
from dames_core.errors import DamesError

from .. import exporting, messages
from . import result_series as rs

ALIGN_RIGHT = int(Qt.AlignRight | Qt.AlignVCenter)
ALIGN_LEFT = int(Qt.AlignLeft | Qt.AlignVCenter)


@dataclass
class Table:
    """Headers and columns (numpy arrays of equal length: numbers or text) of one
    table, a tooltip per header, and the column sorted by default (largest first)."""

    title: str
    headers: list
    columns: list
    tips: list = field(default_factory=list)
    sort_column: int = 0
    note: str = ""          # what the table shows, one line above it


# -- the tables, without Qt ------------------------------------------------------------
def over_time(results) -> bool:
    """True when the envelopes run over more than one state (a run over time)."""
    return len(ev.result_rows(results)) > 1


def element_names(model, envelope) -> np.ndarray:
    """A mechanism file's element names ('crank', 'coupler'), else 'element N'."""
    mech = getattr(model, "mechanism", None)
    names = getattr(mech, "element_names", None) if mech is not None else None
    if names is not None and len(names) == len(model.elements):
        return np.asarray(names, dtype=str)[envelope.index]
    return np.char.add("element ", envelope.ne.astype(str))


def element_table(results, model, assembly=None) -> Table | None:
    """The element end loads (module docstring); None without element loads."""
    if assembly is not None:
        geom = assembly.geometry
    else:
        from dames_core.geometry import Geometry
        geom = Geometry(model)
    env = ev.element_envelope(results, geom)
    if env is None or not len(env):
        return None
    units = model.settings.units
    fu, mu = rs.unit(units, "force"), rs.unit(units, "moment")
    tl = rs.time_axis(results, units)
    comps = env.components
    dim = {"axial": fu, "shear": fu, "Mi": mu, "Mt": mu}
    sym = {"axial": "N", "shear": "V", "Mi": "Mi", "Mt": "Mt"}
    what = {"axial": "axial force (tension positive)", "shear": "shear force",
            "Mi": "moment at the initial end", "Mt": "moment at the terminal end"}
    headers = ["element", "name"]
    columns = [env.ne, element_names(model, env)]
    tips = ["element number ne", "the element's name"]
    worst = [("|M|", env.moment, mu, "the larger end moment, max(|Mi|, |Mt|)"),
             ("|N|", comps["axial"], fu, "the axial force's magnitude"),
             ("|V|", comps["shear"], fu, "the shear force's magnitude")]
    timed = over_time(results)
    for name, ex, u, tip in worst:
        headers.append(rs.labelled(f"{name} max" if timed else name, u))
        columns.append(ex.abs_max)
        tips.append(tip + (" (largest over the run)" if timed else ""))
        if timed:
            headers.append(f"{tl} of {name} max")
            columns.append(ev.row_times(results, ex.abs_row))
            tips.append(f"when {name} is largest")
    for key in ev.ELEMENT_COMPONENTS:
        ex, u, s = comps[key], dim[key], sym[key]
        if not timed:
            headers.append(rs.labelled(s, u))
            columns.append(ex.max)
            tips.append(what[key])
            continue
        for side, value, row in (("max", ex.max, ex.max_row), ("min", ex.min, ex.min_row)):
            headers += [rs.labelled(f"{s} {side}", u), f"{tl} of {s} {side}"]
            columns += [value, ev.row_times(results, row)]
            tips += [f"{what[key]}: its {'largest' if side == 'max' else 'smallest'}"
                     " value over the run", f"when {s} is at its {side}"]
    note = (f"{len(env)} elastic elements; the envelope over {len(results.t)} output "
            "steps: max and min and when" if timed else
            f"{len(env)} elastic elements")
    return Table("Element end loads", headers, columns, tips, 2, note)


def joint_table(results, model, assembly=None) -> Table | None:
    """The joint deflections (module docstring); None without deflections."""
    defl = results.joint_deflection
    if defl is None:
        defl = rs.joint_deflections(results, model, assembly)
    env = ev.joint_envelope(results, defl)
    if env is None or not len(env):
        return None
    units = model.settings.units
    lu = rs.unit(units, "length")
    tl = rs.time_axis(results, units)
    timed = over_time(results)
    headers = ["joint", "name", rs.labelled("|u| max" if timed else "|u|", lu)]
    columns = [np.asarray(results.joint_numbers, dtype=int),
               np.asarray(rs._joint_names(results, model), dtype=str), env.u.abs_max]
    tips = ["joint number jn", "the joint's name",
            "the magnitude of the joint's elastic translation"
            + (" (largest over the run)" if timed else "")]
    if timed:
        headers.append(f"{tl} of |u| max")
        columns.append(ev.row_times(results, env.u.abs_row))
        tips.append("when |u| is largest")
    for c, ex in (("x", env.x), ("y", env.y)):
        if not timed:
            headers.append(rs.labelled(f"u{c}", lu))
            columns.append(ex.max)
            tips.append(f"the elastic translation along global {c}")
            continue
        for side, value, row in (("max", ex.max, ex.max_row), ("min", ex.min, ex.min_row)):
            headers += [rs.labelled(f"u{c} {side}", lu), f"{tl} of u{c} {side}"]
            columns += [value, ev.row_times(results, row)]
            tips += [f"the elastic translation along global {c}: its "
                     f"{'largest' if side == 'max' else 'smallest'} value over the run",
                     f"when u{c} is at its {side}"]
    note = ("empty cells: joints no elastic element reaches; "
            + (f"the envelope over {len(results.t)} output steps" if timed else
               "translations only (the rotations are under Joint deflections)"))
    return Table("Joint deflections", headers, columns, tips, 2, note)


def tables(results, model, assembly=None) -> list[Table]:
    """The tables these results have (element end loads, joint deflections)."""
    return [t for t in (element_table(results, model, assembly),
                        joint_table(results, model, assembly)) if t is not None]


# -- the Qt model and the page ---------------------------------------------------------
class ArrayTableModel(QAbstractTableModel):
    """A :class:`Table` for a QTableView: the column arrays and ``order`` (the shown
    row -> the table's row, a numpy permutation); ``data`` formats one cell when asked."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.table = Table("", [], [])
        self.columns: list[np.ndarray] = []
        self.numeric: list[bool] = []
        self.order = np.zeros(0, dtype=np.intp)
        self.sorted_by: tuple[int, Qt.SortOrder] | None = None

    def set_table(self, table: Table):
        self.beginResetModel()
        self.table = table
        self.columns = [np.asarray(c) for c in table.columns]
        self.numeric = [c.dtype.kind in "biuf" for c in self.columns]
        self.order = np.arange(len(self.columns[0]) if self.columns else 0)
        self.sorted_by = None
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.order)

    def columnCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.table.columns)

    def value(self, row: int, column: int):
        """The raw value of a shown cell."""
        return self.columns[column][self.order[row]]

    def data(self, index, role=Qt.DisplayRole):
        if not index.isValid():
            return None
        c = index.column()
        if role == Qt.DisplayRole:
            v = self.value(index.row(), c)
            if not self.numeric[c]:
                return str(v)
            if self.columns[c].dtype.kind != "f":
                return str(int(v))
            return "" if np.isnan(v) else f"{v:.6g}"
        if role == Qt.TextAlignmentRole:
            return ALIGN_RIGHT if self.numeric[c] else ALIGN_LEFT
        if role == Qt.ToolTipRole and self.numeric[c] and self.columns[c].dtype.kind == "f":
            v = self.value(index.row(), c)
            return None if np.isnan(v) else repr(float(v))
        return None

    def headerData(self, section, orientation, role=Qt.DisplayRole):
        if orientation == Qt.Horizontal:
            if role == Qt.DisplayRole and section < len(self.table.headers):
                return self.table.headers[section]
            if role == Qt.ToolTipRole and section < len(self.table.tips):
                return self.table.tips[section]
            return None
        return str(section + 1) if role == Qt.DisplayRole else None

    def sort(self, column, order=Qt.AscendingOrder):
        """Rows by the column (numpy; NaN last either way)."""
        if not 0 <= column < len(self.columns):
            return
        self.layoutAboutToBeChanged.emit()
        self.order = ev.ranking(self.columns[column], descending=order == Qt.DescendingOrder)
        self.sorted_by = (column, order)
        self.layoutChanged.emit()

    def _cell_text(self, r: int, c: int) -> str:
        v = self.value(r, c)
        if not self.numeric[c]:
            return str(v)
        if self.columns[c].dtype.kind != "f":
            return str(int(v))
        return "" if np.isnan(v) else repr(float(v))

    def text_of(self, rows, cols) -> str:
        """Tab-separated text of shown rows and columns (header row first), numbers at
        full precision."""
        lines = ["\t".join(self.table.headers[c] for c in cols)]
        lines += ["\t".join(self._cell_text(r, c) for c in cols) for r in rows]
        return "\n".join(lines) + "\n"

    def shown_columns(self) -> list[np.ndarray]:
        """Every column in the shown order (what CSV export writes)."""
        return [c[self.order] for c in self.columns]


class TableView(QTableView):
    """A QTableView of an ArrayTableModel: sortable, the first click on a header sorts
    largest first, column widths from the first rows only (10^5 rows stay instant)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.table_model = ArrayTableModel(self)
        self.setModel(self.table_model)
        self.setSelectionMode(QAbstractItemView.ExtendedSelection)
        self.setSortingEnabled(True)
        self.setWordWrap(False)
        header = self.horizontalHeader()
        header.setResizeContentsPrecision(30)
        header.setSortIndicatorShown(True)
        self.verticalHeader().setDefaultSectionSize(self.fontMetrics().height() + 6)
        self._sorted_column = -1
        header.sortIndicatorChanged.connect(self._sort_indicator_changed)

    def set_table(self, table: Table):
        self.table_model.set_table(table)
        self._sorted_column = table.sort_column
        self.horizontalHeader().setSortIndicator(table.sort_column, Qt.DescendingOrder)
        self.table_model.sort(table.sort_column, Qt.DescendingOrder)
        self.resizeColumnsToContents()

    def _sort_indicator_changed(self, column, order):
        if column != self._sorted_column:      # a new column: largest first
            self._sorted_column = column
            if order != Qt.DescendingOrder:
                self.horizontalHeader().setSortIndicator(column, Qt.DescendingOrder)

    def selected_block(self):
        """(rows, columns) of the selection, all when nothing is selected."""
        sel = self.selectionModel().selectedIndexes()
        m = self.table_model
        if sel:
            return sorted({i.row() for i in sel}), sorted({i.column() for i in sel})
        return range(m.rowCount()), list(range(m.columnCount()))


class TablesPage(QWidget):
    """The "Tables" page: one tab per table of :func:`tables`, copy and CSV export."""

    def __init__(self, parent=None):
        super().__init__(parent)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(0, 0, 0, 0)
        self.tabs = QTabWidget()
        self.empty = QLabel("These results have no element loads and no deflections.",
                            alignment=Qt.AlignCenter)
        lay.addWidget(self.tabs, 1)
        lay.addWidget(self.empty, 1)
        row = QHBoxLayout()
        self.note = QLabel()
        self.copy_button = QPushButton("Copy")
        self.copy_button.setToolTip("the selected cells (all when none) as tab-separated text")
        self.copy_button.clicked.connect(self.copy)
        self.csv_button = QPushButton("Export CSV...")
        self.csv_button.clicked.connect(self.export_dialog)
        row.addWidget(self.note, 1)
        row.addWidget(self.copy_button)
        row.addWidget(self.csv_button)
        lay.addLayout(row)
        self.views: list[TableView] = []
        self.tabs.currentChanged.connect(lambda _i: self._show_note())
        self._shown_for = None

    def set_results(self, results, model, assembly=None, force: bool = False):
        """Build the tables of these results (once per results and unit system, unless
        ``force``)."""
        key = (id(results), id(model), model.settings.units)
        if key == self._shown_for and not force:
            return
        self._shown_for = key
        current = self.tabs.currentIndex()
        self.tabs.clear()
        self.views = []
        for table in tables(results, model, assembly):
            view = TableView()
            view.set_table(table)
            self.tabs.addTab(view, table.title)
            self.views.append(view)
        if 0 <= current < len(self.views):
            self.tabs.setCurrentIndex(current)
        has = bool(self.views)
        self.tabs.setVisible(has)
        self.empty.setVisible(not has)
        self.copy_button.setEnabled(has)
        self.csv_button.setEnabled(has)
        self._show_note()

    def _show_note(self):
        view = self.current_view()
        self.note.setText(view.table_model.table.note if view is not None else "")

    def current_view(self) -> TableView | None:
        w = self.tabs.currentWidget()
        return w if isinstance(w, TableView) else None

    def show_table(self, title: str) -> TableView:
        """Bring the table of that title to the front."""
        for i, view in enumerate(self.views):
            if view.table_model.table.title == title:
                self.tabs.setCurrentIndex(i)
                return view
        raise KeyError(title)

    def copy(self) -> str:
        """The selected cells of the shown table (all when none) to the clipboard, as
        tab-separated text; returns it."""
        view = self.current_view()
        if view is None:
            return ""
        text = view.table_model.text_of(*view.selected_block())
        QApplication.clipboard().setText(text)
        return text

    def export_csv(self, path) -> Path:
        """The shown table, in its shown order, as a CSV file (atomic)."""
        view = self.current_view()
        if view is None:
            raise DamesError("there is no table to export: these results have no element "
                             "loads and no deflections")
        m = view.table_model
        return exporting.write_csv(path, m.table.headers, m.shown_columns())

    def export_dialog(self):
        path, _ = QFileDialog.getSaveFileName(self, "Export table", "", "CSV table (*.csv)")
        if not path:
            return
        try:
            self.export_csv(path)
        except DamesError as exc:
            messages.show_error(self, "Export failed", exc)
