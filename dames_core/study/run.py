"""The study driver on Dask: variants in chunks on a cluster, rows streamed to results.csv.

The client (:func:`run_study`) sends chunks of variants (index, values) as tasks; a
worker (:func:`run_chunk`) reads the model from its content once per content hash
(``_WORKER_CACHE``), prepares the topology once and gives each variant's model to
:meth:`Assembly.with_values`, then runs it exactly as :func:`dames_core.run` would
(``api.run`` of that Assembly) and reduces the series to the measures.  A variant that
fails (no convergence, a toggle position, a bad value) is a row with status ``failed`` and
the message, never the end of the study.

Rows are appended to ``DIR/results.csv`` as each chunk finishes (the client keeps no
table: its memory is flat in the number of variants) and only a bounded number of chunks
are in flight.  A chunk is written once, when its future completes: a worker lost
mid-study makes Dask run its tasks again elsewhere, and the table gets each variant once.
``--resume`` reads the rows written and runs only the missing variants; the model's hash
in ``DIR/study.json`` must match.
"""
from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import DamesError, UsageError
from .measures import Series

RESULTS = "results.csv"
STUDY_JSON = "study.json"
KEPT = "variants"              # DIR/variants/variant_N.npz with --keep-results
FIXED_HEAD = ("variant",)
TAIL = ("status", "message", "wall_s")

_WORKER_CACHE: dict = {}       # content hash -> (base, Assembly or None); per process
_CACHE_LOCK = threading.Lock()


# -- the worker's side --------------------------------------------------------------------

@dataclass(frozen=True)
class Job:
    """What every chunk of a study needs (small: sent with each task): the model as
    content, the parameters, the measures' texts and the run options."""

    source: object              # ModelSource
    parameters: tuple
    measures: tuple             # ((name, text), ...)
    options: tuple = ()         # ((name, value), ...) run options
    keep: bool = False


def _base_of(source):
    """(base data or Model, the base Assembly or None) of a model's content, built once
    per process (the cache key is the content's hash)."""
    key = source.sha256
    with _CACHE_LOCK:
        hit = _WORKER_CACHE.get(key)
    if hit is None:
        base = source.base()
        hit = [base, None]
        with _CACHE_LOCK:
            _WORKER_CACHE[key] = hit
    return hit


def run_variant(job: Job, values, hit=None, measures=None) -> tuple:
    """(measure values, status, message, wall seconds, Results or None) of one variant."""
    from .. import api
    from .measures import Measure
    if hit is None:
        hit = _base_of(job.source)
    if measures is None:
        measures = [Measure(n, t) for n, t in job.measures]
    t0 = time.perf_counter()
    results = None
    try:
        model = job.source.model(hit[0], job.parameters, values)
        if hit[1] is None:
            problems, assembly = api.prepare(model)
        else:
            problems, assembly = hit[1].with_values(model)
        if assembly is None:
            errors = [p for p in problems if p.severity == "error"]
            raise DamesError("; ".join(str(p) for p in errors[:3]) +
                             (f" (and {len(errors) - 3} more)" if len(errors) > 3 else ""))
        if hit[1] is None:
            hit[1] = assembly        # the topology, prepared once, shared by the rest
        results = api.run(assembly, **dict(job.options))
        series = Series(results, assembly.model)
        out = [m.value(series) for m in measures]
        status, message = "ok", ""
    except DamesError as exc:
        out, status, message = [math.nan] * len(measures), "failed", str(exc)
    except Exception as exc:      # a bug must not end a study either: its row says what
        out, status, message = ([math.nan] * len(measures), "failed",
                                f"{type(exc).__name__}: {exc}")
    wall = time.perf_counter() - t0
    return out, status, message, wall, (results if job.keep else None)


def pack(chunk: list) -> tuple:
    """A chunk of variants ((index, values), ...) as two arrays (indices, values): a
    task's arguments are two objects, not four a variant (the scheduler, in the client's
    process for a local cluster, holds a task's arguments while it has the task)."""
    return (np.array([i for i, _ in chunk], dtype=np.int64),
            np.array([v for _, v in chunk], dtype=float).reshape(len(chunk), -1))


