"""The batched fast path of kinematic analysis (analyses/batch.py, issue 10 case 4):
the same results as the sequential loop, or the sequential loop itself."""
from __future__ import annotations

import numpy as np
import pytest

from dames_core.analyses import batch
from dames_core.api import load, run
from dames_core.errors import AnalysisFailure

from checks import assert_same
from conftest import EXAMPLES


def example(name):
    return load(EXAMPLES / f"{name}.dames")


def both(make, monkeypatch):
    """(fast results, sequential results, what the fast run batched)."""
    monkeypatch.setattr(batch, "MIN_STEPS", 2)
    fast = run(make())
    stats = dict(batch.LAST)
    monkeypatch.setattr(batch, "MIN_STEPS", 10**9)
    seq = run(make())
    return fast, seq, stats


@pytest.mark.parametrize("name", ["fourbar", "slider-crank"])
@pytest.mark.parametrize("dt", [0.01, 0.001])
def test_a_full_turn_batched_equals_the_sequential_loop(name, dt, monkeypatch):
    def make():
        m = example(name)
        m.char.dt = dt
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert stats["batched"] == fast.n - 1          # all but step 0 batched
    assert_same(fast, seq)


def test_the_derivative_check_warns_as_the_sequential_loop(monkeypatch):
    """A wrong hand-written ptc: the batch sees it and the sequential loop takes over."""
    def make():
        m = example("fourbar")
        m.code.uscons = m.code.uscons.replace("pttc(1)=2*pi", "pttc(1)=6")
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert any("pttc(1)" in w for w in seq.warnings)
    assert stats["batched"] == 0
    assert_same(fast, seq)


def test_time_conditions_fall_back_with_identical_results(monkeypatch):
    """Example 4's #uscons branches on tm: no array mode, the sequential loop runs."""
    def make():
        m = example("ex4-disk-cam")
        m.char.kd = 0
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert stats["batched"] == 0 and "array mode" in stats["why"]
    assert_same(fast, seq, tol=0.0)


def test_the_crossed_inversion_is_kept(monkeypatch):
    def make():
        m = example("fourbar")
        m.estimates = [0.5, -1.0, -2.8]          # joint 3 below the ground line
        m.char.dt = 0.001
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert stats["batched"] == fast.n - 1
    assert np.all(fast.joint_pos[:, 2, 1] < 0)
    assert_same(fast, seq)


def test_a_dead_centre_fails_with_the_same_message(monkeypatch):
    """The slider-crank driven by its slider through the inner dead centre at t = 0.25."""
    sa, sb, se = 0.10, 0.30, 0.02
    th = "(pi+asin(0.02/0.2)+2*pi*(tm-0.25))"

    def make():
        m = example("slider-crank")
        m.code.uscons = (f"ntc=1\nnsc=0\ntc(1)=0.1*cos({th})+sqrt(0.09-power(0.02-0.1*"
                         f"sin({th}),2))-ti(3)\nreturn\n")
        th0 = np.pi + np.arcsin(0.1) - 0.5 * np.pi
        m.estimates = [th0, np.arcsin((se - sa * np.sin(th0)) / sb) + 0.01, 0.28]
        m.char.dt = 0.001
        return m
    errors = []
    for steps in (2, 10**9):
        monkeypatch.setattr(batch, "MIN_STEPS", steps)
        with pytest.raises(AnalysisFailure) as info:
            run(make())
        errors.append(info.value)
    fast, seq = errors
    assert batch.LAST["restarted"]                 # the fast run: the sequential loop again
    assert fast.time == seq.time == pytest.approx(0.25)
    assert str(fast) == str(seq)
    assert_same(fast.partial, seq.partial)


def test_decimated_output_and_progress_as_the_sequential_loop(monkeypatch):
    """output_every keeps the same rows; progress ends at the last step."""
    def make():
        m = example("slider-crank")
        m.char.dt = 0.001
        return m
    monkeypatch.setattr(batch, "MIN_STEPS", 2)
    seen = []
    fast = run(make(), progress=seen.append, output_every=7)
    assert batch.LAST["batched"] == 1000
    assert seen[-1].step == seen[-1].total == 1001
    monkeypatch.setattr(batch, "MIN_STEPS", 10**9)
    seq = run(make(), output_every=7)
    assert_same(fast, seq)


def test_steps_too_far_apart_to_vouch_for_run_sequentially_from_the_start(monkeypatch):
    """1.26 rad of crank per step: the batch cannot vouch for the sequential loop's
    root, so the run starts again with that loop (rows exactly its own)."""
    def make():
        m = example("fourbar")
        m.char.dt, m.char.tt = 0.2, 20.0
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert stats["restarted"] and stats["batched"] == 0
    assert_same(fast, seq, tol=0.0)
    assert fast.info == seq.info


def test_a_large_crank_angle_does_not_hide_the_rockers_error(monkeypatch):
    """The coarse pass and the vouching scale errors per coordinate: a crank that has
    turned 400 times (phi1 ~ 2500 rad) once made the rocker's guesses a turn off."""
    def make():
        m = example("fourbar")
        turns = 400 * 2 * np.pi
        m.code.uscons = m.code.uscons.replace("tc(1)=2*pi*tm+0.5-ti(1)",
                                              f"tc(1)=2*pi*tm+{0.5 + turns!r}-ti(1)")
        m.estimates[0] += turns
        m.char.tt = 40.0
        return m
    fast, seq, stats = both(make, monkeypatch)
    assert not stats["restarted"] and stats["batched"] == fast.n - 1
    assert_same(fast, seq, tol=1e-9)
