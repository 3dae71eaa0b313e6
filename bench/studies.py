"""Case 8 (issue 18): design studies through Dask against a plain loop of dames_core.run.

Side by side in one run: a grid of the four-bar's kinematics (examples/fourbar.toml, 100
steps a run; 1,000 variants) and a grid of Example 2's forward dynamics
(examples/ex2-double-pendulum.toml; 200 variants), each as a plain Python loop of
``dames_core.run`` in this process, then through the study driver with 1 and 2 local
worker processes (each cluster started before the clock: its start-up is a row of its
own).  Then a tiny model's study (one kinematic step a run; 10^5 variants by default)
with 2 workers: the client's peak RSS growth from its first chunk's rows on (flat in the
number of variants: rows are streamed to results.csv) and the study machinery's overhead per variant (the workers'
time outside the variants' own runs, wall x workers - sum of wall_s, over n).

``--sizes 8=N``: N four-bar variants instead of 1,000, the other studies scaled alike
(``8=100``: a tenth of each, a quick look on a busy machine).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

from dames_core import api
from dames_core.study import Cluster, parse_study, run_study
from dames_core.study.run import Job, run_chunk

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"

FOURBAR = """model = "{model}"
[vary]
"points.D.x" = {{ from = 0.38, to = 0.42, num = {a} }}
"points.P.y" = {{ from = 0.23, to = 0.25, num = 25 }}
[measures]
lift = "max(y_P) - min(y_P)"
swing = "range(rocker.angle)"
"""
EX2 = """model = "{model}"
[vary]
"links.lower.mass" = {{ from = 0.5, to = 1.5, num = {a} }}
"gravity" = {{ from = 9.7, to = 9.9, num = 10 }}
[measures]
peak = "absmax(lower.angle)"
final_B = "final(y_B)"
"""
TINY_MODEL = """title = "tiny: a crank, one kinematic step"
[analysis]
kind = "kinematic"
dt = 0.01
duration = 0.01
[points]
A = [0.0, 0.0]
B = [0.1, 0.0]
[ground]
pins = ["A"]
[links.crank]
points = ["A", "B"]
[[drivers]]
from = "A"
to = "B"
angle = "2*pi*tm"
"""
TINY = """model = "tiny.toml"
[vary]
"points.B.x" = {{ from = 0.1, to = 0.2, num = {n} }}
[measures]
y = "final(y_B)"
"""


def _loop(study) -> float:
    """A plain loop of dames_core.run over the study's variants: seconds."""
    base = study.source.base()
    t0 = time.perf_counter()
    for _, values in study.values():
        try:
            api.run(study.source.model(base, study.parameters, values))
        except Exception:
            pass
    return time.perf_counter() - t0


def _through(study, workers: int, tmp: Path, progress=None):
    """(seconds of the study, cluster start-up seconds, table) with ``workers``."""
    t0 = time.perf_counter()
    with Cluster(workers=workers) as cluster:
        # every worker imports DAMES and prepares the topology before the clock
        cluster.client.run(_warm, Job(study.source, study.parameters,
                                      tuple((n, m.text) for n, m in study.measures.items())),
                           [next(iter(study.values()))])
        start = time.perf_counter() - t0
        out = Path(tempfile.mkdtemp(dir=tmp))
        t1 = time.perf_counter()
        table = run_study(study, out, cluster=cluster, progress=progress)
        return time.perf_counter() - t1, start, table


def _warm(job, chunk):
    run_chunk(job, chunk)


def _rows(name, study, loop_s, runs, row):
    n = study.count()
    out = [row(8, name, n, "plain loop", dict(min=loop_s, median=loop_s),
               per="ms per variant", per_value=1e3 * loop_s / n)]
    for workers, (wall, start, table) in runs.items():
        ratio = loop_s / wall
        run_ms = 1e3 * float(table["wall_s"].mean())
        target = "2 workers >= 1.6x the loop (runs >= 20 ms)" if workers == 2 else ""
        out.append(row(8, name, n, f"dames study, {workers} worker(s)",
                       dict(min=wall, median=wall), per="ms per variant",
                       per_value=1e3 * wall / n,
                       ratios={"loop / study (throughput)": ratio},
                       setting=f"cluster start {start:.2g} s; a run {run_ms:.3g} ms; "
                               f"{int((table['status'] != 'ok').sum())} failed",
                       target=target,
                       met=(ratio >= 1.6 if run_ms >= 20 else None) if workers == 2
                       else None))
    return out


def case_8(cfg):
    from .cases import row
    scale = cfg.sizes[8][0] / 1000 if cfg.sizes.get(8) else (0.025 if cfg.smoke else 1)
    tmp = Path(tempfile.mkdtemp(prefix="bench-case8-"))
    (tmp / "tiny.toml").write_text(TINY_MODEL)
    out = []
    for name, text, model, a, other in (
            ("four-bar kinematics grid", FOURBAR, EXAMPLES / "fourbar.toml", 40, 25),
            ("Example 2 forward dynamics grid", EX2, EXAMPLES / "ex2-double-pendulum.toml",
             20, 10)):
        a = max(1, round(a * scale))
        study = parse_study(text.format(model=model, a=a), tmp, "study.toml")
        api.run(study.source.model(study.source.base(), study.parameters,
                                   next(iter(study.values()))[1]))   # (warm this process)
        loop_s = _loop(study)
        runs = {w: _through(study, w, tmp) for w in (1, 2)}
        out += _rows(name, study, loop_s, runs, row)

    # the tiny study: the client's memory and the machinery's overhead per variant
    import psutil
    proc = psutil.Process()
    for n in sorted({max(100, round(1e4 * scale)), max(1000, round(1e5 * scale))}):
        study = parse_study(TINY.format(n=n), tmp, "tiny-study.toml")
        first, peak = [], [0]

        def progress(done, failed, total):
            # from the first chunk's rows on: the cluster is up, the client's state built
            rss = proc.memory_info().rss
            first or first.append(rss)
            peak[0] = max(peak[0], rss)
        wall, start, table = _through(study, 2, tmp, progress)
        rss0 = first[0]
        busy = float(table["wall_s"].sum())
        overhead = (2 * wall - busy) / n
        out.append(row(8, "tiny study (one kinematic step a run), 2 workers", n,
                       "client memory", dict(min=wall, median=wall),
                       per="MB client RSS growth", per_value=(peak[0] - rss0) / 1e6,
                       setting=f"a run {1e3 * busy / n:.3g} ms",
                       target="flat in the number of variants"))
        out.append(row(8, "tiny study (one kinematic step a run), 2 workers", n,
                       "overhead per variant", dict(min=wall, median=wall),
                       per="ms per variant", per_value=1e3 * overhead,
                       target="<= 2 ms", met=bool(overhead <= 2e-3)))
    return out

