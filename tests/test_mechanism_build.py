"""Mechanism files against closed forms and independent solutions (issue 22, "Tests"):
the Freudenstein four-bar and its coupler plate's point, a slider-crank's driving torque
against the energy balance, a double pendulum against its own Lagrange integration, a
cantilever's tip deflection and rotation, a spring holding a bar at the energy minimum,
a driven block's force against m a + statics; and the derived structure (loops, degrees
of freedom, names), the independence of a rigid mechanism's loads from the rigid
stiffness, and the project and deck round trips.

Each mechanism is written inline as a mechanism file's text, with its points drawn
exactly (``repr`` of the floats), so each comparison is with the drawing itself."""
from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

import dames_core
from dames_core.cli import main
from dames_core.mechanism import parse_mechanism

#: the module (the package's ``build`` is the function of that name)
build_module = importlib.import_module("dames_core.mechanism.build")


def xy(p) -> str:
    return f"[{float(p[0])!r}, {float(p[1])!r}]"


def run(text: str, **options):
    model = parse_mechanism(text)
    return model, dames_core.run(model, **options)


def column(results, name: str) -> np.ndarray:
    return results.q[:, results.coordinate_names.index(name)]


def point(results, name: str) -> np.ndarray:
    return results.joint_pos[:, results.joint_names.index(name)]


def unwrap_to(angle, reference):
    """``angle`` plus the whole turns that bring it nearest ``reference``."""
    return angle + 2 * np.pi * np.round((reference - angle) / (2 * np.pi))


# -- the Freudenstein four-bar, and its coupler plate's third point ---------------------------

A_, B_, C_, D_ = 0.1, 0.35, 0.3, 0.4           # crank, coupler, rocker, ground lengths
TH0 = 0.5                                      # the crank as drawn


def fourbar_points():
    A = (0.0, 0.0)
    D = (D_, 0.0)
    B = (A_ * math.cos(TH0), A_ * math.sin(TH0))
    th4 = freudenstein(np.array([TH0]), +1)[0]
    C = (D_ + C_ * math.cos(th4), C_ * math.sin(th4))
    P = (B[0] + 0.05, B[1] + 0.2)              # off the line BC: a plate
    return A, B, C, D, P


def freudenstein(th2, branch):
    """The rocker's angle (of the line D->C) for the crank angles th2: K1 cos th4 -
    K2 cos th2 + K3 = cos(th2 - th4), solved by tan(th4/2); ``branch`` picks the root."""
    a, b, c, d = A_, B_, C_, D_
    K1, K2, K3 = d / a, d / c, (a * a - b * b + c * c + d * d) / (2 * a * c)
    A = np.cos(th2) - K1 - K2 * np.cos(th2) + K3
    B = -2 * np.sin(th2)
    C = K1 - (K2 + 1) * np.cos(th2) + K3
    return 2 * np.arctan2(-B + branch * np.sqrt(B * B - 4 * A * C), 2 * A)


def fourbar_text(kind="kinematic", extra=""):
    A, B, C, D, P = fourbar_points()
    return f"""
title = "Freudenstein four-bar"
[analysis]
kind = "{kind}"
dt = 0.01
duration = 1.0
[points]
A = {xy(A)}
B = {xy(B)}
C = {xy(C)}
D = {xy(D)}
P = {xy(P)}
[ground]
pins = ["A", "D"]
[links.crank]
points = ["A", "B"]
[links.coupler]
points = ["B", "C", "P"]
[links.rocker]
points = ["D", "C"]
{extra}
[[drivers]]
from = "A"
to = "B"
angle = "{TH0!r} + 2*pi*tm"
"""


def test_fourbar_rocker_angle_follows_freudenstein_over_a_turn():
    model, r = run(fourbar_text())
    th2 = TH0 + 2 * np.pi * r.t
    assert r.n == 101
    assert np.isnan(r.joint_deflection).all()       # a kinematic run has no structure
    np.testing.assert_allclose(column(r, "crank.angle"), th2, atol=1e-12)
    # the branch of the drawing: the root that gives C as drawn at t = 0
    expected = freudenstein(th2, +1)
    got = column(r, "rocker.angle")
    np.testing.assert_allclose(unwrap_to(got, expected), expected, atol=1e-9)
    # and C itself on the rocker's circle at that angle
    C = point(r, "C")
    np.testing.assert_allclose(C[:, 0], D_ + C_ * np.cos(expected), atol=1e-9)
    np.testing.assert_allclose(C[:, 1], C_ * np.sin(expected), atol=1e-9)


