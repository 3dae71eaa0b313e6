"""Case 12: the sketch editor's move mode on a generated mechanism of about 20 links.

:func:`ladder` draws a chain of crank-rocker four-bars (the issue's "20-link
mechanism"): a crank turns about ground pin X0; each stage's coupler carries the motion
to the next rocker, a ternary plate about its own ground pin whose short arm is the
next stage's crank.  Every stage is a Grashof crank-rocker (crank 1, coupler 3.5,
rocker 2.5, ground 3), so it assembles for any angle of its input arm: the whole chain
moves for a full turn of the crank and has one degree of freedom (1 + 2 n links).

:func:`time_frames` times what one drag frame does: one ``Poser.move`` by a small step
(and the status line, which the sketch recomputes after each editing gesture).
"""
from __future__ import annotations

import math

CRANK, COUPLER, ROCKER, GROUND = 1.0, 3.5, 2.5, 3.0
#: the angle of a rocker's short arm (the next stage's crank) from its long arm
ARM_OFFSET = -2.0


def _meet(p, r1, q, r2):
    """The upper (left of p -> q) intersection of circle (p, r1) and circle (q, r2)."""
    dx, dy = q[0] - p[0], q[1] - p[1]
    d = math.hypot(dx, dy)
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h = math.sqrt(r1 * r1 - a * a)
    mx, my = p[0] + a * dx / d, p[1] + a * dy / d
    return (mx - h * dy / d, my + h * dx / d)


def ladder(n_links: int = 20, crank_angle: float = 0.5) -> dict:
    """A mechanism description (plain data) of about ``n_links`` links (1 + 2 n, n
    stages: the next odd number), driven by the crank's angle."""
    stages = max(1, (n_links - 1 + 1) // 2)
    points = {"X0": [0.0, 0.0]}
    links = {}
    phi = crank_angle
    u = (CRANK * math.cos(phi), CRANK * math.sin(phi))
    points["U0"] = list(u)
    links["crank"] = {"points": ["X0", "U0"]}
    pins = ["X0"]
    for k in range(1, stages + 1):
        x = (GROUND * k, 0.0)
        points[f"X{k}"] = list(x)
        pins.append(f"X{k}")
        t = _meet(u, COUPLER, x, ROCKER)
        points[f"T{k}"] = list(t)
        links[f"coupler{k}"] = {"points": [f"U{k - 1}", f"T{k}"]}
        psi = math.atan2(t[1] - x[1], t[0] - x[0])
        if k < stages:
            u = (x[0] + CRANK * math.cos(psi + ARM_OFFSET),
                 x[1] + CRANK * math.sin(psi + ARM_OFFSET))
            points[f"U{k}"] = list(u)
            links[f"rocker{k}"] = {"points": [f"X{k}", f"T{k}", f"U{k}"]}
        else:
            links[f"rocker{k}"] = {"points": [f"X{k}", f"T{k}"]}
    return {"title": f"a ladder of {stages} crank-rocker four-bars ({len(links)} links)",
            "analysis": {"kind": "kinematic", "dt": 0.01, "duration": 1.0},
            "points": points, "ground": {"pins": pins}, "links": links,
            "drivers": [{"from": "X0", "to": "U0",
                         "angle": f"{crank_angle!r} + 2*pi*tm"}]}


def time_frames(n_links: int, repeats: int, frames: int = 360, step_deg: float = 1.0):
    """{'links', 'move_ms' (min and median over repeats of the mean ms per frame of
    ``frames`` moves by ``step_deg``), 'status_ms', 'poser_ms' (building the Poser),
    'ok'}."""
    import time

    from dames_core.mechanism.pose import Poser
    from dames_core.mechanism.status import status

    data = ladder(n_links)
    per_frame, build, stat = [], [], []
    ok = True
    for _ in range(repeats):
        t0 = time.perf_counter()
        poser = Poser(data)
        build.append(time.perf_counter() - t0)
        v0 = poser.drivers[0].value
        t0 = time.perf_counter()
        for i in range(1, frames + 1):
            pose = poser.move(0, v0 + math.radians(step_deg) * i)
            ok = ok and pose.ok
        per_frame.append((time.perf_counter() - t0) / frames)
        t0 = time.perf_counter()
        s = status(data)
        stat.append(time.perf_counter() - t0)
        ok = ok and s.ready
    return dict(links=len(data["links"]), frames=frames, ok=ok,
                move_ms=(1e3 * min(per_frame), 1e3 * sorted(per_frame)[len(per_frame) // 2]),
                poser_ms=1e3 * sorted(build)[len(build) // 2],
                status_ms=1e3 * sorted(stat)[len(stat) // 2])


FRAME_TARGET_MS = 16.0    # a drag frame: solve (and repaint, the GUI's part) at 60 Hz


def case_12(cfg):
    """Move mode's drag frame on the ladder (``--sizes 12=20,40``: links): ms per frame
    of ``Poser.move`` by 1 degree over a crank turn (min_s and median_s: the frame's
    seconds), and the status line's ms after a gesture."""
    from .cases import row
    sizes = [20] if cfg.smoke else cfg.sizes.get(12, [20])
    out = []
    for n in sizes:
        r = time_frames(n, max(cfg.repeats, 1), frames=36 if cfg.smoke else 360)
        lo, med = r["move_ms"]
        out.append(row(12, "move mode: one drag frame (Poser.move by 1 deg)", r["links"],
                       "DAMES", dict(min=lo / 1e3, median=med / 1e3), per="ms per frame",
                       per_value=med, setting=f"{r['frames']} frames, Poser built in "
                                              f"{r['poser_ms']:.1f} ms",
                       accuracy=None if r["ok"] else "a frame failed",
                       target=f"< {FRAME_TARGET_MS:g} ms", met=bool(med < FRAME_TARGET_MS)))
        out.append(row(12, "sketch status line after a gesture", r["links"], "DAMES",
                       dict(min=r["status_ms"] / 1e3, median=r["status_ms"] / 1e3),
                       per="ms", per_value=r["status_ms"]))
    f = canvas_frame()
    out.append(row(12, "sketch canvas: a move-mode drag frame (mouse move, solve, repaint)",
                   f["links"], "DAMES", dict(min=f["median_ms"] / 1e3,
                                             median=f["median_ms"] / 1e3),
                   per="ms per frame", per_value=f["median_ms"],
                   setting=f"{f['frames']} frames offscreen, worst {f['worst_ms']:.1f} ms, "
                           f"a whole-canvas repaint {f['full_repaint_median_ms']:.1f} ms",
                   target=f"< {FRAME_TARGET_MS:g} ms", met=bool(f["median_ms"] < FRAME_TARGET_MS)))
    return out


def canvas_frame() -> dict:
    """bench.sketch_canvas_frame in a process of its own (offscreen Qt)."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    p = subprocess.run([sys.executable, "-m", "bench.sketch_canvas_frame"], env=env,
                       cwd=Path(__file__).resolve().parent.parent, capture_output=True,
                       text=True, timeout=600, check=True)
    return json.loads(p.stdout.strip().splitlines()[-1])
