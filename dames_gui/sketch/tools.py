"""The drawing tools (one a left-button gesture on the canvas) and the context menu.

Every gesture ends in one ``Sketch.edit`` or ``Sketch.commit``: one undo step, however
many mouse moves it took (a drag previews on the canvas, the description is changed on
release).  Tools see model coordinates; the canvas says what is under them.
"""
from __future__ import annotations

import copy

import numpy as np
from PySide6.QtWidgets import QMenu

from . import edits


class Tool:
    key = ""
    label = ""
    tip = ""

    def __init__(self, page):
        self.page = page

    @property
    def sketch(self):
        return self.page.sketch

    def press(self, canvas, xy, mods):
        pass

    def move(self, canvas, xy, mods):
        pass

    def release(self, canvas, xy, mods):
        pass

    def cancel(self, canvas):
        """The tool is left in the middle of a gesture: nothing changes."""


class SelectTool(Tool):
    key, label = "select", "Select"
    tip = ("click a point, link or spring to see its properties; drag a point to move it "
           "(drop it on another point to merge them)")

    def __init__(self, page):
        super().__init__(page)
        self.dragging = None
        self.working = None
        self.target = None
        self.moved = False

    def press(self, canvas, xy, mods):
        self.dragging = canvas.point_at(xy)
        self.moved, self.target = False, None
        if self.dragging is not None:
            self.working = copy.deepcopy(self.sketch.data)
            self.page.select("point", self.dragging)
            return
        link = canvas.link_at(xy)
        if link is not None:
            self.page.select("link", link)
            return
        spring = canvas.spring_at(xy)
        self.page.select("spring", spring) if spring is not None else self.page.select(None)

    def move(self, canvas, xy, mods):
        if self.dragging is None:
            return
        x, y, self.target = canvas.snap(xy, exclude=(self.dragging,))
        self.moved = True
        edits.move_point(self.working, self.dragging, x, y)
        canvas.drawing.set_data(self.working)

    def release(self, canvas, xy, mods):
        name, self.dragging = self.dragging, None
        if name is None or not self.moved:
            return
        if self.target is not None:
            self.sketch.edit(f"merge point {name} into {self.target}", edits.merge_points,
                             self.target, name)
            self.page.select("point", self.target)
        else:
            self.sketch.commit(f"move point {name}", self.working)
        canvas.redraw()

    def cancel(self, canvas):
        self.dragging = None
        canvas.redraw()


class PointTool(Tool):
    key, label = "point", "Point"
    tip = "click to place a point (snapped to the grid); click on a link to add a point to it"

    def release(self, canvas, xy, mods):
        x, y, at = canvas.snap(xy)
        if at is not None:
            self.page.select("point", at)
            return
        link = canvas.link_at(xy)

        def place(data):
            name = edits.new_point(data, x, y)
            if link is not None:
                edits.add_point_to_link(data, link, name)
            return name
        text = "add a point" + (f" to link {link}" if link else "")
        name = self.sketch.edit(text, place)
        if name:
            self.page.select("point", name)


class _TwoPointTool(Tool):
    """A drag from a point to a point (new points at empty ends, when allowed)."""

    new_points = True

    def __init__(self, page):
        super().__init__(page)
        self.start = None

    def press(self, canvas, xy, mods):
        x, y, at = canvas.snap(xy)
        if at is None and not self.new_points:
            self.page.say("start the drag on a point")
            self.start = None
            return
        self.start = (x, y, at)

    def move(self, canvas, xy, mods):
        if self.start is not None:
            x, y, _ = canvas.snap(xy)
            canvas.set_preview_line(self.start[:2], (x, y))

    def release(self, canvas, xy, mods):
        canvas.set_preview_line()
        if self.start is None:
            return
        start, self.start = self.start, None
        end = canvas.snap(xy)
        if end[2] is None and not self.new_points:
            self.page.say("end the drag on a point")
            return
        if end[:2] == start[:2] and end[2] == start[2]:
            self.page.say(f"drag from a point to another to add a {self.what}")
            return
        self.make(start, end)

    def cancel(self, canvas):
        self.start = None
        canvas.set_preview_line()


