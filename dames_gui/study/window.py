"""The Study window: vary fields of the open model (a grid or a Monte Carlo sample), pick
measures from the run's series, run the study on the local Dask cluster in a worker
thread (progress bar, Cancel), see the table and its plots, open a variant as a model,
export the CSV.  Everything a study does is :mod:`dames_core.study`'s: the window only
writes the study file's text (docs/studies.md) and shows the table.
"""
from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from PySide6.QtCore import QThread, Signal
from PySide6.QtWidgets import (QAbstractItemView, QComboBox, QFileDialog,
                               QHBoxLayout, QHeaderView, QLabel, QListWidget, QMainWindow,
                               QMessageBox, QProgressBar, QPushButton, QSpinBox, QSplitter,
                               QTableView, QTableWidget, QTableWidgetItem, QTabWidget,
                               QVBoxLayout, QWidget)
from PySide6.QtCore import Qt

from .plots import StudyPlot
from .table_model import StudyTableModel

GRID_KINDS = ("range", "values")
SAMPLE_KINDS = ("normal", "uniform")
REDUCTIONS = ("max", "min", "mean", "rms", "absmax", "final", "range")
#: the model file's first keys of a mechanism file's parameters (else a record's path)
_MECHANISM_KEYS = ("points", "links", "sliders", "springs", "drivers", "loads", "gravity",
                   "analysis")


class StudyRunner(QThread):
    """Runs a study (:func:`dames_core.study.run_study`) off the GUI thread."""

    progressed = Signal(int, int, int)      # done, failed, total
    done = Signal(object, str)              # the table (or None), the error's text or ''

    def __init__(self, study, out: Path, workers: int, processes: bool, parent=None):
        super().__init__(parent)
        self.study, self.out, self.workers, self.processes = study, out, workers, processes
        self.cancelled = False

    def run(self):
        from dames_core.study import Cluster, Stopped, read_table, run_study
        try:
            with Cluster(workers=self.workers, processes=self.processes) as cluster:
                table = run_study(self.study, self.out, cluster=cluster,
                                  progress=lambda d, f, t: self.progressed.emit(d, f, t or 0),
                                  cancel=lambda: self.cancelled)
            self.done.emit(table, "")
        except Stopped:
            self.done.emit(read_table(self.out / "results.csv"), "stopped")
        except Exception as exc:        # noqa: BLE001 - shown to the user, not raised
            self.done.emit(None, str(exc))


