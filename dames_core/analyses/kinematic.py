"""Kinematic analysis (kd = 0, thesis 3.1): positions, velocities, accelerations.

Time steps 0, dt, ..., tt.  Each step's Newton starts from the previous state
extrapolated with its velocity and acceleration (a second-order Taylor step), so
the mechanism keeps the geometric inversion that the initial estimates chose and
Newton needs about half the corrections it would need from the previous position
(``info['newton_iterations_max']`` reports them).
"""
from __future__ import annotations

import numpy as np

from ..errors import AnalysisFailure, Cancelled, EvaluationError
from .common import Setup, time_grid


def solve(model, opts):
    setup = Setup(model, opts, kind="kinematic")
    kin = setup.kinematics()
    times = time_grid(model)
    b = setup.builder(len(times))
    q = np.array(model.initial_coordinates(), dtype=float)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    prev_t = None
    try:
        kin.check_counts()
        for step, t in enumerate(times):
            if prev_t is not None:
                h = t - prev_t
                q = q + h * qd + 0.5 * h * h * qdd   # keeps the chosen inversion
            st = kin.solve_state(t, q)
            q, qd, qdd = st.q, st.qd, st.qdd
            setup.add_row(b, t, q, qd, qdd)
            _count_iterations(b.info, step, st.iterations)
            prev_t = t
            yield setup.progress(step + 1, len(times), t)
    except (AnalysisFailure, EvaluationError) as exc:
        # the rows solved so far go with the failure (an EvaluationError of the user
        # code carries them too, as ``partial``)
        exc.partial = b.build(partial=True, message=str(exc))
        raise
    except Cancelled:
        raise Cancelled(partial=b.build(partial=True, message="cancelled")) from None
    return setup.finish(b)


def _count_iterations(info, step, iterations):
    """Newton corrections: from the estimates at the first step, the most in any later."""
    if step == 0:
        info["newton_iterations_start"] = iterations
    else:
        info["newton_iterations_max"] = max(info.get("newton_iterations_max", 0), iterations)
