"""The editor's record rules: typed cells, the N1..N6 tuple, problems -> cells."""
import pytest

from dames_core.errors import Problem
from dames_core.model import Element, Joint, Model
from dames_gui import records as rk


def test_integral_fields_accept_integers_only():
    ne = rk.KIND["elements"].columns[0]
    assert rk.parse(ne, " 12 ") == 12
    for bad in ("1.5", "x", "1e3"):
        with pytest.raises(ValueError, match="whole number"):
            rk.parse(ne, bad)


def test_element_lists_are_signed_integers():
    lpe = rk.KIND["loops"].columns[1]
    assert rk.parse(lpe, "1 2 -7") == [1, 2, -7]
    assert rk.parse(lpe, "1, 2,-7") == [1, 2, -7]
    assert rk.parse(lpe, "") == []
    with pytest.raises(ValueError, match="'1 2 -7'"):
        rk.parse(lpe, "1 2.5")
    assert rk.display(lpe, [3, -4]) == "3 -4"


def test_floats_take_fortran_exponents():
    cl = rk.KIND["elements"].columns[1]
    assert rk.parse(cl, "1.5D-3") == pytest.approx(1.5e-3)
    with pytest.raises(ValueError, match="takes a number"):
        rk.parse(cl, "one")


def test_freedom_numbers_edit_one_place_of_the_tuple():
    m = Model(elements=[Element(ne=1, N=(1, 2, 3, 4, 5, 6))])
    kind = rk.KIND["elements"]
    col = kind.column_index("N4")
    assert rk.get_value(m, kind, 0, col) == 4
    rk.set_value(m, kind, 0, col, 40)
    assert m.elements[0].N == (1, 2, 3, 40, 5, 6)


def test_new_records_are_numbered_after_the_highest():
    m = Model(joints=[Joint(jn=1), Joint(jn=7)])
    assert rk.new_record(m, rk.KIND["joints"]).jn == 8
    assert rk.new_record(m, rk.KIND["estimates"]) == 0.0


def test_problem_points_to_its_cell():
    m = Model(elements=[Element(ne=5), Element(ne=3)], estimates=[0.1, 0.2])
    kind, row, col = rk.cell_of_problem(m, Problem("element", 3, "nti", "unknown joint"))
    assert (kind.key, row, kind.columns[col].name) == ("elements", 1, "nti")
    kind, row, col = rk.cell_of_problem(m, Problem("characteristic", None, "kd", "bad"))
    assert (kind.key, row, kind.columns[col].name) == ("char", 0, "kd")
    assert rk.cell_of_problem(m, Problem("element", 9, "nti", "x")) is None
    kind, row, _ = rk.cell_of_problem(m, Problem("estimates", 2, None, "x"))
    assert (kind.key, row) == ("estimates", 1)
    # the thesis's field names for list fields map to the model's attributes
    kind, _, col = rk.cell_of_problem(Model(joints=[Joint(jn=1)]),
                                      Problem("joint", 1, "path", "x"))
    assert kind.columns[col].name == "mpe"


def test_every_column_has_a_tooltip_with_units():
    for kind in rk.KINDS:
        for c in kind.columns:
            assert c.tip
    cl = rk.KIND["elements"].columns[1]
    assert "[m]" in cl.tooltip("SI") and "[in]" in cl.tooltip("IPS")


def test_list_counts_and_positions_point_to_their_cells():
    from dames_core.model import Loop, VariableMass
    m = Model(loops=[Loop(ln=1, elements=[1, 2])],
              variable_masses=[VariableMass(mnv=4), VariableMass(mnv=6)])
    kind, row, col = rk.cell_of_problem(m, Problem("loop", 1, "nle", "x"))
    assert kind.columns[col].name == "lpe"
    kind, row, col = rk.cell_of_problem(m, Problem("variable mass", 2, "den", "x"))
    assert (kind.key, row, kind.columns[col].name) == ("variable_masses", 1, "den")
