"""Case 10 (issue 23, "the command line at that size"): what ``dames run`` of a large
deck spends besides the analysis, stage by stage, beside the solve.

The deck is case 5's grid frame (:mod:`bench.frames`) written to a file; the stages are
the ones ``dames run`` and ``dames check`` go through, in one process, each timed
alone: *read* (:func:`dames_core.io.deck.read_deck`), *check*
(:func:`dames_core.validate.validate`), *solve* (:func:`dames_core.api.run` of the
prepared Assembly: the analysis and the results' annotation, the joint deflections),
and *write* per results format (BK, CSV, NPZ) and all three in one call, as ``dames run``
writes them (the BK and CSV files share their numbers' texts).  Every stage reports wall
and CPU time (``time.process_time``: this process's user + sys): on a machine other
developers load, the wall time swings while the CPU time says what the stage itself
cost.

``python3 -m bench.files [FREEDOMS ...]`` prints one JSON line per size (default 10^3,
10^4, 10^5), for a quick look without the harness.
"""
from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from dames_core import api
from dames_core.io.deck import read_deck, write_deck
from dames_core.io.results_files import write_results
from dames_core.validate import validate

from . import frames

SIZES = (1000, 10_000, 100_000)
STAGES = ("read", "check", "solve", "write bk", "write csv", "write npz", "write all")


def _timed(fn):
    """(value, wall s, cpu s) of one call."""
    w, c = time.perf_counter(), time.process_time()
    value = fn()
    return value, time.perf_counter() - w, time.process_time() - c


def time_stages(freedoms: int, repeats: int = 1, work: Path | None = None) -> dict:
    """{freedoms, deck_bytes, stages: {stage: {wall: [..], cpu: [..]}}} of one frame size."""
    model = frames.frame_model(*frames.frame_size(freedoms))
    with tempfile.TemporaryDirectory(prefix="dames-bench-files-", dir=work) as tmp:
        deck = Path(tmp) / "frame.dat"
        write_deck(model, deck)
        out = dict(freedoms=None, deck_bytes=deck.stat().st_size,
                   stages={s: dict(wall=[], cpu=[]) for s in STAGES})

        def note(stage, wall, cpu):
            out["stages"][stage]["wall"].append(wall)
            out["stages"][stage]["cpu"].append(cpu)
        for _ in range(repeats):
            m, *t = _timed(lambda: read_deck(deck))
            note("read", *t)
            _, *t = _timed(lambda: validate(m))
            note("check", *t)
            _, assembly = api.prepare(m)
            results, *t = _timed(lambda: api.run(assembly))
            note("solve", *t)
            for fmt in ("bk", "csv", "npz"):
                _, *t = _timed(lambda: write_results(results, tmp, "frame", (fmt,), m))
                note(f"write {fmt}", *t)
            _, *t = _timed(lambda: write_results(results, tmp, "frame", model=m))
            note("write all", *t)
        out["freedoms"] = int(results.X.shape[1])
    return out


def summary(r: dict) -> dict:
    """stage -> (median wall, median cpu)."""
    return {s: (statistics.median(v["wall"]), statistics.median(v["cpu"]))
            for s, v in r["stages"].items()}


def main(argv=None) -> int:
    sizes = [int(float(a)) for a in (argv if argv is not None else sys.argv[1:])] or SIZES
    for f in sizes:
        r = time_stages(f)
        print(json.dumps(dict(freedoms=r["freedoms"], deck_bytes=r["deck_bytes"],
                              **{s: dict(wall=round(w, 3), cpu=round(c, 3))
                                 for s, (w, c) in summary(r).items()})), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
