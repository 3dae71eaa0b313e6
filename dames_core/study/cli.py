"""``dames study STUDY.toml --out DIR [--workers N | --scheduler ADDRESS] [--resume]
[--keep-results]`` (docs/studies.md).

Exit codes as ``dames``'s: 0 the study ran to its end (failed variants are rows, counted
in the summary), 1 a bad study file or model, 2 bad usage (a resume against a changed
model too), 3 stopped (Ctrl+C: the rows written are kept, ``--resume`` runs the rest).
"""
from __future__ import annotations

import sys
import time
from pathlib import Path


def add_parser(sub) -> None:
    s = sub.add_parser("study", help="run a design study (a grid, a Monte Carlo sample or an "
                                     "optimisation) on this machine or a Dask cluster")
    s.add_argument("study", help="the study file (.toml)")
    s.add_argument("--out", metavar="DIR", required=True,
                   help="where to write results.csv and study.json")
    who = s.add_mutually_exclusive_group()
    who.add_argument("--workers", type=int, metavar="N",
                     help="local worker processes (default: one per core)")
    who.add_argument("--scheduler", metavar="ADDRESS",
                     help="a running Dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--resume", action="store_true",
                   help="run only the variants missing from DIR/results.csv")
    s.add_argument("--keep-results", dest="keep_results", action="store_true",
                   help="also write each variant's results (DIR/variants/variant_N.npz)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(command=_study)


class _Bar:
    """Variants done, failed and the rate: a tqdm bar on stderr, on a terminal only
    (as ``dames run``'s bar)."""

    def __init__(self, total, disabled: bool):
        from ..cli import _is_terminal
        self.disabled = disabled or not _is_terminal(sys.stderr)
        self.total, self.bar = total, None

    def update(self, done, failed, total=None) -> None:
        if self.disabled:
            return
        if self.bar is None:
            from tqdm import tqdm
            self.bar = tqdm(total=self.total, file=sys.stderr, mininterval=0.2,
                            unit="variant", leave=False, dynamic_ncols=True)
        self.bar.set_postfix_str(f"failed={failed}", refresh=False)
        self.bar.update(done - self.bar.n)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _study(args) -> int:
    from ..cli import EXIT_FAILED, EXIT_OK, _ctrl_c_cancels, _error
    from .run import RESULTS, Stopped, run_study
    from .spec import read_study
    study = read_study(args.study)
    total = study.count() if study.mode != "optimize" else None
    bar = _Bar(total, args.quiet)
    out = Path(args.out)
    t0 = time.monotonic()
    try:
        with _ctrl_c_cancels() as cancel:
            table = run_study(study, out, workers=args.workers, scheduler=args.scheduler,
                              resume=args.resume, keep_results=args.keep_results,
                              progress=bar.update, cancel=cancel)
    except Stopped:
        bar.close()
        from .run import read_table
        done = len(read_table(out / RESULTS))
        _error(f"the study was stopped: {done} variant(s) in {out / RESULTS}; "
               f"`dames study {args.study} --out {args.out} --resume` runs the rest")
        return EXIT_FAILED
    finally:
        bar.close()
    failed = int((table["status"] != "ok").sum())
    wall = time.monotonic() - t0
    text = (f"{Path(args.study).name}: {len(table)} variant(s), {failed} failed, in "
            f"{wall:.3g} s. Wrote {RESULTS} into {out}.")
    if study.mode == "optimize":
        from .optimize import best_name
        ok = table.ok()
        if ok.any():
            name = study.optimize["measure"]
            vals = table[name]
            i = int(vals[ok].argmin() if study.optimize["sense"] > 0 else vals[ok].argmax())
            row = {p: table[p][ok][i] for p in study.names}
            text += (f" Best {name} = {vals[ok][i]:.6g} at " +
                     ", ".join(f"{k} = {v:.6g}" for k, v in row.items()) +
                     f"; its model: {out / best_name(study)}.")
    if failed:
        first = table["message"][table["status"] != "ok"][0]
        text += f" First failure: {first}"
    print(text)
    return EXIT_OK
