"""The example mechanism files (examples/*.toml).

* The shipped hand decks written as mechanism files (four-bar, slider-crank, thesis
  Examples 1a-1c, 2 and 5) give their decks' results to 1e-9: the coordinates that
  correspond (mapped where the two define them differently), the positions of the
  corresponding joints, and the driving loads (the deck's reactions or element loads at
  the actuator freedoms, or its fpc; the mechanism's ``extras["driver_loads"]``).
* The new examples against independent results: a Jansen leg (its Pyslvs expression)
  against circle intersection; a quick-return shaper's crank torque against virtual
  work; a spring-loaded four-bar's equilibrium against the energy minimum; a two-link
  arm driven by motor torques against Lagrange's equations integrated by solve_ivp.
* examples/README.md's table of line counts is the files' own.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from dames_core import api

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def run(path, tt=None, **options):
    model = api.load(EXAMPLES / path)
    if tt is not None:
        model.char.tt = tt
    return model, api.run(model, **options)


def column(results, name):
    return results.coordinate_names.index(name)


def joint(results, name):
    return results.joint_names.index(name)


# -- the hand decks as mechanism files --------------------------------------------------

X0_SLIDER = 0.3864541110041945      # slider-crank.dames: the slider's x at t = 0 (phi3)


def _ex5_torques(r):
    """Example 5's actuator torques: the base motor (the reaction at the restrained
    rotation 22) and the two motors at the double joint 3 (the moments N1 of elements
    3 and 7 at the shared rotation 4), examples/README.md."""
    return np.column_stack([r.extras["driving_loads"][:, 0], r.element_loads[:, 2, 0],
                            r.element_loads[:, 6, 0]])


def _fpc(r):
    return r.extras["drives"][:, :1]


#: (mechanism file, hand deck, duration of the test run (None: the files'),
#:  mechanism coordinate -> (deck coordinate index, offset: mechanism = deck + offset),
#:  mechanism point -> deck joint number, the deck's driving loads or None)
DECKS = [
    ("fourbar.toml", "fourbar.dames", 0.3,
     {"crank.angle": (0, 0.0), "coupler.angle": (1, 0.0), "rocker.angle": (2, 0.0)},
     {"A": 1, "B": 2, "C": 3, "D": 4, "P": 5}, None),
    ("slider-crank.toml", "slider-crank.dames", 0.3,
     {"crank.angle": (0, 0.0), "rod.angle": (1, 0.0), "C.travel": (2, -X0_SLIDER)},
     {"A": 1, "B": 2, "C": 3}, None),
    ("ex1a-pendulum-free.toml", "ex1a-pendulum-free.dames", 0.3,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, None),
    ("ex1b-pendulum-half-critical.toml", "ex1b-pendulum-half-critical.dames", 0.3,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, _fpc),
    ("ex1c-pendulum-critical.toml", "ex1c-pendulum-critical.dames", 0.3,
     {"rod.angle": (0, 0.0)}, {"O": 1, "A": 2}, _fpc),
    ("ex2-double-pendulum.toml", "ex2-double-pendulum.dames", 0.5,
     {"upper.angle": (0, 0.0), "lower.angle": (1, 0.0)}, {"O": 1, "A": 2, "B": 3}, None),
    ("ex5-3r-robot.toml", "ex5-3r-robot.dames", None,
     {"L1.angle": (0, 0.0), "L2.angle": (1, 0.0), "L4.angle": (3, 0.0),
      "L5.angle": (4, 0.0), "L6.angle": (5, 0.0)},
     {f"J{n}": n for n in range(1, 9)}, _ex5_torques),
]


@pytest.mark.parametrize("mech, deck, tt, coords, joints, loads", DECKS,
                         ids=[d[0] for d in DECKS])
def test_mechanism_file_gives_its_hand_decks_results(mech, deck, tt, coords, joints, loads):
    model, r = run(mech, tt)
    _, h = run(deck, tt)
    assert r.n == h.n and np.allclose(r.t, h.t, rtol=0, atol=1e-12)
    assert set(coords) <= set(r.coordinate_names)
    for name, (k, offset) in coords.items():
        c = column(r, name)
        for mine, theirs in ((r.q, h.q), (r.qd, h.qd), (r.qdd, h.qdd)):
            scale = max(1.0, np.abs(theirs[:, k]).max())
            np.testing.assert_allclose(mine[:, c], theirs[:, k] + (offset if mine is r.q
                                                                   else 0.0),
                                       rtol=0, atol=1e-9 * scale, err_msg=name)
    for name, jn in joints.items():
        hj = list(h.joint_numbers).index(jn)
        for mine, theirs in ((r.joint_pos, h.joint_pos), (r.joint_vel, h.joint_vel),
                             (r.joint_acc, h.joint_acc)):
            scale = max(1.0, np.abs(theirs[:, hj]).max())
            np.testing.assert_allclose(mine[:, joint(r, name)], theirs[:, hj], rtol=0,
                                       atol=1e-9 * scale, err_msg=name)
    if loads is not None:
        theirs = loads(h)
        mine = r.extras["driver_loads"]
        assert mine.shape == theirs.shape
        scale = max(1.0, np.abs(theirs).max())
        np.testing.assert_allclose(mine, theirs, rtol=0, atol=1e-9 * scale)
    # drawn at the deck's solved t = 0 position: the elements between corresponding
    # joints have the deck's lengths there to 1e-15
    names = model.mechanism.joint_names
    at0 = {jn: h.joint_pos[0, list(h.joint_numbers).index(jn)] for jn in joints.values()}
    checked = 0
    for e in model.elements:
        a, b = names[e.nii - 1], names[e.nti - 1]
        if a in joints and b in joints and e.ivl == 0:
            deck = float(np.hypot(*(at0[joints[b]] - at0[joints[a]])))
            assert e.cl == pytest.approx(deck, rel=1e-15, abs=1e-15), (a, b)
            checked += 1
    assert checked >= 1


def test_two_motors_on_one_link_at_one_joint_share_its_rotation():
    """mechanism fix: Example 5's two elbow motors (L2 and L6 relative to L1 at J3) hold
    the three links' rotations there as one freedom; the second motor used to take L1's
    rotation from the first, leaving L2 free to turn and the structure a mechanism."""
    model = api.load(EXAMPLES / "ex5-3r-robot.toml")
    names = model.mechanism.joint_names
    j3 = names.index("J3") + 1
    at_j3 = {}
    for e, body in zip(model.elements, model.mechanism.element_names):
        if e.is_virtual:
            continue
        for jn, rotation in ((e.nii, e.N[0]), (e.nti, e.N[3])):
            if jn == j3:
                at_j3.setdefault(body, set()).add(rotation)
    assert set(at_j3) >= {"L1", "L2", "L6"}
    assert len(set().union(*(at_j3[L] for L in ("L1", "L2", "L6")))) == 1


def test_a_motor_relative_to_a_link_that_a_ground_motor_holds_is_held_too():
    """mechanism fix: a relative motor at the ground pin of a link that a ground motor
    holds: both links' rotations there are restrained (the relative motor used to take
    the driven link's rotation back from the restraint)."""
    from dames_core.mechanism import parse_mechanism
    text = """
[analysis]
kind = "inverse"
[points]
O = [0.0, 0.0]
A = [1.0, 0.0]
B = [0.0, 1.0]
[ground]
pins = ["O"]
[links.a]
points = ["O", "A"]
mass = 1.0
[links.b]
points = ["O", "B"]
mass = 1.0
[[drivers]]
from = "O"
to = "B"
relative_to = "a"
angle = "pi/2 + 0.5*tm"
[[drivers]]
from = "O"
to = "A"
angle = "tm"
"""
    model = parse_mechanism(text)
    restrained = model.char.ntf + 1
    for e, body in zip(model.elements, model.mechanism.element_names):
        if body in ("a", "b") and e.nii == 1:
            assert e.N[0] == restrained, body
    r = api.run(model)
    # a turns at 1 rad/s, b (from 90 deg) at 1.5 rad/s, with no angular acceleration: the
    # motors hold gravity, 9.81 * 0.5 m * cos of each arm's angle
    t = r.t
    np.testing.assert_allclose(r.extras["driver_loads"][:, 0],
                               9.81 * 0.5 * np.cos(np.pi / 2 + 1.5 * t), atol=1e-8)
    np.testing.assert_allclose(r.extras["driver_loads"][:, 1],
                               9.81 * 0.5 * (np.cos(t) + np.cos(np.pi / 2 + 1.5 * t)),
                               atol=1e-8)


