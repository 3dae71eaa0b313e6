"""The live list of the model's problems: validation problems and code errors.
Activating one asks the window to show the cell or the code line it is about."""
from __future__ import annotations

from PySide6.QtCore import QSize, Qt, Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import QListWidget, QListWidgetItem


class ProblemsPanel(QListWidget):
    chosen = Signal(object)   # a Problem or a LanguageError

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.setObjectName("problems")
        self.itemActivated.connect(self._chosen)
        self.itemClicked.connect(self._chosen)
        doc.problems_changed.connect(self.refresh)
        self.refresh()

    def sizeHint(self):
        return QSize(400, 100)   # a few lines: the editors need the room

    def refresh(self):
        self.clear()
        for p in self.doc.problems:
            self._add(f"{p.severity}: {p.where()}: {p.message}", p, p.severity)
        for e in self.doc.code_errors:
            self._add(f"error: {e.location or 'code'}: {e.message}", e, "error")
        if self.count() == 0:
            item = QListWidgetItem("No problems found.")
            item.setFlags(Qt.ItemIsEnabled)
            self.addItem(item)

    def _add(self, text, obj, severity):
        item = QListWidgetItem(text)
        item.setData(Qt.UserRole, obj)
        item.setForeground(QColor(170, 0, 0) if severity == "error" else QColor(150, 100, 0))
        item.setToolTip(text)
        self.addItem(item)

    def _chosen(self, item):
        obj = item.data(Qt.UserRole)
        if obj is not None:
            self.chosen.emit(obj)
