"""The role of each global freedom number (thesis chapter II step 5, thesis-notes).

The thesis's ``ntf`` is not consistent across its examples, so the roles are read
from the element records instead:

* the largest freedom number used by a non-virtual element is the *restrained*
  number (every restrained direction of the structure carries it);
* the freedoms named by primary-coordinate records (``npf``) are *primary*;
  ``npf = 0`` (Example 7) names none;
* every other non-zero number used by a non-virtual element is *active*: a row of
  the stiffness matrix.

Virtual elements (``ar = ami = 0``) take no part, whatever numbers they carry
(Example 8 gives them real ones).  An element's N1..N6 are the rotation and the
x', y' translations at its initial joint ``nii``, then the same at ``nti``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import Columns, lookup

#: (end, kind) of N1..N6, in the order of the rows of thesis eq. 22
SLOTS = (("i", "rotation"), ("i", "x"), ("i", "y"),
         ("t", "rotation"), ("t", "x"), ("t", "y"))
SLOT_NAMES = ("N1", "N2", "N3", "N4", "N5", "N6")

#: how a message names the kind of a freedom
KIND_TEXT = {"rotation": "rotation", "x": "x'", "y": "y'"}
#: a set of kinds as bits (rotation 1, x 2, y 4) -> its text, the kinds sorted
_KINDS_OF_BITS = ["/".join(KIND_TEXT[k] for b, k in ((1, "rotation"), (2, "x"), (4, "y"))
                           if bits & b) for bits in range(8)]


class FreedomRoles:
    """Who is who among the freedom numbers of a model (see the module docstring)."""

    def __init__(self, restrained, primary, active, index, table, primary_coordinates=None):
        self.restrained: int | None = restrained   #: largest number of a non-virtual element
        self.primary: dict = primary   #: freedom number -> primary k (the first record naming it)
        self.active: list = active     #: sorted active freedom numbers
        self.index: dict = index       #: active freedom number -> 0-based stiffness-matrix row
        #: freedom number -> every primary coordinate naming it (Example 7: 4 -> [4, 5])
        self.primary_coordinates: dict = primary_coordinates or {}
        #: the uses as arrays (:class:`UseTable`)
        self.table = table
        self._uses = None
        self._element_joints = None
        self._at_joint = None

    _FIELDS = ("restrained", "primary", "active", "index", "uses", "primary_coordinates",
               "element_joints")
    __hash__ = None

    def __eq__(self, other):
        if not isinstance(other, FreedomRoles):
            return NotImplemented
        return all(getattr(self, f) == getattr(other, f) for f in self._FIELDS)

    def __repr__(self):
        return f"FreedomRoles(restrained={self.restrained}, primary={self.primary}, " \
               f"{self.n_active} active)"

    @property
    def uses(self) -> dict:
        """freedom number -> [(ne, 'i'|'t', 'rotation'|'x'|'y'), ...] in element order."""
        if self._uses is None:   # from the table, on first use (a tuple a use)
            t, uses = self.table, {}
            for n, ne, s in zip(t.number.tolist(), t.ne.tolist(), t.slot.tolist()):
                uses.setdefault(n, []).append((ne, *SLOTS[s]))
            self._uses = uses
        return self._uses

    @property
    def element_joints(self) -> dict:
        """element number -> (nii, nti) of the non-virtual elements, to place a use."""
        if self._element_joints is None:
            t = self.table
            self._element_joints = dict(zip(t.element_ne.tolist(),
                                            zip(t.element_nii.tolist(), t.element_nti.tolist())))
        return self._element_joints

    def numbers(self) -> list:
        """The freedom numbers used by non-virtual elements (sorted: the keys of ``uses``)."""
        return np.unique(self.table.number).tolist()

    @property
    def n_active(self) -> int:
        """Np: the size of the stiffness matrix."""
        return len(self.active)

    def role(self, n: int) -> str:
        """'restrained', 'primary', 'active' or 'unused'."""
        if n == self.restrained:
            return "restrained"
        if n in self.primary:
            return "primary"
        if n in self.index:
            return "active"
        return "unused"

    def joint_at(self, use) -> int:
        """The joint of one use (ne, end, kind): the element's nii or nti."""
        nii, nti = self.element_joints[use[0]]
        return nii if use[1] == "i" else nti

    def joints_of(self, n: int) -> list:
        """Sorted joints where non-virtual elements use freedom n."""
        return sorted({self.joint_at(u) for u in self.uses.get(n, ())})

    def kinds_of(self, n: int) -> list:
        """Sorted kinds ('rotation', 'x', 'y') in which freedom n is used."""
        return sorted({kind for _, _, kind in self.uses.get(n, ())})

    def places(self, numbers) -> tuple[list[str], list[str]]:
        """For each freedom number: the kinds it is used in and the joints where it
        sits, as text ("x'/y'", "3, 5"; both '' when unused): what ``kinds_of`` and
        ``joints_of`` say of each, from one pass over the uses (sorting the
        (number, joint) pairs), for any number of freedoms at once."""
        t = self.table
        numbers = np.asarray(numbers, dtype=np.int64).ravel()
        wanted, back = np.unique(numbers, return_inverse=True)
        at = np.searchsorted(wanted, t.number)
        hit = at < wanted.size
        hit[hit] = wanted[at[hit]] == t.number[hit]
        at, slot, joint = at[hit], t.slot[hit], t.joint[hit]
        # kinds as bits (rotation 1, x 2, y 4: their sorted order), or-ed per freedom
        bits = np.zeros(wanted.size, np.int64)
        np.bitwise_or.at(bits, at, np.array([1, 2, 4, 1, 2, 4])[slot])
        kinds = [_KINDS_OF_BITS[b] for b in bits.tolist()]
        # the distinct (freedom, joint) pairs, sorted (as one integer key each): each
        # freedom's joints in a run
        joint = joint.astype(np.int64)
        base = int(joint.max()) + 1 if joint.size else 1
        pairs = np.unique(at * base + joint)
        start = np.searchsorted(pairs // base, np.arange(wanted.size + 1))
        js = (pairs % base).tolist()
        joints = [", ".join(map(str, js[a:b])) if b - a > 1 else
                  (str(js[a]) if b > a else "") for a, b in zip(start[:-1].tolist(),
                                                               start[1:].tolist())]
        back = back.tolist()
        return [kinds[i] for i in back], [joints[i] for i in back]

    def joint_of(self, n: int) -> int | None:
        """The joint where freedom n sits; None when unused or at several joints."""
        joints = self.joints_of(n)
        return joints[0] if len(joints) == 1 else None

    def describe(self, n: int) -> str:
        """A sentence for a user, e.g. 'freedom 4: primary (phi1), rotation of element 1
        at joint 1'."""
        role = self.role(n)
        text = f"freedom {n}: {role}"
        if role == "primary":
            text += " (" + ", ".join(f"phi{k}" for k in self.primary_coordinates[n]) + ")"
        if role == "restrained" or n not in self.uses:
            return text
        return f"{text}, {self.label(n)}"

    def elements_at(self, joint: int) -> list:
        """Sorted non-virtual elements with an end at ``joint``."""
        if self._at_joint is None:
            at: dict = {}
            for ne, ends in self.element_joints.items():
                for j in set(ends):
                    at.setdefault(j, []).append(ne)
            self._at_joint = {j: sorted(els) for j, els in at.items()}
        return self._at_joint.get(joint, [])

    def label(self, n: int) -> str:
        """Where freedom n is, unique among the freedoms: by its joint when every
        non-virtual element there shares it ("x' at joint 2", a weld's 'rotation at joint
        3'), else by its elements too ("x' of element 3 at joint 2"); a rotation of one
        element end always names it ('rotation of element 3 at joint 2': a pin gives each
        element its own).  A freedom
        used at several places (an error, or the restrained number) lists each."""
        places: dict = {}
        for ne, end, kind in self.uses.get(n, ()):
            places.setdefault((kind, self.joint_at((ne, end, kind))), set()).add(ne)
        parts = []
        for (kind, j), els in places.items():
            els = sorted(els)
            if els == self.elements_at(j) and (kind != "rotation" or len(els) > 1):
                parts.append(f"{KIND_TEXT[kind]} at joint {j}")
            else:
                which = ", ".join(map(str, els))
                parts.append(f"{KIND_TEXT[kind]} of element{'s' if len(els) > 1 else ''} "
                             f"{which} at joint {j}")
        return "; ".join(parts) if parts else "unused"


@dataclass
class UseTable:
    """The uses of freedom numbers by non-virtual elements as arrays, in element then slot
    order (the order of ``uses``): the freedom checks run on these."""

    number: np.ndarray       #: freedom number of each use
    ne: np.ndarray           #: element number of each use
    slot: np.ndarray         #: 0..5: N1..N6
    joint: np.ndarray        #: joint number where the use sits (nii or nti)
    element_ne: np.ndarray   #: the non-virtual elements' numbers, nii and nti
    element_nii: np.ndarray
    element_nti: np.ndarray


def _use_table(cols) -> UseTable:
    """The :class:`UseTable` of the element :class:`~dames_core.geometry.Columns`.  A
    use's joint is that of the last element with its number (as ``element_joints``
    says, should element numbers repeat)."""
    elastic = ~cols.virtual()
    ne, nii, nti = (cols.ints(name)[elastic] for name in ("ne", "nii", "nti"))
    N = cols.slots()[elastic]
    k, slot = np.nonzero(N > 0)   # row-major: element order, then slot order
    # the row of the last element so numbered
    at = k if cols.lookup("ne").distinct else lookup(ne[k], ne)
    joint = np.where(slot < 3, nii[at], nti[at])
    return UseTable(N[k, slot], ne[k], slot, joint, ne, nii, nti)


def freedom_roles(model, columns=None) -> FreedomRoles:
    """Read the roles of the freedom numbers from the model's element and primary records
    (``columns``: the :class:`~dames_core.geometry.Columns` of the elements, when read)."""
    table = _use_table(columns if columns is not None else Columns(model.elements))
    used = np.unique(table.number)
    restrained = int(used[-1]) if used.size else None

    primary_coordinates: dict = {}
    for p in model.primaries:
        if int(p.npf) != 0:   # Example 7 names no freedom for phi3
            primary_coordinates.setdefault(int(p.npf), []).append(int(p.k))
    primary = {n: ks[0] for n, ks in primary_coordinates.items()}

    active = [n for n in used.tolist() if n != restrained and n not in primary]
    index = dict(zip(active, range(len(active))))
    return FreedomRoles(restrained=restrained, primary=primary, active=active, index=index,
                        primary_coordinates=primary_coordinates, table=table)
