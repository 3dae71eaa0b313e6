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

# the roles and flags by their full names, looked up once: ``data`` runs for every cell
# a view measures or paints (10^5 rows: millions of calls), and PySide6 resolves a short
# name such as ``Qt.DisplayRole`` through a slow compatibility lookup each time
DISPLAY, EDIT = Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole
BACKGROUND, TOOLTIP = Qt.ItemDataRole.BackgroundRole, Qt.ItemDataRole.ToolTipRole
ALIGNMENT = Qt.ItemDataRole.TextAlignmentRole
HORIZONTAL = Qt.Orientation.Horizontal
ALIGN_RIGHT = int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)
READ_ONLY = Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsEnabled
EDITABLE = READ_ONLY | Qt.ItemFlag.ItemIsEditable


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

    def headerData(self, section, orientation, role=DISPLAY):
        if orientation == HORIZONTAL:
            col = self.kind.columns[section]
            if role == DISPLAY:
                return col.name
            if role == TOOLTIP:
                return col.tooltip(self.doc.model.settings.units)
        elif role == DISPLAY:
            return str(section + 1)
        return None

    def flags(self, index):
        # records built from a mechanism description are read-only until detached
        return READ_ONLY if self.doc.model.mechanism is not None else EDITABLE

    # -- cells ---------------------------------------------------------------------
    def data(self, index, role=DISPLAY):
        if not index.isValid():
            return None
        if role == DISPLAY or role == EDIT:
            c = index.column()
            value = rk.get_value(self.doc.model, self.kind, index.row(), c)
            return rk.display(self.kind.columns[c], value)
        if role == BACKGROUND:
            mark = self._marks.get((index.row(), index.column()))
            return None if not mark else (
                PROBLEM_COLOUR if mark[0] == "error" else WARNING_COLOUR)
        if role == TOOLTIP:
            mark = self._marks.get((index.row(), index.column()))
            tip = self.kind.columns[index.column()].tooltip(self.doc.model.settings.units)
            return f"{mark[1]}\n\n{tip}" if mark else tip
        if role == ALIGNMENT:
            return ALIGN_RIGHT if self.kind.columns[index.column()].kind != rk.INTS else None
        return None

    def setData(self, index, value, role=EDIT):
        if role != EDIT or not index.isValid():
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
            self.headerDataChanged.emit(HORIZONTAL, 0, self.columnCount() - 1)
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
