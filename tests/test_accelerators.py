"""Every registered accelerator (dames_core/accel) against the reference path it replaces.

1. The registry: DAMES_JIT=0 turns every accelerator off; no numba, no compiled one.
2. One parametrised equivalence: every shipped example and thesis deck (a forward
   run's first 100 output steps), the bench's
   chains and frames at small sizes and a few synthetic models, run with the
   accelerators and with DAMES_JIT=0, give the same rows (TOL, relative to each array's
   scale) and warnings, and the accelerators that apply say they ran
   (``info["accelerator"]``).  The thresholds are lowered (batch.MIN_STEPS,
   cholesky.CHOLESKY_FROM, structure.SPARSE_FROM, ordering.LEAF) so that small models
   take every path: a kinematic run of 100 steps is batched, every structure's K is
   sparse and factored by the Cholesky along a deep dissection tree.
3. The pieces: the K-state forms of the reference functions are their single-state
   forms row by row; the compiled kernels equal the reference functions they mirror.
4. Behaviour of each accelerator where it must not or cannot apply: fallbacks, the same
   failure messages and partial results, periodic-motion detection, closed forms.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import pytest
import scipy.sparse as sp

from dames_core import accel, api, structure
from dames_core.accel import background, batch, cholesky, ordering
from dames_core.errors import AnalysisFailure
from dames_core.kinematics import equilibrated, largest, newton_scale, norm1
from dames_core.lang.usercode import ArrayModeUnavailable
from dames_core.model import Element, Joint, PrimaryCoordinate
from bench import cases as bench_cases
from bench.chain import chain_model
from bench.frames import H_LOAD, frame_model

from assemblies import assembly_of
from checks import NO, solve_static
from conftest import EXAMPLES, THESIS_DECKS
from models import (A, E, I, L, beam_model, forward, forward_model, rigid_chain,
                    small_models, telescope)

# A compiled accelerator runs only where its kernels are ready (no run waits for numba:
# dames_core/accel/background.py); these tests compile them here and now, as the
# background process would, when numba is there.
if background.numba_available():
    for _name in background.KERNELS:
        if not background.ready(_name):
            background.compile_now(_name)
        accel.load(_name)     # loaded: the small models' short runs take them too
COMPILED = accel.enabled("tree-dop853")
needs_numba = pytest.mark.skipif(not COMPILED, reason="numba is not importable")

#: how close an accelerated run is to the reference, relative to each array's scale:
#: the batch and the tree integrator compute the same numbers to rounding (the
#: integrator's steps follow scipy's DOP853); the Cholesky is another factorization of
#: K (agreement to cond(K) eps: the cantilever's closed form and the frames' equilibrium
#: below hold it to the physics)
TOL = {"kinematic-batch": 1e-12, "tree-dop853": 1e-12, "sparse-cholesky": 1e-10}
#: the extras that are loads: compared at the scale of all of them (fpc = 0 gives
#: primary loads of rounding size)
LOADS = ("element_loads", "loads", "reactions", "driving_loads", "natural_loads",
         "primary_loads", "axial_drive_loads")


@pytest.fixture
def small_thresholds(monkeypatch):
    monkeypatch.setattr(batch, "MIN_STEPS", 2)
    monkeypatch.setattr(cholesky, "CHOLESKY_FROM", 0)
    monkeypatch.setattr(structure, "SPARSE_FROM", 0)
    monkeypatch.setattr(ordering, "LEAF", 8)


def used(res) -> set:
    return set(filter(None, (res.info.get("accelerator") or "").split(", ")))


def both(make, monkeypatch, **opts):
    """(accelerated, reference) Results of a fresh model each."""
    fast = api.run(make(), **opts)
    monkeypatch.setenv("DAMES_JIT", "0")
    slow = api.run(make(), **opts)
    monkeypatch.delenv("DAMES_JIT")
    assert "accelerator" not in slow.info and not slow.info.get("compiled")
    return fast, slow


def both_fail(make, monkeypatch, **opts):
    """(accelerated, reference) AnalysisFailures of a model that fails."""
    out = []
    for jit in ("1", "0"):
        monkeypatch.setenv("DAMES_JIT", jit)
        with warnings.catch_warnings(), pytest.raises(AnalysisFailure) as exc:
            warnings.simplefilter("ignore", RuntimeWarning)     # numpy's overflows
            api.run(make(), **opts)
        out.append(exc.value)
    monkeypatch.delenv("DAMES_JIT")
    return out


def assert_same_results(fast, slow, tol, skip=()):
    """The rows, warnings and info (but ``skip`` and what says which path ran) of two
    Results, to ``tol`` relative to each array's scale."""
    assert np.array_equal(fast.t, slow.t)
    arrays = {n: getattr(slow, n) for n in ("q", "qd", "qdd", "joint_pos", "joint_vel",
                                            "joint_acc", "X", "element_loads")}
    arrays.update(slow.extras)
    loads = max([float(np.nanmax(np.abs(arrays[n]), initial=0.0)) for n in LOADS
                 if n in arrays and np.isfinite(arrays[n]).any()] or [0.0])
    for name, want in arrays.items():
        got = fast.extras[name] if name in slow.extras else getattr(fast, name)
        want, got = np.asarray(want, float), np.asarray(got, float)
        assert got.shape == want.shape, name
        assert np.array_equal(np.isnan(got), np.isnan(want)), name
        if not np.isfinite(want).any():
            continue
        scale = max(float(np.nanmax(np.abs(want))), loads if name in LOADS else 0.0, 1e-300)
        assert float(np.nanmax(np.abs(got - want))) <= tol * scale, name
    assert fast.warnings == slow.warnings
    skip = {"accelerator", "compiled", "batch", "evaluations", *skip}
    assert {k: v for k, v in fast.info.items() if k not in skip} == \
        {k: v for k, v in slow.info.items() if k not in skip}