# -- independent solutions of the new examples ------------------------------------------

def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def _meet(p, r1, q, r2, side):
    """The intersection of the circles (p, r1) and (q, r2) on ``side`` (the sign of
    (q - p) x (X - p))."""
    d = q - p
    L = math.hypot(*d)
    a = (r1 * r1 - r2 * r2 + L * L) / (2 * L)
    h = math.sqrt(r1 * r1 - a * a)
    u = d / L
    return p + a * u + side * h * np.array([-u[1], u[0]])


def _side(p, q, x):
    return math.copysign(1.0, _cross(q - p, x - p))


def _rigid(p, q, p0, q0, x0):
    """Where x0 of the body through p0, q0 goes when they go to p, q."""
    a = math.atan2(*(q - p)[::-1]) - math.atan2(*(q0 - p0)[::-1])
    c, s = math.cos(a), math.sin(a)
    return p + np.array([[c, -s], [s, c]]) @ (x0 - p0)


#: the joints of the Jansen leg as its Pyslvs expression draws them
JANSEN_DRAWN = {"J0": (0.0, 0.0), "J1": (9.61, 11.52), "J2": (-38.0, -7.8),
                "J3": (-35.24, 33.61), "J4": (-77.75, -2.54), "J5": (-20.1, -42.79),
                "J6": (-56.05, -35.42), "J7": (-22.22, -91.74)}


