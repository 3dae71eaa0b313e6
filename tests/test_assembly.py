"""prepare(model) -> (problems, Assembly) and Assembly.with_values: the one step between a
model and a run (dames_core/assembly.py, docs/design.md "The Assembly")."""
from __future__ import annotations

import copy
import dataclasses
import threading

import numpy as np
import pytest
from threadpoolctl import threadpool_info

import dames_core
from dames_core import api, prepare
from dames_core.analyses import SOLVERS, common, forward, solver_for, static
from dames_core.assembly import VALUE_FIELDS, Assembly, topology_of
from dames_core.errors import ModelError, NotImplementedAnalysis
from dames_core.model import Characteristic, Element, Joint, PrimaryCoordinate, VariableMass
from dames_core.validate import validate

from conftest import EXAMPLES, THESIS_DECKS

PATHS = sorted(THESIS_DECKS.glob("*.dat")) + sorted(EXAMPLES.glob("*.dames"))
#: models whose runs take a moment (a forward car, the disk cam's 201 structure rows)
QUICK = [p for p in PATHS if not p.stem.startswith(("ex3", "ex4"))]


def _same_results(a, b):
    assert a.kind == b.kind and a.n == b.n
    for name in ("t", "q", "qd", "qdd", "joint_pos", "X", "element_loads"):
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-12, err_msg=name)
    assert sorted(a.extras) == sorted(b.extras)
    for name in a.extras:
        np.testing.assert_allclose(a.extras[name], b.extras[name], rtol=1e-12, atol=1e-12,
                                   err_msg=name)


def _texts(problems):
    return [(str(p), p.line, p.column) for p in problems]


def _value_edit(model):
    """A value changed: the first elastic element 1 % longer (or the first mass), the
    time step and gravity; the topology is the same."""
    m = copy.deepcopy(model)
    elastic = [e for e in m.elements if not e.is_virtual and e.cl > 0 and not e.ivl]
    if elastic:
        elastic[0].cl *= 1.01
    heavy = [j for j in m.joints if j.xma > 0]
    if heavy:
        heavy[0].xma *= 1.02
    m.char.gr *= 0.98
    return m


@pytest.mark.parametrize("path", PATHS, ids=lambda p: p.stem)
def test_every_deck_and_example_prepares_and_validate_gives_its_problems(path):
    model = api.load(path)
    problems, assembly = prepare(model)
    assert isinstance(assembly, Assembly) and not [p for p in problems if p.severity == "error"]
    assert _texts(validate(model)) == _texts(problems)
    assert assembly.warnings == tuple(problems)
    assert assembly.model is not model and assembly.model == model   # a snapshot


@pytest.mark.parametrize("path", QUICK, ids=lambda p: p.stem)
def test_a_sweep_on_one_topology_shares_its_parts_and_runs_as_a_fresh_prepare(path):
    model = api.load(path)
    # 40 steps say what the whole run would: the thesis decks' ex1b/ex1c damp negatively
    # (fpc = +C tiv, thesis-notes) and spin up for a minute over their 2.5 s
    model.char.tt = min(model.char.tt, 40 * model.char.dt)
    _, base = prepare(model)
    base_run = api.run(base)                      # builds the structure's parts, if any
    edited = _value_edit(model)
    problems, swept = base.with_values(edited)
    fresh_problems, fresh = prepare(edited)
    assert _texts(problems) == _texts(fresh_problems)
    assert swept.topology is base.topology and fresh.topology is not base.topology
    assert swept.geometry.index is base.geometry.index
    if base.topology.structure_index is not None:
        assert swept.structure().index is base.topology.structure_index
    _same_results(api.run(swept), api.run(fresh))
    assert base_run.n == api.run(base).n          # the base is unchanged by the sweep


@pytest.mark.parametrize("edit", [
    lambda m: setattr(m.elements[0], "nii", m.elements[0].nti),      # an element's joints
    lambda m: m.joints[-1].path.append(m.joints[-1].path[-1]),       # a path
    lambda m: setattr(m.elements[1], "ivl", 3),                       # a coordinate number
    lambda m: setattr(m.elements[1], "N", (9,) + m.elements[1].N[1:]),   # a freedom number
    lambda m: setattr(m.elements[2], "gic", 45.0),                    # a freedom axis
    lambda m: setattr(m.code, "uscons", "; a comment\n" + m.code.uscons),   # the code
], ids=["joints", "path", "ivl", "N", "gic", "code"])
def test_another_topology_is_prepared_in_full(edit):
    model = api.load(EXAMPLES / "fourbar.dames")
    _, base = prepare(model)
    m = copy.deepcopy(model)
    edit(m)
    assert topology_of(m) != topology_of(model)
    problems, other = base.with_values(m)
    assert _texts(problems) == _texts(prepare(m)[0])
    assert other is None or other.topology is not base.topology


@pytest.mark.parametrize("edit, field", [
    (lambda m: setattr(m.joints[2], "xma", -1.0), "xma"),
    (lambda m: setattr(m.elements[1], "ar", -1.0), "ar"),
    (lambda m: setattr(m.elements[1], "ami", 0.0), "ami"),          # not virtual: a warning
    (lambda m: setattr(m.char, "dt", 0.0), "dt"),
    (lambda m: setattr(m.char, "el", float("nan")), "el"),
    (lambda m: setattr(m, "estimates", [float("nan")] * 3), "estimate(1)"),
    (lambda m: setattr(m.elements[1], "cl", -9.0), "cl"),
])
def test_values_are_checked_as_prepare_checks_them(edit, field):
    model = api.load(EXAMPLES / "slider-crank.dames")
    model.char.kd = 1                             # an inverse run: the structure is checked
    _, base = prepare(model)
    assert base is not None
    m = copy.deepcopy(model)
    edit(m)
    problems, swept = base.with_values(m)
    assert _texts(problems) == _texts(prepare(m)[0]) and problems
    assert (swept is None) == any(p.severity == "error" for p in problems)


