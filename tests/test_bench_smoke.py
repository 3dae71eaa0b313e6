"""The benchmarks' smoke run (issue 10): every case once at its smallest size.

Benchmarks are not unit tests; this checks that each case still runs and that the
references it measures against are right (closed forms, an independent Lagrange
model), so that a broken case or a wrong reference cannot hide in the tables.
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import bench  # noqa: F401  (one BLAS thread, before numpy work)
from bench import cases, chain, frames, peer_exudyn, run


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "smoke.json"
    code = run.main(["--smoke", "--json", str(path)])
    return code, json.loads(path.read_text())


def rows_of(data, case):
    return [r for r in data["rows"] if r["case"] == case]


def test_every_case_runs_once(smoke):
    code, data = smoke
    assert data["failures"] == {} and code == 0
    assert data["smoke"] and data["repeats"] == 1
    assert {r["case"] for r in data["rows"]} == set(range(1, 8))
    for r in data["rows"]:
        assert 0 < r["min_s"] <= r["median_s"]


def test_chain_every_code_meets_the_accuracy(smoke):
    rows = rows_of(smoke[1], 2)
    codes = {r["code"] for r in rows}
    assert {"DAMES", "sympy+solve_ivp"} <= codes
    assert any(c.startswith("Exudyn") for c in codes) == peer_exudyn.available()
    for r in rows:
        assert r["size"] == 2 and r["accuracy"] <= cases.CHAIN_LIMIT
    dames = next(r for r in rows if r["code"] == "DAMES")
    assert "sympy+solve_ivp" in dames["ratios"]


def test_a01_four_bar_frames_and_code_accuracy(smoke):
    data = smoke[1]
    assert all(r["accuracy"] < 1e-3 for r in rows_of(data, 3))
    assert rows_of(data, 4)[0]["accuracy"] < 1e-8          # Newton vs circle intersection
    assert all(r["accuracy"] < 1e-9 for r in rows_of(data, 5))   # reactions balance H
    assert rows_of(data, 6)[1]["accuracy"] < 1e-6          # G vs central differences


def test_chain_reference_is_lagrange_of_the_double_pendulum():
    """The reference's mass matrix and forces at n = 2 against the textbook double
    pendulum in absolute angles (equal masses m, rods L)."""
    rhs = chain.chain_mass_rhs(2)
    th, om = np.array([-1.2, -0.4]), np.array([0.3, -0.7])
    g, m, L = chain.G, chain.MASS, chain.LENGTH
    c, s = math.cos(th[0] - th[1]), math.sin(th[0] - th[1])
    M = m * L * L * np.array([[2.0, c], [c, 1.0]])
    f = -m * L * L * np.array([s * om[1] ** 2, -s * om[0] ** 2]) \
        - m * g * L * np.array([2 * math.cos(th[0]), math.cos(th[1])])
    assert np.allclose(rhs(0.0, np.r_[th, om])[2:], np.linalg.solve(M, f), rtol=1e-13)


def test_a01_exact_solution_closed_form_points():
    T = cases.A01_PERIOD
    pos = cases.a01_exact([0.0, T / 4, T / 2, T, 1000 * T])
    assert np.allclose(pos, [[1, 0], [0, -1], [-1, 0], [1, 0], [1, 0]], atol=2e-6)
    # energy: at the bottom the speed is sqrt(2 g L); from the positions by differences
    h = 1e-6
    v = (cases.a01_exact([T / 4 + h]) - cases.a01_exact([T / 4 - h])) / (2 * h)
    assert np.linalg.norm(v) == pytest.approx(math.sqrt(2 * chain.G), rel=1e-6)


def test_frame_generator_counts():
    nx, ny = frames.frame_size(1000)
    m = frames.frame_model(nx, ny)
    assert m.char.ntf == 3 * (nx + 1) * ny
    assert m.char.nj == (nx + 1) * (ny + 1)
    elastic = [e for e in m.elements if not e.is_virtual]
    assert len(elastic) == (nx + 1) * ny + nx * ny


def test_exudyn_cases_skip_cleanly_without_exudyn(monkeypatch):
    monkeypatch.setattr(peer_exudyn, "available", lambda: False)
    cfg = run.Config(repeats=1, smoke=True, sizes={2: [2]})
    got = cases.case_2(cfg)
    assert {r["code"] for r in got} == {"DAMES", "sympy+solve_ivp", "sympy+RK4"}
    assert all(r["accuracy"] <= cases.CHAIN_LIMIT for r in got)
