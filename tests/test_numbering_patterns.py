"""The freedom numbering patterns of docs/deck-format.md ("Freedom numbering patterns"),
each a tiny deck, run and checked against a closed form.

The decks are written here as deck text (read with ``parse_deck``); their freedom
numbers follow the section's drawings.  ``element_loads`` are Pe, the loads on each element from
the joints at its freedoms N1..N6 (docs/theory.md, "The element"); a reaction is the load
of the support on the structure.  A quantity that the pattern makes zero is compared with
1e-9 of the load scale.
"""
from __future__ import annotations

import numpy as np
import pytest

import dames_core
from dames_core.assembly import prepare
from dames_core.errors import AnalysisFailure
from dames_core.indeterminacy import degree
from dames_core.io.deck import parse_deck

from checks import assert_results_equilibrium
from conftest import EXAMPLES

G = 9.81
EA_EI = "2e-3 1e-6"          # ar ami of every elastic element (steel-like, E = 2e11)


def deck(numeric: str, usload: str = "", uscons: str = "ntc=0\nnsc=0",
         drive: str = "") -> str:
    """A deck: its numeric part and the three code sections (each closed by return)."""
    return (f"{numeric}\n#uscons\n{uscons}\nreturn\n#end\n#usload\n{usload}\nreturn\n#end\n"
            f"#drive\n{drive}\nreturn\n#end\n")


def run_deck(text: str):
    """(model, Results) of a deck's text."""
    model = parse_deck(text)
    return model, dames_core.run(model)


def reactions(res, row=0) -> dict:
    """The reactions of one output row by their labels."""
    return dict(zip(res.extra_labels["reactions"], res.extras["reactions"][row]))


def cross(r, f) -> float:
    """z component of r x f (the moment of force f at arm r)."""
    return r[0] * f[1] - r[1] * f[0]


def assert_zero(x, scale):
    """|x| (an array or a number) is at most 1e-9 of scale."""
    assert np.abs(x).max() <= 1e-9 * scale, (x, scale)


# -- pins, welds, supports and motors -------------------------------------------------------

def test_pin_between_two_elements_passes_no_moment():
    """A Gerber beam: cantilever 1 (clamped at joint 1, length a), pinned at joint 2 to a
    span of length b (elements 2, 3) on a roller at joint 4; a load P down at mid-span.

    The pin (element 1: N4 N5 N6 = 1 2 3, element 2: N1 N2 N3 = 4 2 3) passes no moment:
    both end moments there are 0; it passes the shear P/2, so the clamp holds P a/2."""
    a, b, P = 2.0, 3.0, 1000.0
    model, res = run_deck(deck(f"""
; nel nl nco nj dt tt kd ntf gr el nvm npc
3 0 0 4 0 0 2 9 {G} 2e11 0 0
; ne cl ivl alc ialv nii nti N1..N6 gic igiv gtc igtv ar ami
1 {a}   0 0 0 1 2  10 10 10  1 2 3  0 0 0 0  {EA_EI}
2 {b/2} 0 0 0 2 3   4  2  3  5 6 7  0 0 0 0  {EA_EI}
3 {b/2} 0 0 0 3 4   5  6  7  8 9 10 0 0 0 0  {EA_EI}
; joints
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
4 0 0 3 1 2 3
""", usload=f"usl(7)={-P}"))
    Pe = res.element_loads[0]
    assert_zero([Pe[0, 3], Pe[1, 0]], P * a)          # the pin's own rotations
    assert Pe[1, 2] == pytest.approx(P / 2, rel=1e-9)   # the shear passes (up on the span)
    assert Pe[0, 5] == pytest.approx(-P / 2, rel=1e-9)
    assert Pe[1, 3] == pytest.approx(P * b / 4, rel=1e-9)   # the span's mid moment
    R = reactions(res)
    assert R["R10 (rotation at joint 1)"] == pytest.approx(P * a / 2, rel=1e-9)
    assert R["R10 (y' at joint 1)"] == pytest.approx(P / 2, rel=1e-9)
    assert R["R10 (y' at joint 4)"] == pytest.approx(P / 2, rel=1e-9)
    assert_zero(R["R10 (x' at joint 1)"], P)
    # the pin kinks: the two rotations at joint 2 differ
    X = dict(zip(res.extra_labels["X"], res.X[0]))
    assert abs(X[1] - X[4]) > 1e-3 * abs(X[1])
    assert_results_equilibrium(model, res, usl_of=lambda i: {7: -P})


