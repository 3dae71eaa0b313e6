"""The load vector P of the structure (thesis 3.2.2, thesis-notes "Inertia").

Three kinds of load, each put on the freedoms of one element end:

* ``usl(i)`` from #usload: a force along freedom i's axis, or a moment when i is a
  rotation.  On a held freedom it goes to that freedom's reaction when it names one
  support only; otherwise it is ignored with a warning.
* the weight -m g (global -y) and the d'Alembert force -m a of each joint's lumped
  mass (variable masses included, re-evaluated at every configuration): the global
  force is resolved on the x', y' axes of the *first non-virtual element end* at
  that joint (element order, initial end before terminal end).  Joined ends share
  their translational freedoms, so any end would do; the first one is a rule.
* -I theta_ddot of the lumped moment of inertia, on the rotational freedom of the
  *last element of the joint's path*, at its end at that joint (the element the
  inertia turns with; a virtual one falls back to the first non-virtual end).

Loads that land on held (restrained or primary) freedoms are returned apart in
``P_held``, one entry per reaction of :class:`~dames_core.structure.Structure`:
the supports take them, so they are subtracted from the reactions.

The lumped masses move with the joints' accelerations d2r/dt2 from the rigid
kinematics; for a variable mass the momentum flux (dm/dt) v is not included,
as in the thesis (see docs/theory.md, "The line-element structure").
"""
from __future__ import annotations

import numpy as np

from .errors import AnalysisFailure
from .geometry import DEG, read_only
from .inertia import MassModel
from .structure import Structure


