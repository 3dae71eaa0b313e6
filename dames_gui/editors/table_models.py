"""Qt table models over the records of the open document (one per record kind),
and the delegate that lets integral fields accept integers only."""
from __future__ import annotations

from PySide6.QtCore import QAbstractTableModel, QModelIndex, QRegularExpression, Qt, Signal
from PySide6.QtCore import QLocale
from PySide6.QtGui import QColor, QDoubleValidator, QIntValidator, QRegularExpressionValidator
from PySide6.QtWidgets import QLineEdit, QStyledItemDelegate

from .. import commands
from .. import records as rk

PROBLEM_COLOUR = QColor(255, 214, 214)
WARNING_COLOUR = QColor(255, 240, 200)


class RecordTableModel(QAbstractTableModel):
    """The rows of one record kind; edits become undoable commands on the document."""

    rejected = Signal(str)   # a typed value that is not one (integers only, ...)

    def __init__(self, doc, kind: rk.RecordKind, parent=None):
        super().__init__(parent)
        self.doc, self.kind = doc, kind
        self.last_error = ""
        self._marks: dict[tuple[int, int], tuple[str, str]] = {}
        doc.changed.connect(self._on_changed)
        doc.reset.connect(self._reset)
        doc.problems_changed.connect(self._on_problems)

    # -- shape ---------------------------------------------------------------------
    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(rk.rows(self.doc.model, self.kind))

    def columnCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.kind.columns)

    def headerData(self, section, orientation, role=Qt.DisplayRole):
        if orientation == Qt.Horizontal:
            col = self.kind.columns[section]
            if role == Qt.DisplayRole:
                return col.name
            if role == Qt.ToolTipRole:
                return col.tooltip(self.doc.model.settings.units)
        elif role == Qt.DisplayRole:
            return str(section + 1)
        return None

    def flags(self, index):
        # records built from a mechanism description are read-only until detached
        if self.doc.model.mechanism is not None:
            return Qt.ItemIsSelectable | Qt.ItemIsEnabled
        return Qt.ItemIsSelectable | Qt.ItemIsEnabled | Qt.ItemIsEditable

    # -- cells ---------------------------------------------------------------------
    def data(self, index, role=Qt.DisplayRole):
        if not index.isValid():
            return None
        col = self.kind.columns[index.column()]
        if role in (Qt.DisplayRole, Qt.EditRole):
            value = rk.get_value(self.doc.model, self.kind, index.row(), index.column())
            return rk.display(col, value)
        mark = self._marks.get((index.row(), index.column()))
        if role == Qt.BackgroundRole and mark:
            return PROBLEM_COLOUR if mark[0] == "error" else WARNING_COLOUR
        if role == Qt.ToolTipRole:
            tip = col.tooltip(self.doc.model.settings.units)
            return f"{mark[1]}\n\n{tip}" if mark else tip
        if role == Qt.TextAlignmentRole:
            return int(Qt.AlignRight | Qt.AlignVCenter) if col.kind != rk.INTS else None
        return None

    def setData(self, index, value, role=Qt.EditRole):
        if role != Qt.EditRole or not index.isValid():
            return False
        col = self.kind.columns[index.column()]
        try:
            parsed = rk.parse(col, str(value))
        except ValueError as exc:
            self.last_error = str(exc)
            self.rejected.emit(self.last_error)
            return False
        if parsed == rk.get_value(self.doc.model, self.kind, index.row(), index.column()):
            return True
        self.doc.push(commands.SetValue(self.doc, self.kind, index.row(), index.column(),
                                        parsed))
        return True

    # -- rows ----------------------------------------------------------------------
    def add_row(self, row: int | None = None) -> int:
        row = self.rowCount() if row is None else row
        self._with_count(commands.InsertRow(self.doc, self.kind, row), +1)
        return row

    def remove_row(self, row: int) -> None:
        if 0 <= row < self.rowCount():
            self._with_count(commands.RemoveRow(self.doc, self.kind, row), -1)

    def _with_count(self, command, delta: int) -> None:
        """Add or remove a row, and keep its count in the characteristic data (nel, nj...)
        when the count matched the rows before: one undo step for both."""
        count = rk.COUNT_FIELD.get(self.kind.key)
        char = rk.KIND["char"]
        col = char.column_index(count) if count else None
        if col is None or getattr(self.doc.model.char, count) != self.rowCount():
            self.doc.push(command)
            return
        stack = self.doc.undo_stack
        stack.beginMacro(command.text())
        stack.push(command)
        stack.push(commands.SetValue(self.doc, char, 0, col, self.rowCount()))  # after the row change
        stack.endMacro()

    def move_row(self, row: int, delta: int) -> bool:
        if 0 <= row < self.rowCount() and 0 <= row + delta < self.rowCount():
            self.doc.push(commands.MoveRow(self.doc, self.kind, row, delta))
            return True
        return False

    # -- document signals ----------------------------------------------------------
    def _on_changed(self, key: str, row: int):
        if key == "settings":   # units change the tooltips only
            self.headerDataChanged.emit(Qt.Horizontal, 0, self.columnCount() - 1)
        if key != self.kind.key:
            return
        if row >= 0 and row < self.rowCount():
            self.dataChanged.emit(self.index(row, 0), self.index(row, self.columnCount() - 1))
        else:
            self._reset()

    def _reset(self):
        self.beginResetModel()
        self.endResetModel()

    def _on_problems(self):
        self._marks.clear()
        for p in self.doc.problems:
            cell = rk.cell_of_problem(self.doc.model, p)
            if cell and cell[0] is self.kind:
                self._marks[(cell[1], cell[2])] = (p.severity, p.message)
        if self.rowCount():
            self.dataChanged.emit(self.index(0, 0),
                                  self.index(self.rowCount() - 1, self.columnCount() - 1))


class RecordDelegate(QStyledItemDelegate):
    """Editors that refuse what a field cannot hold while it is typed."""

    INTS_PATTERN = QRegularExpression(r"^\s*(-?\d+[\s,]+)*(-?\d+)?\s*$")

    def __init__(self, kind: rk.RecordKind, parent=None):
        super().__init__(parent)
        self.kind = kind

    def createEditor(self, parent, option, index):
        editor = QLineEdit(parent)
        col = self.kind.columns[index.column()]
        if col.kind == rk.INT:
            editor.setValidator(QIntValidator(-10**9, 10**9, editor))
        elif col.kind == rk.INTS:
            editor.setValidator(QRegularExpressionValidator(self.INTS_PATTERN, editor))
        else:
            v = QDoubleValidator(editor)
            v.setNotation(QDoubleValidator.ScientificNotation)
            v.setLocale(QLocale.c())   # a decimal point, whatever the user's locale
            editor.setValidator(v)
        return editor
