"""The sketch's one undo command: a gesture replaces the mechanism description by a
new one.  It keeps deep copies of the dict before and after, so undo and redo give
back exactly the drawing that was (no edit is re-done by replaying a gesture)."""
from __future__ import annotations

import copy

from PySide6.QtGui import QUndoCommand


class EditSketch(QUndoCommand):
    """Replace ``sketch.data`` by ``after`` (text: the gesture, 'add link L1')."""

    def __init__(self, sketch, text: str, before: dict, after: dict):
        super().__init__(text)
        self.sketch = sketch
        self.before, self.after = copy.deepcopy(before), copy.deepcopy(after)

    def redo(self):
        self.sketch.apply(copy.deepcopy(self.after))

    def undo(self):
        self.sketch.apply(copy.deepcopy(self.before))
