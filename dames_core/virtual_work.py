"""Generalized forces by virtual work (thesis 3.5.1, eq. 42-46; thesis-notes).

The applied loads become one generalized force per coordinate, ``C_k`` of eq. 46:
the work a load does in a virtual displacement ``delta phi_k``.

* the weight of every lumped (and variable) mass, ``-m g`` in -y at its joint:
  ``C += -g * m_j * d y_j / d phi``;
* ``usl(i)``: a force along freedom i's axis at its joint (axis angle gamma of that
  element end, plus 90 deg for a y' freedom): ``C += P (cos g dx_j + sin g dy_j)``;
  or a moment on the rotation of the element that uses rotation freedom i:
  ``C += P * dtheta_e / d phi`` (a row of ``Geometry.SA``);
* ``fpc(k)``: the generalized force on the coordinate of the k-th primary record
  (thesis-notes, Example 6's spring ``11.4 (36 - phi3)`` on the slider).

``derivative`` gives ``dC/dphi @ V`` (needed by the exact equilibrium Jacobian):
the geometric part exactly, from the Hessian of element-vector sums
(:func:`element_hessian`), and the user-code values (usl, fpc) by central
differences, since the compiled sections give values only.
"""
from __future__ import annotations

import numpy as np

from .errors import EvaluationError
from .freedoms import SLOTS
from .geometry import dense


def element_hessian(geom, q, a, b):
    """(M, M) Hessian of s(phi) = sum_e a_e vx_e + b_e vy_e for constant weights a, b.

    With vx = L cos th, vy = L sin th, L and th linear in phi (rows SL, SA):
    d2s = SL^T w1 SA + SA^T w1 SL + SA^T w2 SA,  w1 = -a sin + b cos,
    w2 = -L (a cos + b sin)  (L'' = th'' = 0, so there is no SL^T SL term).
    """
    L, th = geom.lengths_angles(q)
    c, s = np.cos(th), np.sin(th)
    a = np.asarray(a, float)
    b = np.asarray(b, float)
    w1 = -a * s + b * c
    w2 = -L * (a * c + b * s)
    SL, SA = dense(geom.SL), dense(geom.SA)
    cross = SL.T @ (w1[:, None] * SA)
    return cross + cross.T + SA.T @ (w2[:, None] * SA)


