"""The accelerators: other, quicker ways to one analysis step, and the one place that
picks them.

An accelerator computes what a reference path of the analyses computes (the numpy
code in geometry.py, kinematics.py, dynamics.py, structure.py, integrators.py), with
the same results to rounding; the reference is what it is tested against
(tests/test_accelerators.py runs every registered accelerator on and off).

:data:`ACCELERATORS` names each one: what it accelerates and its ``applies`` (a test
on public fields of the Assembly, the run's pieces and options).  An analysis asks
:func:`choose` (name, applies' arguments), which is :func:`enabled` and ``applies``
together, and :func:`record` names the accelerators a run used in its
``Results.info["accelerator"]``.

``DAMES_JIT=0`` (or no, off, false) in the environment turns every accelerator off:
the reference paths run everywhere.  The compiled ones (numba) are also off when
numba cannot be imported.

No run waits for numba to compile (issue 20): a compiled accelerator runs only when
its kernels are ready in numba's disk cache (:mod:`~dames_core.accel.background`).
Where one applies but is not ready, :func:`choose` starts its compilation in a
background process and says no: the run takes the reference path, and the next run
the kernels.  The accelerator's ``while_compiling`` sentence goes to the run's
progress (``Progress.note``) and its name to ``Results.info["compiling"]``
(:func:`deferring` collects them for :func:`dames_core.api.iterate`).

Nor does a short one-shot run pay for loading compiled kernels (issue 20, "the first
run"): importing numba and loading a kernel module from its cache costs a new process
about a second, more than the reference path takes for a small model over a short
span.  An accelerator's ``one_shot`` (on the same arguments as ``applies``) says when a
run is that short; the first such run of a process takes the reference path, imports no
numba and starts no compilation.  The kernels serve a short run where they are already
loaded in this process (they cost nothing more), and from a process's second short run
on (a desktop session, a study's worker, a benchmark's repeats: the load pays off).
"""
from __future__ import annotations

import os
import sys
import threading
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Callable

from . import background, batch, cholesky, tree

_OFF = ("0", "no", "off", "false")


@dataclass(frozen=True)
class Accelerator:
    name: str
    accelerates: str          #: the reference path it replaces
    applies: Callable[..., bool]
    compiled: bool            #: needs numba
    #: what a run's progress says while the kernels compile (compiled ones)
    while_compiling: str = ""
    #: (compiled ones) a test on ``applies``' arguments: the run is too short to pay for
    #: loading the kernels into a process that has not loaded them (module docstring)
    one_shot: Callable[..., bool] | None = None


#: a forward run is *short* (``short_forward_run``) up to this many output steps, this
#: simulated span (time units of the deck: seconds in every shipped example) and this
#: many elements.  Why: loading numba and the kernels into a new process costs more than
#: such a run on the reference path takes (docs/performance.md, "First run"); the
#: integrator's step count is not known before the run, so the span stands in for it
SHORT_ROWS, SHORT_SPAN, SHORT_ELEMENTS = 2000, 10.0, 12


def short_forward_run(assembly, opts=None, eom=None) -> bool:
    """Whether a forward run of ``assembly`` is short (SHORT_ROWS, SHORT_SPAN,
    SHORT_ELEMENTS), from its characteristic data."""
    c = assembly.model.char
    dt, tt = float(c.dt), float(c.tt)
    rows = tt / dt + 1 if dt > 0 and tt > 0 else 1
    return rows <= SHORT_ROWS and tt <= SHORT_SPAN and int(c.nel) <= SHORT_ELEMENTS


ACCELERATORS = {a.name: a for a in (
    Accelerator("kinematic-batch",
                "kinematic analysis's time steps (kinematics.prescribed_states): "
                "Newton, velocities and accelerations of many steps at once",
                batch.applies, compiled=False),
    Accelerator("tree-dop853",
                "forward dynamics of an all-primary model under constant loads "
                "(dynamics.EquationsOfMotion.free_accelerations under "
                "integrators.integrate's DOP853): the right-hand side and scipy's "
                "DOP853 compiled together",
                tree.applies, compiled=True,
                while_compiling="compiling the fast integrator in the background; this "
                                "run uses the numpy path",
                one_shot=short_forward_run),
    Accelerator("sparse-cholesky",
                "K X = P of a large positive definite structure (structure.Structure's "
                "SuperLU): nested dissection and a multifrontal Cholesky",
                cholesky.applies, compiled=True,
                while_compiling="compiling the sparse Cholesky in the background; this "
                                "run uses SuperLU"),
)}

