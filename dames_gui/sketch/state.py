"""The sketch's state: the mechanism description being drawn, and the document's model
rebuilt from it after every gesture (so runs, results, printing and the animation work
as for any model).

``Sketch.data`` is the source of truth while the document is a mechanism (or a new,
empty model); it is None when the document is a model of records (a deck, or a
detached mechanism), which the sketch does not draw.  A description that does not build
yet (a point on no link, a link still missing) leaves the document an empty model:
``problems`` says what to fix, and the drawing goes on.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field

from PySide6.QtCore import QObject, Signal

from dames_core.errors import DamesError
from dames_core.mechanism import MechanismFileError, model_of
from dames_core.mechanism.status import status
from dames_core.mechanism.pyslvs import explicit
from dames_core.model import Model

from . import edits
from .commands import EditSketch


@dataclass
class SketchStatus:
    """What the status line and the problems list show."""

    text: str
    ready: bool = False
    dof: int | None = None
    problems: list = field(default_factory=list)   # (key path tuple, message)


def describe(data: dict) -> SketchStatus:
    """The status of a description: the core's ``status(data)`` (degrees of freedom,
    drivers, whether it is ready, what to fix; it never raises)."""
    if not data.get("points"):
        return SketchStatus("empty: click to place a point", False)
    s = status(data)
    return SketchStatus(s.text, bool(s.ready), s.dof, list(s.problems))


class Sketch(QObject):
    """The description of the document's mechanism, edited one undo step a gesture."""

    changed = Signal()          # data replaced (a gesture, undo, redo, another file)
    message = Signal(str)       # a gesture refused, or what it did
    opened = Signal()           # the document is another model (not a gesture's)

    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.doc = doc
        self.data: dict | None = None
        self.status = SketchStatus("")
        self.build_error = None
        self._applying = False
        doc.reset.connect(self._from_document)
        doc.changed.connect(self._document_changed)
        self._from_document()

    # -- the document --------------------------------------------------------------
    @property
    def is_mechanism(self) -> bool:
        return self.data is not None

    def _from_document(self):
        """Another model was opened (or File > New): draw its description, or nothing
        for a model of records; an empty new model is an empty sketch."""
        if self._applying:
            return
        m = self.doc.model
        if m.mechanism is not None:   # (a Pyslvs expression drawn as its points)
            self.data = explicit(m.mechanism.data)
        elif not m.elements and not m.joints:
            self.data = edits.empty(m.settings.units)
        else:
            self.data = None
        self._restatus(m if m.mechanism is not None else None, None)
        self.changed.emit()
        self.opened.emit()

    def _document_changed(self, key, _row):
        # the records detached from the description: the sketch no longer draws them
        if key == "mechanism" and not self._applying and self.doc.model.mechanism is None \
                and self.doc.model.elements:
            self.data = None
            self.changed.emit()

    def _restatus(self, model, error):
        self.build_error = error
        self.status = describe(self.data) if self.data is not None else \
            SketchStatus("this model is records (a deck or a detached mechanism): "
                         "edit it in the numerical data editor")

    def apply(self, data: dict) -> None:
        """Make ``data`` the description and rebuild the document's model from it (the
        commands call this; use :meth:`edit` for a gesture)."""
        self.data = data
        old = self.doc.model
        try:
            model, error = model_of(copy.deepcopy(data)), None
        except (MechanismFileError, DamesError) as exc:
            model, error = None, exc
        except Exception as exc:  # noqa: BLE001 - a builder bug must not kill the editor
            model, error = None, DamesError(f"the builder failed ({type(exc).__name__}: "
                                            f"{exc})")
        built = model
        if model is None:
            model = Model()
            model.title = str(data.get("title", ""))
            if data.get("units") in ("SI", "IPS"):
                model.settings.units = data["units"]
        model.source = old.source
        self._restatus(built, error)
        self._applying = True
        try:
            self.doc.model = model
            self.doc.assembly = None       # another topology: the next check prepares it
            self.doc.touched("mechanism")
            self.doc.reset.emit()          # every view shows the new model
        finally:
            self._applying = False
        self.changed.emit()

    # -- gestures --------------------------------------------------------------------
    def edit(self, text: str, change, *args):
        """One gesture: ``change(data, *args)`` on a copy of the description, pushed
        as one undo step.  An EditError becomes a ``message`` and changes nothing.
        Returns what ``change`` returned (None when refused)."""
        if self.data is None:
            self.message.emit("this model is records, not a drawn mechanism")
            return None
        after = copy.deepcopy(self.data)
        try:
            result = change(after, *args)
        except edits.EditError as exc:
            self.message.emit(str(exc))
            return None
        self.commit(text, after)
        return result

    def commit(self, text: str, after: dict) -> None:
        """Push the step from the current description to ``after`` (a drag's end)."""
        if after == self.data:
            return
        self.doc.push(EditSketch(self, text, self.data, after))
        self.message.emit(text)
