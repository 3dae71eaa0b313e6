"""Bench case 11 (issue 21): closed-loop forward dynamics, DAMES against Exudyn.

The four-bar of ``examples/fourbar-spring-equilibrium.toml`` (crank A-B 0.10 m, coupler
B-C 0.35 m, rocker D-C 0.30 m, ground A-D 0.40 m, drawn with the crank at 1.4 rad) made
heavy (0.5, 1.0, 0.8 kg at the links' midpoints, 0.001, 0.01, 0.006 kg m^2 about them),
under gravity, a spring (100 N/m, free length 0.25 m) from the ground anchor S to C, and
a motor law on the crank, torque 0.3 - 0.03 omega (N m), from rest for 10 s.

* DAMES: the mechanism file below (``kind = "forward"``): one primary coordinate (the
  crank angle), the coupler and rocker angles ordinary (Newton at every evaluation);
  scipy's DOP853 at rtol = atol on the numpy path (no accelerator applies to loops).
* Exudyn: redundant coordinates, one ObjectRigidBody2D a link, ObjectJointRevolute2D at
  the four pins, ObjectConnectorSpringDamper for the spring, LoadTorqueVector plus an
  ObjectConnectorCoordinateSpringDamper (damping 0.03 on the crank's rotation) for the
  motor law, implicit generalized-alpha (no numerical damping) at a fixed step count:
  its explicit solvers take no constraints.

Accuracy: the crank angle at 10 s against DAMES at rtol = atol = 1e-11 (Exudyn at 16,000
steps agrees with DAMES at 1e-8 to 8 digits: the two models are the same physics).
"""
from __future__ import annotations

import tempfile
import time
from pathlib import Path

import math

import numpy as np

TT = 10.0
POINTS = dict(A=[0.0, 0.0], B=[0.016996714290024105, 0.09854497299884601],
              C=[0.3120452851669125, 0.2868169592939551], D=[0.4, 0.0], S=[0.1, 0.6])
#: name: (points, mass kg, inertia about the centre of mass kg m^2)
LINKS = dict(crank=(("A", "B"), 0.5, 0.001), coupler=(("B", "C"), 1.0, 0.01),
             rocker=(("D", "C"), 0.8, 0.006))
SPRING = dict(between=("S", "C"), k=100.0, length=0.25)
TORQUE, DAMPING = 0.3, 0.03        # the crank's motor law: TORQUE - DAMPING * omega
CRANK0 = float(np.arctan2(POINTS["B"][1], POINTS["B"][0]))     # 1.4 rad as drawn


def fourbar_toml(tt=TT, dt=0.05) -> str:
    """The DAMES mechanism file of the four-bar (output every ``dt``)."""
    pts = "\n".join(f"{k} = [{v[0]!r}, {v[1]!r}]" for k, v in POINTS.items())
    links = "\n".join(f'[links.{n}]\npoints = ["{p[0]}", "{p[1]}"]\nmass = {m}\ninertia = {J}'
                      for n, (p, m, J) in LINKS.items())
    a, b = SPRING["between"]
    return f'''title = "four-bar under gravity, a motor law on the crank and a spring"
gravity = 9.81

[analysis]
kind = "forward"
dt = {dt}
duration = {tt}

[points]
{pts}

[ground]
pins = ["A", "D", "S"]

{links}

[[springs]]
between = ["{a}", "{b}"]
k = {SPRING["k"]}
length = {SPRING["length"]}

[[drivers]]
from = "A"
to = "B"
torque = "{TORQUE} - {DAMPING}*omega(crank)"
'''


def dames_model(tt=TT):
    """The loaded DAMES model of the four-bar."""
    from dames_core import api
    with tempfile.TemporaryDirectory(prefix="dames-bench-11-") as d:
        path = Path(d) / "fourbar-forward.toml"
        path.write_text(fourbar_toml(tt))
        return api.load(path)


def dames_simulate(model, tol):
    """(crank angle at the end, wall s, CPU s, evaluations) of ``api.run`` at rtol = atol
    = ``tol``."""
    from dames_core import api
    w0, c0 = time.perf_counter(), time.process_time()
    res = api.run(model, rtol=tol, atol=tol)
    w, c = time.perf_counter() - w0, time.process_time() - c0
    return float(res.q[-1, 0]), w, c, int(res.info["evaluations"])


