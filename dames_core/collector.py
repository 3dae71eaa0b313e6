"""Python's cyclic garbage collector, paused while a large model's objects are made.

Reading a 10^5-freedom frame's project or copying its records makes millions of objects
and no reference cycles; each collection their allocations trigger walks every object
of the process (the desktop program's too), a third of such a step's time
(docs/performance.md, "Opening large models").  Paused only around such steps, never
for a run: the objects they make are freed by reference counting as ever.
"""
from __future__ import annotations

import contextlib
import gc


@contextlib.contextmanager
def paused():
    """The collector paused for the block, then restored as it was (paused blocks nest)."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()
