"""docs/tutorial.md cannot rot: every ```toml, ```python and ```sh block is run in
order in an empty folder, and a ```text block right after a ```python or ```sh block
lists lines its output must contain.

* ```toml: its first line is ``# file: NAME``; the block is written to NAME;
* ```python: executed in one namespace shared by all the tutorial's Python blocks;
* ```sh: run by bash with ``dames`` meaning ``python3 -m dames_core`` of this checkout;
  it must exit 0, or 1 when its expected output shows an error (``dames: error:`` or
  ``FILE:LINE: error:``).
"""
from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w+)\n(.*?)^```\s*$", re.S | re.M)


def blocks() -> list:
    """(kind, text) of the tutorial's fenced blocks, in order."""
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(TUTORIAL.read_text())]


def expect(output: str, text: str, where: str) -> None:
    """Every line shown in the tutorial is a line of the output, or the start of one (a
    number shown to fewer digits than the file holds)."""
    have = [line.strip() for line in output.splitlines()]
    missing = [line.strip() for line in text.splitlines()
               if line.strip() and not any(h.startswith(line.strip()) for h in have)]
    assert not missing, f"{where}: the output lacks {missing}; it was:\n{output}"


def run_sh(script: str, cwd: Path) -> tuple:
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    prologue = f'dames() {{ "{sys.executable}" -m dames_core "$@"; }}\nset -e\n'
    proc = subprocess.run(["bash", "-c", prologue + script], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)
    return proc.returncode, proc.stdout + proc.stderr


def test_tutorial_has_every_kind_of_block():
    kinds = [k for k, _ in blocks()]
    assert {"toml", "python", "sh", "text"} <= set(kinds)
    assert all(k in ("toml", "python", "sh", "text") for k in kinds), kinds
    for kind, text in blocks():
        if kind == "toml":
            assert re.match(r"# file: \S+\n", text), text.splitlines()[0]


def test_every_block_of_the_tutorial_runs(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "tutorial"}
    output, last = None, None
    for n, (kind, text) in enumerate(blocks(), 1):
        where = f"docs/tutorial.md block {n} ({kind})"
        if kind == "toml":
            name = re.match(r"# file: (\S+)\n", text).group(1)
            (tmp_path / name).write_text(text)
            output = None
        elif kind == "python":
            buffer = io.StringIO()
            with contextlib.redirect_stdout(buffer):
                exec(compile(text, where, "exec"), namespace)
            output = buffer.getvalue()
        elif kind == "sh":
            code, output = run_sh(text, tmp_path)
            following = blocks()[n][1] if n < len(blocks()) and blocks()[n][0] == "text" \
                else ""
            wanted = 1 if re.search(r"(^|\n)(dames: error:|\S+:\d+: error:)", following) else 0
            assert code == wanted, f"{where} exited {code}:\n{output}"
            assert "Traceback" not in output, f"{where}:\n{output}"
        elif kind == "text":
            assert output is not None and last in ("python", "sh"), \
                f"{where} follows no python or sh block"
            expect(output, text, where)
            output = None
        last = kind
    assert (tmp_path / "results" / "slider-crank_driver_loads.csv").is_file()
    assert (tmp_path / "torque.csv").is_file()
