"""The seven benchmark cases of issue 10.  Each ``case_<n>(cfg)`` returns result rows.

A row is a dict: case, name, size, code, min_s, median_s, per (the unit the issue
asks for, e.g. ms per simulated second, with ``per_value``), accuracy (the number,
``accuracy_what`` says against what), setting (tolerance or step count chosen),
ratios {peer: this median / peer median}, target and met.
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dames_core import api, prepare

from . import (chain, closed_loop, files, first_run, frames, modes, peer_exudyn, peer_sympy,
               sketch_drag, studies)
from .timing import interleaved, measure

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
TOLERANCES = [1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8, 3e-9, 1e-9, 3e-10, 1e-10, 1e-11]
RK_STEPS = [25, 50, 100, 150, 200, 300, 400, 600, 800, 1200, 1600, 2400, 3200]
GA_STEPS = [1000, 2000, 3000, 4000, 6000, 8000, 12000, 16000]
RK4_STEPS = [50, 100, 200, 400, 800, 1200, 1600, 2000, 3200, 4800]


def row(case, name, size, code, timing, **more):
    r = dict(case=case, name=name, size=size, code=code, min_s=timing["min"],
             median_s=timing["median"], accuracy=None, accuracy_what="", setting="",
             per=None, per_value=None, ratios={}, target="", met=None)
    r.update(more)
    return r


def tune(run, error, limit, ladder):
    """The loosest setting of ``ladder`` whose error is within ``limit``: (setting, err)."""
    err = math.inf
    for s in ladder:
        err = error(run(s))
        if err <= limit:
            return s, err
    return None, err


# -- case 1 ---------------------------------------------------------------------------------
def case_1(cfg):
    """Every shipped example, loaded from its file and run as ``dames run`` does."""
    paths = sorted(EXAMPLES.glob("*.dames")) + sorted(EXAMPLES.glob("*.dat"))
    if cfg.smoke:
        paths = [p for p in paths if p.name == "fourbar.dames"]
    out = []
    for p in paths:
        m = measure(lambda: api.run(api.load(p)), cfg.repeats)
        res = m["value"]
        resid = res.info.get("max_constraint_residual")
        out.append(row(1, "shipped example", p.name, "DAMES", m, setting=res.kind,
                       accuracy=resid, accuracy_what="max constraint residual"
                       if resid is not None else "", per="rows", per_value=res.n))
    return out


# -- case 2 ---------------------------------------------------------------------------------
CHAIN_TT, CHAIN_LIMIT = 2.0, 1e-6


def _chain_targets(n):
    if n <= 4:
        return 5.0, "<= 5x Exudyn"
    if n <= 16:
        return 2.0, "<= 2x Exudyn"
    return 1.0, "< 1x Exudyn"


def case_2(cfg):
    """The N-link chain at equal accuracy: DAMES vs Exudyn (two ways) vs sympy+solve_ivp."""
    out = []
    for n in cfg.sizes.get(2, [2, 4, 8, 16, 32, 64, 128]):
        ref = chain.reference_angles(n, CHAIN_TT)
        model = chain.chain_model(n, CHAIN_TT)

        def err(angles):
            return float(np.abs(np.asarray(angles) - ref).max())
        runs, settings, errors, notes = {}, {}, {}, {}

        def add(key, make, ladder, label):
            """Tune ``make(setting)`` (a zero-argument run) on ``ladder``, keep it if met."""
            setting, e = tune(lambda s: make(s)(), err, CHAIN_LIMIT, ladder)
            if setting is not None:
                runs[key], settings[key], errors[key] = make(setting), label(setting), e
        add("DAMES", lambda tol: lambda: api.run(model, rtol=tol, atol=tol).q[-1],
            TOLERANCES, lambda tol: f"DOP853 rtol=atol={tol:g}")
        if peer_exudyn.available():
            sim = peer_exudyn.simulate
            # steps=2: Exudyn's largest step is tt/steps, so the tolerance decides
            add("Exudyn tree DOPRI5", lambda tol: lambda: sim(n, CHAIN_TT, tol=tol, steps=2)[0],
                TOLERANCES, lambda tol: f"tol={tol:g}")
            add("Exudyn tree RK67",
                lambda k: lambda: sim(n, CHAIN_TT, solver="RK67", tol=None, steps=k)[0],
                RK_STEPS, lambda k: f"{k} steps")
            if n <= cfg.points_max:
                add("Exudyn points gen-alpha",
                    lambda k: lambda: sim(n, CHAIN_TT, form="points", solver="generalizedAlpha",
                                          steps=k)[0], GA_STEPS, lambda k: f"{k} steps")
        if n <= cfg.sympy_max:
            rhs, gen_s = peer_sympy.generate(n)
            add("sympy+solve_ivp",
                lambda tol: lambda: peer_sympy.simulate(rhs, n, CHAIN_TT, tol)[0],
                TOLERANCES, lambda tol: f"DOP853 rtol=atol={tol:g}")
            notes["sympy+solve_ivp"] = f"generation (Kane + lambdify) {gen_s:.2f} s, once"
            # the orientation route: the same equations, fixed-step RK4
            add("sympy+RK4", lambda k: lambda: peer_sympy.simulate_rk4(rhs, n, CHAIN_TT, k)[0],
                RK4_STEPS, lambda k: f"{k} steps (dt {CHAIN_TT / k:.2g})")
        timed = interleaved(runs, cfg.repeats)
        exu_keys = [k for k in timed if k.startswith("Exudyn")]
        fastest = min(exu_keys, key=lambda k: timed[k]["median"]) if exu_keys else None
        for k, t in timed.items():
            out.append(row(2, "pendulum chain", n, k, t, setting=settings[k],
                           accuracy=errors[k], accuracy_what="max |angle - ref| at t=2 s",
                           per="ms per simulated s", per_value=1e3 * t["median"] / CHAIN_TT,
                           note=notes.get(k, "") + (" (Exudyn's fastest)" if k == fastest
                                                    else "")))
        d = next((r for r in out if r["size"] == n and r["code"] == "DAMES"), None)
        if d is None:
            continue
        if fastest:
            limit, text = _chain_targets(n)
            x = d["median_s"] / timed[fastest]["median"]
            d["ratios"][fastest] = x
            d["target"], d["met"] = text, bool(x <= limit if limit > 1 else x < 1)
        if "sympy+RK4" in timed:
            d["ratios"]["sympy+RK4"] = d["median_s"] / timed["sympy+RK4"]["median"]
        if "sympy+solve_ivp" in timed:
            x = d["median_s"] / timed["sympy+solve_ivp"]["median"]
            d["ratios"]["sympy+solve_ivp"] = x
            if n >= 8:
                d["target"] += "; <= 0.1x sympy"
                d["met"] = bool(d["met"] is not False and x <= 0.1)
    return out


# -- case 3 ---------------------------------------------------------------------------------
A01_PERIOD = 2.3678419
A01_TOLERANCES = [3e-9, 1e-9, 3e-10, 1e-10, 3e-11]


def a01_exact(t, g=chain.G, length=1.0):
    """Released at rest from the horizontal: theta = 2 asin(k sn(K - w t | k^2)), k^2 = 1/2,
    theta from the downward vertical; returns positions (len(t), 2) of the mass."""
    from scipy.special import ellipj, ellipk
    w, m = math.sqrt(g / length), 0.5
    K = ellipk(m)
    u = np.mod(K - w * np.asarray(t, float), 4.0 * K)   # sn has period 4K: keep u small
    sn = ellipj(u, m)[0]
    theta = 2.0 * np.arcsin(math.sqrt(m) * sn)
    phi = theta - 0.5 * math.pi                          # DAMES's angle from +x
    return length * np.stack([np.cos(phi), np.sin(phi)], axis=1)


def case_3(cfg):
    tt = 20.0 if cfg.smoke else 2000.0
    model = chain.chain_model(1, tt=tt, dt=0.5, phi0=0.0)
    times = np.arange(0.0, tt + 0.25, 0.5)
    exact = a01_exact(times)

    def dames(tol):
        def go():
            r = api.run(model, rtol=tol, atol=tol)
            return r.joint_pos[:, 1, :2]
        return go

    def err(pos):
        return float(np.linalg.norm(pos - exact, axis=1).max())
    runs, settings, errors = {}, {}, {}
    # 2000 s cost DAMES ~70 s per run at rtol 1e-8 (error 1.6e-3 m): the ladder starts
    # where the error can be met, the smoke horizon (20 s) where it is cheap
    ladder = TOLERANCES if cfg.smoke else A01_TOLERANCES
    tol, e = tune(lambda s: dames(s)(), err, 1e-3, ladder)
    runs["DAMES"], settings["DAMES"], errors["DAMES"] = dames(tol), f"DOP853 rtol=atol={tol:g}", e
    if peer_exudyn.available():
        def exu(tol):
            def go():
                rec = peer_exudyn.simulate(1, tt, tol=tol, phi0=0.0, record=0.5,
                                           steps=int(tt / 0.5))[3]
                pos = np.stack([np.cos(rec[:, 1]), np.sin(rec[:, 1])], axis=1)
                return pos - a01_exact(rec[:, 0])
            return go

        def exu_err(gap):
            return float(np.linalg.norm(gap, axis=1).max())
        tol, e = tune(lambda s: exu(s)(), exu_err, 1e-3, TOLERANCES)
        if tol is not None:
            runs["Exudyn tree DOPRI5"], settings["Exudyn tree DOPRI5"] = exu(tol), f"tol={tol:g}"
            errors["Exudyn tree DOPRI5"] = e
    timed = interleaved(runs, cfg.repeats)
    out = [row(3, "IFToMM A01 pendulum", f"{tt:g} s", k, t, setting=settings[k],
               accuracy=errors[k], accuracy_what="max position error (m) vs elliptic exact")
           for k, t in timed.items()]
    d = out[0]
    if len(timed) > 1:
        d["ratios"]["Exudyn tree DOPRI5"] = d["median_s"] / timed["Exudyn tree DOPRI5"]["median"]
    d["target"], d["met"] = "< 1 s, error < 1e-3 m", bool(d["median_s"] < 1.0 and
                                                          errors["DAMES"] < 1e-3)
    return out


# -- case 4 ---------------------------------------------------------------------------------
def fourbar_exact(model, t, first):
    """phi2, phi3 of the four-bar from the circle intersection, on the branch of ``first``."""
    a, b, c, d = (model.element(i).cl for i in (1, 2, 3, 4))
    th1 = 2.0 * np.pi * t + 0.5
    j2 = np.stack([a * np.cos(th1), a * np.sin(th1)], axis=1)
    D = np.array([d, 0.0]) - j2
    r = np.hypot(D[:, 0], D[:, 1])
    base = np.arctan2(D[:, 1], D[:, 0])
    off = np.arccos((b * b + r * r - c * c) / (2.0 * b * r))
    best = None
    for s in (1.0, -1.0):
        phi2 = base + s * off
        j3 = j2 + b * np.stack([np.cos(phi2), np.sin(phi2)], axis=1)
        phi3 = np.arctan2(j3[:, 1], j3[:, 0] - d)
        q = np.stack([th1, phi2, phi3], axis=1)
        gap = np.abs(np.angle(np.exp(1j * (q[0] - first)))).max()
        if best is None or gap < best[0]:
            best = (gap, q)
    return best[1]


def case_4(cfg):
    steps = 1000 if cfg.smoke else cfg.sizes.get(4, [100_000])[0]
    model = api.load(EXAMPLES / "fourbar.dames")
    model.char.dt = 0.01
    model.char.tt = steps * model.char.dt
    m = measure(lambda: api.run(model), cfg.repeats)
    res = m["value"]
    q = fourbar_exact(model, res.t, res.q[0])
    e = float(np.abs(np.angle(np.exp(1j * (res.q - q)))).max())
    us = 1e6 * m["median"] / steps
    return [row(4, "four-bar kinematics", steps, "DAMES", m, per="us per step", per_value=us,
                setting=f"dt {model.char.dt:g} s: 100 steps a crank turn", accuracy=e,
                accuracy_what="max |phi - closed form| (rad)",
                target="<= 10 us/step", met=bool(us <= 10.0))]


# -- case 5 ---------------------------------------------------------------------------------
def case_5(cfg):
    from dames_core.analyses.common import Setup
    from dames_core.analyses.static import StructureStep
    sizes = [1000] if cfg.smoke else cfg.sizes.get(5, [1000, 3000, 10_000, 30_000, 100_000])
    out = []
    for f in sizes:
        model = frames.frame_model(*frames.frame_size(f))
        n_top = model.code.usload.count("usl(")
        q = np.zeros(0)
        _, assembly = prepare(model)
        step = StructureStep(Setup(assembly, api.options_for(model, {}), kind="static"))
        st = step.structure
        P, held = step.loads.assemble(0.0, q, q, q, step.setup.uc.loads(0.0, q, q, q))

        def assemble():
            return st.stiffness(st.element_matrices(q, 0.0)[0])
        timed = interleaved({"assembly": assemble, "assembly+solve": lambda: st.solve(q, P, held),
                             "whole run": lambda: api.run(model)}, cfg.repeats)
        R = timed["whole run"]["value"].extras["reactions"][0]
        labels = st.reaction_labels
        rx = sum(v for v, lab in zip(R, labels) if "x'" in lab)
        ry = sum(v for v, lab in zip(R, labels) if "y'" in lab)
        total = n_top * frames.H_LOAD
        acc = max(abs(abs(rx) - total), abs(ry)) / total
        # which factorization the size took (accel.cholesky.CHOLESKY_FROM): the ordering
        # is built at the first solve of a Structure: every whole run and the first repeat
        # pay it
        solver = "nested-dissection Cholesky" if st.accelerator else "SuperLU"
        for k, t in timed.items():
            out.append(row(5, "grid frame statics", st.n_active, k, t,
                           setting=f"{model.title}, {solver}",
                           accuracy=acc, accuracy_what="|sum R - applied| / applied",
                           per="us per freedom", per_value=1e6 * t["median"] / st.n_active))
    return out


def growth(rows, code):
    """log-log slope of time vs freedoms, and t/(N log N) largest over smallest."""
    rs = sorted((r for r in rows if r["case"] == 5 and r["code"] == code),
                key=lambda r: r["size"])
    if len(rs) < 2:
        return None
    n = np.array([r["size"] for r in rs], float)
    t = np.array([r["median_s"] for r in rs])
    slope = float(np.polyfit(np.log(n), np.log(t), 1)[0])
    nlogn = (t[-1] / (n[-1] * np.log(n[-1]))) / (t[0] / (n[0] * np.log(n[0])))
    return slope, float(nlogn)


# -- case 6 ---------------------------------------------------------------------------------
def case_6(cfg):
    from dames_core.lang import UserCode
    model = api.load(EXAMPLES / "ex4-disk-cam.dames")
    uc = UserCode.from_model(model)
    q = np.array(model.initial_coordinates(), float)
    qd = np.zeros_like(q)
    calls = 200 if cfg.smoke else 20_000
    section, ti, tiv, tia = uc.sections["uscons"], q.tolist(), qd.tolist(), qd.tolist()
    out = []
    # the section itself (lists in, outputs out, NaN check): the issue's "one evaluation
    # of a compiled expression section", held to 5 us; then the UserCode calls a run
    # makes, which add the sympy-derived partials (a second compiled function) and the
    # (ntc+nsc, M) arrays, reported beside it
    for name, fn in (("section call", lambda: section(ti, tiv, tia, 0.1, 1.0)),
                     ("position", lambda: uc.position(0.1, q, qd)),
                     ("acceleration_terms", lambda: uc.acceleration_terms(0.1, q, qd))):
        def loop(fn=fn):
            for _ in range(calls):
                fn()
        m = measure(loop, cfg.repeats)
        us = 1e6 * m["median"] / calls
        out.append(row(6, "compiled #uscons (Example 4)", name, "DAMES", m, per="us per call",
                       per_value=us, setting=f"{calls} calls per repeat",
                       target="<= 5 us" if name == "section call" else "",
                       met=bool(us <= 5.0) if name == "section call" else None))
    # accuracy: the derived partials G against central differences of g
    h, G = 1e-6, uc.position(0.1, q, qd)[1]
    fd = np.column_stack([(uc.position(0.1, q + h * e, qd)[0] - uc.position(0.1, q - h * e, qd)[0])
                          / (2 * h) for e in np.eye(q.size)])
    out[1]["accuracy"] = float(np.abs(G - fd).max())
    out[1]["accuracy_what"] = "max |G - central difference of g|"
    return out


# -- case 7 ---------------------------------------------------------------------------------
def _gui_env():
    home = tempfile.mkdtemp(prefix="dames-bench-gui-")
    return dict(os.environ, QT_QPA_PLATFORM="offscreen", DAMES_GUI_FIRST_PAINT="1",
                HOME=home, XDG_CONFIG_HOME=home)


def first_paint_seconds(model_path, env):
    t0 = time.time()
    p = subprocess.run([sys.executable, "-m", "dames_gui.app", str(model_path)], env=env,
                       capture_output=True, text=True, timeout=120)
    for line in p.stdout.splitlines():
        if line.startswith("first-paint "):
            return float(line.split()[1]) - t0
    raise RuntimeError(f"dames-gui printed no first-paint line (exit {p.returncode}): "
                       f"{p.stderr[-500:]}")


#: case 7's large models: freedoms -> the limit of every step of the desktop program (s)
GUI_LARGE_LIMITS = {10_000: 1.0, 100_000: 5.0}
GUI_LARGE_MEMORY_MB = 2048          # peak resident memory at 10^5 freedoms
GUI_LARGE_TIMEOUT = 900             # s: a step that hangs ends the model's rows there


def gui_large_steps(project, env, timeout=GUI_LARGE_TIMEOUT):
    """[(step, seconds, peak MB, CPU seconds)] of ``bench.gui_redraw large`` (its
    docstring) on a project file, and None or the reason it stopped early (a hang: the
    steps done)."""
    try:
        p = subprocess.run([sys.executable, "-m", "bench.gui_redraw", "large", str(project)],
                           env=env, capture_output=True, text=True, cwd=ROOT, timeout=timeout)
        out, stopped = p.stdout, (None if p.returncode == 0 else
                                  f"exit {p.returncode}: {p.stderr.strip()[-300:]}")
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        stopped = f"killed after {timeout} s"
    steps = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    return [(s["step"], s["s"], s["rss_mb"], s.get("cpu_s", math.nan)) for s in steps], \
        stopped


def case_7_large(cfg, env):
    """The grid frame of case 5 in the desktop program: each step a user takes
    (``gui_large_steps``), beside the core's own solve of the same model."""
    sizes = cfg.sizes.get(7, [300] if cfg.smoke else sorted(GUI_LARGE_LIMITS))
    out = []
    with tempfile.TemporaryDirectory(prefix="dames-bench-gui-large-") as work:
        for f in sizes:
            model = frames.frame_model(*frames.frame_size(f))
            project = Path(work) / f"frame-{f}.dames"
            api.save(model, project)
            solve = measure(lambda: api.run(model), 1 if cfg.smoke else 3)
            n = solve["value"].X.shape[1]
            # the limit of the next listed size up (a smaller model: at least as fast)
            limit = next((v for k, v in sorted(GUI_LARGE_LIMITS.items()) if f <= k),
                         max(GUI_LARGE_LIMITS.values()))
            size = f"{n} freedoms"
            out.append(row(7, "large model: core solve (api.run)", size, "DAMES core", solve,
                           per="s", per_value=solve["median"]))
            steps, stopped = gui_large_steps(project, env)
            peak = 0.0
            for name, s, mb, cpu in steps:
                peak = max(peak, mb)
                # the run is the analysis, the core's read and check are the core's:
                # compared, not held to the GUI's limits
                core = name.startswith("open: the core")
                timed = name != "run" and not core
                out.append(row(7, f"large model: {name}", size,
                               "DAMES core" if core else "DAMES GUI",
                               dict(min=s, median=s), per="x core solve",
                               per_value=s / solve["median"], setting=f"CPU {cpu:.3g} s",
                               target=f"< {limit:g} s" if timed else "",
                               met=bool(s < limit) if timed else None))
            # the session's rows: min/median s are the whole session's, its steps summed
            total = sum(s for _, s, _, _ in steps) or math.nan
            session = dict(min=total, median=total)
            if stopped:
                out.append(row(7, "large model: stopped", size, "DAMES GUI", session,
                               setting=stopped, target="every step", met=False))
            mem_target = f"< {GUI_LARGE_MEMORY_MB} MB" if f >= 100_000 else ""
            out.append(row(7, "large model: peak memory", size, "DAMES GUI", session,
                           per="MB", per_value=peak, setting="s: the whole session",
                           target=mem_target,
                           met=bool(peak < GUI_LARGE_MEMORY_MB) if mem_target else None))
    return out


