"""GeneralizedForces (thesis eq. 46) against potential energies and closed forms."""

import numpy as np
import pytest

from dames_core.errors import EvaluationError
from dames_core.freedoms import freedom_roles
from dames_core.geometry import Geometry
from dames_core.inertia import MassModel
from dames_core.io.deck import parse_deck
from dames_core.lang import UserCode
from dames_core.model import VariableMass
from dames_core.virtual_work import GeneralizedForces
from conftest import THESIS_DECKS

DECKS = THESIS_DECKS

# Two bars from the fixed joint 1 (bar 1: length 2, angle phi1; bar 2: length 1.5,
# angle phi2), masses at the knee (joint 2) and the tip (joint 3); a torsion spring
# on phi1 (fpc), a constant moment on bar 2 (usl(5), its rotation at the knee) and a
# constant force of 7 along the tip's x' axis, fixed at 30 deg (usl(7)).
CONSERVATIVE = """\
2 0 2 3 0 0 3 8 9.81 2.0e11 0 2
1 2.0 0 0.0 1 1 2 1 9 9 2 3 4   0 0 0 0 1e-4 1e-8
2 1.5 0 0.0 2 2 3 5 3 4 6 7 8   0 0 30.0 0 1e-4 1e-8
1 0 0 0
2 4.0 0 1 1
3 2.5 0 2 1 2
1 0.3 0 1 1 1
2 -0.4 0 5 1 2
#uscons
ntc=0
nsc=0
return
#end
#usload
usl(5)=3.5
usl(7)=7.0
return
#end
#drive
fpc(1)=-12.0*(ti(1)-0.25)
return
#end
"""


def potential(q):
    """V = weights + spring - moment work - force work, written out independently."""
    a, b, g = 2.0, 1.5, 9.81
    x2, y2 = a * np.cos(q[0]), a * np.sin(q[0])
    x3, y3 = x2 + b * np.cos(q[1]), y2 + b * np.sin(q[1])
    gam = np.radians(30.0)
    return (4.0 * g * y2 + 2.5 * g * y3 + 6.0 * (q[0] - 0.25) ** 2
            - 3.5 * q[1] - 7.0 * (np.cos(gam) * x3 + np.sin(gam) * y3))


def forces_of(model):
    geom = Geometry(model)
    uc = UserCode.from_model(model)
    return GeneralizedForces(model, geom, uc, MassModel(model, geom), freedom_roles(model))


def central_gradient(f, q, h=1e-6):
    return np.array([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(len(q))])


@pytest.mark.parametrize("q", [(0.3, -0.4), (1.2, 2.0), (-2.5, 0.7)])
def test_conservative_loads_are_minus_the_potential_gradient(q):
    gf = forces_of(parse_deck(CONSERVATIVE))
    q = np.array(q)
    C = gf.applied(0.0, q.copy(), np.zeros(2))
    assert np.allclose(C, -central_gradient(potential, q), rtol=0, atol=1e-6)
    parts = gf.load_parts(0.0, q.copy(), np.zeros(2))
    assert parts["drives"][0] == pytest.approx(-12.0 * (q[0] - 0.25))
    assert parts["drives"][1] == 0.0
    assert parts["loads"][1] == pytest.approx(3.5 + 7.0 * 1.5 * np.sin(np.radians(30) - q[1]))


def test_derivative_is_the_jacobian_of_C_conservative():
    gf = forces_of(parse_deck(CONSERVATIVE))
    q = np.array([0.7, -1.1])
    K = gf.derivative(0.0, q, np.zeros(2))
    # -dC/dq is the Hessian of V: symmetric for a conservative load
    H = np.column_stack([(central_gradient(potential, q + 1e-4 * e, 1e-5)
                          - central_gradient(potential, q - 1e-4 * e, 1e-5)) / 2e-4
                         for e in np.eye(2)])
    assert np.allclose(K, K.T, atol=1e-9)
    assert np.allclose(-K, H, atol=1e-4)


def test_example6_load_components_are_the_chapter_V_ones():
    model = parse_deck((DECKS / "ex6-slider-crank-equilibrium.dat").read_text())
    gf = forces_of(model)
    q = np.array([0.4, 5.8, 40.0])
    C = gf.applied(0.0, q.copy(), np.zeros(3))
    a, b, g, m1, m2, k = 18.0, 27.0, 9.81, 5.0, 6.0, 11.4
    # chapter V step (1)(d), with gravity in -y (the weights do negative work going up)
    expected = [-(m1 * g * a / 2 + m2 * g * a) * np.cos(q[0]),
                -m2 * g * b / 2 * np.cos(q[1]), k * (36.0 - q[2])]
    assert np.allclose(C, expected, rtol=1e-13, atol=1e-12)


def test_derivative_matches_differences_with_moving_axes_and_variable_mass():
    """Example 8 set 2: loads on axes that turn with phi5, plus a variable mass."""
    model = parse_deck((DECKS / "ex8b-spine-load-set-2.dat").read_text())
    model.variable_masses.append(VariableMass(mnv=5, im1=2, im2=10, den=0.3))
    model.char.nvm = 1
    model.joints[10].xma = 0.02
    gf = forces_of(model)
    q = np.array(model.initial_coordinates()) + 0.01 * np.arange(15)
    K = gf.derivative(0.0, q.copy(), np.zeros(15))
    h = 1e-6
    num = np.column_stack([(gf.applied(0.0, q + h * e, np.zeros(15))
                            - gf.applied(0.0, q - h * e, np.zeros(15))) / (2 * h)
                           for e in np.eye(15)])
    assert np.abs(K).max() > 50.0
    assert np.allclose(K, num, rtol=0, atol=1e-6 * np.abs(K).max())
    # the work of set 2 in a virtual displacement, from the joints' own displacements:
    # usl(35) = 5 a moment on phi5; 37 (y' at joint 25), 39 (x' at 26), 40 (y' at 26)
    # on axes at 0 deg + phi5 (elements 25, 26)
    dq = np.linspace(-1.0, 1.0, 15)
    geom = Geometry(model)
    dr = (geom.joint_positions(q + h * dq) - geom.joint_positions(q - h * dq)) / (2 * h)
    ex, ey = np.array([np.cos(q[4]), np.sin(q[4])]), np.array([-np.sin(q[4]), np.cos(q[4])])
    work = 5.0 * dq[4] - 5.0 * ey @ dr[24] + 10.0 * ex @ dr[25] - 7.0 * ey @ dr[25]
    C = gf.load_parts(0.0, q.copy(), np.zeros(15))["loads"]
    assert C @ dq == pytest.approx(work, rel=1e-8)


def test_loads_on_unusable_freedoms_are_reported():
    text = CONSERVATIVE.replace("usl(7)=7.0", "usl(12)=1.0")
    with pytest.raises(EvaluationError, match="usl\\(12\\)"):
        forces_of(parse_deck(text)).applied(0.0, np.zeros(2), np.zeros(2))
    text = CONSERVATIVE.replace("usl(7)=7.0", "usl(9)=1.0")
    with pytest.raises(EvaluationError, match="restrained"):
        forces_of(parse_deck(text)).applied(0.0, np.zeros(2), np.zeros(2))