# -- models -------------------------------------------------------------------------------

def rigid_l(order=(1, 2, 3)):
    """Two elements turning with phi1 (a rigid L) and a strut sliding with phi3: the
    selectors share a coordinate and move lengths; primaries listed in ``order``."""
    els = [Element(ne=1, cl=1.0, ialv=1, nii=1, nti=2),
           Element(ne=2, cl=0.5, alc=90.0, ialv=1, nii=2, nti=3),
           Element(ne=3, cl=0.7, ialv=2, ivl=-3, nii=3, nti=4)]
    joints = [Joint(jn=1), Joint(jn=2, xma=1.0, path=[1]),
              Joint(jn=3, xma=2.0, xmoi=0.3, path=[1, 2]), Joint(jn=4, xma=0.5, path=[1, 2, 3])]
    prim = [PrimaryCoordinate(k=k, ti=1.5 if k == 3 else 0.0, elements=[1]) for k in order]
    m = forward_model(els, joints, prim, drive="fpc(2) = 0.75\nreturn\n")
    m.char.dt, m.char.tt = 0.05, 1.0
    return m


def fourbar(steps=None, dt=0.01, estimates=None, drive=()):
    """The example four-bar; ``drive``: (old, new) replacements in its #uscons."""
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.dt = dt
    if steps is not None:
        m.char.tt = steps * dt
    if estimates is not None:
        m.estimates = estimates
    for old, new in drive:
        assert old in m.code.uscons
        m.code.uscons = m.code.uscons.replace(old, new)
    return m


def slider_crank(dt=0.01):
    m = api.load(EXAMPLES / "slider-crank.dames")
    m.char.dt = dt
    return m


def loaded(path, steps=100):
    """The shipped model; a forward run's first ``steps`` output steps (every row solves
    its structure: the Cholesky's thresholds are lowered)."""
    def build():
        m = api.load(path)
        if m.kind == "forward":
            m.char.tt = min(float(m.char.tt), steps * float(m.char.dt))
        return m
    return build


def timed(make, dt, tt):
    def build():
        m = make()
        m.char.dt, m.char.tt = dt, tt
        return m
    return build


BATCH, TREE, CHOL = "kinematic-batch", "tree-dop853", "sparse-cholesky"
#: the accelerators that run on each shipped model (the decks are the examples' twins):
#: equilibrium analyses use none; the damped pendulums' drives read the state
SHIPPED = {"ex1a": {TREE, CHOL}, "ex1b": {CHOL}, "ex1c": {CHOL}, "ex2": {TREE, CHOL},
           "ex3": {CHOL}, "ex4": {CHOL}, "ex5": {CHOL}, "ex6": set(), "ex7": set(),
           "ex8a": set(), "ex8b": set(), "fourbar": {BATCH}, "slider-crank": {BATCH},
           "inverted-slider-crank": {CHOL}, "portal-frame": {CHOL}}
