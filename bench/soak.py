"""Soak: every example run many times in one process must not grow the memory, and a
10^6-step run must fit a fixed memory budget when its output is decimated.

    python3 bench/soak.py                 # 100 runs of every example + the 10^6-step run
    python3 bench/soak.py --runs 3 --steps 20000

Memory is measured with tracemalloc (Python allocations, numpy arrays included): the
traced size after the first traced pass (after an untraced warm-up) is the baseline, and every later run must end within
``--growth`` bytes of it.  The long run is measured by the process's peak resident size
(tracemalloc would slow it fourfold), first, so the soak's peak does not hide it.  ``tests/test_soak.py`` runs a short version.
"""
from __future__ import annotations

import argparse
import gc
import resource
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dames_core import api  # noqa: E402

EXAMPLES = ROOT / "examples"
#: a kinematic model whose steps are cheap: the long run
LONG_MODEL = EXAMPLES / "fourbar.dames"


def example_models(max_steps: int | None = None) -> dict:
    """name -> Model of every shipped example; time histories cut to ``max_steps``."""
    out = {}
    for path in sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat")):
        m = api.load(path)
        if max_steps and m.char.kd in (0, 1) and m.char.dt > 0:
            m.char.tt = min(m.char.tt, max_steps * m.char.dt)
        out[path.name] = m
    return out


def run_all(models: dict) -> None:
    for m in models.values():
        api.run(m.copy())


def traced_after_runs(models: dict, runs: int) -> list[int]:
    """Traced memory (bytes) after each of ``runs - 1`` passes over all models.

    The first pass is a warm-up outside tracing (imports, sympy's caches); what the
    later passes leave alive and growing is a leak.
    """
    run_all(models)
    tracemalloc.start()
    sizes = []
    try:
        for _ in range(runs - 1):
            run_all(models)
            gc.collect()
            sizes.append(tracemalloc.get_traced_memory()[0])
    finally:
        tracemalloc.stop()
    return sizes


def kept_rows(n_steps: int, every: int) -> int:
    """Rows of a decimated run of ``n_steps`` output steps: 0, N, 2N, ... and the last."""
    return len(range(0, n_steps, every)) + ((n_steps - 1) % every != 0)


def peak_rss_bytes() -> int:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024   # Linux: kB


def long_run(steps: int, every: int):
    """(results, seconds, peak RSS growth in bytes) of a ``steps``-step kinematic run."""
    m = api.load(LONG_MODEL)
    m.char.dt = m.char.tt / steps
    api.run(api.load(LONG_MODEL))          # imports and caches before the baseline
    before = peak_rss_bytes()
    start = time.perf_counter()
    r = api.run(m, output_every=every)
    return r, time.perf_counter() - start, peak_rss_bytes() - before


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--growth", type=int, default=2 * 1024**2,
                   help="allowed traced-memory growth after the warm-up pass (bytes)")
    p.add_argument("--steps", type=int, default=10**6)
    p.add_argument("--every", type=int, default=1000)
    p.add_argument("--budget", type=int, default=200 * 1024**2,
                   help="allowed peak-RSS growth of the long run (bytes)")
    a = p.parse_args(argv)
    ok = True
    r, secs, rss = long_run(a.steps, a.every)
    print(f"long run: {a.steps} steps (output_every={a.every}) in {secs:.0f} s, {r.n} rows "
          f"kept, peak RSS growth {rss / 1024**2:.1f} MiB (budget {a.budget / 1024**2:.0f} MiB)")
    ok &= rss <= a.budget and r.n == kept_rows(a.steps + 1, a.every)
    models = example_models()
    t0 = time.perf_counter()
    sizes = traced_after_runs(models, a.runs)
    growth = max(sizes) - sizes[0]
    print(f"soak: {len(models)} examples x {a.runs} runs in {time.perf_counter() - t0:.0f} s; "
          f"traced memory after the first traced pass {sizes[0] / 1024**2:.2f} MiB, largest growth "
          f"{growth / 1024:.0f} KiB (allowed {a.growth / 1024:.0f} KiB)")
    ok &= growth <= a.growth
    print("OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
