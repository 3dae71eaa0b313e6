"""The properties panel: exact values of the selected point, link or spring (or of the
mechanism when nothing is selected), each field labelled with its unit in the
project's unit system (the description's ``units``: SI or IPS).  A field's new value is
one gesture (one undo step); a value that is not a number is refused with a message.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (QComboBox, QFormLayout, QLabel, QLineEdit, QVBoxLayout,
                               QWidget)

from dames_core.model import UNITS, unit_text

from . import edits

#: the units of the fields the core's table does not name (labels only: DAMES never
#: converts, the user keeps the values consistent)
MORE_UNITS = {"stiffness": ("N/m", "lbf/in"), "damping": ("N·s/m", "lbf·s/in"),
              "flexural": ("N·m²", "lbf·in²")}


def unit_label(unit: str | None, system: str) -> str:
    if unit in MORE_UNITS:
        return MORE_UNITS[unit][1 if system == "IPS" else 0]
    return unit_text(unit, system) if unit in UNITS else (unit or "")


@dataclass
class Field:
    label: str
    unit: str | None
    get: Callable            # data -> the shown text
    set: Callable            # (data, text) -> None; raises EditError
    choices: tuple = ()      # a combo box of these texts instead of a line edit
    path: str | None = None  # its parameter path in a study (docs/studies.md), if any


def _num(text: str, what: str, optional=False):
    text = text.strip()
    if not text:
        if optional:
            return None
        raise edits.EditError(f"{what}: give a number")
    try:
        v = float(text)
    except ValueError:
        raise edits.EditError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise edits.EditError(f"{what}: {text!r} is not a finite number")
    return v


def _show(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)


def _key(table_path, key, label, unit, optional=False, text=False, positive=False,
         vary=True):
    """A field of a key of a table (a path of keys and indexes into the dict); its study
    path (``vary``: a number a study may vary) names an index as the file counts its
    entries, from 1."""
    def table(data, make=False):
        t = data
        for k in table_path:
            if isinstance(t, dict) and k not in t:
                if not make:
                    return {}
                t[k] = {}
            t = t[k]
        return t

    def get(data):
        return _show(table(data).get(key))

    def put(data, s):
        t = table(data, make=True)
        if text:
            if s.strip():
                v = s.strip()
                try:
                    v = float(v)       # an expression that is a number is kept a number
                except ValueError:
                    pass
                t[key] = v
            elif optional:
                t.pop(key, None)
            else:
                raise edits.EditError(f"{label}: give a value")
            return
        v = _num(s, label, optional)
        if v is None:
            t.pop(key, None)
        else:
            if positive and v <= 0:
                raise edits.EditError(f"{label}: must be positive, got {v:g}")
            t[key] = v
    path = ".".join([str(k + 1) if isinstance(k, int) else k for k in table_path] + [key])
    return Field(label, unit, get, put, path=path if vary else None)


def fields_of(data: dict, selection) -> list:
    """The fields shown for a selection: (kind, key) or None (the mechanism)."""
    kind, key = selection if selection else (None, None)
    out = []
    if kind == "point" and key in data.get("points", {}):
        for i, axis in enumerate("xy"):
            def get(d, i=i):
                return _show(float(d["points"][key][i]))

            def put(d, s, i=i, axis=axis):
                p = list(d["points"][key])
                p[i] = _num(s, f"{key} {axis}")
                d["points"][key] = p
            out.append(Field(f"{key} {axis}", "length", get, put,
                             path=f"points.{key}.{axis}"))
        for i, s in enumerate(data.get("sliders", [])):
            if s.get("point") == key:
                out.append(_key(("sliders", i), "angle", "slider angle", "angle_deg"))
                out.append(_key(("sliders", i), "mass", "slider mass", "mass", optional=True))
        for i, ld in enumerate(data.get("loads", [])):
            if ld.get("point") == key:
                for j, c in enumerate("xy"):
                    def get(d, i=i, j=j):
                        return _show(d["loads"][i]["force"][j])

                    def put(d, s, i=i, j=j):
                        v = s.strip()
                        if not v:
                            raise edits.EditError("a load's component: give a value")
                        try:
                            v = float(v)
                        except ValueError:
                            pass
                        d["loads"][i]["force"][j] = v
                    out.append(Field(f"load F{c}", "force", get, put,
                                     path=f"loads.{i + 1}.force.{c}"))
        for i, dr in enumerate(data.get("drivers", [])):
            if dr.get("slider") == key:
                k = "position" if "position" in dr else "force"
                out.append(_key(("drivers", i), k, f"driver {k}",
                                "length" if k == "position" else "force", text=True))
    elif kind == "link" and key in data.get("links", {}):
        L = data["links"][key]
        if len(L.get("points", [])) >= 2 and all(p in data["points"] for p in L["points"][:2]):
            a, b = L["points"][:2]
            out.append(Field(f"length {a}{b}", "length",
                             lambda d: _show(edits.link_length(d, key)),
                             lambda d, s: edits.set_link_geometry(
                                 d, key, length=_num(s, "the length"))))
            out.append(Field(f"angle {a}{b}", "angle_deg",
                             lambda d: _show(math.degrees(edits.drawn_angle(d, a, b))),
                             lambda d, s: edits.set_link_geometry(
                                 d, key, angle_deg=_num(s, "the angle"))))
        out.append(_key(("links", key), "mass", "mass", "mass", optional=True))
        for j, c in enumerate("xy"):
            def get(d, j=j):
                com = d["links"][key].get("com")
                return _show(float(com[j])) if com else ""

            def put(d, s, j=j, c=c):
                v = _num(s, f"centre of mass {c}", optional=True)
                link = d["links"][key]
                if v is None:
                    link.pop("com", None)
                    return
                com = list(link.get("com") or _centroid(d, key))
                com[j] = v
                link["com"] = com
            out.append(Field(f"centre of mass {c}", "length", get, put,    # (a pair: if given)
                             path=f"links.{key}.com.{c}" if L.get("com") else None))
        out.append(_key(("links", key), "inertia", "inertia", "inertia", optional=True))
        out.append(_key(("links", key), "EA", "EA", "force", optional=True, positive=True))
        out.append(_key(("links", key), "EI", "EI", "flexural", optional=True, positive=True))
        for i, dr in enumerate(data.get("drivers", [])):
            if "from" in dr and {dr["from"], dr["to"]} <= set(L.get("points", [])):
                k = "angle" if "angle" in dr else "torque"
                out.append(_key(("drivers", i), k, f"driver {k}",
                                "angle" if k == "angle" else "moment", text=True))
                # the actuator's reference body: the ground, or a link it turns against
                others = tuple(n for n in data.get("links", {}) if n != key)

                def put_ref(d, s, i=i):
                    if s == "ground":
                        d["drivers"][i].pop("relative_to", None)
                    else:
                        d["drivers"][i]["relative_to"] = s
                out.append(Field("driver relative to", None,
                                 lambda d, i=i: d["drivers"][i].get("relative_to", "ground"),
                                 put_ref, ("ground",) + others))
    elif kind == "spring" and isinstance(key, int) and key < len(data.get("springs", [])):
        out.append(_key(("springs", key), "k", "stiffness k", "stiffness"))
        out.append(_key(("springs", key), "c", "damping c", "damping", optional=True))
        out.append(_key(("springs", key), "length", "free length", "length", optional=True,
                        positive=True))
    else:
        out.append(_key((), "title", "title", None, optional=True, text=True, vary=False))
        out.append(Field("units", None, lambda d: d.get("units", "SI"),
                         lambda d, s: d.__setitem__("units", s), ("SI", "IPS")))
        out.append(_key((), "gravity", "gravity", "acceleration", optional=True))
        out.append(Field("analysis", None,
                         lambda d: d.get("analysis", {}).get("kind", "kinematic"),
                         lambda d, s: d.setdefault("analysis", {}).__setitem__("kind", s),
                         ("kinematic", "inverse", "forward", "static", "equilibrium")))
        out.append(_key(("analysis",), "dt", "output interval dt", "time", positive=True))
        out.append(_key(("analysis",), "duration", "duration", "time"))
    return out


def _centroid(data, link):
    pts = [data["points"][p] for p in data["links"][link]["points"]]
    return [sum(p[0] for p in pts) / len(pts), sum(p[1] for p in pts) / len(pts)]


class PropertiesPanel(QWidget):
    """The fields of ``page.selection``; rebuilt when the selection or the data change.
    A field's context menu offers "vary in a study" (``vary_requested(path, value)``)."""

    vary_requested = Signal(str, float)

    def __init__(self, page, parent=None):
        super().__init__(parent)
        self.page = page
        self.title = QLabel()
        self.form_host = QWidget()
        self.form = QFormLayout(self.form_host)
        lay = QVBoxLayout(self)
        lay.addWidget(self.title)
        lay.addWidget(self.form_host)
        lay.addStretch(1)
        self.editors: dict = {}     # label -> its widget (tests type into them)
        self.setMinimumWidth(250)

    def refresh(self) -> None:
        data = self.page.sketch.data
        while self.form.rowCount():
            self.form.removeRow(0)
        self.editors = {}
        if data is None:
            self.title.setText("")
            return
        sel = self.page.selection
        kind, key = sel if sel else (None, None)
        self.title.setText({"point": f"<b>point {key}</b>", "link": f"<b>link {key}</b>",
                            "spring": f"<b>spring {key + 1 if isinstance(key, int) else ''}"
                                      f"</b>"}.get(kind, "<b>mechanism</b>"))
        system = data.get("units", "SI")
        for f in fields_of(data, sel):
            unit = unit_label(f.unit, system)
            label = f"{f.label}" + (f" ({unit})" if unit else "")
            if f.choices:
                w = QComboBox()
                w.addItems(list(f.choices))
                w.setCurrentText(f.get(data))
                w.currentTextChanged.connect(lambda s, f=f: self._set(f, s))
            else:
                w = QLineEdit(f.get(data))
                w.editingFinished.connect(lambda f=f, w=w: self._set(f, w.text()))
                if f.path is not None:
                    from ..study.hooks import offer_vary
                    offer_vary(w, f.path, self.vary_requested.emit)
            self.editors[f.label] = w
            self.form.addRow(label, w)

    def _set(self, f: Field, text: str) -> None:
        data = self.page.sketch.data
        if data is None or f.get(data) == text.strip():
            return
        self.page.sketch.edit(f"set {f.label}", f.set, text)
