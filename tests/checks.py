"""No tests here: assertions that several test modules make (tests/test_*.py never import
one another; tests/test_architecture.py keeps it so).

- the independent equilibrium check: global force and moment sums of every load on the
  structure, computed from the model records, not from the structure module;
- a static solution of a structure that passes that check;
- two kinematic Results with the same rows.
"""
from __future__ import annotations

import numpy as np

from dames_core.model import Element
from dames_core.structure import Structure
from dames_core.structure_loads import LoadVector

DEG = np.pi / 180


def axis_angle(e: Element, end: str, kind: str, q) -> float:
    """Global angle of a freedom axis from the element record (x' at gamma, y' + 90 deg)."""
    const, signed = (e.gic, e.igiv) if end == "i" else (e.gtc, e.igtv)
    g = const * DEG + (np.sign(signed) * q[abs(signed) - 1] if signed else 0.0)
    return g + (90 * DEG if kind == "y" else 0.0)


def joint_masses(model, q):
    """Lumped masses and inertias per joint, variable masses from the element lengths."""
    m = np.array([j.xma for j in model.joints], float)
    I = np.array([j.xmoi for j in model.joints], float)
    jidx = {j.jn: i for i, j in enumerate(model.joints)}

    def length(ne):
        e = model.element(ne)
        return e.cl + (np.sign(e.ivl) * q[abs(e.ivl) - 1] if e.ivl else 0.0)
    for v in model.variable_masses:
        ell = length(v.im1) + length(v.im2)
        m[jidx[v.mnv]] += v.den * ell
        I[jidx[v.mnv]] += v.den * ell ** 3 / 12
    return m, I


def equilibrium_residual(model, q, pos, acc, thdd, reactions, usl=None, gravity=None):
    """(force residual, moment residual, scale) of all loads on the structure.

    Loads: usl(i) (active freedoms only), -m a - m g y at every joint, -I thdd,
    and the reactions (each along its support's axis at its joint).
    """
    st = Structure(model)
    g = model.char.gr if gravity is None else gravity
    jidx = {j.jn: i for i, j in enumerate(model.joints)}
    m, I = joint_masses(model, q)
    F = np.zeros(2)
    Mz = 0.0
    scale = 0.0

    def add(f, at, couple=0.0):
        nonlocal F, Mz, scale
        F += f
        Mz += at[0] * f[1] - at[1] * f[0] + couple
        scale += np.abs(f).sum() + abs(couple) + np.abs(at).max() * np.abs(f).sum()

    for j in range(len(model.joints)):
        add(-m[j] * acc[j] - np.array([0.0, m[j] * g]), pos[j], -I[j] * thdd[j])
    for n, value in (usl or {}).items():
        ne, end, kind = st.roles.uses[n][0]
        e = model.element(ne)
        at = pos[jidx[e.nii if end == "i" else e.nti]]
        if kind == "rotation":
            add(np.zeros(2), at, value)
        else:
            a = axis_angle(e, end, kind, q)
            add(value * np.array([np.cos(a), np.sin(a)]), at)
    for r, (n, jn, kind, axes) in zip(reactions, st.reaction_keys):
        at = pos[jidx[jn]]
        if kind == "rotation":
            add(np.zeros(2), at, r)
        else:
            const, signed = axes
            a = const * DEG + (np.sign(signed) * q[abs(signed) - 1] if signed else 0.0)
            a += 90 * DEG if kind == "y" else 0.0
            add(r * np.array([np.cos(a), np.sin(a)]), at)
    return np.abs(F).max(), abs(Mz), scale


def assert_equilibrium(model, q, pos, acc, thdd, reactions, usl=None, rel=1e-9):
    """The loads on the structure (see equilibrium_residual) sum to zero force and moment,
    to ``rel`` of their scale."""
    f, mz, scale = equilibrium_residual(model, q, pos, acc, thdd, reactions, usl)
    assert scale > 0
    assert f <= rel * scale and mz <= rel * scale, (f, mz, scale)


def assert_results_equilibrium(model, res, usl_of=None, rel=1e-9):
    """Equilibrium of every row of an analysis' Results (usl_of(row) gives its usl)."""
    for i in range(res.n):
        q = res.q[i]
        thdd = np.zeros(len(model.joints))
        for k, j in enumerate(model.joints):
            if j.path:
                e = model.element(abs(j.path[-1]))
                thdd[k] = np.sign(e.ialv) * res.qdd[i][abs(e.ialv) - 1] if e.ialv else 0.0
        assert_equilibrium(model, q, res.joint_pos[i], res.joint_acc[i], thdd,
                           res.extras["reactions"][i], usl_of(i) if usl_of else None, rel)


#: no coordinates (a structure without a mechanism's motion)
NO = np.zeros(0)


def solve_static(model, usl, q=NO):
    """(Structure, solution) of ``model`` at rest at coordinates q under the loads usl
    (freedom -> value), after checking the solution's global equilibrium."""
    st = Structure(model)
    lv = LoadVector(model, st)
    zero = np.zeros_like(q)
    P, P_held = lv.assemble(0.0, q, zero, zero, usl)
    sol = st.solve(q, P, P_held)
    pos = st.geom.joint_positions(q)
    nj = len(model.joints)
    assert_equilibrium(model, q, pos, np.zeros((nj, 2)), np.zeros(nj), sol.reactions, usl)
    return st, sol


#: the arrays of a kinematic Results, row by row
RESULT_ARRAYS = ("t", "q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc")


def assert_same(a, b, tol=1e-10):
    """Results a and b have the same rows (to ``tol``) and the same warnings."""
    assert a.n == b.n
    for name in RESULT_ARRAYS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape
        assert np.abs(x - y).max() <= tol, name
    assert a.warnings == b.warnings
