"""Model files: the thesis's deck (``.dat``) and the native project (``.dames``).

``read_model(path)`` / ``write_model(model, path)`` choose the format by the
file's extension; every write is atomic (see :mod:`.atomic`).
"""
from __future__ import annotations

from pathlib import Path

from ..errors import UsageError
from ..model import Model
from .deck import read_deck, write_deck
from .project import read_project, write_project

DECK_SUFFIXES = (".dat",)
PROJECT_SUFFIXES = (".dames",)


def model_format(path) -> str:
    """'deck' or 'project' by extension; anything else is a usage error."""
    suffix = Path(path).suffix.lower()
    if suffix in DECK_SUFFIXES:
        return "deck"
    if suffix in PROJECT_SUFFIXES:
        return "project"
    raise UsageError(f"{path}: unknown model file extension '{suffix}' (use "
                     f"{', '.join(DECK_SUFFIXES + PROJECT_SUFFIXES)})")


def read_model(path) -> Model:
    """Read a deck or a project; errors are FileFormatError (or OSError for the file itself)."""
    read = read_deck if model_format(path) == "deck" else read_project
    return read(Path(path))


def write_model(model: Model, path) -> None:
    write = write_deck if model_format(path) == "deck" else write_project
    write(model, Path(path))


__all__ = ["read_model", "write_model", "model_format", "read_deck", "write_deck",
           "read_project", "write_project"]
