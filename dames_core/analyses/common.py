"""What every analysis needs: user code, geometry, kinematics, the time grid, rows."""
from __future__ import annotations

import math
from contextlib import contextmanager

import numpy as np

from .. import modes
from ..constraints import ConstraintSystem
from ..errors import AnalysisFailure, Cancelled, EvaluationError, ModelError, Problem, \
    UsageError
from ..kinematics import Kinematics
from ..results import Progress, ResultsBuilder

#: longest time history (steps) and largest results (bytes) a run may allocate
MAX_STEPS = 10**7
MAX_RESULTS_BYTES = 2 * 1024**3


def time_grid(model) -> np.ndarray:
    """0, dt, 2 dt, ..., tt (tt included when it is a whole number of steps)."""
    dt, tt = float(model.char.dt), float(model.char.tt)
    if dt <= 0 or tt <= 0:
        return np.array([0.0])
    steps = tt / dt
    if not steps <= MAX_STEPS:      # refused before the grid is allocated (also NaN)
        raise ModelError([Problem("characteristic", None, "dt",
                                  f"tt / dt = {tt:g} / {dt:g} = {steps:.3g} time steps is more "
                                  f"than DAMES runs ({MAX_STEPS:.0e}); use a larger dt")])
    n = math.floor(steps + 1e-9)   # (a float: steps <= MAX_STEPS)
    return dt * np.arange(n + 1)


class Setup:
    """The pieces of one run, built from an :class:`~dames_core.assembly.Assembly`."""

    def __init__(self, assembly, opts, kind, n_free=None):
        self.assembly = assembly
        self.model = assembly.model
        self.opts = opts
        self.kind = kind
        self.uc = assembly.usercode(opts.get("derive", True), opts.get("check_derivatives", True))
        self.geom = assembly.geometry
        self.roles = assembly.roles
        self.system = ConstraintSystem(self.model, self.uc, self.geom)
        self.n_free = n_free   # number of elastic freedoms in X (0 for kinematics)
        modes.requested(opts), modes.ratio_setting(opts)   # bad options: before the run

    def kinematics(self, unknown=None) -> Kinematics:
        return Kinematics(self.system, unknown, tolerance=self.opts.get("tolerance", 1e-10),
                          max_iterations=self.opts.get("max_iterations", 50))

    def builder(self, n) -> ResultsBuilder:
        """The rows of ``n`` output steps, decimated by the ``output_every`` option."""
        g = self.geom
        every = self.opts.get("output_every", 1)
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise UsageError(f"output_every must be a whole number >= 1, not {every!r}")
        rows = -(-n // every) + 1
        size = 8 * rows * (1 + 3 * g.M + 6 * g.nj + (self.n_free or 0) + 6 * g.nel)
        if size > MAX_RESULTS_BYTES:    # refused before anything is allocated
            raise ModelError([Problem(
                "characteristic", None, "dt",
                f"{n} output steps of this model need {size / 1024**3:.1f} GiB of results "
                f"(at most {MAX_RESULTS_BYTES / 1024**3:.0f} GiB); keep fewer with the run "
                f"option output_every (now {every}) or use a larger dt")])
        return ResultsBuilder(self.kind, n, g.M, g.nj, self.n_free or 0, g.nel,
                              joint_numbers=g.joint_numbers, element_numbers=g.element_numbers,
                              every=every)

    def add_row(self, b, t, q, qd, qdd, **more):
        pos, vel, acc = self.geom.joint_kinematics(q, qd, qdd)
        b.add(t, q=q, qd=qd, qdd=qdd, joint_pos=pos, joint_vel=vel, joint_acc=acc, **more)

    @staticmethod
    def progress(step, total, t):
        return Progress(step=step, total=total, time=t)

    def finish(self, b, message=""):
        modes.add_to_run(self, b)     # the natural frequencies (option modes), issue 19
        b.warnings.extend(self.uc.warnings)
        return b.build(message=message, last=True)


@contextmanager
def keeping_partial(builder):
    """Failures and cancels inside carry the rows built so far (``partial``); a failure
    that attached its own partial results (with more details) keeps them."""
    try:
        yield
    except (AnalysisFailure, EvaluationError) as exc:
        if getattr(exc, "partial", None) is None:
            exc.partial = builder.build(partial=True, message=str(exc))
        raise
    except Cancelled:
        raise Cancelled(partial=builder.build(partial=True, message="cancelled")) from None
