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
    # every elastic element end: its joint's row, its x' and y' columns of X (the extra
    # zero column when held or primary) and its axis angle gamma
    elastic = np.flatnonzero(~np.asarray(geom.virtual, bool))
    els = [model.elements[i] for i in elastic.tolist()]
    N = np.array([e.N for e in els], dtype=np.int64).reshape(-1, 6)
    jrow = {jn: i for i, jn in enumerate(results.joint_numbers)}
    joints = np.array([[jrow.get(int(e.nii), -1), jrow.get(int(e.nti), -1)] for e in els],
                      dtype=np.int64).reshape(-1, 2)
    zero = X.shape[1]
    lookup = np.full(int(N.max(initial=0)) + 1, zero, dtype=np.int64)
    lookup[np.array(freedoms, dtype=np.int64)] = np.arange(len(freedoms))
    cx = lookup[np.stack([N[:, 1], N[:, 4]], axis=1)]     # (ne, 2): x' column per end
    cy = lookup[np.stack([N[:, 2], N[:, 5]], axis=1)]
    q = results.q[rows]
    gi, gt = geom.freedom_angles(q)                       # (K, nel) each
    g = np.stack([gi[:, elastic], gt[:, elastic]], axis=2)  # (K, ne, 2)
    Xz = np.concatenate([X[rows], np.zeros((int(rows.sum()), 1))], axis=1)
    ux, uy = Xz[:, cx], Xz[:, cy]                         # (K, ne, 2)
    c, s = np.cos(g), np.sin(g)
    dx, dy = ux * c - uy * s, ux * s + uy * c
    keep = joints.ravel() >= 0
    at = joints.ravel()[keep]
    K = q.shape[0]
    sums = np.zeros((K, nj, 2))
    for k, d in enumerate((dx, dy)):
        np.add.at(sums[:, :, k], (slice(None), at), d.reshape(K, -1)[:, keep])
    count = np.bincount(at, minlength=nj)
    reached = count > 0
    sums[:, reached] /= count[reached, None]
    sums[:, ~reached] = np.nan
    out[rows] = sums
    return out