def case_7(cfg):
    env = _gui_env()
    path = EXAMPLES / "fourbar.dames"
    ts = [first_paint_seconds(path, env) for _ in range(cfg.repeats)]
    m = dict(min=min(ts), median=float(np.median(ts)))
    points = 1000 if cfg.smoke else 100_000
    p = subprocess.run([sys.executable, "-m", "bench.gui_redraw", "redraw", str(points),
                        str(max(cfg.repeats, 5))], env=env, capture_output=True, text=True,
                       cwd=ROOT, timeout=120, check=True)
    rt = json.loads(p.stdout.strip().splitlines()[-1])["times"]
    r = dict(min=min(rt), median=float(np.median(rt)))
    return [row(7, "dames-gui to first paint", path.name, "DAMES", m, per="s",
                per_value=m["median"], target="< 2 s", met=bool(m["median"] < 2.0)),
            row(7, "pyqtgraph redraw", points, "DAMES GUI stack", r, per="ms",
                per_value=1e3 * r["median"], target="< 50 ms", met=bool(r["median"] < 0.05))
            ] + case_7_large(cfg, env)


# -- case 9 ---------------------------------------------------------------------------------
FIRST_RUN_TARGET = 1.0     # s wall, a warm run of ex1a on an idle machine (issue 20)


