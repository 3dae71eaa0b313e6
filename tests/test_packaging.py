"""What a wheel needs at run time is package data, found with importlib.resources: the
toolbar icons (dames_gui/resources/icons) and the examples (dames_core/examples, a link
to the top-level examples/ the README's commands use).  The wheel itself is built,
installed outside the tree and opened in dames-gui by .ci/wheel (issue 20)."""
from __future__ import annotations

import fnmatch
from importlib.resources import files
from pathlib import Path

import pytest

from dames_gui.testing import fresh_settings, main_window, make_window  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
tomllib = pytest.importorskip("tomllib")


def _package_data() -> dict:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]["package-data"]


def _covered(package: str, folder: Path) -> list[str]:
    """The files of ``folder`` the package-data globs of ``package`` leave out."""
    globs = _package_data().get(package, [])
    return [p.name for p in folder.iterdir()
            if p.is_file() and not any(fnmatch.fnmatch(p.name, g) for g in globs)]


def test_every_example_and_icon_is_package_data():
    assert _covered("dames_core.examples", ROOT / "examples") == []
    assert _covered("dames_gui.resources.icons", ROOT / "dames_gui" / "resources" /
                    "icons") == []


def test_the_examples_of_the_package_are_those_of_the_readme():
    packaged = Path(str(files("dames_core") / "examples"))
    assert packaged.resolve() == (ROOT / "examples").resolve()
    from dames_gui.project_actions import shipped_examples
    names = [p.name for p in shipped_examples()]
    assert names == sorted(p.name for p in (ROOT / "examples").iterdir()
                           if p.suffix in (".dames", ".dat", ".toml"))
    assert "fourbar.dames" in names and "portal-frame.dat" in names


def test_the_toolbar_and_the_examples_menu_are_filled(main_window):
    from dames_gui.main_window import ICONS
    assert ICONS == Path(str(files("dames_gui") / "resources" / "icons"))
    actions = main_window.toolbar.actions()
    assert len(actions) == 7
    assert [a.text() for a in actions if a.icon().pixmap(32, 32).isNull()] == []
    menu = [a.text() for a in main_window.examples_menu.actions()]
    assert "fourbar.dames" in menu and "(no examples installed)" not in menu