class LoadVector:
    """Assembles P (active freedoms) and P_held (reactions) at one configuration."""

    def __init__(self, model, structure: Structure, masses: MassModel | None = None,
                 index=None):
        """``index``: the :attr:`index` of a load vector of the same topology, shared."""
        self.st = st = structure
        self.masses = masses or MassModel(model, st.geom)
        #: the topology's: the slots the loads land on (read-only)
        self.index = index if index is not None else read_only(self._index())
        self.trans_slot, self.homeless, self.rot_slot, self.usl_target, self._landing = \
            self.index
        self.warnings: list = []

    def _index(self) -> tuple:
        """(trans_slot, homeless, rot_slot, usl_target, where the joints' loads land):
        the topology's."""
        st = self.st
        # first elastic end at each joint: (elastic element k, slot offset 0 | 3)
        trans_slot = np.full((st.geom.nj, 2), -1, dtype=int)
        ends = st.end_joint.ravel()                  # element order, initial end first
        known = (ends >= 0).nonzero()[0]
        if known.size:
            joints, first = np.unique(ends[known], return_index=True)
            trans_slot[joints, 0] = known[first] // 2
            trans_slot[joints, 1] = 3 * (known[first] % 2)
        #: joints where no elastic element ends: a load there has nowhere to go
        homeless = (trans_slot[:, 0] < 0).nonzero()[0]
        rot_slot = self._rotation_slots(trans_slot)
        return (trans_slot, homeless, rot_slot, self._usl_targets(),
                self._landing_slots(trans_slot, rot_slot))

    def _rotation_slots(self, trans_slot):
        """(nj, 2): the element end whose rotation takes the joint's -I theta_ddot: the
        end at that joint of the element the inertia turns with (``MassModel``)."""
        st = self.st
        pos = {int(i): k for k, i in enumerate(st.elastic)}
        out = trans_slot.copy()
        if not pos:
            return out
        for j, e in enumerate(self.masses.rot_element.tolist()):
            k = pos.get(e)
            if k is None:
                continue   # no path, or a virtual element: the first elastic end
            if st.end_joint[k, 1] == j:
                out[j] = (k, 3)
            elif st.end_joint[k, 0] == j:
                out[j] = (k, 0)
        return out

    def _usl_targets(self):
        """freedom number -> ('held', reaction) | ('ambiguous', groups) of the held
        freedoms; an active one is ('active', row) (:meth:`_usl_target`)."""
        held = {}
        for gi, key in enumerate(self.st.reaction_keys):
            held.setdefault(key[0], []).append(gi)
        return {n: ("held", groups[0]) if len(groups) == 1 else ("ambiguous", groups)
                for n, groups in held.items()}

    def _usl_target(self, n):
        """What a usl(n) acts on, None when n is no freedom of the structure (the active
        rows are looked up when asked, not tabled for every freedom)."""
        target = self.usl_target.get(n)
        if target is None and n in self.st.roles.index:
            return ("active", self.st.roles.index[n])
        return target

    def _warn(self, text):
        if text not in self.warnings:
            self.warnings.append(text)

    # -- assembly ------------------------------------------------------------------------
    def assemble(self, t, q, qd, qdd, usl=None, joints=None):
        """(P (Np,), P_held (n_reactions,)) at one state; qd = qdd = 0 for statics;
        ``joints``: ``geom.joint_kinematics(q, qd, qdd)`` when the caller has it."""
        st = self.st
        P = np.zeros(st.n_active)
        P_held = np.zeros(st.n_reactions)
        for n, value in (usl or {}).items():
            target = self._usl_target(int(n))
            if target is None:
                self._warn(f"usl({n}) names no freedom of the structure: ignored")
            elif target[0] == "active":
                P[target[1]] += value
            elif target[0] == "held":
                P_held[target[1]] += value
            else:
                self._warn(f"usl({n}) acts on a held freedom number shared by several "
                           f"supports ({len(target[1])}): the supports take it; ignored")
        m, I = self.masses.masses(q)
        _, _, acc = st.geom.joint_kinematics(q, qd, qdd) if joints is None else joints
        force = -m[:, None] * np.asarray(acc)
        force[:, 1] -= m * self.masses.gravity
        moment = -I * self.masses.rotation_rate(qdd)
        if self.homeless.size:
            self._check_homeless(force, moment, t)
        j, e, initial, x_slots, y_slots, rj, r_slots = self._landing
        # the global force's components on the x' (gamma) and y' (gamma + 90 deg) axes
        gi, gt = st.geom.freedom_angles(q)
        gamma = np.where(initial, gi[e], gt[e])
        fx, fy = force[j, 0], force[j, 1]
        for a, slots in ((gamma, x_slots), (gamma + 90 * DEG, y_slots)):
            self._put(P, P_held, slots, fx * np.cos(a) + fy * np.sin(a))
        self._put(P, P_held, r_slots, moment[rj])
        return P, P_held

    def _landing_slots(self, trans_slot, rot_slot):
        """(joints with a translational end, its element, whether at its initial end (the
        axes gamma_i), its x' and y' slots, joints with a rotation end, its slots)."""
        j = (trans_slot[:, 0] >= 0).nonzero()[0]
        k, off = trans_slot[j, 0], trans_slot[j, 1]
        rj = (rot_slot[:, 0] >= 0).nonzero()[0]
        return (j, self.st.elastic[k], off == 0, self._slots(k, off + 1),
                self._slots(k, off + 2), rj, self._slots(rot_slot[rj, 0], rot_slot[rj, 1]))

    def _slots(self, k, s):
        """Where loads at the elastic slots (k, s) go: (which of them are active, their K
        rows, which are held, their reaction groups, whether no K row comes twice)."""
        rows = self.st.rows[k, s]
        act = rows >= 0
        held = ~act
        rows = rows[act]
        return (act.nonzero()[0], rows, held.nonzero()[0], self.st.slot_group[k[held], s[held]],
                len(set(rows.tolist())) == rows.size)

    @staticmethod
    def _put(P, P_held, slots, value):
        active, rows, held, groups, unique = slots
        if unique:
            P[rows] += value[active]        # as add.at, without its cost
        else:
            np.add.at(P, rows, value[active])
        if held.size:   # one slot per joint: a reaction group comes once
            P_held[groups] += value[held]

    def _check_homeless(self, force, moment, t):
        """A joint with a load but no elastic element: the load has nowhere to go."""
        h = self.homeless
        F = np.abs(force[h])
        lost = h[(F[:, 0] + F[:, 1] > 0) | (np.abs(moment[h]) > 0)]   # (no slow sum())
        if lost.size:
            names = [str(self.st.geom.joint_numbers[j]) for j in lost.tolist()]
            raise AnalysisFailure(
                f"joint(s) {', '.join(names)} carry a mass or inertia load but no "
                f"non-virtual element ends there: the structure cannot take the load",
                time=t, details={"joints": names})
