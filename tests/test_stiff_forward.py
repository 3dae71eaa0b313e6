"""The implicit integrators (``integrator = "radau" | "bdf"``) on a stiff spring-damper
against its closed form.

m x'' + c x' + k (x - L0) = 0 with m = 1, k = 1000, c = 1001 has the roots -1 and -1000:
x - L0 = A e^-t + B e^-1000t, a stiffness ratio of 1000 (an explicit method's step is
bound by the fast root long after its part has died out)."""
import numpy as np
import pytest

from dames_core import api
from dames_core.errors import UsageError
from dames_core.integrators import integrate, state_jacobian
from dames_core.model import Element, Joint, PrimaryCoordinate
from models import forward_model

K, C, L0, X0 = 1000.0, 1001.0, 1.0, 1.1


def exact(t):
    """(x, v) of the spring-damper from x = X0 at rest."""
    a = (X0 - L0) / (1.0 - 1e-3)
    b = -a * 1e-3
    return (L0 + a * np.exp(-t) + b * np.exp(-1000.0 * t),
            -a * np.exp(-t) - 1000.0 * b * np.exp(-1000.0 * t))


def spring(t, y):
    # state (x, v, work of the spring-damper force)
    force = -K * (y[0] - L0) - C * y[1]
    return np.array([y[1], force, force * y[1]])


def test_state_jacobian_is_the_exact_jacobian_of_a_linear_state():
    J = state_jacobian(spring, 1)(0.0, np.array([1.05, 0.3, 0.0]))
    exact_J = np.array([[0.0, 1.0, 0.0], [-K, -C, 0.0], [-K * 0.3, -K * 0.05 - 2 * C * 0.3, 0.0]])
    assert np.allclose(J, exact_J, rtol=1e-6, atol=1e-4)


@pytest.mark.parametrize("name", ["radau", "bdf"])
def test_implicit_integrators_follow_the_closed_form(name):
    grid = np.linspace(0.0, 1.0, 11)
    out = list(integrate(spring, grid, [X0, 0.0, 0.0], integrator=name, n=1,
                         rtol=1e-9, atol=1e-11))
    x = np.array([y[0] for _, y in out])
    assert np.abs(x - exact(grid)[0]).max() < 1e-7


def stiff_slider():
    """A point mass of 1 kg on a horizontal element whose length phi1 is the spring's:
    fpc(1) is the spring-damper force (gravity acts across the element)."""
    els = [Element(ne=1, cl=0.0, ivl=1, alc=0.0, ialv=0, nii=1, nti=2)]
    joints = [Joint(jn=1), Joint(jn=2, xma=1.0, path=[1])]
    prim = [PrimaryCoordinate(k=1, ti=X0, tiv=0.0, elements=[1])]
    m = forward_model(els, joints, prim,
                      drive=f"fpc(1)=-{K}*(ti(1)-{L0})-{C}*tiv(1)\nreturn\n")
    m.char.tt, m.char.dt = 1.0, 0.05
    return m


@pytest.mark.parametrize("name, limit", [("radau", 1e-7), ("bdf", 1e-6)])
def test_a_stiff_spring_strut_runs_implicit_to_its_closed_form(name, limit):
    m = stiff_slider()
    res = api.run(m, integrator=name, rtol=1e-6, atol=1e-8)
    t = np.asarray(res.t)
    assert np.abs(res.q[:, 0] - exact(t)[0]).max() < limit
    assert np.abs(res.qd[:, 0] - exact(t)[1]).max() < 100 * limit
    assert res.info["method"] == {"radau": "Radau", "bdf": "BDF"}[name]
    # at the same tolerance the explicit method's steps are bound by the fast root
    explicit = api.run(m, rtol=1e-6, atol=1e-8)
    assert res.info["evaluations"] < explicit.info["evaluations"] / 3


def test_an_unknown_integrator_names_the_implicit_ones():
    with pytest.raises(UsageError, match="radau, bdf"):
        api.run(stiff_slider(), integrator="implicit")
