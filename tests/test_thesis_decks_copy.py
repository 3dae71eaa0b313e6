"""The project's copy of the thesis decks (tests/thesis-decks) is ../shared's, byte for
byte: a clone alone runs the tests on the decks that were checked line by line."""
from __future__ import annotations

import pytest

from conftest import ROOT, TESTS_DECKS

SHARED_DECKS = ROOT.parent / "shared" / "thesis-decks"


def test_the_copy_holds_all_eleven_decks_and_their_notes():
    names = sorted(p.name for p in TESTS_DECKS.glob("*.dat"))
    assert len(names) == 11 and names[0].startswith("ex1a") and names[-1].startswith("ex8b")
    assert (TESTS_DECKS / "NOTES.md").is_file()


@pytest.mark.skipif(not SHARED_DECKS.is_dir(), reason="no ../shared beside this checkout")
def test_the_copy_is_the_shared_decks():
    shared = sorted(p.name for p in SHARED_DECKS.glob("*.dat")) + ["NOTES.md"]
    ours = sorted(p.name for p in TESTS_DECKS.glob("*.dat")) + ["NOTES.md"]
    assert ours == shared
    for name in shared:
        assert (TESTS_DECKS / name).read_bytes() == (SHARED_DECKS / name).read_bytes(), name
