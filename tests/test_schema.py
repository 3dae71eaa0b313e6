"""The record schema is declared once (dames_core.model) and every reader uses it."""
from __future__ import annotations

import dataclasses
import json

import pytest

from dames_core import model as dm
from dames_core import validate
from dames_core.errors import FileFormatError
from dames_core.io import deck
from dames_core.io.deck import deck_lines, format_deck, parse_deck
from dames_core.io.project import format_project, parse_project
from dames_core.model import (Characteristic, Element, Joint, Loop, Model, PrimaryCoordinate,
                              Settings, VariableMass)
from dames_gui import records as rk

RECORDS = (Characteristic, Element, Loop, Joint, VariableMass, PrimaryCoordinate)
RECORD_KINDS = (dm.INT, dm.COUNT, dm.REAL, dm.INTS)


def _numbers(cls):
    return (*cls.ATTRIBUTES, *(p for a in cls.ATTRIBUTES for p in a.parts))


@pytest.mark.parametrize("cls", RECORDS + (Settings,), ids=lambda c: c.__name__)
def test_every_field_has_a_kind_a_meaning_and_a_known_unit(cls):
    kinds = RECORD_KINDS if cls in RECORDS else RECORD_KINDS + (dm.BOOL, dm.TEXT, dm.OBJECT)
    assert [a.attr for a in cls.ATTRIBUTES] == [f.name for f in dataclasses.fields(cls)]
    for n in _numbers(cls):
        assert n.kind in kinds and n.meaning.strip() and n.name, n
        assert n.unit is None or n.unit in dm.UNITS, n
        assert (n.kind == dm.INTS) == bool(n.count), n   # a list's count has a name
    assert cls.FIELDS == tuple(n.name for n in cls.SCHEMA)
    assert cls.INTEGER_FIELDS == tuple(n.name for n in cls.SCHEMA
                                       if n.kind in (dm.INT, dm.COUNT, dm.INTS))


def test_units_have_one_text_per_unit_system():
    assert dm.UNIT_SYSTEMS == ("SI", "IPS")
    for name, texts in dm.UNITS.items():
        assert len(texts) == len(dm.UNIT_SYSTEMS) and all(texts), name
    assert dm.unit_text("length", "IPS") == "in" and dm.unit_text("length", "xyz") == "m"
    assert dm.unit_text(None, "IPS") == ""


def test_a_field_without_a_declaration_is_refused():
    with pytest.raises(TypeError, match="number()"):
        @dm.record("bad")
        class Bad:
            x: int = 0


def test_element_deck_fields_put_N1_to_N6_in_the_tuple():
    assert Element.FIELDS[5:14] == ("nii", "nti", "N1", "N2", "N3", "N4", "N5", "N6", "gic")
    n4 = Element.SCHEMA[Element.FIELDS.index("N4")]
    assert (n4.attr, n4.index, n4.kind) == ("N", 3, dm.INT)
    e = Element.from_values(list(range(19)))
    assert e.N == (7, 8, 9, 10, 11, 12) and e.values() == list(range(19))
    n4.set(e, 40)
    assert e.N == (7, 8, 9, 40, 11, 12) and n4.get(e) == 40


def test_record_names_and_numbers_are_those_of_validate():
    assert [c.RECORD for c in RECORDS] == ["characteristic", "element", "loop", "joint",
                                           "variable mass", "primary"]
    assert [c.NUMBER for c in RECORDS] == [None, "ne", "ln", "jn", None, "k"]
    assert {cls: count for cls, count in dm.RECORD_LISTS.values()} == {
        Element: "nel", Loop: "nl", Joint: "nj", VariableMass: "nvm", PrimaryCoordinate: "npc"}


def _model() -> Model:
    return Model(char=Characteristic(nel=1, nl=1, nco=2, nj=2, nvm=1, npc=1),
                 elements=[Element(1, 1.5, 0, 2.5, 1, 1, 2, (1, 2, 3, 4, 5, 6), 0.5, 0, 0.25,
                                   0, 1.0, 2.0)],
                 loops=[Loop(1, [1, -1])], joints=[Joint(1), Joint(2, 1.5, 0.5, [1])],
                 variable_masses=[VariableMass(2, 1, 1, 0.5)],
                 primaries=[PrimaryCoordinate(1, -1.4, 0.5, 4, [1])], estimates=[0.5])


