"""Compiling the numba kernels of the compiled accelerators in the background.

A compiled accelerator (:data:`dames_core.accel.ACCELERATORS`, ``compiled``) runs only
when its kernels are *ready*: compiled before and in numba's disk cache, so that a run
loads them in a moment.  Until then the registry starts this module in a separate
process (:func:`start`) and the run takes the reference path (issue 20: the very first
forward run after installing waited 20-40 s for numba; no run may wait for it now).
The next run finds the kernels ready and uses them.

Why a process, not a thread: a command-line run ends long before numba does (a thread
would die with it, and every run would start again), and numba's compiler holds the
GIL, which would slow the run it should not delay.  The process runs at a lower
priority, and outlives the run that started it.

The record of readiness is a *stamp* (a file in the DAMES cache folder,
:mod:`dames_core.compiled.cache`, kind ``kernels``) that the compiling process writes
when its kernels are in numba's cache: the index files numba wrote, with their sizes
and times.  Its name hashes what decides the kernels: the kernel module's source,
numba's and Python's versions and numba's cache folder (``NUMBA_CACHE_DIR``), so an
upgrade, an edit or another cache folder is a new stamp.  The stamp is read whether
or not ``DAMES_CACHE`` is on: it records numba's cache, it is not DAMES's.  A
``.lock`` file (the compiling process's pid) keeps one process per stamp; a
``.failed`` file (the error) keeps a kernel that cannot compile from being tried by
every run (delete it to try again).
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib
import importlib.util
import json
import os
import subprocess
import sys
import time
import traceback
from pathlib import Path

from ..compiled import cache

_ROOT = Path(__file__).resolve().parent.parent.parent    # the folder holding dames_core
_KIND = "kernels"

#: accelerator name -> the module whose kernels it runs (each has ``warm_up()``: it
#: calls every kernel with the types of a run, so numba compiles and caches them)
KERNELS = {"tree-dop853": "dames_core.accel.tree_dop853",
           "sparse-cholesky": "dames_core.accel.sparse_cholesky"}

#: the compiling process's program (not ``-m``: the package imports this module first)
_MAIN = "import sys; from dames_core.accel.background import main; sys.exit(main())"

_ready: set = set()          # stamps found ready in this process (they stay ready)
_started: dict = {}          # name -> the Popen this process started
_compiling_here = False      # True inside the compiling process: its kernels may run


def numba_available() -> bool:
    """Whether numba is installed (found, not imported: importing it costs a new
    process half a second)."""
    return importlib.util.find_spec("numba") is not None


def _version(dist: str) -> str:
    try:
        from importlib.metadata import version
        return version(dist)
    except Exception:
        return "?"


_stamps: dict = {}


def stamp_name(name: str) -> str:
    """The stamp's key of accelerator ``name`` (see the module docstring)."""
    numba_dir = os.environ.get("NUMBA_CACHE_DIR", "")
    k = _stamps.get((name, numba_dir))
    if k is None:
        spec = importlib.util.find_spec(KERNELS[name])
        try:
            source = hashlib.sha256(Path(spec.origin).read_bytes()).hexdigest()
        except (OSError, AttributeError, TypeError):
            source = "?"
        k = _stamps[(name, numba_dir)] = cache.key(
            "kernels-1", name, source, _version("numba"), sys.version, numba_dir,
            str(spec.origin if spec else ""))
    return k


def _file(name: str, suffix: str) -> Path:
    return cache.path(_KIND, stamp_name(name) + suffix)


def ready(name: str) -> bool:
    """Whether accelerator ``name``'s kernels are compiled and in numba's cache (its
    stamp names index files that are there, unchanged), or were compiled in this
    process."""
    if _compiling_here:
        return True
    k = stamp_name(name)
    if k in _ready:
        return True
    try:
        stamp = json.loads(_file(name, ".json").read_text(encoding="utf-8"))
        for path, size, mtime in stamp["index"]:
            st = os.stat(path)
            if (st.st_size, st.st_mtime_ns) != (size, mtime):
                return False
    except (OSError, ValueError, KeyError, TypeError):
        return False
    _ready.add(k)
    return True


def failed(name: str) -> str | None:
    """The error of an earlier compilation of ``name``'s kernels that failed, or None."""
    try:
        return _file(name, ".failed").read_text(encoding="utf-8") or "failed"
    except OSError:
        return None


