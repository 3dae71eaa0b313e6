"""No tests here: what the results- and simulation-window tests share (tests/test_*.py
never import one another; tests/test_architecture.py keeps it so): one shipped example
of each kind of analysis, run once, and the ink of a rendered image."""
import functools

import numpy as np
from PySide6.QtGui import QImage

from dames_core import api

from conftest import EXAMPLES

#: one example of each kind of analysis
KINDS = {"kinematic": "fourbar.dames", "inverse": "ex5-3r-robot.dames",
         "forward": "ex1b-pendulum-half-critical.dames",
         "equilibrium": "ex6-slider-crank-equilibrium.dames"}


@functools.lru_cache(maxsize=None)
def run_example(name):
    """(model, results) of the shipped example ``name``, run once per test process."""
    model = api.load(EXAMPLES / name)
    return model, api.run(model)


def example(kind):
    """A copy of the model of KINDS[kind] and its (shared, complete) results."""
    model, results = run_example(KINDS[kind])
    assert results.kind == kind and not results.partial
    return model.copy(), results


def ink(img: QImage) -> float:
    """Share of pixels that are not white."""
    img = img.convertToFormat(QImage.Format.Format_Grayscale8)
    a = np.frombuffer(img.constBits(), np.uint8).reshape(img.height(), img.bytesPerLine())
    return float((a[:, :img.width()] < 200).mean())
