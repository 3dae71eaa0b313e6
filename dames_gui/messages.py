"""What the user is told: errors as sentences that say what and where, never a
traceback; questions with a default answer.

``last_error`` keeps the latest error shown (title, text), so tests and the
headless screenshot run can check it without a blocking dialog.
"""
from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtWidgets import QMessageBox

from dames_core.errors import AnalysisFailure, Cancelled, DamesError, ModelError

last_error: tuple[str, str] | None = None
MAX_LINES = 25


def describe(exc: BaseException) -> str:
    """A DamesError already says what and where; anything else is named as a bug."""
    if isinstance(exc, ModelError):
        lines = [str(p) for p in exc.problems]
        more = len(lines) - MAX_LINES
        text = f"The model has {len(lines)} problem(s):\n" + "\n".join(lines[:MAX_LINES])
        return text + (f"\n... and {more} more (see the Problems panel)" if more > 0 else "")
    if isinstance(exc, (AnalysisFailure, Cancelled)):
        partial = getattr(exc, "partial", None)
        text = str(exc)
        if partial is not None and getattr(partial, "n", 0):
            text += f"\n\nThe results of the first {partial.n} step(s) are kept."
        return text
    if isinstance(exc, DamesError):
        return str(exc)
    if isinstance(exc, OSError):
        return f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc)
    return f"An unexpected error occurred ({type(exc).__name__}: {exc})."


def show_error(parent, title: str, exc_or_text) -> QMessageBox:
    """A non-blocking, window-modal message box."""
    global last_error
    text = exc_or_text if isinstance(exc_or_text, str) else describe(exc_or_text)
    last_error = (title, text)
    box = QMessageBox(QMessageBox.Warning, title, text, QMessageBox.Ok, parent)
    box.setAttribute(Qt.WA_DeleteOnClose)
    box.setWindowModality(Qt.WindowModal)
    box.open()
    return box


def ask(parent, title: str, text: str, buttons, default):
    """A blocking question; returns the QMessageBox.StandardButton chosen."""
    return QMessageBox.question(parent, title, text, buttons, default)