def run_chunk(job: Job, chunk) -> list:
    """Run a chunk of variants (:func:`pack`'s arrays, or ((index, values), ...)) on
    this worker: a row each, (index, values, measures, status, message, wall, Results
    or None)."""
    from .measures import Measure
    if isinstance(chunk, tuple):
        chunk = [(int(i), tuple(float(x) for x in v)) for i, v in zip(*chunk)]
    hit = _base_of(job.source)
    measures = [Measure(n, t) for n, t in job.measures]
    rows = []
    for index, values in chunk:
        out, status, message, wall, res = run_variant(job, values, hit, measures)
        rows.append((index, tuple(values), out, status, message, wall, res))
    return rows


# -- the table ------------------------------------------------------------------------------

class StudyTable:
    """A study's table: one numpy array per column (``table["links.crank.mass"]``), the
    rows sorted by variant.  Numbers are float arrays (``variant`` int), ``status`` and
    ``message`` string arrays."""

    def __init__(self, columns: dict):
        self.columns = columns

    def __getitem__(self, name):
        return self.columns[name]

    def __len__(self):
        return len(self.columns.get("variant", ()))

    @property
    def names(self) -> list:
        return list(self.columns)

    def ok(self) -> np.ndarray:
        return self.columns["status"] == "ok"

    def __repr__(self):
        return f"StudyTable({len(self)} rows: {', '.join(self.names)})"


def read_table(path) -> StudyTable:
    """The table of a results.csv (sorted by variant; an incomplete last line skipped)."""
    header, rows = _read_rows(Path(path))
    rows.sort(key=lambda r: int(r[0]))
    cols = {}
    for k, name in enumerate(header):
        vals = [r[k] for r in rows]
        if name == "variant":
            cols[name] = np.array(vals, dtype=int)
        elif name in ("status", "message"):
            cols[name] = np.array(vals, dtype=str)
        else:
            cols[name] = np.array([float(v) if v != "" else math.nan for v in vals])
    return StudyTable(cols)


def _read_rows(path: Path):
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if header is None:
            return [], []
        rows = [r for r in reader if len(r) == len(header)]
    return header, rows


# -- the client's side ----------------------------------------------------------------------

class Stopped(DamesError):
    """The study was stopped (Ctrl+C, Cancel): the rows written so far are kept."""

    exit_code = 3


class ClusterError(DamesError):
    """The cluster itself failed (every worker holding the study lost ...)."""

    exit_code = 3


def header_of(study) -> list:
    return [*FIXED_HEAD, *study.names, *study.measures, *TAIL]


def study_record(study) -> dict:
    from .. import __version__
    return {"study": study.data, "study_file": study.path,
            "model": str(study.model_path), "model_sha256": study.source.sha256,
            "dames_version": __version__, "mode": study.mode,
            "parameters": study.names, "measures": list(study.measures),
            "variants": study.count() if study.mode != "optimize" else None}


def _prepare_out(study, out: Path, resume: bool) -> set:
    """Make DIR, write study.json; the variants already done (resume)."""
    out.mkdir(parents=True, exist_ok=True)
    record = study_record(study)
    results, meta = out / RESULTS, out / STUDY_JSON
    done = set()
    if resume:
        if not meta.exists():
            raise UsageError(f"{out}: nothing to resume (no {STUDY_JSON})")
        old = json.loads(meta.read_text(encoding="utf-8"))
        if old.get("model_sha256") != record["model_sha256"]:
            raise UsageError(f"{out}: the model {study.model_path} changed since the study "
                             f"started (its hash differs from {STUDY_JSON}'s); start a new "
                             f"study in another directory")
        if old.get("study") != record["study"]:
            raise UsageError(f"{out}: the study file changed since the study started; "
                             f"start a new study in another directory")
        if results.exists():
            header, rows = _read_rows(results)
            if header != header_of(study):
                raise UsageError(f"{results}: its columns are not this study's")
            done = {int(r[0]) for r in rows}
            _rewrite(results, header, rows)   # drop an incomplete last line of a crash
    else:
        if results.exists() and results.stat().st_size:
            raise UsageError(f"{out} holds a study's results already: --resume it, or "
                             f"choose another directory")
        from ..io.atomic import atomic_write_text
        atomic_write_text(meta, json.dumps(record, indent=2, default=str) + "\n")
    if not results.exists() or not results.stat().st_size:
        with open(results, "w", newline="", encoding="utf-8") as f:
            csv.writer(f, lineterminator="\n").writerow(header_of(study))
    return done


def _rewrite(path: Path, header, rows) -> None:
    from ..io.atomic import atomic_open
    with atomic_open(path) as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


