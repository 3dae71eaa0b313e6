"""Kinematic analysis (kd = 0, thesis 3.1) against closed forms and the thesis examples.

The closed forms are written here independently of DAMES (Freudenstein's equation for
the four-bar, the slider-crank's triangle, the cam's cycloidal law of thesis chapter V)
and differentiated exactly with sympy; DAMES's numbers come from the shipped examples
run through ``dames_core.api.run``.
"""
from __future__ import annotations

import functools

import numpy as np
import pytest
import sympy as sp

from dames_core.analyses import kinematic
from dames_core.api import load, options_for, run
from dames_core.errors import AnalysisFailure, Cancelled, EvaluationError, ModelError

from conftest import EXAMPLES
from assemblies import assembly_of, unchecked

T = sp.Symbol("t")
W, PHI10 = 2 * sp.pi, sp.Rational(1, 2)     # the examples' crank: phi1 = 2 pi t + 0.5


def example(name):
    return load(EXAMPLES / f"{name}.dames")


def time_functions(expr):
    """The expression of t and its first two time derivatives, as numpy functions."""
    return [sp.lambdify(T, e, "numpy") for e in (expr, sp.diff(expr, T), sp.diff(expr, T, 2))]


def assert_motion(t, values, expr, tol, what, angle=False):
    """values = (q, qd, qdd) along t match expr(t) and its derivatives to tol
    (an angle modulo whole turns)."""
    for order, (got, f) in enumerate(zip(values, time_functions(expr))):
        want = np.broadcast_to(f(t), t.shape)
        if angle and order == 0:
            got = wrapped(got, want)
        err = np.abs(got - want).max()
        assert err < tol, f"{what}, derivative {order}: max error {err:.3g}"


# -- the four-bar linkage ------------------------------------------------------------------
A, B, C, D = 0.10, 0.35, 0.30, 0.40      # crank, coupler, rocker, ground (examples/fourbar)
E, BETA = 0.20, sp.pi / 6                # coupler point: 0.2 m at 30 deg from the coupler


@functools.lru_cache(maxsize=None)
def freudenstein(branch=+1, names=("th3", "th4")):
    """Coupler and rocker angles (th3, th4) and their time derivatives, in closed form.

    Loop: a e^{i th2} + b e^{i th3} = d + c e^{i th4}.  Eliminating th3 gives
    Freudenstein's K1 cos th4 - K2 cos th2 + K3 = cos(th2 - th4), i.e.
    P cos th4 + Q sin th4 + R = 0 with the coefficients below; branch +1 is the open
    configuration (joint 3 above the ground line), -1 the crossed one.  Returns
    {name: [f, f', f'']} of numpy functions of t; the crank angle th2 = w t + 1/2 with w
    constant, so d/dt = w d/dth2.
    """
    x = sp.Symbol("x")
    K1, K2, K3 = D / A, D / C, (A * A - B * B + C * C + D * D) / (2 * A * C)
    P, Q, R = K1 - sp.cos(x), -sp.sin(x), K3 - K2 * sp.cos(x)
    th4 = sp.atan2(Q, P) + branch * sp.acos(-R / sp.sqrt(P * P + Q * Q))
    th3 = sp.atan2(C * sp.sin(th4) - A * sp.sin(x), D + C * sp.cos(th4) - A * sp.cos(x))
    w, phi10 = float(W), float(PHI10)
    out = {}
    for name, e in ((n, {"th3": th3, "th4": th4}[n]) for n in names):
        fs = [sp.lambdify(x, sp.diff(e, x, k) * W ** k, "numpy", cse=True) for k in range(3)]
        out[name] = [lambda t, f=f: np.broadcast_to(f(w * t + phi10), np.shape(t)) for f in fs]
    return out


def assert_angle(t, values, funcs, tol, what):
    """(angle, rate, acceleration) along t match the closed form, angles modulo 2 pi."""
    ref = funcs[0](t)
    errs = [np.abs(wrapped(values[0], ref) - ref).max()]
    errs += [np.abs(v - f(t)).max() for v, f in zip(values[1:], funcs[1:])]
    assert max(errs) < tol, f"{what}: max errors {errs}"


