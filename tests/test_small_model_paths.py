"""The cheaper construction of a run and of its rows against the direct formulas: the
selectors from Geometry's entries, the joint terms in one product, the load vector's
landing slots, the primary slots, the user parts of C, and the chain's warning text."""
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from dames_core import api
from dames_core.analyses.common import Setup
from dames_core.analyses.forward import Forward
from dames_core.analyses.static import StructureStep
from dames_core.dynamics import _Selector
from dames_core.errors import ModelError
from dames_core.geometry import Geometry
from dames_core.io import read_model
from bench.chain import chain_model

from assemblies import assembly_of
from models import elastic_chain


RNG = np.random.default_rng(11)
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _models():
    out = [chain_model(3), chain_model(20), elastic_chain(4, [1.0, 2.0, 0.5, 1.5])]
    out += [read_model(p) for p in sorted(EXAMPLES.glob("*.dames"))]
    return out


def _opts(model, **more):
    import dataclasses
    return dict(dataclasses.asdict(model.settings), **more)


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.title[:20])
def test_selector_entries_are_the_matrices_entries(model):
    g = Geometry(model)
    for S, entries in ((g.SL, g.SL_entries), (g.SA, g.SA_entries)):
        dense = S.toarray() if sp.issparse(S) else S
        rows, cols = np.nonzero(dense)
        sel = _Selector(entries, g.M)
        assert np.array_equal(sel.rows, rows) and np.array_equal(sel.cols, cols)
        assert np.array_equal(sel.signs, dense[rows, cols])
        assert sel.injective == (np.unique(cols).size == cols.size)
        assert sel.identity == (cols.size == g.M and np.array_equal(cols, np.arange(g.M))
                                and bool(np.all(dense[rows, cols] == 1.0)))


@pytest.mark.parametrize("model", _models(), ids=lambda m: m.title[:20])
def test_joint_kinematics_in_one_product_are_the_element_formulas(model):
    g = Geometry(model)
    q, qd, qdd = RNG.standard_normal((3, g.M))
    L, th = g.lengths_angles(q)
    Ld, thd = g.SL @ qd, g.SA @ qd
    Ldd, thdd = g.SL @ qdd, g.SA @ qdd
    c, s = np.cos(th), np.sin(th)
    e, n = np.stack([c, s], 1), np.stack([-s, c], 1)
    v = L[:, None] * e
    vd = Ld[:, None] * e + (L * thd)[:, None] * n
    vdd = (Ldd - L * thd * thd)[:, None] * e + (L * thdd + 2 * Ld * thd)[:, None] * n
    for got, want in zip(g.element_derivatives(q, qd, qdd), (v, vd, vdd)):
        assert np.array_equal(got, want)
    v2, vd2, none = g.element_derivatives(q, qd)
    assert none is None and np.array_equal(v2, v) and np.array_equal(vd2, vd)
    P = g.P.toarray() if sp.issparse(g.P) else g.P
    pos, vel, acc = g.joint_kinematics(q, qd, qdd)
    for got, want in zip((pos, vel, acc), (P @ v, P @ vd, P @ vdd)):
        assert np.allclose(got, want, rtol=1e-14, atol=1e-13) and not got.flags.writeable


def _fresh_forward(model, **opts):
    return Forward(Setup(assembly_of(model), _opts(model, **opts), kind="forward"))


def test_energy_from_the_rows_joint_terms_is_the_same():
    model = elastic_chain(4, [1.0, 2.0, 0.5, 1.5])
    model.joints[2].xmoi = 0.3
    fwd = _fresh_forward(model)
    q, qd, qdd = RNG.standard_normal((3, 4))
    T, V = fwd.eom.energy(q, qd)
    assert fwd.eom.energy(q, qd, qdd) == pytest.approx((T, V), rel=1e-14)


def _assemble_directly(lv, q, qd, qdd):
    """The load vector as it was assembled before (slot angles, add.at everywhere)."""
    st, g = lv.st, lv.st.geom
    P, H = np.zeros(st.n_active), np.zeros(st.n_reactions)
    m, I = lv.masses.masses(q)
    acc = g.joint_kinematics(q, qd, qdd)[2]
    force = -m[:, None] * acc
    force[:, 1] -= m * lv.masses.gravity
    moment = -I * lv.masses.joint_rotation(q, qd, qdd)[2]
    angles = g.slot_angles(q)[st.elastic]

    def put(k, s, value):
        s = np.broadcast_to(s, k.shape)
        rows = st.rows[k, s]
        act = rows >= 0
        np.add.at(P, rows[act], value[act])
        np.add.at(H, st.slot_group[k[~act], s[~act]], value[~act])

    j = np.flatnonzero(lv.trans_slot[:, 0] >= 0)
    k, off = lv.trans_slot[j, 0], lv.trans_slot[j, 1]
    for axis in (1, 2):
        a = angles[k, off + axis]
        put(k, off + axis, force[j, 0] * np.cos(a) + force[j, 1] * np.sin(a))
    j = np.flatnonzero(lv.rot_slot[:, 0] >= 0)
    put(lv.rot_slot[j, 0], lv.rot_slot[j, 1], moment[j])
    return P, H