class _Writer:
    """Appends rows to results.csv (flushed per chunk) and keeps the counts."""

    def __init__(self, path: Path, out: Path, keep: bool):
        self.f = open(path, "a", newline="", encoding="utf-8")
        self.w = csv.writer(self.f, lineterminator="\n")
        self.out, self.keep = out, keep
        self.done = self.failed = 0
        self.sink = None                # a dict: variant -> measures, for the optimiser

    def rows(self, rows) -> None:
        for index, values, measures, status, message, wall, res in rows:
            self.w.writerow([index, *map(repr, values), *map(repr, measures), status,
                             message.replace("\n", " "), f"{wall:.6g}"])
            self.done += 1
            self.failed += status != "ok"
            if self.sink is not None:
                self.sink[index] = measures
            if self.keep and res is not None:
                from ..io.results_files import write_npz
                (self.out / KEPT).mkdir(exist_ok=True)
                write_npz(res, self.out / KEPT / f"variant_{index}.npz")
        self.f.flush()

    def close(self):
        self.f.close()


#: distributed's in-memory logs, bounded so that the client's memory stays flat over a long
#: study (none is needed to run one; a developer reading the dashboard loses history):
#: - ``low-level-log-length`` (1000; ``distributed.scheduler.transition-log-length`` and
#:   ``events-log-length`` are its aliases): besides the scheduler's transition and event
#:   logs, every BatchedSend keeps its last 1000 payloads -- the client's stream to the
#:   scheduler held the last 1000 chunks' task messages with their arguments (the
#:   growth docs/studies.md measures); cut to 10;
#: - the system monitor of a LocalCluster's scheduler (in the client's process): its
#:   samples grow with the study's wall time, an hour of them by default; 120 kept;
#: - ``log-length`` (10^4 log records): 100.
CLIENT_LOGS = {"distributed.admin.low-level-log-length": 10,
               "distributed.admin.system-monitor.log-length": 120,
               "distributed.admin.log-length": 100}


def default_workers() -> int:
    return max(1, os.cpu_count() or 1)


class Cluster:
    """A Dask client: of a LocalCluster (``workers`` processes, one thread each) or of a
    running scheduler at ``scheduler`` (``tcp://host:8786``)."""

    def __init__(self, workers: int | None = None, scheduler: str | None = None,
                 processes: bool = True):
        import logging
        from distributed import Client, LocalCluster
        if workers is not None and scheduler is not None:
            raise UsageError("give --workers (a local cluster) or --scheduler (a running "
                             "one), not both")
        if workers is not None and workers < 1:
            raise UsageError(f"--workers must be at least 1, got {workers}")
        self.cluster = None
        import dask
        with dask.config.set(CLIENT_LOGS):   # (read as the client and the cluster start)
            if scheduler is not None:
                try:
                    self.client = Client(scheduler, timeout="10s")
                except (OSError, TimeoutError) as exc:
                    raise UsageError(f"cannot reach the Dask scheduler at {scheduler}: "
                                     f"{exc}") from None
            else:
                with _children_ignore_ctrl_c():
                    self.cluster = LocalCluster(n_workers=workers or default_workers(),
                                                threads_per_worker=1, processes=processes,
                                                dashboard_address=":0",   # (8787 may be taken)
                                                silence_logs=logging.ERROR)
                self.client = Client(self.cluster)

    def nthreads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@contextlib.contextmanager
def _children_ignore_ctrl_c():
    """SIGINT ignored while the local worker processes start, so that they inherit it
    ignored: a terminal's Ctrl+C reaches every process of its group, and the study's
    client, not each worker, decides what it means (stop cleanly, keep the rows).  A
    worker restarted later by its nanny inherits the nanny's (this process's) handler."""
    import signal
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def chunk_size(count: int, slots: int) -> int:
    """Variants per task: about 4 tasks per worker thread (a lost worker costs little,
    the last ones balance), at most 64 (rows reach the file steadily), at least 1."""
    return max(1, min(64, math.ceil(count / (4 * slots))))


