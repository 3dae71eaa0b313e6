"""DAMES's on-disk cache: small files keyed by a hash of what made them, kept between
runs and processes (issue 20: a new process should not pay again for what an earlier
one made).

Where: ``$DAMES_CACHE_DIR`` when set; else the user cache directory,
``platformdirs.user_cache_dir("dames")`` when platformdirs is installed, else
``$XDG_CACHE_HOME/dames`` or ``~/.cache/dames``.  ``DAMES_CACHE=0`` (or no, off,
false) turns the cache off: nothing is read or written.

An entry is written atomically (a temporary file in the same folder, renamed over
it), so a reader sees the old entry or the whole new one.  An entry that cannot be
read or parsed is ignored (a miss; the next write replaces it), and a cache that
cannot be written (a read-only home) is skipped: the cache only saves time, it never
decides a result.  Keys hash the DAMES version with the caller's parts, so an
upgrade never reads an older version's entries.
"""
from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

_OFF = ("0", "no", "off", "false")


def enabled() -> bool:
    """Whether the cache may be read and written (``DAMES_CACHE``)."""
    return os.environ.get("DAMES_CACHE", "1").strip().lower() not in _OFF


def directory() -> Path:
    """The cache's folder (not created here; see the module docstring for where)."""
    own = os.environ.get("DAMES_CACHE_DIR")
    if own:
        return Path(own)
    try:
        from platformdirs import user_cache_dir
    except ImportError:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join("~", ".cache")
        return Path(base).expanduser() / "dames"
    return Path(user_cache_dir("dames", appauthor=False))


def version() -> str:
    from .. import __version__
    return __version__


def key(*parts: str) -> str:
    """A hex digest of the DAMES version and ``parts`` (each a str)."""
    h = hashlib.sha256(version().encode())
    for p in parts:
        h.update(b"\0")
        h.update(p.encode())
    return h.hexdigest()


def path(kind: str, name: str) -> Path:
    """Where entry ``name`` of ``kind`` (a subfolder: ``derived``, ``kernels``) lives."""
    return directory() / kind / name


def read_json(kind: str, k: str):
    """The entry ``k`` of ``kind`` as JSON, or None: missing, unreadable, corrupt, or
    the cache off."""
    if not enabled():
        return None
    try:
        with open(path(kind, f"{k}.json"), encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError, UnicodeError):
        return None


def write_json(kind: str, k: str, value) -> bool:
    """Store ``value`` as entry ``k`` of ``kind``, atomically; False when the cache is off
    or cannot be written."""
    if not enabled():
        return False
    from ..io.atomic import atomic_write_text
    target = path(kind, f"{k}.json")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(target, json.dumps(value))
    except (OSError, TypeError, ValueError):
        return False
    return True


__all__ = ["enabled", "directory", "key", "path", "read_json", "write_json"]