@pytest.mark.parametrize("name", ["elastic chain", "ex5-3r-robot.dames", "ex4-disk-cam.dames",
                                  "ex7-3r-robot-gravity.dames"])
def test_load_vector_lands_where_the_slot_angles_put_it(name):
    if name == "elastic chain":
        model = elastic_chain(4, [1.0, 2.0, 0.5, 1.5])
        for j, moi in zip(model.joints, (0.0, 0.2, 0.0, 0.4, 0.1)):
            j.xmoi = moi
    else:
        model = read_model(EXAMPLES / name)
    setup = Setup(assembly_of(model), _opts(model), kind="inverse")
    lv = StructureStep(setup).loads
    for _ in range(3):
        q, qd, qdd = RNG.standard_normal((3, setup.geom.M))
        P, H = lv.assemble(0.0, q, qd, qdd)
        P0, H0 = _assemble_directly(lv, q, qd, qdd)
        assert np.array_equal(P, P0) and np.array_equal(H, H0)


def test_primary_loads_are_the_sums_over_each_records_slots():
    model = elastic_chain(3, [1.0, 2.0, 0.5])
    fwd = _fresh_forward(model)
    st = fwd.structure_step.structure
    Pe = RNG.standard_normal((st.elastic.size, 6))
    want = []
    for p in model.primaries:
        ks = [int(np.flatnonzero(st.elastic == fwd.setup.geom.element_index[e])[0])
              for e in p.elements]
        want.append(sum(Pe[k, s] for k in ks for s in range(6) if st.N[k, s] == p.npf))
    assert np.allclose(fwd.primary_loads(Pe), want, rtol=0, atol=1e-15)
    assert np.all(fwd.primary_loads(Pe) != 0)


def test_thesis_formulation_still_refuses_primaries_without_their_freedom():
    model = chain_model(2)              # every element virtual: no element load to equate
    with pytest.raises(ModelError, match=r"the thesis formulation cannot equate fpc\(1\)"):
        _fresh_forward(model, formulation="thesis")


def test_user_parts_without_weights_are_load_parts_own():
    model = read_model(EXAMPLES / "ex3-car-rough-road.dames")
    fwd = _fresh_forward(model)
    q = np.array(model.initial_coordinates(), float)
    qd = RNG.standard_normal(q.size)
    full = fwd.forces.load_parts(0.3, q, qd.copy())
    part = fwd.forces.load_parts(0.3, q, qd.copy(), weights=False)
    assert "weights" not in part
    for k in ("loads", "drives"):
        assert np.array_equal(part[k], full[k])


@pytest.mark.parametrize("jit", ["1", "0"])
def test_chain_warns_that_it_has_no_structure(jit, monkeypatch):
    """The same warning with the tree integrator and on the reference path."""
    from dames_core import accel
    monkeypatch.setenv("DAMES_JIT", jit)
    accel.load("tree-dop853")     # (where enabled: a short run takes it once loaded)
    r = api.run(chain_model(3), rtol=1e-6, atol=1e-6)
    assert r.warnings == [
        "no structure output from t = 0 on: t = 0: every element is virtual (ar = ami = 0): "
        "there is no structure to carry the loads"]
    assert r.info["compiled"] is accel.enabled("tree-dop853") and "primary_loads" not in r.extras


def test_a_loaded_joint_that_no_elastic_element_reaches_stops_the_structure_output():
    """Element 1 elastic (clamped at joint 1), element 2 virtual: joint 3's mass has
    nowhere to go in the structure; the motion goes on, the structure output stops."""
    m = chain_model(2)
    e = m.elements[0]
    e.ar, e.ami, e.N = 1e-4, 1e-8, (7, 7, 7, 1, 2, 3)
    r = api.run(m, rtol=1e-6, atol=1e-6)
    assert r.warnings == [
        "no structure output from t = 0 on: t = 0: joint(s) 3 carry a mass or inertia load "
        "but no non-virtual element ends there: the structure cannot take the load"]
    assert np.isfinite(r.q).all()
