"""The sketch's templates (File > New from template): named mechanism files.

Each template is a shipped example (``dames_core/examples``, the package-data link to
``examples/``; one home per mechanism): :func:`templates` names their paths,
:func:`template_data` reads one as the sketch edits it, a Pyslvs expression written
out as points, ground, links and sliders.
"""
from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from . import pyslvs

#: template name -> the example file it is, in the menu's order
TEMPLATES = {
    "four-bar": "fourbar.toml",
    "slider-crank": "slider-crank.toml",
    "quick return": "quick-return.toml",
    "Jansen leg": "jansen-leg.toml",
    "double pendulum": "ex2-double-pendulum.toml",
    "two-link arm": "robot-arm-2link.toml",
    "portal frame": "portal-frame.toml",
}


def templates() -> dict:
    """Template name -> path of its mechanism file (``*.toml``)."""
    root = Path(str(files("dames_core") / "examples"))
    return {name: root / file for name, file in TEMPLATES.items()}


def template_data(name: str) -> dict:
    """The plain data of template ``name`` (a new dict each call), with a ``pyslvs``
    expression replaced by the points, ground, links and sliders it describes (links
    keep the file's own keys, masses ...)."""
    from .description import parse_toml
    paths = templates()
    if name not in paths:
        raise KeyError(f"no template '{name}'; the templates: {', '.join(paths)}")
    data, _ = parse_toml(paths[name].read_text(encoding="utf-8"), str(paths[name]))
    return pyslvs.explicit(data)
