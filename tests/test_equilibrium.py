"""Static equilibrium position analysis (kd = 3, issue 8) against closed forms and the thesis."""
from pathlib import Path

import numpy as np
import pytest
import sympy

from dames_core import api
from dames_core.analyses.common import Setup
from dames_core.analyses.equilibrium import Equilibrium
from dames_core.errors import AnalysisFailure, Cancelled, EvaluationError
from dames_core.geometry import Geometry
from dames_core.io.deck import parse_deck
from conftest import THESIS_DECKS
from assemblies import assembly_of

DECKS = THESIS_DECKS


def num(x) -> str:
    """A float as deck/code text (repr keeps every digit)."""
    return repr(float(x))


def deck(name):
    return parse_deck((DECKS / f"{name}.dat").read_text())


def equilibrium_of(model, **opts):
    return Equilibrium(Setup(assembly_of(model), api.options_for(model, opts), kind="equilibrium"))


# -- Example 6: the slider crank of chapter V ---------------------------------------------
A, B_, G, M1, M2, K, FREE = 18.0, 27.0, 9.81, 5.0, 6.0, 11.4, 36.0


def ex6_reduced_condition(q):
    """Chapter V's B^T C = 0 for the deck's masses (joints 2 and 4 at the bar midpoints).

    The transcript's reduced form prints (m1 g/2 - m2 g/2); the sum of its own two
    terms gives -(m1 + m2) g / 2 * cos phi1 cos phi2 / sin(phi2 - phi1).
    """
    p1, p2, p3 = q
    return (-(M1 + M2) * G / 2 * np.cos(p1) * np.cos(p2) / np.sin(p2 - p1)
            + K * (FREE - p3))


@pytest.mark.parametrize("mode", ["exact", "thesis"])
def test_example6_reaches_the_thesis_answer(mode):
    res = api.run(deck("ex6-slider-crank-equilibrium"), equilibrium_derivatives=mode)
    q = res.q[-1]
    thesis = np.array([0.510528, 5.95137, 41.2320])
    # the thesis prints six digits: within 1e-5 relative (41.2320 is 5e-5 short)
    assert np.all(np.abs(q - thesis) <= 1e-5 * np.maximum(1.0, np.abs(thesis)))
    assert abs(q[0] - thesis[0]) < 1e-5 and abs(q[1] - thesis[1]) < 1e-5
    # the closed-form conditions: both loop equations and the reduced equilibrium
    assert abs(A * np.cos(q[0]) + B_ * np.cos(q[1]) - q[2]) < 1e-9
    assert abs(A * np.sin(q[0]) + B_ * np.sin(q[1])) < 1e-9
    assert abs(ex6_reduced_condition(q)) < 1e-9
    assert res.info["converged"] and res.info["stable"]
    assert res.info["residual"] < 1e-9 and res.info["iterations"] == res.n - 1
    # potential along the manifold: V(phi3) = (m1+m2) g a/2 sin phi1 + k/2 (phi3 - 36)^2
    assert res.info["eigenvalues"][0] == pytest.approx(ex6_reduced_stiffness(q[2]), rel=1e-6)
    # history: t is the iteration number, |D| falls to round-off, joints follow q
    assert np.array_equal(res.t, np.arange(res.n))
    assert res.extras["residual"][-1] < 1e-9 < res.extras["residual"][0]
    assert np.allclose(res.joint_pos, [Geometry(deck("ex6-slider-crank-equilibrium"))
                                       .joint_positions(qi) for qi in res.q])
    assert np.isnan(res.qd).all()


def ex6_reduced_stiffness(x_value):
    """d2V/dphi3^2 on the manifold, V = (m1 + m2) g a/2 sin phi1 + k/2 (phi3 - 36)^2 with
    cos phi1 = (x^2 + a^2 - b^2) / (2 a x) from the loop (phi1 > 0), by sympy."""
    x = sympy.Symbol("x", positive=True)
    p1 = sympy.acos((x ** 2 + A ** 2 - B_ ** 2) / (2 * A * x))
    V = (M1 + M2) * G * A / 2 * sympy.sin(p1) + K / 2 * (x - FREE) ** 2
    return float(sympy.diff(V, x, 2).subs(x, x_value))


