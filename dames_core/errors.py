"""The errors a user can meet.  Every one says what went wrong and where.

Only these types leave the core: the CLI maps them to exit codes, the GUI to
message boxes.  ``docs/errors.md`` catalogues every message.
"""
from __future__ import annotations

from dataclasses import dataclass


class DamesError(Exception):
    """Base of every error the core raises on purpose."""

    exit_code = 3

    def __init__(self, message: str, *, location: str | None = None):
        self.message = message
        self.location = location
        super().__init__(f"{location}: {message}" if location else message)


class UsageError(DamesError):
    """The command line or API call itself is wrong (exit code 2)."""

    exit_code = 2


class FileFormatError(DamesError):
    """A deck or project file cannot be read.

    ``line``/``column`` are 1-based positions in the file; ``record`` and
    ``field`` name the thesis record and field (e.g. ``element 3``, ``N4``).
    """

    exit_code = 1

    def __init__(self, message: str, *, path: str | None = None, line: int | None = None,
                 column: int | None = None, record: str | None = None,
                 field: str | None = None):
        self.path, self.line, self.column = path, line, column
        self.record, self.field = record, field
        parts = []
        if path:
            parts.append(str(path))
        if line is not None:
            parts.append(f"line {line}" + (f", col {column}" if column is not None else ""))
        where = ", ".join(parts)
        what = ", ".join(p for p in (record, f"field {field}" if field else None) if p)
        location = ": ".join(p for p in (where, what) if p) or None
        super().__init__(message, location=location)


class LanguageError(DamesError):
    """A code section (#uscons, #usload, #drive) is wrong, at compile or run time."""

    exit_code = 1

    def __init__(self, message: str, *, section: str | None = None, line: int | None = None,
                 column: int | None = None):
        self.section, self.line, self.column = section, line, column
        loc = None
        if section:
            loc = f"#{section.lstrip('#')}"
            if line is not None:
                loc += f", line {line}" + (f", col {column}" if column is not None else "")
        super().__init__(message, location=loc)


class EvaluationError(LanguageError):
    """A code section failed while running (division by zero, domain, endless goto...).

    Raised during an analysis; it is also an AnalysisFailure for exit codes.
    """

    exit_code = 3


@dataclass
class Problem:
    """One validation problem: where it is and a sentence a user understands.

    The place is structured, never text to parse: the record kind and number and the
    thesis field; for a code section its ``section`` and the ``line`` and ``column`` in
    it; for a record of a model read from a deck, ``line`` and ``column`` of that field
    in the deck (``section`` None)."""

    record: str            # 'characteristic', 'element', 'loop', 'joint', 'variable mass',
                           # 'primary', 'estimates', 'code'
    number: int | None     # the record's number (element 3 -> 3), None for singletons
    field: str | None      # thesis field name ('nii', 'N4', 'ivl', ...) or None
    message: str
    severity: str = "error"  # 'error' or 'warning'
    section: str | None = None   # 'uscons', 'usload' or 'drive' for a code problem
    line: int | None = None      # 1-based: in the section, or in the deck
    column: int | None = None    # 1-based, with line

    def where(self) -> str:
        if self.section is not None:
            s = f"#{self.section}"
            if self.line is not None:
                s += f" line {self.line}" + (f", col {self.column}"
                                             if self.column is not None else "")
            return s
        if self.record == "mechanism":    # a mechanism file's key: links.crank.mass
            return self.field or "mechanism"
        s = self.record + (f" {self.number}" if self.number is not None else "")
        if self.field:
            s += f", field {self.field}"
        return s

    def __str__(self) -> str:
        return f"{self.severity}: {self.where()}: {self.message}"


class ModelError(DamesError):
    """The model is inconsistent; ``problems`` lists every problem found."""

    exit_code = 1

    def __init__(self, problems: list[Problem]):
        self.problems = list(problems)
        n = len([p for p in self.problems if p.severity == "error"])
        text = "\n".join(str(p) for p in self.problems)
        super().__init__(f"the model has {n} problem(s):\n{text}")


class AnalysisFailure(DamesError):
    """An analysis could not go on (no convergence, singular position, ...).

    ``time`` is the time (or iteration for kd = 3) where it failed;
    ``partial`` holds the Results computed up to that point, if any.
    """

    exit_code = 3

    def __init__(self, message: str, *, time: float | None = None, partial=None,
                 details: dict | None = None):
        self.time = time
        self.partial = partial
        self.details = details or {}
        loc = f"t = {time:.6g}" if time is not None else None
        super().__init__(message, location=loc)


class NotImplementedAnalysis(DamesError):
    """The analysis kind exists in the thesis but is not built yet."""

    exit_code = 3


class Cancelled(DamesError):
    """The user stopped the run; ``partial`` holds what was computed."""

    exit_code = 3

    def __init__(self, message: str = "the run was cancelled", *, partial=None):
        self.partial = partial
        super().__init__(message)


__all__ = [
    "DamesError", "UsageError", "FileFormatError", "LanguageError", "EvaluationError",
    "Problem", "ModelError", "AnalysisFailure", "NotImplementedAnalysis", "Cancelled",
]
