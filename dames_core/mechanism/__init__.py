"""The mechanism builder: a mechanism described by its points, links and joints
(a ``*.toml`` mechanism file, or the Pyslvs/PMKS expression), from which DAMES derives
the thesis's model (docs/mechanism.md).

``description`` reads and checks the file, ``pyslvs`` reads the expression, ``build``
derives the records, ``code`` the code sections, ``annotate`` names a run's results.
"""
from __future__ import annotations

from pathlib import Path

from .build import DriverLoad, Mechanism, build
from .description import Description, MechanismFileError, parse_toml, read_description


def model_of(data: dict, lines: dict | None = None, path: str | None = None):
    """The Model built from a mechanism description's plain data."""
    return build(read_description(data, lines, path), path)


def read_mechanism(path):
    """Read a mechanism file (``*.toml``) and build its model."""
    path = Path(path)
    raw = path.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        from ..errors import FileFormatError
        raise FileFormatError(f"the file is not UTF-8 text ({exc.reason} at byte "
                              f"{exc.start})", path=str(path)) from None
    data, lines = parse_toml(text, str(path))
    model = model_of(data, lines, str(path))
    model.source = str(path)
    return model


def parse_mechanism(text: str, path: str | None = None):
    """The Model of a mechanism file's text."""
    data, lines = parse_toml(text, path)
    return model_of(data, lines, path)


__all__ = ["read_mechanism", "parse_mechanism", "model_of", "build", "read_description",
           "Description", "Mechanism", "DriverLoad", "MechanismFileError"]
