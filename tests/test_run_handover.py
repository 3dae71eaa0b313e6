"""What validate() hands to the run (geometry, roles, user code) is what the run would
build itself; the few-element geometry reads any number type as int() and float() do."""
import copy
from pathlib import Path

import numpy as np
import pytest

from dames_core import api
from dames_core.analyses import common, solver_for
from dames_core.geometry import Geometry
from dames_core.io import read_model
from dames_core.lang.usercode import UserCode
from dames_core.validate import validate
from bench.chain import chain_model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _models():
    return [chain_model(3), chain_model(8)] + \
        [read_model(p) for p in sorted(EXAMPLES.glob("*.dames"))]


def _code_state(uc):
    return (uc.ntc, uc.nsc, uc.n, uc.check, uc.derivation_note, list(uc.warnings),
            uc.derivatives is None, uc._constant, uc._cache, uc._checked)


@pytest.mark.parametrize("derive", [True, False])
@pytest.mark.parametrize("check", [True, False])
@pytest.mark.parametrize("model", _models(), ids=lambda m: m.title[:20])
def test_validates_user_code_made_for_a_run_is_the_code_the_run_builds(model, derive, check):
    if model.char.kd not in (0, 1, 3):
        pytest.skip("validate() runs no #uscons for a static analysis")
    fresh = UserCode.from_model(model, derive=derive, check=check)
    kept = {}
    validate(model, keep=kept)
    handed = kept["usercode"].for_run(derive, check)
    assert _code_state(handed) == _code_state(fresh)
    if derive and fresh.derivatives is not None:
        assert handed.derivatives is fresh.derivatives   # (kept with the compiled section)


def test_a_run_takes_validates_user_code_once(monkeypatch):
    seen = []
    built = common.Setup.__init__

    def spy(self, model, opts, kind, n_free=None):
        kept = dict(opts.get(common.VALIDATED) or {})
        built(self, model, opts, kind, n_free)
        seen.append((kept.get("usercode"), self.uc, opts))
    monkeypatch.setattr(common.Setup, "__init__", spy)
    m = chain_model(3)
    r = api.run(m)
    kept_code, uc, opts = seen[0]
    assert uc is kept_code and uc.check and uc.derivatives is not None
    again = common.Setup(m, opts, kind="forward")   # the hand-over is used up: built anew
    assert again.uc is not uc and _code_state(again.uc)[:5] == _code_state(uc)[:5]
    assert np.isfinite(r.q).all()


def _geometry_arrays(g):
    return [np.asarray(getattr(g, k)) for k in
            ("cl", "alc", "gic", "gtc", "SL", "SA", "SGI", "SGT", "C", "P", "nii", "nti",
             "virtual")] + [g.element_numbers, g.joint_numbers,
                            *[list(map(list, e)) for e in (g.SL_entries, g.SA_entries)]]


# the few-element path only: from 16 elements the numbers go through numpy
@pytest.mark.parametrize("model", [m for m in _models() if len(m.elements) < 16],
                         ids=lambda m: m.title[:20])
def test_few_element_geometry_reads_other_number_types_as_int_and_float_do(model):
    odd = copy.deepcopy(model)
    for e in odd.elements:   # numpy integers and whole floats for the signed numbers
        e.ivl, e.ialv = np.int64(e.ivl), float(e.ialv)
        e.igiv, e.igtv = np.int32(e.igiv), float(e.igtv)
        e.cl = np.float64(e.cl)
        e.alc = int(e.alc) if e.alc == int(e.alc) else e.alc
    for a, b in zip(_geometry_arrays(Geometry(odd)), _geometry_arrays(Geometry(model))):
        np.testing.assert_array_equal(a, b)


def test_solver_for_gives_each_kinds_solve_and_refuses_unknown_kinds():
    from dames_core.analyses import forward, static
    from dames_core.errors import NotImplementedAnalysis
    assert solver_for("forward") is forward.solve and solver_for("static") is static.solve
    with pytest.raises(NotImplementedAnalysis, match="no analysis of kind 'x'"):
        solver_for("x")