_numba = None      # whether numba imports, once tried


def _switched_off() -> bool:
    return os.environ.get("DAMES_JIT", "1").strip().lower() in _OFF


def enabled(name: str) -> bool:
    """Whether accelerator ``name`` may run now: not switched off (DAMES_JIT), and for
    a compiled one numba importable and its kernels ready (compiled and cached)."""
    acc = ACCELERATORS[name]
    return not _switched_off() and (not acc.compiled or (background.ready(name)
                                                         and _numba_imports()))


def _numba_imports() -> bool:
    global _numba
    if _numba is None:
        try:
            import numba  # noqa: F401
            _numba = True
        except ImportError:
            _numba = False
    return _numba


def loaded(name: str) -> bool:
    """Whether compiled accelerator ``name``'s kernel module is loaded in this process."""
    return background.KERNELS[name] in sys.modules


def load(name: str) -> bool:
    """Load compiled accelerator ``name``'s kernel module (and numba) into this process
    where it is enabled: from then on short runs take it too (a long session that
    wants it, the accelerator tests on small models).  Whether it is loaded now."""
    if enabled(name) and not loaded(name):
        import importlib
        importlib.import_module(background.KERNELS[name])
    return loaded(name)


def choose(name: str, *args, **kwargs) -> bool:
    """Whether the analysis should take accelerator ``name`` here: it is enabled and
    its ``applies(*args, **kwargs)``.  numba is imported here, for a compiled
    accelerator that applies and whose kernels are ready, and not before: loading it
    is the largest start-up cost of a run, and a run that cannot use a compiled
    kernel should not pay it.  A short one-shot run (the accelerator's ``one_shot``,
    its kernels not loaded here) takes the reference path and starts nothing.  One
    that applies but is not ready starts compiling in the background
    (:mod:`~dames_core.accel.background`) and is noted (:func:`deferring`)."""
    acc = ACCELERATORS[name]
    if _switched_off() or not acc.applies(*args, **kwargs):
        return False
    if not acc.compiled:
        return True
    if acc.one_shot is not None and not loaded(name) and acc.one_shot(*args, **kwargs):
        # the first short run of a process stays off numba (a one-shot `dames run`); a
        # second shows a process that runs again (a session, a study's worker, a
        # benchmark's repeats), where loading the kernels pays for itself
        _short_runs[name] = _short_runs.get(name, 0) + 1
        if _short_runs[name] == 1:
            return False
    if background.ready(name):
        return _numba_imports()
    if _numba is not False and background.numba_available() and background.start(name):
        for noted in getattr(_deferred, "stack", ()):
            noted.add(name)
    return False


_deferred = threading.local()     # .stack: the sets deferring() collects into
_short_runs: dict = {}            # name -> short runs that asked before its kernels loaded


@contextmanager
def deferring():
    """``with deferring() as names:`` the compiled accelerators that :func:`choose`
    found compiling (in the background) inside the block, on this thread."""
    names = set()
    stack = _deferred.__dict__.setdefault("stack", [])
    stack.append(names)
    try:
        yield names
    finally:
        stack.remove(names)


def while_compiling(names) -> str:
    """The progress note of the accelerators ``names`` compiling in the background."""
    return "; ".join(ACCELERATORS[n].while_compiling for n in sorted(names))


def record(info: dict, name: str) -> None:
    """Name accelerator ``name`` in a run's ``info["accelerator"]`` (names joined by
    ', ' when a run used more than one)."""
    names = set(filter(None, (info.get("accelerator") or "").split(", "))) | {name}
    info["accelerator"] = ", ".join(sorted(names))


__all__ = ["ACCELERATORS", "Accelerator", "choose", "enabled", "record", "deferring",
           "while_compiling", "load", "loaded", "short_forward_run"]
