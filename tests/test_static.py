"""Static analysis (kd = 2) through the API: the portal example, gravity, constraints."""
from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from dames_core import api
from dames_core.errors import AnalysisFailure
from dames_core.model import CodeSections

from conftest import EXAMPLES
from checks import assert_results_equilibrium
from models import beam_model

E, A, I, L, G = 2e11, 1e-3, 1e-6, 2.0, 9.81


def portal_by_castigliano(H, V, h, b, E, A, I):
    """Pinned-base portal, H along x and V down at both corners: energy solution.

    The horizontal reaction X at joint 4 is redundant: dU/dX = 0; the sway of corner 2
    is dU/dH (Castigliano), with bending and axial energy (Euler-Bernoulli).
    """
    Hs, Xs, s, x = sp.symbols("H X s x")
    V1 = V - h * Hs / b                   # vertical reactions from the moment balance
    V4 = V + h * Hs / b
    M_beam = -x * V1 - h * (Hs + Xs) + x * V
    U = (sp.integrate((s * (Hs + Xs)) ** 2, (s, 0, h)) + sp.integrate((s * Xs) ** 2, (s, 0, h))
         + sp.integrate(M_beam ** 2, (x, 0, b))) / (2 * E * I) \
        + (V1 ** 2 * h + V4 ** 2 * h + Xs ** 2 * b) / (2 * E * A)
    Xsol = sp.solve(sp.diff(U, Xs), Xs)[0]
    sway = sp.diff(U, Hs).subs(Xs, Xsol)
    num = {Hs: H}
    return float(Xsol.subs(num)), float(sway.subs(num)), float(V1.subs(num)), \
        float(V4.subs(num))


def test_portal_frame_example_against_castigliano():
    model = api.load(EXAMPLES / "portal-frame.dat")
    res = api.run(model)
    assert res.kind == "static" and res.n == 1 and res.t[0] == 0.0
    X4, sway, V1, V4 = portal_by_castigliano(1e4, 5e4, 3.0, 4.0, 2.1e11, 5.4e-3, 3.7e-5)
    labels = res.extra_labels["X"]
    assert res.X[0, labels.index(3)] == pytest.approx(sway, rel=1e-9)
    R = dict(zip(res.extra_labels["reactions"], res.extras["reactions"][0]))
    assert R["R9 (x' at joint 4)"] == pytest.approx(X4, rel=1e-9)
    assert R["R9 (x' at joint 1)"] == pytest.approx(-1e4 - X4, rel=1e-9)
    assert R["R9 (y' at joint 1)"] == pytest.approx(V1, rel=1e-9)
    assert R["R9 (y' at joint 4)"] == pytest.approx(V4, rel=1e-9)
    # the columns are pinned: no moment at their feet
    nat = res.extras["natural_loads"][0].reshape(3, 3)
    assert abs(nat[0, 1]) < 1e-6 and abs(nat[2, 1]) < 1e-6
    assert_results_equilibrium(model, res, usl_of=lambda i: {3: 1e4, 4: -5e4, 7: -5e4})


def gravity_beam(n=4, m=3.0, alc=0.0, code="ntc=0\nnsc=0\nreturn\n", nco=0, estimates=()):
    model = beam_model(n, L, E, A, I, alc=alc)
    model.char.kd, model.char.gr, model.char.nco = 2, G, nco
    model.joints[-1].xma = m
    model.estimates = list(estimates)
    model.code = CodeSections(uscons=code)
    return model


def test_cantilever_under_its_tip_weight():
    model = gravity_beam()
    res = api.run(model)
    uy = res.X[0, res.extra_labels["X"].index(12)]
    assert uy == pytest.approx(-3.0 * G * L ** 3 / (3 * E * I), rel=1e-10)
    R = dict(zip(res.extra_labels["reactions"], res.extras["reactions"][0]))
    assert R["R13 (y' at joint 1)"] == pytest.approx(3.0 * G, rel=1e-10)
    assert R["R13 (rotation at joint 1)"] == pytest.approx(3.0 * G * L, rel=1e-10)
    assert_results_equilibrium(model, res)


def test_static_solves_the_constraints_first():
    """The beam's angle is a coordinate fixed by tc(1): solved from the estimate 0.3."""
    model = gravity_beam(alc=0.0, code="ntc=1\nnsc=0\ntc(1)=0.5-ti(1)\nreturn\n", nco=1,
                         estimates=[0.3])
    for e in model.elements:
        e.ialv = 1
        e.igiv = e.igtv = 1                  # the freedom axes turn with the beam
    res = api.run(model)
    assert res.q[0, 0] == pytest.approx(0.5, abs=1e-12)
    W = 3.0 * G
    # along the axes at 0.5 rad: the weight's normal part bends, its axial part stretches
    ux = res.X[0, res.extra_labels["X"].index(11)]
    uy = res.X[0, res.extra_labels["X"].index(12)]
    assert uy == pytest.approx(-W * np.cos(0.5) * L ** 3 / (3 * E * I), rel=1e-10)
    assert ux == pytest.approx(-W * np.sin(0.5) * L / (E * A), rel=1e-10)
    assert np.allclose(res.joint_pos[0, -1], L * np.array([np.cos(0.5), np.sin(0.5)]))
    assert_results_equilibrium(model, res)


def test_static_mechanism_fails_with_the_freedoms_named():
    model = gravity_beam(n=2)
    model.elements[0].N = (7, 8, 8, 1, 2, 3)        # a pin at joint 1: it turns
    with pytest.raises(AnalysisFailure) as info:
        api.run(model)
    assert "7" in str(info.value) and "not restrained" in str(info.value)
    assert set(info.value.details["freedoms"]) >= {7, 1, 4, 3, 6}
    assert info.value.partial is not None and info.value.partial.n == 0


def test_loads_on_held_freedoms_go_to_their_reactions():
    """usl on a primary (held) freedom: its support takes it; the restrained number
    shared by several supports cannot take a usl (warned, ignored); unknown: warned."""
    from dames_core.model import PrimaryCoordinate
    model = gravity_beam(n=2, m=0.0, nco=1, code="ntc=0\nnsc=0\nreturn\n")
    model.code.usload = "usl(1)=250\nusl(7)=1e3\nusl(99)=1\nreturn\n"
    for e in model.elements:
        e.ialv = 1
    model.char.npc = 1
    # joint 2's rotation (freedom 1) is primary, so held
    model.primaries = [PrimaryCoordinate(k=1, ti=0.0, npf=1, elements=[1, 2])]
    res = api.run(model)
    assert 1 not in res.extra_labels["X"]
    R = dict(zip(res.extra_labels["reactions"], res.extras["reactions"][0]))
    assert R.pop("R1 (rotation at joint 2)") == pytest.approx(-250.0, rel=1e-12)
    assert np.abs(list(R.values())).max() < 1e-9      # the others carry nothing
    assert np.abs(res.X).max() < 1e-18
    text = " ".join(res.warnings)
    assert "usl(7)" in text and "usl(99)" in text
    assert_results_equilibrium(model, res, usl_of=lambda i: {1: 250.0})
