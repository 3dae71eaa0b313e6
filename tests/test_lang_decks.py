"""The thesis decks' code: compiling, the Example 4 cam law, derived versus hand-written
derivatives, finite-difference checks of the derived ones, and the UserCode contract."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import THESIS_DECKS, thesis_deck
from dames_core.errors import EvaluationError, LanguageError
from dames_core.lang import UserCode, check_model_code, compile_section, derivative_report
from dames_core.model import Characteristic, CodeSections, Model, PrimaryCoordinate

from models import deck_sections


def deck_counts(stem) -> tuple:
    """(nco, npc) from the characteristic record (the first 12 numbers)."""
    nums = []
    for ln in thesis_deck(stem).read_text().splitlines():
        nums += ln.split(";")[0].replace(",", " ").split()
        if len(nums) >= 12:
            return int(float(nums[2])), int(float(nums[11]))


def model_for(stem, code=None, estimates=None, primaries=()) -> Model:
    nco, npc = deck_counts(stem)
    prims = [PrimaryCoordinate(k=k, ti=ti, tiv=tiv) for k, ti, tiv in primaries]
    return Model(char=Characteristic(nco=nco, npc=npc), code=CodeSections(**(code or
                 deck_sections(stem))), estimates=list(estimates or [0.0] * (nco - npc)),
                 primaries=prims)


DECKS = sorted(p.stem.split("-")[0] for p in THESIS_DECKS.glob("ex*.dat"))


@pytest.mark.parametrize("stem", DECKS)
def test_every_thesis_deck_section_compiles(stem):
    nco, npc = deck_counts(stem)
    code = deck_sections(stem)
    assert set(code) == {"uscons", "usload", "drive"}
    for name, text in code.items():
        compile_section(text, name, M=nco, npc=npc)


def test_decks_drive_and_load_values():
    ex8 = compile_section(deck_sections("ex8b")["usload"], "usload", M=15)
    assert ex8.run([0.0] * 15)["usl"] == {35: 5.0, 37: -5.0, 39: 10.0, 40: -7.0}
    ex3 = compile_section(deck_sections("ex3")["drive"], "drive", M=8, npc=2)
    ti = [0.0] * 5 + [16.0, 17.0, 0.0]
    tiv = [0.0] * 5 + [0.5, -0.25, 0.0]
    assert ex3.run(ti, tiv)["fpc"] == {1: 32500 * 4 - 500.0, 2: 32500 * 3 + 250.0}


def cycloidal_cam(t):
    """Example 4's follower phi1(t): dwell, cycloidal rise of 0.0381 over a quarter
    turn, dwell, cycloidal return (chapter V), base 0.032, one revolution per second."""
    h, base, th = 0.0381, 0.032, 2 * math.pi * t
    beta = math.pi / 2
    if t <= 0.25:
        return base
    if t < 0.5:
        x = (th - math.pi / 2) / beta
        return base + h * (x - math.sin(2 * math.pi * x) / (2 * math.pi))
    if t <= 0.75:
        return base + h
    x = (th - 3 * math.pi / 2) / beta
    return base + h * (1 - x + math.sin(2 * math.pi * x) / (2 * math.pi))


@pytest.mark.parametrize("t", [0.1, 0.25, 0.3, 0.375, 0.45, 0.6, 0.8, 0.875, 0.95, 1.0])
def test_example_4_tc1_follows_the_cycloidal_law(t):
    sec = compile_section(deck_sections("ex4")["uscons"], "uscons", M=2)
    tc = sec.run([0.0, 0.0], tm=t)["tc"]
    assert tc[1] == pytest.approx(cycloidal_cam(t), abs=1e-12)   # tc(1) = phi1(t) - ti(1)
    assert tc[2] == pytest.approx(0.140)


# -- derived against hand-written and against finite differences -------------------------

def states(M, seed, n=6):
    rng = np.random.default_rng(seed)
    return [(float(t), rng.uniform(-1, 1, M) * 30, rng.uniform(-1, 1, M)) for t in
            rng.uniform(0, 1, n)]


def sweep(uc, M, seed=1, ts=None):
    for t, q, qd in states(M, seed):
        for tt in ([t] if ts is None else ts):
            uc.position(tt, q.copy(), qd.copy())
            uc.acceleration_terms(tt, q.copy(), qd.copy())


def test_example_3_hand_derivatives_agree_with_the_derived_ones():
    uc = UserCode.from_model(model_for("ex3"))
    assert uc.derivatives is not None and (uc.ntc, uc.nsc) == (3, 0)
    for t, q, qd in states(uc.M, 3, 20):
        q[0] = np.sign(q[0]) * 200 * abs(q[0]) / 30   # both sides of the phi1 = 0 switch
        uc.position(t, q, qd)
        uc.acceleration_terms(t, q, qd)
    assert uc.warnings == []


def test_example_5_hand_derivatives_agree_within_their_rounding():
    uc = UserCode.from_model(model_for("ex5"))
    sweep(uc, uc.M)
    assert (uc.ntc, uc.nsc) == (1, 1) and uc.warnings == []


def test_example_4_hand_derivatives_have_two_thesis_errors():
    """pttc(1) of the return has +2*pi for -4 and dpttc(1) of the rise the wrong sign;
    every other entry agrees.  Finite differences of tc confirm the derived values."""
    uc = UserCode.from_model(model_for("ex4", estimates=[0.032, 0.108]))
    sweep(uc, 2, ts=np.linspace(0.0, 1.0, 41))
    named = sorted(w.split()[3] for w in uc.warnings)
    assert named == ["dpttc(1)", "pttc(1)"]
    sec = uc.sections["uscons"]
    tc1 = lambda t: sec.run([0.0, 0.0], tm=t)["tc"][1]   # noqa: E731
    q, qd, h = np.zeros(2), np.zeros(2), 1e-5
    for t, hand_wrong in ((0.8, "pttc"), (0.3, "dpttc")):
        _, _, gt = uc.position(t, q, qd)
        Gd, gtd = uc.acceleration_terms(t, q, qd)
        fd1 = (tc1(t + h) - tc1(t - h)) / (2 * h)
        fd2 = (tc1(t + h) - 2 * tc1(t) + tc1(t - h)) / h**2
        assert gt[0] == pytest.approx(fd1, rel=1e-6)
        assert gtd[0] == pytest.approx(fd2, rel=1e-4)
        hand = sec.run([0.0, 0.0], tm=t, nst=1 if hand_wrong == "pttc" else 2)[hand_wrong][1]
        assert abs(hand - (fd1 if hand_wrong == "pttc" else fd2)) > 0.1 * abs(hand)


def test_a_wrong_hand_entry_gives_exactly_one_warning_naming_it():
    code = deck_sections("ex3")
    code["uscons"] = code["uscons"].replace("ptc(3,5)=-1.", "ptc(3,5)=-2.")
    uc = UserCode.from_model(model_for("ex3", code=code))
    sweep(uc, uc.M, ts=[0.1, 0.2, 0.3])
    assert len(uc.warnings) == 1
    w = uc.warnings[0]
    assert "ptc(3,5) = -2" in w and "derived -1" in w and "tm = " in w


ELLIPSE = """ntc=1
nsc=1
if(nst=2)
goto 10
endif
tc(1)=0.3*tm+0.1*sqr(tm)-ti(1)
sc(1)=sqr(ti(3)-2)/sqr(3)+sqr(ti(4)+1)/4-1+0.05*sin(ti(1)*ti(3))
if(ti(2)>0)
sc(1)=sc(1)+power(ti(2),3)
endif
goto 20
10:
20:
return
"""


@pytest.mark.parametrize("stem, code", [("ex3", None), ("ex4", None), ("ex5", None),
                                        ("ex5", ELLIPSE)], ids=["ex3", "ex4", "ex5", "sc"])
def test_derived_derivatives_agree_with_finite_differences(stem, code):
    if code:
        code = dict(deck_sections(stem), uscons=code)
    uc = UserCode.from_model(model_for(stem, code=code), check=False)
    assert uc.derivatives is not None
    M, h = uc.M, 1e-6
    for t, q0, qd in states(M, 7, 5):
        if stem == "ex4":
            q0 = q0 / 300
        g_of = lambda tt, q: uc.position(tt, q.copy(), qd)[0]     # noqa: E731
        G_of = lambda tt, q: uc.position(tt, q.copy(), qd)[1:]    # noqa: E731
        g, G, gt = uc.position(t, q0.copy(), qd)
        fdG = np.column_stack([(g_of(t, q0 + h * e) - g_of(t, q0 - h * e)) / (2 * h)
                               for e in np.eye(M)])
        assert np.allclose(G, fdG, rtol=1e-5, atol=1e-6)
        assert np.allclose(gt, (g_of(t + h, q0) - g_of(t - h, q0)) / (2 * h), atol=1e-5)
        # along the path q(t) = q0 + qd (t - t0): d/dt G and d/dt gt
        (Gp, gtp), (Gm, gtm) = G_of(t + h, q0 + h * qd), G_of(t - h, q0 - h * qd)
        Gd, gtd = uc.acceleration_terms(t, q0.copy(), qd)
        assert np.allclose(Gd, (Gp - Gm) / (2 * h), rtol=1e-5, atol=1e-5)
        assert np.allclose(gtd, (gtp - gtm) / (2 * h), rtol=1e-5, atol=1e-5)


# -- the contract ------------------------------------------------------------------------

def test_usercode_shapes_loads_drives_and_clamps():
    uc = UserCode.from_model(model_for("ex6", estimates=[0.5, 6.0],
                                       primaries=[(3, 40.0, 0.0)]))
    q, qd = np.array([0.5, 6.0, 50.0]), np.zeros(3)
    g, G, gt = uc.position(0.0, q, qd)
    assert g.shape == (0,) and G.shape == (0, 3) and gt.shape == (0,)
    assert q[2] == 45.0                       # the clamp ti(3)=45 is written into q
    assert uc.drives(0.0, q, qd) == pytest.approx([11.4 * (36 - 45.0)])
    uc4 = UserCode.from_model(model_for("ex4", estimates=[0.032, 0.108]))
    assert uc4.loads(0.0, np.array([0.05, 0.1]), np.zeros(2), np.zeros(2)) == \
        pytest.approx({1: -500 * (0.1 - 0.108)})
    assert uc4.drives(0.0, np.zeros(2), np.zeros(2)).shape == (0,)


def test_without_derivation_the_hand_entries_are_used_missing_ones_zero():
    uc = UserCode.from_model(model_for("ex4", estimates=[0.032, 0.108]), derive=False)
    g, G, gt = uc.position(0.8, np.zeros(2), np.zeros(2))
    assert gt[0] == pytest.approx(0.0381 * (2 * math.pi + 4 * math.cos(8 * math.pi * 0.8)))
    assert G.tolist() == [[-1.0, 0.0], [-1.0, -1.0]]
    Gd, gtd = uc.acceleration_terms(0.8, np.zeros(2), np.zeros(2))
    assert Gd.tolist() == [[0.0, 0.0], [0.0, 0.0]] and gtd[1] == 0.0
    assert uc.warnings == []


def test_a_backward_goto_falls_back_to_the_hand_entries_with_a_reason():
    code = dict(deck_sections("ex5"), uscons="ntc=1\ntc(1)=tm-ti(1)\nptc(1,1)=-1\n"
                "pttc(1)=1\n5:\nif(ptc(1,2)<2)\nptc(1,2)=ptc(1,2)+1\ngoto 5\nendif")
    uc = UserCode.from_model(model_for("ex5", code=code))
    assert uc.derivatives is None and "backwards" in uc.warnings[0]
    _, G, gt = uc.position(0.0, np.zeros(uc.M), np.zeros(uc.M))
    assert G[0, :2].tolist() == [-1.0, 2.0] and gt[0] == 1.0


def test_a_row_beyond_ntc_is_an_evaluation_error():
    code = dict(deck_sections("ex5"), uscons="ntc=1\ntc(2)=ti(1)")
    with pytest.raises(EvaluationError, match=r"tc\(2\) is assigned but ntc = 1"):
        UserCode.from_model(model_for("ex5", code=code)).position(0, np.zeros(6), np.zeros(6))


def test_check_model_code_reports_every_error_of_every_section():
    code = {"uscons": "ntc=1\ntcc(1)=2\ngoto 9", "usload": "usl(1)=ti(1", "drive": "fpc(9)=1"}
    errs = check_model_code(model_for("ex5", code=code))
    assert [(e.section, e.line) for e in errs] == [("uscons", 2), ("uscons", 3),
                                                   ("usload", 1), ("drive", 1)]
    with pytest.raises(LanguageError, match="and 3 more error"):
        UserCode.from_model(model_for("ex5", code=code))


def test_derivative_report_at_one_state():
    m = model_for("ex4", estimates=[0.032, 0.108])
    assert derivative_report(m, 0.1, [0.03, 0.1], [0.0, 0.0]) == []
    report = derivative_report(m, 0.8, [0.03, 0.1], [0.0, 0.0])
    assert len(report) == 1 and "pttc(1)" in report[0]


def test_a_hand_entry_beyond_nsc_is_an_error_with_derivation_too():
    code = dict(deck_sections("ex5"), uscons="ntc=0\nnsc=1\nsc(1)=ti(1)\npsc(2,1)=1")
    uc = UserCode.from_model(model_for("ex5", code=code))
    assert uc.derivatives is not None
    with pytest.raises(EvaluationError, match=r"psc\(2,1\) is assigned but nsc = 1"):
        uc.position(0.0, np.zeros(6), np.zeros(6))


def test_example_3_as_printed_with_one_endif_per_chain_means_the_same():
    repaired = deck_sections("ex3")["uscons"]
    lines = repaired.splitlines()
    printed = "\n".join(ln for k, ln in enumerate(lines)
                        if not (ln == "endif" and "restored" in lines[k + 1]))
    assert printed.count("endif") == repaired.count("endif") - 2
    a, b = (compile_section(t, "uscons", M=7) for t in (repaired, printed))
    for t, q, qd in states(7, 11, 8):
        for nst in (1, 2):
            assert a.run(q, qd, tm=t, nst=nst) == b.run(q, qd, tm=t, nst=nst)
    for x in (-5.0, 5.0):   # the front wheel's tc(3) applies on both sides of phi1 = 0
        assert set(b.run([x] + [1.0] * 6, tm=0.1)["tc"]) == {1, 2, 3}
