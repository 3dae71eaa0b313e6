"""The compiled forward path (dames_core/compiled/tree_dop853.py) against the numpy path,
closed forms and independent solutions; its fallbacks and its failures."""
import math
import warnings

import numpy as np
import pytest

from dames_core import api, compiled
from dames_core.errors import AnalysisFailure, Cancelled
from models import rigid_chain as chain, telescope

pytestmark = pytest.mark.skipif(not compiled.enabled(), reason="numba is not importable")


def _both(model, monkeypatch, **opts):
    fast = api.run(model, **opts)
    monkeypatch.setenv("DAMES_JIT", "0")
    slow = api.run(model, **opts)
    monkeypatch.delenv("DAMES_JIT")
    assert fast.info["compiled"] and not slow.info["compiled"]
    return fast, slow


def _same_rows(fast, slow, tol):
    assert fast.t.shape == slow.t.shape and np.array_equal(fast.t, slow.t)
    for name in ("q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert np.abs(a - b).max() <= tol * max(1.0, np.abs(b).max()), name
    for name in slow.extras:
        assert np.allclose(fast.extras[name], slow.extras[name], rtol=tol, atol=tol), name
    assert fast.warnings == slow.warnings


def test_chain_gives_scipys_dop853_steps(monkeypatch):
    """The port is scipy's DOP853 step for step: the same rows to rounding, dense
    output at 21 grid times, about as many evaluations."""
    model = chain(4)
    model.char.dt, model.char.tt = 0.1, 2.0
    fast, slow = _both(model, monkeypatch, rtol=1e-8, atol=1e-8)
    _same_rows(fast, slow, 1e-9)
    assert abs(fast.info["evaluations"] - slow.info["evaluations"]) <= 2 + 0.01 * \
        slow.info["evaluations"]


def test_lengths_inertias_out_of_order_primaries_and_constant_drives(monkeypatch):
    """Sliding arm, moments of inertia, primaries listed 3, 1, 2, constant fpc."""
    model = telescope("fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n")
    model.char.dt, model.char.tt = 0.05, 1.0
    fast, slow = _both(model, monkeypatch, rtol=1e-10, atol=1e-10)
    _same_rows(fast, slow, 1e-8)
    energy = fast.extras["energy"][:, 4]
    assert np.abs(energy - energy[0]).max() < 1e-8     # T + V - work of fpc stays put


def test_a01_pendulum_against_the_elliptic_solution():
    """IFToMM A01 for 20 s: 1 kg, massless 1 m rod, released from the horizontal."""
    from bench import cases, chain as bench_chain
    model = bench_chain.chain_model(1, tt=20.0, dt=0.5, phi0=0.0)
    res = api.run(model, rtol=1e-11, atol=1e-11)
    assert res.info["compiled"]
    exact = cases.a01_exact(res.t)
    assert np.linalg.norm(res.joint_pos[:, 1, :2] - exact, axis=1).max() < 1e-7


def test_double_pendulum_against_lagrange():
    from scipy.integrate import solve_ivp
    from bench import chain as bench_chain
    model = bench_chain.chain_model(2, tt=2.0)
    res = api.run(model, rtol=1e-11, atol=1e-11)
    assert res.info["compiled"]
    y0 = np.r_[np.full(2, bench_chain.PHI0), np.zeros(2)]
    ref = solve_ivp(bench_chain.chain_mass_rhs(2), (0, 2), y0, method="DOP853",
                    rtol=1e-13, atol=1e-13).y[:2, -1]
    assert np.abs(res.q[-1] - ref).max() < 1e-8


def test_state_dependent_or_timed_loads_take_the_numpy_path():
    for drive in ("fpc(1) = -5*ti(1)\nreturn\n", "fpc(1) = sin(tm)\nreturn\n"):
        assert not api.run(chain(2, drive=drive)).info["compiled"]
    assert not api.run(chain(2), integrator="rk4").info["compiled"]
    assert not api.run(chain(2), method="RK45").info["compiled"]


def test_without_numba_the_numpy_path_runs(monkeypatch):
    monkeypatch.setattr(compiled, "enabled", lambda: False)
    res = api.run(chain(3))
    assert not res.info["compiled"] and res.t.size == 3


def test_a_primary_that_moves_no_mass_fails_as_on_the_numpy_path(monkeypatch):
    model = chain(2)
    model.joints[2].xma = 0.0            # the second link's end: phi2 moves nothing
    messages = []
    for jit in ("1", "0"):
        monkeypatch.setenv("DAMES_JIT", jit)
        with pytest.raises(AnalysisFailure) as exc:
            api.run(model)
        messages.append(str(exc.value))
        assert exc.value.details["coordinates"] == ["phi2"]
    assert messages[0] == messages[1]


def test_a_step_below_the_output_interval_floor_fails_as_on_the_numpy_path(monkeypatch):
    """Output every 1e9 s: the steps (~0.05 s) fall below 1e-10 of it at once."""
    model = chain(2)
    model.char.dt, model.char.tt = 1e9, 1e9
    messages = []
    for jit in ("1", "0"):
        monkeypatch.setenv("DAMES_JIT", jit)
        with pytest.raises(AnalysisFailure) as exc:
            api.run(model, rtol=1e-9, atol=1e-9)
        messages.append(str(exc.value))
        assert "cannot meet its tolerance" in str(exc.value)
        assert exc.value.partial is not None and exc.value.partial.t.size == 1
    # the same first step, so the same size and time in the message
    assert messages[0] == messages[1]


def test_cancel_stops_the_compiled_run_and_keeps_the_rows():
    model = chain(2)
    model.char.dt, model.char.tt = 0.01, 50.0
    seen = []
    with pytest.raises(Cancelled) as exc:
        api.run(model, progress=seen.append, cancel=lambda: len(seen) >= 40)
    part = exc.value.partial
    assert part.t.size == 40 and math.isclose(part.t[-1], 0.39)


def test_long_runs_cross_the_chunk_boundaries(monkeypatch):
    """More outputs than one compiled call fills, and few evaluations per call."""
    from dames_core.compiled import tree_dop853
    monkeypatch.setattr(tree_dop853.TreeIntegrator, "WORK_PER_CALL", 1.0)
    model = chain(2)
    model.char.dt, model.char.tt = 0.001, 3.0       # 3001 rows, buffers of 1024
    fast, slow = _both(model, monkeypatch, rtol=1e-9, atol=1e-9)
    _same_rows(fast, slow, 1e-8)


def test_shipped_pendulum_with_its_structure_rows(monkeypatch):
    """Example 1a (fpc = 0; #uscons is the thesis's template, which reads nst): the
    compiled path with element loads, reactions and energy, row for row."""
    model = api.load("examples/ex1a-pendulum-free.dames")
    fast, slow = _both(model, monkeypatch)
    _same_rows(fast, slow, 1e-9)
    for name in ("X", "element_loads"):
        a, b = getattr(fast, name), getattr(slow, name)
        assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max()), name


