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
MECHANISM_SUFFIXES = (".toml",)


def model_format(path) -> str:
    """'deck', 'project' or 'mechanism' by extension; anything else is a usage error."""
    suffix = Path(path).suffix.lower()
    if suffix in DECK_SUFFIXES:
        return "deck"
    if suffix in PROJECT_SUFFIXES:
        return "project"
    if suffix in MECHANISM_SUFFIXES:
        return "mechanism"
    raise UsageError(f"{path}: unknown model file extension '{suffix}' (use "
                     f"{', '.join(DECK_SUFFIXES + PROJECT_SUFFIXES + MECHANISM_SUFFIXES)})")


def read_model(path) -> Model:
    """Read a deck, a project or a mechanism file; errors are FileFormatError (or OSError
    for the file itself)."""
    kind = model_format(path)
    if kind == "mechanism":
        from ..mechanism import read_mechanism
        return read_mechanism(Path(path))
    read = read_deck if kind == "deck" else read_project
    return read(Path(path))


def write_model(model: Model, path) -> None:
    kind = model_format(path)
    if kind == "mechanism":
        raise UsageError(f"{path}: DAMES reads mechanism files but does not write them; "
                         f"write a project (.dames), which keeps the description")
    write = write_deck if kind == "deck" else write_project
    write(model, Path(path))


__all__ = ["read_model", "write_model", "model_format", "read_deck", "write_deck",
           "read_project", "write_project"]