def evaluate(cluster: Cluster, job: Job, items, count: int, writer: _Writer,
             progress=None, cancel=None, chunk: int | None = None) -> None:
    """Run the variants of ``items`` ((index, values), an iterator of ``count``) on the
    cluster, each finished chunk's rows to ``writer``; ``cancel()`` true stops (the
    chunks in flight are cancelled, the rows written kept: :class:`Stopped`)."""
    from distributed import wait
    client = cluster.client
    slots = cluster.nthreads()
    size = chunk or chunk_size(count, slots)
    window = 2 * slots + 2                  # chunks in flight: the client stays small
    job_future = client.scatter(job, broadcast=True, hash=False)
    items = iter(items)
    pending = set()

    def submit():
        part = [next(items, None) for _ in range(size)]
        part = [p for p in part if p is not None]
        if part:
            pending.add(client.submit(run_chunk, job_future, pack(part), pure=False))
        return bool(part)

    more = True
    try:
        while more and len(pending) < window:
            more = submit()
        while pending:
            if cancel is not None and cancel():
                raise Stopped("the study was stopped")
            try:
                finished, _ = wait(list(pending), timeout=0.2, return_when="FIRST_COMPLETED")
            except TimeoutError:             # (none finished: look at cancel again)
                continue
            for fut in finished:
                pending.discard(fut)
                try:
                    rows = fut.result()
                except Exception as exc:     # the cluster's, not a variant's (those are rows)
                    raise ClusterError(f"the Dask cluster failed a chunk of variants "
                                       f"({type(exc).__name__}: {exc}); the rows written "
                                       f"are kept, and a resume runs the rest") from None
                writer.rows(rows)
                fut.release()
                if progress is not None:
                    progress(writer.done, writer.failed)
                while more and len(pending) < window:
                    more = submit()
    except BaseException:
        for fut in pending:
            fut.cancel()
        raise


def run_study(study, out=None, workers: int | None = None, scheduler: str | None = None,
              resume: bool = False, keep_results: bool = False, progress=None,
              cancel=None, cluster: Cluster | None = None, chunk: int | None = None):
    """Run a study (a Study or a study file's path) and return its :class:`StudyTable`.

    ``out``: the directory of results.csv and study.json (None: a temporary one, gone
    after the table is read).  ``workers``: local worker processes (default one per
    core); ``scheduler``: a running Dask scheduler's address; ``cluster``: a
    :class:`Cluster` to use (and leave open).  ``progress(done, failed, total)`` after
    each chunk; ``cancel()`` true stops the study (:class:`Stopped`; the rows written
    so far stay in results.csv for ``resume``)."""
    import tempfile
    from .spec import Study, read_study
    if not isinstance(study, Study):
        study = read_study(study)
    tmp = None
    if out is None:
        if resume:
            raise UsageError("resume needs the study's directory (out)")
        tmp = tempfile.TemporaryDirectory(prefix="dames-study-")
        out = tmp.name
    out = Path(out)
    try:
        done = _prepare_out(study, out, resume)
        if study.mode != "optimize" and len(done) >= study.count():
            return read_table(out / RESULTS)     # (a resume with nothing left to run)
        own = cluster is None
        cluster = cluster or Cluster(workers, scheduler)
        try:
            job = Job(study.source, study.parameters,
                      tuple((n, m.text) for n, m in study.measures.items()),
                      tuple(study.options.items()), keep_results)
            writer = _Writer(out / RESULTS, out, keep_results)
            writer.done = len(done)
            try:
                if study.mode == "optimize":
                    from .optimize import optimize
                    optimize(study, cluster, job, writer, out, progress, cancel)
                else:
                    total = study.count()
                    items = ((i, v) for i, v in study.values() if i not in done)
                    report = None if progress is None else \
                        (lambda d, f: progress(d, f, total))
                    evaluate(cluster, job, items, total - len(done), writer, report,
                             cancel, chunk)
            finally:
                writer.close()
        finally:
            if own:
                cluster.close()
        return read_table(out / RESULTS)
    finally:
        if tmp is not None:
            tmp.cleanup()


def plain_loop(study) -> list:
    """The study's variants through a plain loop of :func:`dames_core.run` in this
    process (no Dask, no shared topology): (index, values, measures, status, message)
    rows, the reference the cluster's results equal."""
    from .. import api
    rows = []
    base = study.source.base()
    for index, values in study.values():
        try:
            model = study.source.model(base, study.parameters, values)
            results = api.run(model, **study.options)
            series = Series(results, model)
            rows.append((index, values, [m.value(series) for m in study.measures.values()],
                         "ok", ""))
        except DamesError as exc:
            rows.append((index, values, [math.nan] * len(study.measures), "failed",
                         str(exc)))
    return rows
