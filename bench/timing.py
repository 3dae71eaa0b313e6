"""Wall-clock repeats: min and median, peers interleaved so that load spikes hit all."""
from __future__ import annotations

import gc
import statistics
import time


def measure(fn, repeats: int) -> dict:
    """Run ``fn()`` ``repeats`` times; min/median seconds and the last return value."""
    return interleaved({"_": fn}, repeats)["_"]


def interleaved(fns: dict, repeats: int) -> dict:
    """{name: {min, median, times, value}}: round r runs every function once, in turn."""
    times = {k: [] for k in fns}
    values = {}
    # the harness's own objects (sympy's expression trees of the peer route, earlier
    # cases) move to the permanent generation: the collector does not rescan them
    # during a timed call, for any code (a user's process does not hold them)
    gc.collect()
    gc.freeze()
    try:
        for _ in range(repeats):
            for k, fn in fns.items():
                t0 = time.perf_counter()
                values[k] = fn()
                times[k].append(time.perf_counter() - t0)
    finally:
        gc.unfreeze()
    return {k: dict(min=min(v), median=statistics.median(v), times=v, value=values[k])
            for k, v in times.items()}
