"""Wall-clock repeats: min and median, peers interleaved so that load spikes hit all."""
from __future__ import annotations

import statistics
import time


def measure(fn, repeats: int) -> dict:
    """Run ``fn()`` ``repeats`` times; min/median seconds and the last return value."""
    return interleaved({"_": fn}, repeats)["_"]


def interleaved(fns: dict, repeats: int) -> dict:
    """{name: {min, median, times, value}}: round r runs every function once, in turn."""
    times = {k: [] for k in fns}
    values = {}
    for _ in range(repeats):
        for k, fn in fns.items():
            t0 = time.perf_counter()
            values[k] = fn()
            times[k].append(time.perf_counter() - t0)
    return {k: dict(min=min(v), median=statistics.median(v), times=v, value=values[k])
            for k, v in times.items()}
