"""Design studies (dames_core.study, docs/studies.md): the study file, parameter paths,
measures against numpy, a grid through a Dask cluster equal to a plain loop of
dames_core.run, a seeded sample, a failing variant, resume, a killed worker, the
optimiser against a closed form and the ``dames study`` command."""
from __future__ import annotations

import math
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.cli import main
from dames_core.study import (Cluster, ModelSource, ParameterError, Series, StudyFileError,
                              parse_study, plain_loop, read_table, run_study)
from dames_core.study.measures import Measure, MeasureError
from dames_core.study.parameters import resolve

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
FOURBAR = (EXAMPLES / "fourbar.toml").read_text()
#: a crank turned at constant speed: the motor's torque is only gravity's, m g r cos(angle),
#: so its peak is m g |r| with r the centre of mass's distance from the pivot
CRANK = """title = "crank"
gravity = 9.81
[analysis]
kind = "inverse"
dt = 0.05
duration = 1.0
[points]
A = [0.0, 0.0]
B = [0.1, 0.0]
[ground]
pins = ["A"]
[links.crank]
points = ["A", "B"]
mass = 2.0
com = [0.05, 0.0]
[[drivers]]
from = "A"
to = "B"
angle = "2*pi*tm"
"""


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    d = tmp_path_factory.mktemp("models")
    # the shipped four-bar, 20 steps: quick variants
    (d / "fourbar.toml").write_text(FOURBAR.replace("duration = 1.0", "duration = 0.2"))
    (d / "crank.toml").write_text(CRANK)
    return d


@pytest.fixture(scope="module")
def cluster():
    """One local cluster of two worker processes for every cluster test (the kill test
    last: its worker is restarted by its nanny)."""
    with Cluster(workers=2) as c:
        yield c


def study(models, body: str, model="fourbar.toml"):
    return parse_study(f'model = "{model}"\n' + body, models, "study.toml")


GRID = """[vary]
"points.D.x" = { values = [0.38, 0.40, 0.42] }
"links.coupler.mass" = { from = 0.5, to = 1.0, num = 2 }
[measures]
lift = "max(y_P) - min(y_P)"
swing = "range(rocker.angle)"
"""


# -- parameter paths --------------------------------------------------------------------------

def _resolve(path, kind="fourbar.toml"):
    src = ModelSource.from_path(EXAMPLES / kind)
    return src, resolve(src, src.base(), path, 1.0)


@pytest.mark.parametrize("path, steps", [
    ("points.D.x", ("points", "D", 0)),
    ("points.B.y", ("points", "B", 1)),
    ("links.crank.mass", ("links", "crank", "mass")),     # left out by the file, known
    ("drivers.1.angle", None),                              # an expression: an error below
    ("analysis.dt", ("analysis", "dt")),
])
def test_mechanism_paths(path, steps):
    if steps is None:
        with pytest.raises(ParameterError, match="not a number"):
            _resolve(path)
        return
    src, p = _resolve(path)
    assert p.steps == steps
    model = src.model(src.base(), [p], [0.41])
    assert model is not None


@pytest.mark.parametrize("path, message", [
    ("points.Q.x", "parameter points.Q.x: points has no 'Q'; there: A, B, C, D, P"),
    ("points.D.z", "parameter points.D.z: points.D is a pair [x, y]: name .x or .y, not 'z'"),
    ("points.D", "parameter points.D is a pair [x, y]: vary points.D.x or points.D.y"),
    ("links.crank", "parameter links.crank is a table; vary one of its keys: points"),
    ("links.crank.mas", "parameter links.crank.mas: unknown key 'mas' (did you mean 'mass'?)"),
    ("drivers.2.angle", "parameter drivers.2.angle: drivers has entries 1..1 (counted from 1),"
                        " not '2'"),
    ("springs.1.k", "parameter springs.1.k: the file's top level has no 'springs'; there: "
                    "title, analysis, points, ground, links, drivers"),
    ("title", "parameter title is 'Crank-rocker four-bar linkage (kinematics)', not a number"),
])
def test_mechanism_path_errors(path, message):
    with pytest.raises(ParameterError) as e:
        _resolve(path)
    assert str(e.value).startswith(message)


