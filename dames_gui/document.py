"""The open project: the model, its undo stack, its problems, its file and its
last results.  Windows mirror it; they change it only through ``push(command)``.

The check runs debounced after each change (live, as the user types): the core's
``prepare(model)`` for the first check of a model (and after one that found an
error), ``assembly.with_values(model)`` for the next ones, so a value edit checks only
the values and keeps the topology's parts (``Document.assembly``: the last check's
Assembly, None while the model has errors); ``check_model_code(model)`` gives the
code's compile errors for the expression editor's marks.  A recovery copy is
written on a timer while there are unsaved changes, and removed on a clean save
or close, so one left behind means the program did not end normally.
"""
from __future__ import annotations

import json
import uuid
from pathlib import Path

from PySide6.QtCore import QObject, QSettings, QTimer, Signal
from PySide6.QtGui import QUndoStack

from dames_core import api
from dames_core.assembly import Assembly, prepare
from dames_core.errors import DamesError, LanguageError, Problem
from dames_core.lang import check_model_code
from dames_core.model import Model

VALIDATE_DELAY_MS = 250
AUTOSAVE_INTERVAL_MS = 60_000


def recovery_dir() -> Path:
    """Beside the settings file, so a test's private settings get private recovery."""
    return Path(QSettings().fileName()).parent / "recovery"


def pending_recoveries() -> list[tuple[Path, str | None]]:
    """Recovery files left by a run that did not end normally: (file, original path)."""
    found = []
    for f in sorted(recovery_dir().glob("*.dames")):
        meta = f.with_suffix(".json")
        original = None
        if meta.exists():
            try:
                original = json.loads(meta.read_text()).get("path")
            except (OSError, ValueError):
                original = None
        found.append((f, original))
    return found


def discard_recovery(path: Path) -> None:
    for p in (path, path.with_suffix(".json")):
        p.unlink(missing_ok=True)


