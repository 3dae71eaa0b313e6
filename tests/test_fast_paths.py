"""The fast paths give the results of the general ones (docs/theory.md, "Performance")."""
import numpy as np
import pytest

from dames_core import api
from dames_core.analyses.common import Setup
from dames_core.lang import UserCode
from dames_core.model import CodeSections, Element, Joint, PrimaryCoordinate

from assemblies import assembly_of
from models import forward, forward_model as _model, rigid_chain as chain, telescope


RNG = np.random.default_rng(11)


def _compare_paths(fwd, states=5):
    """The lean rhs against the general evaluation (Newton-free partitioning, DynState)."""
    n = fwd.n
    assert fwd._free
    for _ in range(states):
        y = np.concatenate([RNG.uniform(-2, 2, n), RNG.normal(0, 2, n), [0.0, 0.0]])
        t = float(RNG.uniform(0, 1))
        fast = fwd.rhs(t, y)
        s = fwd.state(t, y)
        p = fwd.primary
        general = np.concatenate([s.qd[p], s.qdd[p], [s.power_loads, s.power_constraints]])
        assert np.allclose(fast, general, rtol=1e-12, atol=1e-10)


@pytest.mark.parametrize("drive", [
    "fpc(1) = -5*ti(1) + tiv(2)\nfpc(2) = 2*sin(tm)\nfpc(3) = 0.5\nreturn\n",  # state-dependent
    "fpc(1) = 1.5\nfpc(3) = -0.25\nreturn\n",                              # constant: cached
])
def test_free_path_matches_the_general_path_with_lengths_inertia_and_drives(drive):
    _compare_paths(forward(telescope(drive)))


def test_free_path_matches_the_general_path_for_a_chain_with_a_moment_load():
    from models import elastic_chain    # elements with freedoms
    model = elastic_chain(4, [1.0, 2.0, 0.5, 1.5])
    model.code = CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", drive="return\n",
                              usload="usl(13) = -3*ti(1) + tiv(2)\nreturn\n")  # a moment
    _compare_paths(forward(model))


def test_shared_coordinate_mass_matrix_matches_the_joint_jacobians():
    """Two elements turning with phi1 (a rigid L): the selector is not a scatter."""
    els = [Element(ne=1, cl=1.0, ialv=1, nii=1, nti=2),
           Element(ne=2, cl=0.5, alc=90.0, ialv=1, nii=2, nti=3),
           Element(ne=3, cl=0.7, ialv=2, ivl=-3, nii=3, nti=4)]
    joints = [Joint(jn=1), Joint(jn=2, xma=1.0, path=[1]),
              Joint(jn=3, xma=2.0, xmoi=0.3, path=[1, 2]), Joint(jn=4, xma=0.5, path=[1, 2, 3])]
    prim = [PrimaryCoordinate(k=k, ti=0.0, elements=[1]) for k in (1, 2, 3)]
    fwd = forward(_model(els, joints, prim))
    assert not fwd.eom._SA.injective
    g, mm = fwd.setup.geom, fwd.masses
    q = RNG.uniform(-1, 1, 3) + np.array([0, 0, 1.5])
    dX, dY = g.joint_jacobians(q)
    R = mm.rotation_jacobian()
    m, I = mm.masses(q)
    direct = dX.T @ (m[:, None] * dX) + dY.T @ (m[:, None] * dY) + R.T @ (I[:, None] * R)
    assert np.allclose(fwd.eom.mass_matrix(q), direct, rtol=1e-12, atol=1e-12)
    _compare_paths(fwd)