def test_fourbar_plate_point_keeps_its_drawn_place_on_the_coupler():
    A, B, C, D, P = fourbar_points()
    model, r = run(fourbar_text())
    Bt, Ct, Pt = point(r, "B"), point(r, "C"), point(r, "P")
    # the coupler's turn from the drawing, from B and C alone
    turn = (np.arctan2(Ct[:, 1] - Bt[:, 1], Ct[:, 0] - Bt[:, 0])
            - math.atan2(C[1] - B[1], C[0] - B[0]))
    off = np.array(P) - np.array(B)
    expected = Bt + np.stack([np.cos(turn) * off[0] - np.sin(turn) * off[1],
                              np.sin(turn) * off[0] + np.cos(turn) * off[1]], axis=1)
    np.testing.assert_allclose(Pt, expected, atol=1e-9)
    # the path is a closed curve over the turn, not a circle about B (the plate moves)
    np.testing.assert_allclose(Pt[-1], Pt[0], atol=1e-9)
    assert np.ptp(np.hypot(*(Pt - np.array(A)).T)) > 0.05


def test_fourbar_structure_names_and_counts():
    model = parse_mechanism(fourbar_text())
    mech = model.mechanism
    assert mech.dof == 1
    assert mech.explanation == "3 links, 4 pins, 0 sliders: 3*3 - 2*4 - 0 = 1"
    assert mech.joint_names == ("A", "B", "C", "D", "P")
    assert mech.coordinate_names == ("crank.angle", "coupler.angle", "rocker.angle")
    c = model.char
    assert c.nl == c.nel - c.nj + 1 == 1
    assert c.nco == 3 and c.nj == 5
    # the drawn angles are the estimates: no angle guesses in the file
    A, B, C, D, P = fourbar_points()
    np.testing.assert_allclose(model.estimates[1:], [math.atan2(C[1] - B[1], C[0] - B[0]),
                                                    math.atan2(C[1] - D[1], C[0] - D[0])],
                               atol=1e-12)


# -- slider-crank: the driving torque of masses, inertias and gravity ---------------------------

R_, L_, E_, W_ = 0.1, 0.38, 0.02, 2 * math.pi   # crank, rod, slider offset, crank speed
M1, M2, M3, I1, I2 = 1.0, 2.0, 3.0, 0.01, 0.02
G = 9.81


def slider_crank_text(extra_analysis=""):
    th = 0.5
    B = (R_ * math.cos(th), R_ * math.sin(th))
    C = (B[0] + math.sqrt(L_ ** 2 - (E_ - B[1]) ** 2), E_)
    com1 = (0.5 * B[0] - 0.01 * B[1], 0.5 * B[1] + 0.01 * B[0])   # off the crank's line
    com2 = (0.3 * B[0] + 0.7 * C[0], 0.3 * B[1] + 0.7 * C[1])
    return f"""
title = "slider-crank inverse"
gravity = {G!r}
[analysis]
kind = "inverse"
dt = 0.02
duration = 1.0
{extra_analysis}
[points]
A = [0.0, 0.0]
B = {xy(B)}
C = {xy(C)}
[ground]
pins = ["A"]
[links.crank]
points = ["A", "B"]
mass = {M1!r}
com = {xy(com1)}
inertia = {I1!r}
[links.rod]
points = ["B", "C"]
mass = {M2!r}
com = {xy(com2)}
inertia = {I2!r}
[[sliders]]
point = "C"
on = "ground"
angle = 0.0
mass = {M3!r}
[[drivers]]
from = "A"
to = "B"
angle = "0.5 + {W_!r}*tm"
"""