def wrapped(angles, reference):
    """angles shifted by whole turns to lie within pi of reference (atan2 jumps)."""
    return reference + np.angle(np.exp(1j * (angles - reference)))


@pytest.fixture(scope="module")
def fourbar_results():
    return run(example("fourbar"))


def test_fourbar_rocker_follows_freudenstein_over_a_full_turn(fourbar_results):
    r = fourbar_results
    assert r.t[0] == 0 and r.t[-1] == pytest.approx(1.0) and r.n == 101   # one crank turn
    assert r.q[-1, 0] - r.q[0, 0] == pytest.approx(2 * np.pi)
    exact = freudenstein(+1)
    assert_angle(r.t, (r.q[:, 2], r.qd[:, 2], r.qdd[:, 2]), exact["th4"], 1e-9, "rocker")
    assert_angle(r.t, (r.q[:, 1], r.qd[:, 1], r.qdd[:, 1]), exact["th3"], 1e-9, "coupler")
    # the rocker really rocks (not a trivially small motion)
    assert np.ptp(r.q[:, 2]) > 0.4 and np.abs(r.qdd[:, 2]).max() > 10


def test_fourbar_coupler_point_moves_as_the_closed_form(fourbar_results):
    """A point of interest (joint 5, on a virtual element fixed to the coupler):
    p = a e^{i th2} + e e^{i (th3 + beta)}, differentiated by the chain rule."""
    r = fourbar_results
    t, w, beta = r.t, float(W), float(BETA)
    th2 = w * t + float(PHI10)
    th3, th3d, th3dd = (f(t) for f in freudenstein(+1)["th3"])
    u2, u3 = np.exp(1j * th2), np.exp(1j * (th3 + beta))
    p = A * u2 + E * u3
    pd = 1j * w * A * u2 + 1j * th3d * E * u3
    pdd = -w * w * A * u2 + (1j * th3dd - th3d ** 2) * E * u3
    j5 = r.joint_numbers.index(5)
    for got, want in ((r.joint_pos, p), (r.joint_vel, pd), (r.joint_acc, pdd)):
        assert np.abs(got[:, j5, 0] + 1j * got[:, j5, 1] - want).max() < 1e-9


def test_the_extrapolated_start_needs_two_newton_corrections_per_step(fourbar_results):
    """From phi + h phi' + h^2/2 phi'' (error O(h^3), here 1e-5) Newton corrects twice
    (1e-5, then 1e-10, within the tolerance 1e-10 (1 + |phi|)); from the previous
    position (error h phi' = 0.06 rad) it would need four."""
    info = fourbar_results.info
    assert info["newton_iterations_start"] == 4       # from the sketched estimates
    assert info["newton_iterations_max"] == 2


def test_fourbar_with_only_tc_derives_the_same_motion(fourbar_results):
    """tc alone (ptc, pttc, dpttc derived by sympy) gives the hand-written run's numbers."""
    m = example("fourbar")
    m.code.uscons = "ntc=1\nnsc=0\ntc(1)=2*pi*tm+0.5-ti(1)\nreturn\n"
    r = run(m)
    for name in ("q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc"):
        assert np.abs(getattr(r, name) - getattr(fourbar_results, name)).max() < 1e-12, name


def test_fourbar_keeps_the_inversion_of_its_estimates():
    """Estimates sketched in the crossed configuration give the other Freudenstein root."""
    m = example("fourbar")
    m.char.tt = 0.5
    m.estimates = [0.5, -1.0, -2.8]          # joint 3 below the ground line
    r = run(m)
    crossed = freudenstein(-1, ("th4",))["th4"]
    assert_angle(r.t, (r.q[:, 2], r.qd[:, 2], r.qdd[:, 2]), crossed, 1e-9, "rocker, crossed")
    assert np.all(r.joint_pos[:, 2, 1] < 0)   # joint 3 stays below the ground line


