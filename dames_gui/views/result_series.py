"""The numbers behind every presentation of the results window (thesis 4.3), without Qt.

A presentation turns ``Results`` into named ``Series`` (x, y and their axis labels
with units).  The same series feed the chart, the table, the CSV file and the
printout, so all of them show exactly the same numbers.

Units come from the project's unit system (``model.settings.units``, 'SI' or
'IPS'); values are never converted, as in the thesis (consistent units).
A coordinate is a length when some element's length varies with it (``ivl``),
otherwise an angle (``ialv``, ``igiv``, ``igtv``).

Element internal forces are read from ``element_loads`` (Pe, the loads acting on
the element at its freedoms N1..N6, in the end axes at gamma_i / gamma_t):
the axial force is the terminal end force along the element direction e, the shear
the terminal end force along n = e turned +90 deg (both derived in
docs/theory.md, "Element internal forces from Pe"; computed by
dames_core.internal_forces).

The element angles and the freedom roles are those of the model's Assembly when the
caller has one at hand (``assembly``: the document's, of the model as it is now),
else they are built from the model: the same numbers, built once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dames_core.internal_forces import element_angles, internal_force
from dames_core.model import UNIT_SYSTEMS, unit_text  # noqa: F401 (rs.UNIT_SYSTEMS)

_RATE = {0: "", 1: "/s", 2: "/s²"}

#: element force components: key -> (name, dimension)
FORCE_COMPONENTS = {
    "axial": ("axial force", "force"),
    "shear": ("shear force", "force"),
    "Mi": ("moment at the initial end", "moment"),
    "Mt": ("moment at the terminal end", "moment"),
    "N1": ("N1 (moment, initial end)", "moment"),
    "N2": ("N2 (x' force, initial end)", "force"),
    "N3": ("N3 (y' force, initial end)", "force"),
    "N4": ("N4 (moment, terminal end)", "moment"),
    "N5": ("N5 (x' force, terminal end)", "force"),
    "N6": ("N6 (y' force, terminal end)", "force"),
}

#: extras whose columns are loads (forces or moments); the rest carry no unit
_LOAD_EXTRAS = {"loads", "reactions", "driving_loads", "natural_loads", "primary_loads",
                "drives", "D"}
#: the extras the "Driving loads" presentation shows (not repeated under "Other
#: results"): the motor torques an inverse or static analysis finds at held rotations
#: (``driving_loads``, all moments: dames_core.structure), and the known driving loads
#: fpc(i) a forward run applies (``drives``, a moment or a force by the kind of the
#: primary coordinate's freedom npf)
DRIVING_EXTRAS = ("driver_loads", "driving_loads", "drives")


#: the extras of the "Natural frequencies" presentation and the simulation window's modes
MODE_EXTRAS = ("frequencies", "mode_shapes")
#: the extras "Other results" leaves to their own presentations
_NOT_OTHER = DRIVING_EXTRAS + MODE_EXTRAS


def _driving(results) -> tuple:
    """The extras of the "Driving loads" page: a mechanism file's ``driver_loads`` (one
    per driver, named by it) when the run has them, else the motors' ``driving_loads``
    and a forward run's ``drives``."""
    if "driver_loads" in results.extras:
        return ("driver_loads",)
    return DRIVING_EXTRAS[1:]


def unit(units: str, dimension: str, rate: int = 0) -> str:
    """'m/s²' for ('SI', 'length', 2); '' for a pure number (the units of
    :data:`dames_core.model.UNITS`)."""
    base = unit_text(dimension, units)
    if not base:
        return "1/s" if rate == 1 else ("1/s²" if rate == 2 else "")
    return base + _RATE[rate]


def labelled(name: str, u: str) -> str:
    return f"{name} ({u})" if u else name


@dataclass
class Series:
    """One curve: y against x, with the time of each point when x is not the time."""

    name: str
    x: np.ndarray
    y: np.ndarray
    x_label: str
    y_label: str
    t: np.ndarray | None = None     # for XY paths: the time of each point
    t_label: str = ""


@dataclass
class Presentation:
    key: str
    title: str
    equal_axes: bool = False        # XY paths: one scale on both axes