#: a turn of the four-bar is 100 steps; 3000 steps: the batch's guesses repeat the turn
TURNS = 3000


@dataclass
class Case:
    id: str
    make: Callable
    uses: set
    opts: dict = field(default_factory=dict)
    batch: dict = field(default_factory=dict)    # expected entries of info["batch"]
    warns: str = ""                              # a warning both runs give


def _cases():
    out = []
    for path in sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat")) + \
            sorted(THESIS_DECKS.glob("*.dat")):
        key = next(k for k in sorted(SHIPPED, key=len, reverse=True) if path.stem.startswith(k))
        out.append(Case(f"{path.parent.name}/{path.name}", loaded(path), SHIPPED[key]))
    out += [Case(f"chain{n}", lambda n=n: chain_model(n, dt=0.25), {TREE}) for n in (1, 2, 5, 9)]
    out += [Case("chain4 rtol 1e-8", timed(lambda: rigid_chain(4), 0.1, 2.0), {TREE},
                 dict(rtol=1e-8, atol=1e-8)),
            Case("telescope", timed(lambda: telescope("fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n"),
                                    0.05, 1.0), {TREE}),
            Case("rigid-L", rigid_l, {TREE}), Case("rigid-L-312", lambda: rigid_l((3, 1, 2)), {TREE})]
    out += [Case(f"frame {nx}x{nx + 1}", lambda nx=nx: frame_model(nx, nx + 1), {CHOL})
            for nx in (3, 6, 9)]
    out += [Case("fourbar dt 0.001", lambda: fourbar(dt=0.001), {BATCH}),
            Case("slider-crank dt 0.001", lambda: slider_crank(0.001), {BATCH}),
            Case("fourbar crossed", lambda: fourbar(dt=0.001, estimates=[0.5, -1.0, -2.8]),
                 {BATCH}),
            Case("fourbar turns", lambda: fourbar(TURNS), {BATCH},
                 batch=dict(period=1.0, misses=0, restarted=False, steps=TURNS,
                            repeated=TURNS - batch.FIRST_CHUNK)),
            Case("fourbar turns crossed", lambda: fourbar(TURNS, estimates=[0.5, -1.0, -2.8]),
                 {BATCH}, batch=dict(period=1.0, misses=0, repeated=TURNS - batch.FIRST_CHUNK)),
            # 81.3 steps a turn: the period comes from interpolating between the steps
            Case("fourbar turns dt 0.0123", lambda: fourbar(3000, dt=0.0123), {BATCH},
                 batch=dict(period=pytest.approx(1.0, abs=1e-6), misses=0,
                            repeated=3000 - batch.FIRST_CHUNK)),
            # exp(tm - 60) is below the repeat tolerance over the first chunk and then
            # speeds the crank up: the repeat guesses stop being vouched for, the coarse
            # pass takes over
            Case("fourbar drive that only looks periodic", lambda: fourbar(6200, drive=(
                ("tc(1)=2*pi*tm+0.5", "tc(1)=2*pi*tm+exp(tm-60)+0.5"),
                ("pttc(1)=2*pi", "pttc(1)=2*pi+exp(tm-60)"),
                ("dpttc(1)=0", "dpttc(1)=exp(tm-60)"))), {BATCH},
                batch=dict(period=pytest.approx(1.0), misses=1, restarted=False, steps=6200)),
            # the coarse pass and the vouching scale errors per coordinate: a crank that
            # has turned 400 times must not hide the rocker's error
            Case("fourbar after 400 turns", lambda: _turned(fourbar(4000)), {BATCH},
                 batch=dict(restarted=False, steps=4000)),
            # 1.26 rad of crank a step: the batch cannot vouch for the sequential loop's
            # root and starts again with that loop
            Case("fourbar 1.26 rad a step", timed(fourbar, 0.2, 20.0), set(),
                 batch=dict(restarted=True, steps=0)),
            # a wrong hand-written pttc: the sequential loop takes over and warns
            Case("fourbar wrong pttc", lambda: fourbar(drive=(("pttc(1)=2*pi", "pttc(1)=6"),)),
                 set(), batch=dict(steps=0), warns="pttc(1)"),
            # Example 4's #uscons branches on tm: no array mode
            Case("ex4 kinematic", lambda: _kinematic(api.load(EXAMPLES / "ex4-disk-cam.dames")),
                 set(), batch=dict(steps=0, why="#uscons in array mode: ValueError")),
            Case("slider-crank decimated", lambda: slider_crank(0.001), {BATCH},
                 dict(output_every=7))]
    return out


