"""The degree of static indeterminacy of the structure (docs/theory.md, "Static
indeterminacy of the structure").

The structure is the one DAMES solves (:class:`~dames_core.structure.Structure`):
the active freedoms free, the restrained and the primary ones held, virtual elements
absent.  Its equilibrium matrix B (n_active x 3 n_el) maps the elements' natural
loads (N, M_i, M_t) to the loads at the active freedoms, P = sum_e A_e (N, M_i, M_t)_e,
with the element's own A (:func:`~dames_core.structure.statics_matrix`, through
:meth:`Structure.element_matrices`) and its rows (:attr:`Structure.rows`).  The
null space of B are the self-stress states: natural loads in equilibrium with no load
at all.  Their number, 3 n_el - rank B, is the number of redundants; those that are
not inert (:attr:`Indeterminacy.inert`) make the natural loads, and so the reactions
and the driving loads, depend on the elements' EA and EI.  (rank B < n_active is a
mechanism, which the structure solve reports; it is not repeated here.)

For a rigid-body mechanism (kd = 1) the driving loads must not depend on the
stiffnesses, so :func:`problems` warns there, naming the elements and joints of each
redundant loop; an elastic frame (kd = 2) is meant to be indeterminate, and kd 0 and
3 never solve the structure.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import DamesError, Problem
from .geometry import Geometry
from .lapack import qr_r_pivoted, solve_upper   # (scipy.linalg's, without its import)
from .structure import Structure

#: pivots of the QR of the scaled B below this fraction of the largest count as 0
RANK_RTOL = 1e-9
#: a self-stress entry below this fraction of its vector's largest is no part of its loop
LOOP_RTOL = 1e-8
#: above this many active freedoms the count is skipped: B is dense here, and its QR
#: costs seconds above it on a loaded core (and runs at every check in the editor)
MAX_ACTIVE = 600
#: the doc that shows how a slider is modelled (the message's advice)
SLIDERS = "docs/deck-format.md, Sliders"


@dataclass(frozen=True)
class Indeterminacy:
    """The degree of static indeterminacy of a structure at one configuration."""

    redundants: int       #: 3 n_el - rank B: the self-stress states
    rank: int             #: rank of B
    n_active: int         #: rows of B
    #: the self-stress states that no load can change: a natural load (an element's N,
    #: or a combination of its M_i, M_t) that reaches no active freedom -- an element
    #: held at every freedom, the end moments of a bar whose only active freedom is along
    #: its axis.  The deformation of that part is zero whatever the load, so its share
    #: of the loads is zero whatever EA and EI; it decides nothing.
    inert: int
    #: one (element numbers, joint numbers, pinned joint numbers) per state of a basis
    #: of the other self-stress states (``effective`` of them): the elements it loads,
    #: the joints where two or more of their ends meet, and those of these joints where
    #: the ends turn apart (a pin: more than one rotation freedom there)
    loops: tuple = ()

    @property
    def effective(self) -> int:
        """The redundants whose share of the loads depends on EA and EI."""
        return self.redundants - self.inert


def equilibrium_matrix(structure: Structure, q) -> np.ndarray:
    """B (n_active, 3 n_el) at q: column 3k + j is natural load j (N, M_i, M_t) of the
    k-th elastic element, its rows the loads that load puts on the active freedoms
    (held slots drop out; slots of one freedom add)."""
    _, A, _ = structure.element_matrices(q)       # the element's own A (n_el, 6, 3)
    rows = structure.rows                         # (n_el, 6), -1 where held
    ne = rows.shape[0]
    B = np.zeros((structure.n_active, 3 * ne))
    k, s = np.nonzero(rows >= 0)
    for j in range(3):
        np.add.at(B, (rows[k, s], 3 * k + j), A[k, s, j])
    return B


def degree(structure: Structure, q) -> Indeterminacy | None:
    """The :class:`Indeterminacy` of ``structure`` at q, or None when it has more than
    :data:`MAX_ACTIVE` active freedoms (the dense QR costs seconds there; such a model
    is a large elastic frame, kd = 2, which is not checked anyway)."""
    ne = structure.rows.shape[0]
    if structure.n_active > MAX_ACTIVE:
        return None
    # rows and columns scaled to unit length: forces against moments and N against M
    # (the units) do not decide what is small.  The scaled natural loads have the same
    # non-zero pattern and the same null space structure.
    Bs = _scaled(equilibrium_matrix(structure, q))
    live = _live_columns(Bs)
    rank, basis = _null_basis(Bs[:, live])
    full = np.zeros((3 * ne, basis.shape[1]))
    full[live] = basis
    return Indeterminacy(3 * ne - rank, rank, structure.n_active, 3 * ne - live.size,
                         _loops(structure, full))


def _scaled(B):
    r = np.sqrt((B ** 2).sum(axis=1))
    B = B / np.where(r > 0, r, 1.0)[:, None]
    c = np.sqrt((B ** 2).sum(axis=0))
    return B / np.where(c > 0, c, 1.0)[None, :]


def _live_columns(Bs) -> np.ndarray:
    """The natural loads that can carry a deformation: per element its N unless its
    column of B is zero, and as many of its M_i, M_t as its two moment columns have
    rank (the larger one when they are parallel).  The others span the inert
    self-stress states (:attr:`Indeterminacy.inert`): with the flexibility
    block-diagonal per element and per part (EA apart from EI), a change of EA or EI
    changes the natural loads by dn = (I - S B^T K^-1 B) dS d with d = B^T X, which
    is zero along a part whose deformation d is zero whatever X."""
    ne = Bs.shape[1] // 3
    norm = np.sqrt((Bs ** 2).sum(axis=0)).reshape(ne, 3)     # 0 or 1 (scaled)
    live = norm > 0.5
    Mi, Mt = Bs[:, 1::3], Bs[:, 2::3]
    cos = np.abs((Mi * Mt).sum(axis=0))                       # of two unit columns
    parallel = live[:, 1] & live[:, 2] & (cos > 1.0 - RANK_RTOL)
    live[parallel, 2] = False
    return np.flatnonzero(live.ravel())


def _null_basis(Bs):
    """(rank, null-space basis) of Bs by QR with column pivoting: Bs P = Q [R11 R12],
    null vectors P [-R11^-1 R12; I] -- each 1 at one non-pivot natural load and 0 at the
    others (the "cut" redundants of the force method), so a vector loads one loop,
    not all of them."""
    n = Bs.shape[1]
    if not Bs.size:
        return 0, np.eye(n)
    R, piv = qr_r_pivoted(Bs)
    d = np.abs(np.diag(R))
    rank = int(np.count_nonzero(d > RANK_RTOL * d.max(initial=0.0)))
    R11, R12 = R[:rank, :rank], R[:rank, rank:n]
    basis = np.zeros((n, n - rank))
    basis[piv[:rank]] = -solve_upper(R11, R12) if rank else 0.0
    basis[piv[rank:], np.arange(n - rank)] = 1.0
    return rank, basis


def _loops(structure: Structure, basis) -> tuple:
    """(element numbers, joint numbers, pinned joint numbers) of each column of
    ``basis`` (see :attr:`Indeterminacy.loops`)."""
    numbers = [structure.geom.element_numbers[k] for k in structure.elastic.tolist()]
    joint_numbers = structure.geom.joint_numbers        # (end_joint holds joint rows)
    out = []
    for v in basis.T:
        w = np.abs(v).reshape(-1, 3).max(axis=1)
        part = np.flatnonzero(w > LOOP_RTOL * w.max(initial=0.0))
        ends = structure.end_joint[part].ravel()
        turns = structure.N[part][:, [0, 3]].ravel()   # the rotation number at each end
        at, count = np.unique(ends, return_counts=True)
        meet = at[count > 1]
        pinned = [j for j in meet if np.unique(turns[ends == j]).size > 1]
        out.append((tuple(int(numbers[k]) for k in part),
                    tuple(int(joint_numbers[j]) for j in meet),
                    tuple(int(joint_numbers[j]) for j in pinned)))
    return tuple(out)


def _listing(numbers) -> str:
    numbers = [str(n) for n in numbers]
    return numbers[0] if len(numbers) == 1 else ", ".join(numbers[:-1]) + " and " + numbers[-1]


def message(ind: Indeterminacy, driving: bool = True) -> str:
    """The warning's text, e.g. "the structure is statically indeterminate (1 redundant):
    elements 2, 3 and 4 at joints 2, 3 close a stiff loop; the driving loads depend on
    their EA and EI. If joint 3 should slide, see docs/deck-format.md, Sliders"
    (``driving``: the structure has driving loads; else its reactions and element
    loads are named).  The joints that might slide are the loops' pins (a weld
    cannot be a slot), or all their joints when they have no pin."""
    n = ind.effective
    loops, joints, pins = [], set(), set()
    for elements, at, pinned in dict.fromkeys(ind.loops):   # (distinct loops, in order)
        where = f" at joint{'s' if len(at) > 1 else ''} {', '.join(map(str, at))}" if at \
            else ""
        loops.append(f"element{'s' if len(elements) > 1 else ''} {_listing(elements)}{where}")
        joints.update(at)
        pins.update(pinned)
    close = "close a stiff loop" if len(loops) == 1 else "close stiff loops"
    what = "the driving loads" if driving else "the reactions and element loads"
    joints = sorted(pins or joints)
    slide = (f"If joint {joints[0]} should slide" if len(joints) == 1 else
             f"If one of joints {', '.join(map(str, joints))} should slide") if joints else \
        "If a joint should slide"
    return (f"the structure is statically indeterminate ({n} redundant{'s' if n > 1 else ''}): "
            f"{'; '.join(loops)} {close}; {what} depend on their EA and EI. {slide}, "
            f"see {SLIDERS}")


def problems(model, geometry: Geometry, roles, q) -> list[Problem]:
    """The warning of a kd = 1 model whose structure (primary freedoms held) is
    statically indeterminate at q (the effective redundants), placed on the first
    element of its first loop; [] otherwise.

    kd = 1 only: inverse and forward dynamics report driving loads, reactions and
    element loads from the structure.  kd = 2 solves an elastic structure that may be
    indeterminate on purpose (a frame); kd 0 and 3 never solve one (kd = 3 reduces the
    loads by virtual work, whatever the structure).  A structure that cannot be formed
    (an element of zero length) is reported where it is formed; nothing is said here."""
    # (no active freedom: X = 0, every load goes straight to its support, whatever EA, EI)
    if model.char.kd != 1 or not roles.n_active or geometry.virtual.all():
        return []
    try:
        st = Structure(model, geometry, roles)
        ind = degree(st, q)
    except (DamesError, np.linalg.LinAlgError, ValueError):
        return []
    if ind is None or ind.effective == 0:
        return []
    return [Problem("element", ind.loops[0][0][0], None,
                    message(ind, bool(st.driving_labels)), "warning")]