def test_fast_chain_run_matches_the_lagrange_reference():
    """5-link chain, 1 s: api.run on the fast path against Lagrange's equations."""
    from scipy.integrate import solve_ivp
    n = 5
    model = chain(n)
    model.char.dt, model.char.tt = 0.5, 1.0
    res = api.run(model, rtol=1e-11, atol=1e-11)
    m = 1.0 + 0.1 * np.arange(1, n + 1)
    tail = np.cumsum(m[::-1])[::-1]
    w = tail[np.maximum.outer(np.arange(n), np.arange(n))]

    def rhs(t, y):
        th, om = y[:n], y[n:]
        d = th[:, None] - th[None, :]
        f = -(w * np.sin(d)) @ (om * om) - 9.81 * tail * np.cos(th)
        return np.concatenate([om, np.linalg.solve(w * np.cos(d), f)])
    ref = solve_ivp(rhs, (0, 1), np.r_[np.full(n, -1.2), np.zeros(n)], method="DOP853",
                    rtol=1e-12, atol=1e-12).y[:n, -1]
    assert np.abs(res.q[-1] - ref).max() < 1e-8
    assert abs(res.extras["energy"][-1, 4] - res.extras["energy"][0, 4]) < 1e-7


def _uc(**sections):
    model = chain(2)
    for k, v in sections.items():
        setattr(model.code, k, v)
    return UserCode.from_model(model)


def test_constant_sections_are_detected_and_their_values_kept():
    uc = _uc(drive="fpc(1) = 2*pi\nfpc(2) = fpc(1) + 1\nreturn\n", usload="return\n")
    assert uc.constant("drive") and uc.constant("usload")
    q, qd = np.zeros(2), np.zeros(2)
    first = uc.drives(0.0, q, qd)
    first[0] = 99.0                                   # the caller's copy, not the cache
    assert np.allclose(uc.drives(5.0, q + 1, qd), [2 * np.pi, 2 * np.pi + 1])
    for code in ("fpc(1) = ti(1)\nreturn\n", "fpc(1) = tm\nreturn\n",
                 "if(tiv(2) > 0)\nfpc(1) = 1\nendif\nreturn\n", "fpc(1) = nst\nreturn\n"):
        uc = _uc(drive=code)
        assert not uc.constant("drive"), code
    uc = _uc(drive="if(tm > 1)\nfpc(1) = 1\nendif\nreturn\n")
    assert uc.drives(0.0, q, qd)[0] == 0.0 and uc.drives(2.0, q, qd)[0] == 1.0


def test_geometry_loop_terms_is_residual_and_its_derivative():
    model = api.load("examples/fourbar.dames")
    setup = Setup(assembly_of(model), api.options_for(model, {}), kind="kinematic")
    g = setup.geom
    q = np.array(model.initial_coordinates(), float) + RNG.normal(0, 0.1, g.M)
    F, J = g.loop_terms(q)
    assert np.array_equal(F, g.loop_residual(q))
    h = 1e-6
    fd = np.column_stack([(g.loop_residual(q + h * e) - g.loop_residual(q - h * e)) / (2 * h)
                          for e in np.eye(g.M)])
    assert np.allclose(J, fd, atol=1e-8)
    v = g.element_vectors(q)
    assert np.allclose(F[0::2], g.C @ v[:, 0]) and np.allclose(F[1::2], g.C @ v[:, 1])


def test_compiled_sections_are_reused_and_errors_are_fresh():
    from dames_core.errors import LanguageError
    code = "ntc=1\nnsc=0\ntc(1) = ti(1) - 0.5*tm\nreturn\n"
    a, b = _uc(uscons=code), _uc(uscons=code)
    assert a.sections["uscons"] is b.sections["uscons"] and a.derivatives is b.derivatives is not None
    G = a.position(1.0, np.array([0.2, 0.0]), np.zeros(2))[1]
    assert np.allclose(G, [[1.0, 0.0]]) and a.warnings == b.warnings == []
    assert _uc(uscons=code.replace("0.5", "0.25")).sections["uscons"] is not \
        a.sections["uscons"]
    errors = []
    for _ in range(2):
        with pytest.raises(LanguageError) as exc:
            _uc(drive="fpc(1) = (\nreturn\n")
        errors.append(exc.value)
    assert errors[0] is not errors[1] and errors[0].line == 1
