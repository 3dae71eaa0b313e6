"""The reduced equations of motion: Mq, the inertial force and B against direct formulas."""
import numpy as np
import pytest

from dames_core import api
from dames_core.analyses.common import Setup
from dames_core.analyses.forward import Forward
from dames_core.dynamics import EquationsOfMotion
from dames_core.geometry import Geometry
from dames_core.inertia import MassModel

from assemblies import assembly_of
from models import elastic_chain as chain


RNG = np.random.default_rng(7)


def test_chain_mass_matrix_is_the_closed_form():
    n = 5
    m = RNG.uniform(0.5, 2.0, n)
    model = chain(n, m)
    g = Geometry(model)
    eom = EquationsOfMotion(g, MassModel(model, g), None, None, np.arange(n))
    q = RNG.uniform(-3, 3, n)
    L = g.cl
    tail = np.cumsum(m[::-1])[::-1]                  # sum of the masses beyond link k
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    closed = L[i] * L[j] * np.cos(q[i] - q[j]) * tail[np.maximum(i, j)]
    assert np.allclose(eom.mass_matrix(q), closed, rtol=1e-13, atol=1e-13)


@pytest.fixture(scope="module")
def car():
    model = api.load("examples/ex3-car-rough-road.dames")
    setup = Setup(assembly_of(model), api.options_for(model, {}), kind="forward")
    return Forward(setup)


def test_mass_matrix_and_inertial_force_match_the_joint_jacobians(car):
    """Example 3 has length and angle coordinates and a moment of inertia."""
    g, mm, eom = car.setup.geom, car.masses, car.eom
    q = np.array(car.setup.model.initial_coordinates()) + RNG.normal(0, 0.1, g.M)
    qd, qdd = RNG.normal(0, 1, g.M), RNG.normal(0, 1, g.M)
    dX, dY = g.joint_jacobians(q)
    R = mm.rotation_jacobian()
    m, I = mm.masses(q)
    direct = dX.T @ (m[:, None] * dX) + dY.T @ (m[:, None] * dY) + R.T @ (I[:, None] * R)
    assert np.allclose(eom.mass_matrix(q), direct, rtol=1e-12, atol=1e-9)
    _, _, acc = g.joint_kinematics(q, qd, qdd)
    f = dX.T @ (m * acc[:, 0]) + dY.T @ (m * acc[:, 1]) + R.T @ (I * (R @ qdd))
    assert np.allclose(eom.inertial_force(q, qd, qdd), f, rtol=1e-12, atol=1e-6)
    T, V = eom.energy(q, qd)
    assert T == pytest.approx(0.5 * qd @ direct @ qd, rel=1e-12)
    assert V == pytest.approx(mm.gravity * m @ g.joint_positions(q)[:, 1], rel=1e-12)


@pytest.mark.parametrize("links", [None, 3, 40])
def test_rotation_inertia_is_r_transpose_i_r(car, links):
    """The diagonal formed from SA's entries (lists for few elements, arrays for many)
    equals the dense product it replaces."""
    from bench import chain
    fwd = car if links is None else Forward(
        Setup(assembly_of(chain.chain_model(links)), {}, kind="forward"))
    mm = fwd.masses
    R = mm.rotation_jacobian()
    I = RNG.uniform(0.5, 2.0, R.shape[0])
    assert np.allclose(mm.rotation_inertia(I), R.T @ (I[:, None] * R), rtol=1e-14, atol=0)
    assert np.allclose(fwd.eom._rot, R.T @ (mm.I0[:, None] * R), rtol=1e-14, atol=0)
    if links == 40:
        assert not isinstance(fwd.setup.geom.SA_entries[1], list)


def test_partitioned_state_satisfies_the_constraints_and_b_spans_them(car):
    eom, kin = car.eom, car.kin
    y = np.array([16.0, 16.3])
    q0 = np.array(car.setup.model.initial_coordinates())
    s = eom.evaluate(0.1, y, np.array([0.5, -0.2]), q_guess=q0)
    F, J, Ft = car.setup.system.evaluate(0.1, s.q.copy(), s.qd.copy())
    assert np.abs(F).max() < 1e-10
    assert np.abs(J @ s.qd + Ft).max() < 1e-8                      # velocities consistent
    assert np.abs(J @ s.B).max() < 1e-10                           # B: admissible variations
    assert np.allclose(kin.variation_matrix(0.1, s.q, s.qd, J=J),
                       kin.variation_matrix(0.1, s.q, s.qd), rtol=1e-12, atol=1e-14)
    # d'Alembert in virtual work: the inertial and applied forces balance along B
    C = sum(s.parts.values())
    assert np.abs(s.B.T @ (s.f_in - C)).max() < 1e-6 * np.abs(C).max()
