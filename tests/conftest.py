"""Shared fixtures: the thesis decks, the shipped examples, fresh Qt settings."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("QT_QPA_PLATFORM", "offscreen")

#: the helper modules the tests import (models, assertions, GUI support: not test modules)
#: get pytest's assertion messages too, as when they lived in test modules
pytest.register_assert_rewrite("checks", "gui_support", "models")

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


#: the project's copy of the thesis decks (../shared/thesis-decks, checked line by line),
#: so that a clone alone passes the tests; test_thesis_decks_copy keeps them equal
TESTS_DECKS = ROOT / "tests" / "thesis-decks"


def _find_shared() -> Path:
    for base in (ROOT.parent / "shared", ROOT / "shared"):
        if (base / "thesis-decks").is_dir():
            return base
    return ROOT.parent / "shared"


SHARED = _find_shared()
THESIS_DECKS = SHARED / "thesis-decks" if (SHARED / "thesis-decks").is_dir() else TESTS_DECKS


def thesis_deck(name: str) -> Path:
    """Path of a thesis deck by its stem prefix, e.g. 'ex5' -> ex5-3r-...dat."""
    hits = sorted(THESIS_DECKS.glob(f"{name}*.dat"))
    if not hits:
        pytest.skip(f"thesis deck {name} not found under {THESIS_DECKS}")
    return hits[0]


@pytest.fixture
def deck():
    return thesis_deck
