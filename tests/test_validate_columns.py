"""validate() on a large model reads each element field once as a column and checks with
numpy, then reports record by record where a check fails: the same problems, in the
same order, as the value-by-value path; the freedom roles read with numpy are the same;
a run starts from the geometry and roles validate() built."""
from __future__ import annotations

import copy

import numpy as np
import pytest

import dames_core.geometry as geometry
import dames_core.validate as validate_module
from dames_core import freedoms
from dames_core.validate import validate

from bench import frames

BASE = frames.frame_model(*frames.frame_size(600))   # 13 x 14 bays, 364 elements


def _slips():
    E = lambda m, i: m.elements[i]   # noqa: E731
    return [
        lambda m: setattr(E(m, 3), "nii", 99999),
        lambda m: setattr(E(m, 5), "nti", E(m, 5).nii),
        lambda m: setattr(E(m, 7), "ivl", 5),
        lambda m: setattr(E(m, 9), "ar", -1.0),
        lambda m: setattr(E(m, 11), "ami", 0.0),
        lambda m: setattr(E(m, 13), "N", (1, 2, 3, -4, 5, 6)),
        lambda m: setattr(E(m, 15), "N", (0, 2, 3, 4, 5, 6)),
        lambda m: setattr(E(m, 17), "cl", float("nan")),
        lambda m: setattr(E(m, 61), "gic", 30.0),          # shared translation off axis
        lambda m: setattr(E(m, 61), "gic", 0.5),           # ... by less than 1 deg
        lambda m: setattr(E(m, 21), "N", E(m, 40).N),      # freedoms at two joints
        lambda m: setattr(E(m, 63), "N", (E(m, 63).N[1],) + E(m, 63).N[1:]),  # rot = x
        lambda m: setattr(E(m, 25), "ne", 3),              # a repeated element number
        lambda m: setattr(E(m, 27), "nii", 2.0),           # no plain int: value by value
        lambda m: setattr(E(m, 29), "cl", 3.5),
        lambda m: setattr(E(m, 31), "N", (1, 2, 3, 4, 5, np.int64(6))),
        lambda m: setattr(m.joints[4], "xma", float("inf")),
        lambda m: setattr(m.joints[4], "xma", -1.0),
        lambda m: setattr(m.joints[5], "jn", 5),
        lambda m: setattr(m.joints[6], "path", [1, 2]),
    ]


def _models():
    out = [BASE]
    for slip in _slips():
        m = copy.deepcopy(BASE)
        slip(m)
        out.append(m)
    return out


def _value_by_value(monkeypatch, build):
    with monkeypatch.context() as mp:
        mp.setattr(geometry, "NUMPY_FROM", 10**9)
        mp.setattr(validate_module, "NUMPY_FROM", 10**9)
        return build()


@pytest.mark.parametrize("m", _models(), ids=lambda m: "")
def test_columns_report_what_the_value_by_value_checks_report(monkeypatch, m):
    def key(problems):
        return [(p.record, p.number, p.field, p.message, p.severity) for p in problems]
    fast = key(validate(m))
    assert fast == _value_by_value(monkeypatch, lambda: key(validate(m)))
    assert bool(fast) == (m is not BASE and m.elements[29].cl != 3.5)   # a valid slip


@pytest.mark.parametrize("m", _models()[:12], ids=lambda m: "")
def test_roles_read_with_numpy_are_the_value_by_value_roles(monkeypatch, m):
    fast = freedoms.freedom_roles(m)
    slow = _value_by_value(monkeypatch, lambda: freedoms.freedom_roles(m))
    assert fast.table is not None and slow.table is None
    assert fast == slow
    assert list(fast.uses.items()) == list(slow.uses.items())