def slider_crank_torque(t):
    """T = dE/dt / omega: the energy balance of the rigid slider-crank (no other loads),
    with positions from the drawing by sympy and their time derivatives exact."""
    tm = sp.symbols("t")
    th = 0.5 + W_ * tm
    Bx, By = R_ * sp.cos(th), R_ * sp.sin(th)
    Cx = Bx + sp.sqrt(L_ ** 2 - (E_ - By) ** 2)
    phi = sp.atan2(E_ - By, Cx - Bx)                      # the rod's direction
    # centres of mass as fractions of the drawing (crank: 0.5 along, 0.01 across)
    g1x = 0.5 * Bx - 0.01 * By
    g1y = 0.5 * By + 0.01 * Bx
    g2x, g2y = 0.3 * Bx + 0.7 * Cx, 0.3 * By + 0.7 * E_
    d = lambda f: sp.diff(f, tm)                          # noqa: E731
    kinetic = (M1 * (d(g1x) ** 2 + d(g1y) ** 2) + I1 * d(th) ** 2
               + M2 * (d(g2x) ** 2 + d(g2y) ** 2) + I2 * d(phi) ** 2 + M3 * d(Cx) ** 2) / 2
    potential = G * (M1 * g1y + M2 * g2y + M3 * E_)
    torque = sp.lambdify(tm, d(kinetic + potential) / W_, "numpy")
    return np.array([float(torque(x)) for x in t])


def test_slider_crank_driving_torque_is_the_energy_balance():
    model, r = run(slider_crank_text())
    assert r.extra_labels["driver_loads"] == ["crank torque"]
    T = r.extras["driver_loads"][:, 0]
    expected = slider_crank_torque(r.t)
    scale = np.abs(expected).max()
    assert scale > 1.0                  # the inertias and gravity matter here
    np.testing.assert_allclose(T, expected, rtol=0, atol=1e-9 * scale)


def test_rigid_mechanism_loads_do_not_depend_on_the_rigid_stiffness(monkeypatch):
    model, r = run(slider_crank_text())
    monkeypatch.setattr(build_module, "RIGID_EA", build_module.RIGID_EA * 100)
    stiffer = parse_mechanism(slider_crank_text())
    assert stiffer.elements[0].ar == pytest.approx(100 * model.elements[0].ar)
    r2 = dames_core.run(stiffer)
    T, T2 = r.extras["driver_loads"][:, 0], r2.extras["driver_loads"][:, 0]
    np.testing.assert_allclose(T2, T, rtol=0, atol=1e-9 * np.abs(T).max())


def test_slider_crank_structure_names_and_counts():
    model = parse_mechanism(slider_crank_text())
    mech = model.mechanism
    assert mech.dof == 1
    assert mech.joint_names == ("A", "B", "C", "crank.com", "rod.com", "C.slot")
    assert mech.coordinate_names == ("crank.angle", "rod.angle", "C.travel")
    c = model.char
    assert c.nl == c.nel - c.nj + 1 == 1
    # the masses where they are: the centres of mass and the slider's block
    mass = {mech.joint_names[j.jn - 1]: (j.xma, j.xmoi) for j in model.joints if j.xma}
    assert mass == {"crank.com": (M1, I1), "rod.com": (M2, I2), "C": (M3, 0.0)}


# -- the double pendulum, free: an independent Lagrange integration --------------------------------

P_L1, P_C1, P_C2, P_M1, P_M2, P_I1, P_I2 = 1.0, 0.4, 0.3, 1.5, 0.8, 0.05, 0.02
P_T1, P_T2 = -0.5, 0.3                   # drawn angles, released at rest


