"""Topology plans (dames_core.plan): with or without a plan, validate() and api.run()
give exactly the same answers.

The tests compare whole outcomes (every field of the Results, or the exception; the
list of problems) of models run cold (no plan, or an empty store) and warm (after a
model of the same topology registered its plan), so they hold whatever parts the plan
comes to keep."""
from __future__ import annotations

import copy
import dataclasses
import random
import sys
import threading

import numpy as np
import pytest

from dames_core import api, plan
from dames_core.results import Results
from dames_core.validate import validate

from bench import chain
from conftest import EXAMPLES
from models import broken as _broken, small_models

SMALL_MODELS = small_models()


@pytest.fixture(autouse=True)
def _empty_store():
    plan.clear()
    yield
    plan.clear()


# -- the models and their value-changed copies -------------------------------------------
def _short(model):
    """``model`` with a run of a few steps (tt is a value, not topology)."""
    c = model.char
    if c.kd in (0, 1) and c.dt and c.dt > 0:
        c.tt = min(c.tt, 6 * c.dt)
    return model


def _all_models():
    """Every model of test_validate_small (thesis decks, .dames examples, chains 1, 3, 8)
    and the .dat examples, with short runs."""
    models = [copy.deepcopy(m) for m in SMALL_MODELS]
    models += [api.load(p) for p in sorted(EXAMPLES.glob("*.dat"))]
    return [_short(m) for m in models]


MODELS = _all_models()
NAMES = [getattr(m, "source", None) or m.title for m in MODELS]
NAMES = [str(n).rsplit("/", 1)[-1] for n in NAMES]


def _vary(model, mass=1.1, stiff=1.3, geo=0.002, start=0.01):
    """A copy with other values and the same topology: masses, inertias, densities
    (the nonzero ones), areas and moments of area (keeping which are zero), E, g, the
    primaries' start, lengths and angles (slightly)."""
    m = copy.deepcopy(model)
    for j in m.joints:
        if j.xma:
            j.xma *= mass
        if j.xmoi:
            j.xmoi *= mass
    for v in m.variable_masses:
        if v.den:
            v.den *= mass
    for e in m.elements:
        if e.ar:
            e.ar *= stiff
        if e.ami:
            e.ami *= stiff
        if e.cl:
            e.cl *= 1 + geo
        if e.alc:
            e.alc += 50 * geo   # degrees
    m.char.el *= 1.2
    m.char.gr *= 0.9
    for p in m.primaries:
        p.ti += start
        p.tiv += start
    return m


# -- outcomes -----------------------------------------------------------------------------
def _outcome(call, *args):
    """What ``call(*args)`` gives: its value, or ("raised", type, str, partial)."""
    try:
        return call(*args)
    except Exception as exc:   # the warm call must fail the same way
        return ("raised", type(exc), str(exc), getattr(exc, "partial", None))


