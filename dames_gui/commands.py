"""One QUndoCommand per kind of edit.  Every change to the open model goes through
one of these, so every change can be undone; each tells the document what it
touched (``doc.touched(key)``) so views refresh just that part."""
from __future__ import annotations

import copy

from PySide6.QtGui import QUndoCommand

from . import records as rk

_CODE_MERGE_ID = 1001


class SetValue(QUndoCommand):
    """One table cell."""

    def __init__(self, doc, kind: rk.RecordKind, row: int, col: int, value):
        super().__init__(f"edit {kind.title.lower()} {kind.columns[col].name}")
        self.doc, self.kind, self.row, self.col = doc, kind, row, col
        self.new = value
        self.old = rk.get_value(doc.model, kind, row, col)

    def redo(self):
        rk.set_value(self.doc.model, self.kind, self.row, self.col, copy.copy(self.new))
        self.doc.touched(self.kind.key, self.row)

    def undo(self):
        rk.set_value(self.doc.model, self.kind, self.row, self.col, copy.copy(self.old))
        self.doc.touched(self.kind.key, self.row)


class InsertRow(QUndoCommand):
    def __init__(self, doc, kind: rk.RecordKind, row: int, record=None):
        super().__init__(f"add a row to {kind.title.lower()}")
        self.doc, self.kind, self.row = doc, kind, row
        self.record = record if record is not None else rk.new_record(doc.model, kind)

    def redo(self):
        rk.rows(self.doc.model, self.kind).insert(self.row, copy.deepcopy(self.record))
        self.doc.touched(self.kind.key)

    def undo(self):
        del rk.rows(self.doc.model, self.kind)[self.row]
        self.doc.touched(self.kind.key)


class RemoveRow(QUndoCommand):
    def __init__(self, doc, kind: rk.RecordKind, row: int):
        super().__init__(f"remove a row from {kind.title.lower()}")
        self.doc, self.kind, self.row = doc, kind, row
        self.record = copy.deepcopy(rk.rows(doc.model, kind)[row])

    def redo(self):
        del rk.rows(self.doc.model, self.kind)[self.row]
        self.doc.touched(self.kind.key)

    def undo(self):
        rk.rows(self.doc.model, self.kind).insert(self.row, copy.deepcopy(self.record))
        self.doc.touched(self.kind.key)


class MoveRow(QUndoCommand):
    """Swap a row with its neighbour (delta -1 up, +1 down)."""

    def __init__(self, doc, kind: rk.RecordKind, row: int, delta: int):
        super().__init__(f"move a row in {kind.title.lower()}")
        self.doc, self.kind, self.a, self.b = doc, kind, row, row + delta

    def _swap(self):
        recs = rk.rows(self.doc.model, self.kind)
        recs[self.a], recs[self.b] = recs[self.b], recs[self.a]
        self.doc.touched(self.kind.key)

    redo = _swap
    undo = _swap


class SetCode(QUndoCommand):
    """The text of one code section; consecutive edits of a section merge into one."""

    def __init__(self, doc, section: str, text: str):
        super().__init__(f"edit #{section}")
        self.doc, self.section = doc, section
        self.old, self.new = doc.model.code.get(section), text

    def id(self):
        return _CODE_MERGE_ID

    def mergeWith(self, other):
        if other.section != self.section:
            return False
        self.new = other.new
        return True

    def _set(self, text):
        setattr(self.doc.model.code, self.section, text)
        self.doc.touched("code")

    def redo(self):
        self._set(self.new)

    def undo(self):
        self._set(self.old)


class SetAttribute(QUndoCommand):
    """A field of a plain object of the model: a setting, or the title."""

    def __init__(self, doc, target: str, name: str, value):
        super().__init__(f"change {name}")
        self.doc, self.target, self.name, self.new = doc, target, name, value
        self.old = getattr(self._obj(), name)

    def _obj(self):
        return self.doc.model if self.target == "model" else getattr(self.doc.model,
                                                                      self.target)

    def redo(self):
        setattr(self._obj(), self.name, self.new)
        self.doc.touched(self.target)

    def undo(self):
        setattr(self._obj(), self.name, self.old)
        self.doc.touched(self.target)


class Detach(QUndoCommand):
    """Detach the records from the mechanism description they were built from: the
    records (and code sections) become the model's source, editable; undo attaches
    them again (the records are then those the description builds)."""

    def __init__(self, doc):
        super().__init__("detach the records from the mechanism description")
        self.doc = doc
        self.mechanism = doc.model.mechanism

    def redo(self):
        self.doc.model.mechanism = None
        self.doc.touched("mechanism")

    def undo(self):
        self.doc.model.mechanism = self.mechanism
        self.doc.touched("mechanism")
