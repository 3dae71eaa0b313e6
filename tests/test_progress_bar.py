"""The progress bar of ``dames run``: on a terminal it erases itself when the run ends;
a log or a pipe gets no bar at all (issue 20: a ``0%| | 0/201`` fragment stayed on stderr)."""
from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

from dames_core import cli
from dames_core.results import Progress

ROOT = Path(__file__).resolve().parents[1]


class Terminal(io.StringIO):
    """A stream that says it is a terminal and keeps what was written to it."""

    def isatty(self):
        return True

    def screen(self) -> list[str]:
        """The lines a terminal shows: a carriage return moves to the line's start and
        what follows overwrites it (the bar draws and erases itself that way)."""
        lines = []
        for raw in self.getvalue().split("\n"):
            shown: list[str] = []
            col = 0
            for ch in raw:
                if ch == "\r":
                    col = 0
                    continue
                if col < len(shown):
                    shown[col] = ch
                else:
                    shown.append(ch)
                col += 1
            lines.append("".join(shown).rstrip())
        return lines


def _drive(bar, total=201):
    for step in (0, 1, 50, total):
        bar.update(Progress(step, total, 0.01 * step))
    bar.close()


def test_the_bar_on_a_terminal_erases_itself(monkeypatch):
    monkeypatch.setattr(cli._ProgressBar, "DELAY", 0.0)
    term = Terminal()
    bar = cli._ProgressBar(disabled=False, stream=term)
    _drive(bar)
    assert "/201" in term.getvalue()           # it was drawn ...
    assert all(line == "" for line in term.screen())   # ... and nothing of it is left
    assert bar.bar is None


def test_no_bar_when_stderr_is_not_a_terminal(monkeypatch):
    monkeypatch.setattr(cli._ProgressBar, "DELAY", 0.0)
    log = io.StringIO()                       # a file or a pipe: isatty() is False
    _drive(cli._ProgressBar(disabled=False, stream=log))
    assert log.getvalue() == ""


def test_quiet_draws_no_bar_on_a_terminal(monkeypatch):
    monkeypatch.setattr(cli._ProgressBar, "DELAY", 0.0)
    term = Terminal()
    _drive(cli._ProgressBar(disabled=True, stream=term))
    assert term.getvalue() == ""


def test_a_finished_run_leaves_nothing_on_stderr(tmp_path):
    """The whole program, stderr captured (not a terminal): the summary on stdout, and
    no fragment of a bar on stderr."""
    proc = subprocess.run([sys.executable, "-m", "dames_core", "run",
                           str(ROOT / "examples" / "fourbar.dames"), "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "fourbar.dames: kinematic analysis, 101 step(s)" in proc.stdout
    assert "\r" not in proc.stderr and "%|" not in proc.stderr and "step/s" not in proc.stderr
    assert proc.stderr == ""
