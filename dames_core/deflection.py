"""Joint deflections in global axes (docs/theory.md, "Joint deflections in global axes").

Each elastic element end moves by u = X_x' c(gamma) + X_y' c(gamma + 90 deg), its
freedoms' values (0 when held or primary); a joint takes the mean over the element
ends that meet there (their shared translations agree).
"""
from __future__ import annotations

import numpy as np


def joint_deflection(results, assembly) -> np.ndarray:
    """(n, nj, 2): the elastic translation of every joint of ``results`` in global x and
    y, NaN at the steps (or in the analyses) without a structure, and at joints that no
    elastic element reaches."""
    n, nj = results.n, results.joint_pos.shape[1]
    out = np.full((n, nj, 2), np.nan)
    X = results.X
    rows = np.isfinite(X).all(axis=1) if X.shape[1] else np.zeros(n, bool)
    if X.shape[1] == 0 or not rows.any():
        return out
    model, geom = assembly.model, assembly.geometry
    labels = results.extra_labels.get("X")     # the freedom of each column, when labelled
    freedoms = ([int(n) for n in labels] if labels is not None and len(labels) == X.shape[1]
                else list(assembly.roles.active))
    column = {f: i for i, f in enumerate(freedoms)}
    q = results.q[rows]
    gi, gt = geom.freedom_angles(q)                        # (K, nel) each
    Xz = np.concatenate([X[rows], np.zeros((int(rows.sum()), 1))], axis=1)   # col -1: held
    zero = Xz.shape[1] - 1
    jindex = {jn: i for i, jn in enumerate(results.joint_numbers)}
    sums = np.zeros((int(rows.sum()), nj, 2))
    count = np.zeros(nj)
    for ei, e in enumerate(model.elements):
        if e.is_virtual:
            continue
        for jn, nx, ny, g in ((e.nii, e.N[1], e.N[2], gi[:, ei]),
                              (e.nti, e.N[4], e.N[5], gt[:, ei])):
            j = jindex.get(int(jn))
            if j is None:
                continue
            ux = Xz[:, column.get(int(nx), zero)]
            uy = Xz[:, column.get(int(ny), zero)]
            sums[:, j, 0] += ux * np.cos(g) - uy * np.sin(g)
            sums[:, j, 1] += ux * np.sin(g) + uy * np.cos(g)
            count[j] += 1
    reached = count > 0
    sums[:, reached] /= count[reached, None]
    sums[:, ~reached] = np.nan
    out[rows] = sums
    return out