def test_weld_passes_the_moment():
    """An L-bracket: column 1 (height h) clamped at joint 1, welded at the corner (joint 2,
    all of 1 2 3 shared) to arm 2 (length a); a load P down at the arm's tip.

    The corner moment is P a on the arm (+, counter-clockwise) and -P a on the column:
    equal and opposite; the clamp holds P up and the moment P a."""
    h, a, P = 3.0, 1.5, 800.0
    model, res = run_deck(deck(f"""
2 0 0 3 0 0 2 6 {G} 2e11 0 0
1 {h} 0 90 0 1 2  7 7 7  1 2 3  0 0 0 0  {EA_EI}
2 {a} 0  0 0 2 3  1 2 3  4 5 6  0 0 0 0  {EA_EI}
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
""", usload=f"usl(6)={-P}"))
    Pe = res.element_loads[0]
    assert Pe[1, 0] == pytest.approx(P * a, rel=1e-9)
    assert Pe[0, 3] == pytest.approx(-P * a, rel=1e-9)
    R = reactions(res)
    assert R["R7 (rotation at joint 1)"] == pytest.approx(P * a, rel=1e-9)
    assert R["R7 (y' at joint 1)"] == pytest.approx(P, rel=1e-9)
    assert_zero(R["R7 (x' at joint 1)"], P)
    assert_results_equilibrium(model, res, usl_of=lambda i: {6: -P})


def test_weld_of_the_shipped_portal_frame():
    """examples/portal-frame.dat, joint 2: column 1 (N4) and beam 2 (N1) share rotation 2,
    no moment is applied there: their end moments are equal and opposite (and not 0)."""
    res = dames_core.run(dames_core.load(EXAMPLES / "portal-frame.dat"))
    Pe = res.element_loads[0]
    assert abs(Pe[0, 3]) > 1e3
    assert_zero(Pe[0, 3] + Pe[1, 0], abs(Pe[0, 3]))
    assert_zero(Pe[1, 3] + Pe[2, 3], abs(Pe[1, 3]))      # joint 3 likewise


def test_ground_pin_reaction_has_no_moment():
    """A simply supported beam of span L: a ground pin at joint 1 (N1 N2 N3 = 1 R R), a
    roller at joint 3 (y' restrained); a load (Fx, Fy) at joint 2, at s from the pin.

    The pin's reactions are forces only (no rotation slot, its end moment 0):
    Rx = -Fx, Ry = -Fy (L - s)/L, and the roller's -Fy s/L."""
    s, L, Fx, Fy = 1.2, 4.0, 300.0, -2000.0
    model, res = run_deck(deck(f"""
2 0 0 3 0 0 2 6 {G} 2e11 0 0
1 {s}     0 0 0 1 2  1 7 7  2 3 4  0 0 0 0  {EA_EI}
2 {L - s} 0 0 0 2 3  2 3 4  5 6 7  0 0 0 0  {EA_EI}
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
""", usload=f"usl(3)={Fx}\nusl(4)={Fy}"))
    R = reactions(res)
    assert sorted(R) == ["R7 (x' at joint 1)", "R7 (y' at joint 1)", "R7 (y' at joint 3)"]
    assert R["R7 (x' at joint 1)"] == pytest.approx(-Fx, rel=1e-9)
    assert R["R7 (y' at joint 1)"] == pytest.approx(-Fy * (L - s) / L, rel=1e-9)
    assert R["R7 (y' at joint 3)"] == pytest.approx(-Fy * s / L, rel=1e-9)
    assert_zero(res.element_loads[0, 0, 0], abs(Fy) * L)
    assert_results_equilibrium(model, res, usl_of=lambda i: {3: Fx, 4: Fy})


