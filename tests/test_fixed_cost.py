"""The numpy paths of a run's fixed cost (geometry's index matrices, validate's loop and
path walks, one BLAS controller per process) give what the value-by-value paths give."""
from __future__ import annotations

import copy
import random

import numpy as np
import pytest
import scipy.sparse as sp

import dames_core.geometry as geometry
import dames_core.validate as validate_module
from dames_core import api
from dames_core.geometry import Geometry
from dames_core.validate import validate

from bench import chain
from conftest import EXAMPLES, THESIS_DECKS

MATRICES = ("SL", "SA", "SGI", "SGT", "C", "P")


def _models():
    paths = sorted(THESIS_DECKS.glob("*.dat")) + sorted(EXAMPLES.glob("*.dames"))
    return [api.load(p) for p in paths] + [chain.chain_model(n) for n in (1, 3, 12)]


MODELS = _models()


def _broken(model, rng):
    """A copy with one to three slips in the element numbers, ends and lists."""
    m = copy.deepcopy(model)
    for _ in range(rng.randint(1, 3)):
        kind = rng.randrange(6)
        if kind == 0 and m.joints:
            j = rng.choice(m.joints)
            if j.path:
                i = rng.randrange(len(j.path))
                j.path[i] = rng.choice([0, -j.path[i], j.path[i] + 1, 99])
        elif kind == 1 and m.loops:
            lp = rng.choice(m.loops)
            if lp.elements:
                i = rng.randrange(len(lp.elements))
                lp.elements[i] = rng.choice([0, -lp.elements[i], lp.elements[i] + 1, 99])
        elif kind == 2 and m.elements:
            setattr(rng.choice(m.elements), rng.choice(["nii", "nti"]), rng.choice([0, 1, 2, 50]))
        elif kind == 3 and m.elements:
            rng.choice(m.elements).ne = rng.choice([0, 1, -3, 1000])
        elif kind == 4 and m.joints:
            j = rng.choice(m.joints)
            j.path = list(reversed(j.path)) if rng.random() < 0.5 else []
        elif m.elements:
            setattr(rng.choice(m.elements), rng.choice(["ivl", "ialv", "igiv", "igtv"]),
                    rng.choice([0, -1, 2, 50, 2.0]))
    return m


def _cases():
    rng = random.Random(10)
    return MODELS + [_broken(rng.choice(MODELS), rng) for _ in range(150)]


def _with_threshold(monkeypatch, value, build):
    monkeypatch.setattr(geometry, "NUMPY_FROM", value)
    monkeypatch.setattr(validate_module, "NUMPY_FROM", value)
    return build()


def _dense(m):
    return m.toarray() if sp.issparse(m) else m


def test_geometry_numpy_and_value_by_value_agree(monkeypatch):
    for m in _cases():
        fast = _with_threshold(monkeypatch, 0, lambda: Geometry(m))
        slow = _with_threshold(monkeypatch, 10**9, lambda: Geometry(m))
        for name in MATRICES + ("nii", "nti"):
            a, b = getattr(fast, name), getattr(slow, name)
            assert a.dtype == b.dtype and np.array_equal(_dense(a), _dense(b)), (m.title, name)


def test_geometry_of_a_large_chain_is_sparse_and_exact():
    n = 600   # nel * M over the dense limit
    g = Geometry(chain.chain_model(n))
    assert sp.issparse(g.SA) and sp.issparse(g.P)
    assert np.array_equal(g.SA.toarray(), np.eye(n))
    assert np.array_equal(g.P.toarray(), np.tril(np.ones((n + 1, n)), -1))


def test_repeated_path_entries_add_up():
    m = chain.chain_model(2)
    m.joints[2].path = [1, 2, 2, -1]
    for value in (0, 10**9):
        monkey = pytest.MonkeyPatch()
        try:
            g = _with_threshold(monkey, value, lambda: Geometry(m))
        finally:
            monkey.undo()
        assert np.array_equal(g.P[2], [0.0, 2.0])


def test_validate_numpy_walks_report_what_the_entry_checks_report(monkeypatch):
    def key(problems):
        return [(p.record, p.number, p.field, p.message, p.severity) for p in problems]
    for m in _cases():
        fast = _with_threshold(monkeypatch, 0, lambda: key(validate(m)))
        slow = _with_threshold(monkeypatch, 10**9, lambda: key(validate(m)))
        assert fast == slow, m.title


def test_a_run_has_one_blas_thread_and_restores_the_count():
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads():
        return {i["filepath"]: i["num_threads"] for i in threadpool_info()
                if i["user_api"] == "blas"}

    seen = []
    m = chain.chain_model(2, tt=0.02, dt=0.01)
    api.run(m)   # loads what a run loads (a library loaded later starts at its own count)
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        for _ in range(2):   # the second run reuses the controller of the first
            api.run(m, progress=lambda p: seen.append(set(blas_threads().values())))
        assert blas_threads() == before
    assert seen and all(s == {1} for s in seen)
