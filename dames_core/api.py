"""The one door into the core: ``load`` a model, ``run`` its analysis."""
from __future__ import annotations

import functools
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

from .errors import Cancelled, DamesError, ModelError, UsageError
from .model import Model, run_option_fields
from .results import Results


@dataclass
class Progress:
    """What an analysis reports as it goes (one per output step or iteration)."""

    step: int            # output steps done (or iteration number for kd = 3)
    total: int | None    # expected number of steps, None when unknown
    time: float | None   # the current time (None for kd = 3)
    message: str = ""
    partial: Results | None = None   # set on request only (costly); GUI previews


def load(path) -> Model:
    """Read a deck (``.dat``) or a project (``.dames``), whatever its extension says."""
    from .io import read_model
    return read_model(Path(path))


def save(model: Model, path) -> None:
    """Write a project (``.dames``) or a deck (``.dat``), atomically."""
    from .io import write_model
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


def iterate(model: Model, **options) -> Iterator[Progress]:
    """The analysis as a generator of Progress; its return value is the Results.

    Validates first: a model with errors raises :class:`ModelError`, listing all.
    """
    checks, analyses, VALIDATED = _analysis_modules()
    kept = {}
    problems = [p for p in checks.validate(model, keep=kept) if p.severity == "error"]
    if problems:
        raise ModelError(problems)
    opts = options_for(model, options)
    # the run starts from validate's geometry and freedom roles (Setup): at 1e5
    # freedoms each costs ~0.3 s to build again; the model is a snapshot from here on
    opts[VALIDATED] = dict(kept, model=model)
    solve = analyses.solver_for(model.kind)
    return _single_threaded_blas(solve(model, opts))


@functools.cache
def _analysis_modules():
    """(dames_core.validate, dames_core.analyses, Setup's hand-over key), imported on the
    first run (they import this module) and kept: an import statement costs ~10 us of a
    short run, cold (the modules, not their functions: a test may replace those)."""
    from . import analyses, validate
    from .analyses.common import VALIDATED
    return validate, analyses, VALIDATED


def _single_threaded_blas(gen):
    """Run the analysis with one BLAS thread.

    The systems of a time step are small: with OpenBLAS's threads a 128 x 128
    Cholesky took 235 ms on a loaded 2-core machine instead of 0.7 ms.
    """
    blas, thread_counts = _blas_controller()
    if all(count() == 1 for count in thread_counts):
        return (yield from gen)   # one thread already: limit() would cost more than the run
    with blas.limit(limits=1):
        return (yield from gen)


_blas = None   # (the BLAS libraries' ThreadpoolController, their thread-count getters,
#                len(sys.modules) at its scan)


def _blas_controller():
    """The loaded BLAS libraries and a getter of each one's thread count, scanned once
    rather than at every run.

    threadpoolctl's scan of the loaded libraries costs ~1 ms, more than a short run
    itself; a library can only come with a new module, so a changed module count
    scans again.  An OpenBLAS's count is read by its own C function (threadpoolctl's
    property finds the symbol again at every call: ~20 us of a short run, cold).
    """
    global _blas
    count = len(sys.modules)
    if _blas is None or _blas[2] != count:
        from threadpoolctl import ThreadpoolController
        blas = ThreadpoolController().select(user_api="blas")
        _blas = (blas, tuple(map(_thread_count, blas.lib_controllers)), len(sys.modules))
    return _blas[:2]


def _thread_count(lib):
    """A function of no arguments giving the thread count of the BLAS ``lib``."""
    if getattr(lib, "internal_api", None) == "openblas":
        name = "omp_get_max_threads" if getattr(lib, "threading_layer", None) == "openmp" \
            else "openblas_get_num_threads"
        get = getattr(lib, "_get_symbol", lambda name: None)(name)
        if get is not None:
            return get
    return lib.get_num_threads


def run(model: Model, *, progress: Callable[[Progress], None] | None = None,
        cancel: Callable[[], bool] | None = None, **options) -> Results:
    """Run the model's analysis (chosen by kd and npc) to the end.

    ``progress(p)`` is called at every step; when ``cancel()`` turns true the run
    stops and :class:`Cancelled` carries the partial results.
    """
    if isinstance(model, (str, Path)):
        model = load(model)
    gen = iterate(model, **options)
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
