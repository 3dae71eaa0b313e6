"""Diagrams on the structure (dames_core.diagrams) against closed forms and an
independent direct-stiffness solution of the portal frame."""
from __future__ import annotations

import numpy as np
import pytest

from dames_core import api
from dames_core.assembly import prepare
from dames_core.diagrams import StructureDiagrams, diagrams, end_forces, has_diagrams
from dames_core.errors import DamesError
from dames_core.model import CodeSections

from conftest import EXAMPLES
from checks import DEG
from models import A, E, I, L, beam_model


def static_run(model, usl: dict):
    """A static run (kd = 2, no gravity) of ``model`` under the loads usl(i) = v."""
    model.char.kd, model.char.gr = 2, 0.0
    body = "".join(f"usl({i})={float(v)!r}\n" for i, v in usl.items())
    model.code = CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload=body + "return\n",
                              drive="return\n")
    res = api.run(model)
    return res, prepare(model)[1]


@pytest.mark.parametrize("n", [1, 3])
def test_cantilever_tip_load(n):
    """Moment P L at the clamp, 0 at the tip, linear; shear P; normal force 0."""
    P = 1000.0
    res, asm = static_run(beam_model(n, L, E, A, I), {3 * n: P})
    d = diagrams(res, asm)
    x = np.concatenate([d.start[:, 0], d.end[-1:, 0]])      # the element ends, 0..L
    M = np.append(d.M[:, 0], d.M[-1, 1])
    assert np.allclose(M, P * (L - x), rtol=0, atol=1e-9 * P * L)
    assert np.allclose(d.M[:-1, 1], d.M[1:, 0], rtol=1e-12)  # continuous at the joints
    assert d.M[0, 0] == pytest.approx(P * L, rel=1e-12)
    assert np.allclose(d.V, P, rtol=1e-12)
    assert np.allclose(d.N, 0.0, atol=1e-9 * P)
    # dM/dx = -V on every element
    assert np.allclose((d.M[:, 1] - d.M[:, 0]) / d.length, -d.V, rtol=1e-12)
    hi, lo = d.extreme("M")
    assert (hi[0], hi[1]) == (0, 0) and hi[2] == pytest.approx(P * L, rel=1e-12)
    # the clamp's reactions: -P along y, -P L as a moment, at joint 1 (the origin)
    R = d.reactions
    k = R.labels.index(f"R{3 * n + 1} (y' at joint 1)")
    assert R.force[k] == pytest.approx([0.0, -P], abs=1e-9 * P)
    assert R.position[k] == pytest.approx([0.0, 0.0])
    m = R.labels.index(f"R{3 * n + 1} (rotation at joint 1)")
    assert R.moment[m] and R.value[m] == pytest.approx(-P * L, rel=1e-10)
    assert not R.direction[m].any()


def test_simply_supported_beam_midspan_load_two_elements():
    """A triangle with P L / 4 at mid-span (sagging positive), 0 at the supports; the
    shear +-P/2 (V = f_t . n: dM/dx = -V); the reactions P/2 up."""
    P = 1200.0
    res, asm = static_run(beam_model(2, L, E, A, I, base="pinned", tip="roller"), {3: -P})
    d = diagrams(res, asm)
    assert d.M[0] == pytest.approx([0.0, P * L / 4], abs=1e-9 * P * L)
    assert d.M[1] == pytest.approx([P * L / 4, 0.0], abs=1e-9 * P * L)
    assert d.V == pytest.approx([-P / 2, P / 2], rel=1e-12)
    assert d.moment([0.5])[:, 0] == pytest.approx([P * L / 8, P * L / 8], rel=1e-12)
    R = d.reactions
    ups = [R.value[i] for i, lab in enumerate(R.labels) if "y'" in lab]
    assert sorted(ups) == pytest.approx([P / 2, P / 2], rel=1e-12)


def portal_by_direct_stiffness(H, V, h, b, E, A, I):
    """The portal of examples/portal-frame.dat (pinned bases 1 and 4, corners 2 and 3)
    by the textbook frame element in global (u, v, theta) freedoms: the end moments
    acting on each element, (initial, terminal), counter-clockwise."""
    xy = {1: (0.0, 0.0), 2: (0.0, h), 3: (b, h), 4: (b, 0.0)}
    members = [(1, 2), (2, 3), (4, 3)]
    K = np.zeros((12, 12))
    mats = []
    for i, j in members:
        (x1, y1), (x2, y2) = xy[i], xy[j]
        ell = np.hypot(x2 - x1, y2 - y1)
        c, s = (x2 - x1) / ell, (y2 - y1) / ell
        a, k = E * A / ell, E * I / ell ** 3
        kl = np.array([[a, 0, 0, -a, 0, 0],
                       [0, 12 * k, 6 * k * ell, 0, -12 * k, 6 * k * ell],
                       [0, 6 * k * ell, 4 * k * ell ** 2, 0, -6 * k * ell, 2 * k * ell ** 2],
                       [-a, 0, 0, a, 0, 0],
                       [0, -12 * k, -6 * k * ell, 0, 12 * k, -6 * k * ell],
                       [0, 6 * k * ell, 2 * k * ell ** 2, 0, -6 * k * ell, 4 * k * ell ** 2]])
        T = np.zeros((6, 6))
        for o in (0, 3):
            T[o:o + 2, o:o + 2] = [[c, s], [-s, c]]
            T[o + 2, o + 2] = 1.0
        dofs = [3 * (i - 1) + m for m in range(3)] + [3 * (j - 1) + m for m in range(3)]
        K[np.ix_(dofs, dofs)] += T.T @ kl @ T
        mats.append((kl, T, dofs))
    F = np.zeros(12)
    F[3], F[4], F[7] = H, -V, -V
    free = [k for k in range(12) if k not in (0, 1, 9, 10)]
    u = np.zeros(12)
    u[free] = np.linalg.solve(K[np.ix_(free, free)], F[free])
    return np.array([(kl @ T @ u[dofs])[[2, 5]] for kl, T, dofs in mats])


