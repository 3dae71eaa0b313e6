"""validate() of a small model tests each check over whole lists first (the element
checks, the finiteness of the real fields, the loop and path walks) and
looks at each record only where a test fails: the same problems, in the same order, as
looking at every record."""
from __future__ import annotations

import copy
import random

import numpy as np
import pytest

import dames_core.validate as validate_module
from dames_core import api
from dames_core.validate import validate

from bench import chain
from conftest import EXAMPLES, THESIS_DECKS


def _models():
    paths = sorted(THESIS_DECKS.glob("*.dat")) + sorted(EXAMPLES.glob("*.dames"))
    return [api.load(p) for p in paths] + [chain.chain_model(n) for n in (1, 3, 8)]


MODELS = _models()

_SLIPS = {   # field -> values a slip may give it
    "element": {"ne": [0, 1, 2.0, 1000], "nii": [0, 1, 2, 2.0, 2.5, 50, True],
                "nti": [0, 1, 3, 3.0, 50], "ivl": [0, -1, 2, 50, 2.0, 1.5],
                "ialv": [0, 1, -50, np.int64(2)], "igiv": [0, 50], "igtv": [-50, 0],
                "ar": [0.0, -1.0, 1.0, 0, 2, np.float64(1.0)], "ami": [0.0, -1.0, 1.0, 3],
                "cl": [float("nan"), 1, True, 0.0], "gic": [float("inf"), 30.0]},
    "joint": {"jn": [0, 1, 2.0, 99], "xma": [-1.0, float("nan"), 1, False], "xmoi": [-1.0]},
    "primary": {"k": [0, 1, 2, 99], "npf": [0, -1, 1, 2], "ti": [float("nan"), 1]},
    "char": {"nel": [0, 2.0, True], "nco": [-1, 0, 1], "kd": [0, 1, 2, 3, 5],
             "dt": [float("nan"), 0.0], "gr": [1, np.float64(9.81)], "npc": [0, 1]},
}


def _broken(model, rng):
    """A copy with one to three slips: numbers, ends, freedoms, reals and lists."""
    m = copy.deepcopy(model)
    for _ in range(rng.randint(1, 3)):
        kind = rng.choice(["element", "element", "N", "joint", "path", "loop", "primary",
                           "char"])
        if kind == "N" and m.elements:
            e = rng.choice(m.elements)
            N = list(e.N)
            N[rng.randrange(len(N))] = rng.choice([0, -1, 0.5, 2.0, np.int64(3), max(N) + 1])
            e.N = tuple(N) if rng.random() < 0.8 else tuple(N[:5])
        elif kind in ("path", "loop"):
            lists = [j.path for j in m.joints] if kind == "path" else \
                [lp.elements for lp in m.loops]
            lists = [x for x in lists if x]
            if lists:
                x = rng.choice(lists)
                i = rng.randrange(len(x))
                x[i] = rng.choice([0, -x[i], x[i] + 1, 99, float(x[i]), True, 2.5])
        else:
            records = {"element": m.elements, "joint": m.joints, "primary": m.primaries,
                       "char": [m.char]}[kind]
            if records:
                name, values = rng.choice(list(_SLIPS[kind].items()))
                setattr(rng.choice(records), name, rng.choice(values))
    return m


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