def test_project_paths():
    src, p = _resolve("elements.2.cl", "fourbar.dames")
    base = src.base()
    model = src.model(base, [p], [0.36])
    assert model.elements[1].cl == 0.36 and base.elements[1].cl != 0.36
    src, p = _resolve("characteristic.dt", "fourbar.dames")
    assert src.model(base, [p], [0.02]).char.dt == 0.02
    for path, message in [
            ("elements.99.cl", "parameter elements.99.cl: elements has entries 1..5"),
            ("elements.2.cx", "parameter elements.2.cx: elements.2 has no number 'cx'; its "
                              "numbers: ne, cl, ivl"),
            ("widgets.1.x", "parameter widgets.1.x: the model has no 'widgets'; there: "
                            "characteristic, elements, loops, joints")]:
        with pytest.raises(ParameterError) as e:
            _resolve(path, "fourbar.dames")
        assert str(e.value).startswith(message), str(e.value)


def test_study_file_errors_have_lines(models):
    with pytest.raises(StudyFileError) as e:
        study(models, '[vary]\n"points.Q.x" = { values = [1] }\n[measures]\n'
                      'bad = "max(y_P) +"\nworse = "sin(y_P)"\n')
    text = str(e.value)
    assert "3 problems in the study" in text
    assert "line 3: vary.points.Q.x: parameter points.Q.x: points has no 'Q'" in text
    assert "line 5: measures.bad: measure bad: 'max(y_P) +' is no expression" in text
    assert "line 6: measures.worse: measure worse = 'sin(y_P)': unknown function 'sin'" in text


# -- measures ----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fourbar_run(models):
    model = api.load(models / "fourbar.toml")
    return api.run(model), model


def test_measures_against_numpy(fourbar_run):
    results, model = fourbar_run
    s = Series(results, model)
    y = results.joint_pos[:, list(results.joint_names).index("P"), 1]
    phi = results.q[:, list(results.coordinate_names).index("rocker.angle")]
    dphi = results.qd[:, list(results.coordinate_names).index("rocker.angle")]
    cases = {"max(y_P)": y.max(), "min(y_P)": y.min(), "mean(y_P)": y.mean(),
             "rms(y_P)": np.sqrt(np.mean(y ** 2)), "absmax(y_P)": np.abs(y).max(),
             "final(y_P)": y[-1], "range(y_P)": y.max() - y.min(),
             "2 * (max(y_P) - min(y_P)) / 4 + -1": (y.max() - y.min()) / 2 - 1,
             "max(rocker.angle)": phi.max(), "max(velocities.rocker.angle)": dphi.max(),
             'absmax("y_P")': np.abs(y).max()}
    for text, want in cases.items():
        assert Measure("m", text).value(s) == pytest.approx(want, rel=0, abs=0), text


@pytest.mark.parametrize("text, message", [
    ("max(y_Q)", "the run has no series 'y_Q' (did you mean y_P"),
    ("y_P", "the series 'y_P' needs a reduction, e.g. max(y_P)"),
    ("__import__('os')", "unknown function '__import__'"),
    ("max(y_P, y_C)", "max() takes one series"),
    ("max(y_P) ** 2", "'max(y_P) ** 2' is not allowed"),
])
def test_bad_measures(fourbar_run, text, message):
    results, model = fourbar_run
    with pytest.raises(MeasureError) as e:
        Measure("m", text).value(Series(results, model))
    assert message in str(e.value)


# -- the cluster -------------------------------------------------------------------------------

def test_grid_equals_a_plain_loop(models, cluster, tmp_path):
    s = study(models, GRID)
    table = run_study(s, tmp_path / "out", cluster=cluster, chunk=2, keep_results=True)
    assert list(table["variant"]) == list(range(6))
    assert list(table["points.D.x"]) == [0.38, 0.38, 0.40, 0.40, 0.42, 0.42]
    ref = plain_loop(s)
    for k, name in enumerate(s.measures):
        assert np.array_equal(table[name], [r[2][k] for r in ref])   # exactly
    assert set(table["status"]) == {"ok"}
    head = (tmp_path / "out" / "results.csv").read_text().splitlines()[0]
    assert head == "variant,points.D.x,links.coupler.mass,lift,swing,status,message,wall_s"
    # --keep-results: each variant's NPZ, as a plain run's results
    from dames_core.io.results_files import read_npz
    kept = read_npz(tmp_path / "out" / "variants" / "variant_5.npz")
    plain = api.run(s.source.model(s.source.base(), s.parameters, (0.42, 1.0)))
    assert np.array_equal(kept.q, plain.q) and np.array_equal(kept.joint_pos, plain.joint_pos)