class Document(QObject):
    changed = Signal(str, int)      # what changed: a record kind key, 'code', ...; row or -1
    reset = Signal()                # a whole new model
    problems_changed = Signal()
    state_changed = Signal()        # path or unsaved mark
    results_changed = Signal()

    def __init__(self, model: Model | None = None, parent=None):
        super().__init__(parent)
        self.model = model or Model()
        self.path: Path | None = None
        self.results = None
        self.problems: list[Problem] = []
        self.code_errors: list[LanguageError] = []
        #: the last check's Assembly (the one a run of the model starts from); None
        #: while the model has errors, or before its first check
        self.assembly: Assembly | None = None
        self._unchecked = True      # a change the last check has not seen
        self.undo_stack = QUndoStack(self)
        self.undo_stack.cleanChanged.connect(self.state_changed)
        self._validate_timer = QTimer(self, singleShot=True, interval=VALIDATE_DELAY_MS)
        self._validate_timer.timeout.connect(self.validate)
        self._autosave_timer = QTimer(self, interval=AUTOSAVE_INTERVAL_MS)
        self._autosave_timer.timeout.connect(self.autosave_now)
        self._token = uuid.uuid4().hex[:12]   # one recovery file per open document

    # -- state -------------------------------------------------------------------
    @property
    def dirty(self) -> bool:
        return not self.undo_stack.isClean()

    @property
    def name(self) -> str:
        if self.path:
            return self.path.name
        if self.model.source:      # an imported deck or mechanism file: not saved as a project yet
            kind = "mechanism file" if self.model.mechanism is not None else "deck"
            return f"{Path(self.model.source).name} ({kind})"
        return "untitled"

    def push(self, command) -> None:
        self.undo_stack.push(command)

    def touched(self, key: str, row: int = -1) -> None:
        """Called by the commands after they change the model."""
        self._unchecked = True
        self.changed.emit(key, row)
        self._validate_timer.start()
        if not self._autosave_timer.isActive():
            self._autosave_timer.start()

    def set_model(self, model: Model, path: Path | None) -> None:
        self.model = model
        self.assembly = None        # another model: its first check prepares it
        self._unchecked = True
        self.path = Path(path) if path else None
        self.results = None
        self.undo_stack.clear()
        self.undo_stack.setClean()
        self.reset.emit()
        self.state_changed.emit()
        self.results_changed.emit()
        self.validate()

    # -- files -------------------------------------------------------------------
    def open(self, path) -> None:
        """Load a project or a deck (the core decides by the extension)."""
        model = api.load(path)
        path = Path(path)
        self.set_model(model, path if path.suffix.lower() == ".dames" else None)
        if self.path is None:
            self.model.source = str(path)

    def save(self, path=None) -> None:
        """Save as a project (atomic, by the core); a deck path exports instead."""
        target = Path(path) if path else self.path
        if target is None:
            raise DamesError("the project has no file name yet: use Save As")
        if target.suffix.lower() != ".dames":
            target = target.with_suffix(".dames")
        api.save(self.model, target)
        self.path = target
        self.undo_stack.setClean()
        self.remove_recovery()
        self.state_changed.emit()

    def export_deck(self, path) -> None:
        api.save(self.model, Path(path))

    def set_results(self, results) -> None:
        self.results = results
        self.results_changed.emit()

    # -- validation --------------------------------------------------------------
    def validate(self) -> None:
        """Every problem of the model and its code, at once (see the module doc)."""
        self._validate_timer.stop()
        self._unchecked = False
        base = self.assembly
        check = prepare if base is None else base.with_values
        problems, self.assembly = _run_check(
            check, self.model, lambda msg: ([Problem("model", None, None, msg)], None))
        problems = list(problems)
        self.code_errors = list(_run_check(check_model_code, self.model,
                                           lambda msg: [LanguageError(msg)]))
        # the compile errors are listed (and marked in the expression editor) as the
        # code check's LanguageErrors; prepare repeats them as Problems: listed once
        if self.code_errors:
            problems = [p for p in problems
                        if not (p.record == "code" and p.severity == "error")]
        self.problems = problems
        self.problems_changed.emit()

    def current_assembly(self) -> Assembly | None:
        """The Assembly of the model as it is now: None while it has errors, or when a
        change is waiting for its check (nothing is checked here)."""
        return None if self._unchecked else self.assembly

    def checked(self) -> tuple[list, Assembly | None]:
        """The check of the model as it is now (one waiting runs first): (its errors and
        warnings, code errors last; its Assembly, or None when there is an error)."""
        if self._unchecked:
            self.validate()
        return self.problems + self.code_errors, self.assembly

    # -- recovery ----------------------------------------------------------------
    @property
    def recovery_path(self) -> Path:
        return recovery_dir() / f"recovery-{self._token}.dames"

    def autosave_now(self) -> Path | None:
        """Write the recovery copy if there are unsaved changes."""
        if not self.dirty:
            return None
        target = self.recovery_path
        target.parent.mkdir(parents=True, exist_ok=True)
        api.save(self.model, target)
        target.with_suffix(".json").write_text(
            json.dumps({"path": str(self.path) if self.path else None}))
        return target

    def remove_recovery(self) -> None:
        discard_recovery(self.recovery_path)

    def recover_from(self, recovery: Path, original: str | None) -> None:
        """Load a recovery copy as unsaved changes to its original file."""
        model = api.load(recovery)
        model.source = original       # not the recovery file: that is going away
        self.set_model(model, Path(original) if original else None)
        discard_recovery(recovery)
        self.undo_stack.resetClean()   # nothing on disk holds these changes
        self.state_changed.emit()

    def shutdown(self) -> None:
        """Stop the timers (the window is closing)."""
        self._validate_timer.stop()
        self._autosave_timer.stop()


def _run_check(check, model: Model, wrap):
    """Call a core checker: what it returns, or ``wrap(message)`` when it fails (its
    failure is a problem too, never a crash of the editor)."""
    try:
        return check(model)
    except DamesError as exc:
        return wrap(str(exc))
    except Exception as exc:  # noqa: BLE001 - a checker bug must not kill the editor
        return wrap(f"the checker failed ({type(exc).__name__}: {exc})")
