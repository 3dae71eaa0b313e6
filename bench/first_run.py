"""Case 9 (issue 20, "the first run"): a fresh process's ``dames run`` of each shipped
example, wall and CPU (user + sys) time, with cold and with warm caches.

*Cold* is the first run after installing: numba's kernel cache (``NUMBA_CACHE_DIR``)
and DAMES's cache of derived sections (``DAMES_CACHE_DIR``) are empty directories.
Python's bytecode is cached in both (as after ``pip install``, which compiles it):
the runs write and read it under a folder of their own (``PYTHONPYCACHEPREFIX``, so
the source tree stays clean, and ``PYTHONDONTWRITEBYTECODE`` is dropped), filled by one
untimed run with other caches before the cold one.
*Warm* is every later run: both were filled by one run before the timed ones (and by
the background compilation that run started, waited for).  The CPU time is the
child's own (``os.wait4``): on a machine other developers load, the wall time swings
while the CPU time says what the run itself cost.

``python3 -m bench.first_run [EXAMPLE ...]`` prints the timings of the examples named
(default: all) as JSON lines, for a quick look without the harness.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def shipped_examples() -> list:
    """Every shipped example: ``examples/*.dames`` then ``examples/*.dat``."""
    return sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat"))


def caches_env(numba_dir, dames_dir, pycache_dir=None) -> dict:
    """The environment of a run with these cache directories (and one BLAS thread, as
    the ``dames`` command sets); bytecode under ``pycache_dir`` when given."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(numba_dir), DAMES_CACHE_DIR=str(dames_dir))
    env.pop("DAMES_CACHE", None)
    env.pop("DAMES_JIT", None)
    if pycache_dir is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pycache_dir)
    return env


def fresh_run(model: Path, env: dict, out_dir: Path) -> dict:
    """One ``python3 -m dames_core run MODEL --out DIR`` in a new process: {wall, cpu,
    stderr} (seconds; cpu = the child's user + sys; its progress text on stderr)."""
    cmd = [sys.executable, "-m", "dames_core", "run", str(model), "--out", str(out_dir)]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE)
    err = p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    p.stderr.close()
    if p.returncode != 0:
        raise RuntimeError(f"dames run {model.name} exited {p.returncode}: "
                           f"{err.decode(errors='replace')[-400:]}")
    return dict(wall=wall, cpu=usage.ru_utime + usage.ru_stime, stderr=err.decode())


def wait_for_background(env: dict, timeout: float = 600.0) -> None:
    """Wait until no background compilation started with ``env``'s caches runs (so that
    it neither loads the machine during the next timing nor is cut short)."""
    code = ("import sys, dames_core.accel.background as b; "
            "sys.exit(0 if b.wait_idle(%r) else 1)" % timeout)
    subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, check=False,
                   timeout=timeout + 60)


def time_example(model: Path, repeats: int, work: Path) -> dict:
    """{cold: {wall, cpu}, warm: {wall: [...], cpu: [...]}} of one example."""
    cold_dir = Path(tempfile.mkdtemp(prefix="cold-", dir=work))
    env = caches_env(cold_dir / "numba", cold_dir / "dames", work / "pycache")
    out = work / "out"
    out.mkdir(exist_ok=True)
    # the bytecode, as an installed copy has it (other caches: the cold run's stay empty)
    # (and no compiled path: it would start compiling, with these caches, meanwhile)
    fresh_run(model, dict(caches_env(cold_dir / "numba-pyc", cold_dir / "dames-pyc",
                                     work / "pycache"), DAMES_JIT="0"), out)
    cold = fresh_run(model, env, out)
    wait_for_background(env)       # the kernels the cold run compiles, now warm
    fresh_run(model, env, out)     # (a run that used nothing new; it also warms the OS)
    warm = [fresh_run(model, env, out) for _ in range(repeats)]
    return dict(cold=dict(wall=cold["wall"], cpu=cold["cpu"],
                          note=_background_note(cold["stderr"])),
                warm=dict(wall=[w["wall"] for w in warm], cpu=[w["cpu"] for w in warm]))


def _background_note(stderr: str) -> str:
    return "compiled in the background" if "in the background" in stderr else ""


def main(argv=None) -> int:
    names = (argv if argv is not None else sys.argv[1:])
    paths = [p for p in shipped_examples() if not names or p.name in names]
    with tempfile.TemporaryDirectory(prefix="dames-bench-first-run-") as work:
        for p in paths:
            r = time_example(p, 3, Path(work))
            print(json.dumps(dict(example=p.name, **r)), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
