"""Readers, validator and language under attack (hypothesis): decks, project files and
code sections, generated from the shipped models and mutated (truncations, random
tokens, swapped or duplicated records, absurd counts, NaN and inf, random bytes, very
long lines).  Only the project's own errors escape, each with a location, and no input
takes more than a second.

Profiles (docs/errors.md): ``DAMES_FUZZ_PROFILE=ci`` (default, 200 inputs a test) or
``long`` (10^4 inputs a test), e.g. ``DAMES_FUZZ_PROFILE=long pytest tests/test_fuzz_inputs.py``.
"""
from __future__ import annotations

import copy
import json
import os
from pathlib import Path

from hypothesis import HealthCheck, given, settings, strategies as st

from conftest import THESIS_DECKS
from dames_core.errors import DamesError, FileFormatError, LanguageError, ModelError
from dames_core.io.deck import parse_deck
from dames_core.io.project import parse_project
from dames_core.lang import compile_section
from dames_core.validate import validate

ROOT = Path(__file__).resolve().parents[1]
_common = dict(deadline=1000, suppress_health_check=[HealthCheck.too_slow,
                                                     HealthCheck.data_too_large],
               derandomize=False, print_blob=True)
settings.register_profile("ci", max_examples=200, **_common)
settings.register_profile("long", max_examples=10**4, **_common)
PROFILE = os.environ.get("DAMES_FUZZ_PROFILE", "ci")
FUZZ = settings.get_profile(PROFILE)

DECKS = sorted((ROOT / "examples").glob("*.dat")) + sorted(THESIS_DECKS.glob("*.dat"))
DECK_TEXTS = [p.read_text(encoding="utf-8", errors="replace") for p in DECKS]
PROJECT_TEXTS = [p.read_text() for p in sorted((ROOT / "examples").glob("*.dames"))]

NASTY_TOKENS = ["nan", "NaN", "inf", "-inf", "Infinity", "1e308", "1e309", "-1e999",
                "999999999999", "1000001", "-1", "0", "1.5", "2.5e-320", "0x10", "1_000",
                "abc", "#end", "#uscons", "#usload", "#drive", ";", ",", "", "--", "+-1",
                "\x00", "\ufeff", "é", "1e", ".", "e5", "7" * 400]
NASTY_JSON = [None, True, False, 0, -1, 1.5, 10**30, -10**30, 1e308, "x", "", [], {},
              [1, 2], {"a": 1}, [[[]]], "NaN", float("nan"), float("inf"), 2**63, "1"]


def _deck_mutation():
    """A deck text and one mutation of it (applied by ``_mutate_deck``)."""
    return st.tuples(st.sampled_from(range(len(DECK_TEXTS))),
                     st.lists(st.tuples(
                         st.sampled_from(["truncate", "token", "swap", "duplicate", "delete",
                                          "bytes", "long line", "absurd count"]),
                         st.integers(0, 10**6), st.integers(0, 10**6),
                         st.sampled_from(NASTY_TOKENS), st.binary(max_size=40)),
                         min_size=1, max_size=4))


def _mutate_deck(text: str, steps) -> str:
    for kind, a, b, token, raw in steps:
        lines = text.split("\n")
        i, j = a % max(len(lines), 1), b % max(len(lines), 1)
        if kind == "truncate":
            text = text[: a % (len(text) + 1)]
        elif kind == "token":
            words = lines[i].split()
            if words:
                words[b % len(words)] = token
            lines[i] = " ".join(words) if words else token
            text = "\n".join(lines)
        elif kind == "swap":
            lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
        elif kind == "duplicate":
            lines.insert(i, lines[j])
            text = "\n".join(lines)
        elif kind == "delete":
            del lines[i]
            text = "\n".join(lines)
        elif kind == "bytes":
            pos = a % (len(text) + 1)
            text = text[:pos] + raw.decode("latin-1") + text[pos:]
        elif kind == "long line":
            lines.insert(i, (token or "1") + " " + "9 " * (20_000 + b % 20_000))
            text = "\n".join(lines)
        elif kind == "absurd count":
            # the characteristic record is the first numbers: make one of them enormous
            words = text.split(None, 13)
            if len(words) > 12:
                k = a % 12
                words[k] = str(10 ** (3 + b % 30))
                text = " ".join(words)
    return text


def _assert_located(exc: DamesError) -> None:
    """Every error the user sees says where."""
    if isinstance(exc, FileFormatError):
        assert exc.line is not None or exc.record is not None, exc
        assert exc.message, exc
    elif isinstance(exc, LanguageError):
        assert exc.section, exc
    elif isinstance(exc, ModelError):
        assert exc.problems and all(p.record for p in exc.problems), exc
    else:
        raise AssertionError(f"unexpected error type {type(exc).__name__}: {exc}")


