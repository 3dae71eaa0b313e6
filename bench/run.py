"""``python3 -m bench [--cases 1,2] [--sizes 2=2,8 5=1000] [--repeats 11] [--smoke]``.

Runs the cases of issue 10, prints one table (Markdown) and writes JSON
(``bench/results.json`` for a full run): per row the wall time min/median over the repeats,
the accuracy against the case's reference, the ratio to the peer timed in the
same run (interleaved), the target and whether it is met.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import cases


@dataclass
class Config:
    repeats: int = 11   # (a median of 5 sub-millisecond runs on a shared machine swings 20 %)
    smoke: bool = False
    sizes: dict = field(default_factory=dict)   # case -> list of sizes
    sympy_max: int = 16        # Kane + lambdify generation grows steeply beyond
    points_max: int = 64       # Exudyn's redundant-coordinate chain


SMOKE_SIZES = {2: [2], 4: [1000], 5: [1000], 10: [1000]}
#: the cases of a full run (case 9, fresh processes with cold caches, runs when named)
DEFAULT_CASES = "1,2,3,4,5,6,7"


def parse_sizes(items) -> dict:
    """['2=2,8', '5=1000'] -> {2: [2, 8], 5: [1000]}."""
    out = {}
    for item in items or []:
        case, _, values = item.partition("=")
        if not values:
            raise SystemExit(f"--sizes expects CASE=N1,N2,...; got '{item}'")
        out[int(case)] = [int(float(v)) for v in values.split(",")]
    return out


def build_parser():
    p = argparse.ArgumentParser(prog="python3 -m bench", description=__doc__.split("\n\n")[1])
    p.add_argument("--cases", default=DEFAULT_CASES,
                   help="comma-separated case numbers (9: the first run, fresh processes "
                        "with cold and warm caches; 10: dames run's stages on a large deck, "
                        "read, check, solve, write; neither in the default)")
    p.add_argument("--sizes", nargs="*", metavar="CASE=N,...",
                   help="sizes per case: 2 = chain links, 4 = steps, 5 and 10 = freedoms")
    p.add_argument("--repeats", type=int, default=11)
    p.add_argument("--smoke", action="store_true",
                   help="each case once at its smallest size (the CI smoke run)")
    p.add_argument("--sympy-max", type=int, default=16, help="largest N for the sympy route")
    p.add_argument("--points-max", type=int, default=64,
                   help="largest N for Exudyn's mass-point chain")
    p.add_argument("--table-from", type=Path, metavar="JSON",
                   help="print the table of a saved run and exit")
    p.add_argument("--json", type=Path, default=None,
                   help="where to write the JSON (default bench/results.json for a full run, "
                        "else bench/results-smoke.json or bench/results-partial.json)")
    return p


def fmt(v, spec=".3g"):
    return "" if v is None else (format(v, spec) if isinstance(v, float) else str(v))


def table(rows) -> str:
    head = ["case", "name", "size", "code", "min s", "median s", "per", "accuracy",
            "setting", "ratio", "target", "met"]
    lines = []
    for r in rows:
        ratio = "; ".join(f"{v:.3g}x {k}" for k, v in r["ratios"].items())
        per = f"{fmt(r['per_value'])} {r['per']}" if r["per"] else ""
        met = "" if r["met"] is None else ("yes" if r["met"] else "NO")
        lines.append([str(r["case"]), r["name"], str(r["size"]), r["code"], fmt(r["min_s"]),
                      fmt(r["median_s"]), per, fmt(r["accuracy"]), r["setting"], ratio,
                      r["target"], met])
    widths = [max(len(x) for x in col) for col in zip(head, *lines)]
    out = ["| " + " | ".join(h.ljust(w) for h, w in zip(head, widths)) + " |",
           "|-" + "-|-".join("-" * w for w in widths) + "-|"]
    out += ["| " + " | ".join(x.ljust(w) for x, w in zip(line, widths)) + " |"
            for line in lines]
    return "\n".join(out)   # a Markdown table, readable as plain text too


def growth_lines(rows):
    out = []
    for code in ("assembly", "assembly+solve", "whole run"):
        g = cases.growth(rows, code)
        if g:
            out.append(f"case 5 {code}: time ~ N^{g[0]:.2f}; t/(N log N) largest/smallest = "
                       f"{g[1]:.2f} (<= 1 is no worse than N log N)")
    return out


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.table_from:      # print the table of a saved run, run nothing
        rows = json.loads(args.table_from.read_text())["rows"]
        print(table(rows))
        print("\n".join(growth_lines(rows)))
        return 0
    cfg = Config(repeats=1 if args.smoke else max(1, args.repeats), smoke=args.smoke,
                 sympy_max=args.sympy_max, points_max=args.points_max)
    cfg.sizes = dict(SMOKE_SIZES) if args.smoke else {}
    cfg.sizes.update(parse_sizes(args.sizes))
    chosen = [int(c) for c in args.cases.split(",") if c.strip()]
    rows, failures = [], {}
    started = time.time()
    for c in chosen:
        t0 = time.perf_counter()
        try:
            got = cases.CASES[c](cfg)
        except Exception as exc:       # one broken case must not hide the others
            failures[c] = f"{type(exc).__name__}: {exc}"
            print(f"case {c} FAILED: {failures[c]}", file=sys.stderr, flush=True)
            continue
        rows.extend(got)
        print(f"case {c}: {len(got)} rows in {time.perf_counter() - t0:.1f} s",
              file=sys.stderr, flush=True)
    print(table(rows))
    print("\n".join(growth_lines(rows)))
    out = dict(started=time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(started)),
               machine=dict(platform=platform.platform(), python=platform.python_version(),
                            cores=__import__("os").cpu_count()),
               repeats=cfg.repeats, smoke=cfg.smoke, rows=rows, failures=failures,
               growth={k: cases.growth(rows, k) for k in ("assembly", "assembly+solve",
                                                          "whole run")})
    full = not args.smoke and set(chosen) == {int(c) for c in DEFAULT_CASES.split(",")} \
        and not args.sizes
    path = args.json or Path(__file__).with_name(
        "results.json" if full else "results-smoke.json" if args.smoke else
        "results-partial.json")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=1, default=float))
    print(f"JSON: {path}")
    return 1 if failures else 0