def test_clamp_reaction_moment_is_the_load_times_the_arm():
    """A cantilever of length L at 30 degrees clamped at joint 1 (R R R), a global load
    F at its tip: the clamp holds -F and the moment -(r x F), r = L (cos 30, sin 30)."""
    L, F = 2.5, np.array([400.0, -1500.0])
    model, res = run_deck(deck(f"""
1 0 0 2 0 0 2 3 {G} 2e11 0 0
1 {L} 0 30 0 1 2  4 4 4  1 2 3  0 0 0 0  {EA_EI}
1 0 0 0
2 0 0 1 1
""", usload=f"usl(2)={F[0]}\nusl(3)={F[1]}"))
    r = L * np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    R = reactions(res)
    assert R["R4 (rotation at joint 1)"] == pytest.approx(-cross(r, F), rel=1e-9)
    assert R["R4 (x' at joint 1)"] == pytest.approx(-F[0], rel=1e-9)
    assert R["R4 (y' at joint 1)"] == pytest.approx(-F[1], rel=1e-9)
    assert res.element_loads[0, 0, 0] == pytest.approx(-cross(r, F), rel=1e-9)
    assert_results_equilibrium(model, res, usl_of=lambda i: {2: F[0], 3: F[1]})


CRANK = """
; a crank of radius {r} turning with phi1, a mass {m} at its tip (joint 2)
1 0 1 2 {dt} {tt} 1 3 {g} 2e11 0 {npc}
1 {r} 0 0 1 1 2  {N}  1 2 3  0 0 0 0  {ea_ei}
1 0 0 0
2 {m} 0 1 1
"""


def test_motor_reaction_is_the_driving_torque():
    """Inverse dynamics of a crank held at its driven rotation (N1 N2 N3 = R R R) with
    phi1 = 0.3 + 2 t + 4 t^2: the reaction there is the torque T = m r^2 phi'' +
    m g r cos phi, reported as the driving load."""
    r, m = 0.4, 1.5
    model, res = run_deck(deck(
        CRANK.format(r=r, m=m, dt=0.05, tt=0.5, g=G, npc=0, N="4 4 4", ea_ei=EA_EI)
        + "0.3\n", uscons="ntc=1\nnsc=0\ntc(1)=0.3+2*tm+4*tm*tm-ti(1)"))
    phi = 0.3 + 2 * res.t + 4 * res.t ** 2
    T = m * r ** 2 * 8.0 + m * G * r * np.cos(phi)
    assert res.extra_labels["driving_loads"] == ["T at joint 1 (rotation 4, element 1)"]
    assert np.allclose(res.extras["driving_loads"][:, 0], T, rtol=1e-9, atol=0)
    assert np.allclose(res.element_loads[:, 0, 0], T, rtol=1e-9, atol=0)
    assert_results_equilibrium(model, res)


def test_motor_as_the_primary_freedom_in_forward_dynamics():
    """Forward dynamics: the driven rotation is the primary freedom npf (N1 N2 N3 =
    p R R, p = 4) of phi1, its torque fpc(1) = T0: phi'' = (T0 - m g r cos phi)/(m r^2)
    at every step.  (rk4: the equation holds whatever the integrator, and the test does
    not pay the compiled integrator's start-up.)"""
    r, m, T0, phi0 = 0.4, 1.5, 9.0, 0.3
    model = parse_deck(deck(
        CRANK.format(r=r, m=m, dt=0.01, tt=0.05, g=G, npc=1, N="4 5 5", ea_ei=EA_EI)
        + f"1 {phi0} 0 4 1 1\n", drive=f"fpc(1)={T0}"))
    res = dames_core.run(model, integrator="rk4")
    assert res.kind == "forward" and res.q[0, 0] == phi0 and res.q[-1, 0] != phi0
    assert np.allclose(res.qdd[:, 0], (T0 - m * G * r * np.cos(res.q[:, 0])) / (m * r ** 2),
                       rtol=1e-9, atol=0)


