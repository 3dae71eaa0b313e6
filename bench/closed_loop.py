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

Two more rows, each model one description (a mechanism file's tables) that the DAMES
file is written from (``mechanism.write.to_toml``) and Exudyn's model is built from
(:func:`exudyn_mechanism`):

* the slider-crank with a spring-damper (:func:`slider_crank_data`), 1 s (Exudyn's
  generalized-alpha fails between 1.0 and 1.5 s at 8,000 steps a second: the row stops
  at 1 s); its crank angle at the end against DAMES at 1e-11;
* Andrews' squeezing mechanism (examples/andrews-squeezer.toml) to 0.03 s: the largest
  error of the seven angles against the IVP test set's reference solution.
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


def fourbar_data(tt=TT, dt=0.05) -> dict:
    """The four-bar's mechanism description (a mechanism file's tables; output every
    ``dt``): what the DAMES file is written from and Exudyn's model is built from."""
    return dict(
        title="four-bar under gravity, a motor law on the crank and a spring", gravity=9.81,
        analysis=dict(kind="forward", dt=dt, duration=tt), points=POINTS,
        ground=dict(pins=["A", "D", "S"]),
        links={n: dict(points=list(p), mass=m, inertia=J) for n, (p, m, J) in LINKS.items()},
        springs=[dict(between=list(SPRING["between"]), k=SPRING["k"],
                      length=SPRING["length"])],
        drivers=[{"from": "A", "to": "B", "torque": f"{TORQUE} - {DAMPING}*omega(crank)"}])


def fourbar_toml(tt=TT, dt=0.05) -> str:
    """The DAMES mechanism file of the four-bar (output every ``dt``)."""
    from dames_core.mechanism.write import to_toml
    return to_toml(fourbar_data(tt, dt))


def load_toml(text, name):
    """The loaded DAMES model of a mechanism file's text."""
    from dames_core import api
    with tempfile.TemporaryDirectory(prefix="dames-bench-11-") as d:
        path = Path(d) / name
        path.write_text(text)
        return api.load(path)


def dames_model(tt=TT):
    """The loaded DAMES model of the four-bar."""
    return load_toml(fourbar_toml(tt), "fourbar-forward.toml")


def dames_simulate(model, tol):
    """(crank angle at the end, wall s, CPU s, evaluations) of ``api.run`` at rtol = atol
    = ``tol``."""
    from dames_core import api
    w0, c0 = time.perf_counter(), time.process_time()
    res = api.run(model, rtol=tol, atol=tol)
    w, c = time.perf_counter() - w0, time.process_time() - c0
    return float(res.q[-1, 0]), w, c, int(res.info["evaluations"])


def exudyn_mechanism(points, pins, links, springs, torque, tt, steps, gravity=9.81,
                     sliders=()):
    """(each link's direction at ``tt`` (name -> rad, NaN where its Newton fails), wall s of
    build + solve, CPU s) of a mechanism in Exudyn's redundant coordinates: one
    ObjectRigidBody2D a link at its centre of mass (``com``, else its points' centroid),
    ObjectJointRevolute2D where links share a point or a link meets a ground pin,
    ObjectConnectorSpringDamper per spring, and ``torque = (link, T0, damping)``: a
    LoadTorqueVector T0 plus an ObjectConnectorCoordinateSpringDamper (the damping on the
    link's rotation); implicit generalized-alpha (no numerical damping) at ``steps``
    fixed steps (its explicit solvers take no constraints), ``gravity`` along -y.  The arguments read as a
    mechanism file's tables (points name -> [x, y], ground pins, links name -> {points,
    mass, inertia, com}, springs [{between, k, c, length}], sliders [{point, mass}]:
    a slider on a horizontal ground slot, its block an ObjectRigidBody2D pinned to the
    links there and held on the slot, its rotation too, by ObjectJointPrismatic2D)."""
    import exudyn as exu
    import exudyn.itemInterface as ii
    w0, c0 = time.perf_counter(), time.process_time()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    ground = mbs.AddObject(ii.ObjectGround(referencePosition=[0.0, 0.0, 0.0]))
    at_ground = {k: mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground,
                                                        localPosition=list(points[k]) + [0.0]))
                 for k in pins}
    at, nodes, start = {}, {}, {}
    for name, link in links.items():
        pts = link["points"]
        com = np.array(link.get("com") or np.mean([points[p] for p in pts], axis=0), float)
        a, b = (np.array(points[p], float) for p in pts[:2])
        start[name] = float(np.arctan2(*(b - a)[::-1]))
        nd = mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=[com[0], com[1], 0.0],
                                            initialVelocities=[0.0, 0.0, 0.0]))
        body = mbs.AddObject(ii.ObjectRigidBody2D(
            nodeNumber=nd, mass=link.get("mass", 0.0), inertia=link.get("inertia", 0.0),
            visualization=ii.VObjectRigidBody2D(show=False)))
        nodes[name] = nd
        if gravity:
            mbs.AddLoad(ii.LoadMassProportional(
                markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body)),
                loadVector=[0.0, -gravity, 0.0]))
        for p in pts:
            at[name, p] = mbs.AddMarker(ii.MarkerBodyPosition(
                bodyNumber=body, localPosition=list(np.array(points[p]) - com) + [0.0]))
        if torque and name == torque[0]:
            mbs.AddLoad(ii.LoadTorqueVector(
                markerNumber=mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body)),
                loadVector=[0.0, 0.0, torque[1]]))
            if torque[2]:
                fixed = mbs.AddMarker(ii.MarkerNodeCoordinate(
                    nodeNumber=mbs.AddNode(ii.NodePointGround()), coordinate=0))
                turn = mbs.AddMarker(ii.MarkerNodeCoordinate(nodeNumber=nd, coordinate=2))
                mbs.AddObject(ii.ObjectConnectorCoordinateSpringDamper(
                    markerNumbers=[fixed, turn], stiffness=0.0, damping=torque[2],
                    visualization=ii.VObjectConnectorCoordinateSpringDamper(show=False)))
    block = {}
    for slider in sliders:
        p = slider["point"]
        nd = mbs.AddNode(ii.NodeRigidBody2D(referenceCoordinates=list(points[p]) + [0.0],
                                            initialVelocities=[0.0, 0.0, 0.0]))
        # (its rotation held by the slot: the inertia does nothing)
        body = mbs.AddObject(ii.ObjectRigidBody2D(nodeNumber=nd, mass=slider.get("mass", 0.0),
                                                  inertia=1e-4,
                                                  visualization=ii.VObjectRigidBody2D(
                                                      show=False)))
        if gravity:
            mbs.AddLoad(ii.LoadMassProportional(
                markerNumber=mbs.AddMarker(ii.MarkerBodyMass(bodyNumber=body)),
                loadVector=[0.0, -gravity, 0.0]))
        block[p] = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=body,
                                                       localPosition=[0.0, 0.0, 0.0]))
        slot = mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=ground,
                                                localPosition=list(points[p]) + [0.0]))
        mbs.AddObject(ii.ObjectJointPrismatic2D(
            markerNumbers=[slot, mbs.AddMarker(ii.MarkerBodyRigid(bodyNumber=body))],
            axisMarker0=[1.0, 0.0, 0.0], normalMarker1=[0.0, 1.0, 0.0],
            constrainRotation=True, visualization=ii.VObjectJointPrismatic2D(show=False)))
    # the pins: each link through a point to the first link there (or to the ground, or
    # the slider block there)
    for p in points:
        through = [n for n, link in links.items() if p in link["points"]]
        held = p in pins or p in block
        first = (at_ground[p] if p in pins else block[p] if p in block else
                 at[through[0], p] if through else None)
        for n in (through if held else through[1:]):
            mbs.AddObject(ii.ObjectJointRevolute2D(
                markerNumbers=[first, at[n, p]],
                visualization=ii.VObjectJointRevolute2D(show=False)))
    for spring in springs:
        ends = [at_ground[p] if p in pins else block[p] if p in block else
                at[next(n for n, link in links.items() if p in link["points"]), p]
                for p in spring["between"]]
        mbs.AddObject(ii.ObjectConnectorSpringDamper(
            markerNumbers=ends, stiffness=spring["k"], damping=spring.get("c", 0.0),
            referenceLength=spring["length"],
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
        return ({n: float("nan") for n in links}, time.perf_counter() - w0,
                time.process_time() - c0)
    out = {n: start[n] + float(np.ravel(mbs.GetNodeOutput(
        nd, exu.OutputVariableType.Rotation))[-1]) for n, nd in nodes.items()}
    return out, time.perf_counter() - w0, time.process_time() - c0


def exudyn_simulate(steps, tt=TT):
    """(crank angle at tt, wall s of build + solve, CPU s) of Exudyn's redundant-coordinate
    four-bar at ``steps`` generalized-alpha steps (the angle NaN where its Newton fails)."""
    links = {n: dict(points=list(p), mass=m, inertia=J) for n, (p, m, J) in LINKS.items()}
    spring = dict(between=list(SPRING["between"]), k=SPRING["k"], length=SPRING["length"])
    angles, w, c = exudyn_mechanism(POINTS, ("A", "D", "S"), links, [spring],
                                    ("crank", TORQUE, DAMPING), tt, steps)
    return angles["crank"], w, c


# -- the slider-crank with a spring-damper ------------------------------------------------
SC_TT = 1.0
SC_TORQUE, SC_DAMPING = 1.0, 0.05      # the crank's motor law, N m and N m s
SC_SLIDER_MASS = 0.8


def slider_crank_data(tt=SC_TT, dt=0.05) -> dict:
    """A slider-crank under gravity: the crank A-B (0.10 m, drawn at 0.5 rad; 0.5 kg,
    5e-4 kg m^2) and the rod B-C (0.30 m; 1.0 kg, 7.5e-3 kg m^2) at their midpoints, the
    slider C (0.8 kg) on a horizontal ground slot 0.02 m above A, a spring-damper (200
    N/m, 2 N s/m, free length 0.15 m) from the ground anchor S to C, the crank's motor
    law 1.0 - 0.05 omega (N m); from rest."""
    return dict(
        title="slider-crank under gravity, a motor law and a spring-damper", gravity=9.81,
        analysis=dict(kind="forward", dt=dt, duration=tt),
        points=dict(A=[0.0, 0.0], B=[0.08775825618903728, 0.0479425538604203],
                    C=[0.3864541110041945, 0.02], S=[0.25, 0.2]),
        ground=dict(pins=["A", "S"]),
        links=dict(crank=dict(points=["A", "B"], mass=0.5, inertia=5e-4),
                   rod=dict(points=["B", "C"], mass=1.0, inertia=7.5e-3)),
        sliders=[dict(point="C", on="ground", angle=0.0, mass=SC_SLIDER_MASS)],
        springs=[dict(between=["S", "C"], k=200.0, c=2.0, length=0.15)],
        drivers=[{"from": "A", "to": "B",
                  "torque": f"{SC_TORQUE} - {SC_DAMPING}*omega(crank)"}])


def slider_crank_model(tt=SC_TT):
    """The loaded DAMES model of the slider-crank."""
    from dames_core.mechanism.write import to_toml
    return load_toml(to_toml(slider_crank_data(tt)), "slider-crank-forward.toml")


def slider_crank_exudyn(steps, tt=SC_TT):
    """(crank angle at tt, wall s, CPU s) of the slider-crank in Exudyn."""
    d = slider_crank_data(tt)
    angles, w, c = exudyn_mechanism(d["points"], d["ground"]["pins"], d["links"],
                                    d["springs"], ("crank", SC_TORQUE, SC_DAMPING), tt,
                                    steps, sliders=d["sliders"])
    return angles["crank"], w, c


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
    evaluations) of ``api.run`` at rtol = atol = ``tol``; the error NaN when the run fails
    (at a loose tolerance the steps leave Newton's reach: a ladder's rung, no result)."""
    from dames_core import api
    from dames_core.errors import AnalysisFailure
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        res = api.run(model, rtol=tol, atol=tol, **options)
    except AnalysisFailure:
        return math.nan, time.perf_counter() - w0, time.process_time() - c0, 0
    w, c = time.perf_counter() - w0, time.process_time() - c0
    err = float(np.abs(andrews_angles(res.q[-1]) - ANDREWS_REF).max())
    return err, w, c, int(res.info["evaluations"])


def andrews_exudyn(steps):
    """(largest error of the seven angles at 0.03 s, wall s, CPU s) of the mechanism file
    in Exudyn (exudyn_mechanism, no gravity, the torque 0.033 N m on the crank)."""
    import tomllib
    with open(ANDREWS, "rb") as f:
        data = tomllib.load(f)
    torque = float(data["drivers"][0]["torque"])
    angles, w, c = exudyn_mechanism(data["points"], data["ground"]["pins"], data["links"],
                                    data["springs"], ("crank", torque, 0.0), ANDREWS_TT,
                                    steps, gravity=0.0)
    err = float(np.abs(andrews_angles([angles[n] for n in data["links"]]) - ANDREWS_REF).max())
    return err, w, c


LOOP_LIMIT = 1e-6          # rad, the crank angle at the end


def _problems(cfg):
    """Case 11's rows: (name, size, DAMES run(tol), Exudyn run(steps) or None, Exudyn's
    ladder, what the accuracy is); each run returns (error, wall s, CPU s[, evaluations])."""
    from . import peer_exudyn
    exudyn = peer_exudyn.available()
    tt = 1.0 if cfg.smoke else TT
    model = dames_model(tt)
    ref = dames_simulate(model, 1e-11 if not cfg.smoke else 1e-10)[0]

    def fourbar(tol):
        angle, *rest = dames_simulate(model, tol)
        return (abs(angle - ref), *rest)

    def fourbar_exudyn(steps):
        angle, *rest = exudyn_simulate(steps, tt)
        return (abs(angle - ref), *rest)
    sc_tt = 0.3 if cfg.smoke else SC_TT
    slider = slider_crank_model(sc_tt)
    sc_ref = dames_simulate(slider, 1e-11 if not cfg.smoke else 1e-10)[0]

    def slider_crank(tol):
        angle, *rest = dames_simulate(slider, tol)
        return (abs(angle - sc_ref), *rest)

    def slider_crank_peer(steps):
        angle, *rest = slider_crank_exudyn(steps, sc_tt)
        return (abs(angle - sc_ref), *rest)
    andrews = andrews_model()
    return [("four-bar, gravity, spring, motor law", f"{tt:g} s", fourbar,
             fourbar_exudyn if exudyn else None, [500, 1000, 2000, 4000, 8000, 16000],
             "crank angle at the end, rad"),
            ("slider-crank, gravity, spring-damper, motor law", f"{sc_tt:g} s", slider_crank,
             slider_crank_peer if exudyn else None, [2000, 4000, 8000, 16000, 32000],
             "crank angle at the end, rad"),
            ("Andrews' squeezing mechanism", f"{ANDREWS_TT:g} s",
             lambda tol: andrews_simulate(andrews, tol),
             andrews_exudyn if exudyn else None, [2000, 4000, 8000, 16000, 24000, 32000],
             "largest of the 7 angles at 0.03 s against the test set's reference, rad")]


def case_11(cfg):
    """Closed-loop forward dynamics at equal accuracy (issue 21): the four-bar under
    gravity, a spring and a crank motor law, the slider-crank with a spring-damper, and
    Andrews' squeezing mechanism; DAMES
    (DOP853, rtol = atol on a ladder) against Exudyn (generalized-alpha, steps on a
    ladder); each the loosest setting within LOOP_LIMIT of the reference (the four-bar's
    and the slider-crank's: DAMES at 1e-11; Andrews': the test set's), timed (wall; ``per``: CPU s and, for
    DAMES, the cost per evaluation).  At most 3 repeats: a DAMES run is seconds."""
    from .cases import TOLERANCES, row, tune     # (cases imports this module)
    repeats = 1 if cfg.smoke else min(cfg.repeats, 3)
    out = []
    for name, size, dames, exudyn, steps, what in _problems(cfg):
        codes = {"DAMES": (dames, TOLERANCES[:13], lambda tol: f"DOP853 rtol=atol={tol:g}")}
        if exudyn is not None:
            codes["Exudyn gen-alpha"] = (exudyn, steps, lambda k: f"{k} steps")
        rows = []
        for code, (run, ladder, label) in codes.items():
            # (a failed rung, NaN, is no match: nan <= limit is False)
            setting, err = tune(run, lambda r: r[0], LOOP_LIMIT, ladder)
            if setting is None:
                rows.append(row(11, name, size, code, dict(min=math.nan, median=math.nan),
                                accuracy=err, setting=f"none within {LOOP_LIMIT:g}"))
                continue
            runs = [run(setting) for _ in range(repeats)]
            walls, cpus = [r[1] for r in runs], [r[2] for r in runs]
            evals = runs[0][3] if len(runs[0]) > 3 else None
            per = "s CPU" + (f", {evals} evaluations, "
                             f"{1e3 * float(np.median(cpus)) / evals:.3g} ms CPU each"
                             if evals else "")
            rows.append(row(11, name, size, code,
                            dict(min=min(walls), median=float(np.median(walls))), per=per,
                            per_value=float(np.median(cpus)), accuracy=float(np.median(
                                [r[0] for r in runs])), accuracy_what=what,
                            setting=label(setting)))
        # CPU time is the fair figure on a shared machine
        cpu = {r["code"]: r["per_value"] for r in rows}
        if cpu.get("DAMES") and cpu.get("Exudyn gen-alpha"):
            rows[0]["ratios"] = {"Exudyn gen-alpha (CPU)": cpu["DAMES"] / cpu["Exudyn gen-alpha"]}
            rows[0]["target"] = "<= Exudyn"
            rows[0]["met"] = bool(cpu["DAMES"] <= cpu["Exudyn gen-alpha"])
        out += rows
    return out
