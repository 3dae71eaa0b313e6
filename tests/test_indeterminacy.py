"""The degree of static indeterminacy of the structure and its warning
(dames_core/indeterminacy.py; docs/theory.md, "Static indeterminacy of the structure").

A rigid-body mechanism's driving loads must not depend on EA and EI: the structure with
its driving and primary freedoms held is statically determinate.  The slider-crank with
its slot modelled as a plain pin is not, and its torque moves with one element's ami
(the reason for the warning); modelled as a slider it is, and does not."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import EXAMPLES, THESIS_DECKS
from dames_core import api
from dames_core.assembly import prepare
from dames_core.indeterminacy import degree, equilibrium_matrix
from dames_core.model import Characteristic, Element, Joint, Model
from dames_core.validate import validate

INVERTED = EXAMPLES / "inverted-slider-crank.dat"
INDETERMINATE = "the structure is statically indeterminate"


def _degree(model):
    """The Indeterminacy of a checked model's structure at its start position."""
    problems, a = prepare(model)
    assert a is not None, [str(p) for p in problems if p.severity == "error"]
    return degree(a.structure(), a.start_position())


def _warnings(model):
    return [p for p in validate(model) if INDETERMINATE in p.message]


def _slot_as_pin(tt=0.02):
    """The inverted slider-crank with the slot as a plain pin: the crank's x' at the
    block (its own freedom 2, the block sliding along the link) shared with the link's
    (freedom 5).  The freedoms are renumbered to close the gap 2 leaves."""
    m = api.load(INVERTED)
    m.char.tt = tt
    renumber = {n: n - 1 if n > 2 else n for n in range(1, 17)}
    for e in m.elements:
        if e.ne == 1:
            e.N = [16, 16, 16, 1, 5, 3]
        e.N = [renumber.get(n, n) for n in e.N]
    return m


def _slider(tt=0.02):
    m = api.load(INVERTED)
    m.char.tt = tt
    return m


def _torque(model, element, ami):
    model.elements[element - 1].ami = ami
    return api.run(model).extras["driving_loads"][:, 0]


# -- the slider-crank: the slot as a pin against the slider ---------------------------------

def test_the_slot_as_a_pin_is_one_redundant_warned_by_its_elements_and_joints():
    ind = _degree(_slot_as_pin())
    assert (ind.redundants, ind.inert, ind.effective) == (1, 0, 1)
    w = _warnings(_slot_as_pin())
    assert len(w) == 1 and w[0].severity == "warning" and w[0].record == "element"
    assert w[0].message == (
        "the structure is statically indeterminate (1 redundant): elements 1, 2 and 3 at "
        "joints 2, 3 close a stiff loop; the driving loads depend on their EA and EI. If "
        "joint 2 should slide, see docs/deck-format.md, Sliders")


def test_the_slot_as_a_pin_makes_the_torque_depend_on_an_inertia():
    """The reason for the warning: the same motion, another ami of the crank, and the
    motor torque moves (the self-stress bends the crank and stretches the link between
    the pins at O4 and B).  The slider's torque (below) is the right one: the pin's is
    99 % off with the deck's ami = 1e-9, 41 % with 1e-7."""
    right = _torque(_slider(), 1, 1e-9)
    soft, stiff = _torque(_slot_as_pin(), 1, 1e-9), _torque(_slot_as_pin(), 1, 1e-7)
    assert np.all(stiff > 50 * soft)
    assert np.all(np.abs(soft - right) > 0.98 * right)
    assert np.all(np.abs(stiff - right) > 0.3 * right)


def test_the_slider_is_determinate_unwarned_and_its_torque_independent_of_ami():
    ind = _degree(_slider())
    assert (ind.redundants, ind.effective) == (0, 0) and ind.loops == ()
    assert _warnings(_slider()) == []
    soft = _torque(_slider(), 1, 1e-9)
    for element in (1, 2):
        np.testing.assert_allclose(_torque(_slider(), element, 1e-7), soft, rtol=1e-7)


# -- small structures ------------------------------------------------------------------------

def _frame(kd, elements, joints, nco=0, nl=0):
    char = Characteristic(nel=len(elements), nl=nl, nco=nco, nj=len(joints), dt=0.1,
                          tt=0.1, kd=kd, gr=9.81, el=2.1e11)
    return Model(char=char, elements=elements, joints=joints)


def _ring():
    """A closed square ring of four beams with rigid corners, clamped at joint 1
    (freedom 10 held): 3 redundants, none inert."""
    els = [Element(ne=1, cl=1.0, alc=0.0, nii=1, nti=2, N=[10, 10, 10, 1, 2, 3]),
           Element(ne=2, cl=1.0, alc=90.0, nii=2, nti=3, N=[1, 2, 3, 4, 5, 6]),
           Element(ne=3, cl=1.0, alc=180.0, nii=3, nti=4, N=[4, 5, 6, 7, 8, 9]),
           Element(ne=4, cl=1.0, alc=270.0, nii=4, nti=1, N=[7, 8, 9, 10, 10, 10])]
    for e in els:
        e.ar, e.ami = 1e-3, 1e-6
    joints = [Joint(jn=1), Joint(jn=2, path=[1]), Joint(jn=3, path=[1, 2]),
              Joint(jn=4, path=[1, 2, 3])]
    return _frame(2, els, joints)


