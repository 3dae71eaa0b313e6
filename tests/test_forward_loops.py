"""Forward dynamics of a closed loop on the numpy path (issue 21): Newton's work per
evaluation, and the motion against an independent closed-loop integration.

The four-bar of bench case 11 (bench/closed_loop.py) for 0.3 s."""
import numpy as np

from bench import closed_loop
from dames_core import api, constraints


def counted_run(model, **kw):
    """(Results, constraint evaluations) of one run."""
    calls = [0]
    original = constraints.ConstraintSystem.evaluate

    def evaluate(self, *a, **k):
        calls[0] += 1
        return original(self, *a, **k)
    constraints.ConstraintSystem.evaluate = evaluate
    try:
        return api.run(model, **kw), calls[0]
    finally:
        constraints.ConstraintSystem.evaluate = original


def test_newton_starts_second_order_and_evaluates_no_position_twice():
    model = closed_loop.dames_model(tt=0.3)
    res, calls = counted_run(model, rtol=1e-9, atol=1e-9)
    per = (calls - res.n) / res.info["evaluations"]      # (each row checks its residual)
    # 4.4 per evaluation from a first-order start with the position evaluated again for
    # the velocity solve; 3.06 now (Newton's confirming evaluation serves J and F_t)
    assert per < 3.5
    assert res.info["max_constraint_residual"] < 1e-9


def test_the_motion_matches_exudyns_redundant_coordinates():
    model = closed_loop.dames_model(tt=0.3)
    res = api.run(model, rtol=1e-10, atol=1e-10)
    try:
        import exudyn  # noqa: F401
    except ImportError:
        return
    angle = closed_loop.exudyn_simulate(4000, tt=0.3)[0]
    assert abs(res.q[-1, 0] - angle) < 1e-6
    assert np.isfinite(res.q).all()
