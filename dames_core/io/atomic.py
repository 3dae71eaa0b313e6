"""Atomic saves: a file is either the old one or the complete new one, never half.

The new content goes to a temporary file in the same folder (so ``os.replace``
is a rename on one file system), is flushed and fsync'ed, then replaces the
target.  On any failure the temporary file is removed and the old file is
left untouched.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def atomic_open(path, mode: str = "w", *, encoding: str | None = "utf-8",
                newline: str | None = "\n"):
    """``with atomic_open(p) as f: f.write(...)`` - replaces ``p`` only when the block succeeds."""
    path = Path(path)
    binary = "b" in mode
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb" if binary else "w",
                       **({} if binary else {"encoding": encoding, "newline": newline})) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        _copy_mode(path, tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    with atomic_open(path, "w") as f:
        f.write(text)


def _copy_mode(target: Path, tmp: str) -> None:
    """mkstemp makes 0600 files; keep the old file's mode, or the usual 0644 for a new one."""
    try:
        mode = target.stat().st_mode & 0o777
    except OSError:
        mode = 0o644
    os.chmod(tmp, mode)
