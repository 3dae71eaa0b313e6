"""The first run (issue 20): what a new process imports, the on-disk cache of derived
sections, and a forward run that does not wait for numba to compile.

* A run of Example 1a (every section empty) in a fresh process with a warm derive
  cache never imports sympy.
* A derived section read from the cache gives the results of a fresh derivation, bit
  for bit (the same generated source runs); a corrupt entry is ignored and replaced;
  DAMES_CACHE=0 reads and writes nothing; a section that cannot be derived is cached
  with its reason.
* With numba's cache folder empty, a forward run of a chain takes the numpy path at
  once (``Results.info``), says so in its progress, starts the compilation in the
  background, and gives the reference results.
* A short one-shot forward run (ex1a) takes the numpy path even where the kernels are
  ready, imports neither numba nor scipy.integrate and starts no compilation; a long
  one, or one in a process that has loaded the kernels, takes the compiled path.
* scipy_ode's DOP853 (scipy's files without scipy.integrate's package) steps as
  scipy.integrate.DOP853 does, bit for bit.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from dames_core import accel, api
from dames_core.accel import background
from dames_core.compiled import cache, derivatives
from dames_core.lang import parse_section, usercode
from dames_core.lang.derive import derive
from dames_core.results import ARRAYS
from bench.chain import chain_model, reference_angles

from conftest import EXAMPLES, ROOT

EX1A = EXAMPLES / "ex1a-pendulum-free.dames"
SECTION = ("ntc=1\nnsc=1\nif(ti(1)>0)\ngoto 10\nendif\ntc(1)=sqr(ti(1))*tm-ti(2)\n"
           "goto 20\n10:\ntc(1)=sin(ti(1))*exp(tm)-ti(2)\n20:\nsc(1)=ti(1)*ti(2)+cos(ti(3))-1\n")


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path / "dames-cache"))
    monkeypatch.delenv("DAMES_CACHE", raising=False)
    usercode._derivation.cache_clear()
    yield tmp_path / "dames-cache"
    usercode._derivation.cache_clear()


def _tree(text, M=3):
    tree, errors = parse_section(text, "uscons", M, 0)
    assert not errors
    return tree


def _entries(root):
    return sorted((root / "derived").glob("*.json")) if (root / "derived").exists() else []


# -- what a fresh process imports -------------------------------------------------------------
def test_a_run_of_ex1a_with_a_warm_derive_cache_does_not_import_sympy(tmp_path):
    code = ("import sys, dames_core; r = dames_core.run(sys.argv[1]); "
            "print(r.n, 'sympy' in sys.modules)")
    env = dict(os.environ, DAMES_CACHE_DIR=str(tmp_path), DAMES_JIT="0")
    env.pop("DAMES_CACHE", None)
    first, second = (subprocess.run([sys.executable, "-c", code, str(EX1A)], cwd=ROOT,
                                    env=env, capture_output=True, text=True, timeout=120)
                     for _ in range(2))
    assert first.returncode == 0 and second.returncode == 0, first.stderr + second.stderr
    assert first.stdout.split()[0] == "501" and _entries(tmp_path)
    assert second.stdout.split() == ["501", "False"]


def test_a_run_of_ex1a_imports_neither_numba_nor_scipy_integrate(tmp_path):
    """The command itself, in a fresh process whose kernel cache is empty: the short run
    starts no background compilation either (no lock, no stamp in the cache folder), and
    imports no scipy package (LAPACK through dames_core.lapack, DOP853 through scipy_ode)
    nor what scipy's array-API layer would bring (numpy.f2py, numpy.testing)."""
    code = ("import sys; from dames_core.cli import main; rc = main(sys.argv[1:]); "
            "print(rc, *(m in sys.modules for m in ('numba', 'scipy.integrate', "
            "'scipy.optimize', 'sympy', 'tqdm', 'scipy.linalg', 'scipy.sparse', "
            "'numpy.f2py', 'numpy.testing')))")
    env = dict(os.environ, DAMES_CACHE_DIR=str(tmp_path / "dames"),
               NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    for k in ("DAMES_CACHE", "DAMES_JIT"):
        env.pop(k, None)
    for _ in range(2):     # the second with the derive cache warm
        p = subprocess.run([sys.executable, "-c", code, "run", str(EX1A), "--out",
                            str(tmp_path / "out")], cwd=ROOT, env=env, capture_output=True,
                           text=True, timeout=120)
        assert p.returncode == 0, p.stderr
    assert p.stdout.split()[-10:] == ["0"] + ["False"] * 9
    assert not (tmp_path / "dames" / "kernels").exists()
    assert "in the background" not in p.stderr
    assert (tmp_path / "out" / "ex1a-pendulum-free.BK1").exists()


def test_the_one_shot_rule_keeps_short_runs_on_the_numpy_path(monkeypatch):
    """With the kernels ready but not loaded: ex1a (501 steps over 2.5 s) is short and
    takes the numpy path without importing numba, the first time in a process; a second
    short run, or one in a process that has loaded the kernels, takes them; the same
    over 20 s is not short."""
    from dames_core.analyses.forward import Forward
    from dames_core.analyses.common import Setup
    model = api.load(EX1A)
    monkeypatch.delenv("DAMES_JIT", raising=False)
    monkeypatch.setattr(background, "ready", lambda name: True)
    imports = []
    monkeypatch.setattr(accel, "_numba_imports", lambda: imports.append(1) or True)
    monkeypatch.setattr(background, "start", lambda name: pytest.fail("compiles"))

    def chosen(m, loaded):
        monkeypatch.setattr(accel, "loaded", lambda name: loaded)
        fwd = Forward(Setup(api.prepare(m)[1], {}, kind="forward"))
        return accel.choose("tree-dop853", fwd.setup.assembly, fwd.setup.opts, fwd.eom)
    monkeypatch.setattr(accel, "_short_runs", {})     # a new process
    assert accel.short_forward_run(api.prepare(model)[1])
    assert not chosen(model, loaded=False) and not imports
    # the process runs a second short one: it loads the kernels from then on
    assert chosen(model, loaded=False) and imports
    monkeypatch.setattr(accel, "_short_runs", {})
    assert chosen(model, loaded=True)
    longer = api.load(EX1A)
    longer.char.tt = 20.0
    assert not accel.short_forward_run(api.prepare(longer)[1])
    assert chosen(longer, loaded=False)


def test_scipy_ode_steps_as_scipy_integrate_does():
    from scipy import integrate
    from dames_core import scipy_ode
    rk = scipy_ode._explicit_module()
    assert rk is not None and rk.__name__ == "_dames_scipy_ivp.rk"

    def f(t, y):
        return np.array([y[1], -np.sin(y[0]) - 0.1 * y[1]])
    for name in scipy_ode.EXPLICIT:
        a = getattr(rk, name)(f, 0.0, np.array([1.2, 0.0]), 10.0, rtol=1e-9, atol=1e-9)
        b = getattr(integrate, name)(f, 0.0, np.array([1.2, 0.0]), 10.0, rtol=1e-9, atol=1e-9)
        while b.status == "running":
            a.step(), b.step()
            assert a.t == b.t and np.array_equal(a.y, b.y)
            assert np.array_equal(a.dense_output()(0.5 * (a.t_old + a.t)),
                                  b.dense_output()(0.5 * (b.t_old + b.t)))
        assert a.status == "finished"
    # scipy.integrate imported already: its own classes
    assert scipy_ode.solver("DOP853") is integrate.DOP853
    assert scipy_ode.Radau is integrate.Radau


def test_scipy_ode_common_without_scipy_sparse_is_scipys_file():
    """The private ``common`` runs scipy's file without its scipy.sparse import; its
    sparse finite-difference Jacobian (the two stand-ins) is scipy's own."""
    import scipy.sparse as sps
    from scipy.integrate._ivp import common as theirs
    from dames_core import scipy_ode
    scipy_ode._explicit_module()
    ours = sys.modules["_dames_scipy_ivp.common"]
    assert ours is not theirs and ours.norm is not theirs.norm
    assert ours.find.__module__ == "dames_core.scipy_ode"

    def f(t, y):
        return np.array([y[1], -np.sin(y[0]) + y[2], y[0] * y[2]])
    y, t = np.array([0.3, -0.2, 0.5]), 0.1
    from scipy.optimize._numdiff import group_columns
    sparsity = sps.csc_matrix(np.array([[0, 1, 0], [1, 0, 1], [1, 0, 1]]))
    for sp_ in (None, (sparsity, group_columns(sparsity))):
        a = ours.num_jac(f, t, y, f(t, y), 1e-8, None, sp_)
        b = theirs.num_jac(f, t, y, f(t, y), 1e-8, None, sp_)
        A, B = (x[0].toarray() if sps.issparse(x[0]) else x[0] for x in (a, b))
        assert np.array_equal(A, B)


def test_lapack_gives_scipy_linalgs_results_to_the_bit():
    import scipy.linalg as sla
    from dames_core import lapack
    assert lapack.lapack.__name__ == "_dames_scipy_linalg._flapack"
    rng = np.random.default_rng(3)
    a = rng.standard_normal((5, 5))
    assert all(np.array_equal(x, y) for x, y in zip(lapack.lapack.dgetrf(a),
                                                     sla.lapack.dgetrf(a)))
    for m, n in ((4, 7), (6, 6), (9, 3)):
        B = rng.standard_normal((m, n))
        B[:, -1] = B[:, 0] - 2 * B[:, 1]          # rank deficient, as a redundant loop
        R, piv = lapack.qr_r_pivoted(B)
        R0, piv0 = sla.qr(B, mode="r", pivoting=True)
        assert np.array_equal(R, R0) and np.array_equal(piv, piv0)
        r = min(m, n) - 1
        assert np.array_equal(lapack.solve_upper(R[:r, :r], R[:r, r:]),
                              sla.solve_triangular(R0[:r, :r], R0[:r, r:]))
    with pytest.raises(np.linalg.LinAlgError, match="singular matrix"):
        lapack.solve_upper(np.zeros((2, 2)), np.ones(2))


# -- output rows a chunk at a time ---------------------------------------------------------
def _states(asm, k, rng):
    model = asm.model
    q0 = np.array(model.initial_coordinates(), float)
    return q0 + 0.1 * rng.standard_normal((k, q0.size))


@pytest.mark.parametrize("name", ["ex2-double-pendulum.dames", "ex5-3r-robot.dames",
                                  "portal-frame.dat"])
def test_structure_solve_of_k_states_is_each_states_solve_to_the_bit(name):
    """Structure.solve of K states (forward dynamics' chunks of output rows) gives each
    state's arrays exactly as a solve of that state alone."""
    asm = api.prepare(api.load(EXAMPLES / name))[1]
    st = asm.structure()
    rng = np.random.default_rng(7)
    Q = _states(asm, 9, rng)
    P, H = rng.standard_normal((9, st.n_active)), rng.standard_normal((9, st.n_reactions))
    many = st.solve(Q, P, H, t=np.arange(9.0))
    for i in range(9):
        one = st.solve(Q[i], P[i], H[i], t=float(i))
        for f in ("X", "Xe", "Pe", "natural", "reactions"):
            assert np.array_equal(getattr(many, f)[i], getattr(one, f), equal_nan=True), f
    assert np.array_equal(st.driving_loads(many.reactions)[4],
                          st.driving_loads(many.reactions[4]))


def _short_ex(name, tt):
    model = api.load(EXAMPLES / name)
    model.char.tt = tt
    return model


@pytest.mark.parametrize("chunk", [1, 7])
def test_forward_rows_in_chunks_are_the_rows_one_at_a_time(monkeypatch, chunk):
    from dames_core.analyses import forward
    monkeypatch.setenv("DAMES_JIT", "0")
    ref = api.run(_short_ex("ex2-double-pendulum.dames", 0.3))
    monkeypatch.setattr(forward, "ROW_CHUNK", chunk)
    got = api.run(_short_ex("ex2-double-pendulum.dames", 0.3))
    assert got.n == ref.n > 2 * chunk
    for k in ("q", "qd", "qdd", "X", "element_loads", "reactions", "natural_loads",
              "primary_loads", "joint_pos", "joint_acc"):
        a, b = (getattr(r, k) if k in ARRAYS else r.extras[k] for r in (got, ref))
        assert np.array_equal(a, b, equal_nan=True), k


def test_a_structure_failure_inside_a_chunk_is_found_at_its_row(monkeypatch):
    """Rows before the failing state keep their structure output, and the warning names
    the first failing time, as with one row at a time."""
    from dames_core import structure
    from dames_core.analyses import forward
    from dames_core.errors import AnalysisFailure
    monkeypatch.setenv("DAMES_JIT", "0")
    solve = structure.Structure._solve_linear

    def failing(self, K, P, t, q=None):
        if t is not None and t > 0.1001:
            raise AnalysisFailure("a test failure", time=t)
        return solve(self, K, P, t, q)
    monkeypatch.setattr(structure.Structure, "_solve_linear", failing)
    runs = []
    for chunk in (1, 64):
        monkeypatch.setattr(forward, "ROW_CHUNK", chunk)
        runs.append(api.run(_short_ex("ex1a-pendulum-free.dames", 0.3)))
    one, many = runs
    X1, X2 = one.X, many.X
    assert np.array_equal(X1, X2, equal_nan=True)
    assert np.isfinite(X1[:21]).all() and not np.isfinite(X1[22:]).any()
    w = [x for x in many.warnings if x.startswith("no structure output")]
    assert w == [x for x in one.warnings if x.startswith("no structure output")]
    assert w and w[0].startswith("no structure output from t = 0.105 on")


# -- the cache of derived sections ---------------------------------------------------------
def _values(d, rng):
    """Every evaluator of d at random states (some on each side of the branch)."""
    out = []
    for _ in range(6):
        t, q, qd = rng.uniform(0, 2), rng.uniform(-2, 2, d.M), rng.uniform(-2, 2, d.M)
        out += [*d.position(t, q, qd), *d.acceleration(t, q, qd)]
    T, Q, Qd = rng.uniform(0, 2, 5), rng.uniform(-2, 2, (5, d.M)), rng.uniform(-2, 2, (5, d.M))
    return out + [*d.position_batch(T, Q, Qd), *d.acceleration_batch(T, Q, Qd)]


def test_a_cached_section_gives_the_results_of_a_fresh_derivation(cache_dir):
    tree = _tree(SECTION)
    fresh = derive(tree, 3)
    first, why = derivatives.derivation(tree, 3)          # derived, stored
    assert why == "" and len(_entries(cache_dir)) == 1
    cached, why = derivatives.derivation(tree, 3)         # read back
    assert why == "" and type(cached) is derivatives.CompiledDerivatives
    assert (cached.ntc, cached.nsc, cached.M) == (1, 1, 3)
    for d in (first, cached):
        for a, b in zip(_values(d, np.random.default_rng(5)),
                        _values(fresh, np.random.default_rng(5))):
            assert np.array_equal(a, b)
    # the branch taken is the derived one: d tc(1) / d ti(1) = cos(ti(1)) exp(tm) for ti(1) > 0
    G, _ = cached.position(0.5, np.array([0.3, 1.0, -2.0]), np.zeros(3))
    assert G[0].tolist() == [np.cos(0.3) * np.exp(0.5), -1.0, 0.0]
    assert G[1].tolist() == [1.0, 0.3, -np.sin(-2.0)]


def test_a_run_with_the_cached_section_equals_one_derived_afresh(cache_dir, monkeypatch):
    model = api.load(EXAMPLES / "ex5-3r-robot.dames")
    monkeypatch.setenv("DAMES_CACHE", "0")
    fresh = api.run(model)
    assert not _entries(cache_dir)          # the cache off: nothing written
    monkeypatch.delenv("DAMES_CACHE")
    usercode._derivation.cache_clear()
    api.run(model)                          # derives and stores
    usercode._derivation.cache_clear()
    cached = api.run(model)                 # reads
    assert len(_entries(cache_dir)) == 1
    for name in ("q", "qd", "qdd", "joint_pos", "element_loads"):
        assert np.array_equal(getattr(fresh, name), getattr(cached, name), equal_nan=True)
    assert fresh.warnings == cached.warnings


def test_a_corrupt_entry_is_ignored_and_replaced(cache_dir):
    tree = _tree(SECTION)
    derivatives.derivation(tree, 3)
    (entry,) = _entries(cache_dir)
    good = json.loads(entry.read_text())
    for bad in ("{not json", json.dumps({"ntc": 1}), json.dumps(
            dict(good, code=dict(good["code"], position=dict(
                good["code"]["position"], source="def f(:\n")))), "\x00\xff"):
        entry.write_text(bad, encoding="latin-1")
        d, why = derivatives.derivation(tree, 3)
        assert why == "" and d.ntc == 1
        assert np.array_equal(d.position(0.5, np.ones(3), np.zeros(3))[0],
                              derive(tree, 3).position(0.5, np.ones(3), np.zeros(3))[0])
        assert json.loads(entry.read_text()) == good    # written again, whole


def test_a_section_that_cannot_be_derived_is_cached_with_its_reason(cache_dir):
    tree = _tree("ntc=1\n10:\ntc(1)=ti(1)-tm\nif(tm<0)\ngoto 10\nendif\n")
    first = derivatives.derivation(tree, 3)
    assert first[0] is None and "jumps backwards" in first[1]
    assert json.loads(_entries(cache_dir)[0].read_text()) == {"unavailable": first[1]}
    assert derivatives.derivation(tree, 3) == first


def test_the_key_is_the_section_and_m():
    a, b = _tree(SECTION), _tree(SECTION.replace("-1\n", "-2\n"))
    assert derivatives.section_key(a, 3) == derivatives.section_key(_tree(SECTION), 3)
    assert len({derivatives.section_key(a, 3), derivatives.section_key(b, 3),
                derivatives.section_key(a, 4)}) == 3


def test_the_cache_folder(monkeypatch, tmp_path):
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path))
    assert cache.directory() == tmp_path and cache.enabled()
    monkeypatch.delenv("DAMES_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache.directory().name == "dames"
    for off in ("0", "off", "No", "false"):
        monkeypatch.setenv("DAMES_CACHE", off)
        assert not cache.enabled() and cache.read_json("derived", "x") is None
        assert not cache.write_json("derived", "x", {})


# -- a forward run that does not wait for numba ------------------------------------------------
@pytest.mark.skipif(not background.numba_available(), reason="numba is not installed")
def test_a_forward_run_with_an_empty_kernel_cache_takes_the_numpy_path_at_once(
        tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path / "dames"))
    monkeypatch.delenv("DAMES_JIT", raising=False)
    monkeypatch.setattr(accel, "_numba", None)
    monkeypatch.setattr(accel, "SHORT_SPAN", 0.5)   # a run of 1 s is not a short one here
    model = chain_model(3, tt=1.0, dt=0.1)
    notes = []
    try:
        assert not background.ready("tree-dop853")
        res = api.run(model, progress=lambda p: notes.append(p.note))
        assert background.started().keys() == {"tree-dop853"}   # compiling meanwhile
        assert background.running("tree-dop853") or background.ready("tree-dop853")
    finally:
        background.stop_started()
    assert not res.info["compiled"] and "accelerator" not in res.info
    assert res.info["compiling"] == "tree-dop853"
    assert set(notes) == {"compiling the fast integrator in the background; this run "
                          "uses the numpy path"}
    monkeypatch.setenv("DAMES_JIT", "0")
    reference = api.run(model)
    assert "compiling" not in reference.info
    assert np.array_equal(res.q, reference.q) and np.array_equal(res.qd, reference.qd)
    # and the physics: the angles at tt against the chain's own Lagrange equations
    assert np.abs(res.q[-1] - reference_angles(3, 1.0)).max() < 1e-7


