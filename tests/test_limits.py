"""Limits: absurd sizes are refused before anything is allocated, files from a newer
DAMES or damaged ones are refused with the reason and left untouched, and Ctrl+C stops
a `dames run` within a second, keeping what was computed."""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import pty
import select
import signal
import struct
import subprocess
import sys
import termios
import time
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_core.errors import FileFormatError, ModelError
from dames_core.io.results_files import read_npz
from dames_core.validate import validate

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PORTAL = EXAMPLES / "portal-frame.dat"


def _digest(path: Path) -> tuple:
    st = path.stat()
    return hashlib.sha256(path.read_bytes()).hexdigest(), st.st_mtime_ns, st.st_size


@pytest.mark.parametrize("field, value", [("nel", 10**9), ("nj", 10**7), ("nl", 2**63),
                                          ("nco", 10**12), ("npc", 10**6 + 1)])
def test_an_absurd_count_in_a_deck_is_refused_before_allocation(tmp_path, field, value):
    lines = PORTAL.read_text().split("\n")
    i = next(k for k, ln in enumerate(lines) if ln and not ln.startswith(";"))
    words = lines[i].split()
    words[["nel", "nl", "nco", "nj", "dt", "tt", "kd", "ntf", "gr", "el", "nvm",
           "npc"].index(field)] = str(value)
    lines[i] = " ".join(words)
    deck = tmp_path / "huge.dat"
    deck.write_text("\n".join(lines))
    tracemalloc.start()
    try:
        with pytest.raises(FileFormatError) as info:
            api.load(deck)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    e = info.value
    assert e.line == i + 1 and e.field == field and e.record == "characteristic record"
    assert "more than DAMES can hold" in e.message or "more than nco" in e.message
    assert peak < 5 * 1024**2


def test_an_absurd_count_in_a_project_is_a_problem_not_an_allocation(tmp_path):
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.nel = 10**12
    problems = [p for p in validate(m) if p.severity == "error"]
    assert any(p.field == "nel" and "10000000000" in p.message for p in problems)
    with pytest.raises(ModelError):
        api.run(m)


def test_an_absurd_freedom_number_is_checked_in_no_time(tmp_path):
    # the restrained number is the largest freedom number: 10^9 of them must not be listed
    m = api.load(PORTAL)
    m.elements[0].N = (10**9,) + tuple(m.elements[0].N[1:])
    validate(api.load(PORTAL))      # warm (imports)
    tracemalloc.start()
    start = time.perf_counter()
    try:
        problems = validate(m)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert time.perf_counter() - start < 1.0 and peak < 5 * 1024**2
    unused = next(p for p in problems if "used by no elastic element" in p.message)
    assert "999999981 more" in unused.message   # 10^9 - 1 below it, 8 of them used


def test_a_time_history_too_long_to_hold_is_refused_before_the_grid(tmp_path):
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.dt = 1e-12
    m.char.tt = 1e6            # 10^18 steps: the time grid alone would be 8 EB
    with pytest.raises(ModelError) as info:
        api.run(m)
    p = info.value.problems[0]
    assert (p.record, p.field) == ("characteristic", "dt") and "1e+18 time steps" in p.message
    path = tmp_path / "long.dames"
    api.save(m, path)
    assert dames(["run", str(path), "--quiet"]) == 1


def test_a_project_from_a_newer_dames_is_refused_with_that_reason(tmp_path, capsys):
    path = tmp_path / "future.dames"
    data = json.loads((EXAMPLES / "fourbar.dames").read_text())
    data["format_version"] = 2
    path.write_text(json.dumps(data))
    before = _digest(path)
    with pytest.raises(FileFormatError) as info:
        api.load(path)
    assert info.value.record == "format_version"
    assert "written by a newer DAMES (format_version 2)" in info.value.message
    assert dames(["run", str(path), "--quiet"]) == 1
    assert "newer DAMES" in capsys.readouterr().err
    assert _digest(path) == before


@pytest.mark.parametrize("damage", ["truncated", "garbled", "bad value", "binary"])
def test_a_corrupted_project_is_refused_with_its_place_and_left_untouched(tmp_path, capsys,
                                                                         damage):
    text = (EXAMPLES / "fourbar.dames").read_text()
    cut = text.index('"elements"') + 40
    bad = {"truncated": text[:cut],
           "garbled": text[:cut] + "}}]]" + text[cut:],
           "bad value": text.replace('"nel": 5', '"nel": "five"'),
           "binary": text[:cut] + "\x00\x01\x02" + text[cut:]}[damage]
    path = tmp_path / "broken.dames"
    path.write_bytes(bad.encode("utf-8") if damage != "binary" else
                     bad.encode("utf-8")[:cut] + b"\xff\xfe" + bad.encode("utf-8")[cut:])
    before = _digest(path)
    with pytest.raises(FileFormatError) as info:
        api.load(path)
    e = info.value
    assert e.path == str(path) and (e.line is not None or e.record is not None)
    if damage in ("truncated", "binary"):    # no JSON path to name: the line and column
        assert e.line == bad[:cut].count("\n") + 1 and e.column
    for argv in (["check", str(path)], ["run", str(path), "--quiet"],
                 ["convert", str(path), str(tmp_path / "out.dat")]):
        assert dames(argv) == 1
        err = capsys.readouterr().err
        assert f"dames: error: {e}" in err
    assert _digest(path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken.dames"]


def test_ctrl_c_stops_a_run_within_a_second_and_keeps_partial_results(tmp_path):
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.dt = 2e-6              # 5 10^5 steps: a few seconds (batched kinematics)
    path = tmp_path / "long.dames"
    api.save(m, path)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # stderr on a terminal (a pty), as a user's: the progress bar says the run is under way
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))  # a width
    child = subprocess.Popen([sys.executable, "-m", "dames_core", "run", str(path),
                              "--format", "npz,bk"], stdout=subprocess.DEVNULL,
                             stderr=slave, env=env, cwd=tmp_path)
    os.close(slave)
    out = []

    def read(timeout):
        ready, _, _ = select.select([master], [], [], timeout)
        if ready:
            try:
                out.append(os.read(master, 65536).decode(errors="replace"))
            except OSError:      # the child closed its end
                return False
        return True

    try:
        deadline = time.monotonic() + 120
        while not "".join(out).strip() and child.poll() is None and \
                time.monotonic() < deadline:
            read(0.05)
        assert child.poll() is None, "".join(out)
        time.sleep(0.3)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        while "cancelled at step" not in "".join(out) and time.monotonic() < sent + 10:
            if not read(0.01):
                break
        stopped = time.monotonic() - sent
        code = child.wait(timeout=60)    # then the partial results are written
        while read(0.1) and child.poll() is None:
            pass
        read(0.1)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        os.close(master)
    text = "".join(out)
    assert stopped < 1.0, (stopped, text)
    assert code == 3, text
    assert "partial results" in text
    r = read_npz(tmp_path / "long.npz")
    assert r.partial and 0 < r.n < 500_001
    np.testing.assert_allclose(np.diff(r.t), 2e-6, rtol=1e-6)
    assert "PARTIAL" in (tmp_path / "long.BK1").read_text()
