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

from dataclasses import dataclass, field

#: (end, kind) of N1..N6, in the order of the rows of thesis eq. 22
SLOTS = (("i", "rotation"), ("i", "x"), ("i", "y"),
         ("t", "rotation"), ("t", "x"), ("t", "y"))
SLOT_NAMES = ("N1", "N2", "N3", "N4", "N5", "N6")

_KIND_TEXT = {"rotation": "rotation", "x": "translation along x'", "y": "translation along y'"}


@dataclass
class FreedomRoles:
    """Who is who among the freedom numbers of a model (see the module docstring)."""

    restrained: int | None   #: largest freedom number used by a non-virtual element
    primary: dict            #: freedom number -> primary coordinate k (the first record naming it)
    active: list             #: sorted active freedom numbers
    index: dict              #: active freedom number -> 0-based stiffness-matrix row
    uses: dict               #: freedom number -> [(ne, 'i'|'t', 'rotation'|'x'|'y'), ...]
    #: freedom number -> every primary coordinate naming it (Example 7: 4 -> [4, 5])
    primary_coordinates: dict = field(default_factory=dict)
    #: element number -> (nii, nti), to place a use at its joint
    element_joints: dict = field(default_factory=dict)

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

    def joint_of(self, n: int) -> int | None:
        """The joint where freedom n sits; None when unused or at several joints."""
        joints = self.joints_of(n)
        return joints[0] if len(joints) == 1 else None

    def describe(self, n: int) -> str:
        """A sentence for a user, e.g. 'freedom 4: primary (phi1), rotation at joint 1'."""
        role = self.role(n)
        text = f"freedom {n}: {role}"
        if role == "primary":
            text += " (" + ", ".join(f"phi{k}" for k in self.primary_coordinates[n]) + ")"
        joints = self.joints_of(n)
        if role == "restrained" or not joints:
            return text
        kinds = " / ".join(_KIND_TEXT[k] for k in self.kinds_of(n))
        where = ", ".join(str(j) for j in joints)
        return f"{text}, {kinds} at joint{'s' if len(joints) > 1 else ''} {where}"


def freedom_roles(model) -> FreedomRoles:
    """Read the roles of the freedom numbers from the model's element and primary records."""
    uses: dict = {}
    element_joints = {}
    for e in model.elements:
        if e.is_virtual:
            continue
        element_joints[int(e.ne)] = (int(e.nii), int(e.nti))
        for n, (end, kind) in zip(e.N, SLOTS):
            if int(n) > 0:
                uses.setdefault(int(n), []).append((int(e.ne), end, kind))
    restrained = max(uses) if uses else None

    primary_coordinates: dict = {}
    for p in model.primaries:
        if int(p.npf) != 0:   # Example 7 names no freedom for phi3
            primary_coordinates.setdefault(int(p.npf), []).append(int(p.k))
    primary = {n: ks[0] for n, ks in primary_coordinates.items()}

    active = sorted(n for n in uses if n != restrained and n not in primary)
    index = {n: i for i, n in enumerate(active)}
    return FreedomRoles(restrained=restrained, primary=primary, active=active, index=index,
                        uses=uses, primary_coordinates=primary_coordinates,
                        element_joints=element_joints)