def test_jansen_leg_from_pyslvs_follows_circle_intersection():
    """Every joint of the Jansen leg (examples/jansen-leg.toml, its Pyslvs expression)
    over a crank turn is where the circles of its two links meet, on the drawing's
    branch: J3 and J5 from J1 and the frame pivot J2, J4 on L3 with J2 and J3, J6 from
    J4 and J5, the foot J7 on L7 with J5 and J6."""
    model = api.load(EXAMPLES / "jansen-leg.toml")
    model.char.dt = 0.02          # a coarser turn than the file's: 51 positions
    r = api.run(model)
    assert model.mechanism.dof == 1 and r.n == 51
    J = {n: np.array(p) for n, p in JANSEN_DRAWN.items()}
    dist = lambda a, b: float(np.linalg.norm(J[a] - J[b]))
    side = {"J3": _side(J["J1"], J["J2"], J["J3"]), "J5": _side(J["J1"], J["J2"], J["J5"]),
            "J6": _side(J["J4"], J["J5"], J["J6"])}
    crank0 = math.atan2(J["J1"][1], J["J1"][0])
    r01 = dist("J0", "J1")
    for i, t in enumerate(r.t):
        th = crank0 + 2 * math.pi * t
        j1 = r01 * np.array([math.cos(th), math.sin(th)])
        j3 = _meet(j1, dist("J1", "J3"), J["J2"], dist("J2", "J3"), side["J3"])
        j4 = _rigid(J["J2"], j3, J["J2"], J["J3"], J["J4"])
        j5 = _meet(j1, dist("J1", "J5"), J["J2"], dist("J2", "J5"), side["J5"])
        j6 = _meet(j4, dist("J4", "J6"), j5, dist("J5", "J6"), side["J6"])
        j7 = _rigid(j5, j6, J["J5"], J["J6"], J["J7"])
        for name, xy in (("J1", j1), ("J3", j3), ("J4", j4), ("J5", j5), ("J6", j6),
                         ("J7", j7)):
            # 1e-9 of the leg's size (about 100)
            np.testing.assert_allclose(r.joint_pos[i, joint(r, name)], xy, rtol=0,
                                       atol=1e-7, err_msg=f"{name} at t = {t}")


