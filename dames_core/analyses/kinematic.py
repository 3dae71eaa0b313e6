"""Kinematic analysis (kd = 0, thesis 3.1): positions, velocities, accelerations.

Time steps 0, dt, ..., tt.  Each step's Newton starts from the previous state
extrapolated with its velocity and acceleration (a second-order Taylor step,
:func:`~dames_core.analyses.common.prescribed_states`), so the mechanism keeps the
geometric inversion that the initial estimates chose and Newton needs about half
the corrections it would need from the previous position
(``info['newton_iterations_max']`` reports them).
"""
from __future__ import annotations

from .common import Setup, keeping_partial, prescribed_states, time_grid


def solve(model, opts):
    setup = Setup(model, opts, kind="kinematic")
    kin = setup.kinematics()
    times = time_grid(model)
    b = setup.builder(len(times))
    with keeping_partial(b):
        kin.check_counts()
        states = prescribed_states(kin, times, model.initial_coordinates())
        for step, st in enumerate(states):
            setup.add_row(b, st.t, st.q, st.qd, st.qdd)
            _count_iterations(b.info, step, st.iterations)
            yield setup.progress(step + 1, len(times), st.t)
    return setup.finish(b)


def _count_iterations(info, step, iterations):
    """Newton corrections: from the estimates at the first step, the most in any later."""
    if step == 0:
        info["newton_iterations_start"] = iterations
    else:
        info["newton_iterations_max"] = max(info.get("newton_iterations_max", 0), iterations)