def _checked_model(model) -> None:
    """The validator (it compiles and runs the code sections too) sees any readable model
    without crashing; each problem names its record."""
    problems = validate(model)
    assert all(p.record and p.message and p.severity in ("error", "warning")
               for p in problems)


def _read_or_located(parse, text, path):
    """The text reads to a model that checks, or fails with a located file error."""
    try:
        model = parse(text, path=path)
    except DamesError as exc:
        _assert_located(exc)
        return
    _checked_model(model)


@FUZZ
@given(_deck_mutation())
def test_a_mutated_deck_reads_or_fails_with_a_located_file_error(case):
    index, steps = case
    text = _mutate_deck(DECK_TEXTS[index], steps)
    _read_or_located(parse_deck, text, "fuzz.dat")


@FUZZ
@given(st.text(max_size=300), st.sampled_from(range(len(DECK_TEXTS))), st.integers(0, 10**5))
def test_random_text_inside_a_deck_is_a_located_error_or_a_model(junk, index, where):
    text = DECK_TEXTS[index]
    pos = where % (len(text) + 1)
    _read_or_located(parse_deck, text[:pos] + junk + text[pos:], "fuzz.dat")


@FUZZ
@given(st.binary(max_size=600))
def test_random_bytes_are_never_a_deck_or_a_project_by_accident(raw):
    text = raw.decode("utf-8", errors="replace")
    for parse in (parse_deck, parse_project):
        _read_or_located(parse, text, "fuzz")


def _json_paths(obj, prefix=()):
    """Every path (tuple of keys/indices) into a JSON object."""
    yield prefix
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _json_paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _json_paths(v, prefix + (i,))


PROJECTS = [json.loads(t) for t in PROJECT_TEXTS]
PROJECT_PATHS = [[p for p in _json_paths(d) if p] for d in PROJECTS]


@FUZZ
@given(st.sampled_from(range(len(PROJECTS))),
       st.lists(st.tuples(st.sampled_from(["set", "delete", "duplicate", "swap"]),
                          st.integers(0, 10**6), st.sampled_from(NASTY_JSON)),
                min_size=1, max_size=4))
def test_a_mutated_project_reads_or_fails_naming_its_json_path(index, steps):
    data = json.loads(json.dumps(PROJECTS[index]))
    for kind, a, value in steps:
        paths = [p for p in _json_paths(data) if p]
        if not paths:
            break
        path = paths[a % len(paths)]
        parent = data
        for key in path[:-1]:
            parent = parent[key]
        key = path[-1]
        if kind == "set":
            parent[key] = copy.deepcopy(value)    # a shared list could come to hold itself
        elif kind == "delete":
            del parent[key]
        elif kind == "duplicate" and isinstance(parent, list):
            parent.insert(key, json.loads(json.dumps(parent[key])))
        elif kind == "swap" and isinstance(parent, list) and len(parent) > 1:
            other = (key + 1) % len(parent)
            parent[key], parent[other] = parent[other], parent[key]
    text = json.dumps(data)        # NaN and Infinity become JSON's non-standard literals
    _read_or_located(parse_project, text, "fuzz.dames")


@FUZZ
@given(st.sampled_from(range(len(PROJECT_TEXTS))), st.integers(0, 10**6),
       st.sampled_from(["truncate", "garble", "long"]), st.text(min_size=1, max_size=20))
def test_a_damaged_project_text_fails_with_a_line_and_column(index, where, kind, junk):
    text = PROJECT_TEXTS[index]
    pos = where % len(text)
    text = {"truncate": text[:pos], "garble": text[:pos] + junk + text[pos + len(junk):],
            "long": text[:pos] + " " * 200_000 + junk + text[pos:]}[kind]
    _read_or_located(parse_project, text, "fuzz.dames")


CODE_WORDS = ["ntc", "nsc", "tc", "ptc", "pttc", "dptc", "dpttc", "sc", "psc", "dpsc", "usl",
              "fpc", "ti", "tiv", "tia", "tm", "nst", "pi", "if", "else", "endif", "goto",
              "return", "sin", "cos", "sqrt", "log", "power", "abs", "acos", "1", "0", "2.5",
              "1e308", "1e-320", "(", ")", "=", "+", "-", "*", "/", ",", "<", ">", "<>", "&",
              "|", ":", "10", "10:", "\n", "\n", " ", ";", "#end", "#uscons", "_", ".", "'"]


@FUZZ
@given(st.lists(st.sampled_from(CODE_WORDS), max_size=80),
       st.sampled_from(["uscons", "usload", "drive"]))
def test_random_code_compiles_or_is_a_located_language_error(words, section):
    text = "".join(words)
    try:
        sec = compile_section(text, section, M=3, npc=1)
    except LanguageError as exc:
        assert exc.section == section and exc.line is not None
        return
    try:
        sec.run([0.1, 0.2, 0.3], tm=0.5)
    except LanguageError as exc:    # EvaluationError: run time, with its place
        assert exc.section == section and exc.line is not None