@pytest.mark.parametrize("integrator", ["adaptive", "rk4", "thesis"])
def test_a_state_beyond_floating_point_stops_every_integrator(monkeypatch, integrator):
    """tiv = 1e200: solve_ivp's first step came out NaN and its step loop spun for ever;
    now every path stops at the first non-finite state, with one message."""
    model = chain(2)
    model.primaries[0].tiv = 1e200
    messages = set()
    for jit in ("1", "0"):
        monkeypatch.setenv("DAMES_JIT", jit)
        with warnings.catch_warnings(), pytest.raises(AnalysisFailure) as exc:
            warnings.simplefilter("ignore", RuntimeWarning)   # numpy's overflow warnings
            api.run(model, integrator=integrator)
        messages.add(str(exc.value))
        assert "is not finite" in str(exc.value) and exc.value.partial is not None
    assert len(messages) == 1



def _rigid_l(order=(1, 2, 3)):
    """Two elements turning with phi1 (a rigid L) and a strut sliding with phi3: the
    selectors share a coordinate and move lengths; primaries listed in ``order``."""
    from models import forward_model as _model
    from dames_core.model import Element, Joint, PrimaryCoordinate
    els = [Element(ne=1, cl=1.0, ialv=1, nii=1, nti=2),
           Element(ne=2, cl=0.5, alc=90.0, ialv=1, nii=2, nti=3),
           Element(ne=3, cl=0.7, ialv=2, ivl=-3, nii=3, nti=4)]
    joints = [Joint(jn=1), Joint(jn=2, xma=1.0, path=[1]),
              Joint(jn=3, xma=2.0, xmoi=0.3, path=[1, 2]), Joint(jn=4, xma=0.5, path=[1, 2, 3])]
    prim = [PrimaryCoordinate(k=k, ti=1.5 if k == 3 else 0.0, elements=[1]) for k in order]
    return _model(els, joints, prim, drive="fpc(2) = 0.75\nreturn\n")