def _turned(m, turns=400):
    extra = turns * 2 * np.pi
    m.code.uscons = m.code.uscons.replace("tc(1)=2*pi*tm+0.5-ti(1)",
                                          f"tc(1)=2*pi*tm+{0.5 + extra!r}-ti(1)")
    m.estimates[0] += extra
    return m


def _kinematic(m):
    m.char.kd = 0
    return m


CASES = _cases()


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_accelerated_runs_give_the_reference_results(case, small_thresholds, monkeypatch):
    if not COMPILED and case.uses & {TREE, CHOL}:
        pytest.skip("numba is not importable")
    fast, slow = both(case.make, monkeypatch, **case.opts)
    assert used(fast) == case.uses
    assert fast.info["compiled"] == (TREE in case.uses) if "compiled" in slow.info else True
    # (the batch's Newton starts from other guesses: its corrections are counted apart)
    assert_same_results(fast, slow, max([TOL[n] for n in case.uses] or [0.0]),
                        skip={"newton_iterations_max"} if BATCH in case.uses else ())
    for key, want in case.batch.items():
        assert fast.info["batch"][key] == want, key
    assert not case.warns or any(case.warns in w for w in slow.warnings)
    if TREE in case.uses:        # scipy's DOP853 step for step
        ev, ref = fast.info["evaluations"], slow.info["evaluations"]
        assert abs(ev - ref) <= 2 + 0.01 * ref


# -- 1. the registry ---------------------------------------------------------------------

def test_every_accelerator_is_registered_with_what_it_accelerates():
    assert set(accel.ACCELERATORS) == {BATCH, TREE, CHOL}
    for name, a in accel.ACCELERATORS.items():
        assert a.name == name and a.accelerates and callable(a.applies)


def test_dames_jit_0_turns_every_accelerator_off(monkeypatch):
    monkeypatch.setenv("DAMES_JIT", "0")
    assert not any(accel.enabled(n) for n in accel.ACCELERATORS)
    assert not accel.choose(CHOL, 10**9)
    monkeypatch.setenv("DAMES_JIT", "1")
    assert accel.enabled(BATCH) and accel.choose(CHOL, 10**9) == COMPILED


def test_without_numba_the_compiled_accelerators_are_off(monkeypatch):
    monkeypatch.setattr(accel, "_numba", False)
    assert accel.enabled(BATCH) and not accel.enabled(TREE) and not accel.enabled(CHOL)
    res = api.run(rigid_chain(3))
    assert not res.info["compiled"] and "accelerator" not in res.info and res.t.size == 3


def test_record_names_every_accelerator_a_run_used():
    info = {}
    accel.record(info, TREE)
    accel.record(info, CHOL)
    accel.record(info, TREE)
    assert info["accelerator"] == f"{CHOL}, {TREE}"


# -- 2. the K-state forms are the single-state forms --------------------------------------

RNG = np.random.default_rng(11)


@pytest.mark.parametrize("model", small_models(), ids=lambda m: m.title[:24])
def test_geometry_of_k_states_is_the_geometry_of_each(model):
    g = assembly_of(model).geometry
    K = 4
    Q, Qd, Qdd = RNG.standard_normal((3, K, g.M))
    batched = [g.element_terms(Q, Qd, Qdd), g.element_terms(Q, Qd), *g.loop_terms(Q),
               g.loop_jdot_qd(Q, Qd), *g.joint_kinematics(Q, Qd, Qdd), g.joint_positions(Q),
               *g.lengths_angles(Q), *g.freedom_angles(Q)]
    for k in range(K):
        single = [g.element_terms(Q[k], Qd[k], Qdd[k]), g.element_terms(Q[k], Qd[k]),
                  *g.loop_terms(Q[k]), g.loop_jdot_qd(Q[k], Qd[k]),
                  *g.joint_kinematics(Q[k], Qd[k], Qdd[k]), g.joint_positions(Q[k]),
                  *g.lengths_angles(Q[k]), *g.freedom_angles(Q[k])]
        for b, s in zip(batched, single):
            assert b[k].shape == s.shape
            assert np.allclose(b[k], s, rtol=1e-14,
                               atol=1e-14 * max(1.0, np.abs(s).max(initial=0.0)))


