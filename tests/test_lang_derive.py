"""Symbolic execution of #uscons: branches, forward gotos, and when derivation gives up."""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from dames_core.lang import parse_section
from dames_core.lang.derive import DerivationUnavailable, T, derive, phi, phid


def derived(text, M=3):
    tree, errs = parse_section(text, "uscons", M)
    assert errs == []
    return derive(tree, M)


def test_a_forward_goto_on_a_coordinate_condition_becomes_a_piecewise():
    d = derived("ntc=1\nif(ti(1)>0)\ngoto 10\nendif\ntc(1)=sqr(ti(1))*tm\ngoto 20\n10:\n"
                "tc(1)=sin(ti(1))\n20:")
    G = lambda x: d.position(0.5, np.array([x, 0.0, 0.0]), np.zeros(3))[0][0, 0]  # noqa
    assert G(0.3) == pytest.approx(math.cos(0.3))        # branch of label 10
    assert G(-0.3) == pytest.approx(2 * -0.3 * 0.5)      # the fall-through branch
    gt = d.position(0.5, np.array([-0.3, 0, 0.0]), np.zeros(3))[1][0]
    assert gt == pytest.approx(0.09)


def test_nst_decides_its_branches_directly_and_sc_rows_follow_tc_rows():
    d = derived("ntc=1\nnsc=1\nif(nst=2)\ngoto 10\nendif\ntc(1)=tm*tm-ti(1)\n"
                "sc(1)=ti(2)*ti(3)\ngoto 20\n10:\ntc(1)=1/0\n20:")
    assert d.exprs["ptc"] == {(1, 1): -1} and d.exprs["pttc"] == {1: 2 * T}
    assert d.exprs["psc"] == {(1, 2): phi(3), (1, 3): phi(2)}
    assert d.exprs["dpsc"] == {(1, 2): phid(3), (1, 3): phid(2)}
    Gd, gtd = d.acceleration(0.0, np.array([0.0, 1.0, 2.0]), np.array([0.0, 5.0, 7.0]))
    assert Gd.tolist() == [[0, 0, 0], [0, 7.0, 5.0]] and gtd.tolist() == [2.0, 0.0]


def test_a_clamp_on_ti_is_part_of_the_derivation():
    d = derived("ntc=1\nif(ti(3)>45)\nti(3)=45.0\nendif\ntc(1)=sqr(ti(3))")
    G = lambda x: d.position(0, np.array([0, 0, x]), np.zeros(3))[0][0, 2]  # noqa: E731
    assert G(40.0) == pytest.approx(80.0) and G(50.0) == 0.0


def test_thesis_constants_stay_exact():
    d = derived("ntc=1\ntc(1)=sin(4*tm*2*pi-2*pi)*cos(2*pi)-ti(1)")
    assert sp.simplify(d.exprs["pttc"][1] - 8 * sp.pi * sp.cos(8 * sp.pi * T)) == 0


@pytest.mark.parametrize("text, words", [
    ("ntc=1\n5:\ntc(1)=ti(1)\nif(tm>1)\ngoto 5\nendif", "jumps backwards"),
    ("ntc=1\ntc(1)=tiv(1)-ti(2)", "uses phid1"),
    ("ntc=1\ntc(1)=tia(2)", "uses phidd2"),
    ("ntc=1\nptc(1,1)=1\ntc(ptc(1,1)+ti(1))=1", "index of tc depends on the state"),
    ("ntc=1\nif(ti(1)>0)\nntc=2\nendif", "ntc is not a fixed whole number"),
    ("ntc=1\ntc(1)=1/(ti(1)-ti(1))", "not finite"),
])
def test_derivation_gives_up_with_a_reason(text, words):
    with pytest.raises(DerivationUnavailable, match=words):
        derived(text)


def test_a_return_inside_a_symbolic_branch_ends_only_that_path():
    d = derived("ntc=1\ntc(1)=ti(2)\nif(ti(1)>0)\nreturn\nendif\ntc(1)=tm*ti(1)")
    G = lambda x: d.position(2.0, np.array([x, 0.0, 0.0]), np.zeros(3))[0][0]  # noqa: E731
    assert G(1.0).tolist() == [0.0, 1.0, 0.0]     # returned early: tc(1) = ti(2)
    assert G(-1.0).tolist() == [2.0, 0.0, 0.0]    # went on: tc(1) = tm*ti(1)
