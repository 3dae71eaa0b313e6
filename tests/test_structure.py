"""The line element and the assembled structure against closed-form beam results."""
from __future__ import annotations

import numpy as np
import pytest

from dames_core.errors import AnalysisFailure
from dames_core.model import Characteristic, Element, Joint, Model
from dames_core.structure import Structure, element_stiffness

from checks import DEG, NO, solve_static
from models import A, E, I, L, beam_model


def tip(st, sol, n):
    """(rotation, x', y') displacements of the beam's last joint (freedoms 3n-2..3n)."""
    return np.array([sol.X[st.roles.index[3 * n - 2 + k]] for k in range(3)])


@pytest.mark.parametrize("n", [1, 2, 8])
def test_cantilever_tip_deflection_rotation_and_reactions(n):
    P = 1000.0
    st, sol = solve_static(beam_model(n, L, E, A, I), {3 * n: P})
    rot, ux, uy = tip(st, sol, n)
    assert uy == pytest.approx(P * L ** 3 / (3 * E * I), rel=1e-12)
    assert rot == pytest.approx(P * L ** 2 / (2 * E * I), rel=1e-12)
    assert abs(ux) < 1e-15
    R = dict(zip(st.reaction_labels, sol.reactions))
    assert R["R%d (rotation at joint 1)" % (3 * n + 1)] == pytest.approx(-P * L, rel=1e-10)
    assert R["R%d (y' at joint 1)" % (3 * n + 1)] == pytest.approx(-P, rel=1e-10)
    # mid-span deflection of the 2- and 8-element models: P x^2 (3L - x) / (6EI)
    if n > 1:
        x = L / n * (n // 2)
        uy_mid = sol.X[st.roles.index[3 * (n // 2)]]
        assert uy_mid == pytest.approx(P * x ** 2 * (3 * L - x) / (6 * E * I), rel=1e-12)


def test_cantilever_tip_moment():
    Mt = 500.0
    st, sol = solve_static(beam_model(2, L, E, A, I), {4: Mt})
    rot, _, uy = tip(st, sol, 2)
    assert rot == pytest.approx(Mt * L / (E * I), rel=1e-12)
    assert uy == pytest.approx(Mt * L ** 2 / (2 * E * I), rel=1e-12)


def test_axial_bar():
    P = 2e4
    st, sol = solve_static(beam_model(3, L, E, A, I), {8: P})
    assert tip(st, sol, 3)[1] == pytest.approx(P * L / (E * A), rel=1e-12)
    assert np.allclose(sol.natural[:, 0], P, rtol=1e-12)   # tension in every element


def test_shear_equals_end_moments_over_length():
    """The transverse end load is -(M_i + M_t)/L at the terminal end (natural loads)."""
    st, sol = solve_static(beam_model(4, L, E, A, I), {12: 700.0, 10: -90.0, 11: 30.0})
    N, Mi, Mt = sol.natural.T
    ell = L / 4
    assert np.allclose(sol.Pe[:, 5], -(Mi + Mt) / ell, rtol=1e-12)
    assert np.allclose(sol.Pe[:, 2], (Mi + Mt) / ell, rtol=1e-12)
    assert np.allclose(sol.Pe[:, 4], N, rtol=1e-12)
    assert np.allclose(sol.Pe[:, 0], Mi) and np.allclose(sol.Pe[:, 3], Mt)
    assert np.allclose(sol.Pe[:, 5], 700.0, rtol=1e-12)   # the shear is the tip load


def test_element_stiffness_rigid_body_modes_and_symmetry():
    """Ke is symmetric, rank 3, and a rigid motion of the element gives no loads."""
    rng = np.random.default_rng(1)
    n = 20
    Lr, a, gi, gt = rng.uniform(0.5, 3, n), rng.uniform(-4, 4, n), rng.uniform(-4, 4, n), \
        rng.uniform(-4, 4, n)
    Ke, _, _ = element_stiffness(Lr, a, gi, gt, 7e10, rng.uniform(1e-4, 1e-2, n),
                                 rng.uniform(1e-8, 1e-5, n))
    assert np.allclose(Ke, Ke.transpose(0, 2, 1), rtol=1e-13, atol=0)
    for k in range(n):
        assert np.linalg.matrix_rank(Ke[k], tol=1e-9 * np.abs(Ke[k]).max()) == 3
        for w, v in ((0.3, np.array([0.2, -0.7])), (0.0, np.array([1.0, 2.0]))):
            # rigid motion: translation v plus rotation w about the initial end
            ri, rt = np.zeros(2), Lr[k] * np.array([np.cos(a[k]), np.sin(a[k])])
            X = []
            for r, g in ((ri, gi[k]), (rt, gt[k])):
                u = v + w * np.array([-r[1], r[0]])
                X += [w, u @ [np.cos(g), np.sin(g)], u @ [-np.sin(g), np.cos(g)]]
            assert np.abs(Ke[k] @ X).max() <= 1e-9 * np.abs(Ke[k]).max() * np.abs(X).max()


@pytest.mark.parametrize("gamma", [0.0, 30.0, -77.0, 180.0])
def test_rotated_freedom_axes_same_physical_answer(gamma):
    """A cantilever at 30 deg with its freedom axes at gamma: the same global tip motion."""
    P = np.array([300.0, -800.0])          # global tip force
    alc = 30.0
    g = gamma * DEG
    usl = {5: P @ [np.cos(g), np.sin(g)], 6: P @ [-np.sin(g), np.cos(g)]}
    st, sol = solve_static(beam_model(2, L, E, A, I, alc=alc, gamma=gamma), usl)
    rot, ux, uy = tip(st, sol, 2)
    u = ux * np.array([np.cos(g), np.sin(g)]) + uy * np.array([-np.sin(g), np.cos(g)])
    e = np.array([np.cos(alc * DEG), np.sin(alc * DEG)])
    n = np.array([-e[1], e[0]])
    assert u @ e == pytest.approx((P @ e) * L / (E * A), rel=1e-10)
    assert u @ n == pytest.approx((P @ n) * L ** 3 / (3 * E * I), rel=1e-10)
    assert rot == pytest.approx((P @ n) * L ** 2 / (2 * E * I), rel=1e-10)


def test_propped_cantilever_midspan_load():
    """Clamped at joint 1, roller at joint 3, P at midspan: R_B = -5P/16, M_A = -3PL/16."""
    P = -1200.0
    st, sol = solve_static(beam_model(2, L, E, A, I, tip="roller"), {3: P})
    R = dict(zip(st.reaction_labels, sol.reactions))
    assert R["R7 (y' at joint 3)"] == pytest.approx(-5 * P / 16, rel=1e-12)
    assert R["R7 (y' at joint 1)"] == pytest.approx(-11 * P / 16, rel=1e-12)
    assert R["R7 (rotation at joint 1)"] == pytest.approx(-3 * P * L / 16, rel=1e-12)
    # deflection under the load: 7 P L^3 / (768 EI)
    assert sol.X[st.roles.index[3]] == pytest.approx(7 * P * L ** 3 / (768 * E * I), rel=1e-12)


def portal_model(h=3.0, b=4.0, E=2e11, A=1.0, I=1e-5):
    """A portal frame on pins: columns 1 (joint 1 -> 2) and 3 (4 -> 3), beam 2 (2 -> 3).

    Rigid corners: the column and the beam share the corner rotation.  Freedoms:
    base rotations 1 and 8, corner 2: 2 3 4, corner 3: 5 6 7; restrained 9.
    """
    R = 9
    els = [Element(ne=1, cl=h, alc=90.0, nii=1, nti=2, N=(1, R, R, 2, 3, 4), ar=A, ami=I),
           Element(ne=2, cl=b, alc=0.0, nii=2, nti=3, N=(2, 3, 4, 5, 6, 7), ar=A, ami=I),
           Element(ne=3, cl=h, alc=90.0, nii=4, nti=3, N=(8, R, R, 5, 6, 7), ar=A, ami=I)]
    joints = [Joint(jn=1, path=[]), Joint(jn=2, path=[1]), Joint(jn=3, path=[1, 2]),
              Joint(jn=4, path=[1, 2, -3])]
    return Model(char=Characteristic(nel=3, nj=4, el=E), elements=els, joints=joints)


def test_portal_frame_sway():
    """Pinned-base portal, lateral H at a corner: sway H h^2 (2h + b)/(12 EI).

    The closed form neglects the axial strains; here I/(A h^2) ~ 1e-6, so it holds to 2e-5.
    The vertical reactions +-H h/b are statics, exact.
    """
    H, h, b, Ei = 1e4, 3.0, 4.0, 2e11 * 1e-5
    st, sol = solve_static(portal_model(h, b), {3: H})
    sway = sol.X[st.roles.index[3]]
    assert sway == pytest.approx(H * h ** 2 * (2 * h + b) / (12 * Ei), rel=2e-5)
    assert sol.X[st.roles.index[6]] == pytest.approx(sway, rel=2e-5)
    R = dict(zip(st.reaction_labels, sol.reactions))
    assert R["R9 (y' at joint 1)"] == pytest.approx(-H * h / b, rel=1e-10)
    assert R["R9 (y' at joint 4)"] == pytest.approx(H * h / b, rel=1e-10)
    assert R["R9 (x' at joint 1)"] == pytest.approx(-H / 2, rel=2e-5)
    assert R["R9 (x' at joint 1)"] + R["R9 (x' at joint 4)"] == pytest.approx(-H, rel=1e-10)
    # corner moment H h / 2 (element 2's initial moment)
    assert abs(sol.natural[1, 1]) == pytest.approx(H * h / 2, rel=2e-5)


def test_sparse_assembly_matches_closed_form():
    n = 80                                  # 240 active freedoms: the sparse path
    st, sol = solve_static(beam_model(n, L, E, A, I), {3 * n: 50.0, 3 * n - 1: 10.0})
    assert st.sparse
    _, ux, uy = tip(st, sol, n)
    assert uy == pytest.approx(50.0 * L ** 3 / (3 * E * I), rel=1e-9)
    assert ux == pytest.approx(10.0 * L / (E * A), rel=1e-9)


@pytest.mark.parametrize("n", [1, 80, 700])   # dense; sparse + eigh; sparse + inverse iteration
def test_mechanism_names_the_unrestrained_freedoms(n):
    """A beam on a pin alone turns about it: its freedoms are named, not a numpy error."""
    m = beam_model(n, L, E, A, I, base="pinned")
    st = Structure(m)
    P = np.zeros(st.n_active)
    P[st.roles.index[3 * n]] = 1.0
    with pytest.raises(AnalysisFailure) as info:
        st.solve(NO, P, np.zeros(st.n_reactions), t=0.0)
    text = str(info.value)
    assert "not restrained" in text and "mechanism" in text
    moving = set(info.value.details["freedoms"])
    assert {3 * n + 1, 3 * n - 2, 3 * n} <= moving     # base rotation, tip rotation, tip y'
    assert not any(k % 3 == 2 for k in moving)          # axial: held by the pin
    assert len(moving) == 2 * n + 1                     # every rotation and every y'

    assert ("rotation of element 1 at joint 1" in text) if n == 1 else ("more" in text)


def test_freedom_without_stiffness_is_named():
    """A truss bar (I = 0) has no rotational stiffness: its rotation freedom is named."""
    m = beam_model(1, L, E, A, 0.0)
    st = Structure(m)
    with pytest.raises(AnalysisFailure) as info:
        st.solve(NO, np.ones(st.n_active), np.zeros(st.n_reactions))
    assert info.value.details["freedoms"] == [1, 3]
    assert "no stiffness at all" in str(info.value)


def test_sparse_and_dense_paths_agree(monkeypatch):
    import dames_core.structure as structure
    model = portal_model()
    usl = {3: 1e4, 4: -5e4, 7: -5e4, 1: 30.0}
    st_d, sol_d = solve_static(model, usl)
    monkeypatch.setattr(structure, "SPARSE_FROM", 0)
    st_s, sol_s = solve_static(model, usl)
    assert st_s.sparse and not st_d.sparse
    # both to roundoff: EA L^2/(EI) = 1e6 here
    assert np.allclose(sol_s.X, sol_d.X, rtol=1e-8, atol=0)
    assert np.allclose(sol_s.reactions, sol_d.reactions, rtol=1e-8)