def test_newtons_pieces_of_k_matrices_are_those_of_each():
    J = RNG.standard_normal((40, 3, 3)) * np.array([1.0, 1e3, 1e-3])[:, None]
    J[5, 1] = 0.0                                   # a zero row stays as it is
    Js, r, c = equilibrated(J)
    for k in range(J.shape[0]):
        js, rk, ck = equilibrated(J[k])
        assert np.array_equal(Js[k], js) and np.array_equal(r[k], rk) and np.array_equal(c[k], ck)
        assert norm1(Js)[k] == norm1(js) == np.abs(js).sum(axis=0).max()
        assert largest(np.abs(J))[k].tolist() == np.abs(J[k]).max(axis=1).tolist()
    q = RNG.standard_normal((40, 3))
    assert np.array_equal(newton_scale(q), [newton_scale(x) for x in q])
    assert largest(np.array([[1.0, np.nan] * 8] * 100))[0] != largest(np.zeros((1, 16)))[0]


@pytest.mark.parametrize("name", ["fourbar.dames", "slider-crank.dames", "ex5-3r-robot.dames",
                                  "inverted-slider-crank.dat", "ex4-disk-cam.dames"])
@pytest.mark.parametrize("derive", [True, False])
def test_user_constraints_of_k_states_are_those_of_each(name, derive):
    model = api.load(EXAMPLES / name)
    uc = assembly_of(model).usercode(derive=derive, check=False)
    q0 = np.array(model.initial_coordinates(), float)
    K = 5
    t = RNG.uniform(0, 1, K)
    Q = q0 + 0.1 * RNG.standard_normal((K, q0.size))
    Qd = RNG.standard_normal((K, q0.size))
    try:
        g, G, gt, _ = uc.position_batch(t, Q, Qd)
        Gd, gtd, _ = uc.acceleration_batch(t, Q, Qd)
    except ArrayModeUnavailable:
        assert name == "ex4-disk-cam.dames"        # it branches on tm
        return
    for k in range(K):
        want = (*uc.position(t[k], Q[k].copy(), Qd[k].copy()),
                *uc.acceleration_terms(t[k], Q[k].copy(), Qd[k].copy()))
        for b, s in zip((g[k], G[k], gt[k], Gd[k], gtd[k]), want):
            assert np.allclose(b, s, rtol=1e-13, atol=1e-13), name


@needs_numba
@pytest.mark.parametrize("build", [
    lambda: telescope("fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n"),
    lambda: rigid_l(), lambda: rigid_l((3, 1, 2)),
    lambda: rigid_chain(9), lambda: rigid_chain(50),          # the loop Cholesky and LAPACK's
], ids=["telescope", "rigid-L", "rigid-L-312", "chain9", "chain50"])
def test_tree_kernels_are_the_functions_they_mirror(build):
    """rhs against free_accelerations, the energy from its Cholesky factor against
    eom.energy, the joints' kinematics of a row against Geometry's, at random states."""
    fwd = forward(build())
    y0, _ = fwd.initial_state(fwd.setup.model)
    comp = fwd.compiled_integrator()
    assert comp is not None
    eom, n, p, M = fwd.eom, fwd.n, fwd.primary, fwd.eom.M
    for _ in range(4):
        y = np.concatenate([y0[:n] + RNG.uniform(-1, 1, n), RNG.normal(0, 2, n), [0.3, 0.1]])
        dy, T, V = comp.row_values(0.5, y)
        qdd_p, power = eom.free_accelerations(0.5, y[:n], y[n:2 * n])
        assert np.abs(dy[n:2 * n] - qdd_p).max() <= 1e-12 * max(1.0, np.abs(qdd_p).max())
        assert np.array_equal(dy[:n], y[n:2 * n]) and dy[-1] == 0.0
        assert abs(dy[2 * n] - power) <= 1e-12 * max(1.0, abs(power))
        q, qd, qdd = np.zeros(M), np.zeros(M), np.zeros(M)
        q[p], qd[p], qdd[p] = y[:n], y[n:2 * n], dy[n:2 * n]
        T0, V0 = eom.energy(q, qd)
        assert abs(T - T0) <= 1e-12 * max(1.0, T0) and abs(V - V0) <= 1e-12 * max(1.0, abs(V0))
        g = fwd.setup.geom
        joints = g.P @ g.element_terms(q, qd, qdd)
        assert np.abs(comp.joint_terms(0.5, y) - joints).max() <= \
            1e-12 * max(1.0, np.abs(joints).max())