def test_portal_frame_column_and_beam_moments():
    """examples/portal-frame.dat: every end moment against the direct-stiffness solution
    (the diagram's M(0) = -P1 and M(L) = P4 of the end moments on the element)."""
    model = api.load(EXAMPLES / "portal-frame.dat")
    res = api.run(model)
    d = diagrams(res, prepare(model)[1])
    ends = portal_by_direct_stiffness(1e4, 5e4, 3.0, 4.0, 2.1e11, 5.4e-3, 3.7e-5)
    assert d.M[:, 0] == pytest.approx(-ends[:, 0], abs=1e-9 * 1e4)
    assert d.M[:, 1] == pytest.approx(ends[:, 1], rel=1e-9)
    # the columns: 0 at the pins, about H h / 2 at the corners, tension inside
    assert abs(d.M[0, 0]) < 1e-6 and abs(d.M[2, 0]) < 1e-6
    assert d.M[0, 1] == pytest.approx(1e4 * 3.0 / 2, rel=2e-3)
    assert d.M[1, 0] == pytest.approx(d.M[0, 1], rel=1e-12)   # the rigid corner
    # the columns' normal forces are the vertical reactions (compression)
    R = dict(zip(d.reactions.labels, d.reactions.value))
    assert d.N[0] == pytest.approx(-R["R9 (y' at joint 1)"], rel=1e-12)
    assert d.N[2] == pytest.approx(-R["R9 (y' at joint 4)"], rel=1e-12)


@pytest.mark.parametrize("alc, gamma", [(0.0, 0.0), (30.0, -77.0)])
def test_deflected_cantilever_is_the_cubic(alc, gamma):
    """One element under a tip load P normal to it: the Hermite shape is exact,
    v(x) = P x^2 (3L - x) / (6EI): PL^3/3EI at the tip, 5PL^3/48EI at mid-span; the
    freedom axes at gamma do not change the global shape."""
    P = 800.0
    g, a = gamma * DEG, alc * DEG
    n = np.array([-np.sin(a), np.cos(a)])
    usl = {2: P * n @ [np.cos(g), np.sin(g)], 3: P * n @ [-np.sin(g), np.cos(g)]}
    res, asm = static_run(beam_model(1, L, E, A, I, alc=alc, gamma=gamma), usl)
    d = diagrams(res, asm)
    xi = np.linspace(0.0, 1.0, 11)
    u = d.deflection(xi)[0]                                  # (11, 2) global
    x = xi * L
    v = P * x ** 2 * (3 * L - x) / (6 * E * I)
    assert u @ n == pytest.approx(v, rel=1e-10, abs=1e-15)
    assert u[-1] @ n == pytest.approx(P * L ** 3 / (3 * E * I), rel=1e-10)
    assert u[5] @ n == pytest.approx(5 * P * L ** 3 / (48 * E * I), rel=1e-10)
    e = np.array([np.cos(a), np.sin(a)])
    assert np.abs(u @ e).max() < 1e-12 * P * L ** 3 / (E * I)   # no axial load
    pts = d.deflected(100.0, xi)[0]
    assert pts[-1] == pytest.approx(L * e + 100.0 * u[-1], rel=1e-12)
    assert d.rotation[0, 1] == pytest.approx(P * L ** 2 / (2 * E * I), rel=1e-10)


def test_end_forces_are_the_natural_loads():
    """N and V from Pe equal the core's natural loads N and -(Mi + Mt)/L (portal)."""
    model = api.load(EXAMPLES / "portal-frame.dat")
    res = api.run(model)
    d = diagrams(res, prepare(model)[1])
    nat = res.extras["natural_loads"][0].reshape(3, 3)
    assert d.N == pytest.approx(nat[:, 0], rel=1e-12)
    assert d.V == pytest.approx(-(nat[:, 1] + nat[:, 2]) / d.length, rel=1e-12)
    N, V = end_forces(res.element_loads[0], 0.0, 0.0)       # a beam along x, axes along x
    assert N == pytest.approx(res.element_loads[0, :, 4])


def test_results_without_element_loads_say_so():
    model = api.load(EXAMPLES / "portal-frame.dat")
    res = api.run(model)
    asm = prepare(model)[1]
    res.element_loads[:] = np.nan
    assert not has_diagrams(res, model)
    with pytest.raises(DamesError, match=r"output step 1 \(t = 0\) has no element loads: "
                                         r"the static analysis computed none"):
        diagrams(res, asm)
    with pytest.raises(DamesError, match="output step 3 does not exist: the results have 1"):
        StructureDiagrams(res, asm).at(3)