def test_motor_left_active_is_a_mechanism():
    """The same crank in inverse dynamics with its rotation left active (4 5 5, no
    primary): the run names the rotation to restrain (docs/errors.md, RUN-MECHANISM)."""
    model = parse_deck(deck(
        CRANK.format(r=0.4, m=1.5, dt=0.05, tt=0.5, g=G, npc=0, N="4 5 5", ea_ei=EA_EI)
        + "0.3\n", uscons="ntc=1\nnsc=0\ntc(1)=0.3+2*tm-ti(1)"))
    with pytest.raises(AnalysisFailure) as err:
        dames_core.run(model)
    assert "the structure is a mechanism" in str(err.value)
    assert "restrain 4 (rotation of element 1 at joint 1)" in str(err.value)


# -- sliders ------------------------------------------------------------------------------

def slider_crank(m3: float, beta: float = 30.0) -> str:
    """An offset-free slider-crank with the block on a ground line at beta degrees.

    Crank 1 (r = 0.1, phi1 = 1 + 5 t + 3 t^2, motor R R R at joint 1), rod 2 (0.3, phi2)
    pinned at joint 2 (1 2 3 / 4 2 3), the block at joint 3 at phi3 along the line
    (virtual element 3); the rod's block end: N4 N5 N6 = 5 6 R on axes at gtc = beta
    (x' along the line own, y' restrained, rotation own); mass m3 on the block."""
    return deck(f"""
3 1 3 3 0.05 0.3 1 6 {G} 2e11 0 0
1 0.1 0 0 1 1 2  7 7 7  1 2 3  0 0 0 0  {EA_EI}
2 0.3 0 0 2 2 3  4 2 3  5 6 7  0 0 {beta} 0  {EA_EI}
3 0.0 3 {beta} 0 1 3  0 0 0 0 0 0  0 0 0 0  0 0
1 3 1 2 -3
1 0 0 0
2 0 0 1 1
3 {m3} 0 2 1 2
1.0 0.37 0.38
""", uscons="ntc=1\nnsc=0\ntc(1)=1+5*tm+3*tm*tm-ti(1)")


@pytest.mark.parametrize("m3", [0.0, 1.5])
def test_ground_slider_passes_no_force_along_its_line(m3):
    """The rod's load along the line at the block (its N5) is the block's d'Alembert
    force and weight along the line, -m3 (a + g y).e (0 without a block mass); its
    moment there (N4) is 0 (a pin on the block).  The motor's torque does the power of
    the block's loads: T phi1' = m3 (a + g y).v."""
    model, res = run_deck(slider_crank(m3))
    e = np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    a, v = res.joint_acc[:, 2], res.joint_vel[:, 2]
    assert np.allclose(v @ [-e[1], e[0]], 0, atol=1e-12)    # the block stays on its line
    Pe = res.element_loads
    scale = 1.0 + m3 * np.abs(a).max()
    assert_zero(Pe[:, 1, 4] + m3 * (a + [0, G]) @ e, scale)
    assert_zero(Pe[:, 1, 3], scale * 0.3)
    T = res.extras["driving_loads"][:, 0]
    assert_zero(T * res.qd[:, 0] - m3 * np.einsum("ij,ij->i", a + [0, G], v),
                scale * np.abs(v).max())
    if m3 == 0.0:
        assert_zero(T, 1.0)         # nothing to drive, nothing to balance
    else:
        assert_results_equilibrium(model, res)


