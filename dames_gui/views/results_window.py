"""The results window (thesis 4.3, Figure 11.C): every presentation of a run's results
as a chart and as a table, printed with a title block or exported to PNG, SVG, PDF, CSV.

The numbers come from ``result_series`` (one home for what each presentation
shows); this window only lays out the chooser, the chart, the table and the actions.
For kd = 3 the x axis is the iteration and one presentation draws the initial-guess
and the equilibrium configurations side by side (thesis Figures 40, 42, 44, 45).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt
from PySide6.QtGui import QAction, QKeySequence
from PySide6.QtWidgets import (QAbstractItemView, QApplication, QComboBox, QFileDialog,
                               QFormLayout, QHBoxLayout, QLabel, QMainWindow, QSplitter,
                               QStackedWidget, QTableView, QTabWidget, QVBoxLayout, QWidget)

from dames_core.errors import DamesError
from dames_core.model import ANALYSIS_NAMES

from .. import exporting, messages, printing
from . import result_series as rs
from .check_list import CheckListModel, check_list_view
from .mechanism_view import Configuration, MechanismView
from .plots import CurvePlot
from .tables_view import TablesPage
from .structure_view import STRUCTURE, StructurePage, structure_presentation

ALIGN_RIGHT = int(Qt.AlignRight | Qt.AlignVCenter)
EXPORT_FILTER = "PNG picture (*.png);;SVG drawing (*.svg);;PDF document (*.pdf);;CSV table (*.csv)"


class SeriesTableModel(QAbstractTableModel):
    """The numbers of the shown series, columns as ``result_series.table`` makes them."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.headers: list[str] = []
        self.columns: list[np.ndarray] = []

    def set_table(self, headers, columns):
        self.beginResetModel()
        self.headers, self.columns = list(headers), [np.asarray(c, float) for c in columns]
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() or not self.columns else len(self.columns[0])

    def columnCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.columns)

    def data(self, index, role=Qt.DisplayRole):
        if role == Qt.DisplayRole and index.isValid():
            v = self.columns[index.column()][index.row()]
            return "" if np.isnan(v) else f"{v:.10g}"
        if role == Qt.TextAlignmentRole:
            return ALIGN_RIGHT
        return None

    def headerData(self, section, orientation, role=Qt.DisplayRole):
        if role != Qt.DisplayRole:
            return None
        if orientation == Qt.Horizontal:
            return self.headers[section] if section < len(self.headers) else None
        return str(section + 1)

    def text_of(self, rows, cols) -> str:
        """Tab-separated text of a block (header row first), full precision."""
        lines = ["\t".join(self.headers[c] for c in cols)]
        for r in rows:
            lines.append("\t".join("" if np.isnan(v) else repr(float(v))
                                   for v in (self.columns[c][r] for c in cols)))
        return "\n".join(lines) + "\n"