def test_the_deck_writes_each_record_in_schema_order():
    m = _model()
    lines = [ln for ln in deck_lines(m) if not ln.startswith(";")]
    assert lines[0].split() == [str(v) if isinstance(v, int) else repr(v)
                                for v in map(lambda n: n.get(m.char), Characteristic.SCHEMA)]
    for rec, line in zip([m.elements[0], m.loops[0], *m.joints, m.variable_masses[0],
                          m.primaries[0]], lines[1:]):
        want = []
        for n in rec.SCHEMA:
            v = n.get(rec)
            want += [str(len(v)), *map(str, v)] if n.kind == dm.INTS else \
                [str(v) if n.integral else repr(float(v))]
        assert line.split() == want, rec
    assert deck.HEADERS["characteristic"].endswith(" ".join(Characteristic.FIELDS))
    assert deck.COUNT_FIELDS == ("nel", "nl", "nco", "nj", "ntf", "nvm", "npc")
    assert parse_deck(format_deck(m)) == m


@pytest.mark.parametrize("name", Element.FIELDS)
def test_the_deck_reads_each_element_field_as_its_kind(name):
    m = _model()
    lines = format_deck(m).splitlines()
    row = next(i for i, ln in enumerate(lines) if ln.startswith("; --- element")) + 1
    tokens = lines[row].split()
    tokens[Element.FIELDS.index(name)] = "1.5"
    lines[row] = " ".join(tokens)
    text = "\n".join(lines) + "\n"
    if name in Element.INTEGER_FIELDS:
        with pytest.raises(FileFormatError, match=f"element 1, field {name}: expected an "):
            parse_deck(text, path="x.dat")
    else:
        assert Element.SCHEMA[Element.FIELDS.index(name)].get(parse_deck(text).elements[0]) \
            == 1.5


def test_the_project_keys_are_the_record_attributes():
    m = _model()
    d = json.loads(format_project(m))
    assert list(d["characteristic"]) == [a.attr for a in Characteristic.ATTRIBUTES]
    for key, (cls, _) in dm.RECORD_LISTS.items():
        assert d[key] and all(list(r) == [a.attr for a in cls.ATTRIBUTES] for r in d[key])
    assert list(d["settings"]) == [a.attr for a in Settings.ATTRIBUTES]
    assert d["elements"][0]["N"] == [1, 2, 3, 4, 5, 6]
    assert parse_project(format_project(m)) == m


def test_gui_columns_are_the_schema_fields_in_order():
    for kind in rk.KINDS:
        fields = kind.factory.SCHEMA if kind.factory else (dm.ESTIMATE,)
        assert kind.fields == fields
        assert [c.name for c in kind.columns] == [n.name for n in fields]
        assert [c.tip for c in kind.columns] == [n.meaning for n in fields]
        assert [c.unit for c in kind.columns] == [n.unit or "" for n in fields]
        assert [c.kind for c in kind.columns] == [
            rk.INTS if n.kind == dm.INTS else rk.FLOAT if n.kind == dm.REAL else rk.INT
            for n in fields]
        if kind.factory:
            assert kind.problem_record == kind.factory.RECORD
        for c, n in zip(kind.columns, fields):
            for system, text in zip(dm.UNIT_SYSTEMS, dm.UNITS.get(n.unit, ("", ""))):
                assert c.tooltip(system) == f"{n.name}: {n.meaning}" + \
                    (f" [{text}]" if text else "")
    assert rk.FIELD_ALIASES == {"nle": "lpe", "npe": "mpe", "nedc": "nedec"}


def test_validate_checks_each_field_by_its_schema_kind():
    """A NaN in each real field, a 2.5 in each integral one (the first entry of a list):
    an error at that record and field, and no other."""
    from models import small_models
    from dames_core.model import VariableMass
    plain = small_models()[0].copy()
    plain.variable_masses = [VariableMass(1, 1, 1, 0.0)]   # (a model to plant it in)
    plain.char.nvm = 1
    for cls in RECORDS:
        key = next((k for k, (c, _) in dm.RECORD_LISTS.items() if c is cls), None)
        for n in cls.SCHEMA:
            if cls is Characteristic and n.integral:
                continue   # the counts: "must be a whole number" (test_validate)
            base = next(m for m in small_models() + [plain] if key is None or any(
                n.kind != dm.INTS or n.get(rec) for rec in getattr(m, key)))
            m = base.copy()
            rec = m.char if key is None else next(
                r for r in getattr(m, key) if n.kind != dm.INTS or n.get(r))
            bad = float("nan") if n.kind == dm.REAL else 2.5
            if n.kind == dm.INTS:
                n.get(rec)[0], field = bad, f"{n.name}(1)"
            else:
                n.set(rec, bad)
                field = n.name
            found = [(p.record, p.field) for p in validate.validate(m) if p.severity == "error"]
            assert found == [(cls.RECORD, field)], (cls.__name__, n.name, found)


