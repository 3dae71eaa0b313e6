"""Kinematic analysis over many crank turns (issue 10 case 4, the bench's setting: 100
steps a turn): the batch takes its Newton guesses from the previous turn once the solved
motion repeats (analyses/batch.py), with the same results as the sequential loop, and
the four-bar follows Freudenstein's equation."""
from __future__ import annotations

import os

import numpy as np
import pytest

from dames_core.analyses import batch
from dames_core.api import load, run
from dames_core.errors import AnalysisFailure

from checks import assert_same
from conftest import EXAMPLES

#: steps of the bench-setting comparison; DAMES_BATCH_STEPS=100000 is the bench's own
#: size (the sequential reference then takes ~30 s)
STEPS = int(os.environ.get("DAMES_BATCH_STEPS", "3000"))


def fourbar(steps=STEPS, dt=0.01, estimates=None, drive=()):
    """The example four-bar; ``drive``: (old, new) replacements in its #uscons."""
    m = load(EXAMPLES / "fourbar.dames")
    m.char.dt, m.char.tt = dt, steps * dt
    if estimates is not None:
        m.estimates = estimates
    for old, new in drive:
        assert old in m.code.uscons
        m.code.uscons = m.code.uscons.replace(old, new)
    return m


def fast_and_sequential(monkeypatch, **kw):
    fast = run(fourbar(**kw))
    stats = dict(batch.LAST)
    monkeypatch.setattr(batch, "MIN_STEPS", 10**9)
    seq = run(fourbar(**kw))
    return fast, seq, stats


@pytest.mark.parametrize("estimates", [None, [0.5, -1.0, -2.8]], ids=["open", "crossed"])
def test_turns_after_the_first_chunk_repeat_the_previous_turn(estimates, monkeypatch):
    fast, seq, stats = fast_and_sequential(monkeypatch, estimates=estimates)
    assert stats["period"] == pytest.approx(1.0, abs=1e-12)      # one crank turn
    assert stats["misses"] == 0 and not stats["restarted"]
    assert stats["repeated"] == STEPS - batch.FIRST_CHUNK
    assert stats["batched"] == STEPS
    assert_same(fast, seq)
    if estimates is not None:                       # the crossed inversion is kept
        assert np.all(fast.joint_pos[:, 2, 1] < 0)


def test_a_turn_that_is_not_a_whole_number_of_steps(monkeypatch):
    """81.3 steps a turn: the period comes from interpolating between the solved steps."""
    fast, seq, stats = fast_and_sequential(monkeypatch, steps=3000, dt=0.0123)
    assert stats["period"] == pytest.approx(1.0, abs=1e-6)
    assert stats["misses"] == 0 and stats["repeated"] == 3000 - batch.FIRST_CHUNK
    assert_same(fast, seq)


def test_a_drive_that_only_looks_periodic_falls_back_to_the_coarse_pass(monkeypatch):
    """exp(tm - 60) is below the repeat tolerance over the first chunk (t < 10.3) and
    then speeds the crank up: guesses from the previous turn stop being vouched for, the
    chunk is solved again from the coarse pass, results still the sequential loop's."""
    drive = (("tc(1)=2*pi*tm+0.5", "tc(1)=2*pi*tm+exp(tm-60)+0.5"),
             ("pttc(1)=2*pi", "pttc(1)=2*pi+exp(tm-60)"), ("dpttc(1)=0", "dpttc(1)=exp(tm-60)"))
    fast, seq, stats = fast_and_sequential(monkeypatch, steps=6200, drive=drive)
    assert stats["period"] == pytest.approx(1.0) and stats["misses"] == 1
    assert not stats["restarted"]
    assert 0 < stats["repeated"] < stats["batched"] == 6200
    assert_same(fast, seq)


def test_the_four_bar_follows_freudenstein(monkeypatch):
    """K1 cos phi3 - K2 cos phi1 + K3 = cos(phi1 - phi3) (the rocker's angle phi3 from the
    crank's phi1; K1 = d/a, K2 = d/c, K3 = (a^2 - b^2 + c^2 + d^2) / (2 a c)), and its
    derivative for the rocker's speed, at every step of the batched run."""
    m = fourbar()
    res = run(m)
    assert batch.LAST["repeated"] > 0
    a, b, c, d = (m.element(i).cl for i in (1, 2, 3, 4))
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)
    p1, p3 = res.q[:, 0], res.q[:, 2]
    # the closed form: tan(phi3 / 2) from A u^2 + B u + C = 0, on the run's branch
    A = np.cos(p1) - K1 - K2 * np.cos(p1) + K3
    B = -2.0 * np.sin(p1)
    C = K1 - (K2 + 1.0) * np.cos(p1) + K3
    roots = [2.0 * np.arctan((-B + s * np.sqrt(B * B - 4 * A * C)) / (2 * A)) for s in (1, -1)]
    gaps = [np.abs(np.angle(np.exp(1j * (p3 - r)))).max() for r in roots]
    assert min(gaps) < 1e-9
    assert np.allclose(p1, 2 * np.pi * res.t + 0.5, rtol=0, atol=1e-9)
    # d/dt: (K2 sin phi1 + sin(phi1 - phi3)) w1 = (K1 sin phi3 + sin(phi1 - phi3)) w3
    w1, w3 = res.qd[:, 0], res.qd[:, 2]
    lhs = (K2 * np.sin(p1) + np.sin(p1 - p3)) * w1
    rhs = (K1 * np.sin(p3) + np.sin(p1 - p3)) * w3
    assert np.abs(lhs - rhs).max() < 1e-8


def test_a_failure_after_the_turns_repeat_is_the_sequential_loops(monkeypatch):
    """The rocker driven through a sine whose amplitude grows (exp(tm - 20), below the
    repeat tolerance at first) until it passes the rocker's range (1.77-2.47 rad) at
    t = 19.73: the guesses from the previous turn, then the coarse pass, fail there and
    the run starts again sequentially - the same failure and partial results."""
    def make():
        m = fourbar(steps=3000)
        m.code.uscons = ("ntc=1\nnsc=0\ntc(1)=2.118+0.2*sin(2*pi*tm)*(1+exp(tm-20))-ti(3)\n"
                         "return\n")
        return m
    errors = []
    for steps in (batch.MIN_STEPS, 10**9):
        monkeypatch.setattr(batch, "MIN_STEPS", steps)
        with pytest.raises(AnalysisFailure) as info:
            run(make())
        errors.append(info.value)
        if steps < 10**9:
            stats = dict(batch.LAST)
    fast, seq = errors
    assert stats["period"] == pytest.approx(1.0) and stats["misses"] == 1
    assert stats["restarted"]
    assert fast.time == seq.time == pytest.approx(19.73)
    assert str(fast) == str(seq)
    assert_same(fast.partial, seq.partial)
