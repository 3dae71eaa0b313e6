"""The project file's column-wise reading and writing, and the column-wise snapshot,
against their references: the record-by-record reading (which names every error), one
``json.dumps`` per record, and a copy of each record one by one."""
from __future__ import annotations

import copy
import json
import math

import pytest

from conftest import EXAMPLES
from dames_core.assembly import snapshot
from dames_core.errors import FileFormatError, ModelError
from dames_core.io import project
from dames_core.io.project import format_project, model_to_dict, parse_project
from dames_core.model import Characteristic, Element, Joint, Model

SHIPPED = sorted(EXAMPLES.glob("*.dames"))


def grid(n: int = 40) -> Model:
    """A chain of n elements, each joint placed by a virtual element (a frame's layout)."""
    elements = [Element(ne=i, cl=1.0 + i / 7, alc=90.0 * (i % 2), nii=i, nti=i + 1,
                        N=(3 * i - 2, 3 * i - 1, 3 * i, 3 * i + 1, 3 * i + 2, 3 * i + 3),
                        ar=5.4e-3, ami=3.7e-5) for i in range(1, n + 1)]
    joints = [Joint(jn=1)] + [Joint(jn=i + 1, xma=0.5 * i, path=[i]) for i in range(1, n + 1)]
    char = Characteristic(nel=n, nj=n + 1, kd=2, ntf=3 * n + 3, el=2.1e11)
    return Model(title="chain", char=char, elements=elements, joints=joints)


def by_records(text: str) -> Model:
    """The reference reading: every list section record by record."""
    saved = project._records_at_once
    project._records_at_once = lambda cls, layout, items: None
    try:
        return parse_project(text, path="p.dames")
    finally:
        project._records_at_once = saved


def field_types(model: Model) -> list:
    return [[type(getattr(r, a.attr)) for a in type(r).ATTRIBUTES]
            for key in ("elements", "loops", "joints", "variable_masses", "primaries")
            for r in getattr(model, key)]


@pytest.mark.parametrize("path", SHIPPED + [None], ids=lambda p: p.name if p else "chain")
def test_columns_read_what_the_records_read(path):
    text = path.read_text() if path else format_project(grid())
    fast, ref = parse_project(text, path="p.dames"), by_records(text)
    assert fast == ref and field_types(fast) == field_types(ref)


def test_other_layouts_than_the_writers_are_read_as_the_records_are():
    d = model_to_dict(grid(6))
    d["elements"][2] = dict(reversed(d["elements"][2].items()))   # keys in another order
    d["elements"][3]["nii"] = 4.0                               # an integral float
    d["elements"][4]["cl"] = 3                                  # an integer for a real
    d["joints"][2]["path"] = [2.0]
    text = json.dumps(d)
    fast = parse_project(text)
    assert fast == by_records(text) and field_types(fast) == field_types(by_records(text))
    assert type(fast.elements[4].cl) is float and type(fast.elements[3].nii) is int
    assert fast.joints[2].path == [2] and type(fast.joints[2].path[0]) is int


@pytest.mark.parametrize("edit, where, message", [
    (lambda d: d["elements"][33].update(nti=True), "elements[33].nti",
     "expected an integer, got true"),
    (lambda d: d["elements"][29].update(ar=math.nan), "elements[29].ar",
     "expected a finite number, got NaN"),
    (lambda d: d["elements"][17].update(N=[1, 2, 3, 4, 5]), "elements[17].N",
     "expected 6 integers"),
    (lambda d: d["joints"][38].update(path=[1, "2"]), "joints[38].path",
     "expected a list of integers"),
    (lambda d: d["elements"][25].update(cl=10 ** 400), "elements[25].cl",
     "expected a finite number"),
    (lambda d: d["joints"][12].pop("xma"), "joints[12]", "missing field(s) xma"),
    (lambda d: d["elements"][31].update(nii=10 ** 400), "elements[31].nii",
     "expected an integer"),
    (lambda d: d["elements"][8].update(N=[1, 2, 3, 4, 5, -10 ** 400]), "elements[8].N",
     "expected 6 integers"),
])
def test_an_error_deep_in_a_large_list_names_its_record(edit, where, message):
    d = model_to_dict(grid())
    edit(d)
    with pytest.raises(FileFormatError) as info:
        parse_project(json.dumps(d), path="p.dames")
    assert str(info.value).startswith(f"p.dames: {where}: {message}"), str(info.value)


def test_the_writer_writes_each_record_as_json_dumps_does():
    m = grid(12)
    m.elements[3].cl = 1e-17
    m.elements[4].alc = 123456789012345678.0
    m.elements[5].N = [7, 8, 9, 10, 11, 12]        # a list where a tuple is usual
    text = format_project(m)
    lines = {line.rstrip(",") for line in text.splitlines()}
    for key, records in model_to_dict(m).items():
        if key in project._LISTS:
            for r in records:
                assert "    " + json.dumps(r) in lines
    assert parse_project(text) == parse_project(format_project(parse_project(text)))
    m.elements[7].ami = math.inf
    with pytest.raises(ModelError, match="NaN or infinite"):
        format_project(m)


def test_a_snapshot_is_equal_and_shares_no_list():
    m = grid(8)
    m.joints[3].note = "an attribute the others lack"     # a record of another layout
    m.elements[2].N = [1, 2, 3, 4, 5, 6]                  # a list in a tuple's place
    s = snapshot(m)
    assert s == m and s.joints[3].note == m.joints[3].note
    for a, b in zip(m.elements + m.joints, s.elements + s.joints):
        assert a is not b and type(a) is type(b)
        for name, value in vars(a).items():
            if isinstance(value, list):
                assert getattr(b, name) is not value
    before = copy.deepcopy(s)
    m.joints[4].path.append(99)
    m.elements[2].N.append(7)
    m.elements[0].cl = 5.0
    assert s == before
