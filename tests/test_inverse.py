"""Inverse dynamics (kd = 1, npc = 0): driving loads against closed forms and energy."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from dames_core import api
from dames_core.model import Characteristic, CodeSections, Element, Joint, Loop, Model

from checks import assert_results_equilibrium

G = 9.81


def crank_model(r=0.3, m=2.0, I=0.05, law="0.4*tm+1.5*tm*tm+0.3*sin(4*tm)", tt=1.0):
    """One crank (element 1, angle phi1) driven by tc(1); mass m and inertia I at its tip."""
    code = CodeSections(uscons=f"ntc=1\nnsc=0\ntc(1)={law}-ti(1)\nreturn\n")
    return Model(
        char=Characteristic(nel=1, nl=0, nco=1, nj=2, dt=0.05, tt=tt, kd=1, gr=G,
                            el=2e11, npc=0),
        elements=[Element(ne=1, cl=r, ialv=1, nii=1, nti=2, N=(4, 4, 4, 1, 2, 3),
                          ar=1e-3, ami=1e-7)],
        joints=[Joint(jn=1), Joint(jn=2, xma=m, xmoi=I, path=[1])],
        estimates=[0.0], code=code)


def test_crank_torque_closed_form():
    r, m, I = 0.3, 2.0, 0.05
    model = crank_model(r, m, I)
    res = api.run(model)
    t = sp.Symbol("t")
    phi = 0.4 * t + 1.5 * t ** 2 + 0.3 * sp.sin(4 * t)
    f = sp.lambdify(t, [phi, sp.diff(phi, t, 2)], "numpy")
    ph, phdd = (np.asarray(a, float) * np.ones_like(res.t) for a in f(res.t))
    expect = m * r ** 2 * phdd + I * phdd + m * G * r * np.cos(ph)
    assert res.kind == "inverse" and res.n == 21
    assert res.extra_labels["driving_loads"] == ["T at joint 1 (rotation 4, element 1)"]
    assert np.allclose(res.q[:, 0], ph, atol=1e-9)
    torque = res.extras["driving_loads"][:, 0]
    assert np.allclose(torque, expect, rtol=1e-9, atol=1e-9 * np.abs(expect).max())
    # the motor torque is the moment N1 of element 1 at its restrained rotation
    assert np.allclose(res.element_loads[:, 0, 0], torque, rtol=1e-12)
    assert res.extra_labels["X"] == [1, 2, 3]
    assert_results_equilibrium(model, res)


def slider_crank_model(r=0.1, ell=0.35, m2=0.8, m3=1.5, I3=0.02, F=-40.0):
    """Crank 1 (phi1, prescribed), coupler 2 (phi2), slider 3 on the x axis (x = phi3).

    Element 3 (virtual) is the slider's guide: the loop is 1 + 2 - 3 = 0.  Pins at
    joints 2 and 3, the slider's y' restrained.  Mass m2 at the crank pin, m3 and the
    coupler's inertia I3 at the slider (joint 3's path ends with element 2), and a
    gas force F on the slider along x (usl(6)).
    """
    R = 7
    code = CodeSections(uscons="ntc=1\nnsc=0\ntc(1)=2+3*tm+2*tm*tm-ti(1)\nreturn\n",
                        usload=f"usl(6)={F}\nreturn\n")
    els = [Element(ne=1, cl=r, ialv=1, nii=1, nti=2, N=(R, R, R, 1, 2, 3), ar=1e-3, ami=1e-7),
           Element(ne=2, cl=ell, ialv=2, nii=2, nti=3, N=(4, 2, 3, 5, 6, R), ar=1e-3,
                   ami=1e-7),
           Element(ne=3, ivl=3, nii=1, nti=3)]
    phi1 = 2.0
    phi2 = -np.arcsin(r * np.sin(phi1) / ell)
    x3 = r * np.cos(phi1) + ell * np.cos(phi2)
    return Model(
        char=Characteristic(nel=3, nl=1, nco=3, nj=3, dt=0.02, tt=0.6, kd=1, gr=G, el=2e11),
        elements=els, loops=[Loop(ln=1, elements=[1, 2, -3])],
        joints=[Joint(jn=1), Joint(jn=2, xma=m2, path=[1]),
                Joint(jn=3, xma=m3, xmoi=I3, path=[1, 2])],
        estimates=[phi1, phi2 + 0.01, x3 + 0.01], code=code)


def test_slider_crank_torque_by_virtual_work():
    r, ell, m2, m3, I3, F = 0.1, 0.35, 0.8, 1.5, 0.02, -40.0
    model = slider_crank_model(r, ell, m2, m3, I3, F)
    res = api.run(model)
    # independent kinematics: closed form of the slider crank, differentiated by sympy
    t = sp.Symbol("t")
    p1 = 2 + 3 * t + 2 * t ** 2
    p2 = -sp.asin(r * sp.sin(p1) / ell)
    B = sp.Matrix([r * sp.cos(p1), r * sp.sin(p1)])
    C = B + ell * sp.Matrix([sp.cos(p2), sp.sin(p2)])
    exprs = [B.diff(t), B.diff(t, 2), C.diff(t), C.diff(t, 2), p1.diff(t), p2.diff(t),
             p2.diff(t, 2)]
    f = sp.lambdify(t, exprs, "numpy")
    torque = []
    for tk in res.t:
        vB, aB, vC, aC, w1, w2, al2 = (np.asarray(e, float).ravel() for e in f(tk))
        # virtual power: tau w1 = sum m (a + g y) . v + I al2 w2 - F vC_x
        power = (m2 * (aB + [0, G]) @ vB + m3 * (aC + [0, G]) @ vC + I3 * al2 * w2
                 - F * vC[0])
        torque.append(power[0] / w1[0] if np.ndim(power) else power / w1)
    torque = np.ravel(torque)
    got = res.extras["driving_loads"][:, 0]
    assert np.allclose(got, torque, rtol=1e-8, atol=1e-8 * np.abs(torque).max())
    assert_results_equilibrium(model, res, usl_of=lambda i: {6: F})


def cam_law(t):
    """phi1 and its second derivative of thesis Example 4's cam (cycloidal rise/return)."""
    th = 2 * np.pi * t
    x, a = np.full_like(t, 0.032), np.zeros_like(t)
    rise = (t > 0.25) & (t < 0.5)
    x[rise] += 0.0762 / np.pi * (th[rise] - np.pi / 2) - 0.0762 / (4 * np.pi) * np.sin(
        4 * th[rise] - 2 * np.pi)
    a[rise] = 0.0762 * 16 * np.pi * np.sin(8 * np.pi * t[rise] - 2 * np.pi)
    dwell = (t >= 0.5) & (t <= 0.75)
    x[dwell] += 0.0381
    ret = (t > 0.75) & (t <= 1.0)
    x[ret] += 0.0381 * (1 - (th[ret] - 1.5 * np.pi) / (np.pi / 2) + np.sin(
        4 * th[ret] - 6 * np.pi) / (2 * np.pi))
    a[ret] = -0.0381 * 32 * np.pi * np.sin(8 * np.pi * t[ret] - 6 * np.pi)
    return x, a