def test_double_pendulum_matches_its_lagrange_integration():
    A = (P_L1 * math.cos(P_T1), P_L1 * math.sin(P_T1))
    B = (A[0] + 0.6 * math.cos(P_T2), A[1] + 0.6 * math.sin(P_T2))
    g1 = (P_C1 * math.cos(P_T1), P_C1 * math.sin(P_T1))
    g2 = (A[0] + P_C2 * math.cos(P_T2), A[1] + P_C2 * math.sin(P_T2))
    text = f"""
gravity = {G!r}
[analysis]
kind = "forward"
dt = 0.05
duration = 1.0
rtol = 1e-10
atol = 1e-12
[points]
O = [0.0, 0.0]
A = {xy(A)}
B = {xy(B)}
[ground]
pins = ["O"]
[links.upper]
points = ["O", "A"]
mass = {P_M1!r}
com = {xy(g1)}
inertia = {P_I1!r}
[links.lower]
points = ["A", "B"]
mass = {P_M2!r}
com = {xy(g2)}
inertia = {P_I2!r}
"""
    model, r = run(text)
    assert model.mechanism.dof == 2 and model.char.npc == 2
    assert "driver_loads" not in r.extras          # no [[drivers]]: nothing to report

    def rhs(t, s):
        t1, t2, w1, w2 = s
        c, sn = math.cos(t1 - t2), math.sin(t1 - t2)
        M = np.array([[P_M1 * P_C1 ** 2 + P_I1 + P_M2 * P_L1 ** 2, P_M2 * P_L1 * P_C2 * c],
                      [P_M2 * P_L1 * P_C2 * c, P_M2 * P_C2 ** 2 + P_I2]])
        f = np.array([-P_M2 * P_L1 * P_C2 * sn * w2 ** 2
                      - (P_M1 * P_C1 + P_M2 * P_L1) * G * math.cos(t1),
                      P_M2 * P_L1 * P_C2 * sn * w1 ** 2 - P_M2 * P_C2 * G * math.cos(t2)])
        return [w1, w2, *np.linalg.solve(M, f)]

    sol = solve_ivp(rhs, (0, 1.0), [P_T1, P_T2, 0, 0], t_eval=r.t, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    np.testing.assert_allclose(column(r, "upper.angle"), sol.y[0], atol=1e-9)
    np.testing.assert_allclose(column(r, "lower.angle"), sol.y[1], atol=1e-9)
    assert np.ptp(sol.y[0]) > 0.5              # it swings


# -- the cantilever: tip deflection and rotation ------------------------------------------------------

def test_cantilever_tip_deflection_and_rotation():
    L, EA, EI, Fx, Fy = 2.0, 1e9, 1e5, 3000.0, -1000.0
    text = f"""
[analysis]
kind = "static"
[points]
A = [0.0, 0.0]
B = [{L!r}, 0.0]
[ground]
clamps = ["A"]
[links.beam]
points = ["A", "B"]
EA = {EA!r}
EI = {EI!r}
[[loads]]
point = "B"
force = [{Fx!r}, {Fy!r}]
"""
    model, r = run(text)
    assert model.mechanism.dof == 0 and model.mechanism.coordinate_names == ()
    tip = r.joint_deflection[0, r.joint_names.index("B")]
    np.testing.assert_allclose(tip, [Fx * L / EA, Fy * L ** 3 / (3 * EI)], rtol=1e-9)
    np.testing.assert_allclose(r.joint_deflection[0, r.joint_names.index("A")], [0, 0],
                               atol=1e-15)
    # the tip rotation: the element's rotation freedom at B
    rotation = r.X[0, model.elements[0].N[3] - 1]
    assert rotation == pytest.approx(Fy * L ** 2 / (2 * EI), rel=1e-9)
    # the element loads: at the clamp the moment P L, the shear P and the tension Fx
    Pe = r.element_loads[0, 0]
    assert Pe[0] == pytest.approx(-Fy * L, rel=1e-9)
    assert Pe[2] == pytest.approx(-Fy, rel=1e-9)
    assert Pe[5] == pytest.approx(Fy, rel=1e-9)
    assert abs(Pe[3]) < 1e-9 * abs(Fy * L)


# -- a spring holding a bar against gravity: the energy minimum ---------------------------------------

def test_spring_holds_bar_at_the_energy_minimum():
    m, k, l0, L = 2.0, 100.0, 0.5, 1.0
    text = f"""
gravity = {G!r}
[analysis]
kind = "equilibrium"
[points]
O = [0.0, 0.0]
A = [{L!r}, 0.0]
S = [0.0, 1.0]
[ground]
pins = ["O", "S"]
[links.bar]
points = ["O", "A"]
mass = {m!r}
[[springs]]
between = ["A", "S"]
k = {k!r}
length = {l0!r}
"""
    model, r = run(text)
    assert r.kind == "equilibrium"

    def energy(th):
        stretch = math.hypot(L * math.cos(th), L * math.sin(th) - 1.0) - l0
        return m * G * (L / 2) * math.sin(th) + k * stretch ** 2 / 2

    best = minimize_scalar(energy, bounds=(-1.0, 1.5), method="bounded",
                           options=dict(xatol=1e-12))
    got = column(r, "bar.angle")[-1]
    assert got == pytest.approx(best.x, abs=1e-7)
    assert 0.1 < got < 1.2                      # lifted by the spring, well off the drawing
    h = 1e-6
    assert abs(energy(got + h) - energy(got - h)) / (2 * h) < 1e-6


# -- a driven block on a ground slider: its force is m a + the statics --------------------------------

def test_driven_block_force_is_mass_times_acceleration_plus_statics():
    alpha, m_block, m_rod, amp, w = 30.0, 3.0, 1.0, 0.05, 2 * math.pi
    a = math.radians(alpha)
    C = (0.2, 0.1)
    E = (C[0] + 0.3 * math.cos(a), C[1] + 0.3 * math.sin(a))
    text = f"""
gravity = {G!r}
[analysis]
kind = "inverse"
dt = 0.05
duration = 1.0
[points]
C = {xy(C)}
E = {xy(E)}
[links.block]
points = ["C", "E"]
mass = {m_rod!r}
[[sliders]]
point = "C"
on = "ground"
angle = {alpha!r}
mass = {m_block!r}
[[sliders]]
point = "E"
on = "ground"
angle = {alpha!r}
[[drivers]]
slider = "C"
position = "{amp!r}*sin({w!r}*tm)"
"""
    model, r = run(text)
    assert model.mechanism.dof == 1
    assert r.extra_labels["driver_loads"] == ["C force"]
    travel = column(r, "C.travel")
    np.testing.assert_allclose(travel, amp * np.sin(w * r.t), atol=1e-12)
    acc = -amp * w * w * np.sin(w * r.t)
    expected = (m_block + m_rod) * (acc + G * math.sin(a))
    np.testing.assert_allclose(r.extras["driver_loads"][:, 0], expected, rtol=0,
                               atol=1e-6 * np.abs(expected).max())


# -- the model as a project and as a deck --------------------------------------------------------------

def records(model):
    return (model.char, model.elements, model.loops, model.joints, model.primaries,
            model.estimates, model.code)


@pytest.mark.parametrize("text", [slider_crank_text(), fourbar_text()],
                         ids=["slider-crank", "four-bar"])
def test_project_rebuilds_the_same_records_and_the_deck_runs_the_same(tmp_path, text):
    model = parse_mechanism(text)
    project = tmp_path / "m.dames"
    dames_core.save(model, project)
    back = dames_core.load(project)
    assert back.mechanism is not None
    assert back.mechanism.data == model.mechanism.data
    assert records(back) == records(model)
    assert back.mechanism.joint_names == model.mechanism.joint_names
    r = dames_core.run(model)
    source, deck = tmp_path / "m.toml", tmp_path / "m.dat"
    source.write_text(text)
    assert main(["convert", str(source), str(deck)]) == 0
    derived = dames_core.load(deck)
    assert derived.mechanism is None           # a deck holds the records alone
    assert (derived.char, derived.elements, derived.loops) == records(model)[:3]
    r2 = dames_core.run(derived)
    for name in ("q", "joint_pos", "element_loads"):
        a, b = getattr(r, name), getattr(r2, name)
        scale = max(np.nanmax(np.abs(a), initial=0.0), 1.0)   # a kinematic run: loads NaN
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-9 * scale)