def test_sample_is_reproducible_by_seed(models, cluster, tmp_path):
    body = ('[sample]\nn = 5\nseed = 7\n"points.B.x" = { normal = [0.08776, 0.0001] }\n'
            '"points.D.x" = { uniform = [0.39, 0.41] }\n[measures]\nlift = "range(y_P)"\n')
    a = run_study(study(models, body), tmp_path / "a", cluster=cluster)
    b = run_study(study(models, body), tmp_path / "b", cluster=cluster)
    rng = np.random.default_rng(7)
    assert np.array_equal(a["points.B.x"], rng.normal(0.08776, 0.0001, 5))
    assert np.array_equal(a["points.D.x"], rng.uniform(0.39, 0.41, 5))
    for name in ("points.B.x", "points.D.x", "lift"):
        assert np.array_equal(a[name], b[name])


def test_a_failed_variant_is_a_row(models, cluster, tmp_path):
    # a crank of 0.3 m on a 0.4 m ground link meets a toggle position at t = 0.21
    s = study(models, '[vary]\n"points.B.x" = { values = [0.08775825618903728, 0.3] }\n'
                      '[measures]\nlift = "range(y_P)"\n', EXAMPLES / "fourbar.toml")
    table = run_study(s, tmp_path / "out", cluster=cluster)
    assert list(table["status"]) == ["ok", "failed"]
    assert math.isnan(table["lift"][1])
    assert table["message"][1].startswith("t = 0.21: Newton did not converge in 50 "
                                          "iterations")
    assert table["message"][0] == ""


def test_resume_runs_only_what_is_missing(models, cluster, tmp_path):
    s = study(models, GRID)
    out = tmp_path / "out"
    full = run_study(s, out, cluster=cluster)
    path = out / "results.csv"
    lines = path.read_text().splitlines()
    kept = [lines[0]] + [ln for ln in lines[1:] if ln.split(",")[0] in ("1", "4")]
    path.write_text("\n".join(kept) + "\n2,0.40,0.5,0.1")   # a crash's incomplete last line
    ran = []
    table = run_study(s, out, cluster=cluster, resume=True,
                      progress=lambda d, f, t: ran.append(d))
    assert list(table["variant"]) == list(range(6))
    assert ran[-1] == 6 and len(path.read_text().splitlines()) == 7
    for name in s.measures:
        assert np.array_equal(table[name], full[name])
    # a changed model is refused
    (models / "fourbar.toml").write_text((models / "fourbar.toml").read_text() + "\n# edited\n")
    try:
        with pytest.raises(Exception, match="the model .* changed since the study started"):
            run_study(study(models, GRID), out, cluster=cluster, resume=True)
    finally:
        (models / "fourbar.toml").write_text(FOURBAR.replace("duration = 1.0",
                                                             "duration = 0.2"))


def test_optimize_finds_the_balancing_counterweight(models, cluster, tmp_path):
    body = ('[vary]\n"links.crank.com.x" = { from = -0.1, to = 0.1 }\n'
            '[measures]\npeak = \'absmax("crank torque")\'\n'
            '[optimize]\nminimize = "peak"\nseed = 3\npopsize = 6\nmaxiter = 6\n')
    out = tmp_path / "out"
    table = run_study(study(models, body, "crank.toml"), out, cluster=cluster)
    # every evaluation is a row of the history, with the closed form's peak m g |r|
    assert np.allclose(table["peak"], 2.0 * 9.81 * np.abs(table["links.crank.com.x"]),
                       rtol=1e-9, atol=1e-12)
    best = table["links.crank.com.x"][np.argmin(table["peak"])]
    assert abs(best) < 0.01
    # a mechanism file's study: the best variant as a mechanism file, the file's own data
    # with the best row's value (exactly) and nothing else changed
    from dames_core.mechanism import parse_toml
    data = parse_toml((out / "best.toml").read_text(), "best.toml")[0]
    want = parse_toml(CRANK, "crank.toml")[0]
    want["links"]["crank"]["com"][0] = float(best)
    assert data == want
    assert not (out / "best.dames").exists()
    assert api.run(api.load(out / "best.toml")).n == 21


def test_the_best_variant_of_a_project_study_is_a_project(tmp_path):
    from dames_core.study.optimize import best_name, write_best
    path = tmp_path / "s.toml"
    path.write_text(f'model = "{EXAMPLES / "fourbar.dames"}"\n[vary]\n'
                    '"elements.2.cl" = { from = 0.3, to = 0.4 }\n[measures]\n'
                    'lift = "range(y_P)"\n[optimize]\nminimize = "lift"\n')
    from dames_core.study import read_study
    s = read_study(path)
    assert best_name(s) == "best.dames"
    write_best(s, (0.36,), tmp_path / best_name(s))
    assert api.load(tmp_path / "best.dames").elements[1].cl == 0.36


