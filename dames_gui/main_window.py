"""The main window: the thesis's seven-button toolbar (thesis 4.3, Figure 11.A) after
the sketch, the menus, the sketch and the two editors as pages, the problems panel and
the run status.  A mechanism (a model built from a description, or File > New) opens
on the sketch page; a model of records on the numerical data editor.

File handling lives in ``project_actions``; the editors, the run and the picture
each have their own module; this one lays them out and wires them together.
"""
from __future__ import annotations

from functools import partial
from importlib.resources import files
from pathlib import Path

from PySide6.QtCore import QSettings, Qt, Signal
from PySide6.QtGui import QAction, QIcon, QKeySequence
from PySide6.QtWidgets import (QDockWidget, QLabel, QMainWindow, QMessageBox, QStackedWidget)

from dames_core.errors import Cancelled, LanguageError
from dames_core.io.deck import infer_units
from dames_core.model import ANALYSIS_NAMES

from . import messages
from . import records as rk
from .document import Document
from .editors.code_editor import ExpressionEditor
from .editors.data_editor import DataEditor
from .guide import GuideDialog
from .problems_panel import ProblemsPanel
from .project_actions import ProjectActions
from .run_settings import show_run_settings
from .run_worker import RunPanel, RunWorker
from .sketch.page import SketchPage

#: the toolbar's icons: package data of dames_gui (installed with it, editable or from a
#: wheel); an installed package is a folder, so this is a plain path
ICONS = Path(str(files("dames_gui") / "resources" / "icons"))
DATA_PAGE, CODE_PAGE, SKETCH_PAGE = 0, 1, 2


def icon(name: str) -> QIcon:
    return QIcon(str(ICONS / f"{name}.svg"))


def units_text(model) -> str:
    """'units: IPS (inferred from gr = 386)' while the unit system is the one inferred
    when the file was read (it stored none), else 'units: SI' (stored or chosen)."""
    units, g = model.settings.units, model.units_inferred_from
    if g is not None and infer_units(g) == units:
        return f"units: {units} (inferred from gr = {g:g})"
    return f"units: {units}"


def _bring_forward(window) -> None:
    """Show an open window in front of the others, restored if it was minimized."""
    window.setWindowState(window.windowState() & ~Qt.WindowMinimized)
    window.show()
    window.raise_()
    window.activateWindow()


