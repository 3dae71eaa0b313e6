"""What every analysis needs: user code, geometry, kinematics, the time grid, rows."""
from __future__ import annotations

from contextlib import contextmanager

import numpy as np

from ..constraints import ConstraintSystem
from ..errors import AnalysisFailure, Cancelled, EvaluationError
from ..geometry import Geometry
from ..kinematics import Kinematics
from ..results import ResultsBuilder


def time_grid(model) -> np.ndarray:
    """0, dt, 2 dt, ..., tt (tt included when it is a whole number of steps)."""
    dt, tt = float(model.char.dt), float(model.char.tt)
    if dt <= 0 or tt <= 0:
        return np.array([0.0])
    n = int(np.floor(tt / dt + 1e-9))
    return dt * np.arange(n + 1)


class Setup:
    """The pieces built once per run from a model snapshot."""

    def __init__(self, model, opts, kind, n_free=None):
        from ..lang import UserCode   # the language compiles the three sections once
        self.model = model
        self.opts = opts
        self.kind = kind
        self.uc = UserCode.from_model(model, derive=opts.get("derive", True),
                                      check=opts.get("check_derivatives", True))
        self.geom = Geometry(model)
        self.system = ConstraintSystem(model, self.uc, self.geom)
        self.n_free = n_free   # number of elastic freedoms in X (0 for kinematics)

    def kinematics(self, unknown=None) -> Kinematics:
        return Kinematics(self.system, unknown, tolerance=self.opts.get("tolerance", 1e-10),
                          max_iterations=self.opts.get("max_iterations", 50))

    def builder(self, n) -> ResultsBuilder:
        g = self.geom
        return ResultsBuilder(self.kind, n, g.M, g.nj, self.n_free or 0, g.nel,
                              joint_numbers=g.joint_numbers, element_numbers=g.element_numbers)

    def add_row(self, b, t, q, qd, qdd, **more):
        pos, vel, acc = self.geom.joint_kinematics(q, qd, qdd)
        b.add(t, q=q, qd=qd, qdd=qdd, joint_pos=pos, joint_vel=vel, joint_acc=acc, **more)

    def progress(self, step, total, t):
        from ..api import Progress
        return Progress(step=step, total=total, time=t)

    def finish(self, b, message=""):
        b.warnings.extend(self.uc.warnings)
        return b.build(message=message)


@contextmanager
def keeping_partial(builder):
    """Failures and cancels inside carry the rows built so far (``partial``)."""
    try:
        yield
    except (AnalysisFailure, EvaluationError) as exc:
        exc.partial = builder.build(partial=True, message=str(exc))
        raise
    except Cancelled:
        raise Cancelled(partial=builder.build(partial=True, message="cancelled")) from None


def prescribed_states(kin, times, q):
    """The kinematic State at every time; each Newton starts from the previous state
    extrapolated by a second-order Taylor step (keeps the chosen inversion)."""
    q = np.array(q, dtype=float)
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    prev_t = None
    for t in times:
        if prev_t is not None:
            h = t - prev_t
            q = q + h * qd + 0.5 * h * h * qdd
        st = kin.solve_state(t, q)
        q, qd, qdd = st.q, st.qd, st.qdd
        prev_t = t
        yield st
