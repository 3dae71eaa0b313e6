"""The numerical data editor: one table page per record kind, and the live
picture of the mechanism beside them (redrawn after each check of an edit, from the
document's Assembly: the configuration a run starts from; the element or joint
selected in a table is highlighted)."""
from __future__ import annotations

from PySide6.QtCore import QItemSelectionModel, Qt, Signal
from PySide6.QtWidgets import (QAbstractItemView, QHBoxLayout, QHeaderView, QLabel,
                               QPushButton, QSplitter, QTableView, QTabWidget, QVBoxLayout,
                               QWidget)

from .. import records as rk
from ..views.mechanism_view import Configuration, MechanismView, solve_configuration
from .table_models import RecordDelegate, RecordTableModel


class RecordPage(QWidget):
    """A table of one record kind with buttons to add, remove and reorder rows."""

    def __init__(self, doc, kind: rk.RecordKind, parent=None):
        super().__init__(parent)
        self.kind = kind
        self.table_model = RecordTableModel(doc, kind, self)
        self.view = QTableView()
        self.view.setModel(self.table_model)
        self.view.setItemDelegate(RecordDelegate(kind, self.view))
        self.view.setSelectionMode(QAbstractItemView.SingleSelection)
        self.view.setAlternatingRowColors(True)
        self.view.horizontalHeader().setSectionResizeMode(QHeaderView.ResizeToContents)
        # widths from the first rows (and the header), not every row: 10^5 records stay
        # instant (Qt measures 1000 rows of every column by default, at each change)
        self.view.horizontalHeader().setResizeContentsPrecision(100)
        self.view.horizontalHeader().setMinimumSectionSize(46)
        if kind.columns[-1].kind == rk.INTS:
            self.view.horizontalHeader().setStretchLastSection(True)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addWidget(self.view)
        self.buttons: list[QPushButton] = []
        if kind.key != "char":
            buttons = QHBoxLayout()
            for text, tip, slot in (
                    ("Add", "add a row after the selected one", self.add_row),
                    ("Remove", "remove the selected row", self.remove_row),
                    ("Up", "move the selected row up", lambda: self.move_row(-1)),
                    ("Down", "move the selected row down", lambda: self.move_row(+1))):
                b = QPushButton(text)
                b.setToolTip(tip)
                b.clicked.connect(slot)
                buttons.addWidget(b)
                self.buttons.append(b)
            buttons.addStretch()
            layout.addLayout(buttons)

    def current_row(self) -> int:
        idx = self.view.currentIndex()
        return idx.row() if idx.isValid() else -1

    def add_row(self):
        row = self.current_row()
        row = self.table_model.add_row(None if row < 0 else row + 1)
        self.select(row, 0)

    def remove_row(self):
        self.table_model.remove_row(self.current_row())

    def move_row(self, delta: int):
        row, col = self.current_row(), max(0, self.view.currentIndex().column())
        if self.table_model.move_row(row, delta):
            self.select(row + delta, col)

    def select(self, row: int, col: int):
        idx = self.table_model.index(row, col)
        self.view.selectionModel().setCurrentIndex(idx, QItemSelectionModel.ClearAndSelect)
        self.view.scrollTo(idx)


