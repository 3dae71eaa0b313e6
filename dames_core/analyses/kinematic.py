"""Kinematic analysis (kd = 0, thesis 3.1): positions, velocities, accelerations.

Time steps 0, dt, ..., tt.  Each step's Newton starts from the previous state
extrapolated with its velocity and acceleration (a second-order Taylor step,
:func:`~dames_core.kinematics.prescribed_states`), so the mechanism keeps the
geometric inversion that the initial estimates chose and Newton needs about half
the corrections it would need from the previous position
(``info['newton_iterations_max']`` reports them).  Long runs take the kinematic-batch
accelerator (:mod:`dames_core.accel.batch`) when the registry chooses it.
"""
from __future__ import annotations

from .. import accel
from ..accel import batch
from ..kinematics import prescribed_states
from .common import Setup, keeping_partial, time_grid


def solve(assembly, opts):
    setup = Setup(assembly, opts, kind="kinematic")
    model = setup.model
    kin = setup.kinematics()
    times = time_grid(model)
    b = setup.builder(len(times))
    with keeping_partial(b):
        kin.check_counts()
        q0 = model.initial_coordinates()
        report = None
        if accel.choose("kinematic-batch", assembly, len(times)):
            report = batch.Report()
            states = batch.batched_states(setup, kin, times, q0, report)
        else:
            states = prescribed_states(kin, times, q0)
        try:
            yield from _rows(setup, b, states, times)
        finally:       # (before keeping_partial builds a failure's partial results)
            if report is not None:
                b.info["batch"] = report.info()
                if report.steps:
                    accel.record(b.info, "kinematic-batch")
    return setup.finish(b)


def _rows(setup, b, states, times):
    """The rows of the states (and Blocks of states) of a run, with its progress."""
    step = 0
    for st in states:
        if st is batch.RESTART:      # the sequential loop from step 0: rows again
            b.__dict__.update(setup.builder(len(times)).__dict__)
            step = 0
            continue
        if isinstance(st, batch.Block):     # K steps of the batch (accel/batch.py)
            jp, jv, ja = st.joints
            b.add_rows(st.t, q=st.q, qd=st.qd, qdd=st.qdd, joint_pos=jp, joint_vel=jv,
                       joint_acc=ja)
            if step == 0:
                _count_iterations(b.info, 0, int(st.iterations[0]))
            _count_iterations(b.info, max(step, 1), int(st.iterations.max()))
            step += len(st)
            yield setup.progress(step, len(times), float(st.t[-1]))
            continue
        setup.add_row(b, st.t, st.q, st.qd, st.qdd)
        _count_iterations(b.info, step, st.iterations)
        yield setup.progress(step + 1, len(times), st.t)
        step += 1


def _count_iterations(info, step, iterations):
    """Newton corrections: from the estimates at the first step, the most in any later."""
    if step == 0:
        info["newton_iterations_start"] = iterations
    else:
        info["newton_iterations_max"] = max(info.get("newton_iterations_max", 0), iterations)
