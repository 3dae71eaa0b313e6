"""validate() of a small model tests each check over whole lists first (the element
checks, the finiteness of the real fields, the loop and path walks) and
looks at each record only where a test fails: the same problems, in the same order, as
looking at every record."""
from __future__ import annotations

import random

import pytest

import dames_core.validate as validate_module
from dames_core.validate import validate

from bench import chain
from models import broken as _broken, small_models

MODELS = small_models()


def _cases():
    rng = random.Random(13)
    return MODELS + [_broken(rng.choice(MODELS), rng) for _ in range(400)]


def _record_by_record(monkeypatch, build):
    """``build()`` with every whole-list test answering "look at each record"."""
    with monkeypatch.context() as mp:
        mp.setattr(validate_module, "_elements_to_check_by_value", lambda els, nco, j: els)
        mp.setattr(validate_module, "_clean_walks_by_value", lambda lists, els, r: None)
        mp.setattr(validate_module, "_all_finite_by_value", lambda record_lists: False)
        return build()


def _key(problems):
    return [(p.record, p.number, p.field, p.message, p.severity) for p in problems]


@pytest.mark.parametrize("m", _cases(), ids=lambda m: "")
def test_whole_list_tests_report_what_looking_at_each_record_reports(monkeypatch, m):
    try:
        fast = _key(validate(m))
    except Exception as exc:   # the per-record checks must fail the same way
        with pytest.raises(type(exc)):
            _record_by_record(monkeypatch, lambda: validate(m))
        return
    assert fast == _record_by_record(monkeypatch, lambda: _key(validate(m)))


def test_the_slips_reach_every_whole_list_test():
    """The cases above take both answers of each test (else they test nothing)."""
    seen = {name: set() for name in ("elements", "walks", "finite")}
    spies = {"elements": "_elements_to_check_by_value", "walks": "_clean_walks_by_value",
             "finite": "_all_finite_by_value"}
    with pytest.MonkeyPatch.context() as mp:
        for name, attr in spies.items():
            real = getattr(validate_module, attr)

            def spy(*args, _real=real, _name=name):
                out = _real(*args)
                seen[_name].add(bool(out) if _name == "finite" else out == [] if
                                _name == "elements" else out is None or not all(out[0]))
                return out
            mp.setattr(validate_module, attr, spy)
        for m in _cases():
            try:
                validate(m)
            except Exception:
                pass
    assert all(len(answers) == 2 for answers in seen.values()), seen


def test_a_path_that_extends_a_walk_seen_before_is_checked_by_its_last_link():
    m = chain.chain_model(4)   # joint k's path: elements 1 .. k-1
    m.joints[4].path = [1, 2, 3, 3]   # joint 4's clean walk, then a broken link
    m.joints[2].path = [1, -2]        # a broken walk ...
    m.joints[3].path = [1, -2, 3]     # ... that joint 4's path extends
    problems = _key(validate(m))
    assert [p[:3] for p in problems if p[0] == "joint"] == \
        [("joint", 3, "mpe(2)"), ("joint", 3, "mpe(2)"), ("joint", 4, "mpe(2)"),
         ("joint", 4, "mpe(3)"), ("joint", 5, "mpe(4)"), ("joint", 5, "mpe(4)")]
    with pytest.MonkeyPatch.context() as mp:
        assert problems == _record_by_record(mp, lambda: _key(validate(m)))
