"""Case 5: a grid frame generated in code for static analysis (kd = 2).

nx bays of width a by ny storeys of height b; every joint above the base is rigid
(3 freedoms: rotation, x, y on global axes, shared by all its elements), the base
joints are clamped.  Each joint is placed by one virtual element from the origin,
so every joint path has length 1 (the frame's loops need no loop records: kd = 2
has no coordinates).  A horizontal load H at every top joint.
"""
from __future__ import annotations

import math

from dames_core.model import Characteristic, CodeSections, Element, Joint, Model

E, AREA, INERTIA = 2.1e11, 5.4e-3, 3.7e-5
BAY, STOREY, H_LOAD = 4.0, 3.0, 1.0e4


def frame_size(freedoms: int) -> tuple[int, int]:
    """(nx, ny) of a roughly square frame with about that many freedoms (3 nx' ny)."""
    side = max(1, round(math.sqrt(freedoms / 3.0)))
    return max(1, side - 1), side


def frame_model(nx: int, ny: int) -> Model:
    cols = nx + 1
    jn = {(i, j): 1 + j * cols + i for j in range(ny + 1) for i in range(cols)}
    ntf = 3 * cols * ny
    held = ntf + 1

    def free(i, j):   # (rotation, x, y) of a joint; base joints are clamped
        if j == 0:
            return (held, held, held)
        k = 3 * ((j - 1) * cols + i)
        return (k + 1, k + 2, k + 3)

    elements, ne = [], 0

    def beam(a, b, length, angle):
        nonlocal ne
        ne += 1
        elements.append(Element(ne=ne, cl=length, alc=angle, nii=jn[a], nti=jn[b],
                                N=free(*a) + free(*b), ar=AREA, ami=INERTIA))
    for j in range(1, ny + 1):
        for i in range(cols):
            beam((i, j - 1), (i, j), STOREY, 90.0)          # column
            if i:
                beam((i - 1, j), (i, j), BAY, 0.0)          # beam
    joints = [Joint(jn=1)]
    for (i, j), n in sorted(jn.items(), key=lambda kv: kv[1]):
        if n == 1:
            continue
        ne += 1
        x, y = i * BAY, j * STOREY
        elements.append(Element(ne=ne, cl=math.hypot(x, y),
                                alc=math.degrees(math.atan2(y, x)), nii=1, nti=n))
        joints.append(Joint(jn=n, path=[ne]))
    top = [free(i, ny)[1] for i in range(cols)]
    usload = "\n".join(f"usl({k})={H_LOAD:g}" for k in top) + "\nreturn\n"
    char = Characteristic(nel=ne, nl=0, nco=0, nj=len(joints), kd=2, ntf=ntf, gr=0.0, el=E)
    return Model(title=f"{nx}x{ny} grid frame", char=char, elements=elements, joints=joints,
                 code=CodeSections(uscons="ntc=0\nnsc=0\nreturn\n", usload=usload,
                                   drive="return\n"))
