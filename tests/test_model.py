"""Model: the initial state read from the records (primaries' ti/tiv, the estimates)."""
from __future__ import annotations

from dames_core.api import load

from conftest import EXAMPLES


def test_initial_state_puts_ti_and_tiv_at_the_primary_coordinates():
    """Example 7 numbers its primaries phi3..phi5; the estimates fill phi1, phi2."""
    m = load(EXAMPLES / "ex7-3r-robot-gravity.dames")
    m.primaries[1].tiv = 2.5            # phi4 starts moving
    m.primaries[2].tiv = -0.5           # phi5
    q, qd = m.initial_coordinates(), m.initial_velocities()
    assert q[:2] == [float(e) for e in m.estimates]
    assert q[2:] == [p.ti for p in m.primaries]
    assert qd == [0.0, 0.0, 0.0, 2.5, -0.5]


def test_initial_velocities_skip_a_primary_numbered_outside_the_coordinates():
    """validate() reports k > nco; the initial state must not fail before it can."""
    m = load(EXAMPLES / "ex2-double-pendulum.dames")
    m.primaries[1].k, m.primaries[1].tiv = 9, 1.0
    m.primaries[0].tiv = 3.0
    assert m.initial_velocities() == [3.0, 0.0]
