"""Random mechanisms (issue 22, "Random mechanisms"): chains of RRR dyads added to a
driven crank, drawn by hypothesis, written as mechanism files, built and solved.

Each dyad is two new links pinned to two points already placed (a moving point and
another moving point or a new ground pin) and to each other at a new joint drawn at one
of the two circle intersections; a dyad link may be a plate with a third (tracer)
point that later dyads may use.  The builder must count one loop per dyad (elements -
joints + 1), one degree of freedom, one coordinate per link, and the kinematic run must
put every point where an independent circle intersection puts it, following the branch
of the drawing (the side of the line from the dyad's first to its second anchor)."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import dames_core
from dames_core.mechanism import parse_mechanism

STEPS, DT, SPEED = 4, 0.05, 0.5      # the crank turns SPEED * DT per step
MARGIN = 0.25                        # |sin| of a dyad's angle at its new joint, at least


def cross(u, v) -> float:
    return u[0] * v[1] - u[1] * v[0]


def circles(P, Q, r1, r2, side):
    """The intersection of the circles about P (radius r1) and Q (r2) on ``side`` (+1:
    left of the line P->Q), and the |sin| of the angle at it (None: no intersection)."""
    dx, dy = Q[0] - P[0], Q[1] - P[1]
    d = math.hypot(dx, dy)
    a = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h2 = r1 * r1 - a * a
    if h2 <= 0:
        return None, 0.0
    h = math.sqrt(h2)
    ux, uy = dx / d, dy / d
    N = (P[0] + a * ux - side * h * uy, P[1] + a * uy + side * h * ux)
    # the angle at N between the two links: sin = d h / (r1 r2)
    return N, d * h / (r1 * r2)


def rides(P0, N0, T0, P, N):
    """Where a plate's third point T goes when its line P->N moves."""
    turn = math.atan2(N[1] - P[1], N[0] - P[0]) - math.atan2(N0[1] - P0[1], N0[0] - P0[0])
    ox, oy = T0[0] - P0[0], T0[1] - P0[1]
    c, s = math.cos(turn), math.sin(turn)
    return (P[0] + c * ox - s * oy, P[1] + s * ox + c * oy)


coordinate = st.floats(-2.0, 2.0, allow_nan=False)


@st.composite
def dyad_chains(draw):
    """(points, ground pins, links, dyads, crank) of a random dyad chain; each dyad
    (P, Q, N, r1, r2, side, tracer or None)."""
    th0 = draw(st.floats(-math.pi, math.pi))
    rc = draw(st.floats(0.3, 1.0))
    points = {"O": (0.0, 0.0), "B": (rc * math.cos(th0), rc * math.sin(th0))}
    pins, links, dyads, moving = ["O"], {"crank": ["O", "B"]}, [], ["B"]
    for i in range(draw(st.integers(1, 4))):
        P = draw(st.sampled_from(moving))
        Q = draw(st.sampled_from([m for m in moving if m != P] + ["ground"]))
        if Q == "ground":
            Q = f"G{i}"
            points[Q] = (draw(coordinate), draw(coordinate))
            pins.append(Q)
        Pp, Qp = points[P], points[Q]
        d = math.dist(Pp, Qp)
        assume(d > 0.2)
        # N at the angle alpha from the line P->Q, r1 from P: a well-shaped triangle
        alpha = draw(st.floats(0.4, 2.7)) * draw(st.sampled_from([1, -1]))
        r1 = d * draw(st.floats(0.4, 1.6))
        phi = math.atan2(Qp[1] - Pp[1], Qp[0] - Pp[0]) + alpha
        N = (Pp[0] + r1 * math.cos(phi), Pp[1] + r1 * math.sin(phi))
        r2 = math.dist(Qp, N)
        assume(r2 > 0.2)
        side = 1 if cross((Qp[0] - Pp[0], Qp[1] - Pp[1]), (N[0] - Pp[0], N[1] - Pp[1])) > 0 \
            else -1
        assume(circles(Pp, Qp, r1, r2, side)[1] > MARGIN)
        name = f"N{i}"
        points[name] = N
        tracer = None
        if draw(st.booleans()):
            tracer = f"T{i}"
            points[tracer] = (N[0] + draw(st.floats(-1, 1)), N[1] + draw(st.floats(-1, 1)))
            assume(min(math.dist(points[tracer], p) for k, p in points.items()
                       if k != tracer) > 0.05)
        links[f"d{i}a"] = [P, name] + ([tracer] if tracer else [])
        links[f"d{i}b"] = [Q, name]
        dyads.append((P, Q, name, r1, r2, side, tracer))
        moving += [name] + ([tracer] if tracer else [])
    return points, pins, links, dyads, th0


def independent(points, dyads, th0, t):
    """Every point's place when the crank is at th0 + SPEED t, dyad by dyad; None when a
    dyad comes near its dead position on the way."""
    rc = math.hypot(*points["B"])
    th = th0 + SPEED * t
    at = dict(points)
    at["B"] = (rc * math.cos(th), rc * math.sin(th))
    for P, Q, N, r1, r2, side, tracer in dyads:
        at[N], quality = circles(at[P], at[Q], r1, r2, side)
        if quality < 0.5 * MARGIN:
            return None
        if tracer:
            at[tracer] = rides(points[P], points[N], points[tracer], at[P], at[N])
    return at


def mechanism_text(points, pins, links, th0) -> str:
    lines = ['title = "random dyad chain"', "[analysis]", 'kind = "kinematic"',
             f"dt = {DT!r}", f"duration = {STEPS * DT!r}", "[points]"]
    lines += [f"{n} = [{p[0]!r}, {p[1]!r}]" for n, p in points.items()]
    lines += ["[ground]", f"pins = {pins!r}".replace("'", '"')]
    for name, pts in links.items():
        lines += [f"[links.{name}]", f"points = {pts!r}".replace("'", '"')]
    lines += ["[[drivers]]", 'from = "O"', 'to = "B"', f'angle = "{th0!r} + {SPEED!r}*tm"']
    return "\n".join(lines) + "\n"


@settings(max_examples=30, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(dyad_chains())
def test_random_dyad_chains_build_count_and_solve(chain):
    points, pins, links, dyads, th0 = chain
    times = [k * DT for k in range(STEPS + 1)]
    expected = [independent(points, dyads, th0, t) for t in times]
    assume(all(e is not None for e in expected))
    event(f"{len(dyads)} dyads, {sum(d[-1] is not None for d in dyads)} plates")
    model = parse_mechanism(mechanism_text(points, pins, links, th0))
    mech, c = model.mechanism, model.char
    assert mech.dof == 1
    assert c.nl == len(dyads) == c.nel - c.nj + 1
    assert mech.coordinate_names == tuple(f"{name}.angle" for name in links)
    assert set(points) <= set(mech.joint_names)
    r = dames_core.run(model)
    assert not r.partial, r.message
    np.testing.assert_allclose(r.t, times, atol=1e-12)
    for name in points:
        got = r.joint_pos[:, r.joint_names.index(name)]
        want = np.array([e[name] for e in expected])
        np.testing.assert_allclose(got, want, atol=1e-9, err_msg=name)