def test_kinematic_results_fill_motion_and_leave_loads_nan(fourbar_results):
    r = fourbar_results
    assert r.kind == "kinematic" and not r.partial
    assert r.joint_pos.shape == (101, 5, 2) and r.joint_numbers == [1, 2, 3, 4, 5]
    for name in ("q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc"):
        assert np.all(np.isfinite(getattr(r, name))), name
    # no structure in kd = 0: X has no columns (common.Setup), the element loads are NaN
    assert r.X.shape == (101, 0)
    assert r.element_loads.shape == (101, 5, 6) and np.all(np.isnan(r.element_loads))
    # ground pivots stay put; the crank pin runs on its circle at a w
    assert np.abs(r.joint_pos[:, 0]).max() == 0 and np.abs(r.joint_vel[:, 3]).max() == 0
    assert np.allclose(np.hypot(*r.joint_pos[:, 1].T), A, atol=1e-15, rtol=0)
    assert np.allclose(np.hypot(*r.joint_vel[:, 1].T), A * 2 * np.pi, atol=1e-13, rtol=0)


def test_kinematic_results_go_to_bk1_to_bk4(tmp_path, fourbar_results):
    """Thesis 4.3: BK1-BK3 the coordinates, BK4 the joints; no X or loads in kd = 0."""
    from dames_core.io.results_files import write_bk
    paths = write_bk(fourbar_results, tmp_path, "fourbar")
    assert sorted(p.name for p in paths) == [f"fourbar.BK{i}" for i in (1, 2, 3, 4)]
    for i, name in ((1, "q"), (2, "qd"), (3, "qdd")):
        table = np.loadtxt(tmp_path / f"fourbar.BK{i}", comments=";")
        assert np.allclose(table[:, 1:], getattr(fourbar_results, name), rtol=1e-14, atol=0)
    joints = np.loadtxt(tmp_path / "fourbar.BK4", comments=";")
    assert np.allclose(joints[:, 1:11], fourbar_results.joint_pos.reshape(101, 10), rtol=1e-14)


# -- the slider-crank ----------------------------------------------------------------------
SA, SB, SE = 0.10, 0.30, 0.02     # crank, rod, offset of the slider line (examples/slider-crank)


def test_slider_follows_the_slider_crank_closed_form():
    """x = a cos th + sqrt(b^2 - (e - a sin th)^2), rod angle asin((e - a sin th) / b)."""
    r = run(example("slider-crank"))
    th = W * T + PHI10
    x = SA * sp.cos(th) + sp.sqrt(SB ** 2 - (SE - SA * sp.sin(th)) ** 2)
    rod = sp.asin((SE - SA * sp.sin(th)) / SB)
    assert_motion(r.t, (r.q[:, 2], r.qd[:, 2], r.qdd[:, 2]), x, 1e-9, "slider")
    assert_motion(r.t, (r.q[:, 1], r.qd[:, 1], r.qdd[:, 1]), rod, 1e-9, "rod")
    assert np.ptp(r.q[:, 2]) == pytest.approx(2 * SA, rel=0.01)   # stroke about 2a
    slider = r.joint_numbers.index(3)
    assert np.allclose(r.joint_pos[:, slider, 1], SE, atol=1e-14, rtol=0)  # on its line
    assert np.allclose(r.joint_vel[:, slider, 0], r.qd[:, 2], atol=1e-12, rtol=0)