def _two_bar():
    """Two beams welded at joint 2, clamped at joint 1: a cantilever, determinate."""
    els = [Element(ne=1, cl=1.0, nii=1, nti=2, N=[7, 7, 7, 1, 2, 3], ar=1e-3, ami=1e-6),
           Element(ne=2, cl=1.0, alc=90.0, nii=2, nti=3, N=[1, 2, 3, 4, 5, 6], ar=1e-3,
                   ami=1e-6)]
    joints = [Joint(jn=1), Joint(jn=2, path=[1]), Joint(jn=3, path=[1, 2])]
    return _frame(2, els, joints)


def test_a_closed_ring_has_three_redundants_and_a_two_bar_none():
    ring, bar = _degree(_ring()), _degree(_two_bar())
    assert (ring.redundants, ring.rank, ring.n_active, ring.effective) == (3, 9, 9, 3)
    assert (bar.redundants, bar.rank, bar.n_active) == (0, 6, 6)
    # the three self-stress states of the ring each load the whole ring
    assert {els for els, _, _ in ring.loops} == {(1, 2, 3, 4)}


def test_the_equilibrium_matrix_is_the_assembled_element_statics():
    """P = B (N, M_i, M_t): B times the natural loads of a solve is the load vector on the
    active freedoms (K X = P with P = B S B^T X)."""
    model = _two_bar()
    _, a = prepare(model)
    st, q = a.structure(), a.start_position()
    P = np.arange(1.0, 7.0)
    sol = st.solve(q, P)
    B = equilibrium_matrix(st, q)
    np.testing.assert_allclose(B @ sol.natural.ravel(), P, rtol=1e-9)


def test_an_element_held_at_every_freedom_is_inert_not_warned():
    """The four-bar in inverse dynamics with its ground link an elastic element held at
    both ends: 3 redundants (a clamped-clamped beam) that no load reaches; no warning."""
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.kd, m.char.tt = 1, 0.02
    ground = m.elements[3]
    ground.ar, ground.ami, ground.N = 2e-4, 6.67e-9, [10] * 6
    ind = _degree(m)
    assert (ind.redundants, ind.inert, ind.effective) == (3, 3, 0)
    assert _warnings(m) == []


def test_the_fourbar_is_determinate_in_inverse_dynamics():
    m = api.load(EXAMPLES / "fourbar.dames")
    m.char.kd, m.char.tt = 1, 0.02
    ind = _degree(m)
    assert (ind.redundants, ind.rank, ind.n_active) == (0, 9, 9)
    assert _warnings(m) == []


def test_a_portal_frame_in_static_analysis_is_indeterminate_and_not_warned():
    """Pinned columns, rigid corners: one redundant, meant by the user of kd = 2."""
    m = api.load(EXAMPLES / "portal-frame.dat")
    ind = _degree(m)
    assert (ind.redundants, ind.effective) == (1, 1)
    assert _warnings(m) == []
    m.char.kd, m.char.dt, m.char.tt = 1, 0.1, 0.1   # where the loads are reported: warned
    assert len(_warnings(m)) == 1


# -- every shipped example and thesis deck ---------------------------------------------------

#: (redundants, inert) of the structure at the start position, and whether it warns
#: (kd = 1 with effective redundants); None: kd = 3, which never solves the structure
#: (Example 8 starts its contact elements at length 0: no structure can be formed)
SHIPPED = {
    "ex1a-pendulum-free": ((0, 0), False),
    "ex1b-pendulum-half-critical": ((0, 0), False),
    "ex1c-pendulum-critical": ((0, 0), False),
    "ex2-double-pendulum": ((0, 0), False),
    "ex3-car-rough-road": ((3, 0), True),      # body on two legs, both wheels pinned
    "ex4-disk-cam": ((5, 4), True),            # elements 1 and 2 in parallel at freedom 1
    "ex5-3r-robot": ((0, 0), False),
    "ex5-3r-mixed-loop-robot": ((0, 0), False),
    "ex6-slider-crank-equilibrium": ((1, 0), False),   # kd = 3: not warned
    "ex7-3r-robot-gravity": ((0, 0), False),
    "ex8a-spine-load-set-1": (None, False),
    "ex8b-spine-load-set-2": (None, False),
    "fourbar": ((0, 0), False),
    "slider-crank": ((0, 0), False),
    "inverted-slider-crank": ((0, 0), False),
    "portal-frame": ((1, 0), False),          # kd = 2: meant
}


def _shipped():
    return sorted([*EXAMPLES.glob("*.dames"), *EXAMPLES.glob("*.dat"),
                   *THESIS_DECKS.glob("*.dat")])


@pytest.mark.parametrize("path", _shipped(), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_model_has_its_documented_count_and_warning(path):
    model = api.load(path)
    count, warned = SHIPPED[path.stem]
    assert bool(_warnings(model)) == warned
    if count is not None:
        ind = _degree(model)
        assert (ind.redundants, ind.inert) == count
        # validate counts at the initial estimates: the same there
        _, a = prepare(model)
        q0 = np.array(model.initial_coordinates(), dtype=float)
        assert degree(a.structure(), q0) == ind
