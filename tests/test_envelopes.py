"""dames_core.envelopes: the extremes of the element end loads and joint deflections
over a run, and their rankings, against plain numpy on Example 5 (inverse dynamics,
81 steps) and the closed form of the static portal frame (examples/README.md)."""
import functools

import numpy as np
import pytest

from dames_core import api, envelopes as ev
from dames_core.geometry import Geometry
from dames_core.internal_forces import element_angles, internal_force

from conftest import EXAMPLES


@functools.lru_cache(maxsize=None)
def _run(name):
    model = api.load(EXAMPLES / name)
    return model, api.run(model)


def _natural(results, model):
    """N, V, Mi, Mt (n, nel) from the core's natural loads (S A^T X_e, computed apart
    from Pe) and V = -(Mi + Mt) / L."""
    nat = results.extras["natural_loads"].reshape(results.n, -1, 3)
    L = Geometry(model).lengths_angles(results.q)[0]
    return {"axial": nat[:, :, 0], "shear": -(nat[:, :, 1] + nat[:, :, 2]) / L,
            "Mi": nat[:, :, 1], "Mt": nat[:, :, 2]}


def test_example5_element_envelope_is_numpy_max_and_min_of_the_natural_loads():
    model, results = _run("ex5-3r-robot.dames")
    assert results.kind == "inverse" and results.n == 81
    env = ev.element_envelope(results, Geometry(model))
    elastic = [i for i, e in enumerate(model.elements) if not e.is_virtual]
    assert list(env.index) == elastic == [0, 1, 2, 3, 4, 5, 6]
    assert list(env.ne) == [model.elements[i].ne for i in elastic]
    nat = _natural(results, model)
    for key in ev.ELEMENT_COMPONENTS:
        v = nat[key][:, elastic]
        scale = np.abs(v).max() + 1.0
        ex = env.components[key]
        np.testing.assert_allclose(ex.max, v.max(axis=0), rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(ex.min, v.min(axis=0), rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(ex.abs_max, np.abs(v).max(axis=0), atol=1e-9 * scale)
        # the rows: where the loads take those values (ties within round-off allowed)
        cols = np.arange(v.shape[1])
        np.testing.assert_allclose(v[ex.max_row, cols], ex.max, atol=1e-9 * scale)
        np.testing.assert_allclose(v[ex.min_row, cols], ex.min, atol=1e-9 * scale)
        np.testing.assert_allclose(np.abs(v[ex.abs_row, cols]), ex.abs_max, atol=1e-9 * scale)
    M = np.maximum(np.abs(nat["Mi"]), np.abs(nat["Mt"]))[:, elastic]
    np.testing.assert_allclose(env.moment.abs_max, M.max(axis=0), atol=1e-9 * M.max())
    # the times: Results.t at those rows
    np.testing.assert_array_equal(ev.row_times(results, env.moment.abs_row),
                                  results.t[env.moment.abs_row])
    # ranking by |M|: numpy's descending order
    order = ev.ranking(env.moment.abs_max)
    np.testing.assert_array_equal(order, np.argsort(-M.max(axis=0), kind="stable"))
    assert env.ne[order[0]] == 2           # the upper arm carries the largest moment


def test_example5_joint_envelope_is_numpy_of_the_deflections():
    _model, results = _run("ex5-3r-robot.dames")
    d = results.joint_deflection
    env = ev.joint_envelope(results)
    u = np.hypot(d[..., 0], d[..., 1])
    reached = ~np.isnan(u).all(axis=0)
    np.testing.assert_array_equal(env.u.abs_max[reached], np.nanmax(u[:, reached], axis=0))
    np.testing.assert_array_equal(env.u.abs_row[reached], np.nanargmax(u[:, reached], axis=0))
    np.testing.assert_array_equal(env.x.min[reached], np.nanmin(d[:, reached, 0], axis=0))
    np.testing.assert_array_equal(env.y.max[reached], np.nanmax(d[:, reached, 1], axis=0))
    # a joint no elastic element reaches: no number, no row
    assert (~reached).any()
    assert np.isnan(env.u.abs_max[~reached]).all() and (env.u.abs_row[~reached] == -1).all()
    assert list(ev.ranking(env.u.abs_max)[-int((~reached).sum()):]) == \
        list(np.flatnonzero(~reached))


def test_portal_frame_largest_moment_first_is_the_corner_moment_of_the_closed_form():
    model, results = _run("portal-frame.dat")
    assert results.kind == "static" and results.n == 1
    env = ev.element_envelope(results, Geometry(model))
    H, h, X4 = 10e3, 3.0, -4997.46          # examples/README.md: X4 by Castigliano
    first = ev.ranking(env.moment.abs_max)[0]
    assert env.moment.abs_max[first] == pytest.approx(h * (H + X4), rel=2e-6)
    assert env.ne[first] in (1, 2)          # the corner 2 moment, in column 1 and beam 2
    # the largest axial force: column 3, V4 = V + H h / b = 57.5 kN in compression
    worst_n = ev.ranking(env.components["axial"].abs_max)[0]
    assert env.ne[worst_n] == 3
    assert env.components["axial"].min[worst_n] == pytest.approx(-57500.0, rel=1e-9)
    # one state: max = min, at row 0
    for ex in env.components.values():
        np.testing.assert_array_equal(ex.max, ex.min)
        assert (ex.max_row == 0).all()
    # the joint with the largest deflection is a corner (the feet are pinned: 0)
    jenv = ev.joint_envelope(results)
    top = ev.ranking(jenv.u.abs_max)[0]
    assert results.joint_numbers[top] in (2, 3)
    assert jenv.u.abs_max[top] == pytest.approx(9.69109e-3, rel=2e-3)   # about the sway


def test_internal_forces_k_state_angles_equal_one_state_at_a_time():
    model, results = _run("ex5-3r-robot.dames")
    geom = Geometry(model)
    alpha, gi, gt = element_angles(geom, results.q)
    for i in (0, 40, 80):
        a1 = geom.lengths_angles(results.q[i])[1]
        g1 = geom.freedom_angles(results.q[i])
        np.testing.assert_allclose(alpha[i], a1, atol=1e-14)
        np.testing.assert_allclose(gi[i], g1[0], atol=1e-14)
        np.testing.assert_allclose(gt[i], g1[1], atol=1e-14)
    with pytest.raises(KeyError, match="unknown internal force component 'torque'"):
        internal_force(results.element_loads, "torque")


def test_extremes_ignore_nan_and_say_minus_one_where_there_is_no_number():
    v = np.array([[1.0, np.nan, -3.0, 2.0],
                  [np.nan, np.nan, 5.0, 2.0],
                  [-4.0, np.nan, 0.0, -2.0]])
    ex = ev.extremes(v)
    np.testing.assert_array_equal(ex.max, [1.0, np.nan, 5.0, 2.0])
    np.testing.assert_array_equal(ex.max_row, [0, -1, 1, 0])     # the first of a tie
    np.testing.assert_array_equal(ex.min, [-4.0, np.nan, -3.0, -2.0])
    np.testing.assert_array_equal(ex.min_row, [2, -1, 0, 2])
    np.testing.assert_array_equal(ex.abs_max, [4.0, np.nan, 5.0, 2.0])
    np.testing.assert_array_equal(ex.abs_row, [2, -1, 1, 0])
    np.testing.assert_array_equal(ev.row_times(type("R", (), {"t": np.array([0., .5, 1.])}),
                                               ex.abs_row), [1.0, np.nan, 0.5, 0.0])


def test_ranking_largest_first_nan_last_ties_stable_and_text_alphabetical():
    v = np.array([1.0, np.nan, 3.0, 3.0, -5.0])
    assert list(ev.ranking(v)) == [2, 3, 0, 4, 1]
    assert list(ev.ranking(v, descending=False)) == [4, 0, 2, 3, 1]
    assert list(ev.ranking(np.array(["b", "a", "c", "a"]))) == [2, 0, 1, 3]
    assert list(ev.ranking(np.array(["b", "a", "c", "a"]), descending=False)) == [1, 3, 0, 2]
    assert list(ev.largest(v, 10)) == [2, 3, 0, 4]
    rng = np.random.default_rng(3)
    w = rng.normal(size=1000)
    np.testing.assert_array_equal(ev.ranking(w), np.argsort(-w, kind="stable"))


def test_an_equilibrium_search_envelopes_only_its_last_row():
    class R:
        kind, n = "equilibrium", 5
    assert list(ev.result_rows(R)) == [4]
    R.kind = "forward"
    assert list(ev.result_rows(R)) == [0, 1, 2, 3, 4]


def test_a_kinematic_run_has_no_envelopes():
    model, results = _run("fourbar.dames")
    assert ev.element_envelope(results, Geometry(model)) is None
    assert ev.joint_envelope(results) is None
