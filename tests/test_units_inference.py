"""A deck carries no unit system: it is inferred from gr (IPS near 386.09 in/s², SI near
9.81 m/s², each within 1 %); a project's stored unit system wins (issue 20)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from dames_core.io import read_model
from dames_core.io.deck import format_deck, infer_units, parse_deck
from dames_core.io.project import format_project, parse_project

from conftest import THESIS_DECKS

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("gr, units", [
    (386.0, "IPS"), (386.09, "IPS"), (386.09 * 1.0099, "IPS"), (386.09 * 0.9901, "IPS"),
    (-386.0, "IPS"), (9.81, "SI"), (9.8, "SI"), (9.80665 * 1.0099, "SI"),
    (386.09 * 1.0101, None), (386.09 * 0.9899, None), (9.80665 * 1.0101, None),
    (0.0, None), (32.174, None), (981.0, None)])
def test_gr_tells_the_unit_system_within_one_percent(gr, units):
    assert infer_units(gr) == units


def test_thesis_example_3_in_inches_reads_as_ips():
    """Example 3's deck has gr = 386: its results are in in, lbf, s, its energies lbf·in."""
    model = read_model(THESIS_DECKS / "ex3-car-rough-road.dat")
    assert model.char.gr == 386.0
    assert model.settings.units == "IPS" and model.units_inferred_from == 386.0


def test_an_si_deck_reads_as_si_and_another_gr_keeps_the_default():
    model = read_model(THESIS_DECKS / "ex1a-pendulum-free.dat")
    assert (model.settings.units, model.units_inferred_from) == ("SI", model.char.gr)
    text = format_deck(model).replace(f" {model.char.gr!r} ", " 0.0 ", 1)
    none = parse_deck(text)
    assert none.char.gr == 0.0
    assert (none.settings.units, none.units_inferred_from) == ("SI", None)


def test_a_project_keeps_its_stored_unit_system():
    """The user chose SI for a model with gr = 386: the project's choice wins."""
    model = read_model(THESIS_DECKS / "ex3-car-rough-road.dat")
    model.settings.units = "SI"
    back = parse_project(format_project(model))
    assert (back.settings.units, back.units_inferred_from) == ("SI", None)


def test_a_project_without_a_unit_system_infers_it():
    model = read_model(THESIS_DECKS / "ex3-car-rough-road.dat")
    data = json.loads(format_project(model))
    del data["settings"]["units"]
    back = parse_project(json.dumps(data))
    assert (back.settings.units, back.units_inferred_from) == ("IPS", 386.0)


def test_the_inference_is_not_part_of_the_model_compared_or_saved():
    deck = read_model(THESIS_DECKS / "ex3-car-rough-road.dat")
    project = parse_project(format_project(deck))
    assert project.units_inferred_from is None and deck.units_inferred_from == 386.0
    assert project.to_dict() == deck.to_dict()
    assert "units_inferred_from" not in format_project(deck)
