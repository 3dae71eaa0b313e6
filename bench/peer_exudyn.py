"""Exudyn models of the pendulum chain (case 2) and the A01 pendulum (case 3).

Two formulations, visualization and file output off, one thread:

* ``tree``: ObjectKinematicTree, one RevoluteZ joint per link (minimal coordinates,
  relative angles), explicit Runge-Kutta: adaptive DOPRI5 (``tol``) or RK67 at a
  fixed number of steps (``tol=None``, ``steps``);
* ``points``: redundant coordinates, one MassPoint2D per link end held by
  ObjectConnectorDistance, implicit generalized-alpha at a fixed step.
"""
from __future__ import annotations

import numpy as np

from .chain import G, LENGTH, MASS, PHI0


def available() -> bool:
    try:
        import exudyn  # noqa: F401
    except ImportError:
        return False
    return True


def _settings(exu, tt, *, solver, tol=None, steps=None):
    s = exu.SimulationSettings()
    ti = s.timeIntegration
    ti.endTime = tt
    ti.verboseMode = 0
    s.solution.file.write = False
    s.solution.sensors.writePeriod = tt
    s.show.computationTime = False
    s.show.statistics = False
    s.parallel.numberOfThreads = 1
    if solver == "generalizedAlpha":
        ti.numberOfSteps = int(steps)
        ti.generalizedAlpha.spectralRadius = 1.0    # no numerical damping
        ti.newton.relativeTolerance = 1e-12
        ti.newton.absoluteTolerance = 1e-12
    else:
        ti.solverType = getattr(exu.DynamicSolverType, solver)
        ti.automaticStepSize = tol is not None   # RK67 has no error estimate: fixed steps
        ti.numberOfSteps = 100 if steps is None else int(steps)   # or initial step guess
        if tol is not None:
            ti.relativeTolerance = tol
            ti.absoluteTolerance = tol
    return s


def _tree(exu, mbs, n, phi0):
    import exudyn.itemInterface as ii
    rel = np.zeros(n)
    rel[0] = phi0       # the tree's coordinates are relative angles
    node = mbs.AddNode(ii.NodeGenericODE2(numberOfODE2Coordinates=n,
                                          referenceCoordinates=[0.0] * n,
                                          initialCoordinates=list(rel),
                                          initialCoordinates_t=[0.0] * n))
    offsets = [[0.0, 0.0, 0.0]] + [[LENGTH, 0.0, 0.0]] * (n - 1)
    mbs.AddObject(ii.ObjectKinematicTree(
        nodeNumber=node, gravity=[0.0, -G, 0.0], jointTypes=[exu.JointType.RevoluteZ] * n,
        linkParents=list(range(-1, n - 1)),
        jointTransformations=exu.Matrix3DList([np.eye(3)] * n),
        jointOffsets=exu.Vector3DList(offsets),
        linkInertiasCOM=exu.Matrix3DList([np.zeros((3, 3))] * n),
        linkCOMs=exu.Vector3DList([[LENGTH, 0.0, 0.0]] * n), linkMasses=[MASS] * n,
        visualization=ii.VObjectKinematicTree(show=False)))
    return lambda: np.cumsum(mbs.systemData.GetODE2Coordinates())


def _points(exu, mbs, n, phi0):
    import exudyn.itemInterface as ii
    ground = mbs.AddObject(ii.ObjectGround(referencePosition=[0, 0, 0]))
    prev = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=ground, localPosition=[0, 0, 0]))
    nodes = []
    for i in range(1, n + 1):
        x, y = i * LENGTH * np.cos(phi0), i * LENGTH * np.sin(phi0)
        nd = mbs.AddNode(ii.NodePoint2D(referenceCoordinates=[x, y],
                                        initialCoordinates=[0.0, 0.0],
                                        initialVelocities=[0.0, 0.0]))
        body = mbs.AddObject(ii.ObjectMassPoint2D(mass=MASS, nodeNumber=nd,
                                                  visualization=ii.VMassPoint2D(show=False)))
        m = mbs.AddMarker(ii.MarkerBodyPosition(bodyNumber=body, localPosition=[0, 0, 0]))
        mbs.AddLoad(ii.Force(markerNumber=m, loadVector=[0.0, -G * MASS, 0.0]))
        mbs.AddObject(ii.ObjectConnectorDistance(markerNumbers=[prev, m], distance=LENGTH,
                                                 visualization=ii.VObjectConnectorDistance(
                                                     show=False)))
        prev = m
        nodes.append(nd)

    def angles():
        p = np.array([mbs.GetNodeOutput(nd, exu.OutputVariableType.Position)[:2]
                      for nd in nodes])
        d = np.diff(np.vstack([[0.0, 0.0], p]), axis=0)
        return np.arctan2(d[:, 1], d[:, 0])
    return angles


def simulate(n, tt, *, form="tree", solver="DOPRI5", tol=1e-8, steps=None, phi0=PHI0,
             record=None):
    """Build, assemble and solve: (angles at tt, build s, solve s, recorded or None).

    ``record`` (tree only): a period at which a sensor stores the tree's coordinates
    in memory; the fourth item is then their (rows, 1 + n) array, time first (the
    sensor writes at the first step past each period: compare at the times it gives).
    """
    import time
    import exudyn as exu
    t0 = time.perf_counter()
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    angles = (_tree if form == "tree" else _points)(exu, mbs, n, phi0)
    sensor = None
    if record:
        import exudyn.itemInterface as ii
        sensor = mbs.AddSensor(ii.SensorNode(nodeNumber=0, storeInternal=True,
                                             writeToFile=False,
                                             outputVariableType=exu.OutputVariableType.Coordinates))
    mbs.Assemble()
    s = _settings(exu, tt, solver=solver, tol=tol, steps=steps)
    if record:
        s.solution.sensors.writePeriod = record
    t1 = time.perf_counter()
    exu.SolveDynamic(mbs, s, solverType=(exu.DynamicSolverType.GeneralizedAlpha
                                         if solver == "generalizedAlpha"
                                         else getattr(exu.DynamicSolverType, solver)))
    t2 = time.perf_counter()
    recorded = mbs.GetSensorStoredData(sensor) if record else None
    return angles(), t1 - t0, t2 - t1, recorded