# -- 3. where an accelerator does not apply; closed forms --------------------------------

@needs_numba
def test_state_dependent_or_timed_loads_and_other_integrators_take_the_reference():
    for drive in ("fpc(1) = -5*ti(1)\nreturn\n", "fpc(1) = sin(tm)\nreturn\n"):
        assert TREE not in used(api.run(rigid_chain(2, drive=drive)))
    for opts in (dict(integrator="rk4"), dict(method="RK45"), dict(formulation="thesis")):
        res = api.run(api.load(EXAMPLES / "ex1a-pendulum-free.dames"), **opts)
        assert not res.info["compiled"] and TREE not in used(res)
    assert TREE in used(api.run(rigid_chain(2)))


@needs_numba
def test_long_runs_cross_the_compiled_calls_and_buffers(monkeypatch):
    """More outputs than one compiled call fills (buffers of 1024), few evaluations a call."""
    from dames_core.accel import tree_dop853
    monkeypatch.setattr(tree_dop853.TreeIntegrator, "WORK_PER_CALL", 1.0)
    fast, slow = both(timed(lambda: rigid_chain(2), 0.001, 3.0), monkeypatch,
                      rtol=1e-9, atol=1e-9)
    assert used(fast) == {TREE}
    assert_same_results(fast, slow, 1e-12)


def test_telescope_keeps_its_energy():
    """Sliding arm, inertias, primaries out of order, constant fpc: T + V - W stays put."""
    res = api.run(timed(lambda: telescope("fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n"),
                        0.05, 1.0)(), rtol=1e-10, atol=1e-10)
    energy = res.extras["energy"][:, 4]
    assert np.abs(energy - energy[0]).max() < 1e-8


def test_a01_pendulum_against_the_elliptic_solution():
    """IFToMM A01 for 20 s: 1 kg, massless 1 m rod, released from the horizontal."""
    res = api.run(chain_model(1, tt=20.0, dt=0.5, phi0=0.0), rtol=1e-11, atol=1e-11)
    assert res.info["compiled"] == COMPILED
    exact = bench_cases.a01_exact(res.t)
    assert np.linalg.norm(res.joint_pos[:, 1, :2] - exact, axis=1).max() < 1e-7


# -- 4. failures: the reference's message, time and partial results ---------------------

def _massless():
    m = rigid_chain(2)
    m.joints[2].xma = 0.0            # the second link's end: phi2 moves nothing
    return m


def _runaway():
    m = rigid_chain(2)
    m.primaries[0].tiv = 1e200
    return m


def _dead_centre():
    """The slider-crank driven by its slider through the inner dead centre at t = 0.25."""
    th = "(pi+asin(0.02/0.2)+2*pi*(tm-0.25))"
    m = slider_crank(0.001)
    m.code.uscons = (f"ntc=1\nnsc=0\ntc(1)=0.1*cos({th})+sqrt(0.09-power(0.02-0.1*"
                     f"sin({th}),2))-ti(3)\nreturn\n")
    th0 = np.pi + np.arcsin(0.1) - 0.5 * np.pi
    m.estimates = [th0, np.arcsin((0.02 - 0.1 * np.sin(th0)) / 0.3) + 0.01, 0.28]
    return m