class LinkTool(_TwoPointTool):
    key, label, what = "link", "Link", "link"
    tip = "drag from a point to a point to join them by a link (new points at empty ends)"

    def make(self, start, end):
        def join(data):
            a = start[2] or edits.new_point(data, *start[:2])
            b = end[2] or edits.new_point(data, *end[:2])
            return edits.add_link(data, a, b)
        name = self.sketch.edit("add a link", join)
        if name:
            self.page.select("link", name)


class SpringTool(_TwoPointTool):
    key, label, what, new_points = "spring", "Spring", "spring", False
    tip = "drag from a point to a point to put a spring between them"

    def make(self, start, end):
        if self.sketch.edit(f"add a spring {start[2]}-{end[2]}", edits.add_spring, start[2],
                            end[2]) is not None:
            self.page.select("spring", len(self.sketch.data["springs"]) - 1)


class _PointClickTool(Tool):
    """A click on a point does one thing to it."""

    def release(self, canvas, xy, mods):
        name = canvas.point_at(xy)
        if name is None:
            self.page.say(f"click on a point: {self.tip}")
            return
        self.act(name)
        self.page.select("point", name)


class PinTool(_PointClickTool):
    key, label, tip = "pin", "Ground pin", "click a point to pin it to the ground (again: unpin)"

    def act(self, name):
        self.sketch.edit(f"pin/unpin {name}", edits.toggle_pin, name)


class ClampTool(_PointClickTool):
    key, label, tip = "clamp", "Clamp", "click a point to clamp it to the ground (again: unclamp)"

    def act(self, name):
        self.sketch.edit(f"clamp/unclamp {name}", edits.toggle_clamp, name)


class SliderTool(_PointClickTool):
    key, label = "slider", "Slider"
    tip = ("click a point to make it a slider on the ground along x (the context menu puts "
           "it on a link; the properties panel gives its direction)")

    def act(self, name):
        self.sketch.edit(f"slider at {name}", edits.add_slider, name)


class LoadTool(_PointClickTool):
    key, label, tip = "load", "Load", "click a point to put a load (a force) on it"

    def act(self, name):
        self.sketch.edit(f"load at {name}", edits.add_load, name)


class DriverTool(Tool):
    key, label = "driver", "Driver"
    tip = "click a link to turn it by a motor, or a slider's point to move it"

    def release(self, canvas, xy, mods):
        name = canvas.point_at(xy)
        if name is not None and edits.slider_at(self.sketch.data, name) is not None:
            self.sketch.edit(f"driver on slider {name}", edits.add_slider_driver, name)
            self.page.select("point", name)
            return
        link = canvas.link_at(xy)
        if link is None:
            self.page.say("click on a link (or on a slider's point) to drive it")
            return
        self.sketch.edit(f"driver on link {link}", edits.add_link_driver, link)
        self.page.select("link", link)


class MoveTool(Tool):
    """Drag a point: the kinematics turn the mechanism through its motion
    (``Poser.drag_point``: the drawn assembly branch kept); at a toggle or a place it
    cannot reach it stops and says why.  The traced points leave their paths.  The
    description is not changed."""

    key, label = "move", "Move"
    tip = ("drag a moving point: the mechanism follows its motion (the drawing is not "
           "changed); the traced points draw their paths")

    def __init__(self, page):
        super().__init__(page)
        self.name = None
        self.stopped = False
        self.paths: dict = {}

    def press(self, canvas, xy, mods):
        self.name, self.stopped = None, False
        poser = self.page.poser()
        if poser is None:
            return
        name = canvas.point_at(xy)
        if name is None or edits.is_fixed(self.sketch.data, name):
            self.page.say("press on a moving point of the mechanism and drag it")
            return
        self.name = name
        start = poser.points()
        canvas.show_positions(start)
        traced = self.page.traced_points() | {name}
        self.paths = {n: [start[n]] for n in traced if n in start}

    def move(self, canvas, xy, mods):
        if self.name is None or self.stopped:
            return
        pose = self.page.poser().drag_point(self.name, float(xy[0]), float(xy[1]))
        canvas.show_positions(pose.points)
        for n, path in self.paths.items():
            if n in pose.points:
                path.append(pose.points[n])
        canvas.set_traces([np.array(p, dtype=float) for p in self.paths.values()])
        if not pose.ok:
            self.stopped = True
            self.page.say(pose.message)
        else:
            self.page.say(f"moving {self.name}: {_reached(pose)}")

    def release(self, canvas, xy, mods):
        self.name = None


