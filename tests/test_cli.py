"""The ``dames`` command, run in-process: exit codes, messages, files written."""
from __future__ import annotations

import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import ROOT, THESIS_DECKS
from dames_core import analyses, api, cli
from dames_core.api import Progress
from dames_core.cli import main
from dames_core.errors import AnalysisFailure, Cancelled, EvaluationError, Problem
from dames_core.io import read_model
from dames_core.io.deck import format_deck
from dames_core.io.results_files import read_npz
from dames_core.results import ResultsBuilder

DECKS = sorted(THESIS_DECKS.glob("*.dat"))


def fake_analysis(monkeypatch, steps=5, fail_at=None, pause=0.0, seen=None, error=None):
    """Stand in for the analyses (written elsewhere): phi = sin(t) on a fixed grid."""
    def solve(assembly, opts):
        model = assembly.model
        if seen is not None:
            seen.update(opts)
        b = ResultsBuilder(model.kind, steps, model.M, model.char.nj, 0, model.char.nel)
        try:
            for i in range(steps):
                t = 0.1 * i
                if i == fail_at and error is not None:
                    raise error
                if i == fail_at:
                    raise AnalysisFailure("Newton did not converge", time=t,
                                          partial=b.build(partial=True),
                                          details={"equation": "loop 1, x", "coordinate": "phi2"})
                b.add(t, q=np.full(model.M, np.sin(t)), qd=np.full(model.M, np.cos(t)))
                time.sleep(pause)
                yield Progress(i + 1, steps, t)
        except Cancelled:
            raise Cancelled(partial=b.build(partial=True)) from None
        return b.build()
    for kind in list(analyses.SOLVERS):
        monkeypatch.setitem(analyses.SOLVERS, kind, solve)


@pytest.fixture
def ex2(tmp_path, deck):
    return shutil.copy(deck("ex2"), tmp_path / "ex2.dat")


# -- check ------------------------------------------------------------------------------------

