"""The roles of the freedom numbers, read from the element records (thesis-notes)."""
from __future__ import annotations

import pytest

from dames_core.api import load
from dames_core.freedoms import freedom_roles

from conftest import thesis_deck


def roles_of(name):
    return freedom_roles(load(thesis_deck(name)))


def test_example1_pendulum_roles():
    # N = 4 5 5 1 2 3: torque on the pivot's rotation 4, pivot translations restrained (5),
    # the mass joint free (1 2 3) -- thesis-notes, "The line element"
    r = roles_of("ex1a")
    assert r.restrained == 5
    assert r.primary == {4: 1}
    assert r.active == [1, 2, 3]
    assert r.index == {1: 0, 2: 1, 3: 2}
    assert [r.role(n) for n in range(0, 7)] == ["unused", "active", "active", "active",
                                                 "primary", "restrained", "unused"]
    assert r.uses[5] == [(1, "i", "x"), (1, "i", "y")]
    assert r.uses[1] == [(1, "t", "rotation")]
    assert r.joint_of(4) == 1 and r.joint_of(2) == 2
    assert r.joint_of(5) == 1   # both restrained uses sit at the pivot here
    assert r.describe(4) == "freedom 4: primary (phi1), rotation of element 1 at joint 1"
    assert r.describe(3) == "freedom 3: active, y' at joint 2"
    assert r.describe(5) == "freedom 5: restrained"
    assert r.describe(7) == "freedom 7: unused"


def test_example2_primary_freedoms_need_not_be_last_of_the_elastic_ones():
    # 8 9 9 1 2 3 and 7 2 3 4 5 6: primary 7 (hinge) and 8 (pivot), restrained 9
    r = roles_of("ex2")
    assert r.restrained == 9
    assert r.primary == {8: 1, 7: 2}
    assert r.active == [1, 2, 3, 4, 5, 6]
    assert r.joint_of(8) == 1 and r.joint_of(7) == 2
    # the hinge joint 2: rods 1 and 2 share the translations 2, 3 but not the rotation
    assert r.uses[2] == [(1, "t", "x"), (2, "i", "x")]
    assert r.uses[1] == [(1, "t", "rotation")]


def test_example3_primaries_among_actives_leave_gaps_in_the_rows():
    # ntf = 11 = Np + Mo with the primary freedoms 7, 8 numbered among the actives
    r = roles_of("ex3")
    assert r.restrained == 12
    assert r.primary == {7: 6, 8: 7}
    assert r.active == [1, 2, 3, 4, 5, 6, 9, 10, 11]
    assert r.index[9] == 6 and r.index[11] == 8
    assert r.describe(7) == "freedom 7: primary (phi6), y' at joint 4"
    # virtual elements 1, 2, 6, 7 use nothing
    assert not {ne for uses in r.uses.values() for ne, _, _ in uses} & {1, 2, 6, 7}


def test_example4_cam_follower_axial_freedom():
    # element 1: 2 2 2 2 1 2, element 2: 2 1 2 2 2 2 -- one free axial translation at joint 2
    r = roles_of("ex4")
    assert r.restrained == 2 and r.active == [1] and r.primary == {}
    assert r.uses[1] == [(1, "t", "x"), (2, "i", "x")]
    assert r.joint_of(1) == 2


def test_example7_npf_zero_is_ignored_and_one_freedom_may_serve_two_primaries():
    r = roles_of("ex7")
    assert r.restrained == 23
    # the base rotation 22 is not named by the npf = 0 record, so it stays active
    assert r.role(22) == "active" and r.joint_of(22) == 1
    assert r.primary_coordinates == {4: [4, 5]}
    assert r.primary == {4: 4}
    assert r.describe(4) == "freedom 4: primary (phi4, phi5), rotation at joint 3"
    assert 0 not in r.uses and 0 not in r.primary


def test_example8_virtual_elements_take_no_part_whatever_their_numbers():
    m = load(thesis_deck("ex8a"))
    r = freedom_roles(m)
    # virtual elements 29..31 carry 90, 88 and 1; only elastic elements count
    assert all(ne <= 28 for uses in r.uses.values() for ne, _, _ in uses)
    assert r.restrained == 90
    assert sorted(r.primary) == [69, 74, 79, 84, 88]
    assert len(r.active) == 84   # Np = 84, Mo = 5, restrained 90 = Np + Mo + 1


@pytest.mark.parametrize("name, np_", [("ex1a", 3), ("ex2", 6), ("ex3", 9), ("ex4", 1),
                                       ("ex5", 21), ("ex6", 11), ("ex7", 21), ("ex8a", 84)])
def test_active_count_matches_the_thesis_np(name, np_):
    # Np from ntf under each example's convention (thesis-decks/NOTES.md, section 4.5)
    r = roles_of(name)
    assert r.n_active == np_
    assert sorted(r.index.values()) == list(range(np_))


def test_ntf_does_not_change_the_roles():
    m = load(thesis_deck("ex6"))
    before = freedom_roles(m)
    m.char.ntf = 99
    assert freedom_roles(m) == before


def test_a_virtual_element_with_the_largest_number_does_not_set_the_restrained_number():
    m = load(thesis_deck("ex1a"))
    m2 = m.copy()
    virtual = m2.elements[0].__class__(ne=2, cl=1.0, nii=1, nti=2, N=(0, 0, 0, 0, 0, 50))
    m2.elements.append(virtual)
    m2.char.nel = 2
    assert freedom_roles(m2).restrained == 5
    # the same element made elastic takes part: 50 becomes the restrained number and 5 active
    virtual.ar = virtual.ami = 1.0
    r = freedom_roles(m2)
    assert r.restrained == 50 and r.role(5) == "active"


def _reference_uses(model):
    """freedom number -> uses, and element number -> (nii, nti), from the records one by
    one (the last element of a repeated number places its uses)."""
    from dames_core.freedoms import SLOTS
    uses, joints = {}, {}
    for e in model.elements:
        if e.is_virtual:
            continue
        joints[int(e.ne)] = (int(e.nii), int(e.nti))
        for n, (end, kind) in zip(e.N, SLOTS):
            if int(n) > 0:
                uses.setdefault(int(n), []).append((int(e.ne), end, kind))
    return uses, joints


def test_the_roles_are_read_from_each_element_record():
    from models import frame_slips, small_models
    for m in list(small_models()) + frame_slips()[:12]:
        r = freedom_roles(m)
        uses, joints = _reference_uses(m)
        assert sorted(r.uses.items()) == sorted(uses.items())
        assert r.element_joints == joints
        assert r.restrained == (max(uses) if uses else None)
        assert r.numbers() == sorted(uses)
        assert r.active == sorted(n for n in uses if n != r.restrained and n not in r.primary)
        for n in uses:
            assert r.joints_of(n) == sorted({joints[ne][end == "t"] for ne, end, _ in uses[n]})
