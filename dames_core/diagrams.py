"""Diagrams on the structure: each elastic element's normal force N, shear V and bending
moment M along it, its deflected shape, and the reactions (docs/theory.md, "Diagrams on
the structure"), for one output step of a Results.  Headless; the GUI draws them.

Every elastic element carries its loads only at its ends (the joints: masses, usl and
gravity are lumped there), so along it N and V are constant and M is linear between
its end values, all from the element's end loads Pe (``Results.element_loads``):

* N = f_t . e (tension positive) and V = f_t . n with f_t the terminal end force
  (:func:`end_forces`, the one home of these two formulas; the results window's
  "axial force" and "shear force" are the same numbers);
* M(x) = P4 + (L - x) V, x from the initial end: the moment, counter-clockwise
  positive, that the terminal-side part exerts on the initial-side part at the cut,
  so M(0) = -P1, M(L) = P4, dM/dx = -V and M = EI v'' in the element's axes (e, n):
  M > 0 stretches the fibres on the -n side.

The deflected shape: the axial displacement linear between the ends, the transverse
one v (along n) the cubic Hermite interpolation of the end displacements and
rotations, exact for an Euler-Bernoulli element without span loads.

The reactions are the supports' loads on the structure (``extras['reactions']``), each
placed at its joint along its freedom axis (or a moment).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import DamesError
from .internal_forces import end_forces

#: the diagrams of the internal forces: key -> (name, unit name of dames_core.model.UNITS)
FORCES = {"N": ("normal force", "force"), "V": ("shear force", "force"),
          "M": ("bending moment", "moment")}


def hermite(xi):
    """(4, k): the cubic Hermite shape functions at ``xi`` = x / L (k,), for
    (v_i, L theta_i, v_t, L theta_t)."""
    xi = np.asarray(xi, float)
    x2, x3 = xi * xi, xi * xi * xi
    return np.stack([1 - 3 * x2 + 2 * x3, xi - 2 * x2 + x3, 3 * x2 - 2 * x3, x3 - x2])


@dataclass(frozen=True)
class Reactions:
    """The supports' loads on the structure at one step; moments have ``direction`` 0."""

    labels: tuple             # 'R9 (x' at joint 1)'
    position: np.ndarray      # (nr, 2) the joint
    direction: np.ndarray     # (nr, 2) unit vector of the freedom axis (0, 0 for a moment)
    value: np.ndarray         # (nr,) along the axis, or the moment (CCW positive)
    moment: np.ndarray        # (nr,) bool: a moment reaction

    @property
    def force(self) -> np.ndarray:
        """(nr, 2) the force vectors in global x, y (0 for the moments)."""
        return self.direction * self.value[:, None]