class ConfigurationPair(QWidget):
    """Two drawings side by side: the initial guess and the equilibrium (kd = 3)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        lay = QHBoxLayout(self)
        self.views, self.captions = [], []
        for _ in range(2):
            col = QVBoxLayout()
            caption = QLabel(alignment=Qt.AlignCenter)
            view = MechanismView()
            col.addWidget(caption)
            col.addWidget(view, 1)
            lay.addLayout(col)
            self.views.append(view)
            self.captions.append(caption)

    def set_results(self, results, model):
        order = rs.joint_rows(results, model)
        last = results.n - 1
        for view, caption, row, text in (
                (self.views[0], self.captions[0], 0, "initial guess (iteration 0)"),
                (self.views[1], self.captions[1], last,
                 f"equilibrium (iteration {int(results.t[last])})")):
            view.set_model(model, Configuration(results.joint_pos[row][order], "",
                                                results.q[row]))
            caption.setText(text)
        # one scale for both, so the two pictures compare
        pts = results.joint_pos[[0, last]].reshape(-1, 2)
        (x0, y0), (x1, y1) = np.nanmin(pts, axis=0), np.nanmax(pts, axis=0)
        for view in self.views:
            view.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0.15)


class ResultsWindow(QMainWindow):
    """``ResultsWindow(results, model, document=None)``; see the module docstring."""

    def __init__(self, results, model, document=None, parent=None):
        if results.n == 0:
            raise DamesError("the results have no output steps to show")
        super().__init__(parent)
        self.results, self.model, self.document = results, model, document
        self.setObjectName("DAMESResultsWindow")
        self.presentations = rs.presentations(results, model)
        structure_presentation(self.presentations, results, model)   # first when static
        self.structure_page = None      # built when first shown
        self.chosen: dict[str, list[int]] = {}
        self.component = "axial"
        self._cache: dict = {}          # derived arrays of these results (element angles)
        self._build()
        if document is not None:
            document.changed.connect(self._document_changed)
        self.set_presentation(self.presentations[0].key)
        self.resize(1100, 750)

    # -- layout ------------------------------------------------------------------------
    def _build(self):
        side = QWidget()
        form = QFormLayout(side)
        self.presentation_box = QComboBox()
        for p in self.presentations:
            self.presentation_box.addItem(p.title, p.key)
        self.presentation_box.currentIndexChanged.connect(
            lambda i: self.set_presentation(self.presentation_box.itemData(i)))
        self.component_box = QComboBox()
        for key, (name, _dim) in rs.FORCE_COMPONENTS.items():
            self.component_box.addItem(name, key)
        self.component_box.currentIndexChanged.connect(
            lambda i: self.set_component(self.component_box.itemData(i)))
        self.units_box = QComboBox()
        self.units_box.addItem("SI (m, N, s)", "SI")
        self.units_box.addItem("inch-pound-second (in, lbf, s)", "IPS")
        self._show_units()
        self.units_box.currentIndexChanged.connect(
            lambda i: self.set_units(self.units_box.itemData(i)))
        # the curves to tick: a list model (10^5 freedoms list 10^5 curves)
        self.curve_model = CheckListModel(self)
        self.curve_model.checked_changed.connect(self._curve_ticked)
        self.curve_list = check_list_view(self.curve_model)
        form.addRow("Presentation", self.presentation_box)
        self.component_label = QLabel("Component")
        form.addRow(self.component_label, self.component_box)
        form.addRow("Units", self.units_box)
        form.addRow(QLabel("Curves (tick to show):"))
        form.addRow(self.curve_list)

        self.plot = CurvePlot()
        self.pair = ConfigurationPair()
        self.chart = QStackedWidget()
        self.chart.addWidget(self.plot)
        self.chart.addWidget(self.pair)
        self.tables = TablesPage()      # the "tables" presentation
        self.chart.addWidget(self.tables)
        self.table_model = SeriesTableModel(self)
        self.table = QTableView()
        self.table.setModel(self.table_model)
        self.table.setSelectionMode(QAbstractItemView.ExtendedSelection)
        # column widths from the header and the first rows only: 10^5 rows stay instant
        self.table.horizontalHeader().setResizeContentsPrecision(30)
        self.tabs = QTabWidget()
        self.tabs.addTab(self.chart, "Chart")
        self.tabs.addTab(self.table, "Table")
        self.tabs.currentChanged.connect(lambda _i: self._fit_columns())
        split = QSplitter()
        split.addWidget(side)
        split.addWidget(self.tabs)
        split.setStretchFactor(1, 1)
        split.setSizes([280, 820])
        self.setCentralWidget(split)

        bar = self.addToolBar("Results")
        bar.setObjectName("resultsToolbar")
        self.act_print = self._action(bar, "&Print...", self.print_preview, QKeySequence.Print)
        self.act_export = self._action(bar, "&Export...", self.export_dialog, "Ctrl+E")
        self.act_copy = self._action(bar, "&Copy table", self.copy_table, QKeySequence.Copy)
        self.table.addAction(self.act_copy)
        self._show_summary()

    def _action(self, bar, text, slot, shortcut):
        a = QAction(text, self)
        a.setShortcut(QKeySequence(shortcut))
        a.triggered.connect(slot)
        bar.addAction(a)
        return a

    def _show_summary(self):
        r = self.results
        text = f"{r.kind} analysis: {r.n} output step(s)"
        if r.partial:
            text += f" - stopped early: {r.message}"
        elif r.message:
            text += f" - {r.message}"
        if "converged" in r.info:
            text += f"; converged: {r.info['converged']}"
        if "stable" in r.info:
            text += f", stable: {r.info['stable']}"
        self.statusBar().showMessage(text)
        title = self.model.title.strip() or self.project_name()
        self.setWindowTitle(f"Results - {title} - DAMES")

    # -- what is shown ---------------------------------------------------------------------
    def presentation_keys(self) -> list[str]:
        return [p.key for p in self.presentations]

    @property
    def presentation(self) -> rs.Presentation:
        return self.presentations[self.presentation_box.currentIndex()]

    def set_presentation(self, key: str):
        i = self.presentation_keys().index(key)
        if self.presentation_box.currentIndex() != i:
            self.presentation_box.setCurrentIndex(i)   # comes back here
            return
        if key == STRUCTURE:            # the page has its own controls: no curves
            self.curve_model.set_items([], [])
            self.component_box.setVisible(False)
            self.component_label.setVisible(False)
            self.refresh()
            return
        assembly = self.assembly()
        names = rs.choices(self.results, self.model, key, assembly, self._cache)
        chosen = self.chosen.setdefault(key, rs.default_choice(self.results, self.model, key,
                                                               assembly, self._cache))
        self.curve_model.set_items(names, chosen)
        if chosen:
            self.curve_list.scrollTo(self.curve_model.index(chosen[0]))
        forces = key == "forces"
        self.component_box.setVisible(forces)
        self.component_label.setVisible(forces)
        self.refresh()

    def set_chosen(self, indices):
        """Show exactly these curves (indices into the presentation's choices)."""
        key = self.presentation.key
        self.chosen[key] = sorted(set(int(i) for i in indices))
        self.curve_model.set_checked(self.chosen[key])
        self.refresh()

    def _curve_ticked(self, rows):
        self.set_chosen(rows)

    def set_component(self, key: str):
        self.component = key
        i = self.component_box.findData(key)
        if self.component_box.currentIndex() != i:
            self.component_box.setCurrentIndex(i)
            return
        self.refresh()

    def current_series(self) -> list[rs.Series]:
        p = self.presentation
        if p.key == STRUCTURE:
            return self.structure().series()
        return rs.series(self.results, self.model, p.key, self.chosen.get(p.key, []),
                         self.component, self._cache, self.assembly())

    def assembly(self):
        """The document's Assembly of the model, when it is current (its geometry and
        freedom roles spare building them again; None: they are built from the model)."""
        return rs.document_assembly(self.document, self.model)

    def refresh(self):
        p = self.presentation
        series = self.current_series()
        if p.key == "configurations":
            self.pair.set_results(self.results, self.model)
            self.chart.setCurrentWidget(self.pair)
        elif p.key == "tables":
            self.tables.set_results(self.results, self.model, self.assembly())
            self.chart.setCurrentWidget(self.tables)
        elif p.key == STRUCTURE:
            self.structure().set_units(self.model.settings.units)
            self.chart.setCurrentWidget(self.structure())
        else:
            self.plot.set_series(series, p.title, equal_axes=p.equal_axes)
            self.chart.setCurrentWidget(self.plot)
        self.table_model.set_table(*rs.table(series))
        self._fit_columns()

    def structure(self) -> StructurePage:
        """The Structure page (built on first use: it prepares the model when the
        document has no current Assembly)."""
        if self.structure_page is None:
            self.structure_page = StructurePage(self.results, self.model, self.assembly())
            self.chart.addWidget(self.structure_page)
        return self.structure_page

    def _fit_columns(self):
        if self.tabs.currentWidget() is self.table:   # widths are only needed when seen
            self.table.resizeColumnsToContents()

    # -- units -------------------------------------------------------------------------------
    def set_units(self, units: str):
        """Label with another unit system; kept in the project (undoable with a document)."""
        if units not in rs.UNIT_SYSTEMS:
            raise ValueError(units)
        if units != self.model.settings.units:
            if self.document is not None:
                from ..commands import SetAttribute
                self.document.push(SetAttribute(self.document, "settings", "units", units))
            else:
                self.model.settings.units = units
        self._show_units()
        self.refresh()

    def _show_units(self):
        i = self.units_box.findData(self.model.settings.units)
        self.units_box.blockSignals(True)
        self.units_box.setCurrentIndex(max(i, 0))
        self.units_box.blockSignals(False)

    def _document_changed(self, key, _row):
        if key == "settings":   # an undo of the units, or the data editor changed them
            self._show_units()
            self.refresh()

    # -- print, export, copy ---------------------------------------------------------------
    def project_name(self) -> str:
        doc = self.document
        if doc is not None and getattr(doc, "path", None):
            return doc.path.name
        return Path(self.model.source).name if self.model.source else (
            self.model.title.strip() or "untitled")

    def print_job(self, what: str | None = None) -> printing.PrintJob:
        """The chart (or drawing) or the table, as the current tab shows."""
        what = what or ("table" if self.tabs.currentWidget() is self.table else "chart")
        kind = ANALYSIS_NAMES.get(self.model.char.kd, self.results.kind)
        job = printing.PrintJob(project=self.project_name(),
                                analysis=f"{kind} ({self.results.kind})",
                                subject=(self.structure().title()
                                         if self.presentation.key == STRUCTURE
                                         else self.presentation.title))
        if what == "table":
            job.headers, job.columns = rs.table(self.current_series())
        else:
            job.widget = self.chart.currentWidget()
        return job

    def print_preview(self):
        dialog = printing.print_with_preview(self, self.print_job())
        dialog.exec()

    def export(self, path, what: str | None = None) -> Path:
        """By the extension: .png .svg .pdf of the chart, .csv of the table."""
        path = Path(path)
        suffix = path.suffix.lower()
        widget = self.chart.currentWidget()
        if suffix == ".png":
            return exporting.save_png(widget, path)
        if suffix == ".svg":
            return exporting.save_svg(widget, path, self.presentation.title)
        if suffix == ".pdf":
            return exporting.save_pdf(path, self.print_job(what))
        if suffix == ".csv" and widget is self.tables:
            return self.tables.export_csv(path)
        if suffix == ".csv":
            return exporting.write_csv(path, *rs.table(self.current_series()))
        raise DamesError(f"unknown export format {suffix!r}: use .png, .svg, .pdf or .csv")

    def export_dialog(self):
        path, _ = QFileDialog.getSaveFileName(self, "Export", "", EXPORT_FILTER)
        if not path:
            return
        try:
            self.export(path)
        except DamesError as exc:
            messages.show_error(self, "Export failed", exc)

    def copy_table(self) -> str:
        """Copy the selected cells (all when nothing is selected) as tab-separated text."""
        if self.chart.currentWidget() is self.tables and self.tabs.currentWidget() is self.chart:
            return self.tables.copy()
        sel = self.table.selectionModel().selectedIndexes()
        if sel:
            rows = sorted({i.row() for i in sel})
            cols = sorted({i.column() for i in sel})
        else:
            rows = range(self.table_model.rowCount())
            cols = list(range(self.table_model.columnCount()))
        text = self.table_model.text_of(rows, cols)
        QApplication.clipboard().setText(text)
        return text

    # -- a new run -------------------------------------------------------------------------------
    def take_view_of(self, old: "ResultsWindow") -> None:
        """Show what ``old``, the window of an earlier run, showed: its presentation and
        tab, and its ticked curves and force component when these results have the same
        coordinates, joints and elements (the indices then name the same curves)."""
        key = old.presentation.key
        if key not in self.presentation_keys():
            return
        self.set_presentation(key)
        if same_layout(old.results, self.results):
            self.set_component(old.component)
            self.set_chosen(old.chosen.get(key, []))
        self.tabs.setCurrentIndex(old.tabs.currentIndex())

    # -- pictures for the docs -----------------------------------------------------------------
    def save_screenshots(self, folder, stem: str = "results") -> list[Path]:
        """One PNG per presentation (the chart tab)."""
        from ..screenshots import grab
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        self.tabs.setCurrentWidget(self.chart)
        shots = []
        for key in self.presentation_keys():
            self.set_presentation(key)
            shots.append(grab(self, folder / f"{stem}-{key}.png"))
            if key == STRUCTURE:        # the bending moments above, the deflected shape
                self.structure().set_kind("deflected")
                shots.append(grab(self, folder / f"{stem}-deflected.png"))
                self.structure().set_kind("M")
        return shots


def same_layout(a, b) -> bool:
    """Two Results of the same kind over the same coordinates, joints and elements."""
    return (a.kind == b.kind and a.q.shape[1:] == b.q.shape[1:]
            and list(a.joint_numbers) == list(b.joint_numbers)
            and list(a.element_numbers) == list(b.element_numbers)
            and list(a.coordinate_names) == list(b.coordinate_names)
            and sorted(a.extras) == sorted(b.extras))