# -- an element of varying length and orientation (the Coriolis term of eq. 11-12) ---------
INVERTED_SLIDER_CRANK = """\
; inverted slider-crank: crank a = 0.1 (phi1) pinned to a block sliding on a lever
; pivoted at (0.25, 0); the lever element 3 has length phi2 and orientation phi3
3 1 3 3 0.01 0.5 0 0 9.81 2.07e11 0 0
1 0.10 0 0.0 1 1 2 0 0 0 0 0 0 0.0 0 0.0 0 0.0 0.0
2 0.25 0 0.0 0 1 3 0 0 0 0 0 0 0.0 0 0.0 0 0.0 0.0
3 0.0 2 0.0 3 3 2 0 0 0 0 0 0 0.0 0 0.0 0 0.0 0.0
1 3 1 -3 -2
1 0 0 0
2 0 0 1 1
3 0 0 1 2
1.0 0.21 2.7
"""
# phi1 = 2 pi t + 1 written so that the user row's J-dot qd is not zero: quadratic in
# phi1 (dptc = 2 phi1'), and with a mixed term in phi1 and t (dptc = 1, and dpttc, the
# total time derivative of pttc, holds phi1')
CRANK_CODES = {
    "squared, derived": (True, "ntc=1\nnsc=0\ntc(1)=power(ti(1),2)-power(2*pi*tm+1,2)\n"
                               "return\n"),
    "squared, hand-written": (False, "ntc=1\nnsc=0\nif(nst=2)\ngoto 10\nendif\n"
                                     "tc(1)=power(ti(1),2)-power(2*pi*tm+1,2)\nptc(1,1)=2*ti(1)\n"
                                     "pttc(1)=-2*(2*pi*tm+1)*2*pi\ngoto 20\n10:\n"
                                     "dptc(1,1)=2*tiv(1)\ndpttc(1)=-8*pi*pi\n20:\nreturn\n"),
    "mixed, derived": (True, "ntc=1\nnsc=0\ntc(1)=(ti(1)-2*pi*tm-1)*(1+tm)\nreturn\n"),
    "mixed, hand-written": (False, "ntc=1\nnsc=0\nif(nst=2)\ngoto 10\nendif\n"
                                   "tc(1)=(ti(1)-2*pi*tm-1)*(1+tm)\nptc(1,1)=1+tm\n"
                                   "pttc(1)=ti(1)-2*pi*tm-1-2*pi*(1+tm)\ngoto 20\n10:\n"
                                   "dptc(1,1)=1\ndpttc(1)=tiv(1)-4*pi\n20:\nreturn\n"),
}


@pytest.mark.parametrize("derive, code", CRANK_CODES.values(), ids=CRANK_CODES.keys())
def test_lever_of_varying_length_and_angle_follows_its_closed_form(tmp_path, derive, code):
    """The lever from its pivot to the crank pin: z = a e^{i phi1} - d, phi2 = |z|,
    phi3 = arg z.  Its acceleration needs the Coriolis term 2 L' th' of J-dot qd, and
    the user row's dptc * qd + dpttc."""
    deck = tmp_path / "inverted.dat"
    deck.write_text(INVERTED_SLIDER_CRANK + "#uscons\n" + code + "#end\n")
    m = load(deck)
    m.settings.derive = derive
    r = run(m)
    th = W * T + 1
    zx, zy = sp.Rational(1, 10) * sp.cos(th) - sp.Rational(1, 4), sp.sin(th) / 10
    assert_motion(r.t, (r.q[:, 0], r.qd[:, 0], r.qdd[:, 0]), th, 1e-9, "crank")
    assert_motion(r.t, (r.q[:, 1], r.qd[:, 1], r.qdd[:, 1]), sp.sqrt(zx ** 2 + zy ** 2),
                  1e-9, "lever length")
    assert_motion(r.t, (r.q[:, 2], r.qd[:, 2], r.qdd[:, 2]), sp.atan2(zy, zx), 1e-9,
                  "lever angle", angle=True)
    assert np.abs(r.qd[:, 1]).max() > 0.5 and np.abs(r.qd[:, 2]).max() > 1   # both move


# -- thesis Example 4: the disk cam ----------------------------------------------------------
def cam_law():
    """Follower rise s(t) of thesis chapter V: dwell, cycloidal rise of h = 38.1 mm,
    dwell, cycloidal return (the standard return, see thesis-decks/NOTES.md), each
    over pi/2 of cam angle th = 2 pi t; phi1 = C + s with the base C = 0.032 m."""
    h, beta, th = sp.Rational(381, 10000), sp.pi / 2, 2 * sp.pi * T
    rise = h * ((th - beta) / beta - sp.sin(2 * sp.pi * (th - beta) / beta) / (2 * sp.pi))
    back = h * (1 - (th - 3 * beta) / beta + sp.sin(2 * sp.pi * (th - 3 * beta) / beta)
                / (2 * sp.pi))
    return [(0.0, 0.25, sp.Integer(0)), (0.25, 0.5, rise), (0.5, 0.75, h), (0.75, 1.0, back)]


