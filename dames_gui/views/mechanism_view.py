"""One drawing of the mechanism, for the editor's live preview, the animation and print.

Elements are lines between their joints (virtual ones dashed), joints are numbered
dots, lumped masses filled discs sized by mass, and joints that no coordinate
moves (the fixed frame) carry a ground symbol.  A model built from a mechanism
description is drawn as the sketch draws it (:mod:`dames_gui.sketch.drawing`: plates
filled, sliders, zigzag springs, hatched ground), at its joints' positions.  ``set_model`` builds the items once;
``set_positions`` only moves them, so an animation can call it every frame.
"""
from __future__ import annotations

from dataclasses import dataclass
from itertools import repeat
from operator import attrgetter

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt

from dames_core.assembly import prepare
from dames_core.errors import DamesError
from dames_core.mechanism.pyslvs import explicit

from ..sketch.drawing import GROUND_MARK, MechanismDrawing

ELEMENT_PEN = pg.mkPen((30, 60, 140), width=3)
#: one pixel wide: Qt dashes a cosmetic pen's lines fast, a wider one's three times slower
#: (a grid frame's 10^4 virtual elements, each as long as the frame)
VIRTUAL_PEN = pg.mkPen((120, 120, 120), width=1, style=Qt.DashLine)
HIGHLIGHT_PEN = pg.mkPen((230, 90, 0), width=6)
GROUND_PEN = pg.mkPen((60, 60, 60), width=1.5)


@dataclass
class Configuration:
    """Joint positions (nj, 2) in model.joints order, and how they were found."""

    positions: np.ndarray | None
    note: str = ""        # '' when solved from the initial estimates, else why not
    q: np.ndarray | None = None   # the coordinates it was drawn at
    fixed: np.ndarray | None = None  # per joint: True when no coordinate moves it (ground)


def solve_configuration(model, check=None) -> Configuration:
    """The configuration at t = 0 that a run starts from: its Assembly's
    ``start_position()`` (the ordinary coordinates solved from the initial estimates,
    the primary ones held at ti), drawn with its geometry.

    ``check``: ``() -> (problems, Assembly or None)``, the model's check when the caller
    keeps one (the document's :meth:`~dames_gui.document.Document.checked`); without
    it the model is prepared here.  A model with errors, or one the core cannot
    assemble, is drawn at the raw estimates and ``note`` says why.  Never raises.
    """
    if not model.joints:
        return Configuration(None, "no joints yet: add joint records to see the mechanism")
    try:
        problems, assembly = check() if check is not None else prepare(model)
    except Exception as exc:  # noqa: BLE001 - a preview must survive a core bug
        problems, assembly = [f"the check failed ({type(exc).__name__}: {exc})"], None
    if assembly is None:
        return _at_estimates(model, _errors_note(problems))
    geom = assembly.geometry
    try:
        q = np.asarray(assembly.start_position(), dtype=float)
        note = ""
    except (DamesError, ValueError, np.linalg.LinAlgError) as exc:
        q, note = None, f"drawn at the initial estimates, not solved: {exc}"
    except Exception as exc:  # noqa: BLE001 - a preview must survive a core bug
        q, note = None, (f"drawn at the initial estimates; the position solve failed "
                         f"({type(exc).__name__}: {exc})")
    if q is None:
        return _at_estimates(assembly.model, note, geom)
    return _drawn(geom, q, note)


def _at_estimates(model, note: str, geom=None) -> Configuration:
    """The joints at the raw estimates (the model's geometry, if it can be built)."""
    try:
        if geom is None:
            from dames_core.geometry import Geometry
            geom = Geometry(model)
        q0 = np.array(model.initial_coordinates(), dtype=float)
    except Exception as exc:  # noqa: BLE001 - a model with errors may break anything
        return Configuration(None, f"cannot draw the mechanism: {exc}")
    return _drawn(geom, q0, note)