def test_value_fields_leave_the_topology_and_every_other_field_changes_it():
    """topology_of reads every field but the declared values: a new field is topology
    until it is declared a value."""
    model = api.load(EXAMPLES / "inverted-slider-crank.dat")
    records = {Characteristic: model.char, Element: model.elements[1], Joint: model.joints[2],
               VariableMass: model.variable_masses[0]}
    key = topology_of(model)
    for cls, rec in records.items():
        for f in dataclasses.fields(cls):
            old = getattr(rec, f.name)
            new = (9,) * len(old) if isinstance(old, tuple) else [7] if isinstance(old, list) \
                else old + 0.5 + (old == 0)
            setattr(rec, f.name, new)
            changed = topology_of(model) != key
            setattr(rec, f.name, old)
            zero_matters = f.name in ("ar", "ami") and old == 0
            assert changed == (f.name not in VALUE_FIELDS[cls] or zero_matters), \
                (cls.__name__, f.name)
    prim = PrimaryCoordinate(k=3, ti=1.0, tiv=0.0, npf=4, elements=[1])
    assert {f.name for f in dataclasses.fields(prim)} >= VALUE_FIELDS[PrimaryCoordinate]
    model.estimates = [x + 1.0 for x in model.estimates]
    model.settings.rtol = 1e-6
    assert topology_of(model) == key            # estimates and settings are values


def test_an_assembly_is_a_snapshot_edits_of_the_model_do_not_reach_it():
    model = api.load(EXAMPLES / "fourbar.dames")
    _, assembly = prepare(model)
    before = api.run(assembly)
    model.elements[1].cl *= 2
    model.joints[-1].path.clear()
    model.code.uscons = "nonsense"
    _same_results(api.run(assembly), before)
    with pytest.raises(ModelError):
        api.run(model)


def test_the_topologys_parts_are_read_only():
    _, assembly = prepare(api.load(EXAMPLES / "slider-crank.dames"))
    g = assembly.geometry
    for a in (g.cl, g.alc, g.nii, g.virtual, g.C, g.P):
        assert not np.asarray(a).flags.writeable
    structure = assembly.structure()
    assert not structure.rows.flags.writeable


def test_a_run_starts_from_the_assemblys_geometry_and_roles(monkeypatch):
    seen = {}
    built = common.Setup.__init__

    def spy(self, assembly, opts, kind, n_free=None):
        built(self, assembly, opts, kind, n_free)
        seen.update(geom=self.geom, roles=self.roles)
    monkeypatch.setattr(common.Setup, "__init__", spy)
    _, assembly = prepare(api.load(EXAMPLES / "portal-frame.dat"))
    r = api.run(assembly)
    assert seen["geom"] is assembly.geometry and seen["roles"] is assembly.roles
    assert np.isfinite(r.X).all()


def test_runs_of_one_assembly_in_two_threads_give_the_sequential_results():
    _, assembly = prepare(api.load(EXAMPLES / "ex5-3r-robot.dames"))
    alone = api.run(assembly)
    out = [None, None]

    def go(i):
        out[i] = api.run(assembly)
    threads = [threading.Thread(target=go, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for r in out:
        _same_results(r, alone)


def _blas_threads():
    return sorted({lib["num_threads"] for lib in threadpool_info()
                   if lib["user_api"] == "blas"})


def test_two_concurrent_runs_each_run_on_one_blas_thread_and_the_last_restores():
    """The first run in sets one BLAS thread, the last one out restores the libraries'
    own count, whichever ends first."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(2, user_api="blas"):
        assert _blas_threads() == [2]
        model = api.load(EXAMPLES / "fourbar.dames")
        long_gen = api.iterate(model)
        next(long_gen)                                  # the long run is inside
        inside = []
        api.run(model, progress=lambda p: inside.append(_blas_threads()))   # a second run
        assert inside and all(x == [1] for x in inside)
        assert _blas_threads() == [1]                   # the long run is still inside
        for _ in long_gen:
            pass
        assert _blas_threads() == [2]                   # both out: restored
        api.run(model, single_blas_thread=False,
                progress=lambda p: inside.append(_blas_threads()))
        assert inside[-1] == [2]


def test_solvers_are_a_plain_mapping_of_kinds_and_refuse_unknown_kinds():
    assert solver_for("forward") is forward.solve and solver_for("static") is static.solve
    assert set(SOLVERS) == {"kinematic", "inverse", "static", "forward", "equilibrium"}
    with pytest.raises(NotImplementedAnalysis):
        solver_for("x")


def test_the_public_api_names_prepare_and_assembly():
    assert dames_core.prepare is prepare and dames_core.Assembly is Assembly


def test_an_assembly_pickles_as_its_model_and_runs_the_same_on_the_other_side():
    """(A study hands Assemblies to other processes: each prepares the snapshot again.)"""
    import pickle
    _, assembly = prepare(api.load(EXAMPLES / "slider-crank.dames"))
    again = pickle.loads(pickle.dumps(assembly))
    assert isinstance(again, Assembly) and again.model == assembly.model
    _same_results(api.run(again), api.run(assembly))