def exudyn_simulate(steps, tt=TT):
    """(crank angle at tt, wall s of build + solve, CPU s) of Exudyn's redundant-coordinate
    four-bar at ``steps`` generalized-alpha steps (the angle NaN where its Newton fails)."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    w0, c0 = time.perf_counter(), time.process_time()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(ii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
    pin = {k: mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground,
                                                  localPosition=POINTS[k] + [0.0]))
           for k in ("A", "D", "S")}
    at, nodes = {}, {}
    for name, (pts, mass, inertia) in LINKS.items():
        com = np.mean([POINTS[p] for p in pts], axis=0)
        nd = mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[com[0], com[1], 0.0],
                                            initialVelocities=[0.0, 0.0, 0.0]))
        body = mbs.AddObject(ii.ObjectRigidBody2D(nodeNumber=nd, mass=mass, inertia=inertia,
                                                  visualization=ii.VObjectRigidBody2D(
                                                      show=False)))
        nodes[name] = nd
        mbs.AddLoad(ii.LoadMassProportional(
            markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body)),
            loadVector=[0.0, -9.81, 0.0]))
        for p in pts:
            at[name, p] = mbs.AddMarker(ii.MarkerBodyPosition(
                bodyNumber=body, localPosition=list(np.array(POINTS[p]) - com) + [0.0]))
        if name == "crank":
            mbs.AddLoad(ii.LoadTorqueVector(
                markerNumber=mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body)),
                loadVector=[0.0, 0.0, TORQUE]))
            fixed = mbs.AddMarker(ii.MarkerNodeCoordinate(
                nodeNumber=mbs.AddNode(ii.NodePointGround()), coordinate=0))
            turn = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nd, coordinate=2))
            mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(
                markerNumbers=[fixed, turn], stiffness=0.0, damping=DAMPING,
                visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False)))
    for a, b in ((pin["A"], at["crank", "A"]), (at["crank", "B"], at["coupler", "B"]),
                 (at["coupler", "C"], at["rocker", "C"]), (pin["D"], at["rocker", "D"])):
        mbs.AddObject(ii.ObjectJointRevolute2D(markerNumbers=[a, b],
                                               visualization=ii.VObjectJointRevolute2D(
                                                   show=False)))
    mbs.AddObject(ii.ObjectConnectorSpringDamper(
        markerNumbers=[pin["S"], at["coupler", "C"]], stiffness=SPRING["k"], damping=0.0,
        referenceLength=SPRING["length"],
        visualization=ii.VObjectConnectorSpringDamper(show=False)))
    mbs.Assemble()
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = tt
    ti.numberOfSteps = int(steps)
    ti.verboseMode = 0
    ti.generalizedAlpha.spectralRadius = 1.0       # no numerical damping
    # a step count too small fails at once: Exudyn's step reduction would crawl for
    # minutes into the motion (the ladder's next rung is the answer)
    ti.adaptiveStep = False
    s.solution.file.write = False
    s.solution.sensors.writePeriod = tt
    s.show.computationTime = False
    s.show.statistics = False
    s.parallel.numberOfThreads = 1
    try:
        exu.SolveDynamic(mbs, s, solverType=exu.DynamicSolverType.GeneralizedAlpha)
    except exu.SolverError:        # too few steps: Newton fails (a ladder's rung, no result)
        return float("nan"), time.perf_counter() - w0, time.process_time() - c0
    phi = float(np.ravel(mbs.GetNodeOutput(nodes["crank"], exu.OutputVariableType.Rotation))[-1])
    return CRANK0 + phi, time.perf_counter() - w0, time.process_time() - c0


# -- Andrews' squeezing mechanism ----------------------------------------------------------
#: examples/andrews-squeezer.toml: the test set's problem "andrews" (Mazzia et al.)
ANDREWS = Path(__file__).resolve().parent.parent / "examples" / "andrews-squeezer.toml"
ANDREWS_TT = 0.03
#: the test set's reference solution at t = 0.03 s (PSIDE at rtol = atol = 1e-14):
#: beta, Theta, gamma, Phi, delta, Omega, epsilon
ANDREWS_REF = np.array([0.1581077119629904e+2, -0.1575637105984298e+2, 0.4082224013073101e-1,
                        -0.5347301163226948e+0, 0.5244099658805304e+0, 0.5347301163226948e+0,
                        0.1048080741042263e+1])


def andrews_angles(q):
    """The test set's seven angles from the mechanism file's coordinates (the directions
    of crank O->F, rod F->E, plate B->E, rod4 D->E, plate5 A->D, rod6 H->E, plate7 A->H):
    F = O + rr e(beta), E = F - d e(beta + Theta), E = B + ss e(gamma - pi/2),
    E = D + e e(Phi + delta - pi/2), D = A + zt e(delta), E = H + zf e(Omega + epsilon),
    H = A + u e(epsilon - pi/2), with e(a) = (cos a, sin a).  ``q``: (..., 7)."""
    q = np.asarray(q, dtype=float)
    beta, rod, plate, rod4, delta, rod6, plate7 = np.moveaxis(q, -1, 0)
    eps = plate7 + np.pi / 2
    return np.stack([beta, rod - np.pi - beta, plate + np.pi / 2, rod4 + np.pi / 2 - delta,
                     delta, rod6 - eps, eps], axis=-1)


def andrews_model(dt=ANDREWS_TT):
    """The loaded DAMES model of Andrews' mechanism, output every ``dt`` (one row at the
    end by default: the rows are full evaluations and structure solves, not the work)."""
    from dames_core import api
    model = api.load(ANDREWS)
    model.char.dt = dt
    return model


def andrews_simulate(model, tol, **options):
    """(largest error of the seven angles at 0.03 s against ANDREWS_REF, wall s, CPU s,
    evaluations) of ``api.run`` at rtol = atol = ``tol``."""
    from dames_core import api
    w0, c0 = time.perf_counter(), time.process_time()
    res = api.run(model, rtol=tol, atol=tol, **options)
    w, c = time.perf_counter() - w0, time.process_time() - c0
    err = float(np.abs(andrews_angles(res.q[-1]) - ANDREWS_REF).max())
    return err, w, c, int(res.info["evaluations"])


LOOP_LIMIT = 1e-6          # rad, the crank angle at the end


def case_11(cfg):
    """Closed-loop forward dynamics at equal accuracy (issue 21): the
    four-bar under gravity, a spring and a crank motor law, DAMES (DOP853, rtol = atol on a
    ladder) against Exudyn (generalized-alpha, steps on a ladder); each the loosest setting
    within LOOP_LIMIT of the reference, timed (wall; ``per``: CPU s and, for DAMES, the
    cost per evaluation).  At most 3 repeats: a DAMES run is seconds."""
    from .cases import TOLERANCES, row, tune     # (cases imports this module)
    from . import peer_exudyn
    tt = 1.0 if cfg.smoke else TT
    repeats = 1 if cfg.smoke else min(cfg.repeats, 3)
    model = dames_model(tt)
    ref = dames_simulate(model, 1e-11 if not cfg.smoke else 1e-10)[0]
    codes = {"DAMES": (lambda tol: dames_simulate(model, tol),
                       TOLERANCES[:9], lambda tol: f"DOP853 rtol=atol={tol:g}")}
    if peer_exudyn.available():
        codes["Exudyn gen-alpha"] = (lambda k: exudyn_simulate(k, tt),
                                     [500, 1000, 2000, 4000, 8000, 16000],
                                     lambda k: f"{k} steps")
    out = []
    for code, (run, ladder, label) in codes.items():
        # (a failed rung, NaN, is no match: abs(nan - ref) <= limit is False)
        setting, err = tune(run, lambda r: abs(r[0] - ref), LOOP_LIMIT, ladder)
        if setting is None:
            out.append(row(11, "four-bar, gravity, spring, motor law", f"{tt:g} s", code,
                           dict(min=math.nan, median=math.nan), accuracy=err,
                           setting=f"none within {LOOP_LIMIT:g}"))
            continue
        runs = [run(setting) for _ in range(repeats)]
        walls, cpus = [r[1] for r in runs], [r[2] for r in runs]
        evals = runs[0][3] if len(runs[0]) > 3 else None
        per = "s CPU" + (f", {evals} evaluations, {1e3 * float(np.median(cpus)) / evals:.3g} "
                         "ms CPU each" if evals else "")
        out.append(row(11, "four-bar, gravity, spring, motor law", f"{tt:g} s", code,
                       dict(min=min(walls), median=float(np.median(walls))), per=per,
                       per_value=float(np.median(cpus)), accuracy=err,
                       accuracy_what="crank angle at the end, rad", setting=label(setting)))
    times = {r["code"]: r["median_s"] for r in out}
    if "DAMES" in times and "Exudyn gen-alpha" in times:
        out[0]["ratios"] = {"Exudyn gen-alpha": times["DAMES"] / times["Exudyn gen-alpha"]}
        out[0]["target"] = "<= Exudyn"
        out[0]["met"] = bool(times["DAMES"] <= times["Exudyn gen-alpha"])
    return out
