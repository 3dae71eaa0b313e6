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
* ``page.delete_selection()`` (the Delete key), ``page.set_traced(name, on)``;
* ``page.poser()``: the live kinematics of the description (``Poser``), None when the
  core has none or the description cannot move; ``page.traced`` the traced points.
"""
from __future__ import annotations

from PySide6.QtCore import Qt, QTimer
from PySide6.QtGui import QAction, QActionGroup, QKeySequence, QShortcut
from PySide6.QtWidgets import (QHBoxLayout, QLabel, QListWidget, QListWidgetItem, QSplitter,
                               QToolBar, QVBoxLayout, QWidget)

from . import edits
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
        self.problem_list.itemActivated.connect(self.show_problem)
        self.problem_list.itemClicked.connect(self.show_problem)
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
        delete = QShortcut(QKeySequence.Delete, self.canvas)
        delete.activated.connect(self.delete_selection)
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

    def set_traced(self, name: str, on: bool = True) -> None:
        """Choose the points whose paths a move traces (a view setting: no undo step)."""
        chosen = self.traced_points()
        chosen = chosen | {name} if on else chosen - {name}
        self.traced = chosen
        self.say(f"tracing {', '.join(sorted(chosen)) or 'nothing'} in move mode")

    def delete_selection(self) -> None:
        """Delete the selected point, link or spring (one undo step)."""
        kind, key = self.selection or (None, None)
        change = {"point": edits.delete_point, "link": edits.delete_link}.get(kind)
        if change is not None:
            self.sketch.edit(f"delete {kind} {key}", change, key)
        elif kind == "spring":
            self.sketch.edit(f"delete spring {key + 1}", edits.delete_item, "springs", key)
        self.select(None)

    def show_problem(self, item) -> None:
        """Select the point or link a problem's key names (``links.L2.points`` -> L2)."""
        path = item.data(Qt.UserRole) or ()
        data = self.sketch.data or {}
        if len(path) >= 2 and path[0] in ("points", "links") and path[1] in data.get(path[0], {}):
            self.select(path[0][:-1], path[1])

    def traced_points(self) -> set:
        """The points whose paths a move traces: those chosen, else the points on one
        link only that are not fixed (coupler and tracer points)."""
        if self.traced:
            return set(self.traced) & set(data_points(self.sketch.data))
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
            item = QListWidgetItem(f"{where}: {msg}" if where else msg)
            item.setData(Qt.UserRole, tuple(path) if not isinstance(path, str) else
                         tuple(path.split(".")))
            self.problem_list.addItem(item)

    def menu_at(self, x: float, y: float):
        return tl.context_menu(self, self.canvas, (x, y))

    def _context_menu(self, xy, global_pos):
        self.menu_at(*xy).popup(global_pos)


def data_points(data) -> dict:
    return (data or {}).get("points", {})
