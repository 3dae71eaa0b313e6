"""Analyses that go wrong stop cleanly: exit code 3, a message saying when, what and
where, and the rows computed before the failure written by ``dames run``, marked partial.

Each failing model is a shipped example with one change whose failure time is known in
closed form (a square root of 0.505 - tm fails after t = 0.505, a slider driven past
its dead centre x = sqrt(0.4^2 - 0.02^2) has no position after it, ...).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_core.errors import EvaluationError
from dames_core.io.results_files import read_npz

from models import (DEAD_CENTRE, cam_follower_shrinking, fourbar_with, pendulum_driven_by,
                    robot_loaded_by, slider_driven_to)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# name: (model factory, failure time, rows kept, message fragments: what and where)
CASES = {
    "domain error": (lambda: fourbar_with("+0*sqrt(0.505-tm)"), 0.51, 51,
                     ["#uscons, line 7", "sqrt(", "square root of a negative number",
                      "tm = 0.51"]),
    "division by zero": (lambda: fourbar_with("+1/(0.3-tm)-1/(0.3-tm)", derive=False), 0.3,
                         30, ["#uscons, line 7", "division by zero", "tm = 0.3"]),
    "NaN from overflow": (lambda: fourbar_with(
        "+(exp(400*tm)*exp(400*tm)-exp(400*tm)*exp(400*tm))", derive=False), 0.89, 89,
        ["#uscons, line 7", "not a finite number", "tm = 0.89"]),
    "singular Jacobian (dead centre)": (lambda: slider_driven_to(DEAD_CENTRE), 1.0, 100,
                                        ["t = 1:", "singular", "dead-centre", "phi1", "tc(1)"]),
    "Newton does not converge": (lambda: slider_driven_to(0.39 + 0.02 * 1.0), None, None,
                                 ["Newton did not converge in 50 iterations", "loop 1"]),
    "zero-length element (no stiffness)": (cam_follower_shrinking, 0.22, 44,
                                           ["t = 0.22", "element(s) 2", "zero or negative length"]),
    "integrator cannot meet its tolerance": (lambda: pendulum_driven_by("1/(0.1-tm)"), 0.1, 20,
                                             ["t = 0.1", "DOP853", "cannot meet its tolerance", "singular"]),
    "endless goto": (lambda: robot_loaded_by("10:\nif(tm>0.3)\ngoto 10\nendif\nreturn\n"), 0.3,
                     6, ["#usload, line 3", "gotos loop endlessly", "tm = 0.3"]),
}


def run_cli(model, tmp_path, capsys, *extra):
    path = tmp_path / "failing.dames"
    api.save(model, path)
    code = dames(["run", str(path), "--quiet", "--out", str(tmp_path), *extra])
    out = capsys.readouterr()
    return code, out.err


@pytest.mark.parametrize("name", list(CASES))
def test_a_failing_run_stops_with_exit_3_and_keeps_its_partial_results(name, tmp_path, capsys):
    make, t_fail, rows, fragments = CASES[name]
    model = make()
    code, err = run_cli(model, tmp_path, capsys)
    assert code == 3, err
    # the model's warnings come first (an element of zero length warns of a stiff loop)
    first = next(line for line in err.splitlines() if not line.startswith("dames: warning:"))
    assert first.startswith("dames: error: ")
    for f in fragments:
        assert f in err, (f, err)
    r = read_npz(tmp_path / "failing.npz")
    assert r.partial and r.message
    if rows is None:          # past the dead centre: fails between dt steps after it
        t_first_impossible = 0.5   # x(t) = 0.39 + 0.02 t passes 0.3995 at t = 0.4749
        assert 0.47 <= r.t[-1] < t_first_impossible
    else:
        assert r.n == rows
        assert r.t[-1] < t_fail <= r.t[-1] + model.char.dt * (1 + 1e-9)
    assert np.isfinite(r.q).all()   # every kept row was solved
    assert f"partial results ({r.n} step(s)) written" in err
    bk1 = (tmp_path / "failing.BK1").read_text()
    assert "PARTIAL results" in bk1


def test_partial_rows_equal_the_rows_of_the_run_that_succeeds():
    # the rows kept before the failure are the same numbers the good model computes
    good = api.run(api.load(EXAMPLES / "fourbar.dames"))
    with pytest.raises(EvaluationError) as info:
        api.run(fourbar_with("+0*sqrt(0.505-tm)"))
    r = info.value.partial
    np.testing.assert_allclose(r.q, good.q[:r.n], rtol=0, atol=1e-12)


def test_a_singular_stiffness_matrix_names_the_free_freedoms(tmp_path, capsys):
    # the portal frame's columns pinned (ami = 0, virtual-free ends): a mechanism
    m = api.load(EXAMPLES / "portal-frame.dat")
    for e in m.elements:
        e.ami = 0.0
    code, err = run_cli(m, tmp_path, capsys)
    assert code == 3
    assert "t = 0" in err and "freedom" in err and "stiffness" in err
    assert not (tmp_path / "failing.npz").exists()   # nothing was computed: nothing written