def test_quick_return_crank_torque_is_virtual_work():
    """The quick-return shaper (examples/quick-return.toml): the ram follows the
    independent position solution (the lever through the crank pin, the rod's circle
    meeting the ram's line) and the crank torque is virtual work: T omega = -F v_ram +
    d(KE + PE)/dt, with the lever's mass and inertia and the ram's mass, by sympy."""
    import sympy as sp
    model = api.load(EXAMPLES / "quick-return.toml")
    model.char.dt = 0.02
    r = api.run(model)
    t = sp.Symbol("t")
    w, rc, d, Ll, Lr, h = 2 * sp.pi, 0.1, 0.3, 0.6, 0.2, 0.62
    m_lever, I_lever, m_ram, F, g = 2.0, 0.06, 5.0, -500.0, 9.81
    ax, ay = rc * sp.cos(w * t), d + rc * sp.sin(w * t)
    beta = sp.atan2(ay, ax)
    bx, by = Ll * sp.cos(beta), Ll * sp.sin(beta)
    xc = bx + sp.sqrt(Lr ** 2 - (h - by) ** 2)       # the ram right of B, as drawn
    v = lambda f: sp.diff(f, t)
    energy = (m_ram * v(xc) ** 2 / 2 + m_lever * (v(bx / 2) ** 2 + v(by / 2) ** 2) / 2
              + I_lever * v(beta) ** 2 / 2 + m_lever * g * by / 2)
    torque = sp.lambdify(t, (-F * v(xc) + v(energy)) / w, "numpy")
    ram = sp.lambdify(t, [xc, v(xc)], "numpy")
    lever = sp.lambdify(t, beta, "numpy")
    x_ram, v_ram = (np.asarray(a, float) for a in ram(r.t))
    np.testing.assert_allclose(r.joint_pos[:, joint(r, "C"), 0], x_ram, rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.joint_vel[:, joint(r, "C"), 0], v_ram, rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.q[:, column(r, "lever.angle")], lever(r.t), rtol=0,
                               atol=1e-9)
    T = r.extras["driver_loads"][:, 0]
    np.testing.assert_allclose(T, torque(r.t), rtol=0, atol=1e-8 * np.abs(T).max())
    # the lever swings +-19.47 deg about the vertical: sin = r/d
    swing = np.degrees(lever(np.linspace(0, 1, 2001)))
    assert swing.max() - 90 == pytest.approx(math.degrees(math.asin(1 / 3)), abs=1e-3)


