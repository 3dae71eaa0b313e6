"""Assembly.start_position derives #uscons only when it has constraints to solve: a
frame's first picture in the desktop program imported sympy for nothing."""
from __future__ import annotations

import numpy as np

from conftest import EXAMPLES
from dames_core import api
from dames_core.assembly import prepare
from dames_core.lang import usercode


def derivations(monkeypatch) -> list:
    seen = []
    real = usercode.UserCode._derive

    def spy(self):
        seen.append(self.M)
        return real(self)
    monkeypatch.setattr(usercode.UserCode, "_derive", spy)
    return seen


def test_a_frame_starts_where_it_is_without_a_derivation(monkeypatch):
    seen = derivations(monkeypatch)
    _, assembly = prepare(api.load(EXAMPLES / "portal-frame.dat"))
    q = assembly.start_position()
    assert q.shape == (assembly.geometry.M,) and seen == []


def test_a_mechanism_is_solved_with_its_derivatives_unless_they_are_off(monkeypatch):
    seen = derivations(monkeypatch)
    model = api.load(EXAMPLES / "fourbar.dames")
    model.settings.derive = True
    _, assembly = prepare(model)
    q = assembly.start_position()
    assert seen == [assembly.geometry.M]
    model.settings.derive = False
    _, plain = prepare(model)
    np.testing.assert_allclose(plain.start_position(), q, atol=1e-8)
    assert seen == [assembly.geometry.M]                 # (no derivation the second time)