def test_example4_follower_follows_the_cycloidal_cam_law():
    m = example("ex4-disk-cam")
    assert m.kind == "inverse"
    m.char.kd = 0                   # its kinematic part
    r = run(m)
    assert r.n == 201
    for lo, hi, s in cam_law():
        inside = (r.t >= lo - 1e-12) & (r.t <= hi + 1e-12)
        t = r.t[inside]
        assert_motion(t, (r.q[inside, 0], r.qd[inside, 0], r.qdd[inside, 0]), 0.032 + s,
                      1e-9, f"follower on [{lo}, {hi}]")
    assert np.allclose(r.q[:, 0] + r.q[:, 1], 0.140, atol=1e-15, rtol=0)   # tc(2)
    assert r.q[:, 0].max() == pytest.approx(0.032 + 0.0381, abs=1e-12)
    # the follower joint 2 moves along x by the follower's law
    j2 = r.joint_numbers.index(2)
    assert np.allclose(r.joint_acc[:, j2, 0], r.qdd[:, 0], atol=1e-12, rtol=0)
    # the thesis's hand-written pttc (return) and dpttc (rise) are wrong; DAMES says so
    # and uses the derivatives it derived from tc
    assert any("pttc(1)" in w for w in r.warnings)


# -- thesis Example 5: the 3-R mixed-loop robot ------------------------------------------------
def test_example5_end_effector_stays_on_its_circle_with_phi4_zero():
    m = example("ex5-3r-robot")
    m.char.kd = 0
    r = run(m)
    assert r.n == 81
    j7, j8 = (r.joint_numbers.index(j) for j in (7, 8))
    rel = r.joint_pos[:, j7] - r.joint_pos[:, j8]
    assert np.abs(np.hypot(*rel.T) - 12.0).max() < 1e-9
    assert np.abs(r.q[:, 3]).max() < 1e-12 and np.abs(r.qd[:, 3]).max() < 1e-12
    assert np.abs(r.qdd[:, 3]).max() < 1e-12
    # the circle is traced by phi3 = pi/2 + 2 pi sin(0.3927 t) (tc(1)) ...
    phi3 = 2 * sp.pi * sp.sin(sp.Float("0.3927") * T) + sp.Float("1.5708")
    assert_motion(r.t, (r.q[:, 2], r.qd[:, 2], r.qdd[:, 2]), phi3, 1e-9, "phi3")
    # ... so joint 7 moves on it: velocity tangent, centripetal acceleration v^2 / 12
    v, a = r.joint_vel[:, j7], r.joint_acc[:, j7]
    assert np.abs(np.einsum("ij,ij->i", rel, v)).max() < 1e-9
    assert np.allclose(np.hypot(*v.T), 12.0 * np.abs(r.qd[:, 2]), atol=1e-9, rtol=0)
    assert np.allclose(np.einsum("ij,ij->i", rel, a) / 12.0, -np.hypot(*v.T) ** 2 / 12.0,
                       atol=1e-8, rtol=0)
    # the robot's own joints move a lot (the check above is not trivial)
    assert np.ptp(r.q[:, 0]) > 0.5 and np.ptp(r.q[:, 2]) > 6


# -- failures ----------------------------------------------------------------------------------
def slider_driven(x_of_tm):
    """The slider-crank example driven by its slider (phi3) instead of its crank."""
    m = example("slider-crank")
    m.code.uscons = f"ntc=1\nnsc=0\ntc(1)={x_of_tm}-ti(3)\nreturn\n"
    return m


def test_driving_the_slider_through_a_dead_centre_fails_as_singular():
    """The slider's motion is that of the crank at 2 pi rad/s passing the inner dead
    centre (crank and rod folded, th = pi + asin(e / (b - a))) exactly at t = 0.25."""
    th = "(pi+asin(0.02/0.2)+2*pi*(tm-0.25))"
    m = slider_driven(f"0.1*cos({th})+sqrt(0.09-power(0.02-0.1*sin({th}),2))")
    th0 = np.pi + np.arcsin(0.1) - 0.5 * np.pi
    m.estimates = [th0, np.arcsin((SE - SA * np.sin(th0)) / SB) + 0.01, 0.28]
    with pytest.raises(AnalysisFailure) as info:
        run(m)
    exc = info.value
    text = str(exc)
    assert exc.time == pytest.approx(0.25)
    assert "t = 0.25" in text and "singular" in text and "toggle or dead-centre" in text
    assert "condition number" in text and exc.details["condition"] > 1e8
    assert exc.details["coordinates"] == ["phi1", "phi2"]     # crank and rod fold
    assert "phi1, phi2" in text and "tc(1)" in text
    p = exc.partial
    assert p.partial and p.n == 25 and p.t[-1] == pytest.approx(0.24)
    assert np.all(np.isfinite(p.qdd))
    # the rows before the failure are good: the slider is where it was driven
    th_t = np.pi + np.arcsin(0.1) + 2 * np.pi * (p.t - 0.25)
    x = SA * np.cos(th_t) + np.sqrt(SB ** 2 - (SE - SA * np.sin(th_t)) ** 2)
    assert np.abs(p.q[:, 2] - x).max() < 1e-12


