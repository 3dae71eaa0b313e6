"""Lumped and variable masses (thesis chapter II steps 7-8, thesis-notes "Inertia").

A joint's lumped mass ``xma`` moves with the joint; its lumped moment of inertia
``xmoi`` turns with the *last element of the joint's path* (Example 3: joint 5,
path 1 2 3 4, turns with the body pitch phi3).  A variable mass (record ``mnv im1
im2 den``) adds ``den * (L_im1 + L_im2)`` at joint ``mnv`` and the moment of
inertia of that uniform straight piece about its midpoint,
``den * (L_im1 + L_im2)**3 / 12`` (the joint is the midpoint when the model's length
constraints say so, as in the thesis's Figure 3); both change with the lengths.

Everything is vectorised over joints; ``Geometry`` supplies the element terms.
"""
from __future__ import annotations

from operator import attrgetter

import numpy as np

from .geometry import Geometry, dense, read_only, value_rows

_MASSES = attrgetter("xma", "xmoi")


class MassModel:
    """Masses and inertias at the joints, and the rotation each inertia follows."""

    def __init__(self, model, geom: Geometry, index=None):
        """``index``: the :attr:`index` of a mass model of the same topology, shared."""
        self.geom = geom
        self.m0, self.I0 = value_rows(model.joints, _MASSES, 2)
        vm = list(model.variable_masses)
        self.vm_den = np.array([float(v.den) for v in vm]) if vm else np.zeros(0)
        #: the topology's: the joints and elements the masses attach to (read-only)
        self.index = index if index is not None else read_only(self._index(model, geom))
        (self.rot_element, self.turning, self.turned_by, self.vm_joint, self.vm_e1,
         self.vm_e2) = self.index
        self.gravity = float(model.char.gr)

    @staticmethod
    def _index(model, geom) -> tuple:
        """(rot_element, turning joints, their elements, the variable masses' joint and
        elements): the topology's."""
        # element whose orientation the joint's inertia follows (-1: none, path empty)
        rot_element = np.array(
            [geom.element_index.get(abs(int(j.path[-1])), -1) if j.path else -1
             for j in model.joints], dtype=int)
        turning = (rot_element >= 0).nonzero()[0]     # joints with a path
        vm = list(model.variable_masses)
        if not vm:   # as usual: the empty arrays without three conversions
            vm_joint = vm_e1 = vm_e2 = np.zeros(0, dtype=int)
        else:
            vm_joint = np.array([geom.joint_index.get(int(v.mnv), -1) for v in vm], dtype=int)
            vm_e1 = np.array([geom.element_index.get(int(v.im1), -1) for v in vm], dtype=int)
            vm_e2 = np.array([geom.element_index.get(int(v.im2), -1) for v in vm], dtype=int)
        return rot_element, turning, rot_element[turning], vm_joint, vm_e1, vm_e2

    @property
    def has_variable(self) -> bool:
        return self.vm_den.size > 0

    def masses(self, q):
        """(m (nj,), I (nj,)) at the configuration q (variable masses included)."""
        m, I = self.m0.copy(), self.I0.copy()
        if self.has_variable:
            L, _ = self.geom.lengths_angles(q)
            ell = L[self.vm_e1] + L[self.vm_e2]
            np.add.at(m, self.vm_joint, self.vm_den * ell)
            np.add.at(I, self.vm_joint, self.vm_den * ell ** 3 / 12.0)
        return m, I

    def mass_jacobian(self):
        """(nj, M): d m_j / d phi, den * (dL_im1 + dL_im2) / d phi at the variable masses'
        joints (constant: lengths are linear in phi; zero rows for lumped masses)."""
        SL = dense(self.geom.SL)
        out = np.zeros((len(self.m0), self.geom.M))
        np.add.at(out, self.vm_joint,
                  self.vm_den[:, None] * (SL[self.vm_e1] + SL[self.vm_e2]))
        return out

    def joint_rotation(self, q, qd=None, qdd=None):
        """Orientation of each joint's inertia, and its rates (0 where no path)."""
        th = np.zeros(len(self.m0))
        _, theta = self.geom.lengths_angles(q)
        th[self.turning] = theta[self.turned_by]
        zero = np.zeros_like(th)
        return (th, zero if qd is None else self.rotation_rate(qd),
                zero.copy() if qdd is None else self.rotation_rate(qdd))

    def rotation_rate(self, x):
        """(nj,) the rate of each joint's inertia orientation for the coordinate rates x
        (velocities or accelerations; 0 where no path)."""
        out = np.zeros(len(self.m0))
        out[self.turning] = (self.geom.SA @ np.asarray(x, float))[self.turned_by]
        return out

    def rotation_inertia(self, I):
        """(M, M) R^T diag(I) R, R = :meth:`rotation_jacobian`: diagonal, formed without R
        (an element's angle follows one coordinate at most, with sign +-1)."""
        rows, cols, _ = self.geom.SA_entries
        M = self.geom.M
        if isinstance(cols, list):   # few: a dict costs less than numpy calls
            col, inertia = dict(zip(rows, cols)), np.asarray(I, float).tolist()
            d = [0.0] * (M + 1)        # d[M]: joints whose element's angle follows none
            for j, e in zip(self.turning.tolist(), self.turned_by.tolist()):
                d[col.get(e, M)] += inertia[j]
        else:
            at = np.full(self.geom.nel, M, dtype=np.intp)
            at[rows] = cols
            d = np.bincount(at[self.turned_by], weights=np.asarray(I, float)[self.turning],
                            minlength=M + 1)
        return np.diag(d[:M])

    def rotation_jacobian(self):
        """(nj, M): d theta_joint / d phi (constant: orientations are linear in phi)."""
        SA = dense(self.geom.SA)
        out = np.zeros((len(self.m0), self.geom.M))
        out[self.turning] = SA[self.turned_by]
        return out
