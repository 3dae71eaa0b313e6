"""The nested-dissection Cholesky path of large structures against the SuperLU path.

The path is taken from ``structure.CHOLESKY_FROM`` freedoms; here it is lowered (and
the dissection's leaves made small) so that small models run through every part of it:
a tree of several levels, fronts with update rows, and the fall-back to SuperLU.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import dames_core.ordering as ordering
import dames_core.structure as structure
from bench.frames import H_LOAD, frame_model
from dames_core.compiled import sparse_cholesky
from dames_core.errors import AnalysisFailure
from dames_core.structure import Structure

from checks import NO, solve_static
from models import A, E, I, L, beam_model


@pytest.fixture
def cholesky(monkeypatch):
    """Every sparse K goes to the Cholesky path; leaves of 8 rows: a deep tree."""
    monkeypatch.setattr(structure, "SPARSE_FROM", 0)
    monkeypatch.setattr(structure, "CHOLESKY_FROM", 0)
    monkeypatch.setattr(ordering, "LEAF", 8)
    calls = []
    factor = sparse_cholesky.Symbolic.factor

    def counted(self, K):
        f = factor(self, K)
        calls.append(f is not None)
        return f
    monkeypatch.setattr(sparse_cholesky.Symbolic, "factor", counted)
    return calls


def grid_usl(model):
    return {int(s.split("(")[1].split(")")[0]): H_LOAD
            for s in model.code.usload.splitlines() if s.startswith("usl(")}


def test_grid_frame_agrees_with_superlu_and_is_in_equilibrium(cholesky, monkeypatch):
    model = frame_model(9, 10)                        # 300 freedoms
    usl = grid_usl(model)
    st_c, sol_c = solve_static(model, usl)            # checks global equilibrium too
    assert cholesky == [True]
    order, tree = st_c._dissection
    assert tree.shape[0] > 15                         # several levels, not one front
    # a second solve reuses the analysis (K's pattern is the structure's): linear in P
    q, P = np.zeros(0), np.arange(st_c.n_active, dtype=float)
    symbolic = st_c._symbolic
    X1, X2 = (st_c.solve(q, k * P, np.zeros(st_c.n_reactions)).X for k in (1.0, -2.0))
    assert st_c._symbolic is symbolic and cholesky == [True] * 3
    assert np.allclose(X2, -2.0 * X1, rtol=1e-12, atol=0)
    monkeypatch.setattr(structure, "CHOLESKY_FROM", 10 ** 9)
    st_s, sol_s = solve_static(model, usl)
    assert cholesky == [True] * 3                     # SuperLU this time
    scale = np.abs(sol_s.X).max()
    assert np.abs(sol_c.X - sol_s.X).max() <= 1e-10 * scale
    assert np.allclose(sol_c.reactions, sol_s.reactions, rtol=1e-9,
                       atol=1e-10 * np.abs(sol_s.reactions).max())
    assert np.allclose(sol_c.natural, sol_s.natural, rtol=1e-8, equal_nan=True,
                       atol=1e-10 * np.nanmax(np.abs(sol_s.natural)))
    # the sway of the top: every top joint moves the same way, H pushes along +x
    top_x = [sol_c.X[st_c.roles.index[n]] for n in usl]
    assert min(top_x) > 0


def test_cantilever_closed_form_on_the_cholesky_path(cholesky):
    n = 80
    st, sol = solve_static(beam_model(n, L, E, A, I), {3 * n: 50.0, 3 * n - 1: 10.0})
    assert cholesky == [True]
    tip = np.array([sol.X[st.roles.index[3 * n - 2 + k]] for k in range(3)])
    assert tip[2] == pytest.approx(50.0 * L ** 3 / (3 * E * I), rel=1e-9)
    assert tip[1] == pytest.approx(10.0 * L / (E * A), rel=1e-9)
    assert tip[0] == pytest.approx(50.0 * L ** 2 / (2 * E * I), rel=1e-9)


@pytest.mark.parametrize("n", [80, 700])   # SuperLU's diagnosis by eigh, by inverse iteration
def test_mechanism_falls_back_and_names_the_same_freedoms(cholesky, monkeypatch, n):
    """A beam on a pin alone: no Cholesky (K is singular); the LU path names the freedoms."""
    m = beam_model(n, L, E, A, I, base="pinned")

    def failure():
        st = Structure(m)
        P = np.zeros(st.n_active)
        P[st.roles.index[3 * n]] = 1.0
        with pytest.raises(AnalysisFailure) as info:
            st.solve(NO, P, np.zeros(st.n_reactions), t=0.0)
        return info.value
    fast = failure()
    assert len(cholesky) == 1                         # tried, refused (no or tiny pivot)
    monkeypatch.setattr(structure, "CHOLESKY_FROM", 10 ** 9)
    slow = failure()
    assert str(fast) == str(slow)
    assert fast.details == slow.details
    assert len(fast.details["freedoms"]) == 2 * n + 1


def test_coincident_joints_fall_back_to_superlu(cholesky, monkeypatch):
    """Freedoms without a usable position (all joints at one point: NaN here) stay on
    SuperLU, with the same answer."""
    model = frame_model(4, 4)
    usl = grid_usl(model)
    monkeypatch.setattr(Structure, "_freedom_positions", lambda self, q: None)
    _, sol = solve_static(model, usl)
    assert cholesky == []
    monkeypatch.setattr(structure, "CHOLESKY_FROM", 10 ** 9)
    _, ref = solve_static(model, usl)
    assert np.array_equal(sol.X, ref.X)


# -- the pieces -------------------------------------------------------------------------------
def laplacian_2d(k):
    t = sp.diags_array([np.full(k - 1, -1.0), np.full(k, 2.0), np.full(k - 1, -1.0)],
                       offsets=[-1, 0, 1])
    eye = sp.eye_array(k)
    K = (sp.kron(t, eye) + sp.kron(eye, t) + 1e-3 * sp.eye_array(k * k)).tocsc()
    xy = np.array([(i, j) for i in range(k) for j in range(k)], float)
    return K, xy


def test_nested_dissection_is_a_tree_of_separators():
    K, xy = laplacian_2d(20)
    order, tree = ordering.nested_dissection(K.indptr, K.indices, xy, leaf=10)
    n = K.shape[0]
    assert np.array_equal(np.sort(order), np.arange(n))
    # the nodes' ranges tile 0..n, children before their parent
    lo, hi, parent = tree.T
    assert lo[0] == 0 and hi[-1] == n and np.array_equal(lo[1:], hi[:-1])
    assert all(p == -1 or p > k for k, p in enumerate(parent))
    # every entry of K couples a node to itself or to one of its ancestors
    node_of = np.repeat(np.arange(tree.shape[0]), hi - lo)[np.argsort(order)]

    def ancestors(k):
        out = set()
        while k >= 0:
            out.add(k)
            k = parent[k]
        return out
    C = K.tocoo()
    for a, b in {(node_of[r], node_of[c]) for r, c in zip(C.row, C.col)}:
        assert a in ancestors(b) or b in ancestors(a)


def test_nested_dissection_leaves_unsplittable_parts_whole():
    K, _ = laplacian_2d(5)
    order, tree = ordering.nested_dissection(K.indptr, K.indices, np.zeros((25, 2)), leaf=4)
    assert np.array_equal(order, np.arange(25)) and tree.tolist() == [[0, 25, -1]]


def test_cholesky_solves_and_refuses_what_is_not_positive_definite():
    K, xy = laplacian_2d(30)
    order, tree = ordering.nested_dissection(K.indptr, K.indices, xy, leaf=16)
    b = np.random.default_rng(1).standard_normal(K.shape[0])
    f = sparse_cholesky.factor(K, order, tree)
    x = f.solve(b)
    assert np.abs(K @ x - b).max() <= 1e-10 * np.abs(b).max()
    assert f.pivots.min() > 0
    indefinite = (K - 0.5 * sp.eye_array(K.shape[0])).tocsc()
    assert sparse_cholesky.factor(indefinite, order, tree) is None
    # a tree that does not separate K's pattern is refused, not silently wrong
    lo_hi = np.array([[0, K.shape[0] // 2, -1], [K.shape[0] // 2, K.shape[0], -1]])
    assert sparse_cholesky.factor(K, np.arange(K.shape[0]), lo_hi) is None


def test_dames_jit_0_keeps_superlu(cholesky, monkeypatch):
    """With the compiled kernels switched off a large K goes to SuperLU, same answer."""
    model = frame_model(9, 10)
    usl = grid_usl(model)
    _, with_jit = solve_static(model, usl)
    monkeypatch.setenv("DAMES_JIT", "0")
    _, without = solve_static(model, usl)
    assert cholesky == [True]                 # the second solve never factored
    assert np.allclose(without.X, with_jit.X, rtol=1e-9, atol=1e-12)
