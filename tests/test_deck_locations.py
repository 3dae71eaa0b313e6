"""Model.locations: where each record field stood in the deck, named as validate's
Problems name it (the lead turns a Problem into FILE:LINE:COL from them)."""
from __future__ import annotations

import re

import pytest

from conftest import THESIS_DECKS, thesis_deck
from dames_core.io import read_model
from dames_core.io.deck import parse_deck
from dames_core.io.project import format_project, parse_project
from dames_core.model import INTS, RECORD_LISTS, Characteristic
from dames_core.validate import validate

DECKS = sorted(THESIS_DECKS.glob("*.dat"))
_TOKEN = re.compile(r"[^\s,]+")
_ENTRY = re.compile(r"(\w+)\((\d+)\)$")   # 'lpe(2)'


def token_at(lines: list, place: tuple) -> str:
    line, col = place
    return _TOKEN.match(lines[line - 1], col - 1).group()


def field_value(model, record, number, field):
    """The value a location's token must hold, looked up through the schema."""
    if record == "estimates":
        return model.estimates[int(_ENTRY.match(field or "estimate(1)").group(2)) - 1]
    if record == Characteristic.RECORD:
        rec = model.char
    else:
        cls, key = next((c, k) for k, (c, _) in RECORD_LISTS.items() if c.RECORD == record)
        recs = getattr(model, key)
        rec = recs[number - 1] if cls.NUMBER is None else \
            next(r for r in recs if getattr(r, cls.NUMBER) == number)
    if field is None:
        field = rec.SCHEMA[0].name
    entry = _ENTRY.match(field)
    for n in rec.SCHEMA:
        if n.kind == INTS and entry and entry.group(1) == n.name:
            return n.get(rec)[int(entry.group(2)) - 1]
        if n.kind == INTS and field == n.count:
            return len(n.get(rec))
        if n.name == field:
            return n.get(rec)
    raise KeyError(field)


@pytest.mark.parametrize("path", DECKS, ids=lambda p: p.stem)
def test_every_location_points_at_its_token(path):
    m = read_model(path)
    lines = path.read_text(encoding="latin-1").splitlines()
    for (record, number, field), place in m.locations.items():
        assert float(token_at(lines, place)) == float(field_value(m, record, number, field)), \
            (record, number, field, place)
    # every number of the deck has its own place (field None repeats the first one)
    places = [p for (_, _, field), p in m.locations.items() if field is not None]
    numeric = sum(len(_TOKEN.findall(ln.split(";", 1)[0])) for ln in
                  lines[:next(i for i, ln in enumerate(lines) if ln.startswith("#"))])
    assert len(set(places)) == len(places) == numeric


def test_the_thesis_names_find_their_tokens():
    path = thesis_deck("ex3")
    m = read_model(path)
    lines = path.read_text(encoding="latin-1").splitlines()
    loc = m.locations
    assert lines[loc[("characteristic", None, "gr")][0] - 1].startswith("8 1 7 8 ")
    assert token_at(lines, loc[("characteristic", None, "gr")]) == "386.0000"
    assert loc[("element", 3, None)] == loc[("element", 3, "ne")]
    assert token_at(lines, loc[("element", 3, "N6")]) == "7"
    assert token_at(lines, loc[("element", 3, "igtv")]) == "3"            # on the next line
    assert loc[("element", 3, "igtv")][0] == loc[("element", 3, "ne")][0] + 1
    assert token_at(lines, loc[("loop", 1, "nle")]) == "7"
    assert token_at(lines, loc[("loop", 1, "lpe(5)")]) == "-8"
    assert token_at(lines, loc[("joint", 5, "xma")]) == "6.476700e+02"
    assert token_at(lines, loc[("joint", 5, "npe")]) == "4"
    assert [token_at(lines, loc[("joint", 5, f"mpe({i})")]) for i in range(1, 5)] == \
        ["1", "2", "3", "4"]
    k = m.primaries[0].k
    assert token_at(lines, loc[("primary", k, "nedc")]) == str(m.primaries[0].nedc)
    assert token_at(lines, loc[("primary", k, "nedec(1)")]) == str(m.primaries[0].elements[0])
    assert float(token_at(lines, loc[("estimates", None, "estimate(2)")])) == m.estimates[1]
    assert loc[("estimates", None, None)] == loc[("estimates", None, "estimate(1)")]


BROKEN = """\
; a pendulum whose element 1 ends at a joint that is not there
1 0 1 2 0.005 2.5 1 3 9.81 2.07e8 1 1
1 1.0 0 0.0 1 1 3 4 5 5 1 2 3
  0.0 0 0.0 0 1.0 1.0
1 0 0 0
2 1 0 1 1
2 1 7 0.5
1 -1.4 0 4 1 9
#uscons
ntc=0
return
#end
"""


def test_a_problem_of_a_broken_deck_has_its_location():
    m = parse_deck(BROKEN, path="broken.dat")
    lines = BROKEN.splitlines()
    problems = {(p.record, p.number, p.field): p for p in validate(m) if p.severity == "error"}
    assert ("element", 1, "nti") in problems            # joint 3 does not exist
    assert m.locations[("element", 1, "nti")] == (3, 17)
    assert token_at(lines, (3, 17)) == "3"
    assert ("variable mass", 1, "im2") in problems      # element 7 does not exist
    assert token_at(lines, m.locations[("variable mass", 1, "im2")]) == "7"
    assert ("primary", 1, "nedec(1)") in problems       # element 9 does not exist
    assert m.locations[("primary", 1, "nedec(1)")] == (8, 14)
    for key in problems:                                 # every record problem has a place
        assert key in m.locations or key[:2] + (None,) in m.locations, key


def test_a_project_has_no_locations(deck):
    m = read_model(deck("ex1a"))
    assert m.locations
    assert parse_project(format_project(m)).locations == {}
    assert m.copy().locations == m.locations


def test_the_locations_of_a_large_deck_take_less_memory_than_its_model():
    """A deck's locations are a token's line and column each, not a dict entry a field
    (which held six times the model's own size)."""
    import gc
    import tracemalloc

    from bench import frames
    from dames_core.io.deck import format_deck
    text = format_deck(frames.frame_model(*frames.frame_size(5000)))   # ~5,000 elements
    gc.collect()
    tracemalloc.start()
    try:
        m = parse_deck(text)
        gc.collect()
        with_locations = tracemalloc.get_traced_memory()[0]
        last = m.locations[("element", m.elements[-1].ne, "ami")]
        m.locations = {}
        gc.collect()
        own = tracemalloc.get_traced_memory()[0]
    finally:
        tracemalloc.stop()
    assert len(m.elements) > 4000 and last[0] > 4000
    assert with_locations - own < own, (with_locations, own)