class MainWindow(QMainWindow):
    #: a run ended (results or None, error or None); emitted in the GUI thread
    run_finished = Signal(object, object)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.setObjectName("DAMESMainWindow")
        self.doc = Document(parent=self)
        self.worker: RunWorker | None = None
        self.last_run_error = None
        self.child_windows: list = []   # the open results, simulation and guide windows
        self._force_close = False
        self.pages = QStackedWidget()
        self.data_editor = DataEditor(self.doc)
        self.code_editor = ExpressionEditor(self.doc)
        self.pages.addWidget(self.data_editor)
        self.pages.addWidget(self.code_editor)
        self.sketch_page = SketchPage(self.doc)
        self.pages.addWidget(self.sketch_page)
        self.sketch_page.sketch.opened.connect(self._first_page)
        self.setCentralWidget(self.pages)
        self.problems = ProblemsPanel(self.doc)
        self.problems.chosen.connect(self.show_problem)
        self.problems_dock = QDockWidget("Problems", self)
        self.problems_dock.setObjectName("problemsDock")
        self.problems_dock.setWidget(self.problems)
        self.addDockWidget(Qt.BottomDockWidgetArea, self.problems_dock)
        self.status_label = QLabel()
        self.note_label = QLabel()   # the last file action; kept apart from the summary
        self.run_panel = RunPanel()
        self.statusBar().addWidget(self.status_label, 1)
        self.statusBar().addPermanentWidget(self.note_label)
        self.statusBar().addPermanentWidget(self.run_panel)
        self.project = ProjectActions(self)
        self._build_actions()
        self._build_toolbar()
        self._build_menus()
        self.doc.state_changed.connect(self.update_title)
        self.doc.problems_changed.connect(self.update_status)
        self.doc.results_changed.connect(self.update_actions)
        self.doc.results_changed.connect(self._results_changed)
        self.doc.reset.connect(self.update_status)
        self.resize(1280, 800)
        self.restore_layout()
        self.update_title()
        self.update_status()
        self.update_actions()

    # -- actions -------------------------------------------------------------------
    def _action(self, text, slot, shortcut=None, tip=None, icon_name=None) -> QAction:
        a = QAction(text, self)
        if icon_name:
            a.setIcon(icon(icon_name))
        if shortcut is not None:
            a.setShortcut(QKeySequence(shortcut))
        if tip:
            a.setToolTip(tip)
            a.setStatusTip(tip)
        a.triggered.connect(slot)
        return a

    def _build_actions(self):
        p = self.project
        self.act_new = self._action("&New", p.new, QKeySequence.New, "start a new model")
        self.act_open = self._action("&Open...", p.open_dialog, QKeySequence.Open,
                                     "open a saved project (.dames) or a deck (.dat)", "open")
        self.act_save = self._action("&Save", p.save, QKeySequence.Save,
                                     "save the current data", "save")
        self.act_save_as = self._action("Save &As...", p.save_as, QKeySequence.SaveAs)
        self.act_import = self._action("&Import deck...", p.import_dialog, None,
                                       "read a thesis deck (.dat) into a new project")
        self.act_export = self._action("&Export deck...", p.export_dialog, None,
                                       "write the model as a deck (.dat)")
        self.act_export_mechanism = self._action(
            "Export &mechanism file...", p.export_mechanism_dialog, None,
            "write the sketch's mechanism description as a mechanism file (.toml)")
        self.act_print = self._action("&Print...", p.print_picture, QKeySequence.Print,
                                      "print the picture of the mechanism")
        self.act_quit = self._action("&Quit", self.close, QKeySequence.Quit)
        self.act_sketch = self._action("S&ketch", self.show_sketch, "Ctrl+0",
                                       "draw, drag and move the mechanism", "sketch")
        self.act_data = self._action("&Numerical data editor", self.show_data_editor,
                                     "Ctrl+1", "edit the numerical data (thesis 4.1)", "data")
        self.act_code = self._action("&Expression editor", self.show_code_editor, "Ctrl+2",
                                     "edit the constraints, loads and driving forces "
                                     "(thesis 4.2)", "expressions")
        self.act_run = self._action("&Run analysis", self.start_run, "F5",
                                    "run the analysis chosen by kd", "run")
        self.act_run_settings = self._action("Run &settings...", self.show_run_settings, None,
                                             "integrator, tolerances, natural frequencies "
                                             "and the other settings of the next runs")
        self.act_cancel = self._action("&Cancel analysis", self.cancel_run, "Esc",
                                       "stop the running analysis")
        self.act_results = self._action("Re&sults", self.show_results, "Ctrl+R",
                                        "plots and tables of the results", "results")
        self.act_simulation = self._action("Si&mulation", self.show_simulation, "Ctrl+M",
                                           "animated simulation of the mechanism",
                                           "simulation")
        self.act_undo = self.doc.undo_stack.createUndoAction(self, "&Undo")
        self.act_undo.setShortcut(QKeySequence.Undo)
        self.act_redo = self.doc.undo_stack.createRedoAction(self, "&Redo")
        self.act_redo.setShortcut(QKeySequence.Redo)
        self.act_about = self._action("&About DAMES", self.about)
        self.act_guide = self._action("Modeling &guide", self.show_guide, QKeySequence.HelpContents,
                                      "the thesis's twelve modeling steps")

    def _build_toolbar(self):
        bar = self.addToolBar("Main")
        bar.setObjectName("mainToolBar")
        bar.setToolButtonStyle(Qt.ToolButtonTextUnderIcon)
        for a in (self.act_open, self.act_save, self.act_data, self.act_code, self.act_run,
                  self.act_results, self.act_simulation):
            bar.addAction(a)
        self.toolbar = bar
        # the thesis's seven stay the main bar; the sketch (issue 17) has a bar of its own
        sketch = self.addToolBar("Sketch")
        sketch.setObjectName("sketchToolBar")
        sketch.setToolButtonStyle(Qt.ToolButtonTextUnderIcon)
        sketch.addAction(self.act_sketch)
        self.sketch_toolbar = sketch

    def _build_menus(self):
        mb = self.menuBar()
        f = mb.addMenu("&File")
        f.addActions([self.act_new])
        self.templates_menu = f.addMenu("New from &template")
        self.project.fill_templates(self.templates_menu)
        f.addActions([self.act_open])
        self.examples_menu = f.addMenu("Open e&xample")
        self.project.fill_examples(self.examples_menu)
        self.recent_menu = f.addMenu("&Recent files")
        self.recent_menu.aboutToShow.connect(lambda: self.project.fill_recent(self.recent_menu))
        self.project.fill_recent(self.recent_menu)
        f.addSeparator()
        f.addActions([self.act_save, self.act_save_as])
        f.addSeparator()
        f.addActions([self.act_import, self.act_export, self.act_export_mechanism])
        f.addSeparator()
        f.addActions([self.act_print])
        f.addSeparator()
        f.addAction(self.act_quit)
        e = mb.addMenu("&Edit")
        e.addActions([self.act_undo, self.act_redo])
        v = mb.addMenu("&View")
        v.addActions([self.act_sketch, self.act_data, self.act_code])
        v.addSeparator()
        v.addAction(self.problems_dock.toggleViewAction())
        v.addAction(self.toolbar.toggleViewAction())
        r = mb.addMenu("&Analysis")
        r.addActions([self.act_run, self.act_cancel, self.act_run_settings])
        r.addSeparator()
        r.addActions([self.act_results, self.act_simulation])
        from .study.hooks import attach_study   # the Study window (dames_gui/study)
        attach_study(self, r)
        h = mb.addMenu("&Help")
        h.addActions([self.act_guide, self.act_about])

    # -- pages ---------------------------------------------------------------------
    def show_sketch(self):
        self.pages.setCurrentIndex(SKETCH_PAGE)

    def _first_page(self):
        """Another model: a mechanism opens on the sketch, records on the data editor."""
        if self.sketch_page.sketch.is_mechanism:
            self.show_sketch()
        elif self.pages.currentIndex() == SKETCH_PAGE:
            self.show_data_editor()

    def show_data_editor(self):
        self.pages.setCurrentIndex(DATA_PAGE)

    def show_code_editor(self):
        self.pages.setCurrentIndex(CODE_PAGE)

    def show_page(self, key: str):
        """A records.KINDS key opens that table page; 'code:<section>' a code section."""
        if key == "sketch":
            self.show_sketch()
        elif key.startswith("code:"):
            self.show_code_editor()
            self.code_editor.show_section(key[5:])
        elif key in rk.KIND:
            self.show_data_editor()
            self.data_editor.tabs.setCurrentWidget(self.data_editor.pages[key])

    def show_problem(self, problem):
        """Select the code line, or the cell, a Problem or a LanguageError is about.

        Its place is its fields: a ``section`` (with ``line`` and ``column`` in it) is
        code; a record problem's ``line`` and ``column`` are the deck's, not the editor's.
        """
        if isinstance(problem, LanguageError) or problem.section is not None:
            self.show_code_editor()
            self.code_editor.show_section(problem.section or "uscons", problem.line,
                                          problem.column)
            return
        if problem.record == "code":   # about the code, no section named
            self.show_code_editor()
            return
        cell = rk.cell_of_problem(self.doc.model, problem)
        if cell:
            self.show_data_editor()
            self.data_editor.select_cell(cell[0].key, cell[1], cell[2])

    # -- state shown -----------------------------------------------------------------
    def notify(self, text: str):
        self.note_label.setText(text)

    def update_title(self):
        title = self.doc.model.title.strip()
        self.setWindowTitle(f"{self.doc.name}[*]" + (f" - {title}" if title else "")
                            + " - DAMES")
        self.setWindowModified(self.doc.dirty)

    def update_status(self):
        m = self.doc.model
        n_err = sum(p.severity == "error" for p in self.doc.problems) + len(
            self.doc.code_errors)
        n_warn = sum(p.severity != "error" for p in self.doc.problems)
        kind = ANALYSIS_NAMES.get(m.char.kd, f"kd = {m.char.kd}")
        self.status_label.setText(
            f"{kind} ({m.kind}): {len(m.elements)} elements, {len(m.joints)} joints, "
            f"{m.M} coordinates; {units_text(m)}; {n_err} error(s), {n_warn} warning(s)")
        self.update_title()

    def update_actions(self):
        running = self.worker is not None
        self.act_run.setEnabled(not running)
        self.act_cancel.setEnabled(running)
        has = self.doc.results is not None and self.doc.results.n > 0
        for act in (self.act_results, self.act_simulation):
            act.setEnabled(has and not running)
            act.setToolTip(act.statusTip() if has
                           else "not available yet: run an analysis first")

    # -- run -------------------------------------------------------------------------
    def start_run(self):
        if self.worker is not None:
            return
        sketch = self.sketch_page.sketch
        if sketch.is_mechanism and sketch.build_error is not None:
            # (the document's model stands empty for a sketch that does not build)
            messages.show_error(self, "The sketch cannot run yet",
                                f"{sketch.status.text}: fix what the sketch lists")
            return
        self.code_editor.commit_all()
        self.last_run_error = None
        # the live check's Assembly when it is of the model as it is now (equal, field by
        # field: an edit that bypassed the undo stack must not run a stale snapshot)
        assembly = self.doc.current_assembly()
        fresh = assembly is not None and assembly.model == self.doc.model
        self.worker = RunWorker(assembly if fresh else self.doc.model, self)
        self.worker.done.connect(self._run_done)
        self.run_panel.attach(self.worker)
        self.status_label.setText(f"running the {self.doc.model.kind} analysis...")
        self.update_actions()
        self.worker.start()

    def cancel_run(self):
        if self.worker is not None:
            self.worker.cancel()

    def _run_done(self, results, error):
        self.run_panel.detach()
        worker, self.worker = self.worker, None
        if worker is not None:
            worker.wait()
            worker.deleteLater()
        partial = getattr(error, "partial", None) if error is not None else None
        if results is not None:
            self.doc.set_results(results)
        elif partial is not None and partial.n > 0:   # what was computed before it stopped
            self.doc.set_results(partial)
        self.update_status()
        self.update_actions()
        if isinstance(error, Cancelled):
            self.last_run_error = error
            kept = partial.n if partial is not None else 0
            self.status_label.setText(f"the analysis was cancelled; {kept} step(s) kept")
        elif error is not None:
            self.last_run_error = error
            messages.show_error(self, "The analysis stopped", error)
        else:
            n = results.n if results is not None else 0
            self.status_label.setText(f"the {self.doc.model.kind} analysis finished: "
                                      f"{n} output steps")
        self.run_finished.emit(results, error)

    # -- the results and simulation windows -----------------------------------------
    # One window of each kind at most, and it always shows the document's results: a new
    # run's results (or a cancelled run's partial ones) replace an open window by a new
    # one built from them, in the old one's place and showing what it showed
    # (``take_view_of``); a closed window is deleted (WA_DeleteOnClose), with its plots
    # and its hold on the results.  Replaced, not updated in place: each window is built
    # by its constructor from one Results, so nothing derived from an earlier run (a
    # page, a curve list, a cached array) can be left showing old numbers.

    # the views are imported on first use: pyqtgraph would slow the start-up
    def show_run_settings(self):
        return show_run_settings(self)

    def show_results(self):
        from .views.results_window import ResultsWindow
        return self._open_child(ResultsWindow)

    def show_simulation(self):
        from .views.simulation_window import SimulationWindow
        return self._open_child(SimulationWindow)

    def result_window(self, window_cls):
        """The open window of this kind (ResultsWindow, SimulationWindow), or None (a closed
        window is hidden until Qt deletes it: it no longer counts)."""
        return next((w for w in self.child_windows
                     if type(w) is window_cls and w.isVisible()), None)

    def _open_child(self, window_cls):
        """Raise the open window of this kind, or open one on the current results."""
        if self.doc.results is None or self.doc.results.n == 0:
            self.update_actions()
            return None
        w = self.result_window(window_cls)
        if w is not None and w.results is self.doc.results:
            _bring_forward(w)
            return w
        return self._replace_child(window_cls, w)

    def _replace_child(self, window_cls, old):
        """A new window of this kind on the current results, in ``old``'s place (old: None
        or a window of earlier results, closed here).  None if it cannot be built: then
        there is a message, and no window shows numbers that are no longer the run's."""
        try:
            w = window_cls(self.doc.results, self.doc.model, document=self.doc)
            if old is not None:
                w.take_view_of(old)
        except Exception as exc:  # noqa: BLE001 - a failing view must not take the editor down
            if old is not None:
                old.close()
            messages.show_error(self, f"Cannot open the {window_cls.__name__}", exc)
            return None
        self._adopt(w)
        if old is not None:   # its place, size and state; the focus stays where it is
            state = old.windowState()
            w.setGeometry(old.normalGeometry() if state & (Qt.WindowMaximized
                                                           | Qt.WindowFullScreen)
                          else old.geometry())
            w.setWindowState(state)
            w.setAttribute(Qt.WA_ShowWithoutActivating, not old.isActiveWindow())
            self._forget_child(id(old))
            old.close()
            w.show()
            w.setAttribute(Qt.WA_ShowWithoutActivating, False)
        else:
            w.show()            # a new window comes up in front, and active
        return w

    def _adopt(self, w):
        """Keep ``w`` in ``child_windows`` while it lives; it is deleted when closed."""
        w.setAttribute(Qt.WA_DeleteOnClose)
        self.child_windows.append(w)
        w.destroyed.connect(partial(self._forget_child, id(w)))   # no reference to w

    def _forget_child(self, key, *_):
        self.child_windows[:] = [w for w in self.child_windows if id(w) != key]

    def _results_changed(self):
        """The document's results changed: open windows show the new ones, or close when
        there are none (another model was opened)."""
        results = self.doc.results
        for w in list(self.child_windows):
            if not hasattr(w, "take_view_of") or w.results is results or not w.isVisible():
                continue
            if results is None or results.n == 0:
                w.close()
            else:
                self._replace_child(type(w), w)

    # -- help ------------------------------------------------------------------------
    def about(self):
        QMessageBox.about(self, "About DAMES",
                          "<b>DAMES</b> - Dynamic Analysis of MEchanical Systems.<p>Kinematic, "
                          "dynamic and static analysis of planar mechanisms modelled by "
                          "elastic line elements, after the 1993 MSc thesis.</p>")

    def show_guide(self):
        dlg = next((w for w in self.child_windows
                    if isinstance(w, GuideDialog) and w.isVisible()), None)
        if dlg is not None:
            _bring_forward(dlg)
            return dlg
        dlg = GuideDialog(self)
        dlg.page_requested.connect(self.show_page)
        self._adopt(dlg)
        dlg.show()
        return dlg

    # -- layout and closing ------------------------------------------------------------
    def restore_layout(self):
        s = QSettings()
        geometry, state = s.value("window/geometry"), s.value("window/state")
        if geometry is not None:
            self.restoreGeometry(geometry)
        self._layout_restored = state is not None and self.restoreState(state)

    def showEvent(self, event):
        super().showEvent(event)
        if not self._layout_restored:   # first start: a few lines of problems are enough
            self._layout_restored = True
            self.resizeDocks([self.problems_dock], [110], Qt.Vertical)

    def save_layout(self):
        s = QSettings()
        s.setValue("window/geometry", self.saveGeometry())
        s.setValue("window/state", self.saveState())

    def closeEvent(self, event):
        if self.worker is not None:
            self.worker.cancel()
            self.worker.wait()
        if not self._force_close and not self.project.maybe_keep_changes():
            event.ignore()
            return
        if not self._force_close:   # a headless or test close keeps the user's layout
            self.save_layout()
        self.shutdown()
        event.accept()

    def close_without_asking(self):
        """Close and drop unsaved changes (headless runs, tests)."""
        self._force_close = True
        self.close()

    def shutdown(self):
        """Stop timers, the run and the recovery copy: the window is going away."""
        if self.worker is not None:
            self.worker.cancel()
            self.worker.wait()
        self.doc.shutdown()
        self.data_editor.shutdown()
        self.code_editor.shutdown()
        self.doc.remove_recovery()
        for w in list(self.child_windows):
            w.close()