# -- a torque driver in forward dynamics: the damped pendulum -----------------------------------

def test_damper_torque_driver_moves_the_pendulum_and_reports_its_torque():
    m, c, I, b = 2.0, 0.5, 0.03, 0.4       # mass, com distance, inertia, damping N m s
    text = f"""
gravity = {G!r}
[analysis]
kind = "forward"
dt = 0.05
duration = 1.0
rtol = 1e-10
atol = 1e-12
[points]
O = [0.0, 0.0]
A = [1.0, 0.0]
[ground]
pins = ["O"]
[links.arm]
points = ["O", "A"]
mass = {m!r}
com = [{c!r}, 0.0]
inertia = {I!r}
[[drivers]]
from = "O"
to = "A"
torque = "-{b!r}*omega(arm)"
"""
    model, r = run(text)
    assert r.extra_labels["driver_loads"] == ["arm torque"]
    J = I + m * c * c

    def rhs(t, s):
        return [s[1], (-m * G * c * math.cos(s[0]) - b * s[1]) / J]

    sol = solve_ivp(rhs, (0, 1.0), [0.0, 0.0], t_eval=r.t, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    np.testing.assert_allclose(column(r, "arm.angle"), sol.y[0], atol=1e-9)
    # the given torque, evaluated at each output
    omega = r.qd[:, r.coordinate_names.index("arm.angle")]
    np.testing.assert_allclose(r.extras["driver_loads"][:, 0], -b * omega, atol=1e-12)
    assert np.abs(omega).max() > 1.0


# -- a slider on a moving link: the quick-return (Whitworth) lever, offset slot ---------------

QR_R, QR_D, QR_E = 0.1, (0.0, -0.3), (0.3, 0.3)     # crank, the lever's pivot, its far end
QR_ML, QR_IL, QR_MB = 2.0, 0.05, 0.4                # lever mass and inertia, the block's mass


def quick_return_text(kind):
    return f"""
gravity = {G!r}
[analysis]
kind = "{kind}"
dt = 0.05
duration = 1.0
[points]
O = [0.0, 0.0]
B = [{QR_R!r}, 0.0]
D = {xy(QR_D)}
E = {xy(QR_E)}
[ground]
pins = ["O", "D"]
[links.crank]
points = ["O", "B"]
[links.lever]
points = ["D", "E"]
mass = {QR_ML!r}
com = [0.1, 0.0]
inertia = {QR_IL!r}
[[sliders]]
point = "B"
on = "lever"
angle = 0.0
mass = {QR_MB!r}
[[drivers]]
from = "O"
to = "B"
angle = "2*pi*tm"
"""


def quick_return_geometry(tm):
    """(lever angle, travel, block x, block y) as sympy expressions of tm: B - D = s u +
    e n along the lever's unit u and normal n, e the slot's drawn offset from D."""
    th = 2 * sp.pi * tm
    bx, by = QR_R * sp.cos(th), QR_R * sp.sin(th)
    ux, uy = QR_E[0] - QR_D[0], QR_E[1] - QR_D[1]
    u0 = math.atan2(uy, ux)
    e = (math.cos(u0) * (0 - QR_D[1]) - math.sin(u0) * (QR_R - QR_D[0]))  # n = (-sin, cos)
    rx, ry = bx - QR_D[0], by - QR_D[1]
    s = sp.sqrt(rx ** 2 + ry ** 2 - e ** 2)
    phi = sp.atan2(ry, rx) - sp.atan2(e, s)
    s0 = math.sqrt((QR_R - QR_D[0]) ** 2 + QR_D[1] ** 2 - e ** 2)
    return phi, s - s0, bx, by, u0


def test_quick_return_lever_follows_the_offset_slot():
    model, r = run(quick_return_text("kinematic"))
    assert model.mechanism.dof == 1
    assert model.mechanism.coordinate_names == ("crank.angle", "lever.angle", "B.travel")
    tm = sp.symbols("t")
    phi, travel, bx, by, u0 = quick_return_geometry(tm)
    f = sp.lambdify(tm, [phi, travel], "numpy")
    want = np.array([[float(v) for v in f(t)] for t in r.t])
    got = column(r, "lever.angle")
    np.testing.assert_allclose(unwrap_to(got, want[:, 0]), want[:, 0], atol=1e-9)
    np.testing.assert_allclose(column(r, "B.travel"), want[:, 1], atol=1e-9)
    assert abs(math.atan2(QR_E[1] - QR_D[1], QR_E[0] - QR_D[0]) - got[0]) < 1e-12


def test_quick_return_driving_torque_is_the_energy_balance():
    model, r = run(quick_return_text("inverse"))
    tm = sp.symbols("t")
    phi, travel, bx, by, u0 = quick_return_geometry(tm)
    # the lever's centre of mass, drawn at (0.1, 0): fixed to the lever, turning about D
    gx0, gy0 = 0.1 - QR_D[0], 0.0 - QR_D[1]
    turn = phi - u0
    gx = QR_D[0] + sp.cos(turn) * gx0 - sp.sin(turn) * gy0
    gy = QR_D[1] + sp.sin(turn) * gx0 + sp.cos(turn) * gy0
    d = lambda f: sp.diff(f, tm)                          # noqa: E731
    energy = (QR_ML * (d(gx) ** 2 + d(gy) ** 2) + QR_IL * d(phi) ** 2
              + QR_MB * (d(bx) ** 2 + d(by) ** 2)) / 2 + G * (QR_ML * gy + QR_MB * by)
    torque = sp.lambdify(tm, d(energy) / (2 * sp.pi), "numpy")
    expected = np.array([float(torque(t)) for t in r.t])
    T = r.extras["driver_loads"][:, 0]
    np.testing.assert_allclose(T, expected, rtol=0, atol=1e-9 * np.abs(expected).max())


# -- a two-link arm: a shoulder motor and an elbow motor between the links ------------------------

def test_two_link_arm_motor_torques_are_its_inverse_dynamics():
    t1, t2 = 0.3, 0.8                 # drawn absolute angles of the upper and lower links
    A = (P_L1 * math.cos(t1), P_L1 * math.sin(t1))
    B = (A[0] + 0.6 * math.cos(t2), A[1] + 0.6 * math.sin(t2))
    g1 = (P_C1 * math.cos(t1), P_C1 * math.sin(t1))
    g2 = (A[0] + P_C2 * math.cos(t2), A[1] + P_C2 * math.sin(t2))
    text = f"""
gravity = {G!r}
[analysis]
kind = "inverse"
dt = 0.05
duration = 1.0
[points]
O = [0.0, 0.0]
A = {xy(A)}
B = {xy(B)}
[ground]
pins = ["O"]
[links.upper]
points = ["O", "A"]
mass = {P_M1!r}
com = {xy(g1)}
inertia = {P_I1!r}
[links.lower]
points = ["A", "B"]
mass = {P_M2!r}
com = {xy(g2)}
inertia = {P_I2!r}
[[drivers]]
from = "O"
to = "A"
angle = "{t1!r} + 0.5*sin(2*tm)"
[[drivers]]
from = "A"
to = "B"
relative_to = "upper"
angle = "{t2 - t1!r} + 0.7*tm*tm"
"""
    model, r = run(text)
    assert r.extra_labels["driver_loads"] == ["upper torque", "lower torque"]
    t = r.t
    p1, p1d, p1dd = t1 + 0.5 * np.sin(2 * t), np.cos(2 * t), -2 * np.sin(2 * t)
    p2 = p1 + (t2 - t1) + 0.7 * t * t
    p2d, p2dd = p1d + 1.4 * t, p1dd + 1.4
    np.testing.assert_allclose(column(r, "lower.angle"), p2, atol=1e-12)
    # the generalized forces on the absolute angles (the double pendulum's equations)
    c, s = np.cos(p1 - p2), np.sin(p1 - p2)
    M11, M12 = P_M1 * P_C1 ** 2 + P_I1 + P_M2 * P_L1 ** 2, P_M2 * P_L1 * P_C2 * c
    M22 = P_M2 * P_C2 ** 2 + P_I2
    Q1 = (M11 * p1dd + M12 * p2dd + P_M2 * P_L1 * P_C2 * s * p2d ** 2
          + (P_M1 * P_C1 + P_M2 * P_L1) * G * np.cos(p1))
    Q2 = M12 * p1dd + M22 * p2dd - P_M2 * P_L1 * P_C2 * s * p1d ** 2 + P_M2 * P_C2 * G * np.cos(p2)
    # the elbow's torque acts on the lower link and back on the upper: virtual work
    # tau1 dp1 + tau2 (dp2 - dp1) = Q1 dp1 + Q2 dp2
    loads = r.extras["driver_loads"]
    np.testing.assert_allclose(loads[:, 1], Q2, rtol=0, atol=1e-9 * np.abs(Q2).max())
    np.testing.assert_allclose(loads[:, 0], Q1 + Q2, rtol=0, atol=1e-9 * np.abs(Q1 + Q2).max())