def running(name: str) -> bool:
    """Whether a process compiles ``name``'s kernels now (its lock names a live pid)."""
    return _live_pid(_file(name, ".lock")) is not None


def _live_pid(lock: Path):
    try:
        pid = int(lock.read_text().strip() or "0")
    except (OSError, ValueError):
        return None
    if pid <= 0:
        return None
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except PermissionError:
        return pid
    if pid in (p.pid for p in _started.values()):
        p = next(p for p in _started.values() if p.pid == pid)
        if p.poll() is not None:
            return None           # ended (a zombie of ours until polled)
    return pid


def start(name: str) -> bool:
    """Start compiling ``name``'s kernels in a background process unless one runs or
    an earlier one failed; True when one is compiling now."""
    if failed(name) is not None:
        return False
    lock = _file(name, ".lock")
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            if _live_pid(lock) is not None:
                return True           # another process compiles them
            with contextlib.suppress(OSError):
                lock.unlink()         # a stale lock: its process died
        except OSError:
            return False
    else:
        return running(name)
    with os.fdopen(fd, "w") as f:
        f.write(str(os.getpid()))
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1",
               PYTHONPATH=os.pathsep.join(filter(None, [str(_ROOT),
                                                        os.environ.get("PYTHONPATH")])))
    log = _file(name, ".log")
    try:
        with open(log, "w") as err:
            p = subprocess.Popen([sys.executable, "-c", _MAIN, name],
                                 stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                 stderr=err, env=env, cwd=str(_ROOT),
                                 start_new_session=True)
    except OSError:
        with contextlib.suppress(OSError):
            lock.unlink()
        return False
    lock.write_text(str(p.pid))
    _started[name] = p
    return True


def started() -> dict:
    """{name: pid} of the compiling processes this process started."""
    return {k: p.pid for k, p in _started.items()}


def stop_started() -> None:
    """End the compiling processes this process started (tests; they would otherwise
    finish on their own) and remove their locks."""
    for name, p in list(_started.items()):
        if p.poll() is None:
            p.kill()
        p.wait()
        with contextlib.suppress(OSError):
            if _file(name, ".lock").read_text().strip() == str(p.pid):
                _file(name, ".lock").unlink()
        del _started[name]


def wait_idle(timeout: float = 600.0) -> bool:
    """Wait until no process compiles any accelerator's kernels (with this process's
    environment: its cache folders); False on the timeout."""
    end = time.monotonic() + timeout
    while any(running(n) for n in KERNELS):
        if time.monotonic() > end:
            return False
        time.sleep(0.2)
    return True


# -- the compiling process -------------------------------------------------------------
def compile_now(name: str) -> None:
    """Compile and cache ``name``'s kernels here and now, and write the stamp (the
    compiling process's work; tests call it to have the kernels ready)."""
    global _compiling_here
    was, _compiling_here = _compiling_here, True
    try:
        module = importlib.import_module(KERNELS[name])
        module.warm_up()
    finally:
        _compiling_here = was
    index = []
    for obj in vars(module).values():
        c = getattr(getattr(obj, "_cache", None), "_cache_file", None)
        path = getattr(c, "_index_path", None)
        if path and getattr(obj, "signatures", None):
            st = os.stat(path)       # numba saves the index with the first overload
            index.append([path, st.st_size, st.st_mtime_ns])
    if not index:
        raise RuntimeError("numba cached none of the kernels (no writable cache folder?)")
    target = _file(name, ".json")
    target.parent.mkdir(parents=True, exist_ok=True)
    from ..io.atomic import atomic_write_text
    atomic_write_text(target, json.dumps(dict(accelerator=name, index=index)))
    _ready.add(stamp_name(name))


def main(argv=None) -> int:
    """The compiling process (``python -c _MAIN NAME``): compile NAME's kernels at a
    low priority, write the stamp or the ``.failed`` file, remove the lock."""
    name = (argv if argv is not None else sys.argv[1:])[0]
    with contextlib.suppress(OSError, AttributeError):
        os.nice(10)
    try:
        compile_now(name)
        code = 0
    except Exception:
        text = traceback.format_exc()
        with contextlib.suppress(OSError):
            _file(name, ".failed").write_text(text, encoding="utf-8")
        print(text, file=sys.stderr)
        code = 1
    finally:
        lock = _file(name, ".lock")
        with contextlib.suppress(OSError, ValueError):
            if int(lock.read_text().strip() or "0") in (os.getpid(), os.getppid()):
                lock.unlink()
    return code