def test_a_killed_worker_costs_only_its_chunk(models, cluster, tmp_path):
    s = study(models, '[vary]\n"points.D.x" = { from = 0.38, to = 0.42, num = 12 }\n'
                      '[measures]\nlift = "range(y_P)"\n')
    pids = cluster.client.run(os.getpid)
    killed = []

    def progress(done, failed, total):
        if not killed:
            pid = next(iter(pids.values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)
    table = run_study(s, tmp_path / "out", cluster=cluster, chunk=1, progress=progress)
    assert killed
    assert list(table["variant"]) == list(range(12))       # complete, no duplicates
    assert set(table["status"]) == {"ok"}
    ref = plain_loop(s)
    assert np.array_equal(table["lift"], [r[2][0] for r in ref])


def test_the_client_keeps_bounded_logs(cluster):
    """The client's memory is flat in the number of variants: distributed's in-memory logs
    in the client's process are bounded (the client's stream to the scheduler kept its
    last 1000 messages, a chunk's task with its arguments each; the local scheduler's
    system monitor an hour of samples)."""
    assert cluster.client.scheduler_comm.recent_message_log.maxlen == 10
    scheduler = cluster.cluster.scheduler
    assert scheduler.transition_log.maxlen == 10
    assert scheduler.monitor.maxlen == 120


# -- the command -------------------------------------------------------------------------------

def test_cli_exit_codes_and_messages(models, tmp_path, capsys):
    path = tmp_path / "s.toml"
    path.write_text(f'model = "{models / "fourbar.toml"}"\n' +
                    GRID.replace("values = [0.38, 0.40, 0.42]", "values = [0.40]")
                    .replace("num = 2", "num = 1"))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 0
    said = capsys.readouterr()
    assert said.out.startswith("s.toml: 1 variant(s), 0 failed, in ")
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 2
    assert f"dames: error: {out} holds a study's results already: --resume it" in \
        capsys.readouterr().err
    assert main(["study", str(path), "--out", str(out), "--resume"]) == 0
    assert len(read_table(out / "results.csv")) == 1
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "nowhere.toml"\n[vary]\n')
    assert main(["study", str(bad), "--out", str(tmp_path / "o2")]) == 1
    assert "bad.toml, line 1: model: cannot read the model" in capsys.readouterr().err
    assert main(["study", str(path), "--out", str(out), "--workers", "1",
                 "--scheduler", "tcp://x:1"]) == 2


def test_a_scheduler_and_two_workers_started_as_processes(models, tmp_path):
    """``dask scheduler`` and two ``dask worker`` processes, as docs/studies.md starts them
    on several machines, and ``--scheduler``: the table equals the plain loop."""
    import subprocess
    import sys
    import time
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    info = tmp_path / "scheduler.json"
    started = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                                 "--port", "0", "--no-dashboard", "--scheduler-file",
                                 str(info)], env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            started.append(subprocess.Popen(
                [sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                 str(info), "--nthreads", "1", "--no-dashboard"], env=env,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = __import__("json").loads(info.read_text())["address"]
        from distributed import Client
        with Client(address) as client:
            client.wait_for_workers(2, timeout=60)
        s = study(models, GRID)
        table = run_study(s, tmp_path / "out", scheduler=address)
        ref = plain_loop(s)
        for k, name in enumerate(s.measures):
            assert np.array_equal(table[name], [r[2][k] for r in ref])
    finally:
        for p in reversed(started):
            p.terminate()
        for p in started:
            p.wait(30)


def test_ctrl_c_stops_cleanly_and_resume_runs_the_rest(models, tmp_path, capsys,
                                                       monkeypatch):
    """The first Ctrl+C (SIGINT to the client; the local workers ignore it) stops the
    study after the chunk in hand: exit code 3, the rows kept, --resume runs the rest."""
    from dames_core.study import cli as study_cli
    path = tmp_path / "s.toml"
    path.write_text(f'model = "{models / "fourbar.toml"}"\n[vary]\n'
                    '"points.D.x" = { from = 0.38, to = 0.42, num = 40 }\n'
                    '[measures]\nlift = "range(y_P)"\n')
    sent = []

    def update(self, done, failed, total=None):
        if not sent:
            sent.append(done)
            os.kill(os.getpid(), signal.SIGINT)
    monkeypatch.setattr(study_cli._Bar, "update", update)
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--workers", "1"]) == 3
    err = capsys.readouterr().err
    assert "dames: error: the study was stopped: " in err and "--resume` runs the rest" in err
    done = len(read_table(out / "results.csv"))
    assert sent[0] <= done < 40
    monkeypatch.undo()
    assert main(["study", str(path), "--out", str(out), "--workers", "1", "--resume"]) == 0
    table = read_table(out / "results.csv")
    assert list(table["variant"]) == list(range(40))