def _differences(a, b, where="outcome") -> list[str]:
    """Where ``a`` and ``b`` differ (arrays exactly, NaN equal to NaN; Results and
    problems field by field; dicts, lists and tuples entry by entry)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape or a.dtype != b.dtype:
            return [f"{where}: {a.shape} {a.dtype} != {b.shape} {b.dtype}"]
        same = np.array_equal(a, b, equal_nan=True) if a.dtype.kind in "fc" else \
            np.array_equal(a, b)
        return [] if same else [f"{where}: arrays differ"]
    if type(a) is not type(b):
        return [f"{where}: {type(a).__name__} != {type(b).__name__} ({a!r:.200} / {b!r:.200})"]
    if dataclasses.is_dataclass(a):
        return [d for f in dataclasses.fields(a)
                for d in _differences(getattr(a, f.name), getattr(b, f.name),
                                      f"{where}.{f.name}")]
    if isinstance(a, dict):
        if list(a) != list(b):
            return [f"{where}: keys {list(a)} != {list(b)}"]
        return [d for k in a for d in _differences(a[k], b[k], f"{where}[{k!r}]")]
    if isinstance(a, (list, tuple)):
        if len(a) != len(b):
            return [f"{where}: length {len(a)} != {len(b)}"]
        return [d for i, (x, y) in enumerate(zip(a, b))
                for d in _differences(x, y, f"{where}[{i}]")]
    if isinstance(a, float) and a != a and b != b:
        return []
    return [] if a == b else [f"{where}: {a!r:.200} != {b!r:.200}"]


def _assert_same(a, b, what=""):
    diffs = _differences(a, b)
    assert not diffs, f"{what}: " + "; ".join(diffs[:10])


def _run(model):
    return _outcome(api.run, model)


def _validate(model):
    return _outcome(validate, model)


class _NoPlans:
    """No model has a plan (every module's topology_key answers None): the path
    without plans, to compare with."""

    def __enter__(self):
        self.mp = pytest.MonkeyPatch()
        real = plan.topology_key
        for module in list(sys.modules.values()):
            if module is not None and getattr(module, "__name__", "").startswith("dames_core") \
                    and getattr(module, "topology_key", None) is real:
                self.mp.setattr(module, "topology_key", lambda model: None)
        plan.clear()
        return self

    def __exit__(self, *exc):
        self.mp.undo()
        plan.clear()


# -- 1. sweeps: a run with its topology's plan is the run without ---------------------------
@pytest.mark.parametrize("m1", MODELS, ids=NAMES)
def test_a_sweep_runs_as_without_plans(m1):
    m2, m3 = _vary(m1), _vary(m1, mass=0.8, stiff=1.7, geo=-0.003, start=-0.02)
    assert plan.topology_key(m2) == plan.topology_key(m1) == plan.topology_key(m3)
    with _NoPlans():
        none = [_run(m2), _run(m3)]
        none_checks = [_validate(m2), _validate(m3)]
    plan.clear()
    cold2 = _run(m2)
    plan.clear()
    cold3, cold_checks = _run(m3), [_validate(m2), _validate(m3)]
    plan.clear()
    first = _run(m1)
    assert plan._plans or plan.topology_key(m1) is None or isinstance(first, tuple), \
        "a clean small model registers its plan"
    warm2, warm2_again, warm3 = _run(m2), _run(m2), _run(m3)
    warm_checks = [_validate(m2), _validate(m3)]
    _assert_same(none[0], cold2, "m2 without plans / cold")
    _assert_same(none[1], cold3, "m3 without plans / cold")
    _assert_same(cold2, warm2, "m2 cold / warm")
    _assert_same(cold2, warm2_again, "m2 cold / warm again")
    _assert_same(cold3, warm3, "m3 cold / warm")
    _assert_same(none_checks, cold_checks, "validate without plans / cold")
    _assert_same(cold_checks, warm_checks, "validate cold / warm")
    _assert_same(first, _run(m1), "m1 after the sweep / registering its plan")
    with _NoPlans():
        _assert_same(_run(m1), first, "m1 without plans / registering its plan")


def test_the_sweeps_run_the_analyses_and_reach_the_plans():
    """The sweep test above compares finished runs of every analysis, warm ones with a
    plan (else it tests nothing)."""
    kinds, finished = set(), 0
    for m in MODELS:
        plan.clear()
        out = _run(_vary(m))
        if isinstance(out, Results):
            finished += 1
            kinds.add(out.kind)
            assert plan._plans, "a finished small run registered its plan"
    assert finished >= len(MODELS) - 2
    assert {"kinematic", "forward", "static", "equilibrium"} <= kinds, kinds


def _first(items, test):
    return next((x for x in items if test(x)), None)


def _flip(record, name):
    if record is not None:
        setattr(record, name, -getattr(record, name))


_NEIGHBOUR_TOPOLOGIES = {   # a change of topology, to a clean model or not
    "ivl sign": lambda m: _flip(_first(m.elements, lambda e: e.ivl), "ivl"),
    "ialv sign": lambda m: _flip(_first(m.elements, lambda e: e.ialv), "ialv"),
    "ends swapped": lambda m: [setattr(e, "nii", e.nti) or setattr(e, "nti", n)
                               for e, n in [(m.elements[-1], m.elements[-1].nii)]],
    "N swapped": lambda m: [setattr(e, "N", e.N[3:] + e.N[:3])
                            for e in m.elements if not e.is_virtual][:1],
    "made virtual": lambda m: [setattr(e, "ar", 0.0) or setattr(e, "ami", 0.0)
                               for e in m.elements if not e.is_virtual][:1],
    "path shorter": lambda m: [j.path.pop() for j in m.joints if j.path][-1:],
    "loop reversed": lambda m: [lp.elements.reverse() for lp in m.loops][:1],
    "integrator": lambda m: setattr(m.settings, "integrator", "rk4"),
    "kd": lambda m: setattr(m.char, "kd", {0: 1, 1: 0, 2: 0, 3: 2}.get(m.char.kd, 0)),
}


@pytest.mark.parametrize("name", ["3-link pendulum chain", "fourbar.dames",
                                  "ex3-car-rough-road.dames", "ex5-3r-robot.dames",
                                  "portal-frame.dat", "ex8a-spine-load-set-1.dames"])
def test_a_neighbour_topology_runs_as_without_plans(name):
    """A model that differs from a planned one in its topology is checked and run as
    without plans (the key must hold every field a part of the plan reads)."""
    m = MODELS[NAMES.index(name)]
    for change, apply in _NEIGHBOUR_TOPOLOGIES.items():
        other = copy.deepcopy(m)
        apply(other)
        with _NoPlans():
            expected = [_validate(other), _run(other)]
        plan.clear()
        _run(m)
        _assert_same(expected, [_validate(other), _run(other)], f"{change}, after m")
        _run(other)
        _assert_same(expected[1], _run(other), f"{change}, after itself")
        with _NoPlans():
            expected_m = _run(m)
        _assert_same(expected_m, _run(m), f"m after {change}")


# -- 2. validate on broken models, before and after a clean one's plan ---------------------
@pytest.mark.parametrize("m", MODELS, ids=NAMES)
def test_a_broken_model_is_reported_as_without_plans(m):
    rng = random.Random(m.title + " plan")   # (a str seed: the same in every process)
    for _ in range(6):
        b = _broken(m, rng)
        with _NoPlans():
            none = _validate(b)
            clean = _validate(m)
        plan.clear()
        cold = _validate(b)
        plan.clear()
        for other in (m, _vary(m), _vary(m, mass=0.7, stiff=2.0)):
            validate(other)   # registers m's topology when it is clean
        warm = _validate(b)
        _assert_same(none, cold, "broken: without plans / cold")
        _assert_same(cold, warm, "broken: cold / after m's plan")
        # the reverse: a broken model's check leaves no plan that changes m's
        plan.clear()
        validate(b)
        _assert_same(clean, _validate(m), "m after a broken copy / without plans")
        _assert_same(clean, _validate(m), "m again")
        _assert_same(cold, _validate(b), "broken again, after m")


_VALUE_SLIPS = {   # wrong values in fields the key does not hold
    "cl nan": lambda m: setattr(m.elements[0], "cl", float("nan")),
    "cl 0": lambda m: [setattr(e, "cl", 0.0) for e in m.elements],
    "alc inf": lambda m: setattr(m.elements[-1], "alc", float("inf")),
    "xma nan": lambda m: setattr(m.joints[-1], "xma", float("nan")),
    "ti nan": lambda m: [setattr(p, "ti", float("nan")) for p in m.primaries[:1]],
    "ti far": lambda m: [setattr(p, "ti", p.ti + 90.0) for p in m.primaries],
    "tiv inf": lambda m: [setattr(p, "tiv", float("inf")) for p in m.primaries[:1]],
    "estimate nan": lambda m: m.estimates and m.estimates.__setitem__(0, float("nan")),
    "dt nan": lambda m: setattr(m.char, "dt", float("nan")),
    "gr nan": lambda m: setattr(m.char, "gr", float("nan")),
    "el -1": lambda m: setattr(m.char, "el", -1.0),
    "ar nan": lambda m: [setattr(e, "ar", float("nan")) for e in m.elements
                         if not e.is_virtual][:1],
}


@pytest.mark.parametrize("m", MODELS, ids=NAMES)
def test_wrong_values_of_a_planned_topology_are_reported_as_without_plans(m):
    """A slip in a value keeps the topology (or has no key): the model's plan, made
    by a clean copy, must not hide nor add a problem."""
    for name, slip in _VALUE_SLIPS.items():
        b = copy.deepcopy(m)
        slip(b)
        assert plan.topology_key(b) in (plan.topology_key(m), None), name
        with _NoPlans():
            expected = _validate(b)
        validate(m)
        _assert_same(expected, _validate(b), name)
        _assert_same(expected, _validate(b), name + ", again")
        plan.clear()
        _assert_same(expected, _validate(b), name + ", cold")
        _assert_same(expected, _validate(b), name + ", after itself")


def test_a_topology_with_errors_registers_no_plan():
    m = chain.chain_model(3)
    m.elements[1].nti = 1   # element 2 ends where it starts: a topology error
    assert plan.topology_key(m) is not None
    assert any(p.severity == "error" for p in validate(m))
    assert not plan._plans
    assert _differences(validate(m), validate(copy.deepcopy(m))) == []


# -- 3. the key ------------------------------------------------------------------------
def _key_after(model, change):
    m = copy.deepcopy(model)
    change(m)
    return plan.topology_key(m)


_TOPOLOGY_CHANGES = {
    "nii": lambda m: setattr(m.elements[0], "nii", 3),
    "nti": lambda m: setattr(m.elements[0], "nti", 1),
    "ivl": lambda m: setattr(m.elements[0], "ivl", 1),
    "ialv": lambda m: setattr(m.elements[0], "ialv", -1),
    "igiv": lambda m: setattr(m.elements[0], "igiv", 1),
    "igtv": lambda m: setattr(m.elements[1], "igtv", 2),
    "N": lambda m: setattr(m.elements[0], "N", (1, 0, 0, 0, 0, 0)),
    "gic": lambda m: setattr(m.elements[0], "gic", 30.0),
    "gtc": lambda m: setattr(m.elements[0], "gtc", 30.0),
    "elastic": lambda m: (setattr(m.elements[0], "ar", 1e-4), setattr(m.elements[0], "ami", 1e-8)),
    "ne": lambda m: setattr(m.elements[2], "ne", 9),
    "jn": lambda m: setattr(m.joints[3], "jn", 9),
    "path": lambda m: m.joints[2].path.append(2),
    "path sign": lambda m: m.joints[2].path.__setitem__(0, -1),
    "loop": lambda m: m.loops.append(type(m.loops[0])(ln=2, elements=[1, 2])) if m.loops
    else setattr(m.char, "nl", 1),
    "primary k": lambda m: setattr(m.primaries[0], "k", 2),
    "primary npf": lambda m: setattr(m.primaries[0], "npf", 1),
    "primary elements": lambda m: m.primaries[0].elements.append(2),
    "uscons": lambda m: setattr(m.code, "uscons", m.code.uscons + "\n"),
    "usload": lambda m: setattr(m.code, "usload", "x=1\n" + m.code.usload),
    "drive": lambda m: setattr(m.code, "drive", m.code.drive.replace("=0", "=0.0", 1)),
    "setting": lambda m: setattr(m.settings, "tolerance", 1e-9),
    "integrator": lambda m: setattr(m.settings, "integrator", "rk4"),
    "kd": lambda m: setattr(m.char, "kd", 0),
    "nco": lambda m: setattr(m.char, "nco", 4),
    "estimates": lambda m: m.estimates.append(0.0),
}


def test_values_keep_the_key():
    for m in MODELS:
        key = plan.topology_key(m)
        assert key is not None, m.title
        assert plan.topology_key(_vary(m)) == key
        assert plan.topology_key(_vary(m, mass=0.5, stiff=3.0, geo=0.01, start=0.3)) == key
        other = copy.deepcopy(m)
        other.char.dt, other.char.tt, other.title = 0.125, 0.5, "another title"
        assert plan.topology_key(other) == key


def test_a_loop_list_is_in_the_key():
    m = next(m for m in MODELS if m.loops)
    key = plan.topology_key(m)
    assert _key_after(m, lambda x: x.loops[0].elements.reverse()) not in (key, None)
    assert _key_after(m, lambda x: x.loops[0].elements.__setitem__(
        0, -x.loops[0].elements[0])) not in (key, None)


@pytest.mark.parametrize("name", list(_TOPOLOGY_CHANGES))
def test_a_topology_change_changes_the_key(name):
    m = chain.chain_model(3)
    key = plan.topology_key(m)
    assert key is not None
    changed = _key_after(m, _TOPOLOGY_CHANGES[name])
    assert changed is not None and changed != key


@pytest.mark.parametrize("change", [
    lambda m: setattr(m.elements[0], "ar", -1.0),
    lambda m: (setattr(m.elements[0], "ar", 1.0), setattr(m.elements[0], "ami", -1.0)),
    lambda m: setattr(m.joints[1], "xma", -1.0),
    lambda m: setattr(m.joints[1], "xmoi", -0.5),
    lambda m: setattr(m.elements[0], "ami", 1e-8),              # ar = 0, ami != 0
    lambda m: setattr(m.elements[0], "nii", [1]),               # a list: unhashable
    lambda m: setattr(m.settings, "method", ["DOP853"]),       # an unhashable setting
], ids=["ar<0", "ami<0", "xma<0", "xmoi<0", "ar=0,ami!=0", "nii list", "setting list"])
def test_no_key(change):
    assert _key_after(chain.chain_model(3), change) is None


def test_no_key_for_a_negative_density():
    m = next((m for m in MODELS if m.variable_masses), None)
    if m is None:
        pytest.skip("no model with a variable mass")
    assert plan.topology_key(m) is not None
    assert _key_after(m, lambda x: setattr(x.variable_masses[0], "den", -1.0)) is None


def test_no_key_for_a_large_model():
    assert plan.topology_key(chain.chain_model(70)) is None
    validate(chain.chain_model(70))
    assert not plan._plans


# -- 4. the parts are read-only ---------------------------------------------------------
def _arrays(x, seen=None):
    """Every numpy array in ``x``, through dicts, tuples and lists."""
    seen = set() if seen is None else seen
    if id(x) in seen:
        return
    seen.add(id(x))
    if isinstance(x, np.ndarray):
        yield x
    elif isinstance(x, dict):
        for v in x.values():
            yield from _arrays(v, seen)
    elif isinstance(x, (tuple, list)):
        for v in x:
            yield from _arrays(v, seen)


def _example(name):
    return _short(api.load(EXAMPLES / name))


@pytest.mark.parametrize("name", ["ex3-car-rough-road.dames", "ex5-3r-robot.dames",
                                  "fourbar.dames", "ex8a-spine-load-set-1.dames",
                                  "portal-frame.dat"])
def test_the_plans_arrays_are_read_only(name):
    api.run(_example(name))
    api.run(_vary(_example(name)))   # a warm run too: whatever it adds
    assert plan._plans
    # the compiled integrator's index arrays stay writable (numba compiles anew for
    # read-only arrays); its kernels only read them, and no run changes them (below)
    arrays = [a for p in list(plan._plans.values())
              for a in _arrays({k: v for k, v in p.items() if k != "tree index"})]
    assert arrays
    writable = [a.shape for a in arrays if a.flags.writeable]
    assert not writable, f"writable plan arrays: {writable}"


def test_the_compiled_integrators_index_stays_as_built():
    """The one writable part (the compiled kernels' inputs): unchanged by runs."""
    m = _short(chain.chain_model(5, dt=0.5))
    api.run(m)
    (index,) = [p["tree index"] for p in plan._plans.values() if "tree index" in p]
    before = [a.copy() for a in index]
    for i in range(3):
        api.run(_vary(m, mass=1.0 + 0.1 * i))
    assert all(np.array_equal(a, b) for a, b in zip(index, before))


def test_a_run_cannot_write_into_its_plan():
    m = _example("fourbar.dames")
    api.run(m)
    kept = {}
    validate(_vary(m), keep=kept)
    geometry = kept["geometry"]
    assert geometry.plan is not None
    SL = geometry.SL
    if not isinstance(SL, np.ndarray):
        SL = SL.data   # a sparse matrix: its values
    with pytest.raises(ValueError):
        SL[...] = 7.0
    with pytest.raises(ValueError):
        geometry.P[...] = 7.0
    plan_free = copy.deepcopy(m)
    with _NoPlans():
        expected = _run(plan_free)
    _assert_same(expected, _run(m), "after the writes were refused")


def _sparse_chain():
    """A small model (60 elements) with so many coordinates (4260) that its incidence
    matrices are sparse (geometry._DENSE_LIMIT), and a clean topology (the coordinate
    count's error is found after the topology checks)."""
    n, extra = 60, 4200
    m = chain.chain_model(n)
    m.char.nco, m.estimates = n + extra, [0.0] * extra
    for p in m.primaries:
        p.k += extra
    for e in m.elements:
        e.ialv += extra
    return m


def test_a_sparse_geometry_of_a_plan_refuses_writes_too():
    m = _sparse_chain()
    validate(m)
    assert plan._plans
    kept = {}
    validate(m, keep=kept)
    SA = kept["geometry"].SA
    assert not isinstance(SA, np.ndarray)   # sparse
    with pytest.raises(ValueError):
        SA.data[...] = 7.0


# -- 5. threads -----------------------------------------------------------------------
def test_threads_sweeping_share_the_plans():
    """Two sweeps of each of two topologies at once: four threads build and share the
    two plans."""
    bases = [_short(chain.chain_model(3, dt=0.5)), _example("ex2-double-pendulum.dames")] * 2
    sweeps = [[_vary(b, mass=1 + 0.05 * i + 0.01 * k, start=0.01 * i) for i in range(20)]
              for k, b in enumerate(bases)]
    expected = []
    for sweep in sweeps:
        for m in sweep:
            plan.clear()
            expected.append(_run(m))
    plan.clear()
    got = [[None] * len(s) for s in sweeps]
    start = threading.Barrier(len(sweeps))

    def work(k):
        start.wait()
        for i, m in enumerate(sweeps[k]):
            got[k][i] = _run(m)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(len(sweeps))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    flat = [r for s in got for r in s]
    for i, (a, b) in enumerate(zip(expected, flat)):
        assert isinstance(a, Results), a
        _assert_same(a, b, f"run {i}")


# -- 6. the store is bounded ----------------------------------------------------------
def test_the_store_keeps_at_most_MAX_PLANS():
    keys = []
    for i in range(plan.MAX_PLANS + 5):
        m = chain.chain_model(1 + i % 40)
        m.settings.tolerance = 1e-10 * (1 + i)   # a setting: another topology each time
        validate(m)
        keys.append(plan.topology_key(m))
        assert len(plan._plans) <= plan.MAX_PLANS
    assert len(set(keys)) == len(keys)
    assert plan.registered(keys[-1]) is not None     # the latest is kept
    assert plan.registered(keys[0]) is None          # the oldest is gone


# -- numbers typed otherwise (2.0, numpy's 2) share the plan of the same numbers --------
def _retyped(model, to):
    """A copy with the whole numbers of the topology fields as ``to(n)`` (float, numpy
    ints): the key compares them by value."""
    m = copy.deepcopy(model)
    for e in m.elements:
        for name in ("ne", "nii", "nti", "ivl", "ialv", "igiv", "igtv"):
            setattr(e, name, to(getattr(e, name)))
        e.N = tuple(map(to, e.N))
    for j in m.joints:
        j.jn, j.path = to(j.jn), [to(x) for x in j.path]
    for lp in m.loops:
        lp.ln, lp.elements = to(lp.ln), [to(x) for x in lp.elements]
    for v in m.variable_masses:
        v.mnv, v.im1, v.im2 = to(v.mnv), to(v.im1), to(v.im2)
    for p in m.primaries:
        p.npf, p.elements = to(p.npf), [to(x) for x in p.elements]
        if to is not float:
            p.k = to(p.k)
    return m


@pytest.mark.parametrize("to", [float, np.int64, np.int32], ids=["float", "int64", "int32"])
@pytest.mark.parametrize("m1", MODELS, ids=NAMES)
def test_numbers_typed_otherwise_run_as_without_plans(m1, to):
    m2 = _retyped(_vary(m1, start=0.0), to)   # (ex7's equilibrium fails from another start)
    assert plan.topology_key(m2) == plan.topology_key(m1)
    with _NoPlans():
        none, none_check = _run(m2), _validate(m2)
    _run(m1)
    _assert_same(none, _run(m2), "typed otherwise: without plans / warm")
    _assert_same(none_check, _validate(m2), "validate: without plans / warm")
    plan.clear()
    _run(m2)   # and the other way round: its plan serves the model as typed
    with _NoPlans():
        expected = _run(m1)
    _assert_same(expected, _run(m1), "m1 after the retyped model's plan")


def test_the_plans_size_limit_is_the_geometrys():
    """plan keeps its own copy of NUMPY_FROM (geometry imports plan): the same number."""
    from dames_core import geometry
    assert plan._NUMPY_FROM == geometry.NUMPY_FROM
