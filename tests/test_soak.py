"""The soak's CI smoke (the 100-run soak and the 10^6-step run are bench/soak.py), and
the decimated output (``output_every``) it relies on."""
from __future__ import annotations

import importlib.util
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.cli import main as dames
from dames_core.errors import EvaluationError, ModelError, UsageError
from dames_core.io.results_files import read_npz

ROOT = Path(__file__).resolve().parents[1]
FOURBAR = ROOT / "examples" / "fourbar.dames"


def _soak_module():
    spec = importlib.util.spec_from_file_location("soak", ROOT / "bench" / "soak.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


soak = _soak_module()


def test_every_example_three_times_leaves_no_memory_behind():
    # a warm-up run, then two traced runs: what the third adds to the second is a leak
    models = soak.example_models(max_steps=3)
    assert len(models) >= 10
    sizes = soak.traced_after_runs(models, 3)
    assert len(sizes) == 2
    assert sizes[1] - sizes[0] < 64 * 1024, sizes


@pytest.mark.parametrize("every", [1, 3, 7, 10, 101, 500])
def test_decimated_rows_are_every_nth_and_the_last(every):
    m = api.load(FOURBAR)
    full = api.run(m)
    r = api.run(m, output_every=every)
    keep = list(range(0, full.n, every))
    if keep[-1] != full.n - 1:
        keep.append(full.n - 1)            # the end state is always kept
    assert r.n == len(keep) == soak.kept_rows(full.n, every)
    for name in ("t", "q", "qd", "qdd", "joint_pos", "joint_vel", "joint_acc"):
        np.testing.assert_array_equal(getattr(r, name), getattr(full, name)[keep])


def test_a_failure_keeps_the_last_state_before_it_with_decimation():
    # sqrt(0.505 - tm) fails at t = 0.51: 0.50 is kept though it is no 4th step
    m = api.load(FOURBAR)
    m.code.uscons = m.code.uscons.replace("tc(1)=2*pi*tm+0.5-ti(1)",
                                          "tc(1)=2*pi*tm+0.5-ti(1)+0*sqrt(0.505-tm)")
    with pytest.raises(EvaluationError) as info:
        api.run(m, output_every=4)
    r = info.value.partial
    assert r.partial and r.n == 14
    np.testing.assert_allclose(r.t, list(np.arange(0, 0.49, 0.04)) + [0.50], atol=1e-12)
    assert np.isfinite(r.q).all()


def test_decimation_of_a_forward_run_keeps_its_extras_aligned():
    m = api.load(ROOT / "examples" / "ex1a-pendulum-free.dames")
    m.char.tt = 40 * m.char.dt
    full = api.run(m)
    r = api.run(m, output_every=6)
    keep = list(range(0, full.n, 6)) + [full.n - 1]
    for k, v in full.extras.items():
        np.testing.assert_allclose(r.extras[k], v[keep], rtol=0, atol=0, err_msg=k)


def test_a_decimated_long_run_stays_within_a_fixed_memory_budget():
    m = api.load(FOURBAR)
    m.char.dt = m.char.tt / 600
    api.run(api.load(FOURBAR))   # imports, caches
    tracemalloc.start()
    try:
        r = api.run(m, output_every=200)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert r.n == 4 and r.t[-1] == pytest.approx(m.char.tt)
    # one full row of fourbar is 8 * (1 + 9 + 30 + 30) bytes: 601 rows would be 336 kB
    assert peak < 2 * 1024**2, peak


def test_output_every_in_the_settings_and_on_the_command_line(tmp_path):
    m = api.load(FOURBAR)
    m.settings.output_every = 25
    p = tmp_path / "fb.dames"
    api.save(m, p)
    assert api.load(p).settings.output_every == 25
    assert dames(["run", str(p), "--quiet", "--format", "npz"]) == 0
    assert read_npz(tmp_path / "fb.npz").n == 5
    assert dames(["run", str(p), "--quiet", "--format", "npz", "--output-every", "50"]) == 0
    assert read_npz(tmp_path / "fb.npz").n == 3


@pytest.mark.parametrize("bad", [0, -3, 2.5, True])
def test_a_wrong_output_every_is_a_usage_error(bad):
    with pytest.raises(UsageError, match="output_every must be a whole number >= 1"):
        api.run(api.load(FOURBAR), output_every=bad)


def test_results_too_large_to_allocate_are_refused_before_allocation():
    m = api.load(FOURBAR)
    m.char.dt = m.char.tt / 9_000_000      # 9e6 rows of 70 numbers: 5 GB
    tracemalloc.start()
    try:
        with pytest.raises(ModelError, match="output_every") as info:
            api.run(m)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert info.value.problems[0].field == "dt"
    assert peak < 200 * 1024**2            # the 72 MB time grid, not the results
