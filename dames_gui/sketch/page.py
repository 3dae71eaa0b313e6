"""The sketch page: the tools, the canvas, the properties panel, the live status line
(degrees of freedom and drivers) and the list of what to fix.

API (for the main window, the screenshots and the tests):

* ``SketchPage(doc)``; ``page.sketch`` (the :class:`~.state.Sketch`), ``page.canvas``,
  ``page.properties``, ``page.status_label``, ``page.problem_list``, ``page.message``;
* ``page.set_tool(key)`` (``select``, ``point``, ``link``, ``pin``, ``clamp``,
  ``slider``, ``spring``, ``load``, ``driver``, ``move``), ``page.tool``;
* ``page.select(kind, key)`` / ``page.selection``: ('point', name), ('link', name),
  ('spring', index) or None;
* ``page.menu_at(x, y)``: the context menu at a model point (not shown);
* ``page.poser()``: the live kinematics of the description (``Poser``), None when the
  core has none or the description cannot move; ``page.traced`` the traced points.
"""
from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup
from PySide6.QtWidgets import (QHBoxLayout, QLabel, QListWidget, QSplitter, QToolBar,
                               QVBoxLayout, QWidget)

from . import tools as tl
from .canvas import SketchCanvas
from .properties import PropertiesPanel
from .state import Sketch


class SketchPage(QWidget):
    def __init__(self, doc, parent=None):
        super().__init__(parent)
        self.setObjectName("sketchPage")
        self.doc = doc
        self.sketch = Sketch(doc, self)
        self.canvas = SketchCanvas(self.sketch)
        self.properties = PropertiesPanel(self)
        self.status_label = QLabel()
        self.status_label.setObjectName("sketchStatus")
        self.message = QLabel()
        self.message.setObjectName("sketchMessage")
        self.message.setWordWrap(True)
        self.problem_list = QListWidget()
        self.problem_list.setMaximumHeight(110)
        self.selection = None
        self.traced: set = set()
        self._poser = None
        self._poser_of = None
        self.tools = {cls.key: cls(self) for cls in tl.TOOLS}
        self.tool_bar = QToolBar("Sketch tools")
        self.tool_actions = {}
        group = QActionGroup(self)
        for key, tool in self.tools.items():
            act = QAction(tool.label, self, checkable=True)
            act.setToolTip(tool.tip)
            act.setStatusTip(tool.tip)
            act.triggered.connect(lambda _=False, k=key: self.set_tool(k))
            group.addAction(act)
            self.tool_bar.addAction(act)
            self.tool_actions[key] = act
        self.tool_bar.addSeparator()
        self.tool_bar.addAction("Fit all", self.canvas.fit_all)
        side = QWidget()
        sl = QVBoxLayout(side)
        sl.setContentsMargins(0, 0, 0, 0)
        sl.addWidget(self.properties, 1)
        sl.addWidget(QLabel("What to fix:"))
        sl.addWidget(self.problem_list)
        split = QSplitter(Qt.Horizontal)
        split.addWidget(self.canvas)
        split.addWidget(side)
        split.setStretchFactor(0, 4)
        split.setStretchFactor(1, 1)
        lay = QVBoxLayout(self)
        lay.setContentsMargins(2, 2, 2, 2)
        lay.addWidget(self.tool_bar)
        lay.addWidget(split, 1)
        bottom = QHBoxLayout()
        bottom.addWidget(self.status_label, 2)
        bottom.addWidget(self.message, 3)
        lay.addLayout(bottom)
        self._refresh_timer = QTimer(self, singleShot=True, interval=0)
        self._refresh_timer.timeout.connect(self.refresh)
        self.sketch.changed.connect(self._changed)
        self.sketch.message.connect(self.say)
        self.canvas.context_requested.connect(self._context_menu)
        self.set_tool("select")
        self.refresh()

    # -- tools and selection --------------------------------------------------------------
    @property
    def tool(self):
        return self.canvas.tool

    def set_tool(self, key: str) -> None:
        if self.canvas.tool is not None:
            self.canvas.tool.cancel(self.canvas)
        self.canvas.tool = self.tools[key]
        self.tool_actions[key].setChecked(True)
        if key != "move":
            self.canvas.set_traces([])
            self.canvas.redraw()
        self.say(self.tools[key].tip)

    def select(self, kind=None, key=None) -> None:
        self.selection = (kind, key) if kind else None
        self.canvas.drawing.select(kind, key)
        self.properties.refresh()

    def say(self, text: str) -> None:
        self.message.setText(text or "")

    def traced_points(self) -> set:
        """The points whose paths a move traces: those chosen, else the points on one
        link only that are not fixed (coupler and tracer points)."""
        if self.traced:
            return set(self.traced)
        data = self.sketch.data or {}
        g = data.get("ground", {})
        fixed = set(g.get("pins", [])) | set(g.get("clamps", []))
        count = {}
        for L in data.get("links", {}).values():
            for p in L.get("points", []):
                count[p] = count.get(p, 0) + 1
        return {p for p, n in count.items() if n == 1 and p not in fixed}

    def poser(self):
        """The live kinematics of the description as it is (built once per change)."""
        data = self.sketch.data
        if data is None:
            return None
        if self._poser_of is not data:
            self._poser, self._poser_of = None, data
            try:
                from dames_core.mechanism.pose import Poser
            except ImportError:
                self.say("moving needs dames_core.mechanism.pose, which this core has not")
                return None
            try:
                self._poser = Poser(data)
            except Exception as exc:  # noqa: BLE001 - a description that cannot move
                self.say(f"the mechanism cannot move: {exc}")
                return None
        return self._poser

    # -- state shown ----------------------------------------------------------------------
    def _changed(self):
        self._poser_of = None
        sel = self.selection
        data = self.sketch.data or {}
        if sel and sel[0] in ("point", "link") and sel[1] not in data.get(sel[0] + "s", {}):
            self.selection = None
        elif sel and sel[0] == "spring" and sel[1] >= len(data.get("springs", [])):
            self.selection = None
        self._refresh_timer.start()   # not inside the signal of a field being edited
        self.refresh_status()

    def refresh(self) -> None:
        self.canvas.drawing.select(*(self.selection or (None, None)))
        self.properties.refresh()
        self.refresh_status()

    def refresh_status(self) -> None:
        st = self.sketch.status
        self.status_label.setText(st.text)
        self.status_label.setStyleSheet("" if st.ready else "color: #b04000")
        self.problem_list.clear()
        for path, msg in st.problems:
            where = path if isinstance(path, str) else ".".join(
                f"[{p}]" if isinstance(p, int) else str(p) for p in path).replace(".[", "[")
            self.problem_list.addItem(f"{where}: {msg}" if where else msg)

    def menu_at(self, x: float, y: float):
        return tl.context_menu(self, self.canvas, (x, y))

    def _context_menu(self, xy, global_pos):
        self.menu_at(*xy).popup(global_pos)