def coordinate_dimension(model, k: int) -> str:
    """'length' or 'angle' for coordinate phi_k (1-based), see the module docstring."""
    for e in model.elements:
        if abs(int(e.ivl)) == k:
            return "length"
    return "angle"


def presentations(results, model) -> list[Presentation]:
    """The presentations that have numbers in these results, in the thesis's order."""
    out = []

    def has(a):
        return a.size > 0 and bool(np.isfinite(a).any())

    if results.q.shape[1]:
        out.append(Presentation("positions", "Coordinates: positions"))
    if has(results.qd):
        out.append(Presentation("velocities", "Coordinates: velocities"))
    if has(results.qdd):
        out.append(Presentation("accelerations", "Coordinates: accelerations"))
    if any(has(np.asarray(y, dtype=float)) for *_, y in _extra_columns(results, _driving(results))):
        out.append(Presentation("driving", "Driving loads"))
    if results.element_loads.shape[1] and has(results.element_loads) and any(
            not e.is_virtual for e in model.elements):
        out.append(Presentation("forces", "Element internal forces"))
    if has(results.X):
        out.append(Presentation("deflections", "Joint deflections"))
    out.append(Presentation("joints", "Joint positions"))
    out.append(Presentation("paths", "Joint paths (XY)", equal_axes=True))
    if any(p.key in ("forces", "deflections") for p in out):
        # where is the worst (views/tables_view): first for a static analysis, which
        # has no time for the charts
        out.insert(0 if results.kind == "static" else len(out),
                   Presentation("tables", "Tables: largest first"))
    if results.kind == "equilibrium" and results.n:
        out.append(Presentation("configurations", "Initial guess and equilibrium"))
    if has(np.asarray(results.extras.get("frequencies", np.zeros(0)), dtype=float)):
        out.append(Presentation("frequencies", "Natural frequencies"))
    if _extra_columns(results, exclude=_NOT_OTHER):
        out.append(Presentation("extras", "Other results"))
    return out


def time_axis(results, units: str):
    if results.kind == "equilibrium":
        return "iteration"
    return labelled("t", unit(units, "time"))


def joint_rows(results, model) -> list[int]:
    """The results' joint axis position of each joint of ``model.joints``, in order."""
    row = {jn: i for i, jn in enumerate(results.joint_numbers)}
    return [row[j.jn] for j in model.joints]


def _joint_names(results, model) -> list[str]:
    """A mechanism file's point names, else 'joint N'."""
    if getattr(model, "mechanism", None) is not None and \
            len(results.joint_names) == len(results.joint_numbers):
        return list(results.joint_names)
    return [f"joint {jn}" for jn in results.joint_numbers]


# -- the curves one can choose, per presentation --------------------------------------
def choices(results, model, key: str, assembly=None, cache: dict | None = None) -> list[str]:
    """Names of the curves of a presentation (what the chooser lists), each built once
    in linear time; ``cache`` (as in ``element_forces``) keeps them per presentation."""
    if cache is not None:
        names = cache.get(("names", key))
        if names is None:
            names = cache[("names", key)] = _choices(results, model, key, assembly)
        return names
    return _choices(results, model, key, assembly)


def _choices(results, model, key: str, assembly=None) -> list[str]:
    if key in ("positions", "velocities", "accelerations"):
        if getattr(model, "mechanism", None) is not None and \
                len(results.coordinate_names) == results.q.shape[1]:
            return list(results.coordinate_names)    # crank.angle, C.travel
        return [f"phi{k + 1}" for k in range(results.q.shape[1])]
    if key == "forces":
        return [f"element {ne}" for ne, e in zip(results.element_numbers, model.elements)
                if not e.is_virtual]
    if key == "deflections":
        return freedom_names(_roles(model, assembly), _x_freedoms(results, model, assembly))
    if key == "joints":
        return [f"{name} {c}" for name in _joint_names(results, model) for c in ("x", "y")]
    if key == "paths":
        return _joint_names(results, model)
    if key in ("tables", "structure"):   # pages of their own: no curves
        return []
    if key == "configurations":
        return ["initial guess x", "initial guess y", "equilibrium x", "equilibrium y"]
    if key == "driving":
        return _extra_columns(results, _driving(results)).names(with_extra=False)
    if key == "frequencies":
        return _frequency_names(results)
    if key == "extras":
        return _extra_columns(results, exclude=_NOT_OTHER).names(with_extra=True)
    raise KeyError(key)


