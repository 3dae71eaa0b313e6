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

import numpy as np

from ..errors import AnalysisFailure, Cancelled
from .common import Setup, time_grid
from .static import StructureStep


def solve(model, opts):
    setup = Setup(model, opts, kind="inverse")
    step = StructureStep(setup)
    kin = setup.kinematics()
    kin.check_counts()
    times = time_grid(model)
    b = setup.builder(len(times))
    step.label(b)
    q = np.array(model.initial_coordinates(), dtype=float)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    prev_t = None
    try:
        for n, t in enumerate(times):
            if prev_t is not None:
                h = t - prev_t
                q = q + h * qd + 0.5 * h * h * qdd   # keeps the chosen inversion
            st = kin.solve_state(t, q)
            q, qd, qdd = st.q, st.qd, st.qdd
            setup.add_row(b, t, q, qd, qdd, **step.row(t, q, qd, qdd))
            prev_t = t
            yield setup.progress(n + 1, len(times), t)
    except AnalysisFailure as exc:
        exc.partial = b.build(partial=True, message=str(exc))
        raise
    except Cancelled:
        raise Cancelled(partial=b.build(partial=True, message="cancelled")) from None
    return step.finish(b)