def test_driving_the_slider_beyond_its_reach_fails_where_it_cannot_assemble():
    """x = 0.3 + 0.2 t passes the reach sqrt((a + b)^2 - e^2) = 0.39950 at t = 0.4975."""
    with pytest.raises(AnalysisFailure) as info:
        run(slider_driven("0.3+0.2*tm"))
    exc = info.value
    text = str(exc)
    assert exc.time == pytest.approx(0.5)
    assert ("did not converge" in text and "worst equation loop 1" in text
            and "History: it" in text) or ("singular" in text and "phi1" in text)
    assert exc.partial.n == 50 and exc.partial.t[-1] == pytest.approx(0.49)


def test_a_crank_driven_past_its_limit_position_fails_where_it_cannot_assemble():
    """With a 0.28 m crank the four-bar is a triple rocker (s + l = 0.68 > p + q = 0.65):
    coupler and rocker stretch out when |crank pin - rocker pivot| = b + c, at crank angle
    acos((a^2 + d^2 - (b + c)^2) / (2 a d)) = 2.5354 rad, t = 0.32396."""
    m = example("fourbar")
    m.elements[0].cl = 0.28
    m.estimates = [0.5, 0.31, 0.93]
    with pytest.raises(AnalysisFailure) as info:
        run(m)
    exc = info.value
    text = str(exc)
    assert exc.time == pytest.approx(0.33)
    assert ("did not converge" in text and "worst equation loop 1" in text) or \
        ("singular" in text and "phi2, phi3" in text)
    p = exc.partial
    assert p.n == 33 and p.t[-1] == pytest.approx(0.32)
    reach = np.hypot(*(p.joint_pos[:, 1] - p.joint_pos[:, 3]).T)     # |joint 2 - joint 4|
    assert np.all(reach < B + C) and reach[-1] > 0.99 * (B + C)


def test_estimates_on_one_line_give_a_singular_jacobian_in_newton():
    """All links sketched along x: no x-row can be corrected (the row of loop 1 x is 0)."""
    m = example("fourbar")
    m.estimates = [0.0, 0.0, 0.0]
    with pytest.raises(ModelError, match="the initial estimates put loop 1 in a singular position"):
        run(m)                      # validation sees it at the estimates ...
    with pytest.raises(AnalysisFailure) as info:
        next(kinematic.solve(unchecked(m), options_for(m, {})))   # ... and so does the analysis
    text = str(info.value)
    assert "t = 0: the Jacobian is singular during the position solve" in text
    assert info.value.details["equations"] == ["loop 1 x"]
    assert info.value.details["coordinates"] == ["phi2", "phi3"]   # null vector (0, c, b)


def test_newton_limits_are_the_users_and_failures_name_the_worst_equation():
    m = example("fourbar")
    m.estimates = [0.5, 2.0, 0.5]        # far off
    with pytest.raises(AnalysisFailure) as info:
        run(m, max_iterations=2)
    text = str(info.value)
    assert info.value.time == 0.0 and "did not converge in 2 iterations" in text
    assert "it 1:" in text and "it 2:" in text and "worst equation loop 1" in text
    assert info.value.partial.n == 0
    assert run(m, tolerance=1e-12).n == 101     # the same estimates do converge