def default_choice(results, model, key: str, assembly=None,
                   cache: dict | None = None) -> list[int]:
    """The curves shown first: a few, so a large model still gives a readable chart."""
    n = len(choices(results, model, key, assembly, cache))
    if key in ("configurations", "frequencies"):
        return list(range(n))
    if key in ("joints", "paths"):   # the joints that move farthest, not the ground ones
        pos = results.joint_pos
        extent = np.nan_to_num(np.ptp(pos, axis=0).max(axis=1)) if results.n else np.zeros(0)
        far = sorted(np.argsort(-extent, kind="stable")[:2 if key == "joints" else 3])
        return [2 * j + c for j in far for c in (0, 1)] if key == "joints" else list(far)
    return list(range(min(n, 3)))


def series(results, model, key: str, chosen, component: str = "axial",
           cache: dict | None = None, assembly=None) -> list[Series]:
    """The Series of the chosen curves (indices into ``choices``); ``cache`` as in
    ``element_forces``; ``assembly`` as in the module docstring."""
    units = model.settings.units
    chosen = list(chosen)
    names = choices(results, model, key, assembly, cache)
    tl = time_axis(results, units)
    t = results.t
    if key in ("positions", "velocities", "accelerations"):
        rate = {"positions": 0, "velocities": 1, "accelerations": 2}[key]
        data = {0: results.q, 1: results.qd, 2: results.qdd}[rate]
        out = []
        for i in chosen:
            u = unit(units, coordinate_dimension(model, i + 1), rate)
            out.append(Series(names[i], t, data[:, i], tl, labelled(_RATE_NAME[rate], u)))
        return out
    if key == "forces":
        name, dim = FORCE_COMPONENTS[component]
        elastic = [i for i, e in enumerate(model.elements) if not e.is_virtual]
        values = element_forces(results, model, component, cache, assembly)
        return [Series(names[i], t, values[:, elastic[i]], tl,
                       labelled(name, unit(units, dim))) for i in chosen]
    if key == "deflections":
        freedoms = _x_freedoms(results, model, assembly)
        roles = _roles(model, assembly)
        out = []
        for i in chosen:
            dim = "angle" if roles.kinds_of(freedoms[i]) == ["rotation"] else "length"
            out.append(Series(names[i], t, results.X[:, i], tl,
                              labelled("deflection", unit(units, dim))))
        return out
    if key == "joints":
        u = unit(units, "length")
        return [Series(names[i], t, results.joint_pos[:, i // 2, i % 2], tl,
                       labelled("position", u)) for i in chosen]
    if key == "paths":
        u = unit(units, "length")
        return [Series(names[i], results.joint_pos[:, i, 0], results.joint_pos[:, i, 1],
                       labelled("x", u), labelled("y", u), t=t, t_label=tl) for i in chosen]
    if key == "tables":
        return []
    if key == "configurations":
        u = unit(units, "length")
        jn = np.asarray(results.joint_numbers, dtype=float)
        rows = {0: results.joint_pos[0, :, 0], 1: results.joint_pos[0, :, 1],
                2: results.joint_pos[-1, :, 0], 3: results.joint_pos[-1, :, 1]}
        return [Series(names[i], jn, rows[i], "joint", labelled("position", u))
                for i in chosen]
    if key == "frequencies":
        f = np.asarray(results.extras["frequencies"], dtype=float)
        lines = results.info.get("motion_frequencies", [])
        u = labelled("frequency", "Hz")
        return [Series(names[i], t, f[:, i] if i < f.shape[1] else
                       np.full(results.n, float(lines[i - f.shape[1]])), tl, u)
                for i in chosen]
    if key == "driving":
        cols = _extra_columns(results, _driving(results))
        dims = _driving_dimensions(results, model, assembly)
        out = []
        for i in chosen:
            dim = dims[i]
            name = "torque" if dim == "moment" else "force"
            out.append(Series(names[i], t, cols[i][2], tl, labelled(name, unit(units, dim))))
        return out
    if key == "extras":
        cols = _extra_columns(results, exclude=_NOT_OTHER)
        out = []
        for i in chosen:
            name, _label, y = cols[i]
            u = unit(units, "energy") if name == "energy" else (
                f"{unit(units, 'force')}, {unit(units, 'moment')}" if name in _LOAD_EXTRAS
                else "")
            out.append(Series(names[i], t, y, tl, labelled("value", u)))
        return out
    raise KeyError(key)


_RATE_NAME = {0: "position", 1: "velocity", 2: "acceleration"}


def table(series_list: list[Series]):
    """(headers, columns) of a table of the series: one shared x column when the
    series share their x, else for each series its x and y (and the time once)."""
    if not series_list:
        return [], []
    first = series_list[0]
    if first.t is not None:
        headers, cols = [first.t_label], [first.t]
        for s in series_list:
            headers += [f"{s.name} {s.x_label}", f"{s.name} {s.y_label}"]
            cols += [s.x, s.y]
        return headers, cols
    if all(s.x is first.x or np.array_equal(s.x, first.x) for s in series_list):
        return ([first.x_label] + [f"{s.name} {s.y_label}" for s in series_list],
                [first.x] + [s.y for s in series_list])
    headers, cols = [], []
    for s in series_list:
        headers += [f"{s.name} {s.x_label}", f"{s.name} {s.y_label}"]
        cols += [s.x, s.y]
    return headers, cols


# -- derived quantities ----------------------------------------------------------------
def element_forces(results, model, component: str, cache: dict | None = None,
                   assembly=None) -> np.ndarray:
    """(n, nel): one component of every element's internal load
    (:func:`dames_core.internal_forces.internal_force`, the formulas' one home).

    ``cache`` (a dict the caller keeps per Results) spares recomputing the angles."""
    if component in ("axial", "shear"):
        alpha, _gi, gamma_t = angles_over_time(results, model, cache, assembly)
        return internal_force(results.element_loads, component, alpha, gamma_t)
    return internal_force(results.element_loads, component)


def angles_over_time(results, model, cache: dict | None = None, assembly=None):
    """Element orientations alpha and end freedom-axis angles gamma_i, gamma_t, each
    (n, nel), at every output step (:func:`dames_core.internal_forces.element_angles`):
    ``assembly``'s geometry when one is given, else the model's."""
    if cache is not None and "angles" in cache:
        return cache["angles"]
    if assembly is not None:
        geom = assembly.geometry
    else:
        from dames_core.geometry import Geometry
        geom = Geometry(model)
    angles = element_angles(geom, results.q)
    if cache is not None:
        cache["angles"] = angles
    return angles


def joint_deflections(results, model, assembly=None) -> np.ndarray | None:
    """(n, nj, 2): the elastic translation of every joint in global x, y
    (:func:`dames_core.deflection.joint_deflection`, which a run leaves in
    ``Results.joint_deflection``), 0 at joints no elastic element reaches; None when the
    analysis computed no deflections.  ``assembly`` as in the module docstring."""
    X = results.X
    if X.size == 0 or not np.isfinite(X).any():
        return None
    defl = results.joint_deflection
    if defl is None:      # results read from an older file
        from dames_core.deflection import joint_deflection
        if assembly is None:
            from dames_core import prepare
            assembly = prepare(model)[1]
            if assembly is None:
                return None
        defl = joint_deflection(results, assembly)
    return np.nan_to_num(defl)


def document_assembly(document, model):
    """The document's Assembly when it is of ``model`` as it is now (the document's own
    model, checked since its last change), else None: then the model's pieces are built."""
    if document is None or getattr(document, "model", None) is not model:
        return None
    current = getattr(document, "current_assembly", None)
    return current() if current is not None else None


def _roles(model, assembly=None):
    """The freedom roles: ``assembly``'s when one is given, else the model's."""
    if assembly is not None:
        return assembly.roles
    from dames_core.freedoms import freedom_roles
    return freedom_roles(model)


def _x_freedoms(results, model, assembly=None) -> list[int]:
    """Freedom number of each column of X (the analysis labels them; else the roles)."""
    labels = results.extra_labels.get("X")
    if labels is not None and len(labels) == results.X.shape[1]:
        return [int(n) for n in labels]
    return list(_roles(model, assembly).active)[:results.X.shape[1]]


def freedom_names(roles, numbers) -> list[str]:
    """The name of each freedom number, e.g. "X4 (rotation at joint 2)", "X7 (x'/y' at
    joint 3, 5)": the kinds it is used in and the joints it sits at, sorted
    (:meth:`FreedomRoles.places <dames_core.freedoms.FreedomRoles.places>`, one pass over
    the uses: linear in the model's size)."""
    kinds, joints = roles.places(numbers)
    return [f"X{n} ({k}{' at joint ' + j if j else ''})"
            for n, k, j in zip(np.asarray(numbers, dtype=int).tolist(), kinds, joints)]


def _frequency_names(results) -> list[str]:
    """f1..fK (the run's extras['frequencies'], continued modes), then each harmonic of
    the motion (``info['motion_frequencies']``) as a line: "motion 2nd harmonic
    (16 Hz)"."""
    k = np.asarray(results.extras["frequencies"]).shape[1]
    labels = list(results.extra_labels.get("frequencies", []))
    names = labels if len(labels) == k else [f"f{j}" for j in range(1, k + 1)]
    lines = results.info.get("motion_frequencies", [])
    if len(lines) == 1:
        return names + [f"motion ({float(lines[0]):.3g} Hz)"]
    from dames_core.modes import ordinal
    return names + [f"motion {ordinal(j)} harmonic ({float(h):.3g} Hz)"
                    for j, h in enumerate(lines, start=1)]


def _driving_dimensions(results, model, assembly=None) -> list[str]:
    """'moment' or 'force' of each column of the "Driving loads" presentation (see
    DRIVING_EXTRAS): column i of ``drives`` is fpc(i+1), at freedom npf of primary i."""
    out, roles = [], None
    drive = 0
    mech = getattr(model, "mechanism", None)
    for i, (name, _label, _y) in enumerate(_extra_columns(results, _driving(results))):
        if name == "driver_loads":     # each driver says what it is
            out.append(mech.drivers[i].unit if mech is not None else "moment")
            continue
        if name == "driving_loads":
            out.append("moment")
            continue
        if roles is None:
            roles = _roles(model, assembly)
        prims = model.primaries
        npf = int(prims[drive].npf) if drive < len(prims) else 0
        out.append("moment" if roles.kinds_of(npf) == ["rotation"] else "force")
        drive += 1
    return out


def _extra_columns(results, only=None, exclude=()) -> "_ExtraColumns":
    """(extra name, column label, values) of every column of every extra (of those named
    in ``only`` when given, in that order; but those in ``exclude``), as a sequence."""
    names = list(results.extras) if only is None else [n for n in only if n in results.extras]
    blocks = []
    for name in names:
        if name in exclude:
            continue
        v = np.asarray(results.extras[name], dtype=float)
        if v.ndim == 0 or not v.size:
            continue
        blocks.append((name, list(results.extra_labels.get(name, [])),
                       v.reshape(v.shape[0], -1)))
    return _ExtraColumns(blocks)


class _ExtraColumns:
    """The columns of some extras, each (extra name, column label, values), found by
    position: a static frame's reactions and loads are 10^5 columns, read here without
    a tuple (or a label) built for each until it is asked for."""

    def __init__(self, blocks):
        self.blocks = blocks          # (extra name, labels, values (n, k))
        self.starts = np.cumsum([0] + [v.shape[1] for _, _, v in blocks])

    def __len__(self):
        return int(self.starts[-1])

    def __getitem__(self, i):
        if not 0 <= i < len(self):
            raise IndexError(i)
        b = int(np.searchsorted(self.starts, i, side="right")) - 1
        name, labels, v = self.blocks[b]
        j = i - int(self.starts[b])
        return name, self._label(labels, j), v[:, j]

    def __iter__(self):
        return (self[i] for i in range(len(self)))

    @staticmethod
    def _label(labels, j) -> str:
        return str(labels[j]) if j < len(labels) else str(j + 1)

    def names(self, with_extra: bool) -> list[str]:
        """Every column's label ("loads: P1" when ``with_extra``), in order."""
        out = []
        for name, labels, v in self.blocks:
            k = v.shape[1]
            own = [str(x) for x in labels[:k]] + [str(j + 1) for j in range(len(labels), k)]
            out += [f"{name}: {x}" for x in own] if with_extra else own
        return out