def test_slider_on_a_moving_link_passes_only_the_normal_force():
    """examples/inverted-slider-crank.dat, the block at joint 2 on the slot of link 3-4:
    the axes there turn with phi2.  Along the slot (freedom 5, the link's own) the link's
    two elements' loads sum to 0; the crank's own x' (freedom 2) carries the block's
    load along the slot, -m (a + g y).e(phi2), m = 0.5; the crank's rotation at the block
    (freedom 1, its own) no moment."""
    model = dames_core.load(EXAMPLES / "inverted-slider-crank.dat")
    model.char.tt = 0.1
    res = dames_core.run(model)
    Pe = res.element_loads
    e2 = np.stack([np.cos(res.q[:, 1]), np.sin(res.q[:, 1])], axis=1)
    load = -0.5 * np.einsum("ij,ij->i", res.joint_acc[:, 1] + [0, G], e2)
    scale = np.abs(Pe).max()
    assert np.abs(load).max() > 1e-3 * scale
    assert_zero(Pe[:, 2, 4] + Pe[:, 3, 1], scale)          # the link, along the slot
    assert_zero(Pe[:, 0, 4] - load, scale)                 # the crank, along the slot
    assert_zero(Pe[:, 0, 3], scale)
    # the normal force does pass: the link carries it
    assert np.abs(Pe[:, 2, 5] + Pe[:, 3, 2]).max() > 1e-3 * scale


def test_mass_on_a_slider_loads_the_first_element_end_at_its_joint():
    """The block's mass goes to the axes of the first non-virtual element end at its
    joint (element order): with the elements of examples/inverted-slider-crank.dat listed
    link first (element 3's terminal end first at joint 2), the link, not the crank,
    takes the block's load along the slot, and the motor's torque changes."""
    model = dames_core.load(EXAMPLES / "inverted-slider-crank.dat")
    model.char.tt = 0.1
    crank_first = dames_core.run(model)
    model.elements = model.elements[1:] + model.elements[:1]      # 2, 3, 4, 5, 6, 1
    link_first = dames_core.run(model)
    assert link_first.element_numbers == [2, 3, 4, 5, 6, 1]
    Pe = link_first.element_loads          # rows in the listed order: element 1 last
    block = crank_first.element_loads[:, 0, 4]     # the block's load along the slot
    scale = np.abs(Pe).max()
    assert_zero(Pe[:, 5, 4], scale)                          # the crank: none along it
    assert_zero(Pe[:, 1, 4] + Pe[:, 2, 1] - block, scale)    # the link: all of it
    T1, T2 = (r.extras["driving_loads"][:, 0] for r in (crank_first, link_first))
    assert np.abs(T1 - T2).max() > 0.1 * np.abs(T1).max()


# -- plates -------------------------------------------------------------------------------

#: the star plate's geometry: column height, A-B length and angle, A-C length and angle
H, LB, AB, LC, AC = 2.0, 1.0, 20.0, 0.8, 110.0
FB, FC = np.array([150.0, -600.0]), np.array([-250.0, 90.0])    # the loads at B and C
PLATE_USL = {5: FB[0], 6: FB[1], 8: FC[0], 9: FC[1]}
PLATE_USLOAD = "\n".join(f"usl({i})={v}" for i, v in PLATE_USL.items())


def star_plate() -> str:
    """A plate of two elements A-B (2) and A-C (3) welded at A (1 2 3 shared), held at
    A by column 1 clamped at O; loads FB at B, FC at C (global axes)."""
    return deck(f"""
3 0 0 4 0 0 2 9 {G} 2e11 0 0
1 {H}  0 90   0 1 2  10 10 10  1 2 3  0 0 0 0  {EA_EI}
2 {LB} 0 {AB} 0 2 3   1  2  3  4 5 6  0 0 0 0  {EA_EI}
3 {LC} 0 {AC} 0 2 4   1  2  3  7 8 9  0 0 0 0  {EA_EI}
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
4 0 0 2 1 3
""", usload=PLATE_USLOAD)


