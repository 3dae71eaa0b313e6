"""The .dames project file: lossless with the deck, strict and precise when wrong."""
from __future__ import annotations

import json

import pytest

from conftest import ROOT, THESIS_DECKS
from dames_core.errors import FileFormatError
from dames_core.io import read_model, write_model
from dames_core.io.deck import format_deck
from dames_core.io.project import FORMAT_VERSION, format_project, parse_project

DECKS = sorted(THESIS_DECKS.glob("*.dat"))


@pytest.fixture
def ex7_dict(deck):
    return json.loads(format_project(read_model(deck("ex7"))))


def project_error(data) -> FileFormatError:
    text = data if isinstance(data, str) else json.dumps(data)
    with pytest.raises(FileFormatError) as info:
        parse_project(text, path="p.dames")
    return info.value


@pytest.mark.parametrize("path", DECKS, ids=lambda p: p.stem)
def test_deck_project_deck_is_lossless(path, tmp_path):
    model = read_model(path)
    first = tmp_path / "first.dat"
    write_model(model, first)
    project = tmp_path / "model.dames"
    write_model(read_model(first), project)
    again = read_model(project)
    second = tmp_path / "second.dat"
    write_model(again, second)
    again.source = model.source
    assert again == model
    assert second.read_text() == first.read_text()


def test_project_keeps_what_a_deck_cannot(deck):
    m = read_model(deck("ex6"))
    m.title = "Slider crank\nequilibrium"
    m.settings.tolerance = 1e-12
    m.settings.integrator = "rk4"
    m.settings.gui = {"curves": ["phi1", "phi3"], "zoom": 1.5}
    m.code.usload = "usl(12)=-5"           # a text without a final newline
    back = parse_project(format_project(m))
    back.source = m.source
    assert back == m


def test_project_is_readable_json_with_named_fields(deck):
    text = format_project(read_model(deck("ex1a")))
    d = json.loads(text)
    assert d["format_version"] == FORMAT_VERSION
    assert d["characteristic"]["kd"] == 1 and d["characteristic"]["el"] == 207000000.0
    assert d["elements"][0]["N"] == [4, 5, 5, 1, 2, 3]
    assert d["primaries"][0] == {"k": 1, "ti": -1.4, "tiv": 0.0, "npf": 4, "elements": [1]}
    assert "fpc(1)=0" in d["code"]["drive"]         # multi-line texts are lists of lines
    assert '    {"ne": 1, "cl": 1.0,' in text           # one record per line


def test_json_syntax_error_names_line_and_column(ex7_dict):
    text = json.dumps(ex7_dict, indent=1).splitlines()
    text[5] = text[5].rstrip(",")                       # a missing comma on line 6
    err = project_error("\n".join(text))
    col = len(text[6]) - len(text[6].lstrip()) + 1      # where the next item starts
    assert err.line == 7 and err.column == col
    assert str(err).startswith(f"p.dames, line 7, col {col}: not valid JSON: Expecting ','")


@pytest.mark.parametrize("edit, where, message", [
    (lambda d: d["elements"][2].update(N=[1, 2, 3]), "elements[2].N", "expected 6 integers"),
    (lambda d: d["elements"][0].update(nii=1.5), "elements[0].nii", "expected an integer, got 1.5"),
    (lambda d: d["characteristic"].update(nel="7"), "characteristic.nel",
     'expected an integer, got "7"'),
    (lambda d: d["joints"][1].update(xma=None), "joints[1].xma",
     "expected a finite number, got null"),
    (lambda d: d["loops"][0].update(elements=[3, "4"]), "loops[0].elements",
     "expected a list of integers"),
    (lambda d: d["estimates"].__setitem__(1, True), "estimates[1]",
     "expected a finite number, got true"),
    (lambda d: d.update(elements={}), "elements", "expected a list, got {}"),
    (lambda d: d["settings"].update(derive=1), "settings.derive", "expected true or false"),
    (lambda d: d["settings"].update(max_iterations=2.5), "settings.max_iterations",
     "expected an integer"),
    (lambda d: d["code"].update(drive=[1, 2]), "code.drive", "expected a text or a list of lines"),
])
def test_wrong_types_name_the_json_path(ex7_dict, edit, where, message):
    edit(ex7_dict)
    err = project_error(ex7_dict)
    assert str(err).startswith(f"p.dames: {where}: {message}"), str(err)


def test_non_finite_numbers_are_refused(ex7_dict):
    text = json.dumps(ex7_dict).replace('"gr": 386.0', '"gr": NaN')
    assert str(project_error(text)).startswith("p.dames: characteristic.gr: expected a finite")


def test_newer_format_version_is_refused(ex7_dict):
    ex7_dict["format_version"] = FORMAT_VERSION + 1
    err = project_error(ex7_dict)
    assert "written by a newer DAMES" in str(err) and "format_version" in str(err)
    del ex7_dict["format_version"]
    assert "format_version: missing" in str(project_error(ex7_dict))
    assert "expected a JSON object" in str(project_error("[1, 2]"))


@pytest.mark.parametrize("edit, where", [
    (lambda d: d.update(color="red"), "color"),
    (lambda d: d["elements"][3].update(E=1.0), "elements[3].E"),
    (lambda d: d["settings"].update(speed=2), "settings.speed"),
    (lambda d: d["code"].update(uscon="return"), "code.uscon"),
])
def test_unknown_keys_are_errors(ex7_dict, edit, where):
    edit(ex7_dict)
    assert str(project_error(ex7_dict)).startswith(f"p.dames: {where}: unknown key")


def test_missing_record_field_is_an_error_but_missing_sections_default(ex7_dict):
    del ex7_dict["joints"][0]["xmoi"]
    assert "joints[0]: missing field(s) xmoi" in str(project_error(ex7_dict))
    m = parse_project(json.dumps({"format_version": 1}))
    assert m.elements == [] and m.char.nel == 0 and m.settings.tolerance == 1e-10


def test_integral_floats_and_int_reals_are_accepted(ex7_dict):
    ex7_dict["elements"][0]["ne"] = 1.0
    ex7_dict["elements"][0]["cl"] = 9
    ex7_dict["settings"]["tolerance"] = 0
    m = parse_project(json.dumps(ex7_dict))
    assert type(m.elements[0].ne) is int and type(m.elements[0].cl) is float
    assert m.settings.tolerance == 0.0


def test_deck_text_after_project_equals_first_deck_text(deck):
    m = read_model(deck("ex8b"))
    assert format_deck(parse_project(format_project(m))) == format_deck(m)


SHIPPED = sorted((ROOT / "examples").glob("*.dames"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_example_projects_load_and_round_trip(path):
    m = read_model(path)
    back = parse_project(format_project(m))
    back.source = m.source
    assert back == m
    assert format_project(back) == format_project(m)
