"""Atomic saves: a failed write leaves the old file as it was and no temporary file."""
from __future__ import annotations

import os
import stat

import numpy as np
import pytest

from dames_core.io import atomic, read_model, write_model
from dames_core.io import deck as deck_module
from dames_core.io.atomic import atomic_open, atomic_write_text
from dames_core.io.results_files import read_npz, write_npz
from dames_core.results import ResultsBuilder


def test_replaces_content_and_keeps_the_mode(tmp_path):
    target = tmp_path / "a.txt"
    atomic_write_text(target, "one\n")
    assert stat.S_IMODE(target.stat().st_mode) == 0o644   # not mkstemp's 0600
    os.chmod(target, 0o640)
    atomic_write_text(target, "two\n")
    assert target.read_text() == "two\n"
    assert stat.S_IMODE(target.stat().st_mode) == 0o640
    assert os.listdir(tmp_path) == ["a.txt"]


def test_deck_writer_failing_midway_keeps_the_old_deck(tmp_path, monkeypatch, deck):
    target = tmp_path / "model.dat"
    write_model(read_model(deck("ex1a")), target)
    before = target.read_bytes()
    seen = []

    def broken_lines(model):
        yield "1 0 1 2"
        seen.append("half written")
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(deck_module, "deck_lines", broken_lines)
    with pytest.raises(RuntimeError, match="disk on fire"):
        write_model(read_model(target), target)
    assert seen == ["half written"]                 # it did fail midway
    assert target.read_bytes() == before
    assert os.listdir(tmp_path) == ["model.dat"]


@pytest.mark.parametrize("name", ["model.dames", "model.dat"])
def test_failing_replace_keeps_the_old_file(tmp_path, monkeypatch, deck, name):
    target = tmp_path / name
    write_model(read_model(deck("ex1a")), target)
    before = target.read_bytes()
    other = read_model(deck("ex7"))

    def refuse(src, dst):
        raise PermissionError(13, "Permission denied", str(dst))

    monkeypatch.setattr(atomic.os, "replace", refuse)
    with pytest.raises(PermissionError):
        write_model(other, target)
    assert target.read_bytes() == before
    assert os.listdir(tmp_path) == [name]


def test_npz_writer_failing_midway_keeps_the_old_archive(tmp_path, monkeypatch):
    b = ResultsBuilder("kinematic", 2, 1, 0, 0, 0)
    b.add(0.0, q=[1.0])
    target = write_npz(b.build(), tmp_path / "r.npz")
    before = target.read_bytes()

    def broken_savez(f, **arrays):
        f.write(b"PK\x03\x04 partial")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", broken_savez)
    with pytest.raises(OSError, match="No space"):
        write_npz(b.build(), target)
    assert target.read_bytes() == before and read_npz(target).q.tolist() == [[1.0]]
    assert os.listdir(tmp_path) == ["r.npz"]


def test_interrupt_inside_the_block_removes_the_temp_file(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        with atomic_open(tmp_path / "x.txt") as f:
            f.write("partial")
            raise KeyboardInterrupt
    assert os.listdir(tmp_path) == []
