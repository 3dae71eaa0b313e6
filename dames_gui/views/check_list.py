"""A list of names to tick, for any number of entries: a Qt list model with check states
shown in a ``QListView`` (:func:`check_list_view`), not one widget item per entry.

A model of 10^5 freedoms lists 10^5 curves: the view asks only for the rows it paints
(uniform row heights: it measures one), and the names are one Python list.
"""
from __future__ import annotations

from PySide6.QtCore import QAbstractListModel, QModelIndex, Qt, Signal
from PySide6.QtWidgets import QAbstractItemView, QListView

# full enum names, looked up once: ``data`` runs for every row painted, and PySide6
# resolves a short name (``Qt.DisplayRole``) through a slow compatibility lookup
DISPLAY = Qt.ItemDataRole.DisplayRole
CHECK = Qt.ItemDataRole.CheckStateRole
TOOLTIP = Qt.ItemDataRole.ToolTipRole
CHECKED, UNCHECKED = Qt.CheckState.Checked, Qt.CheckState.Unchecked
FLAGS = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable | \
    Qt.ItemFlag.ItemIsUserCheckable


def _is_checked(value) -> bool:
    """A check state as a view or a caller passes it (Qt.CheckState or its int)."""
    return int(getattr(value, "value", value)) == CHECKED.value


class CheckListModel(QAbstractListModel):
    """Names with a tick each.  ``set_items`` replaces them, ``set_checked`` sets the
    ticks from code (no signal); a tick the user (or ``setData``) changes emits
    ``checked_changed`` with every ticked row, sorted."""

    checked_changed = Signal(list)

    def __init__(self, parent=None):
        super().__init__(parent)
        self.names: list[str] = []
        self._checked: set[int] = set()

    def set_items(self, names, checked=()) -> None:
        self.beginResetModel()
        self.names = list(names)
        self._checked = {int(i) for i in checked if 0 <= int(i) < len(self.names)}
        self.endResetModel()

    def set_checked(self, rows) -> None:
        """Tick exactly these rows (the others cleared); the view repaints, no signal."""
        new = {int(i) for i in rows if 0 <= int(i) < len(self.names)}
        changed, self._checked = new ^ self._checked, new
        if changed:     # one range over the rows that changed, not one signal each
            self.dataChanged.emit(self.index(min(changed)), self.index(max(changed)),
                                  [CHECK])

    def checked(self) -> list[int]:
        return sorted(self._checked)

    def is_checked(self, row: int) -> bool:
        return row in self._checked

    # -- QAbstractListModel ----------------------------------------------------------
    def rowCount(self, parent=QModelIndex()):
        return 0 if parent.isValid() else len(self.names)

    def data(self, index, role=DISPLAY):
        if not index.isValid():
            return None
        if role == DISPLAY or role == TOOLTIP:
            return self.names[index.row()]
        if role == CHECK:
            return CHECKED if index.row() in self._checked else UNCHECKED
        return None

    def flags(self, index):
        return FLAGS if index.isValid() else Qt.ItemFlag.NoItemFlags

    def setData(self, index, value, role=CHECK):
        if role != CHECK or not index.isValid():
            return False
        row, on = index.row(), _is_checked(value)
        if on == (row in self._checked):
            return True
        (self._checked.add if on else self._checked.discard)(row)
        self.dataChanged.emit(index, index, [CHECK])
        self.checked_changed.emit(self.checked())
        return True


def check_list_view(model: CheckListModel) -> QListView:
    """A view of the model that stays fast for any number of rows."""
    view = QListView()
    view.setModel(model)
    view.setUniformItemSizes(True)     # one row measured, not every one
    view.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
    return view