def test_spring_loaded_fourbar_rests_at_the_energy_minimum():
    """The spring-loaded four-bar (examples/fourbar-spring-equilibrium.toml) settles where
    m g y (each link's centroid) + k (l - l0)^2 / 2 is least over the crank angle, the
    other joints by circle intersection on the drawing's branch (scipy.optimize)."""
    from scipy.optimize import minimize_scalar
    model = api.load(EXAMPLES / "fourbar-spring-equilibrium.toml")
    r = api.run(model)
    assert r.info["converged"] and r.info["stable"]
    D, S = np.array([0.4, 0.0]), np.array([0.1, 0.6])      # A at the origin
    B0 = np.array([0.016996714290024105, 0.09854497299884601])
    C0 = np.array([0.3120452851669125, 0.2868169592939551])
    P0 = np.array([0.10921589405123802, 0.27601503493653995])
    bc, dc, side = np.linalg.norm(C0 - B0), np.linalg.norm(C0 - D), _side(B0, D, C0)

    def positions(th):
        B = 0.1 * np.array([math.cos(th), math.sin(th)])
        C = _meet(B, bc, D, dc, side)
        return B, C, _rigid(B, C, B0, C0, P0)

    def energy(th):
        B, C, P = positions(th)
        y = 0.5 * B[1] / 2 + 1.0 * (B[1] + C[1] + P[1]) / 3 + 0.8 * C[1] / 2
        return 9.81 * y + 300.0 * (np.linalg.norm(P - S) - 0.15) ** 2 / 2

    assert np.allclose(positions(1.4)[1], C0, rtol=0, atol=1e-15)   # the drawing
    best = minimize_scalar(energy, bounds=(1.2, 1.8), method="bounded",
                           options={"xatol": 1e-12})
    crank = r.q[-1, column(r, "crank.angle")]
    assert crank == pytest.approx(best.x, abs=1e-7)
    h = 1e-5     # and the energy is stationary there (central differences)
    slope = (energy(crank + h) - energy(crank - h)) / (2 * h)
    curvature = (energy(crank + h) - 2 * energy(crank) + energy(crank - h)) / h ** 2
    assert abs(slope) < 1e-8 * curvature and curvature > 0
    for name, xy in zip("BCP", positions(crank)):
        np.testing.assert_allclose(r.joint_pos[-1, joint(r, name)], xy, rtol=0, atol=1e-12)


def test_two_link_arm_under_motor_torques_follows_lagrange():
    """The two-link arm (examples/robot-arm-2link.toml) under its shoulder and elbow
    motors equals Lagrange's equations in the absolute angles (uniform bars, the elbow
    torque on the forearm and its opposite on the upper arm), integrated by solve_ivp."""
    from scipy.integrate import solve_ivp
    model = api.load(EXAMPLES / "robot-arm-2link.toml")
    model.char.tt = 1.0
    model.char.dt = 0.05
    r = api.run(model)
    m1, l1, m2, l2, g = 2.0, 0.5, 1.5, 0.4, 9.81
    c1, c2, I1, I2 = l1 / 2, l2 / 2, m1 * l1 ** 2 / 12, m2 * l2 ** 2 / 12

    def motors(t, a1, a2, w1, w2):
        shoulder = 60 * (0.8 - a1) - 8 * w1
        elbow = 20 * (0.6 - (a2 - a1)) - 2 * (w2 - w1) + 0.5 * math.sin(3 * t)
        return shoulder, elbow

    def rhs(t, y):
        a1, a2, w1, w2 = y
        shoulder, elbow = motors(t, *y)
        s, c = math.sin(a1 - a2), math.cos(a1 - a2)
        M = np.array([[m1 * c1 ** 2 + I1 + m2 * l1 ** 2, m2 * l1 * c2 * c],
                      [m2 * l1 * c2 * c, m2 * c2 ** 2 + I2]])
        Q = np.array([shoulder - elbow - m2 * l1 * c2 * s * w2 ** 2
                      - (m1 * c1 + m2 * l1) * g * math.cos(a1),
                      elbow + m2 * l1 * c2 * s * w1 ** 2 - m2 * c2 * g * math.cos(a2)])
        return [w1, w2, *np.linalg.solve(M, Q)]

    sol = solve_ivp(rhs, (0.0, 1.0), [0.3, 1.2, 0.0, 0.0], method="DOP853", t_eval=r.t,
                    rtol=1e-12, atol=1e-12)
    angles = r.q[:, [column(r, "upper.angle"), column(r, "forearm.angle")]]
    rates = r.qd[:, [column(r, "upper.angle"), column(r, "forearm.angle")]]
    np.testing.assert_allclose(angles, sol.y[:2].T, rtol=0, atol=1e-8)
    np.testing.assert_allclose(rates, sol.y[2:].T, rtol=0, atol=1e-7)
    expected = np.array([motors(t, *y) for t, y in zip(sol.t, sol.y.T)])
    np.testing.assert_allclose(r.extras["driver_loads"], expected, rtol=0, atol=1e-6)
    assert r.extra_labels["driver_loads"] == ["upper torque", "forearm torque"]


