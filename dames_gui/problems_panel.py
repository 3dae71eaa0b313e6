"""The live list of the model's problems: validation problems and code errors.
Activating one asks the window to show the cell or the code line it is about.

The list is a Qt list model in a table view dressed as a list
(:func:`~dames_gui.views.check_list.list_table`, not one widget item per problem): a
large model with an error in every record lists 10^5 problems as fast as one.
"""
from __future__ import annotations

from PySide6.QtCore import QAbstractListModel, QModelIndex, QSize, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QTableView

from .views.check_list import list_table

# full enum names, looked up once (``data`` runs for every row painted; PySide6 resolves
# a short name such as ``Qt.DisplayRole`` through a slow compatibility lookup)
DISPLAY, TOOLTIP = Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.ToolTipRole
FOREGROUND, USER = Qt.ItemDataRole.ForegroundRole, Qt.ItemDataRole.UserRole
ERROR_COLOUR, WARNING_COLOUR = QColor(170, 0, 0), QColor(150, 100, 0)
NONE_TEXT = "No problems found."


class ProblemsModel(QAbstractListModel):
    """One row per problem: its text, colour (error or warning) and the object itself
    (``UserRole``); a single row saying there are none when there are none."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.rows: list[tuple[str, object, str]] = []   # (text, problem, severity)

    def set_problems(self, problems, code_errors) -> None:
        self.beginResetModel()
        self.rows = [(f"{p.severity}: {p.where()}: {p.message}", p, p.severity)
                     for p in problems]
        self.rows += [(f"error: {e.location or 'code'}: {e.message}", e, "error")
                      for e in code_errors]
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else max(len(self.rows), 1)

    def data(self, index, role=DISPLAY):
        if not index.isValid():
            return None
        if not self.rows:
            return NONE_TEXT if role == DISPLAY else None
        text, obj, severity = self.rows[index.row()]
        if role == DISPLAY or role == TOOLTIP:
            return text
        if role == FOREGROUND:
            return ERROR_COLOUR if severity == "error" else WARNING_COLOUR
        if role == USER:
            return obj
        return None

    def flags(self, index):
        if not self.rows:   # the "none" line: shown, not chosen
            return Qt.ItemFlag.ItemIsEnabled
        return Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable


class ProblemsPanel(QTableView):
    chosen = Signal(object)   # a Problem or a LanguageError

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("problems")
        self.problems_model = ProblemsModel(self)
        list_table(self, self.problems_model)
        self.activated.connect(self._chosen)
        self.clicked.connect(self._chosen)
        doc.problems_changed.connect(self.refresh)
        self.refresh()

    def sizeHint(self):
        return QSize(400, 100)   # a few lines: the editors need the room

    def refresh(self):
        self.problems_model.set_problems(self.doc.problems, self.doc.code_errors)

    def count(self) -> int:
        """Lines listed (the "none" line included)."""
        return self.problems_model.rowCount()

    def texts(self) -> list[str]:
        """The listed lines, in order."""
        m = self.problems_model
        return [m.data(m.index(i)) for i in range(m.rowCount())]

    def _chosen(self, index):
        obj = index.data(USER)
        if obj is not None:
            self.chosen.emit(obj)