def _beyond_the_rocker():
    """The rocker driven through a sine whose amplitude grows (exp(tm - 20), below the
    repeat tolerance at first) until it passes the rocker's range at t = 19.73: the
    repeat guesses, then the coarse pass, fail there."""
    m = fourbar(3000)
    m.code.uscons = ("ntc=1\nnsc=0\ntc(1)=2.118+0.2*sin(2*pi*tm)*(1+exp(tm-20))-ti(3)\n"
                     "return\n")
    return m


#: (id, model, options, a part of the message, the time, info["batch"] of the partial
#: results of the accelerated run: the batch starts again with the sequential loop)
FAILING = [
    ("massless primary", _massless, {}, "phi2", 0.0, None),
    # output every 1e9 s: the steps (~0.05 s) fall below 1e-10 of it at once
    ("step below the floor", timed(lambda: rigid_chain(2), 1e9, 1e9),
     dict(rtol=1e-9, atol=1e-9), "cannot meet its tolerance", None, None),
    *[(f"tiv 1e200 {i}", _runaway, dict(integrator=i), "is not finite", None, None)
      for i in ("adaptive", "rk4", "thesis")],
    ("dead centre", _dead_centre, {}, "singular", 0.25, dict(restarted=True)),
    ("beyond the rocker", _beyond_the_rocker, {}, "", 19.73,
     dict(restarted=True, misses=1, period=pytest.approx(1.0))),
]


@pytest.mark.parametrize("make, opts, says, time, report", [f[1:] for f in FAILING],
                         ids=[f[0] for f in FAILING])
def test_failures_are_the_references(make, opts, says, time, report, small_thresholds,
                                     monkeypatch):
    fast, slow = both_fail(make, monkeypatch, **opts)
    assert str(fast) == str(slow) and says in str(fast)
    assert fast.time == slow.time and (time is None or fast.time == pytest.approx(time))
    assert fast.details.get("coordinates") == slow.details.get("coordinates")
    for key, want in (report or {}).items():
        assert fast.partial.info["batch"][key] == want, key
    assert fast.partial.n == slow.partial.n
    if np.isfinite(slow.partial.qdd).all():     # (beyond floating point: NaN or 0 * inf)
        assert_same_results(fast.partial, slow.partial, 1e-12, skip={"newton_iterations_max"})


def test_progress_of_a_batched_run_ends_at_the_last_step(small_thresholds):
    seen = []
    res = api.run(slider_crank(0.001), progress=seen.append, output_every=7)
    assert res.info["batch"]["steps"] == 1000
    assert seen[-1].step == seen[-1].total == 1001


# -- 5. the sparse Cholesky: the physics, its fallbacks, its pieces ----------------------

def grid_usl(model):
    return {int(s.split("(")[1].split(")")[0]): H_LOAD
            for s in model.code.usload.splitlines() if s.startswith("usl(")}


@needs_numba
def test_grid_frame_is_in_equilibrium_and_reuses_its_analysis(small_thresholds):
    model = frame_model(9, 10)                        # 300 freedoms
    usl = grid_usl(model)
    st, sol = solve_static(model, usl)                # checks global equilibrium too
    assert st.accelerator == CHOL
    # a second solve reuses the analysis (K's pattern is the structure's): linear in P
    P = np.arange(st.n_active, dtype=float)
    X1, X2 = (st.solve(NO, k * P, np.zeros(st.n_reactions)).X for k in (1.0, -2.0))
    assert np.allclose(X2, -2.0 * X1, rtol=1e-12, atol=0)
    assert min(sol.X[st.roles.index[n]] for n in usl) > 0   # the top sways along +x


@needs_numba
def test_cantilever_closed_form_on_the_cholesky(small_thresholds):
    n = 80
    st, sol = solve_static(beam_model(n, L, E, A, I), {3 * n: 50.0, 3 * n - 1: 10.0})
    assert st.accelerator == CHOL
    tip = np.array([sol.X[st.roles.index[3 * n - 2 + k]] for k in range(3)])
    assert tip[2] == pytest.approx(50.0 * L ** 3 / (3 * E * I), rel=1e-9)
    assert tip[1] == pytest.approx(10.0 * L / (E * A), rel=1e-9)
    assert tip[0] == pytest.approx(50.0 * L ** 2 / (2 * E * I), rel=1e-9)


