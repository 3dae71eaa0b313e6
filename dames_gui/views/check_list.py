"""A list of names to tick, for any number of entries: a Qt list model with check states
shown in a one-column ``QTableView`` dressed as a list (:func:`list_table`), not one
widget item per entry.

A model of 10^5 freedoms lists 10^5 curves (and its extras 10^6 columns): the names
are one Python list, and the view asks only for the rows it paints.  A table, not a
``QListView``: that one lays out every row (calling the model twice a row) at each
reset, 12 s for 4 * 10^5 rows here, where the table's fixed row heights take 0.05 s.
"""
from __future__ import annotations

from PySide6.QtCore import QAbstractListModel, QModelIndex, Qt, Signal
from PySide6.QtWidgets import QAbstractItemView, QHeaderView, QTableView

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


def list_table(view: QTableView, model) -> QTableView:
    """Dress a table view of a list model (one column) as a list: no headers or grid,
    the column as wide as the view, one fixed row height, whole rows selected."""
    view.setModel(model)
    view.horizontalHeader().hide()
    view.horizontalHeader().setStretchLastSection(True)
    rows = view.verticalHeader()
    rows.hide()
    rows.setSectionResizeMode(QHeaderView.ResizeMode.Fixed)
    rows.setDefaultSectionSize(view.fontMetrics().height() + 6)
    view.setShowGrid(False)
    view.setWordWrap(False)
    view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
    view.setSelectionMode(QAbstractItemView.SelectionMode.SingleSelection)
    view.setHorizontalScrollBarPolicy(Qt.ScrollBarPolicy.ScrollBarAlwaysOff)
    return view


def check_list_view(model: CheckListModel) -> QTableView:
    """A view of the model that stays fast for any number of rows."""
    return list_table(QTableView(), model)
