"""The one door into the core: ``load`` a model, ``run`` its analysis."""
from __future__ import annotations

import dataclasses
import os
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

from . import accel
from .analyses import solver_for
from .assembly import Assembly, prepare
from .errors import Cancelled, DamesError, ModelError, UsageError
from .io import read_model, write_model
from .mechanism.annotate import annotate
from .model import Model, run_option_fields
from .results import Progress, Results


def load(path) -> Model:
    """Read a deck (``.dat``) or a project (``.dames``), whatever its extension says."""
    return read_model(Path(path))


def save(model: Model, path) -> None:
    """Write a project (``.dames``) or a deck (``.dat``), atomically."""
    write_model(model, Path(path))


def options_for(model: Model, overrides: dict) -> dict:
    """The run options: the project's settings, overridden by the caller's keywords."""
    # the fields one by one: asdict() would deep-copy the gui layout only to drop it
    # (every other setting is a number, a flag or a name)
    names, values = run_option_fields(type(model.settings))
    opts = dict(zip(names, values(model.settings)))
    unknown = sorted(set(overrides) - set(opts))
    if unknown:
        raise UsageError(f"unknown run option(s): {', '.join(unknown)}; "
                         f"known: {', '.join(sorted(opts))}")
    opts.update({k: v for k, v in overrides.items() if v is not None})
    return opts


def iterate(model: Model | Assembly, *, single_blas_thread: bool = True,
            **options) -> Iterator[Progress]:
    """The analysis as a generator of Progress; its return value is the Results.

    ``model``: a Model, prepared first (:func:`~dames_core.assembly.prepare`: a model
    with errors raises :class:`ModelError`, listing all), or an Assembly.
    ``single_blas_thread``: the run's linear algebra on one BLAS thread
    (:func:`one_blas_thread`); False leaves the BLAS libraries' threads as they are.
    While a compiled accelerator that applies compiles in the background, the
    progress says so (``Progress.note``) and the Results name it in
    ``info["compiling"]`` (:mod:`dames_core.accel`).
    """
    assembly = model if isinstance(model, Assembly) else _prepared(model)
    opts = options_for(assembly.model, options)
    gen = solver_for(assembly.kind)(assembly, opts)
    gen = _annotated(assembly, _noting_compilation(gen))
    return _one_blas_thread_for(gen) if single_blas_thread else gen


def _annotated(assembly, gen):
    """The run's results (and a failure's partial ones) in the model's own names
    (:func:`dames_core.mechanism.annotate.annotate`)."""
    try:
        results = yield from gen
    except DamesError as exc:
        annotate(assembly, getattr(exc, "partial", None))
        raise
    annotate(assembly, results)
    return results


def _noting_compilation(gen):
    """``gen`` (an analysis), each step inside :func:`accel.deferring`: its progress
    carries the note of the accelerators compiling in the background, its Results
    (also partial ones) their names in ``info["compiling"]``."""
    names = set()

    def step(method, *args):
        with accel.deferring() as found:
            try:
                return method(*args)
            finally:
                names.update(found)
    try:
        p = step(next, gen)
        while True:
            if names:
                p = dataclasses.replace(p, note=accel.while_compiling(names))
            try:
                yield p
            except GeneratorExit:
                gen.close()
                raise
            except BaseException as exc:      # Cancelled from run(): the analysis's own
                p = step(gen.throw, exc)
            else:
                p = step(next, gen)
    except StopIteration as stop:
        return _noted(stop.value, names)
    except DamesError as exc:
        _noted(getattr(exc, "partial", None), names)
        raise


def _noted(results, names):
    if names and results is not None:
        results.info["compiling"] = ", ".join(sorted(names))
    return results


def _prepared(model: Model) -> Assembly:
    problems, assembly = prepare(model)
    if assembly is None:
        raise ModelError([p for p in problems if p.severity == "error"])
    return assembly


def _one_blas_thread_for(gen):
    with one_blas_thread():
        return (yield from gen)


_process_blas_limit = None   # limit_blas_threads's threadpoolctl limit, kept for the process


def limit_blas_threads() -> None:
    """One BLAS thread for the rest of the process (``dames`` and ``dames-gui`` call it
    first; see :func:`one_blas_thread` for why).  The environment variable holds a BLAS
    loaded later to it too (scipy's own OpenBLAS comes with scipy.linalg)."""
    global _process_blas_limit
    if _process_blas_limit is None:
        os.environ["OPENBLAS_NUM_THREADS"] = "1"
        from threadpoolctl import threadpool_limits
        _process_blas_limit = threadpool_limits(1, user_api="blas")


_blas_lock = threading.Lock()
_blas = dict(controller=None, limiter=None, users=0)


@contextmanager
def one_blas_thread():
    """The BLAS libraries on one thread while any run is inside (concurrency-safe: the
    first run in sets the limit, the last one out restores the libraries' own).

    The systems of a time step are small: OpenBLAS's default thread pool made a
    128 x 128 Cholesky hundreds of times slower on a loaded 2-core machine
    (docs/performance.md).  The libraries are those loaded at the first run (numpy's
    and scipy's, imported with dames_core).  The ``dames`` and ``dames-gui`` commands
    also limit BLAS to one thread for the whole process."""
    with _blas_lock:
        if _blas["users"] == 0:
            if _blas["controller"] is None:
                from threadpoolctl import ThreadpoolController
                _blas["controller"] = ThreadpoolController()
            _blas["limiter"] = _blas["controller"].limit(limits=1, user_api="blas")
        _blas["users"] += 1
    try:
        yield
    finally:
        with _blas_lock:
            _blas["users"] -= 1
            if _blas["users"] == 0:
                _blas["limiter"].restore_original_limits()
                _blas["limiter"] = None


def run(model: Model | Assembly, *, progress: Callable[[Progress], None] | None = None,
        cancel: Callable[[], bool] | None = None, single_blas_thread: bool = True,
        **options) -> Results:
    """Run the analysis (chosen by kd and npc) of a Model, an Assembly or a model file
    to the end.

    ``progress(p)`` is called at every step; when ``cancel()`` turns true the run
    stops and :class:`Cancelled` carries the partial results.  ``options`` are the run
    settings (:func:`options_for`), e.g. ``modes=3``: the three lowest natural
    frequencies and mode shapes at every output step and the quasi-static check
    (:mod:`dames_core.modes`, with ``quasi_static_ratio``).
    """
    if isinstance(model, (str, Path)):
        model = load(model)
    gen = iterate(model, single_blas_thread=single_blas_thread, **options)
    last = None
    try:
        while True:
            p = next(gen)
            last = p
            if progress is not None:
                progress(p)
            if cancel is not None and cancel():
                partial = _close_for_partial(gen)
                raise Cancelled(f"the run was cancelled at step {p.step}", partial=partial)
    except StopIteration as stop:
        return stop.value
    except KeyboardInterrupt:
        partial = _close_for_partial(gen)
        raise Cancelled(f"the run was interrupted at step {last.step if last else 0}",
                        partial=partial) from None


def _close_for_partial(gen):
    """Ask a generator for its partial results: throw Cancelled into it."""
    try:
        gen.throw(Cancelled())
    except Cancelled as exc:
        return exc.partial
    except StopIteration as stop:
        return stop.value
    except DamesError as exc:
        return getattr(exc, "partial", None)
    return None
