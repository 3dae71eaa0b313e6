"""Inverse dynamics (kd = 1 with npc = 0, thesis 3.2): the loads of a prescribed motion.

At every time step 0, dt, ..., tt: the kinematic solution (all coordinates from
the constraints, as in kd = 0), then the loads on the structure (usl, weights and
the d'Alembert loads of the lumped and variable masses at that state), then
K X = P with K rebuilt at that configuration.  Rows: X (BK5), the element loads Pe
(BK6), ``reactions``, ``driving_loads`` (motor torques at held rotations) and
``natural_loads``.  Actuators between bodies (a shared active rotation, Example 5's
joint 3) are read from ``element_loads``: the N1 or N4 column of the driven element.
"""
from __future__ import annotations

from ..kinematics import prescribed_states
from .common import Setup, keeping_partial, time_grid
from .static import StructureStep


def solve(assembly, opts):
    setup = Setup(assembly, opts, kind="inverse")
    model = setup.model
    step = StructureStep(setup)
    kin = setup.kinematics()
    times = time_grid(model)
    b = setup.builder(len(times))
    step.label(b)
    with keeping_partial(b):
        kin.check_counts()
        states = prescribed_states(kin, times, model.initial_coordinates())
        for n, st in enumerate(states):
            setup.add_row(b, st.t, st.q, st.qd, st.qdd, **step.row(st.t, st.q, st.qd, st.qdd))
            yield setup.progress(n + 1, len(times), st.t)
    return step.finish(b)