@pytest.mark.parametrize("code, what, counts", [
    ("ntc=0\nnsc=0\n", "too few constraints", "2 equations (2 loop, 0 tc, 0 sc) for 3 unknown"),
    ("ntc=1\nnsc=1\ntc(1)=2*pi*tm+0.5-ti(1)\nsc(1)=ti(2)-ti(3)\n", "too many constraints",
     "4 equations (2 loop, 1 tc, 1 sc) for 3 unknown"),
])
def test_constraint_counts_must_match_the_coordinates(code, what, counts):
    m = example("fourbar")
    m.code.uscons = code + "return\n"
    gen = kinematic.solve(unchecked(m), options_for(m, {}))
    with pytest.raises(AnalysisFailure) as info:
        next(gen)
    assert what in str(info.value) and counts in str(info.value)
    assert "M = 2q + h + w" in str(info.value) and info.value.partial.n == 0
    with pytest.raises(ModelError, match="the equations do not match the unknowns"):
        run(m)                      # validation finds it before the run


def test_user_code_errors_and_cancel_keep_the_rows_computed():
    m = example("fourbar")
    m.code.uscons = "ntc=1\nnsc=0\ntc(1)=2*pi*tm+0.5-ti(1)+0*sqrt(0.305-tm)\nreturn\n"
    with pytest.raises(EvaluationError) as info:
        run(m)
    assert "tm = 0.31" in str(info.value) and info.value.partial.n == 31
    gen = kinematic.solve(assembly_of(example("fourbar")), options_for(m, {}))
    for _ in range(5):
        p = next(gen)
    assert p.step == 5 and p.total == 101 and p.time == pytest.approx(0.04)
    with pytest.raises(Cancelled) as info:
        gen.throw(Cancelled())
    assert info.value.partial.n == 5 and info.value.partial.partial


def test_solve_configuration_returns_the_jacobian_at_the_solved_position():
    """The J and F_t handed back are those at the returned q (so callers may skip the
    re-evaluation): equal to a fresh evaluation there, with F = 0 to the tolerance."""
    from dames_core.analyses.common import Setup
    m = example("slider-crank")
    setup = Setup(assembly_of(m), options_for(m, {}), kind="kinematic")
    kin = setup.kinematics()
    q, J, Ft = kin.solve_configuration(0.3, np.array(m.initial_coordinates(), float))
    F, J_fresh, Ft_fresh = setup.system.evaluate(0.3, q.copy(), np.zeros_like(q))
    assert np.abs(F).max() < 1e-9
    assert np.array_equal(J, J_fresh) and np.array_equal(Ft, Ft_fresh)
    # and the velocity solved with it is the one solved from scratch
    assert np.allclose(kin.solve_velocity(0.3, q, J=J, Ft=Ft), kin.solve_velocity(0.3, q),
                       rtol=0, atol=1e-12)


@pytest.mark.parametrize("kd, kind", [(0, "kinematic"), (1, "inverse"), (2, "static"),
                                      (3, "equilibrium")])
def test_a_model_without_coordinates_runs_every_analysis(kd, kind):
    """nco = 0 (a clamped cantilever at 30 deg, a tip mass): nothing to solve, no crash;
    the tip stays where its element puts it, and the statics see its weight."""
    from dames_core.model import Characteristic, Element, Joint, Model
    m = Model(char=Characteristic(nel=1, nco=0, nj=2, dt=0.1, tt=0.3, kd=kd, gr=9.81,
                                  el=2e11),
              elements=[Element(ne=1, cl=2.0, alc=30.0, nii=1, nti=2, N=(4, 4, 4, 1, 2, 3),
                                ar=1e-4, ami=1e-8)],
              joints=[Joint(jn=1, path=[]), Joint(jn=2, xma=5.0, path=[1])])
    r = run(m)
    assert r.kind == kind and r.q.shape[1] == 0
    tip = 2.0 * np.array([np.cos(np.pi / 6), np.sin(np.pi / 6)])
    assert np.allclose(r.joint_pos[:, 1], tip, rtol=0, atol=1e-12)
    if kind in ("inverse", "static"):
        # the tip's weight is the load at the element's free end (axes x', y' = x, y),
        # the clamp's moment is m g times the lever arm 2 cos 30 deg
        Pe = r.element_loads[-1, 0]
        assert Pe[3:] == pytest.approx([0.0, 0.0, -5.0 * 9.81], abs=1e-9)
        assert abs(Pe[0]) == pytest.approx(5.0 * 9.81 * tip[0], rel=1e-9)