def test_example4_axial_force_of_the_follower(deck):
    """Element 1's axial force: its share of the spring force and the follower's m x''.

    Freedom 1 (joint 2, along x) is held by element 1 (the follower, length phi1) and
    element 2 (the spring's element, length phi2), both elastic (A = 0.01), so the load
    usl(1) - m x'' splits by their axial stiffnesses EA/L: element 1 takes phi2/0.14 of it.
    With element 2 virtual, element 1 takes all: N1 = usl(1) - m x'' (tension positive).
    """
    model = api.load(deck("ex4"))
    res = api.run(model)
    x, a = cam_law(res.t)
    assert np.allclose(res.q[:, 0], x, atol=1e-9)
    assert np.allclose(res.qdd[:, 0], a, atol=1e-6)
    spring = -500 * (res.q[:, 1] - 0.108)
    P1 = spring - 1.0 * a
    N1 = res.extras["natural_loads"][:, 0]
    assert np.allclose(N1, res.q[:, 1] / 0.14 * P1, rtol=1e-9, atol=1e-6)
    assert np.allclose(res.element_loads[:, 0, 4], N1, rtol=1e-12, atol=1e-12)
    R = dict(zip(res.extra_labels["reactions"], res.extras["reactions"].T))
    assert np.allclose(R["R2 (y' at joint 2)"], 1.0 * 9.81)       # the follower's weight
    assert np.allclose(R["R2 (x' at joint 1)"] + R["R2 (x' at joint 3)"], -P1, atol=1e-9)
    assert_results_equilibrium(model, res, usl_of=lambda i: {1: spring[i]})

    model.elements[1].ar = model.elements[1].ami = 0.0      # the spring as a load only
    model.elements[1].N = (0, 0, 0, 0, 0, 0)
    model.elements[0].N = (2, 2, 2, 2, 1, 2)
    res2 = api.run(model)
    assert np.allclose(res2.extras["natural_loads"][:, 0], P1, rtol=1e-9, atol=1e-9)
    assert_results_equilibrium(model, res2, usl_of=lambda i: {1: spring[i]})


