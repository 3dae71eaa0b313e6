"""No tests here: shared by the structure, static and inverse tests: model builders and the
independent equilibrium check (global force and moment sums of every load on the
structure, computed from the model records, not from the structure module).
"""
from __future__ import annotations

import numpy as np

from dames_core.model import Characteristic, Element, Joint, Model
from dames_core.structure import Structure

DEG = np.pi / 180


def beam_model(n=1, L=2.0, E=2e11, A=1e-3, I=1e-6, alc=0.0, gamma=0.0, base="clamped",
               tip=None):
    """A straight beam of n elements from joint 1 (at the origin) to joint n+1.

    Joint j >= 2 has freedoms 3(j-2)+1..+3 (rotation, x', y'); the restrained number
    is 3n+1.  ``base`` 'clamped' holds all of joint 1, 'pinned' leaves its rotation
    free (freedom 3n+1 then, restrained 3n+2).  ``tip`` 'roller' holds the tip's y'.
    """
    R = 3 * n + (2 if base == "pinned" else 1)
    base_N = (3 * n + 1, R, R) if base == "pinned" else (R, R, R)
    els = []
    for e in range(1, n + 1):
        ni = base_N if e == 1 else (3 * e - 5, 3 * e - 4, 3 * e - 3)
        nt = (3 * e - 2, 3 * e - 1, 3 * e)
        if e == n and tip == "roller":
            nt = (nt[0], nt[1], R)
        els.append(Element(ne=e, cl=L / n, alc=alc, nii=e, nti=e + 1, N=ni + nt,
                           gic=gamma, gtc=gamma, ar=A, ami=I))
    joints = [Joint(jn=j, path=list(range(1, j))) for j in range(1, n + 2)]
    return Model(char=Characteristic(nel=n, nj=n + 1, el=E), elements=els, joints=joints)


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
