"""A run's fixed cost: geometry's index matrices are what the records define (also of
broken models), and one BLAS controller per process."""
from __future__ import annotations

import copy
import random

import numpy as np
import pytest
import scipy.sparse as sp

from dames_core import api
from dames_core.geometry import Geometry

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


def _dense(m):
    return m.toarray() if sp.issparse(m) else m


def _reference(m):
    """SL, SA, SGI, SGT, C, P, nii, nti of ``m`` straight from the records' definitions
    (thesis 3.1.1), one value at a time."""
    nel, M = len(m.elements), m.char.nco
    e_index = {int(e.ne): i for i, e in enumerate(m.elements)}
    j_index = {int(j.jn): i for i, j in enumerate(m.joints)}
    S = [np.zeros((nel, M)) for _ in range(4)]
    for r, e in enumerate(m.elements):
        for out, n in zip(S, (e.ivl, e.ialv, e.igiv, e.igtv)):
            if 0 < abs(int(n)) <= M:
                out[r, abs(int(n)) - 1] = np.sign(n)

    def incidence(lists):
        out = np.zeros((len(lists), nel))
        for r, signed in enumerate(lists):
            for s in map(int, signed):
                if s and abs(s) in e_index:
                    out[r, e_index[abs(s)]] += np.sign(s)
        return out
    ends = [np.array([j_index.get(int(getattr(e, name)), -1) for e in m.elements], int)
            for name in ("nii", "nti")]
    return (*S, incidence([lp.elements for lp in m.loops]),
            incidence([j.path for j in m.joints]), *ends)


def test_the_geometry_index_is_the_records_definition():
    for m in _cases():
        g = Geometry(m)
        for name, want in zip(MATRICES + ("nii", "nti"), _reference(m)):
            got = getattr(g, name)
            assert np.array_equal(_dense(got), want), (m.title, name)


def test_geometry_of_a_large_chain_is_sparse_and_exact():
    n = 600   # nel * M over the dense limit
    g = Geometry(chain.chain_model(n))
    assert sp.issparse(g.SA) and sp.issparse(g.P)
    assert np.array_equal(g.SA.toarray(), np.eye(n))
    assert np.array_equal(g.P.toarray(), np.tril(np.ones((n + 1, n)), -1))


def test_repeated_path_entries_add_up():
    m = chain.chain_model(2)
    m.joints[2].path = [1, 2, 2, -1]
    assert np.array_equal(Geometry(m).P[2], [0.0, 2.0])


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