def test_example6_clamp_in_uscons_writes_the_coordinates():
    """#uscons clamps ti(3) at 45 (= a + b, the stretched toggle): a guess of 50 starts
    there, and Newton finds the other root of the closed form, an unstable one."""
    model = deck("ex6-slider-crank-equilibrium")
    model.primaries[0].ti = 50.0
    res = api.run(model, max_iterations=80)
    assert res.q[0, 2] == 45.0
    q = res.q[-1]
    assert abs(ex6_reduced_condition(q)) < 1e-9 and 42.0 < q[2] < 42.5
    assert res.info["eigenvalues"][0] == pytest.approx(ex6_reduced_stiffness(q[2]), rel=1e-6)
    assert res.info["stable"] is False


def test_example6_exact_jacobian_equals_sixth_order_differences():
    eq = equilibrium_of(deck("ex6-slider-crank-equilibrium"))
    pt = eq.point([0.7, 5.9, 38.0])
    assert eq.exact_jacobian(pt) == pytest.approx(eq.thesis_jacobian(pt), rel=1e-8)


def test_line_search_converges_from_a_rough_sketch():
    """Slider sketched at 14 or 16: the full Newton step cannot be assembled (14) or
    wanders for dozens of iterations (16); backtracking on |D| converges in a few."""
    model = deck("ex6-slider-crank-equilibrium")
    model.estimates = [1.0, 5.8]
    model.primaries[0].ti = 14.0
    with pytest.raises(AnalysisFailure, match="line search is off"):
        api.run(model, equilibrium_line_search=False)
    res = api.run(model)
    assert res.n <= 10 and np.any(res.extras["step"][1:] < 1.0)
    assert abs(ex6_reduced_condition(res.q[-1])) < 1e-9       # the root at phi3 = 9.629
    assert res.q[-1, 2] == pytest.approx(9.6287, abs=1e-4) and not res.info["stable"]
    model.primaries[0].ti = 16.0
    res = api.run(model)
    assert res.n <= 10 and np.any(res.extras["step"][1:] < 1.0)
    assert np.abs(res.q[-1] - [0.51052359, 5.95137398, 41.23205187]).max() < 1e-7
    assert res.info["stable"]
    assert api.run(model, equilibrium_line_search=False).n > 30


def test_non_convergence_keeps_the_history():
    """A moment above m g l: the pendulum has no equilibrium at all."""
    model = pendulum(0.0, 0.0, 0.3)
    model.code.usload = "usl(1)=70.0\nreturn\n"    # m g l = 58.86
    with pytest.raises(AnalysisFailure) as info:
        api.run(model, max_iterations=30)
    exc = info.value
    res = exc.partial
    assert res is not None and res.partial and 1 <= res.n <= 31
    assert np.all(res.extras["residual"] > 70.0 - 58.86 - 1e-9)
    assert exc.details["residual"] == pytest.approx(res.extras["residual"][-1])
    assert len(exc.details["residual_history"]) == res.n
    assert not res.info["converged"]


# -- small models with closed-form equilibria ---------------------------------------------
def pendulum(kt, theta0, guess):
    """A bar of length 2 from the pivot at phi1, mass 3 at the tip, torsion spring usl(1)."""
    return parse_deck(f"""\
1 0 1 2 0 0 3 4 9.81 2.0e11 0 1
1 2.0 0 0.0 1 1 2 1 5 5 2 3 4   0 0 0 0 1e-4 1e-8
1 0 0 0
2 3.0 0 1 1
1 {num(guess)} 0 1 1 1
#uscons
ntc=0
nsc=0
return
#end
#usload
usl(1)=-{num(kt)}*(ti(1)-({num(theta0)}))
return
#end
""")


@pytest.mark.parametrize("kt, phi, stable", [(150.0, -0.3, True), (30.0, 1.45, False)])
def test_pendulum_with_torsion_spring(kt, phi, stable):
    """kt (phi - theta0) = -m g l cos phi; the stiffness is kt - m g l sin phi."""
    mgl = 3.0 * 9.81 * 2.0
    theta0 = phi + mgl * np.cos(phi) / kt
    res = api.run(pendulum(kt, theta0, phi + 0.4))
    assert res.q[-1, 0] == pytest.approx(phi, abs=1e-10)
    assert res.info["eigenvalues"][0] == pytest.approx(kt - mgl * np.sin(phi), rel=1e-7)
    assert res.info["stable"] is stable
    assert (not stable) == any("not stable" in w for w in res.warnings)