class StudyWindow(QMainWindow):
    """A study of the document's model.  ``open_path(path)``: how to open a variant's
    model file (the main window's project actions); None: no "Open variant"."""

    finished = Signal()

    def __init__(self, doc, open_path=None, parent=None):
        super().__init__(parent)
        self.setWindowTitle("DAMES - design study")
        self.doc, self.open_path = doc, open_path
        self.processes = True          # worker processes (a test uses threads)
        self.runner = None
        self.study = None
        self.out = None
        self.last_error = ""
        central = QWidget()
        layout = QVBoxLayout(central)

        # the parameters
        top = QHBoxLayout()
        self.mode = QComboBox()
        self.mode.addItems(["grid", "Monte Carlo"])
        self.mode.currentIndexChanged.connect(self._mode_changed)
        self.n = QSpinBox()
        self.n.setRange(1, 10_000_000)
        self.n.setValue(100)
        self.seed = QSpinBox()
        self.seed.setRange(0, 2 ** 31 - 1)
        self.seed.setValue(1)
        self.workers = QSpinBox()
        self.workers.setRange(1, 256)
        self.workers.setValue(max(1, os.cpu_count() or 1))
        for label, w in (("Study:", self.mode), ("draws n:", self.n), ("seed:", self.seed),
                         ("workers:", self.workers)):
            top.addWidget(QLabel(label))
            top.addWidget(w)
        top.addStretch()
        layout.addLayout(top)

        self.parameters = QTableWidget(0, 5)
        self.parameters.setHorizontalHeaderLabels(["parameter (path)", "kind", "from / mean / "
                                                   "low, or the values", "to / sd / high",
                                                   "number"])
        self.parameters.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        pbuttons = QHBoxLayout()
        for text, slot in (("Add parameter", lambda: self.add_parameter("", 0.0)),
                           ("Remove parameter", self._remove_parameter)):
            b = QPushButton(text)
            b.clicked.connect(slot)
            pbuttons.addWidget(b)
        pbuttons.addStretch()

        # the measures, picked from the series
        self.measures = QTableWidget(0, 2)
        self.measures.setHorizontalHeaderLabels(["measure", "expression"])
        self.measures.horizontalHeader().setSectionResizeMode(QHeaderView.Stretch)
        self.series = QListWidget()
        self.reduction = QComboBox()
        self.reduction.addItems(REDUCTIONS)
        mb = QVBoxLayout()
        self.list_button = QPushButton("List the series")
        self.list_button.setToolTip("the series of a run of the model (its CSV columns)")
        self.list_button.clicked.connect(self.list_series)
        add = QPushButton("Add measure")
        add.clicked.connect(self.add_measure_from_series)
        rm = QPushButton("Remove measure")
        rm.clicked.connect(lambda: self.measures.removeRow(self.measures.currentRow()))
        for w in (self.list_button, self.reduction, add, rm):
            mb.addWidget(w)
        mb.addStretch()
        mrow = QHBoxLayout()
        mrow.addWidget(self.measures, 2)
        mrow.addWidget(self.series, 1)
        mrow.addLayout(mb)

        setup = QWidget()
        sl = QVBoxLayout(setup)
        sl.setContentsMargins(0, 0, 0, 0)
        sl.addWidget(QLabel("Parameters (right-click a field of the data editor: vary in a "
                            "study)"))
        sl.addWidget(self.parameters)
        sl.addLayout(pbuttons)
        sl.addWidget(QLabel("Measures: one number per run, from the series"))
        sl.addLayout(mrow)

        # run, progress, cancel
        run_row = QHBoxLayout()
        self.run_button = QPushButton("Run study")
        self.run_button.clicked.connect(self.start)
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setEnabled(False)
        self.cancel_button.clicked.connect(self.cancel)
        self.progress = QProgressBar()
        self.status = QLabel()
        for w in (self.run_button, self.cancel_button, self.progress):
            run_row.addWidget(w)
        run_row.addWidget(self.status, 1)

        # the results: the table and the plots
        self.table_model = StudyTableModel(self)
        self.table = QTableView()
        self.table.setModel(self.table_model)
        self.table.setSelectionBehavior(QAbstractItemView.SelectRows)
        self.table.setSelectionMode(QAbstractItemView.SingleSelection)
        self.plot = StudyPlot()
        rbuttons = QHBoxLayout()
        self.open_button = QPushButton("Open variant as a model")
        self.open_button.clicked.connect(self.open_variant)
        self.open_button.setEnabled(open_path is not None)
        self.export_button = QPushButton("Export CSV...")
        self.export_button.clicked.connect(lambda: self.export_csv())
        rbuttons.addWidget(self.open_button)
        rbuttons.addWidget(self.export_button)
        rbuttons.addStretch()
        tab_table = QWidget()
        tl = QVBoxLayout(tab_table)
        tl.addWidget(self.table)
        tl.addLayout(rbuttons)
        self.results_tabs = QTabWidget()
        self.results_tabs.addTab(tab_table, "Table")
        self.results_tabs.addTab(self.plot, "Plots")

        split = QSplitter(Qt.Vertical)
        split.addWidget(setup)
        split.addWidget(self.results_tabs)
        layout.addWidget(split, 1)
        layout.addLayout(run_row)
        self.setCentralWidget(central)
        self.resize(1000, 760)
        self._mode_changed()

    # -- the set-up ----------------------------------------------------------------
    def _mode_changed(self):
        sample = self.mode.currentIndex() == 1
        self.n.setEnabled(sample)
        self.seed.setEnabled(sample)
        kinds = SAMPLE_KINDS if sample else GRID_KINDS
        for row in range(self.parameters.rowCount()):
            box = self.parameters.cellWidget(row, 1)
            box.clear()
            box.addItems(kinds)

    def add_parameter(self, path: str, value: float) -> int:
        """A row for ``path`` around ``value`` (a grid of +-10 %, or a normal of 1 %)."""
        row = self.parameters.rowCount()
        self.parameters.insertRow(row)
        self.parameters.setItem(row, 0, QTableWidgetItem(path))
        box = QComboBox()
        sample = self.mode.currentIndex() == 1
        box.addItems(SAMPLE_KINDS if sample else GRID_KINDS)
        self.parameters.setCellWidget(row, 1, box)
        v = float(value)
        spread = abs(v) * 0.1 or 0.1
        a, b = (v, spread / 10) if sample else (v - spread, v + spread)
        for col, text in ((2, f"{a:.6g}"), (3, f"{b:.6g}"), (4, "5")):
            self.parameters.setItem(row, col, QTableWidgetItem(text))
        self.show()
        self.raise_()
        return row

    def _remove_parameter(self):
        self.parameters.removeRow(self.parameters.currentRow())

    def add_measure(self, name: str, expression: str) -> None:
        row = self.measures.rowCount()
        self.measures.insertRow(row)
        self.measures.setItem(row, 0, QTableWidgetItem(name))
        self.measures.setItem(row, 1, QTableWidgetItem(expression))

    def add_measure_from_series(self):
        item = self.series.currentItem()
        if item is None:
            return
        series, how = item.text(), self.reduction.currentText()
        ident = series.replace(".", "").replace("_", "").isalnum() and not series[0].isdigit()
        arg = series if ident else json.dumps(series)
        name = f"{how}_{''.join(c if c.isalnum() else '_' for c in series)}"
        self.add_measure(name, f"{how}({arg})")

    def list_series(self):
        """The series of a run of the model: the document's last results, else one run."""
        from dames_core import api
        from dames_core.study import Series
        results = getattr(self.doc, "results", None)
        try:
            if results is None:
                results = api.run(self.doc.model)
            names = Series(results, self.doc.model).names()
        except Exception as exc:     # noqa: BLE001 - a model that does not run: say why
            self.status.setText(f"cannot list the series: {exc}")
            return
        self.series.clear()
        self.series.addItems(names)

    # -- the study file --------------------------------------------------------------
    def _model_file(self, out: Path, paths: list) -> Path:
        """The model the study reads: the document's mechanism file when it is saved,
        unchanged and every parameter names its keys; the document's mechanism
        description (the sketch's) as ``model.toml`` when the parameters name its keys
        but the file is not saved as it is; else the model as a project."""
        path = self.doc.path or self.doc.model.source   # (an opened mechanism file: source)
        keys = bool(paths) and all(p.split(".")[0] in _MECHANISM_KEYS for p in paths)
        if path is not None and Path(path).suffix.lower() == ".toml" and not self.doc.dirty \
                and keys:
            return Path(path)
        mechanism = self.doc.model.mechanism
        if keys and mechanism is not None:
            from dames_core.io.atomic import atomic_write_text
            from dames_core.mechanism.pyslvs import explicit
            from dames_core.mechanism.write import to_toml
            target = out / "model.toml"     # (the sketch's paths: a Pyslvs expression's points)
            atomic_write_text(target, to_toml(explicit(mechanism.data)))
            return target
        from dames_core import api
        target = out / "model.dames"
        api.save(self.doc.model, target)
        return target

    def study_text(self, out: Path) -> str:
        """The study file of the window's set-up (docs/studies.md)."""
        sample = self.mode.currentIndex() == 1
        rows = []
        for r in range(self.parameters.rowCount()):
            cell = [(self.parameters.item(r, c).text().strip()
                     if self.parameters.item(r, c) else "") for c in (0, 2, 3, 4)]
            kind = self.parameters.cellWidget(r, 1).currentText()
            rows.append((cell[0], kind, cell[1], cell[2], cell[3]))
        model = self._model_file(out, [r[0] for r in rows])
        lines = [f"model = {json.dumps(str(model))}", "",
                 "[sample]" if sample else "[vary]"]
        if sample:
            lines += [f"n = {self.n.value()}", f"seed = {self.seed.value()}"]
        for path, kind, a, b, num in rows:
            if kind == "values":
                spec = f"{{ values = [{a}] }}"
            elif kind == "range":
                spec = f"{{ from = {a}, to = {b}, num = {num} }}"
            else:
                spec = f"{{ {kind} = [{a}, {b}] }}"
            lines.append(f"{json.dumps(path)} = {spec}")
        lines += ["", "[measures]"]
        for r in range(self.measures.rowCount()):
            name = self.measures.item(r, 0).text().strip()
            expr = self.measures.item(r, 1).text().strip()
            lines.append(f"{json.dumps(name)} = {json.dumps(expr)}")
        return "\n".join(lines) + "\n"

    # -- running ---------------------------------------------------------------------
    def start(self) -> bool:
        from dames_core.study import parse_study
        if self.runner is not None:
            return False
        out = Path(tempfile.mkdtemp(prefix="dames-study-"))
        try:
            text = self.study_text(out)
            (out / "study.toml").write_text(text, encoding="utf-8")
            study = parse_study(text, out, "study.toml")
        except Exception as exc:     # noqa: BLE001 - a bad set-up: every problem, said
            self.last_error = str(exc)
            self.status.setText(self.last_error)
            return False
        self.study, self.out = study, out
        total = study.count()
        self.progress.setRange(0, total)
        self.progress.setValue(0)
        self.status.setText(f"running {total} variant(s) on {self.workers.value()} "
                            f"worker(s)...")
        self.runner = StudyRunner(study, out, self.workers.value(), self.processes, self)
        self.runner.progressed.connect(self._progressed)
        self.runner.done.connect(self._done)
        self.run_button.setEnabled(False)
        self.cancel_button.setEnabled(True)
        self.runner.start()
        return True

    def cancel(self):
        if self.runner is not None:
            self.runner.cancelled = True
            self.status.setText("cancelling: the variants running finish first...")

    def _progressed(self, done, failed, total):
        self.progress.setValue(done)
        self.status.setText(f"{done} of {total} done, {failed} failed")

    def _done(self, table, error):
        runner, self.runner = self.runner, None
        if runner is not None:
            runner.wait()
        self.run_button.setEnabled(True)
        self.cancel_button.setEnabled(False)
        self.last_error = error if error != "stopped" else ""
        if table is not None:
            self.table_model.set_table(table)
            self.plot.set_study(self.study, table)
            failed = int((table["status"] != "ok").sum()) if len(table) else 0
            self.status.setText(("cancelled: " if error == "stopped" else "") +
                                f"{len(table)} variant(s), {failed} failed; results in "
                                f"{self.out}")
        else:
            self.status.setText(f"the study failed: {error}")
        self.finished.emit()

    # -- the results -----------------------------------------------------------------
    def variant_path(self, row: int) -> Path:
        """The model of the table's row ``row`` as a project in the study's folder."""
        from dames_core import api
        values = self.table_model.row_values(row, self.study.names)
        source = self.study.source
        model = source.model_to_save(source.base(), self.study.parameters, values)
        variant = int(self.table_model.table["variant"][row])
        path = self.out / f"variant_{variant}.dames"
        api.save(model, path)
        return path

    def open_variant(self):
        idx = self.table.currentIndex()
        if self.study is None or not idx.isValid() or self.open_path is None:
            return
        self.open_path(self.variant_path(idx.row()))

    def export_csv(self, path=None):
        if self.out is None:
            return None
        if path is None:
            path, _ = QFileDialog.getSaveFileName(self, "Export the study's table",
                                                  "study.csv", "CSV (*.csv)")
            if not path:
                return None
        shutil.copyfile(self.out / "results.csv", path)
        return Path(path)

    def closeEvent(self, event):
        if self.runner is not None:
            if QMessageBox.question(self, "Study running", "Cancel the running study?") \
                    != QMessageBox.Yes:
                event.ignore()
                return
            self.runner.cancelled = True
            self.runner.wait()
        super().closeEvent(event)



