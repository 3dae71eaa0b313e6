"""What a run's results say in the mechanism's own names (docs/mechanism.md, "How the
result reads"), for every model: ``joint_names``, ``coordinate_names``,
``joint_deflection`` and, for a model built from a mechanism description,
``extras["driver_loads"]``: the torque or force each driver applies (inverse dynamics,
read from the structure) or is given (forward dynamics and equilibrium, its
expression evaluated at each row), in the file's order of [[drivers]]."""
from __future__ import annotations

import re

import numpy as np

from ..deflection import joint_deflection
from ..lang import compile_section


def annotate(assembly, results) -> None:
    """Fill in the names (and the driver loads) of ``results`` of ``assembly``'s run."""
    if results is None:
        return
    model = assembly.model
    mech = getattr(model, "mechanism", None)
    if mech is not None:
        results.joint_names = list(mech.joint_names)
        results.coordinate_names = list(mech.coordinate_names)
        _named_labels(results, dict(zip(results.joint_numbers, mech.joint_names)))
    else:
        results.joint_names = [f"j{jn}" for jn in results.joint_numbers]
        results.coordinate_names = [f"phi{k}" for k in range(1, results.q.shape[1] + 1)]
    results.joint_deflection = joint_deflection(results, assembly)
    if mech is not None and mech.drivers and "driver_loads" not in results.extras:
        results.extras["driver_loads"] = driver_loads(assembly, results, mech.drivers)
        results.extra_labels["driver_loads"] = [d.label for d in mech.drivers]


def _named_labels(results, names: dict) -> None:
    """The extras' labels with a mechanism's point names for its joint numbers
    ("R13 (rotation at joint 1)" -> "R13 (rotation at A)")."""
    def name(m):
        return names.get(int(m.group(1)), m.group(0))
    for key, labels in results.extra_labels.items():
        results.extra_labels[key] = [re.sub(r"\bjoint (\d+)", name, str(lab))
                                     if isinstance(lab, str) else lab for lab in labels]


def driver_loads(assembly, results, drivers) -> np.ndarray:
    """(n, number of drivers): each driver's load (NaN where the run has none)."""
    n = results.n
    out = np.full((n, len(drivers)), np.nan)
    R = results.extras.get("reactions")    # none in a kinematic run: nothing to build
    slot_group = None      # the structure's reaction group of each elastic element slot
    for c, d in enumerate(drivers):
        if d.how == "given":
            out[:, c] = _given(assembly.model, results, d.expression)
        elif d.how == "reaction":
            if R is None:
                continue
            if slot_group is None:
                structure = assembly.structure()
                row = {int(e): i for i, e in enumerate(structure.elastic)}
                slot_group = structure.slot_group
            k, slot = d.slots[0]
            out[:, c] = d.sign * R[:, slot_group[row[k], slot]]
        else:
            Pe = results.element_loads
            out[:, c] = d.sign * sum(Pe[:, k, slot] for k, slot in d.slots)
    return out


def _given(model, results, expression) -> np.ndarray:
    """A driver's expression at each row of the results."""
    sec = compile_section(f"usl(1) = {expression}\nreturn", "usload", model.char.nco,
                          model.char.npc)
    values = np.full(results.n, np.nan)
    zeros = [0.0] * model.char.nco
    for i in range(results.n):
        q, qd = results.q[i], results.qd[i]
        if not np.isfinite(q).all():
            continue
        qd = np.where(np.isfinite(qd), qd, 0.0)
        out = sec(q.tolist(), qd.tolist(), zeros, float(results.t[i]), 1.0)
        values[i] = out[sec.slot["usl"]].get(1, 0.0)
    return values
