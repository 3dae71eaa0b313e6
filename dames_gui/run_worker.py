"""Runs the core's analysis off the GUI thread.

``dames_core.api.run`` drives the ``iterate`` generator; the worker gives it a
progress callback (one Qt signal per yield) and a cancel flag checked between
yields, which throws ``Cancelled`` into the generator so the partial results
come back.  Every outcome ends in exactly one ``done(results, error)`` signal.

A QThread, not superqt's GeneratorWorker: that one drops the generator on quit
instead of throwing into it (no partial results), would repeat ``api.run``'s
loop, ends a RuntimeError from the analysis with no signal at all, and has no
``wait()`` for closing the window.
"""
from __future__ import annotations

import threading
import time
import weakref

import shiboken6

from PySide6.QtCore import QElapsedTimer, QThread, QTimer, Signal
from PySide6.QtWidgets import QHBoxLayout, QLabel, QProgressBar, QPushButton, QWidget

from dames_core import api
from dames_core.assembly import Assembly, snapshot
from dames_core.errors import DamesError

_LIVE: "weakref.WeakSet[RunWorker]" = weakref.WeakSet()


def live_workers() -> list:
    """Workers whose thread still runs (tests check that none is left behind)."""
    return [w for w in list(_LIVE) if shiboken6.isValid(w) and w.isRunning()]


class RunWorker(QThread):
    progressed = Signal(object)     # dames_core.api.Progress
    done = Signal(object, object)   # (Results or None, DamesError or None)

    def __init__(self, model, parent=None, **options):
        """``model``: a Model or an Assembly (dames_core.prepare's).  A Model is copied
        here, on the GUI thread: the user may go on editing while the run goes."""
        super().__init__(parent)
        self.model = model if isinstance(model, Assembly) else snapshot(model)
        self.options = options
        self._cancel = threading.Event()
        self.started_at = time.monotonic()
        _LIVE.add(self)

    def cancel(self) -> None:
        self._cancel.set()

    def run(self) -> None:
        try:
            results = api.run(self.model, progress=self.progressed.emit,
                              cancel=self._cancel.is_set, **self.options)
        except DamesError as exc:
            self.done.emit(None, exc)
        except Exception as exc:  # noqa: BLE001 - a core bug must reach the user as a message
            wrapped = DamesError(f"the analysis stopped on an internal error: "
                                 f"{type(exc).__name__}: {exc}")
            wrapped.__cause__ = exc
            self.done.emit(None, wrapped)
        else:
            self.done.emit(results, None)


class RunPanel(QWidget):
    """Progress bar, elapsed time and Cancel for the running analysis (status bar)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.bar = QProgressBar()
        self.bar.setMaximumWidth(220)
        self.bar.setFormat("step %v of %m")
        self.elapsed_label = QLabel()
        self.cancel_button = QPushButton("Cancel")
        self.cancel_button.setToolTip("stop the analysis; what is computed so far is kept")
        layout = QHBoxLayout(self)
        layout.setContentsMargins(0, 0, 0, 0)
        for w in (self.bar, self.elapsed_label, self.cancel_button):
            layout.addWidget(w)
        self._clock = QElapsedTimer()
        self._tick = QTimer(self, interval=200)
        self._tick.timeout.connect(self._show_elapsed)
        self.worker: RunWorker | None = None
        self.hide()

    def attach(self, worker: RunWorker) -> None:
        self.worker = worker
        self.bar.setRange(0, 0)    # busy until the first progress tells the total
        self.cancel_button.setEnabled(True)
        self.cancel_button.clicked.connect(worker.cancel)
        self.cancel_button.clicked.connect(lambda: self.cancel_button.setEnabled(False))
        worker.progressed.connect(self.show_progress)
        self._clock.start()
        self._tick.start()
        self._show_elapsed()
        self.show()

    def show_progress(self, p) -> None:
        unit = "iteration" if p.time is None else "step"
        note = f" ({p.note})" if getattr(p, "note", "") else ""
        if p.total:
            self.bar.setRange(0, int(p.total))
            self.bar.setFormat(f"{unit} %v of %m{note}")
        else:
            self.bar.setRange(0, 0)
        self.bar.setValue(int(p.step))
        self.bar.setToolTip((f"t = {p.time:.6g}" if p.time is not None else f"{unit} {p.step}")
                            + note)

    def _show_elapsed(self):
        self.elapsed_label.setText(f"{self._clock.elapsed() / 1000:.1f} s")

    def detach(self, *_):
        """The run ended: the window calls this first of all it does then, so whatever
        hears of the end (``run_finished``) sees the panel gone."""
        self._tick.stop()
        self.cancel_button.clicked.disconnect()
        self.worker = None
        self.hide()