@pytest.mark.parametrize("n", [80, 700])   # SuperLU's diagnosis by eigh, by inverse iteration
def test_a_mechanism_falls_back_and_names_the_same_freedoms(small_thresholds, monkeypatch, n):
    """A beam on a pin alone: K is singular, the Cholesky refuses it and SuperLU names
    the freedoms, as without the accelerator."""
    m = beam_model(n, L, E, A, I, base="pinned")
    errors = []
    for jit in ("1", "0"):
        monkeypatch.setenv("DAMES_JIT", jit)
        st = structure.Structure(m)
        P = np.zeros(st.n_active)
        P[st.roles.index[3 * n]] = 1.0
        with pytest.raises(AnalysisFailure) as info:
            st.solve(NO, P, np.zeros(st.n_reactions), t=0.0)
        errors.append(info.value)
        assert st.accelerator is None
    assert str(errors[0]) == str(errors[1]) and errors[0].details == errors[1].details
    assert len(errors[0].details["freedoms"]) == 2 * n + 1


def test_coincident_joints_fall_back_to_superlu(small_thresholds, monkeypatch):
    """Freedoms without a usable position stay on SuperLU, with the same answer."""
    model = frame_model(4, 4)
    usl = grid_usl(model)
    monkeypatch.setattr(structure.Structure, "_freedom_positions", lambda self, q: None)
    st, sol = solve_static(model, usl)
    assert st.accelerator is None
    monkeypatch.setenv("DAMES_JIT", "0")
    assert np.array_equal(sol.X, solve_static(model, usl)[1].X)


def laplacian_2d(k):
    t = sp.diags_array([np.full(k - 1, -1.0), np.full(k, 2.0), np.full(k - 1, -1.0)],
                       offsets=[-1, 0, 1])
    eye = sp.eye_array(k)
    K = (sp.kron(t, eye) + sp.kron(eye, t) + 1e-3 * sp.eye_array(k * k)).tocsc()
    xy = np.array([(i, j) for i in range(k) for j in range(k)], float)
    return K, xy


def test_nested_dissection_is_a_tree_of_separators():
    K, xy = laplacian_2d(20)
    order, tree = ordering.nested_dissection(K.indptr, K.indices, xy, leaf=10)
    n = K.shape[0]
    assert np.array_equal(np.sort(order), np.arange(n))
    lo, hi, parent = tree.T       # the nodes' ranges tile 0..n, children before parents
    assert lo[0] == 0 and hi[-1] == n and np.array_equal(lo[1:], hi[:-1])
    assert all(p == -1 or p > k for k, p in enumerate(parent))
    node_of = np.repeat(np.arange(tree.shape[0]), hi - lo)[np.argsort(order)]

    def ancestors(k):
        out = set()
        while k >= 0:
            out.add(k)
            k = parent[k]
        return out
    C = K.tocoo()   # every entry couples a node to itself or to one of its ancestors
    for a, b in {(node_of[r], node_of[c]) for r, c in zip(C.row, C.col)}:
        assert a in ancestors(b) or b in ancestors(a)
    K5, _ = laplacian_2d(5)       # positions that cannot be split: one node, in order
    order, tree = ordering.nested_dissection(K5.indptr, K5.indices, np.zeros((25, 2)), leaf=4)
    assert np.array_equal(order, np.arange(25)) and tree.tolist() == [[0, 25, -1]]


@needs_numba
def test_cholesky_solves_and_refuses_what_is_not_positive_definite():
    from dames_core.accel import sparse_cholesky
    K, xy = laplacian_2d(30)
    order, tree = ordering.nested_dissection(K.indptr, K.indices, xy, leaf=16)
    b = np.random.default_rng(1).standard_normal(K.shape[0])
    f = sparse_cholesky.factor(K, order, tree)
    assert np.abs(K @ f.solve(b) - b).max() <= 1e-10 * np.abs(b).max()
    assert f.pivots.min() > 0
    assert sparse_cholesky.factor((K - 0.5 * sp.eye_array(K.shape[0])).tocsc(), order,
                                  tree) is None
    # a tree that does not separate K's pattern is refused, not silently wrong
    half = K.shape[0] // 2
    assert sparse_cholesky.factor(K, np.arange(K.shape[0]),
                                  np.array([[0, half, -1], [half, K.shape[0], -1]])) is None