def test_a_kernel_that_failed_to_compile_is_not_tried_again(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path / "dames"))
    failed = background._file("tree-dop853", ".failed")
    failed.parent.mkdir(parents=True)
    failed.write_text("numba: an error")
    assert background.failed("tree-dop853") == "numba: an error"
    assert not background.start("tree-dop853") and not background.started()
    res = api.run(chain_model(2))
    assert not res.info["compiled"] and "compiling" not in res.info


def test_a_stamp_whose_index_changed_is_not_ready(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path / "dames"))
    index = tmp_path / "kernel.nbi"
    index.write_bytes(b"12345")
    st = index.stat()
    stamp = background._file("tree-dop853", ".json")
    stamp.parent.mkdir(parents=True)
    stamp.write_text(json.dumps(dict(index=[[str(index), st.st_size, st.st_mtime_ns + 1]])))
    assert not background.ready("tree-dop853")
    stamp.write_text(json.dumps(dict(index=[[str(index), st.st_size, st.st_mtime_ns]])))
    assert background.ready("tree-dop853")
    background._ready.clear()
    index.unlink()
    assert not background.ready("tree-dop853")


def test_a_stale_lock_is_taken_over(tmp_path, monkeypatch):
    """A lock whose process died does not stop the next compilation (the spawn itself
    replaced by a stand-in process that ends at once)."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    monkeypatch.setenv("DAMES_CACHE_DIR", str(tmp_path / "dames"))
    lock = background._file("tree-dop853", ".lock")
    lock.parent.mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    lock.write_text(str(dead.pid))
    monkeypatch.setattr(background, "_MAIN", "pass")
    try:
        assert background.start("tree-dop853")
        pid = background.started()["tree-dop853"]
        assert lock.read_text() == str(pid)
    finally:
        background.stop_started()
    assert not lock.exists()