@dataclass(frozen=True)
class Diagrams:
    """One output step: arrays over the elastic elements (module docstring)."""

    row: int                  # the output step (0-based)
    time: float
    numbers: np.ndarray       # (ne,) element numbers
    start: np.ndarray         # (ne, 2) initial end
    end: np.ndarray           # (ne, 2) terminal end
    length: np.ndarray        # (ne,)
    e: np.ndarray             # (ne, 2) unit vector from the initial to the terminal end
    n: np.ndarray             # (ne, 2) e turned +90 deg
    N: np.ndarray             # (ne,) normal force, tension positive
    V: np.ndarray             # (ne,) shear force along n
    M: np.ndarray             # (ne, 2) bending moment at the initial and terminal ends
    rotation: np.ndarray      # (ne, 2) end rotations X1, X4 (CCW)
    displacement: np.ndarray  # (ne, 2, 2) end displacements u_i, u_t in global x, y
    reactions: Reactions

    def ends(self, kind: str) -> np.ndarray:
        """(ne, 2) the diagram's values at the initial and terminal ends (linear
        between them): ``kind`` 'N', 'V' or 'M'."""
        if kind == "M":
            return self.M
        if kind in ("N", "V"):
            v = getattr(self, kind)
            return np.stack([v, v], axis=1)
        raise KeyError(kind)

    def moment(self, xi) -> np.ndarray:
        """(ne, k) M at ``xi`` = x / L (k,)."""
        xi = np.asarray(xi, float)
        return self.M[:, :1] * (1 - xi) + self.M[:, 1:] * xi

    def extreme(self, kind: str):
        """(element index, end 0 | 1, value) of the largest and of the smallest value
        of the diagram over the structure (each at an element end: the diagrams are
        linear)."""
        v = self.ends(kind)
        hi, lo = int(np.argmax(v)), int(np.argmin(v))
        return ((hi // 2, hi % 2, float(v.flat[hi])), (lo // 2, lo % 2, float(v.flat[lo])))

    def deflection(self, xi) -> np.ndarray:
        """(ne, k, 2): the elastic displacement in global x, y at ``xi`` = x / L (k,):
        axial part linear, transverse part the Hermite cubic (module docstring)."""
        xi = np.atleast_1d(np.asarray(xi, float))
        ui, ut = self.displacement[:, 0], self.displacement[:, 1]
        e, n, L = self.e, self.n, self.length[:, None]
        ai, at = (ui * e).sum(axis=1)[:, None], (ut * e).sum(axis=1)[:, None]
        vi, vt = (ui * n).sum(axis=1)[:, None], (ut * n).sum(axis=1)[:, None]
        H = hermite(xi)
        a = ai * (1 - xi) + at * xi
        v = vi * H[0] + L * self.rotation[:, :1] * H[1] + vt * H[2] + \
            L * self.rotation[:, 1:] * H[3]
        return a[..., None] * e[:, None, :] + v[..., None] * n[:, None, :]

    def deflected(self, scale: float, xi) -> np.ndarray:
        """(ne, k, 2): the points at ``xi`` of the deflected shape, its displacements
        times ``scale``."""
        xi = np.atleast_1d(np.asarray(xi, float))
        base = self.start[:, None, :] + (self.length[:, None] * xi)[..., None] * \
            self.e[:, None, :]
        return base + scale * self.deflection(xi)


class StructureDiagrams:
    """The index arrays of a Results and its Assembly, built once; :meth:`at` gives the
    Diagrams of any output step (a simulation asks for every frame)."""

    def __init__(self, results, assembly):
        geom = assembly.geometry
        st = assembly.structure()
        self.results, self.geom = results, geom
        self.elastic = np.asarray(st.elastic, dtype=int)
        if not self.elastic.size:
            raise DamesError("the model has no elastic element (every element is virtual): "
                             "there are no diagrams to draw")
        if results.element_loads.shape[1] != geom.nel:
            raise DamesError(f"the results have {results.element_loads.shape[1]} elements, "
                             f"the model {geom.nel}: they are not this model's results")
        self.numbers = np.asarray(geom.element_numbers)[self.elastic]
        # freedom number -> column of X (the last column: 0, the held and primary ones)
        labels = results.extra_labels.get("X")
        X = results.X
        cols = ([int(k) for k in labels] if labels is not None and len(labels) == X.shape[1]
                else list(assembly.roles.active)[:X.shape[1]])
        N = np.asarray(st.N, dtype=int)
        top = max(int(N.max(initial=0)), max(cols, default=0)) + 1
        self.column = np.full(top, X.shape[1], dtype=int)
        self.column[np.asarray(cols, dtype=int)] = np.arange(len(cols))
        self.slots = self.column[N]                              # (ne, 6) into [X, 0]
        # geometry joint row -> results joint column
        where = {int(jn): i for i, jn in enumerate(results.joint_numbers)}
        jmap = np.array([where.get(int(jn), -1) for jn in geom.joint_numbers], dtype=int)
        self.joint_i = jmap[geom.nii[self.elastic]]
        self.joint_t = jmap[geom.nti[self.elastic]]
        if (self.joint_i < 0).any() or (self.joint_t < 0).any():
            raise DamesError("the results lack the positions of some joints of the model: "
                             "they are not this model's results")
        self._reactions_index(st, jmap)

    def _reactions_index(self, st, jmap):
        """Per reaction: the first held slot of its group (its joint, its axis)."""
        self.reaction_labels = tuple(st.reaction_labels)
        kinds = [k[2] for k in st.reaction_keys]
        self.reaction_moment = np.array([k == "rotation" for k in kinds], dtype=bool)
        groups = np.asarray(st.slot_group).ravel()
        held = np.flatnonzero(groups >= 0)
        groups = groups[held]
        _, first = np.unique(groups, return_index=True)
        slot = held[first]                                       # flat (ne * 6) index
        self.reaction_element, self.reaction_slot = slot // 6, slot % 6
        ends = np.asarray(st.end_joint)[self.reaction_element, self.reaction_slot // 3]
        self.reaction_joint = jmap[ends]
        values = self.results.extras.get("reactions")
        rlabels = list(self.results.extra_labels.get("reactions", ()))
        self.has_reactions = (values is not None and len(self.reaction_labels) > 0 and
                              rlabels == list(self.reaction_labels))

    def at(self, row: int = -1) -> Diagrams:
        """The Diagrams of output step ``row`` (negative: from the end)."""
        res = self.results
        n = res.n
        if not -n <= row < n:
            raise DamesError(f"output step {row} does not exist: the results have {n}")
        row = row % n
        k = self.elastic
        Pe = res.element_loads[row, k]
        if not np.isfinite(Pe).all():
            raise DamesError(f"output step {row + 1} (t = {res.t[row]:g}) has no element "
                             f"loads: the {res.kind} analysis computed none, so there are "
                             f"no diagrams")
        q = res.q[row]
        L, alpha = (a[k] for a in self.geom.lengths_angles(q))
        gi, gt = (a[k] for a in self.geom.freedom_angles(q))
        Nf, V = end_forces(Pe, alpha, gt)
        e = np.stack([np.cos(alpha), np.sin(alpha)], axis=1)
        nv = np.stack([-e[:, 1], e[:, 0]], axis=1)
        pos = res.joint_pos[row]
        start = pos[self.joint_i]
        X = np.nan_to_num(res.X[row]) if res.X.shape[1] else np.zeros(0)
        Xe = np.append(X, 0.0)[self.slots]                      # (ne, 6)
        u = np.empty((k.size, 2, 2))
        for end, g in ((0, gi), (1, gt)):
            x1, y1 = Xe[:, 3 * end + 1], Xe[:, 3 * end + 2]
            c, s = np.cos(g), np.sin(g)
            u[:, end, 0], u[:, end, 1] = x1 * c - y1 * s, x1 * s + y1 * c
        M = np.stack([-Pe[:, 0], Pe[:, 3]], axis=1)
        return Diagrams(row=row, time=float(res.t[row]), numbers=self.numbers, start=start,
                        end=start + L[:, None] * e, length=L, e=e, n=nv, N=Nf, V=V, M=M,
                        rotation=Xe[:, [0, 3]], displacement=u,
                        reactions=self._reactions(row, q, pos))

    def _reactions(self, row, q, pos) -> Reactions:
        if not self.has_reactions:
            z = np.zeros((0, 2))
            return Reactions((), z, z, np.zeros(0), np.zeros(0, bool))
        value = np.nan_to_num(np.asarray(self.results.extras["reactions"][row], float))
        angle = self.geom.slot_angles(q)[self.elastic[self.reaction_element],
                                         self.reaction_slot]
        d = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        d[self.reaction_moment] = 0.0
        return Reactions(self.reaction_labels, pos[self.reaction_joint], d, value,
                         self.reaction_moment.copy())


def diagrams(results, assembly, row: int = -1) -> Diagrams:
    """The Diagrams of one output step of ``results`` (of ``assembly``'s model)."""
    return StructureDiagrams(results, assembly).at(row)


def has_diagrams(results, model) -> bool:
    """Whether the results have element loads of some elastic element to draw."""
    Pe = results.element_loads
    if not Pe.shape[1] or not results.n or not any(not e.is_virtual for e in model.elements):
        return False
    return bool(np.isfinite(Pe).all(axis=(1, 2)).any())
