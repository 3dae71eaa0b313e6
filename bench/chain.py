"""Case 2: the N-link planar pendulum chain, built in code for DAMES and its peers.

One element per link (orientation coordinate phi_i, no elastic freedoms), joint i+1
reached by the path 1..i, 1 kg at every link end, rods 1 m, all links at -1.2 rad
from +x, at rest, g = 9.81.  Every angle is a primary coordinate, fpc = 0.
"""
from __future__ import annotations

import numpy as np

from dames_core.model import (Characteristic, CodeSections, Element, Joint, Model,
                              PrimaryCoordinate)

PHI0, G, LENGTH, MASS = -1.2, 9.81, 1.0, 1.0


def chain_model(n: int, tt: float = 2.0, dt: float | None = None, phi0: float = PHI0) -> Model:
    """The DAMES model of an n-link chain; output only at 0 and tt unless dt is given."""
    dt = tt if dt is None else dt
    elements = [Element(ne=i, cl=LENGTH, ialv=i, nii=i, nti=i + 1) for i in range(1, n + 1)]
    joints = [Joint(jn=1)] + [Joint(jn=i + 1, xma=MASS, path=list(range(1, i + 1)))
                              for i in range(1, n + 1)]
    primaries = [PrimaryCoordinate(k=i, ti=phi0, elements=[i]) for i in range(1, n + 1)]
    char = Characteristic(nel=n, nl=0, nco=n, nj=n + 1, dt=dt, tt=tt, kd=1, gr=G, el=1.0,
                          npc=n)
    drive = "\n".join(f"fpc({i})=0" for i in range(1, n + 1)) + "\nreturn\n"
    code = CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload="return\n", drive=drive)
    return Model(title=f"{n}-link pendulum chain", char=char, elements=elements,
                 joints=joints, primaries=primaries, code=code)


def chain_mass_rhs(n: int):
    """The chain's absolute-angle equations of motion as a fast numpy right-hand side.

    With point masses m at link ends, link i carries the mass of the n - i + 1 ends
    beyond it: M_ij = m (n - max(i, j) + 1) L^2 cos(th_i - th_j) and the velocity and
    gravity terms follow from Lagrange's equations (used for the tight reference).
    """
    idx = np.arange(n)
    w = MASS * (n - np.maximum.outer(idx, idx)) * LENGTH ** 2
    gw = MASS * G * LENGTH * (n - idx)

    def rhs(t, y):
        th, om = y[:n], y[n:]
        d = th[:, None] - th[None, :]
        Mm = w * np.cos(d)
        f = -(w * np.sin(d)) @ (om * om) - gw * np.cos(th)
        return np.concatenate([om, np.linalg.solve(Mm, f)])
    return rhs


def reference_angles(n: int, tt: float = 2.0) -> np.ndarray:
    """The angles at tt from DOP853 at rtol = atol = 1e-13 (far below the 1e-6 tolerance)."""
    from scipy.integrate import solve_ivp
    y0 = np.concatenate([np.full(n, PHI0), np.zeros(n)])
    sol = solve_ivp(chain_mass_rhs(n), (0.0, tt), y0, method="DOP853", rtol=1e-13,
                    atol=1e-13)
    return sol.y[:n, -1]