class DataEditor(QWidget):
    vary_requested = Signal(str, float)   # "vary in a study": a field's path, its value

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.tabs = QTabWidget()
        self.pages: dict[str, RecordPage] = {}
        for kind in rk.KINDS:
            page = RecordPage(doc, kind)
            page.view.setContextMenuPolicy(Qt.CustomContextMenu)   # (dames_gui/study)
            page.view.customContextMenuRequested.connect(
                lambda pos, p=page: _vary_menu(p, pos, self.vary_requested.emit))
            self.pages[kind.key] = page
            self.tabs.addTab(page, kind.tab)
            self.tabs.setTabToolTip(self.tabs.count() - 1, kind.title)
            page.view.selectionModel().currentChanged.connect(
                lambda cur, _prev, k=kind: self._selected(k, cur.row()))
        self.tabs.currentChanged.connect(lambda _i: self._selected_from_page())
        self.picture = MechanismView()
        self.caption = QLabel()
        self.caption.setWordWrap(True)
        right = QWidget()
        rl = QVBoxLayout(right)
        rl.setContentsMargins(0, 0, 0, 0)
        rl.addWidget(self.picture)
        rl.addWidget(self.caption)
        split = QSplitter(Qt.Horizontal)
        split.addWidget(self.tabs)
        split.addWidget(right)
        split.setStretchFactor(0, 3)
        split.setStretchFactor(1, 2)
        self.splitter = split
        # a model built from a mechanism description: its records are derived
        self.banner = QWidget()
        bl = QHBoxLayout(self.banner)
        bl.setContentsMargins(6, 2, 6, 2)
        self.banner_text = QLabel()
        self.banner_text.setWordWrap(True)
        self.detach_button = QPushButton("Detach and edit the records")
        self.detach_button.setToolTip("make the records the model's source: they become "
                                      "editable and the mechanism description is dropped "
                                      "(undo brings it back)")
        self.detach_button.clicked.connect(self.detach)
        bl.addWidget(self.banner_text, 1)
        bl.addWidget(self.detach_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        layout.addWidget(self.banner)
        layout.addWidget(split)
        doc.reset.connect(self.show_source)
        doc.changed.connect(lambda key, _row: key == "mechanism" and self.show_source())
        self.show_source()
        # the picture follows the document's check (debounced after each edit, and run
        # for a new model): it draws from the check's Assembly
        doc.problems_changed.connect(self.redraw)
        self.redraw()

    def show_source(self):
        """The banner and the editing buttons: records built from a description are
        read-only until detached."""
        mech = self.doc.model.mechanism
        self.banner.setVisible(mech is not None)
        if mech is not None:
            names = ", ".join(mech.joint_names)
            self.banner_text.setText(
                f"These records are built from the mechanism description "
                f"({mech.dof} degree{'s' * (mech.dof != 1)} of freedom: {mech.explanation}; "
                f"points {names}). Edit the mechanism file, or detach to edit the records.")
        for page in self.pages.values():
            for b in page.buttons:
                b.setEnabled(mech is None)

    def detach(self):
        from ..commands import Detach
        if self.doc.model.mechanism is not None:
            self.doc.push(Detach(self.doc))

    def redraw(self):
        model = self.doc.model
        try:
            self.picture.set_model(model, solve_configuration(model, check=self.doc.checked))
        except Exception as exc:  # noqa: BLE001 - the preview must not take the editor down
            self.picture.set_model(model, Configuration(
                None, f"cannot draw the mechanism ({type(exc).__name__}: {exc})"))
        note = self.picture.note
        self.caption.setText(
            note or "The configuration at t = 0, solved from the initial estimates. "
                    "Dashed: virtual elements; filled discs: lumped masses.")

    def select_cell(self, key: str, row: int, col: int):
        page = self.pages[key]
        self.tabs.setCurrentWidget(page)
        page.select(row, col)

    def _selected_from_page(self):
        page = self.tabs.currentWidget()
        self._selected(page.kind, page.current_row())

    def _selected(self, kind: rk.RecordKind, row: int):
        recs = rk.rows(self.doc.model, kind)
        if not 0 <= row < len(recs):
            self.picture.highlight()
        elif kind.key == "elements":
            self.picture.highlight(element=recs[row].ne)
        elif kind.key == "joints":
            self.picture.highlight(joint=recs[row].jn)
        elif kind.key in ("loops", "primaries"):
            self.picture.highlight(elements=recs[row].elements)
        elif kind.key == "variable_masses":
            self.picture.highlight(joint=recs[row].mnv)
        else:
            self.picture.highlight()

    def shutdown(self):
        """Nothing runs on a timer here (the document's check redraws the picture)."""


def _vary_menu(page, pos, emit):
    from ..study.hooks import vary_menu
    menu = vary_menu(page, pos, emit)
    if menu is not None:
        menu.exec(page.view.viewport().mapToGlobal(pos))
