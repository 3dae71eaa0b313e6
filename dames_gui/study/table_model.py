"""The study's table as a Qt model: one row a variant, the columns of results.csv."""
from __future__ import annotations

import math

from PySide6.QtCore import QAbstractTableModel, QModelIndex, Qt

DISPLAY = Qt.ItemDataRole.DisplayRole
TOOLTIP = Qt.ItemDataRole.ToolTipRole
ALIGNMENT = Qt.ItemDataRole.TextAlignmentRole
HORIZONTAL = Qt.Orientation.Horizontal
ALIGN_RIGHT = int(Qt.AlignmentFlag.AlignRight | Qt.AlignmentFlag.AlignVCenter)


class StudyTableModel(QAbstractTableModel):
    """A read-only view of a :class:`dames_core.study.StudyTable` (None: empty)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.table = None
        self.names: list = []

    def set_table(self, table) -> None:
        self.beginResetModel()
        self.table = table
        self.names = table.names if table is not None else []
        self.endResetModel()

    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() or self.table is None else len(self.table)

    def columnCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.names)

    def headerData(self, section, orientation, role=DISPLAY):
        if role == DISPLAY:
            return self.names[section] if orientation == HORIZONTAL else str(section + 1)
        return None

    def data(self, index, role=DISPLAY):
        if not index.isValid():
            return None
        name = self.names[index.column()]
        value = self.table[name][index.row()]
        if role == DISPLAY:
            if name in ("status", "message"):
                return str(value)
            if name == "variant":
                return str(int(value))
            v = float(value)
            return "" if math.isnan(v) else f"{v:.6g}"
        if role == TOOLTIP and name == "message":
            return str(value) or None
        if role == ALIGNMENT and name not in ("status", "message"):
            return ALIGN_RIGHT
        return None

    def row_values(self, row: int, parameters: list) -> tuple:
        """The varied values of a row, in the study's parameter order."""
        return tuple(float(self.table[p][row]) for p in parameters)