def test_inverted_slider_crank_is_the_rigid_link_not_the_decks_lumping():
    """examples/inverted-slider-crank.toml: the rigid slotted link's crank torque is
    rigid-body virtual work (sympy); the hand deck's variable masses at the parts'
    sliding midpoints are another model, which the builder cannot express: the torques
    differ by 0.072 N m (5 %)."""
    import sympy as sp
    model, r = run("inverted-slider-crank.toml")
    t = sp.Symbol("t")
    p1 = 1 + 6 * t + 3 * t ** 2
    B = sp.Matrix([0.1 * sp.cos(p1), 0.1 * sp.sin(p1)])
    psi = sp.atan2(B[1], B[0] - 0.3)
    mid = sp.Matrix([0.3 + 0.3 * sp.cos(psi), 0.3 * sp.sin(psi)])
    v = lambda f: f.diff(t)
    energy = (0.5 * (v(B).T * v(B))[0] / 2 + 1.2 * (v(mid).T * v(mid))[0] / 2
              + 0.036 * v(psi) ** 2 / 2 + 9.81 * (0.5 * B[1] + 1.2 * mid[1]))
    torque = sp.lambdify(t, v(energy) / v(p1), "numpy")
    T = r.extras["driver_loads"][:, 0]
    np.testing.assert_allclose(T, torque(r.t), rtol=0, atol=1e-9)
    deck = run("inverted-slider-crank.dat")[1].extras["driving_loads"][:, 0]
    assert np.abs(T - deck).max() == pytest.approx(0.0722, abs=5e-4)


def _lines(path, comment):
    return sum(1 for line in Path(path).read_text(encoding="utf-8").splitlines()
               if line.strip() and not line.strip().startswith(comment))


def test_readme_line_counts_are_the_files(tmp_path):
    """examples/README.md's line counts: non-blank, non-comment lines of each mechanism
    file and of its hand deck in the thesis form (.dat, as `dames convert` writes it)."""
    readme = (EXAMPLES / "README.md").read_text(encoding="utf-8")
    section = readme[readme.index("## Mechanism files"):]
    rows = re.findall(r"^\| `([\w.-]+\.toml)` \| `([\w.-]+)` \| (\d+) \| (\d+) \|$",
                      section, re.M)
    assert {r[0] for r in rows} == {d[0] for d in DECKS}
    for mech, deck, n_mech, n_deck in rows:
        api.save(api.load(EXAMPLES / deck), tmp_path / "deck.dat")
        assert (_lines(EXAMPLES / mech, "#"), _lines(tmp_path / "deck.dat", ";")) == \
            (int(n_mech), int(n_deck)), mech
    new = re.findall(r"^\| `([\w.-]+\.toml)` \| (\d+) \| ", section, re.M)
    assert len(new) == 5
    for mech, n in new:
        assert _lines(EXAMPLES / mech, "#") == int(n), mech
    isc = re.search(r"`inverted-slider-crank.toml` \((\d+) lines; the deck (\d+)\)",
                    section)
    assert (_lines(EXAMPLES / "inverted-slider-crank.toml", "#"),
            _lines(EXAMPLES / "inverted-slider-crank.dat", ";")) == \
        (int(isc.group(1)), int(isc.group(2)))


@pytest.mark.parametrize("path", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_every_example_opens_with_a_comment_saying_what_to_expect(path):
    text = (EXAMPLES / path).read_text(encoding="utf-8")
    head = text[:text.index("title =")]
    assert head.startswith("# ") and "Expect" in head
    model = api.load(EXAMPLES / path)
    assert model.mechanism is not None and model.title
