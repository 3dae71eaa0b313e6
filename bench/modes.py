"""Case 13 (issue 19): natural frequencies.

* the first 6 modes of a grid frame of about 10^4 freedoms (bench/frames.py, a mass of
  1000 kg at every joint above the base: its rotations massless, condensed by the
  shift-invert iteration), target under 1 s; accuracy: the largest relative residual
  |K u - w^2 M u| / |K u| of the six;
* Example 5 (the 3R robot, inverse dynamics) with ``modes = 3`` against without: target
  at most 1.5 times the run time.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from dames_core import api, prepare
from dames_core.modes import StructureModes

from . import frames
from .timing import interleaved

EXAMPLE_5 = Path(__file__).resolve().parent.parent / "examples" / "ex5-3r-robot.dames"
JOINT_MASS = 1000.0


def massive_frame(freedoms: int):
    """The grid frame of about ``freedoms`` freedoms with JOINT_MASS at its joints."""
    model = frames.frame_model(*frames.frame_size(freedoms))
    for j in model.joints[1:]:
        j.xma = JOINT_MASS
    return model


def case_13(cfg):
    """The first 6 modes of a 10^4-freedom frame, and Example 5 with ``modes=3``."""
    from .cases import row
    sizes = [1000] if cfg.smoke else cfg.sizes.get(13, [10_000])
    out = []
    for f in sizes:
        _, asm = prepare(massive_frame(f))
        st, q = asm.structure(), np.zeros(0)
        modes = StructureModes(st, asm.masses())
        t = interleaved({"first 6 modes": lambda: modes.at(q, 6)}, cfg.repeats)
        freq, U, d = t["first 6 modes"]["value"]
        K = st.stiffness(st.element_matrices(q)[0])
        w2 = (2 * np.pi * freq) ** 2
        res = max(np.linalg.norm(K @ u - w * d * u) / np.linalg.norm(K @ u)
                  for w, u in zip(w2, U))
        for k, v in t.items():
            out.append(row(13, "frame natural frequencies", st.n_active, k, v,
                           setting=f"{frames.frame_size(f)} frame, f1 = {freq[0]:.4g} Hz",
                           accuracy=float(res), accuracy_what="max |Ku - w2 Mu| / |Ku|",
                           target="< 1 s", met=bool(v["median"] < 1.0)))
    model = api.load(EXAMPLE_5)
    t = interleaved({"ex5": lambda: api.run(model), "ex5 --modes 3":
                     lambda: api.run(model, modes=3)}, max(cfg.repeats, 3))
    base = t["ex5"]["median"]
    for k, v in t.items():
        ratio = v["median"] / base
        out.append(row(13, "Example 5 with natural frequencies", 3, k, v,
                       ratios={"ex5": ratio},
                       target="<= 1.5 x ex5" if k != "ex5" else "",
                       met=bool(ratio <= 1.5) if k != "ex5" else None))
    return out
