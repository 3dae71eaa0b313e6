"""The simulation window (thesis 4.3, Figure 11.D): the mechanism animated from the results.

The drawing is part 1's ``MechanismView`` (virtual elements dashed, numbered joints,
ground marks, mass discs scaled by mass); each frame only moves its items.  Play
runs in real time times the speed (0.1x to 10x; for kd = 3 one iteration per
second), with loop, single steps and a time slider.  Traces draw the chosen joints'
paths up to the current time; the view is fitted once to the whole motion.  Where
the analysis computed elastic deflections, they can be drawn exaggerated by a scale
factor over the rigid drawing, and the diagrams on the structure (normal force, shear,
bending moment, the deflected shape: ``structure_view``) at the frame shown.  A run with
natural frequencies (option ``modes``) can show mode k: its shape at the frame shown,
swinging on its own timer, scaled to a tenth of the motion's size.  The animation exports
to GIF or MP4, a frame to PNG.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QElapsedTimer, Qt, QTimer
from PySide6.QtWidgets import (QCheckBox, QComboBox, QDoubleSpinBox, QFileDialog,
                               QHBoxLayout, QLabel, QSpinBox,
                               QMainWindow, QSlider, QSplitter, QToolButton, QVBoxLayout,
                               QWidget)

from dames_core.diagrams import StructureDiagrams, has_diagrams
from dames_core.errors import DamesError

from .. import exporting, messages
from .check_list import CheckListModel, check_list_view
from .mechanism_view import Configuration, MechanismView
from .plots import colour
from .result_series import document_assembly, joint_deflections, joint_rows
from .structure_view import KINDS, StructureDrawing, nice_scale

SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0)
FRAME_MS = 33                      # about 30 frames a second on screen
MAX_EXPORT_FRAMES = 300            # longer runs are exported with every k-th step
DEFLECTED_PEN = pg.mkPen((213, 94, 0), width=2)


class AnimatedMechanismView(MechanismView):
    """The mechanism drawing plus an overlay of the deflected shape (additive)."""

    def __init__(self, parent=None):
        super().__init__(parent)
        self.deflected = pg.PlotCurveItem(connect="pairs", pen=DEFLECTED_PEN)
        self.deflected.setZValue(5)
        self.addItem(self.deflected)

    def set_overlay(self, positions) -> None:
        """Elastic elements drawn at these joint positions (None: no overlay)."""
        if positions is None or self.model is None:
            self.deflected.setData([], [])
            return
        index = {j.jn: i for i, j in enumerate(self.model.joints)}
        segs = []
        for e in self.model.elements:
            ends = None if e.is_virtual else self._ends(e, index, positions)
            segs.extend(ends or [])
        self._lines(self.deflected, segs)


class SimulationWindow(QMainWindow):
    """``SimulationWindow(results, model)``; see the module docstring."""

    def __init__(self, results, model, document=None, parent=None):
        if results.n == 0:
            raise DamesError("the results have no output steps to animate")
        super().__init__(parent)
        self.setObjectName("DAMESSimulationWindow")
        self.results, self.model, self.document = results, model, document
        # results rows -> model.joints order (the drawing's order)
        self.order = joint_rows(results, model)
        self.pos = results.joint_pos[:, self.order]
        defl = joint_deflections(results, model, document_assembly(document, model))
        self.defl = None if defl is None or _rigid(model) else defl[:, self.order]
        self.t = np.asarray(results.t, dtype=float)
        self.frame = 0
        self.clock = float(self.t[0]) if results.n else 0.0
        self._elapsed = QElapsedTimer()
        self.timer = QTimer(self, interval=FRAME_MS)
        self.timer.timeout.connect(self._tick)
        self._build()
        self.view.set_model(model, Configuration(self.pos[0], "", results.q[0]))
        self.traces: dict[int, pg.PlotCurveItem] = {}
        # in the view box's own pixels (top left), so no view range or aspect clips it
        self.time_text = pg.TextItem(color=(0, 0, 0), anchor=(0, 0))
        self.time_text.setParentItem(self.view.getViewBox())
        self.time_text.setPos(4, 2)
        self.fit_all()
        self.set_frame(0)
        self.setWindowTitle(f"Simulation - {model.title.strip() or 'untitled'} - DAMES")
        self.resize(1100, 750)

    # -- layout ------------------------------------------------------------------------
    def _build(self):
        self.view = AnimatedMechanismView()
        self.play_button = QToolButton(text="Play", checkable=True)
        self.play_button.toggled.connect(lambda on: self.play() if on else self.pause())
        self.back_button = QToolButton(text="◀ Step")
        self.back_button.clicked.connect(lambda: self.step(-1))
        self.step_button = QToolButton(text="Step ▶")
        self.step_button.clicked.connect(lambda: self.step(1))
        self.slider = QSlider(Qt.Horizontal, minimum=0, maximum=max(self.results.n - 1, 0))
        self.slider.valueChanged.connect(self._slider_moved)
        self.speed_box = QComboBox()
        for s in SPEEDS:
            self.speed_box.addItem(f"{s:g}x", s)
        self.speed_box.setCurrentIndex(SPEEDS.index(1.0))
        self.loop_box = QCheckBox("Loop")
        self.time_label = QLabel()
        controls = QHBoxLayout()
        for w in (self.play_button, self.back_button, self.step_button):
            controls.addWidget(w)
        controls.addWidget(self.slider, 1)
        controls.addWidget(self.time_label)
        controls.addWidget(QLabel("Speed"))
        controls.addWidget(self.speed_box)
        controls.addWidget(self.loop_box)

        side = QWidget()
        col = QVBoxLayout(side)
        col.addWidget(QLabel("Trace the paths of joints:"))
        mech = self.model.mechanism
        names = (mech.joint_names if mech is not None else
                 [f"joint {j.jn}" for j in self.model.joints])
        self.trace_model = CheckListModel(self)      # one row a joint, any number of them
        self.trace_model.set_items(names)
        self.trace_list = check_list_view(self.trace_model)
        self.trace_model.checked_changed.connect(self._traces_ticked)
        col.addWidget(self.trace_list, 1)
        self.deflection_box = QCheckBox("Show elastic deflections, scale")
        self.scale_box = QDoubleSpinBox(decimals=2, minimum=0.01, maximum=1e12,
                                        value=self.default_scale())
        self.scale_box.setStepType(QDoubleSpinBox.AdaptiveDecimalStepType)
        has = self.defl is not None
        self.deflection_box.setEnabled(has)
        self.scale_box.setEnabled(has)
        if not has:
            self.deflection_box.setToolTip(
                "a mechanism of rigid links: no elastic deflections to draw" if _rigid(self.model)
                else "this analysis computed no elastic deflections")
        self.deflection_box.toggled.connect(lambda _: self.set_frame(self.frame))
        self.scale_box.valueChanged.connect(lambda _: self.set_frame(self.frame))
        col.addWidget(self.deflection_box)
        col.addWidget(self.scale_box)
        # the diagrams on the structure at the current frame (built when first shown)
        self.diagrams_box = QCheckBox("Show diagrams on the structure")
        self.diagram_kind = QComboBox()
        for key, title in KINDS.items():
            self.diagram_kind.addItem(title, key)
        has = has_diagrams(self.results, self.model)
        self.diagrams_box.setEnabled(has)
        self.diagram_kind.setEnabled(has)
        if not has:
            self.diagrams_box.setToolTip("this analysis computed no element loads")
        self.diagrams_box.toggled.connect(lambda _: self.set_frame(self.frame))
        self.diagram_kind.currentIndexChanged.connect(lambda _: self.set_frame(self.frame))
        col.addWidget(self.diagrams_box)
        col.addWidget(self.diagram_kind)
        self.structure = None           # (StructureDiagrams, StructureDrawing) once shown
        self._build_modes(col)

        centre = QWidget()
        lay = QVBoxLayout(centre)
        lay.addWidget(self.view, 1)
        lay.addLayout(controls)
        split = QSplitter()
        split.addWidget(side)
        split.addWidget(centre)
        split.setStretchFactor(1, 1)
        split.setSizes([220, 880])
        self.setCentralWidget(split)

        bar = self.addToolBar("Simulation")
        bar.setObjectName("simulationToolbar")
        bar.addAction("Export animation...", self.export_animation_dialog)
        bar.addAction("Save frame as PNG...", self.save_frame_dialog)

    # -- mode shapes (issue 19) ------------------------------------------------------------
    def _build_modes(self, col):
        shapes = self.results.extras.get("mode_shapes")
        k = 0 if shapes is None else int(np.asarray(shapes).shape[1])
        self.mode_box = QCheckBox("Show mode")
        self.mode_number = QSpinBox(minimum=1, maximum=max(k, 1))
        self.mode_box.setEnabled(k > 0)
        self.mode_number.setEnabled(k > 0)
        if not k:
            self.mode_box.setToolTip("run with natural frequencies (the modes setting) to "
                                     "see the mode shapes")
        self.mode_phase = 0.0
        self.mode_timer = QTimer(self, interval=FRAME_MS)
        self.mode_timer.timeout.connect(self._mode_tick)
        self._mode_cache: dict = {}
        self.mode_box.toggled.connect(self._mode_toggled)
        self.mode_number.valueChanged.connect(lambda _: self.set_frame(self.frame))
        row = QHBoxLayout()
        row.addWidget(self.mode_box)
        row.addWidget(self.mode_number)
        col.addLayout(row)

    def _mode_toggled(self, on: bool):
        if on:
            self.mode_timer.start()
        else:
            self.mode_timer.stop()
        self.set_frame(self.frame)

    def _mode_tick(self):
        self.mode_phase = (self.mode_phase + 2 * np.pi * FRAME_MS / 1000.0) % (2 * np.pi)
        self.set_frame(self.frame)

    def mode_translations(self, i: int, k: int) -> np.ndarray | None:
        """(nj, 2) the joint translations of mode k (1-based) at output step i, scaled so
        the largest is a tenth of the motion's size (None: no shape there)."""
        key = (i, k)
        if key not in self._mode_cache:
            from types import SimpleNamespace
            from dames_core.assembly import prepare
            from dames_core.deflection import joint_deflection
            shape = np.asarray(self.results.extras["mode_shapes"][i, k - 1], dtype=float)
            assembly = document_assembly(self.document, self.model) or prepare(self.model)[1]
            u = None
            if assembly is not None and np.isfinite(shape).all():
                r = self.results
                one = SimpleNamespace(n=1, X=shape[None], joint_pos=r.joint_pos[i:i + 1],
                                      q=r.q[i:i + 1], joint_numbers=r.joint_numbers,
                                      extra_labels={"X": r.extra_labels.get("X")})
                u = np.nan_to_num(joint_deflection(one, assembly)[0][self.order])
                biggest = float(np.hypot(u[:, 0], u[:, 1]).max(initial=0.0))
                extent = float(np.nanmax(np.ptp(self.pos.reshape(-1, 2), axis=0)))
                u = u * (0.1 * extent / biggest) if biggest > 0 else u
            self._mode_cache[key] = u
        return self._mode_cache[key]

    def mode_positions(self, i: int) -> np.ndarray | None:
        """The joints of frame i moved by the mode shown at its phase (None: none)."""
        if not self.mode_box.isChecked():
            return None
        u = self.mode_translations(i, self.mode_number.value())
        return None if u is None else self.pos[i] + np.cos(self.mode_phase) * u

    def mode_text(self, i: int) -> str:
        k = self.mode_number.value()
        f = np.asarray(self.results.extras["frequencies"], dtype=float)[i, k - 1]
        return f"\nmode {k}: {f:.4g} Hz"

    def default_scale(self) -> float:
        """A 1-2-5 scale that shows the largest deflection as a tenth of the motion's size."""
        if self.defl is None:
            return 1.0
        biggest = float(np.nanmax(np.hypot(self.defl[..., 0], self.defl[..., 1])))
        extent = float(np.nanmax(np.ptp(self.pos.reshape(-1, 2), axis=0)))
        return nice_scale(biggest, extent)

    # -- the frame shown ---------------------------------------------------------------------
    @property
    def speed(self) -> float:
        return float(self.speed_box.currentData())

    def set_speed(self, speed: float):
        self.speed_box.setCurrentIndex(SPEEDS.index(speed))

    def positions(self, i: int) -> np.ndarray:
        return self.pos[i]

    def deflected_positions(self, i: int) -> np.ndarray | None:
        if self.defl is None or not self.deflection_box.isChecked():
            return None
        return self.pos[i] + self.scale_box.value() * self.defl[i]

    def set_frame(self, i: int):
        """Draw output step i (moves the items; nothing is rebuilt)."""
        n = self.results.n
        if n == 0:
            return
        i = int(np.clip(i, 0, n - 1))
        self.frame = i
        self.view.set_positions(self.pos[i])
        moded = self.mode_positions(i)
        self.view.set_overlay(moded if moded is not None else self.deflected_positions(i))
        self._draw_diagrams(i)
        for j, curve in self.traces.items():
            curve.setData(self.pos[: i + 1, j, 0], self.pos[: i + 1, j, 1])
        text = self.time_text_of(i)
        self.time_label.setText(text)
        if moded is not None:
            text += self.mode_text(i)
        elif self.deflected_positions(i) is not None:   # exported frames say it too
            text += f"\ndeflections x {self.scale_box.value():g}"
        self.time_text.setText(text)
        if self.slider.value() != i:
            self.slider.blockSignals(True)
            self.slider.setValue(i)
            self.slider.blockSignals(False)

    def _draw_diagrams(self, i: int) -> None:
        """The chosen diagram of output step i over the mechanism (or none)."""
        on = self.diagrams_box.isChecked()
        if not on and self.structure is None:
            return
        if self.structure is None:
            from dames_core.assembly import prepare
            assembly = document_assembly(self.document, self.model) or prepare(self.model)[1]
            try:
                if assembly is None:
                    raise DamesError("the model has errors: check it")
                source = StructureDiagrams(self.results, assembly)
            except DamesError as exc:
                self.diagrams_box.setChecked(False)
                self.diagrams_box.setEnabled(False)
                self.diagrams_box.setToolTip(f"no diagrams: {exc}")
                return
            self.structure = (source, StructureDrawing(self.view, undeformed=False))
        source, drawing = self.structure
        if not on:
            drawing.clear()
            return
        try:
            d = source.at(i)
        except DamesError:            # a step without element loads (a partial run's end)
            drawing.clear()
            return
        drawing.draw(d, self.diagram_kind.currentData(), self.model.settings.units,
                     scale=self.scale_box.value())

    def time_text_of(self, i: int) -> str:
        if self.results.kind == "equilibrium":
            return f"iteration {int(self.t[i])} of {int(self.t[-1])}"
        return f"t = {self.t[i]:.4g} s"

    def _slider_moved(self, i):
        self.clock = float(self.t[i])
        self.set_frame(i)

    def seek(self, time: float):
        """Move the slider to the output step nearest ``time``."""
        i = int(np.argmin(np.abs(self.t - time)))
        self.slider.setValue(i)   # -> set_frame

    def step(self, delta: int):
        self.pause()
        i = int(np.clip(self.frame + delta, 0, self.results.n - 1))
        self.clock = float(self.t[i])
        self.set_frame(i)

    def fit_all(self):
        """One view range for the whole motion (and the deflections at their scale)."""
        pts = self.pos.reshape(-1, 2)
        pts = pts[np.isfinite(pts).all(axis=1)]
        if not len(pts):
            return
        (x0, y0), (x1, y1) = pts.min(axis=0), pts.max(axis=0)
        self.view.disableAutoRange()
        self.view.setRange(xRange=(x0, x1), yRange=(y0, y1), padding=0.12)

    # -- playing -------------------------------------------------------------------------------
    def play(self):
        if self.results.n < 2:
            return
        if self.frame >= self.results.n - 1 and not self.loop_box.isChecked():
            self.clock = float(self.t[0])   # play again from the start
        self._elapsed.start()
        self.timer.start()
        self._set_play_button(True)

    def pause(self):
        self.timer.stop()
        self._set_play_button(False)

    @property
    def playing(self) -> bool:
        return self.timer.isActive()

    def _set_play_button(self, on: bool):
        self.play_button.blockSignals(True)
        self.play_button.setChecked(on)
        self.play_button.setText("Pause" if on else "Play")
        self.play_button.blockSignals(False)

    def _tick(self):
        self.advance(self._elapsed.restart() / 1000.0)

    def advance(self, wall_seconds: float):
        """Move the clock on by wall time times the speed; loop or stop at the end."""
        t0, t1 = float(self.t[0]), float(self.t[-1])
        self.clock += wall_seconds * self.speed
        if self.clock > t1:
            if self.loop_box.isChecked() and t1 > t0:
                self.clock = t0 + (self.clock - t0) % (t1 - t0)
            else:
                self.clock = t1
                self.pause()
        i = int(np.searchsorted(self.t, self.clock + 1e-12 * max(abs(t1), 1.0),
                                side="right")) - 1
        self.set_frame(max(i, 0))

    # -- traces -----------------------------------------------------------------------------------
    def set_traces(self, joint_numbers):
        """Trace the paths of these joints (replacing the traces shown)."""
        where = {j.jn: i for i, j in enumerate(self.model.joints)}
        wanted = {where[jn] for jn in joint_numbers}
        for j in list(self.traces):
            if j not in wanted:
                self.view.removeItem(self.traces.pop(j))
        for j in sorted(wanted - set(self.traces)):
            curve = pg.PlotCurveItem(pen=pg.mkPen(colour(len(self.traces)), width=1.5))
            curve.setZValue(-1)
            self.view.addItem(curve)
            self.traces[j] = curve
        self.trace_model.set_checked(wanted)       # (no signal)
        self.set_frame(self.frame)

    def _traces_ticked(self, rows):
        self.set_traces([self.model.joints[k].jn for k in rows])

    # -- export ----------------------------------------------------------------------------------
    def export_stride(self) -> int:
        return max(1, -(-self.results.n // MAX_EXPORT_FRAMES))

    def export_fps(self, stride: int) -> float:
        """Frames a second that play the exported steps at the chosen speed."""
        if self.results.n < 2:
            return 10.0
        dt = (self.t[-1] - self.t[0]) / (self.results.n - 1)
        return float(np.clip(self.speed / (dt * stride), 1.0, 50.0)) if dt > 0 else 10.0

    def export_animation(self, path, stride: int | None = None) -> int:
        """Write every ``stride``-th output step as a GIF or MP4 frame; returns the count."""
        stride = stride or self.export_stride()
        was = self.frame
        self.pause()

        def frames():
            for i in range(0, self.results.n, stride):
                self.set_frame(i)
                yield exporting.image_array(self.view)

        try:
            return exporting.save_animation(path, frames(), self.export_fps(stride))
        finally:
            self.set_frame(was)

    def save_frame(self, path) -> Path:
        return exporting.save_png(self.view, path)

    def export_animation_dialog(self):
        path, _ = QFileDialog.getSaveFileName(self, "Export animation", "",
                                              "GIF animation (*.gif);;MP4 video (*.mp4)")
        if path:
            self._guarded(self.export_animation, path)

    def save_frame_dialog(self):
        path, _ = QFileDialog.getSaveFileName(self, "Save frame", "", "PNG picture (*.png)")
        if path:
            self._guarded(self.save_frame, path)

    def _guarded(self, action, path):
        try:
            action(path)
        except DamesError as exc:
            messages.show_error(self, "Export failed", exc)

    # -- a new run -------------------------------------------------------------------------------
    def take_view_of(self, old: "SimulationWindow") -> None:
        """Go on as ``old``, the window of an earlier run, was: the same traced joints
        (those still in the model), speed, loop and deflections shown, at the same time,
        and playing if it played."""
        numbers = [j.jn for j in self.model.joints]
        traced = [old.results.joint_numbers[old.order[j]] for j in old.traces]
        self.set_traces([jn for jn in traced if jn in numbers])
        self.set_speed(old.speed)
        self.loop_box.setChecked(old.loop_box.isChecked())
        if self.defl is not None:
            self.deflection_box.setChecked(old.deflection_box.isChecked())
        self.seek(float(old.t[old.frame]))
        if old.playing:
            self.play()

    # -- pictures for the docs -----------------------------------------------------------------
    def save_screenshots(self, folder, stem: str = "simulation") -> list[Path]:
        """The window at the start, the middle and the end of the motion (with traces of
        the joints that move farthest, and the deflections, unless chosen otherwise)."""
        from ..screenshots import grab
        from .result_series import default_choice
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        if not self.traces:
            far = default_choice(self.results, self.model, "paths")
            self.set_traces([self.results.joint_numbers[j] for j in far])
        if self.defl is not None:
            self.deflection_box.setChecked(True)
        shots = []
        for name, i in (("start", 0), ("middle", self.results.n // 2),
                        ("end", self.results.n - 1)):
            self.set_frame(i)
            shots.append(grab(self, folder / f"{stem}-{name}.png"))
        return shots

    def closeEvent(self, event):
        self.timer.stop()
        self.mode_timer.stop()
        super().closeEvent(event)


def _rigid(model) -> bool:
    """A mechanism file's model whose links are all rigid (their deflections are those of
    the nominal stiffness that keeps the structure determinate: nothing to look at)."""
    mech = getattr(model, "mechanism", None)
    if mech is None:
        return False
    links = mech.data.get("links", {})
    return not any(isinstance(v, dict) and "EA" in v for v in links.values())