def two_bar(k1, th1, k2, th2, P, guess):
    """Bars 2 and 1.5 from the pivot; ground spring fpc(1), knee spring as moments on the
    two bars' own knee rotations (usl(2), usl(5)), tip load -P along y (usl(8))."""
    return parse_deck(f"""\
2 0 2 3 0 0 3 8 9.81 2.0e11 0 2
1 2.0 0 0.0 1 1 2 1 9 9 2 3 4   0 0 0 0 1e-4 1e-8
2 1.5 0 0.0 2 2 3 5 3 4 6 7 8   0 0 0 0 1e-4 1e-8
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
1 {num(guess[0])} 0 1 1 1
2 {num(guess[1])} 0 5 1 2
#uscons
ntc=0
nsc=0
return
#end
#usload
usl(2)={num(k2)}*(ti(2)-ti(1)-({num(th2)}))
usl(5)=-usl(2)
usl(8)=-{P!r}
return
#end
#drive
fpc(1)=-{num(k1)}*(ti(1)-({num(th1)}))
return
#end
""")


def test_two_bar_linkage_under_a_tip_load():
    """V = k1/2 (p1-t1)^2 + k2/2 (p2-p1-t2)^2 + P (a sin p1 + b sin p2): the spring
    free angles are chosen so that (0.4, -0.2) is the equilibrium (closed form)."""
    a, b, k1, k2, P = 2.0, 1.5, 80.0, 25.0, 6.0
    p1, p2 = 0.4, -0.2
    th2 = p2 - p1 + P * b * np.cos(p2) / k2
    th1 = p1 + P * (a * np.cos(p1) + b * np.cos(p2)) / k1
    res = api.run(two_bar(k1, th1, k2, th2, P, (1.0, 0.6)))
    assert res.q[-1] == pytest.approx([p1, p2], abs=1e-10)
    hess = np.array([[k1 + k2 - P * a * np.sin(p1), -k2], [-k2, k2 - P * b * np.sin(p2)]])
    assert res.info["eigenvalues"] == pytest.approx(np.linalg.eigvalsh(hess), rel=1e-7)
    assert res.info["stable"] and res.info["asymmetry"] < 1e-8


# -- Examples 7 and 8 ------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["ex7-3r-robot-gravity", "ex8a-spine-load-set-1",
                                  "ex8b-spine-load-set-2"])
def test_thesis_examples_converge_and_close(name):
    model = deck(name)
    res = api.run(model)
    eq = equilibrium_of(model)
    pt = eq.point(res.q[-1])
    assert res.info["converged"]
    assert np.abs(pt.D).max() < 1e-9 and res.info["residual"] < 1e-9
    assert np.abs(eq.geom.loop_residual(res.q[-1])).max() < 1e-9
    assert np.allclose(pt.q, res.q[-1], atol=1e-9)
    # the thesis's Newton with sixth-order differences finds the same point
    thesis = api.run(model, equilibrium_derivatives="thesis")
    assert np.allclose(thesis.q[-1], res.q[-1], atol=1e-8)


def test_example7_stability_is_that_of_the_reduced_potential():
    """Gravity only: -dD/dq_d is the Hessian of V = g sum m_j y_j on the manifold."""
    model = deck("ex7-3r-robot-gravity")
    res = api.run(model)
    eq = equilibrium_of(model)
    q = res.q[-1]
    m = np.array([j.xma for j in model.joints])

    def V(dq):
        pt = eq.moved(eq.point(q), dq)
        return 386.0 * m @ eq.geom.joint_positions(pt.q)[:, 1]

    h, n = 1e-4, 3
    H = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            ei, ej = h * np.eye(n)[i], h * np.eye(n)[j]
            H[i, j] = (V(ei + ej) - V(ei - ej) - V(ej - ei) + V(-ei - ej)) / (4 * h * h)
    assert np.linalg.eigvalsh(H) == pytest.approx(res.info["eigenvalues"], rel=1e-4)
    assert res.info["stable"] is False   # the guesses lead to a saddle, said so