def _drawn(geom, q, note: str) -> Configuration:
    try:   # (a model with errors may hold an inf or a nan: the test below says so)
        with np.errstate(all="ignore"):
            pos = np.asarray(geom.joint_positions(q), dtype=float)
        if not np.all(np.isfinite(pos)):
            return Configuration(None, "cannot draw the mechanism: joint positions are "
                                       "not finite")
        dx, dy = geom.joint_jacobians(q)
        fixed = (np.abs(dx).sum(axis=1) + np.abs(dy).sum(axis=1)) == 0
    except Exception as exc:  # noqa: BLE001 - a model with errors may break anything
        return Configuration(None, f"cannot draw the mechanism: {exc}")
    return Configuration(pos, note, q, np.asarray(fixed).ravel())


def _errors_note(problems) -> str:
    """Why a model is drawn unsolved: its errors (Problems, LanguageErrors or text)."""
    errors = [p for p in problems if getattr(p, "severity", "error") == "error"]
    if not errors:   # (a check that gave no Assembly lists an error; to be safe)
        return "drawn at the initial estimates, not solved: the model was not checked"
    first = errors[0]
    if hasattr(first, "where"):
        text = f"{first.where()}: {first.message}"
    elif isinstance(first, DamesError):
        text = str(first) if first.location else f"code: {first}"
    else:
        text = str(first)
    more = (f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''})"
            if len(errors) > 1 else "")
    return f"drawn at the initial estimates, not solved: the model has an error: {text}{more}"


def _mass(xma) -> float:
    """A lumped mass to draw: finite and positive, else 0 (a wrong one is a problem)."""
    try:
        m = float(xma)
    except (TypeError, ValueError):
        return 0.0
    return m if 0 < m < np.inf else 0.0


#: the most joints (and, apart, elements) drawn with their names: beyond, the names
#: would cover one another and the drawing (a few hundred fit a window), and each name
#: is a graphics item of its own (10^5 of them take minutes to build and paint)
LABEL_LIMIT = 200