@pytest.mark.parametrize("build", [
    lambda: telescope("fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n"),
    lambda: _rigid_l(), lambda: _rigid_l((3, 1, 2)),
    lambda: chain(9), lambda: chain(50),          # the loop Cholesky and LAPACK's
], ids=["telescope", "rigid-L", "rigid-L-312", "chain9", "chain50"])
def test_kernel_derivative_and_energy_match_the_numpy_path(build):
    """The compiled rhs (Mq's lower triangle in the primaries' order), the energy from
    its Cholesky factor and the joints' kinematics of a row against free_accelerations,
    eom.energy and Geometry's, to 1e-12."""
    from models import forward
    fwd = forward(build())
    y0, q0 = fwd.initial_state(fwd.setup.model)
    comp = fwd.compiled_integrator("adaptive", "DOP853", 1e-8, 1e-8, 0.0, q0)
    assert comp is not None
    eom, n, p, M = fwd.eom, fwd.n, fwd.primary, fwd.eom.M
    rng = np.random.default_rng(5)
    for _ in range(4):
        y = np.concatenate([y0[:n] + rng.uniform(-1, 1, n), rng.normal(0, 2, n), [0.3, 0.1]])
        dy, T, V = comp.row_values(0.5, y)
        qdd_p, power = eom.free_accelerations(0.5, y[:n], y[n:2 * n])
        scale = max(1.0, np.abs(qdd_p).max())
        assert np.abs(dy[n:2 * n] - qdd_p).max() <= 1e-12 * scale
        assert np.array_equal(dy[:n], y[n:2 * n]) and dy[-1] == 0.0
        assert abs(dy[2 * n] - power) <= 1e-12 * max(1.0, abs(power))
        q, qd = np.zeros(M), np.zeros(M)
        q[p], qd[p] = y[:n], y[n:2 * n]
        T0, V0 = eom.energy(q, qd)
        assert abs(T - T0) <= 1e-12 * max(1.0, T0)
        assert abs(V - V0) <= 1e-12 * max(1.0, abs(V0))
        # the joints' kinematics of the row against Geometry's
        qdd = np.zeros(M)
        qdd[p] = dy[n:2 * n]
        g = fwd.setup.geom
        joints = g.P @ g.element_terms(q, qd, qdd)
        assert np.abs(comp.joint_terms(0.5, y) - joints).max() <= \
            1e-12 * max(1.0, np.abs(joints).max())


def test_rows_carry_the_values_of_their_own_state(monkeypatch):
    """A rigid L with primaries out of order, output every 0.05 s: the compiled rows
    (derivative and energy from the loop) agree with the numpy path's."""
    model = _rigid_l((3, 1, 2))
    model.char.dt, model.char.tt = 0.05, 1.0
    fast, slow = _both(model, monkeypatch, rtol=1e-10, atol=1e-10)
    _same_rows(fast, slow, 1e-8)