def test_cancel_keeps_the_iterations_done():
    gen = api.iterate(deck("ex6-slider-crank-equilibrium"))
    next(gen), next(gen)
    with pytest.raises(Cancelled) as info:
        gen.throw(Cancelled())
    assert info.value.partial.partial and info.value.partial.n == 2


@pytest.mark.parametrize("name", ["ex6-slider-crank-equilibrium", "ex7-3r-robot-gravity",
                                  "ex8a-spine-load-set-1", "ex8b-spine-load-set-2"])
def test_shipped_examples_are_the_thesis_decks(name):
    shipped = api.load(Path(__file__).parent.parent / "examples" / f"{name}.dames")
    original = deck(name)
    assert shipped.title.startswith("Thesis Example")
    shipped.title = original.title
    # the project adds only its unit system (inch-pound-second where g = 386)
    assert shipped.settings.units == ("IPS" if original.char.gr == 386 else "SI")
    shipped.settings.units = original.settings.units
    assert shipped.to_dict() == original.to_dict()


# Bars 2 and 1.5 from the pivot (phi1, phi2), masses 4 and 2.5 at the knee and the tip,
# a spring on phi1 (fpc), and the tip held on the vertical line x = 2.5 by sc(1).
TIP_ON_A_LINE = """\
2 0 2 3 0 0 3 8 9.81 2.0e11 0 1
1 2.0 0 0.0 1 1 2 1 9 9 2 3 4   0 0 0 0 1e-4 1e-8
2 1.5 0 0.0 2 2 3 5 3 4 6 7 8   0 0 0 0 1e-4 1e-8
1 0 0 0
2 4.0 0 1 1
3 2.5 0 2 1 2
1 0.9 0 1 1 1
-0.6
#uscons
ntc=0
nsc=1
sc(1)=2*cos(ti(1))+1.5*cos(ti(2))-2.5
return
#end
#drive
fpc(1)=-300*(ti(1)-0.7)
return
#end
"""


def test_user_constraint_rows_in_the_exact_jacobian():
    """sc rows enter through lambda (dG/dq v) (acceleration_terms): the exact Jacobian
    equals the sixth-order one, and the stiffness is V'' on the constraint (sympy)."""
    model = parse_deck(TIP_ON_A_LINE)
    eq = equilibrium_of(model)
    pt = eq.point([0.9, -0.6])
    assert np.any(pt.lam != 0.0)
    assert eq.exact_jacobian(pt) == pytest.approx(eq.thesis_jacobian(pt), rel=1e-7)
    res = api.run(model)
    p1, p2 = res.q[-1]
    assert abs(2 * np.cos(p1) + 1.5 * np.cos(p2) - 2.5) < 1e-10
    x = sympy.Symbol("x")
    phi2 = -sympy.acos((2.5 - 2 * sympy.cos(x)) / 1.5)      # the branch of the guess
    V = 9.81 * (4.0 * 2 * sympy.sin(x) + 2.5 * (2 * sympy.sin(x) + 1.5 * sympy.sin(phi2))) \
        + 150 * (x - 0.7) ** 2
    assert float(sympy.diff(V, x).subs(x, p1)) == pytest.approx(0.0, abs=1e-8)
    assert res.info["eigenvalues"][0] == pytest.approx(
        float(sympy.diff(V, x, 2).subs(x, p1)), rel=1e-7)


def test_user_code_errors_keep_their_location_and_the_history():
    """A load on the restrained freedom (5) has nowhere to act: #usload is named."""
    model = pendulum(150.0, 0.1, 0.3)
    model.code.usload = "usl(5)=1.0\nreturn\n"
    with pytest.raises(EvaluationError, match="restrained") as info:
        api.run(model)
    assert info.value.section == "usload" and info.value.partial.n == 0


def test_overflowing_loads_fail_as_an_analysis_failure_with_the_history():
    """A gravity near the float limit: D is finite at the guesses, its Jacobian is not.
    LAPACK's least squares raised a bare LinAlgError on it."""
    m = api.load(DECKS / "ex6-slider-crank-equilibrium.dat")
    m.char.gr = 1.7e308
    with np.errstate(all="ignore"), pytest.raises(AnalysisFailure) as info:
        api.run(m)
    assert "overflowed" in str(info.value) and "iteration 1" in str(info.value)
    assert info.value.partial.partial and info.value.partial.n == 1