class MechanismView(pg.PlotWidget):
    """The drawing; ``highlight(element=ne)`` or ``highlight(joint=jn)`` marks one part.

    One pyqtgraph item per kind of thing (elastic elements, virtual ones, ground marks,
    joints, masses, the highlight), each fed whole arrays, so a model of 10^5 elements
    draws and moves as fast as numpy indexes; names only up to ``LABEL_LIMIT``."""

    def __init__(self, parent=None):
        super().__init__(parent, background="w")
        self.setAspectLocked(True)
        self.showGrid(x=True, y=True, alpha=0.15)
        self.setMenuEnabled(False)
        self.note = ""   # why the drawing is not the solved configuration, if it is not
        self.model = None
        self.positions = None
        self.fixed = np.zeros(0, bool)
        self._build_items()
        self._topology(None)

    def _build_items(self):
        self.real = pg.PlotCurveItem(connect="pairs", pen=ELEMENT_PEN)
        self.virtual = pg.PlotCurveItem(connect="pairs", pen=VIRTUAL_PEN)
        self.ground = pg.PlotCurveItem(connect="pairs", pen=GROUND_PEN)
        self.hilite = pg.PlotCurveItem(connect="pairs", pen=HIGHLIGHT_PEN)
        self.joints = pg.ScatterPlotItem(size=8, brush=pg.mkBrush("w"),
                                         pen=pg.mkPen((30, 30, 30), width=1.5))
        self.masses = pg.ScatterPlotItem(brush=pg.mkBrush(40, 40, 40), pen=None)
        self.joint_hilite = pg.ScatterPlotItem(size=18, brush=None,
                                               pen=pg.mkPen((230, 90, 0), width=3))
        for item in (self.ground, self.virtual, self.real, self.hilite, self.masses,
                     self.joints, self.joint_hilite):
            self.addItem(item)
        self.drawing = MechanismDrawing(self.plotItem, labels=False)
        self.drawing.set_visible(False)
        self._points_at = None   # a description's drawn points: name -> joint row
        self.labels: list[pg.TextItem] = []
        self.element_labels: list[pg.TextItem] = []
        self._selected = (None, None, ())

    def _topology(self, model) -> None:
        """The index arrays of a model's drawing, built once a model: each element's
        end rows into the positions (-1: a joint not in the records), whether virtual,
        its number; each joint's number and mass."""
        elements = model.elements if model is not None else []
        joints = model.joints if model is not None else []
        # (an attribute of all the records at a time: a frame's 10^5 elements)
        jn = list(map(attrgetter("jn"), joints))
        row = dict(zip(jn, range(len(jn))))
        self._jn = np.array(jn, dtype=np.int64)
        self._ne = np.array(list(map(attrgetter("ne"), elements)), dtype=np.int64)
        self._ends_at = np.stack([np.array(list(map(row.get, map(attrgetter(end), elements),
                                                    repeat(-1))), dtype=np.int64)
                                  for end in ("nii", "nti")], axis=1)
        self._is_virtual = np.array(list(map(attrgetter("is_virtual"), elements)), dtype=bool)
        self._mass = np.array(list(map(_mass, map(attrgetter("xma"), joints))), dtype=float)

    # -- building ------------------------------------------------------------------
    def set_model(self, model, config: Configuration | None = None) -> None:
        """Draw a model; its configuration is solved (:func:`solve_configuration`)
        unless one is given."""
        config = config or solve_configuration(model)
        self.model = model
        self._topology(model)
        for item in self.labels + self.element_labels:
            self.removeItem(item)
        mech = getattr(model, "mechanism", None)   # a mechanism file's points by name
        names = (mech.joint_names if mech is not None and len(mech.joint_names) ==
                 len(model.joints) else [str(j.jn) for j in model.joints])
        self.labels = [pg.TextItem(name, color=(0, 0, 0), anchor=(-0.2, 1.1))
                       for name in names] if len(names) <= LABEL_LIMIT else []
        self.element_labels = [pg.TextItem(str(e.ne), color=(30, 60, 140), anchor=(0.5, 0.5),
                                           fill=pg.mkBrush(255, 255, 255, 210))
                               for e in model.elements] \
            if len(model.elements) <= LABEL_LIMIT else []
        for item in self.labels + self.element_labels:
            self.addItem(item)
        self._described(model, names)
        self.note = config.note
        self.fixed = (config.fixed if config.fixed is not None
                      else np.array([not j.path for j in model.joints]))
        if config.positions is None:
            self.positions = None
            for item in (self.real, self.virtual, self.ground, self.hilite):
                item.setData([], [])
            self.joints.setData([], [])
            self.masses.setData([], [])
            self.joint_hilite.setData([], [])
            return
        self.set_positions(config.positions)
        self.autoRange(padding=0.15)

    def _described(self, model, names) -> None:
        """A model of a mechanism description is drawn by the sketch's drawing; the
        records' own lines (slots, arms, the ground's virtual elements) are hidden."""
        mech = getattr(model, "mechanism", None)
        data = mech.data if mech is not None else None
        if data is not None and "pyslvs" in data:     # drawn by its points, as the sketch
            data = explicit(data)
        if data is None or len(names) != len(model.joints):
            self._points_at = None
        else:
            row = {n: i for i, n in enumerate(names)}
            self._points_at = {n: row[n] for n in data.get("points", {}) if n in row}
            self.drawing.set_data(data)
        on = self._points_at is not None
        self.drawing.set_visible(on)
        for item in (self.real, self.virtual, self.ground, self.joints, self.masses):
            item.setVisible(not on)
        for name, label in zip(names, self.labels):
            label.setVisible(not on or name in self._points_at)
        for label in self.element_labels:
            label.setVisible(not on)

    def element_segments(self, positions, mask=None) -> np.ndarray:
        """(2k, 2): the ends of the elements (those of ``mask`` when given) that have
        both ends among the positions, one after the other (for ``connect="pairs"``)."""
        pos = np.asarray(positions, dtype=float).reshape(-1, 2)
        ends = self._ends_at if mask is None else self._ends_at[mask]
        ends = ends[((ends >= 0) & (ends < len(pos))).all(axis=1)]  # (an edit not drawn yet)
        return pos[ends.ravel()]

    def set_positions(self, positions) -> None:
        """Move every item to new joint positions (nj, 2): one call per animation frame."""
        pos = np.asarray(positions, dtype=float)
        self.positions = pos
        self._lines(self.real, self.element_segments(pos, ~self._is_virtual))
        self._lines(self.virtual, self.element_segments(pos, self._is_virtual))
        if self.element_labels and self._points_at is None:
            drawn = ((self._ends_at >= 0) & (self._ends_at < len(pos))).all(axis=1)
            for label, ok, (a, b) in zip(self.element_labels, drawn, self._ends_at):
                label.setVisible(bool(ok))
                if ok:
                    label.setPos(*((pos[a] + pos[b]) / 2))
        # joint dots smaller when there are many (a grid frame's would touch)
        self.joints.setData(pos=pos, size=8 if len(pos) <= LABEL_LIMIT else 4)
        m = self._mass[:len(pos)]
        heavy = m > 0
        if heavy.any():
            self.masses.setData(pos=pos[:len(m)][heavy],
                                size=10 + 10 * np.sqrt(m[heavy] / m[heavy].max()))
        else:
            self.masses.setData([], [])
        for p, label in zip(pos, self.labels):
            label.setPos(*p)
        if self._points_at is not None:
            self.drawing.set_positions({n: (float(pos[i, 0]), float(pos[i, 1]))
                                        for n, i in self._points_at.items() if i < len(pos)})
        self._lines(self.ground, self._ground_segments(pos))
        element, joint, several = self._selected
        self.highlight(element, joint, several)

    @staticmethod
    def _ends(e, index, pos):
        a, b = index.get(e.nii), index.get(e.nti)
        if a is None or b is None or max(a, b) >= len(pos):   # (an edit not drawn yet)
            return None
        return [pos[a], pos[b]]

    @staticmethod
    def _lines(item, points):
        if len(points):
            arr = np.asarray(points, dtype=float)
            item.setData(arr[:, 0], arr[:, 1])
        else:
            item.setData([], [])

    GROUND_MARK = GROUND_MARK    # (one home: the sketch's drawing)

    def _ground_segments(self, pos):
        """A small hatched base under every fixed joint: 4 % of the drawing, but no
        larger than a third of the shortest elastic element (a large frame's bays are
        far smaller than 4 % of it: the marks would cover the structure)."""
        span = float(np.ptp(pos, axis=0).max()) if len(pos) > 1 else 1.0
        s = 0.04 * (span or 1.0)
        ends = self.element_segments(pos, ~self._is_virtual).reshape(-1, 2, 2)
        lengths = np.hypot(*(ends[:, 1] - ends[:, 0]).T)
        lengths = lengths[lengths > 0]
        if lengths.size:
            s = min(s, float(lengths.min()) / 3.0)
        fixed = np.asarray(self.fixed, dtype=bool)[:len(pos)]
        at = pos[:len(fixed)][fixed]
        return (at[:, None, :] + s * self.GROUND_MARK[None]).reshape(-1, 2)

    # -- selection -----------------------------------------------------------------
    def highlight(self, element: int | None = None, joint: int | None = None,
                  elements=()) -> None:
        """Mark one element, or several (a loop's), and one joint."""
        wanted = {abs(int(n)) for n in elements} | ({element} if element is not None else set())
        self._selected = (element, joint, tuple(wanted))
        if self.positions is None or self.model is None:
            return
        mask = np.isin(self._ne, np.fromiter(wanted, dtype=np.int64, count=len(wanted)))
        self._lines(self.hilite, self.element_segments(self.positions, mask))
        row = np.flatnonzero(self._jn == joint) if joint is not None else ()
        if len(row) and row[0] < len(self.positions):
            self.joint_hilite.setData(pos=self.positions[row[:1]])
        else:
            self.joint_hilite.setData([], [])