def test_example5_actuator_power_is_the_rate_of_energy(deck):
    """T1 phi1' + T3 (phi2' - phi1') + T7 (phi6' - phi1') = d/dt (KE + PE) at every step."""
    model = api.load(deck("ex5"))
    res = api.run(model)
    assert res.n == 81
    m = np.array([j.xma for j in model.joints])
    I = np.array([j.xmoi for j in model.joints])
    # joint inertias turn with element 1 (joint 2) and element 2 (joint 3): phi1
    v, a = res.joint_vel, res.joint_acc
    w1, al1 = res.qd[:, 0], res.qdd[:, 0]
    dE = (np.einsum("j,tjk,tjk->t", m, v, a) + (I[1] + I[2]) * w1 * al1
          + 386.0 * np.einsum("j,tj->t", m, v[:, :, 1]))
    T1 = res.extras["driving_loads"][:, 0]
    T3 = res.element_loads[:, 2, 0]       # element 3's moment at the shared rotation 4
    T7 = res.element_loads[:, 6, 0]       # element 7's moment there
    power = T1 * w1 + T3 * (res.qd[:, 1] - w1) + T7 * (res.qd[:, 5] - w1)
    scale = np.abs(T1 * w1).max() + np.abs(T3 * (res.qd[:, 1] - w1)).max()
    assert np.abs(power - dE).max() <= 1e-9 * scale
    assert np.abs(dE).max() > 1e-2 * scale             # the test is not 0 = 0
    assert_results_equilibrium(model, res)
    # the virtual elements 8 and 9 carry no loads
    assert np.all(res.element_loads[:, 7:9] == 0)


@pytest.mark.parametrize("name, stem", [("ex4-disk-cam.dames", "ex4"),
                                         ("ex5-3r-robot.dames", "ex5")])
def test_shipped_thesis_examples_run_as_inverse_dynamics(deck, name, stem):
    from conftest import EXAMPLES
    shipped = api.run(api.load(EXAMPLES / name))
    thesis = api.run(api.load(deck(stem)))
    assert shipped.kind == "inverse" and not shipped.partial
    assert np.allclose(shipped.element_loads, thesis.element_loads, rtol=1e-12, atol=1e-12)
    assert np.allclose(shipped.extras["reactions"], thesis.extras["reactions"], rtol=1e-12)


def test_cancel_keeps_the_rows_done():
    from dames_core.errors import Cancelled
    with pytest.raises(Cancelled) as info:
        api.run(crank_model(), cancel=lambda: True)
    part = info.value.partial
    assert part.partial and part.n == 1
    assert part.extras["driving_loads"].shape == (1, 1)
    assert np.isfinite(part.extras["driving_loads"]).all()


def test_failure_carries_partial_results():
    """A crank that shrinks to zero length: the structure fails, the rows before stay."""
    model = crank_model()
    model.elements[0].ivl, model.char.nco = 2, 2
    model.estimates = [0.0, 0.1]
    model.code.uscons = ("ntc=2\nnsc=0\ntc(1)=0.4*tm-ti(1)\ntc(2)=0.2-0.5*tm-ti(2)\n"
                         "return\n")          # L = 0.3 + phi2 reaches 0 at t = 1.0
    model.char.tt = 1.2
    from dames_core.errors import AnalysisFailure
    with pytest.raises(AnalysisFailure) as info:
        api.run(model)
    assert "element(s) 1" in str(info.value) and info.value.time == pytest.approx(1.0)
    assert info.value.partial.n == 20


def test_overflowing_loads_fail_instead_of_writing_nan_displacements():
    """Example 5 under a gravity near the float limit: the displacements overflow.  They
    used to reach the results as NaN, with the element loads' NaN shown as 0."""
    from conftest import EXAMPLES
    from dames_core.errors import AnalysisFailure
    m = api.load(EXAMPLES / "ex5-3r-robot.dames")
    m.char.gr = 1.7e308
    with np.errstate(all="ignore"), pytest.raises(AnalysisFailure) as info:
        api.run(m)
    assert "not finite" in str(info.value) and info.value.time == 0.0
    assert info.value.details["freedoms"][:3] == [1, 2, 3]