@pytest.mark.parametrize("path", DECKS, ids=lambda p: p.stem)
def test_check_passes_on_every_thesis_deck(path, capsys):
    assert main(["check", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"{path}: {read_model(path).kind} analysis" in out and "0 error(s)" in out


def test_check_reports_a_deck_syntax_error_with_its_place(tmp_path, deck, capsys):
    bad = tmp_path / "bad.dat"
    text = deck("ex1a").read_text().replace("1 1.0000000e+00 0 0.0000000e+00 1 1 2 4 5 5 1 2 3",
                                            "1 1.0000000e+00 0 0.0000000e+00 1 1 2 4 5 5 x 2 3")
    bad.write_text(text)
    col = text.splitlines()[10].index(" x ") + 2
    assert main(["check", str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}, line 11, col {col}: element 1, field N4: expected an integer, got 'x'" in err
    assert "Traceback" not in err


def test_check_lists_model_problems_and_fails(tmp_path, deck, capsys):
    model = read_model(deck("ex2"))
    model.elements[1].nti = 9                    # a joint that does not exist
    bad = tmp_path / "bad.dat"
    bad.write_text(format_deck(model))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "error: element 2, field nti" in out and "0 error(s)" not in out


def test_check_reports_code_errors(tmp_path, deck, capsys):
    model = read_model(deck("ex1a"))
    model.code.drive = "fpc(1)=(1+\nreturn\n"
    model.code.usload = "usl(1)=*2\nreturn\n"
    bad = tmp_path / "bad.dat"
    bad.write_text(format_deck(model))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out.splitlines()
    # validate() reports every compile error as a Problem (its place: see the next test)
    assert [ln for ln in out if "#usload" in ln] and "#drive" in out[1]
    assert len([ln for ln in out if "#drive" in ln or "#usload" in ln]) == 2   # once each
    assert out[-1].endswith(": 2 error(s), 0 warning(s)")


def test_check_places_a_code_error_at_its_section_line_and_column(tmp_path, deck, capsys):
    model = read_model(deck("ex1a"))
    model.code.drive = "fpc(1)=(1+\nreturn\n"
    bad = tmp_path / "bad.dat"
    bad.write_text(format_deck(model))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith(f"{bad}:#drive:1:11: error: ")


def test_check_places_a_record_problem_at_its_line_and_column_in_the_deck(tmp_path, deck,
                                                                          capsys):
    model = read_model(deck("ex2"))
    model.joints[2].path[1] = 9                  # joint 3's path names no element 9
    bad = tmp_path / "bad.dat"
    text = format_deck(model)
    bad.write_text(text)
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith("3 1.0 0.0 2 1 9"))
    assert main(["check", str(bad)]) == 1
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (f"{bad}:{line}:15: error: joint 3, field mpe(2): joint 3 names element 9,"
                      f" but there is no element 9")


@pytest.mark.parametrize("problem, printed", [
    (Problem("code", None, None, "unknown name 'tii'", section="uscons", line=3, column=7),
     "m.dat:#uscons:3:7: error: unknown name 'tii'"),
    (Problem("code", None, None, "no endif", section="drive", line=2),
     "m.dat:#drive:2: error: no endif"),
    (Problem("joint", 3, "mpe(2)", "no element 9", line=21, column=15),
     "m.dat:21:15: error: joint 3, field mpe(2): no element 9"),
    (Problem("characteristic", None, "nel", "too many", severity="warning", line=13),
     "m.dat:13: warning: characteristic, field nel: too many"),
    (Problem("element", 2, "nti", "no joint 9"), "error: element 2, field nti: no joint 9"),
    (Problem("code", None, None, "differs", severity="warning", section="uscons"),
     "warning: #uscons: differs"),
])
def test_check_prints_a_problem_at_the_place_its_fields_give(problem, printed):
    assert cli.problem_line(problem, "m.dat") == printed


def test_check_compares_hand_derivatives_with_the_derived_ones(tmp_path, deck, capsys):
    model = read_model(deck("ex5"))
    # Example 5: tc(1)=2*pi*sin(.3927*tm)+1.5708-ti(3); pttc(1)=2.4674*cos(.3927*tm) is right
    model.code.uscons = model.code.uscons.replace("pttc(1)=2.4674*", "pttc(1)=3.0*")
    bad = tmp_path / "wrong-derivative.dat"
    bad.write_text(format_deck(model))
    assert main(["check", str(bad)]) == 0          # a warning, not an error
    out = capsys.readouterr().out
    warned = [ln for ln in out.splitlines() if "pttc(1)" in ln]
    assert len(warned) == 1 and warned[0].startswith("warning")
    assert "3" in warned[0] and "2.467" in warned[0]   # both values are named
    assert out.splitlines()[-1].endswith(": 0 error(s), 1 warning(s)")


def test_dames_holds_blas_to_one_thread():
    from threadpoolctl import threadpool_info
    assert main(["check", str(DECKS[0])]) == 0
    import scipy.linalg  # noqa: F401 - a BLAS loaded after the start has one thread too
    assert {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"} == {1}
    assert api._process_blas_limit is not None         # kept: the limit lasts the process


# -- convert ----------------------------------------------------------------------------------

def test_convert_round_trip(tmp_path, deck, capsys):
    src = deck("ex5")
    project, back = tmp_path / "robot.dames", tmp_path / "robot.dat"
    assert main(["convert", str(src), str(project)]) == 0
    assert main(["convert", str(project), str(back)]) == 0
    original = read_model(src)
    assert back.read_text() == format_deck(original)
    again = read_model(back)
    again.source = original.source
    assert again == original
    assert "converted" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [
    [], ["frobnicate"], ["run"], ["check", "a.dat", "b.dat"],
    ["run", "x.dat", "--format", "bk,xlsx"], ["run", "x.dat", "--rtol", "tiny"],
    ["convert", "a.dat", "b.txt"], ["convert", "a.dames", "a.dames"],
])
def test_bad_usage_exits_2(argv, capsys):
    assert main(argv) == 2
    assert capsys.readouterr().err


def test_missing_file_exits_1_with_a_clear_message(tmp_path, capsys):
    missing = tmp_path / "nowhere.dat"
    assert main(["check", str(missing)]) == 1
    err = capsys.readouterr().err
    assert err == f"dames: error: {missing}: No such file or directory\n"


def test_newer_project_exits_1(tmp_path, capsys):
    p = tmp_path / "new.dames"
    p.write_text('{"format_version": 99}')
    assert main(["convert", str(p), str(tmp_path / "x.dat")]) == 1
    assert "newer DAMES" in capsys.readouterr().err


# -- run --------------------------------------------------------------------------------------

def test_unknown_analysis_kind_exits_3(ex2, monkeypatch, capsys):
    monkeypatch.delitem(analyses.SOLVERS, "forward")
    assert main(["run", str(ex2), "--quiet"]) == 3
    assert "there is no analysis of kind 'forward'" in capsys.readouterr().err


def test_run_writes_the_chosen_formats_next_to_the_model(ex2, monkeypatch, capsys):
    seen = {}
    fake_analysis(monkeypatch, seen=seen)
    assert main(["run", str(ex2), "--format", "bk,npz", "--tolerance", "1e-8",
                 "--integrator", "rk4"]) == 0
    assert (seen["tolerance"], seen["integrator"]) == (1e-8, "rk4")
    folder = ex2.parent
    assert sorted(p.name for p in folder.iterdir()) == ["ex2.BK1", "ex2.BK2", "ex2.dat",
                                                        "ex2.npz"]
    res = read_npz(folder / "ex2.npz")
    assert np.allclose(res.q[:, 0], np.sin(0.1 * np.arange(5))) and not res.partial
    out = capsys.readouterr().out
    assert out.startswith("ex2.dat: forward analysis, 5 step(s) from t = 0 to 0.4.")
    assert "Wrote ex2.BK# (1, 2), ex2.npz into" in out


def test_failure_exits_3_says_where_and_keeps_partial_results(ex2, monkeypatch, tmp_path,
                                                              capsys):
    fake_analysis(monkeypatch, fail_at=3)
    out = tmp_path / "out"
    assert main(["run", str(ex2), "--out", str(out), "--format", "csv", "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "dames: error: t = 0.3: Newton did not converge" in err
    assert "  equation: loop 1, x" in err and "  coordinate: phi2" in err
    lines = (out / "ex2_positions.csv").read_text().splitlines()
    assert lines[0] == "# PARTIAL results: t = 0.3: Newton did not converge"
    assert len(lines) == 2 + 3                   # comment, header, the three steps done


def test_evaluation_error_exits_3_with_its_place(ex2, monkeypatch, capsys):
    fake_analysis(monkeypatch, fail_at=2,
                  error=EvaluationError("division by zero", section="drive", line=2, column=9))
    assert main(["run", str(ex2), "--quiet"]) == 3
    err = capsys.readouterr().err
    assert err == "dames: error: #drive, line 2, col 9: division by zero\n"


def test_code_that_does_not_compile_exits_1_before_running(tmp_path, deck, capsys):
    model = read_model(deck("ex2"))
    model.code.drive = "fpc(1)=sin(\nreturn\n"
    bad = tmp_path / "bad.dat"
    bad.write_text(format_deck(model))
    assert main(["run", str(bad), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "#drive" in err and "line 1" in err and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.dat"]


def test_unwritable_output_exits_1(ex2, monkeypatch, tmp_path, capsys):
    fake_analysis(monkeypatch)
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["run", str(ex2), "--out", str(blocker / "sub"), "--quiet"]) == 1
    assert capsys.readouterr().err.startswith(f"dames: error: {blocker / 'sub'}: ")


def test_ctrl_c_stops_the_run_and_writes_partial_results(ex2, monkeypatch, tmp_path, capsys):
    fake_analysis(monkeypatch)

    def interrupt_at_step_2(self, p):
        if p.step == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(cli._ProgressBar, "update", interrupt_at_step_2)
    assert main(["run", str(ex2), "--out", str(tmp_path), "--format", "npz"]) == 3
    assert "interrupted at step 2" in capsys.readouterr().err
    res = read_npz(tmp_path / "ex2.npz")
    assert res.partial and res.n == 2


def test_progress_bar_only_for_runs_that_take_a_moment(ex2, monkeypatch, capsys):
    monkeypatch.setattr(cli, "_is_terminal", lambda stream: True)   # as if on a terminal
    fake_analysis(monkeypatch, steps=3, pause=0.2)
    assert main(["run", str(ex2), "--format", "npz"]) == 0
    assert "/3 [" in capsys.readouterr().err      # a tqdm bar "n/3 [elapsed..."
    fake_analysis(monkeypatch, steps=3)
    assert main(["run", str(ex2), "--format", "npz"]) == 0
    assert capsys.readouterr().err == ""
    fake_analysis(monkeypatch, steps=3, pause=0.2)
    assert main(["run", str(ex2), "--format", "npz", "--quiet"]) == 0
    assert capsys.readouterr().err == ""


def test_kinematic_run_of_the_cam_follows_the_cycloidal_rise(deck, tmp_path, capsys):
    model = read_model(deck("ex4"))
    model.char.kd = 0                          # Example 4's motion, as a kinematic analysis
    path = tmp_path / "cam.dat"
    path.write_text(format_deck(model))
    assert main(["run", str(path), "--format", "npz", "--quiet"]) == 0
    res = read_npz(tmp_path / "cam.npz")
    # chapter V: R = C + h (x - sin(2 pi x) / 2 pi), x = (theta - pi/2) / (pi/2), theta = 2 pi t
    rise = (res.t > 0.25) & (res.t < 0.5)
    x = 4 * res.t[rise] - 1
    h, C = 0.0381, 0.032
    assert np.allclose(res.q[rise, 0], C + h * (x - np.sin(2 * np.pi * x) / (2 * np.pi)),
                       atol=1e-9)
    assert np.allclose(res.qd[rise, 0], 4 * h * (1 - np.cos(2 * np.pi * x)), atol=1e-7)
    assert np.allclose(res.q[:, 0] + res.q[:, 1], 0.140, atol=1e-9)


def test_python_dash_m_is_the_same_command():
    proc = subprocess.run([sys.executable, "-m", "dames_core", "--help"], cwd=ROOT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "{check,run,convert,study}" in proc.stdout


def test_run_passes_the_forward_dynamics_options(tmp_path, capsys):
    """--integrator/--method/--formulation reach the analysis; a bad method is a usage error."""
    from conftest import EXAMPLES
    from dames_core.io.results_files import read_npz
    src = EXAMPLES / "ex1a-pendulum-free.dames"
    assert main(["run", str(src), "--out", str(tmp_path / "a"), "--quiet", "--format", "npz",
                 "--integrator", "thesis", "--formulation", "thesis"]) == 0
    assert main(["run", str(src), "--out", str(tmp_path / "b"), "--quiet", "--format", "npz",
                 "--method", "Radau"]) == 0
    thesis = read_npz(tmp_path / "a" / "ex1a-pendulum-free.npz")
    radau = read_npz(tmp_path / "b" / "ex1a-pendulum-free.npz")
    # the thesis's first-order update (dt = 0.005) drifts from the accurate solution, but
    # stays close to it over the run
    diff = abs(thesis.q[:, 0] - radau.q[:, 0]).max()
    assert 1e-6 < diff < 0.05
    capsys.readouterr()
    assert main(["run", str(src), "--out", str(tmp_path / "c"), "--quiet",
                 "--method", "Foo"]) == 2
    assert "argument --method: invalid choice: 'Foo' (choose from 'DOP853'" in \
        capsys.readouterr().err


def test_numpy_overflow_warnings_reach_the_user_as_one_line(tmp_path, capsys):
    """A run that overflows (tiv = 1e200) stops with its error; numpy's RuntimeWarnings
    are summed into one line, without Python's warning text and source lines (the rk4
    integrator: the numpy path; the compiled one computes its rows without numpy)."""
    from dames_core import api
    model = api.load(ROOT / "examples" / "ex1a-pendulum-free.dames")
    model.primaries[0].tiv = 1e200
    model.settings.integrator = "rk4"
    path = tmp_path / "runaway.dames"
    api.save(model, path)
    assert main(["run", "--quiet", "--out", str(tmp_path), str(path)]) == 3
    err = capsys.readouterr().err
    assert err.count("floating-point overflow or invalid values") == 1
    assert "RuntimeWarning" not in err and "is not finite" in err