class GeneralizedForces:
    """C (eq. 46) of a model: weights, usl loads and fpc, on all M coordinates."""

    def __init__(self, model, geom, usercode, masses, roles):
        self.model = model
        self.geom = geom
        self.uc = usercode
        self.masses = masses
        self.roles = roles
        self.M = geom.M
        # fpc(i) acts on the coordinate of the i-th primary record
        self.fpc_index = np.array([int(p.k) - 1 for p in model.primaries], dtype=int)
        self._fpc_unique = len(set(self.fpc_index.tolist())) == self.fpc_index.size
        self._targets = {}   # freedom number -> what a usl(i) acts on (built on demand)

    # -- where a usl(i) acts ----------------------------------------------------------
    def target(self, n: int):
        """('moment', element index) or ('force', joint index, element index, slot 0..5)."""
        n = int(n)
        if n in self._targets:
            return self._targets[n]
        uses = sorted(self.roles.uses.get(n, ()))
        if not uses:
            raise EvaluationError(f"usl({n}): no non-virtual element uses freedom {n}, so "
                                  f"there is nowhere for the load to act", section="usload")
        if n == self.roles.restrained:
            raise EvaluationError(f"usl({n}): freedom {n} is the restrained number; a load "
                                  f"there is taken by the supports", section="usload")
        kinds = {kind for _, _, kind in uses}
        if kinds == {"rotation"}:
            ne = uses[0][0]   # elements sharing a rotation freedom turn together
            out = ("moment", self.geom.element_index[ne])
        elif "rotation" in kinds:
            raise EvaluationError(f"usl({n}): freedom {n} is a rotation of one element and "
                                  f"a translation of another", section="usload")
        else:
            joint = self.roles.joint_of(n)
            jidx = self.geom.joint_index.get(joint, -1) if joint is not None else -1
            if jidx < 0:
                where = ", ".join(str(j) for j in self.roles.joints_of(n))
                raise EvaluationError(
                    f"usl({n}): freedom {n} must sit at one joint with a joint record "
                    f"(it is used at joint(s) {where})", section="usload")
            ne, end, kind = uses[0]
            out = ("force", jidx, self.geom.element_index[ne], SLOTS.index((end, kind)))
        self._targets[n] = out
        return out

    def _axis_angle(self, q, target):
        _, _, eidx, slot = target
        return self.geom.slot_angles(q)[eidx, slot]

    def _axis_rate(self, target):
        """d gamma / d phi (M,) of a force target (constant: gamma is linear in phi)."""
        _, _, eidx, slot = target
        S = dense(self.geom.SGI if slot < 3 else self.geom.SGT)
        return S[eidx]

    # -- the user-code values ---------------------------------------------------------
    def user_values(self, t, q, qd, qdd=None):
        """(usl dict, fpc array) from #usload and #drive at one state."""
        qdd = np.zeros(self.M) if qdd is None else qdd
        loads = self.uc.loads(t, q, qd, qdd)
        drives = np.zeros(len(self.fpc_index))
        if len(self.fpc_index):
            given = np.asarray(self.uc.drives(t, q, qd), float).ravel()
            n = min(given.size, drives.size)
            drives[:n] = given[:n]
        return {int(k): float(v) for k, v in loads.items() if float(v) != 0.0}, drives

    # -- C and its parts ---------------------------------------------------------------
    def load_parts(self, t, q, qd, qdd=None, weights=True, values=None) -> dict:
        """C split by source: 'weights', 'loads' (usl), 'drives' (fpc); each (M,).
        ``weights=False``: the user parts alone (the joint Jacobians only when a usl
        force needs them); ``values``: :meth:`user_values` at this state, when known."""
        q = np.asarray(q, dtype=float)
        jac = self.geom.joint_jacobians(q) if weights else None
        out = {}
        if weights:
            m, _ = self.masses.masses(q)
            out["weights"] = -self.masses.gravity * (m @ jac[1])
        loads, drives = self.user_values(t, q, qd, qdd) if values is None else values
        usl = np.zeros(self.M)
        if loads:
            SA = dense(self.geom.SA)
        for n, P in loads.items():
            tg = self.target(n)
            if tg[0] == "moment":
                usl += P * SA[tg[1]]
            else:
                if jac is None:
                    jac = self.geom.joint_jacobians(q)
                dX, dY = jac
                g = self._axis_angle(q, tg)
                usl += P * (np.cos(g) * dX[tg[1]] + np.sin(g) * dY[tg[1]])
        out.update(loads=usl, drives=self.drive_part(drives))
        return out

    def drive_part(self, drives) -> np.ndarray:
        """C's fpc part (M,): fpc(i) on the coordinate of the i-th primary record."""
        fpc = np.zeros(self.M)
        if self._fpc_unique:
            fpc[self.fpc_index] += drives     # as add.at, without its cost
        else:
            np.add.at(fpc, self.fpc_index, drives)
        return fpc

    def applied(self, t, q, qd, qdd=None) -> np.ndarray:
        """C (M,): the generalized forces of all applied loads on all coordinates."""
        parts = self.load_parts(t, q, qd, qdd)
        return parts["weights"] + parts["loads"] + parts["drives"]

    # -- dC/dphi ----------------------------------------------------------------------
    def derivative(self, t, q, qd, V=None, step=None) -> np.ndarray:
        """dC/dphi @ V (M, ncols), V (M, ncols) the directions (identity when None).

        The geometric terms are exact; the user values usl(i), fpc(k) are
        differentiated along each direction by central differences (step ~ eps^(1/3)).
        """
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        V = np.eye(self.M) if V is None else np.asarray(V, dtype=float)
        g = self.geom
        P = dense(g.P)
        dX, dY = g.joint_jacobians(q)
        m, _ = self.masses.masses(q)
        grav = self.masses.gravity
        # weights: -g sum_j m_j y_j  ->  Hessian of y weighted by -g m, plus dm/dphi
        H = element_hessian(g, q, np.zeros(g.nel), -grav * (m @ P))
        K = H @ V
        if self.masses.has_variable:
            dm = self.masses.mass_jacobian() @ V   # (nj, ncols)
            K += -grav * (dY.T @ dm)
        loads, drives = self.user_values(t, q, qd.copy())
        dloads, ddrives = self._user_rates(t, q, qd, V, step)
        SA = dense(g.SA)
        for n in sorted(set(loads) | set(dloads)):
            tg = self.target(n)
            val = loads.get(n, 0.0)
            rate = dloads.get(n, np.zeros(V.shape[1]))
            if tg[0] == "moment":
                K += np.outer(SA[tg[1]], rate)
                continue
            jidx = tg[1]
            gam = self._axis_angle(q, tg)
            c, s = np.cos(gam), np.sin(gam)
            gvec = c * dX[jidx] + s * dY[jidx]
            K += np.outer(gvec, rate)
            if val:
                K += val * np.outer(-s * dX[jidx] + c * dY[jidx], self._axis_rate(tg) @ V)
                K += val * element_hessian(g, q, c * P[jidx], s * P[jidx]) @ V
        if len(self.fpc_index):
            np.add.at(K, self.fpc_index, ddrives)
        return K

    def _user_rates(self, t, q, qd, V, step=None):
        """Central differences of usl(i) and fpc(k) along each column of V."""
        ncol = V.shape[1]
        dloads: dict = {}
        ddrives = np.zeros((len(self.fpc_index), ncol))
        h0 = np.finfo(float).eps ** (1.0 / 3.0) if step is None else float(step)
        for j in range(ncol):
            v = V[:, j]
            nv = np.abs(v).max(initial=0.0)
            if nv == 0.0:
                continue
            h = h0 * (1.0 + np.abs(q).max(initial=0.0)) / nv
            lp, dp = self.user_values(t, q + h * v, qd.copy())
            lm, dm = self.user_values(t, q - h * v, qd.copy())
            for n in set(lp) | set(lm):
                d = (lp.get(n, 0.0) - lm.get(n, 0.0)) / (2.0 * h)
                if d:
                    dloads.setdefault(n, np.zeros(ncol))[j] = d
            if len(self.fpc_index):
                ddrives[:, j] = (dp - dm) / (2.0 * h)
        return dloads, ddrives
