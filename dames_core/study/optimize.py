"""``[optimize]``: scipy's differential evolution within ``[vary]``'s bounds, its
population evaluated on the cluster.

scipy calls the ``workers`` map callable with a generation's population at once
(``updating="deferred"``); :func:`optimize` runs those vectors as variants through the
study driver (:func:`.run.evaluate`), so every evaluation is a row of results.csv (the
history, ``variant`` counting the evaluations) and a failed one scores +inf.  The best
variant's model is written next to it (:func:`best_name`): a mechanism file's study as
``DIR/best.toml`` (the file's own data with the best values, by
:func:`dames_core.mechanism.write.to_toml`), a project's or a deck's as
``DIR/best.dames``.

A resume re-runs the (seeded, deterministic) search and takes the evaluations already in
results.csv from there instead of running them again.
"""
from __future__ import annotations

import math
from pathlib import Path



def best_name(study) -> str:
    """The file name of the best variant's model: ``best.toml`` for a mechanism file's
    study, ``best.dames`` for a project's or a deck's."""
    return "best.toml" if study.source.kind == "mechanism" else "best.dames"


def optimize(study, cluster, job, writer, out: Path, progress=None, cancel=None):
    """Run the search; the best (values, measure) are returned and its model written
    (:func:`best_name`)."""
    from scipy.optimize import differential_evolution
    from .run import RESULTS, _read_rows, evaluate
    opts = study.optimize
    names = list(study.measures)
    k = names.index(opts["measure"])
    sense = opts["sense"]
    known = {}                                 # variant -> (values, objective) from a resume
    header, rows = _read_rows(out / RESULTS)
    p = len(study.parameters)
    for r in rows:
        vals = tuple(float(v) for v in r[1:1 + p])
        m = float(r[1 + p + k]) if r[header.index("status")] == "ok" else math.nan
        known[int(r[0])] = (vals, m)
    counter = [0]
    best = [None, math.inf]

    def score(m):
        return sense * m if math.isfinite(m) else math.inf

    def mapper(_func, population):
        population = [tuple(float(v) for v in x) for x in population]
        start = counter[0]
        counter[0] += len(population)
        scores = [None] * len(population)
        todo = []
        for j, x in enumerate(population):
            hit = known.get(start + j)
            if hit is not None and hit[0] == x:
                scores[j] = score(hit[1])
            else:
                todo.append((start + j, x))
        sink = {}
        if todo:
            writer.sink = sink
            try:
                evaluate(cluster, job, todo, len(todo), writer,
                         None if progress is None else
                         (lambda d, f: progress(d, f, None)), cancel)
            finally:
                writer.sink = None
        for j, x in enumerate(population):
            if scores[j] is None:
                scores[j] = score(sink[start + j][k])
            if scores[j] < best[1]:
                best[0], best[1] = x, scores[j]
        return scores

    bounds = study.bounds()
    differential_evolution(lambda x: math.inf, bounds, workers=mapper, updating="deferred",
                           polish=False, seed=opts.get("seed"),
                           maxiter=opts.get("maxiter", 30), popsize=opts.get("popsize", 10),
                           tol=opts.get("tol", 1e-6))
    if best[0] is not None:
        write_best(study, best[0], out / best_name(study))
    return best[0], (sense * best[1] if best[0] is not None else math.nan)


def write_best(study, values, path: Path) -> Path:
    """The model of ``values`` written to ``path``: a mechanism file (the study's model
    file's data with the values set: what is not varied stays as the file gives it) or
    a project (``.dames``)."""
    source, base = study.source, study.source.base()
    if source.kind == "mechanism":
        from ..io.atomic import atomic_write_text
        from ..mechanism.write import to_toml
        atomic_write_text(path, to_toml(source.data(base, study.parameters, values)))
        return path
    from ..io import write_model
    write_model(source.model_to_save(base, study.parameters, values), path)
    return path