def case_9(cfg):
    """A fresh process's ``dames run`` of every shipped example (bench/first_run.py):
    wall time (min_s, median_s) and CPU time (per, the median), with cold caches (the
    first run after installing: one run) and warm ones (``cfg.repeats`` runs)."""
    paths = first_run.shipped_examples()
    if cfg.smoke:
        paths = [p for p in paths if p.name == "ex1a-pendulum-free.dames"]
    out = []
    with tempfile.TemporaryDirectory(prefix="dames-bench-first-run-") as work:
        for p in paths:
            r = first_run.time_example(p, cfg.repeats, Path(work))
            c, w = r["cold"], r["warm"]
            out.append(row(9, "fresh dames run, cold caches", p.name, "DAMES",
                           dict(min=c["wall"], median=c["wall"]), per="s CPU",
                           per_value=c["cpu"], setting=c["note"] or "cold"))
            wall = dict(min=min(w["wall"]), median=float(np.median(w["wall"])))
            target = p.name == "ex1a-pendulum-free.dames"
            out.append(row(9, "fresh dames run, warm caches", p.name, "DAMES", wall,
                           per="s CPU", per_value=float(np.median(w["cpu"])), setting="warm",
                           target=f"< {FIRST_RUN_TARGET:g} s wall" if target else "",
                           met=bool(wall["median"] < FIRST_RUN_TARGET) if target else None))
    return out