def unit(deg: float) -> np.ndarray:
    return np.array([np.cos(np.radians(deg)), np.sin(np.radians(deg))])


def redundants(text: str) -> int:
    """The degree of static indeterminacy of a deck's structure at its start."""
    problems, asm = prepare(parse_deck(text))
    assert asm is not None, [str(p) for p in problems]
    return degree(asm.structure(), asm.start_position()).redundants


def test_plate_star_carries_the_loads_at_b_and_c_to_a():
    """Each plate element of the star takes its own load to A; the column receives their
    sum and the moment sum about A, and the clamp holds the load and its moment about
    O.  The star is statically determinate."""
    model, res = run_deck(star_plate())
    rA = np.array([0.0, H])
    rB, rC = rA + LB * unit(AB), rA + LC * unit(AC)
    Pe = res.element_loads[0]
    scale = np.abs(np.r_[FB, FC]).sum() * H
    for k, (r, F) in ((1, (rB, FB)), (2, (rC, FC))):
        assert_zero(Pe[k, 1:3] + F, scale)                      # at A: the load back
        assert_zero(Pe[k, 0] + cross(r - rA, F), scale)         # and its moment
    assert_zero(Pe[0, 4:6] - (FB + FC), scale)
    assert_zero(Pe[0, 3] - cross(rB - rA, FB) - cross(rC - rA, FC), scale)
    R = reactions(res)
    assert R["R10 (rotation at joint 1)"] == pytest.approx(
        -cross(rB, FB) - cross(rC, FC), rel=1e-9)
    assert [R["R10 (x' at joint 1)"], R["R10 (y' at joint 1)"]] == pytest.approx(
        -(FB + FC), rel=1e-9)
    assert redundants(star_plate()) == 0
    assert_results_equilibrium(model, res, usl_of=lambda i: PLATE_USL)


def triangle_plate(ami_bc: float) -> str:
    """An equilateral plate A-B (2), B-C (3), C-A (4) of side 1 welded at every corner,
    held at A by column 1 (height H, clamped at O); loads FB at B, FC at C; ami_bc the
    second moment of side B-C."""
    return deck(f"""
4 0 0 4 0 0 2 9 {G} 2e11 0 0
1 {H} 0  90 0 1 2  10 10 10  1 2 3  0 0 0 0  {EA_EI}
2 1.0 0   0 0 2 3   1  2  3  4 5 6  0 0 0 0  {EA_EI}
3 1.0 0 120 0 3 4   4  5  6  7 8 9  0 0 0 0  2e-3 {ami_bc}
4 1.0 0 240 0 4 2   7  8  9  1 2 3  0 0 0 0  {EA_EI}
1 0 0 0
2 0 0 1 1
3 0 0 2 1 2
4 0 0 3 1 2 3
""", usload=PLATE_USLOAD)


def test_closed_triangle_plate_is_three_times_indeterminate():
    """The closed triangle welded at every corner: 3 redundants.  The column still
    receives the load sum and its moment about A, but how the plate's elements share
    the loads depends on their EI."""
    assert redundants(triangle_plate(1e-6)) == 3
    rA = np.array([0.0, H])
    rB, rC = rA + unit(0.0), rA + unit(60.0)
    scale = np.abs(np.r_[FB, FC]).sum() * H
    Pe = {}
    for ami in (1e-6, 1e-5):
        _, res = run_deck(triangle_plate(ami))
        Pe[ami] = res.element_loads[0]
        assert_zero(Pe[ami][0, 4:6] - (FB + FC), scale)
        assert_zero(Pe[ami][0, 3] - cross(rB - rA, FB) - cross(rC - rA, FC), scale)
    assert np.abs(Pe[1e-6][1:] - Pe[1e-5][1:]).max() > 1e-3 * scale