def _reached(pose) -> str:
    v = getattr(pose, "value_reached", None)
    try:
        return f"driver at {float(v):.6g}"
    except (TypeError, ValueError):
        return "moving"


TOOLS = (SelectTool, PointTool, LinkTool, PinTool, ClampTool, SliderTool, SpringTool,
         LoadTool, DriverTool, MoveTool)


# -- the context menu ------------------------------------------------------------------

def context_menu(page, canvas, xy) -> QMenu:
    """The actions at a place of the canvas: for the point under it, else the link,
    else the empty place.  Each action is one gesture."""
    sk, data = page.sketch, page.sketch.data or {}
    menu = QMenu(canvas)

    def add(text, change, *args, select=None):
        def run():
            if sk.edit(text, change, *args) is not None and select:
                page.select(*select)
        menu.addAction(text, run)

    name = canvas.point_at(xy)
    if name is not None:
        pins = data.get("ground", {}).get("pins", [])
        clamps = data.get("ground", {}).get("clamps", [])
        add(f"Unpin {name}" if name in pins else f"Pin {name} to the ground",
            edits.toggle_pin, name, select=("point", name))
        add(f"Unclamp {name}" if name in clamps else f"Clamp {name} to the ground",
            edits.toggle_clamp, name, select=("point", name))
        if edits.slider_at(data, name) is None:
            add(f"Make {name} a slider on the ground", edits.add_slider, name,
                select=("point", name))
            for link in data.get("links", {}):
                if name not in data["links"][link]["points"]:
                    add(f"Make {name} a slider on link {link}", edits.add_slider, name, link,
                        select=("point", name))
        else:
            add(f"Remove the slider at {name}", edits.remove_slider, name)
            add(f"Drive the slider at {name}", edits.add_slider_driver, name)
        add(f"Load at {name}", edits.add_load, name, select=("point", name))
        traced = name in page.traced_points()
        menu.addAction(f"{'Stop tracing' if traced else 'Trace'} the path of {name} (move mode)",
                       lambda: page.set_traced(name, not traced))
        if len(edits.links_at(data, name)) > 1:
            add(f"Split {name} (one point per link)", edits.split_point, name)
        other = canvas.point_at(xy, exclude=(name,))
        if other is not None:
            add(f"Merge {other} into {name}", edits.merge_points, name, other)
        menu.addSeparator()
        add(f"Delete point {name}", edits.delete_point, name)
        return menu
    link = canvas.link_at(xy)
    if link is not None:
        add(f"Drive link {link}", edits.add_link_driver, link, select=("link", link))
        x, y, _ = canvas.snap(xy)

        def plate(data):
            p = edits.new_point(data, x, y)
            edits.add_point_to_link(data, link, p)
            return p
        add(f"Add a point to link {link}", plate)
        menu.addSeparator()
        add(f"Delete link {link}", edits.delete_link, link)
        return menu
    spring = canvas.spring_at(xy)
    if spring is not None:
        add(f"Delete spring {spring + 1}", edits.delete_item, "springs", spring)
        return menu
    x, y, _ = canvas.snap(xy)
    add("Add a point here", edits.new_point, x, y)
    menu.addAction("Fit all", canvas.fit_all)
    return menu


def find_action(menu: QMenu, text: str):
    """The menu's action of that text (for tests and scripts); None if none."""
    return next((a for a in menu.actions() if a.text() == text), None)