# -- case 10 --------------------------------------------------------------------------------
def case_10(cfg):
    """``dames run``'s stages on case 5's grid-frame deck (bench/files.py): read, check,
    solve, write BK / CSV / NPZ (and all three in one call), wall (min_s, median_s) and CPU
    (per, the median).  The target (issue 23): reading and each writer within the solve's
    own time (CPU)."""
    sizes = [1000] if cfg.smoke else cfg.sizes.get(10, list(files.SIZES))
    out = []
    for f in sizes:
        r = files.time_stages(f, cfg.repeats)
        cpu = {s: float(np.median(v["cpu"])) for s, v in r["stages"].items()}
        for stage, v in r["stages"].items():
            checked = stage == "read" or stage.startswith("write") and stage != "write all"
            out.append(row(10, "dames run's stages, grid frame", r["freedoms"], stage,
                           dict(min=min(v["wall"]), median=float(np.median(v["wall"]))),
                           per="s CPU", per_value=cpu[stage],
                           setting=f"deck {r['deck_bytes'] / 1e6:.2g} MB",
                           ratios={"solve (CPU)": cpu[stage] / cpu["solve"]},
                           target="<= solve (CPU)" if checked else "",
                           met=bool(cpu[stage] <= cpu["solve"]) if checked else None))
    return out


CASES = {1: case_1, 2: case_2, 3: case_3, 4: case_4, 5: case_5, 6: case_6, 7: case_7,
         8: studies.case_8, 9: case_9, 10: case_10, 11: closed_loop.case_11,
         12: sketch_drag.case_12, 13: modes.case_13}
