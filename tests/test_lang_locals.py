"""Local variables (assigned on every path before they are read; reserved names refused)
and the functions atan2, hypot, min, max, sign, mod, floor: their values (fast, checked,
numpy arrays and sympy agree), their derivatives against finite differences, and the
editor's colours and variables list of both."""
from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from conftest import EXAMPLES, THESIS_DECKS
from dames_core import api
from dames_core.errors import EvaluationError, LanguageError
from dames_core.lang import compile_section, parse_section, section_locals
from dames_core.lang.derive import _LAMBDIFY, T, _Executor, derive, phi


def run(text, section="uscons", ti=(0.3, -0.4, 1.2), tm=0.25, nst=1, npc=2):
    c = compile_section(text, section, M=len(ti), npc=npc)
    return c.run(list(ti), [0.1] * len(ti), [0.0] * len(ti), tm, nst)


def error(text, section="uscons", M=3) -> LanguageError:
    with pytest.raises(LanguageError) as info:
        compile_section(text, section, M=M, npc=2)
    return info.value


def messages(text, section="uscons", M=3) -> list:
    return [(e.line, e.column, e.message) for e in parse_section(text, section, M, 2)[1]]


# -- locals: values -----------------------------------------------------------------------

def test_a_local_holds_a_value_for_later_statements():
    ti = (0.3, -0.4, 1.2)
    out = run("ntc=1\nr = ti(3)*cos(ti(1))\ntc(1) = r - 2", ti=ti)
    assert out["tc"][1] == pytest.approx(1.2 * math.cos(0.3) - 2, abs=1e-15)
    assert set(out) == {"ntc", "tc"}          # a local is no output


def test_locals_assigned_in_both_branches_of_an_if():
    text = "ntc=1\nif(tm<0.5)\nr=ti(1)*2\nelse\nr=sqr(ti(2))\nendif\ntc(1)=r+1"
    assert run(text, tm=0.2)["tc"][1] == pytest.approx(1.6)
    assert run(text, tm=0.7)["tc"][1] == pytest.approx(1.16)


def test_a_local_in_a_goto_loop_and_reassigned():
    text = "s=0\nk=1\n10:\ns=s+k\nk=k+1\nif(k<=4)\ngoto 10\nendif\nusl(3)=s\ns=-1\nusl(4)=s"
    assert run(text, "usload")["usl"] == {3: 10.0, 4: -1.0}


def test_locals_in_usload_and_drive():
    out = run("f=100*ti(1)\nif(tm>0)\nf=f+tiv(2)\nendif\nusl(7)=-f\nusl(8)=2*f", "usload")
    assert out["usl"] == {7: pytest.approx(-30.1), 8: pytest.approx(60.2)}
    out = run("err=0.37-ti(1)\ngain=100\nfpc(1)=gain*err\nfpc(2)=min(err,0)", "drive")
    assert out["fpc"] == {1: pytest.approx(7.0), 2: 0.0}


def test_locals_are_case_insensitive_and_may_contain_digits():
    assert run("R2=ti(1)\nusl(1)=r2*2", "usload")["usl"][1] == pytest.approx(0.6)


def test_a_local_is_read_as_a_python_local_of_its_own_mangled_name():
    c = compile_section("exec=2\nusl(1)=exec", "usload")   # no Python name of the user's
    assert "_l_exec" in c.source and " exec" not in c.source
    assert c.run([0.0])["usl"] == {1: 2.0}


def test_a_local_in_the_array_form_is_an_array():
    c = compile_section("ntc=1\nr=hypot(ti(1),ti(2))\ntc(1)=r-2", "uscons", M=2)
    x, y = np.array([3.0, 0.5]), np.array([4.0, -1.0])
    out = c.run_on_arrays([x, y], [np.zeros(2)] * 2, [np.zeros(2)] * 2, np.zeros(2), 1.0)
    assert np.allclose(out[c.slot["tc"]][1], np.hypot(x, y) - 2)


# -- locals: checked before they run -----------------------------------------------------

def test_a_local_read_before_its_assignment_is_an_error_at_the_read():
    assert messages("ntc=1\ntc(1)=r*2\nx=1\nr=ti(1)\nnsc=x") == [
        (2, 7, "r is used before it is assigned (line 4)")]
    assert messages("r=r+1\nntc=r") == [(1, 3, "r is used before it is assigned (line 1)")]


def test_a_local_assigned_in_one_branch_only_is_an_error_after_the_if():
    assert messages("ntc=1\nif(tm>0)\nr=1\nendif\ntc(1)=r") == [
        (5, 7, "r may be used before it is assigned: line 3 assigns it, but not on every "
               "path to here (assign it before the if, or in both branches)")]
    assert messages("ntc=1\nif(tm>0)\nr=1\nelse\nif(tm<-1)\nr=2\nendif\nendif\ntc(1)=r")[0][:2] \
        == (9, 7)
    assert messages("ntc=1\nif(tm>0)\nr=1\ntc(1)=r\nelse\nr=2\nendif\ntc(1)=r") == []


def test_every_path_through_gotos_is_checked():
    # a forward goto that skips the assignment
    assert messages("ntc=1\nif(tm>0)\ngoto 10\nendif\nr=1\n10:\ntc(1)=r")[0][:2] == (7, 7)
    # every way into label 10 assigns r (the fall-through is dead after goto 20)
    assert messages("ntc=1\nr=1\ngoto 10\n20:\ntc(1)=r\nreturn\n10:\ngoto 20") == []
    # a backward goto from after the assignment: the first pass through has no r
    assert messages("ntc=1\n5:\ntc(1)=r\nr=2\nif(tm>9)\ngoto 5\nendif")[0][:2] == (3, 7)
    # a return ends its path: what follows it in the branch is never reached unassigned
    assert messages("ntc=1\nif(tm>0)\nreturn\nelse\nr=1\nendif\ntc(1)=r") == []
    # code after a goto that no path reaches is not checked for it
    assert messages("ntc=1\ngoto 10\ntc(1)=r\n10:\nr=1") == []


def test_an_unassigned_name_is_an_unknown_name_with_the_nearest_suggestion():
    assert messages("ntc=1\ntc(1)=tmm") == [(2, 7, "unknown name 'tmm' (did you mean 'tm'?)")]
    assert messages("radius=1\nusl(1)=radus", "usload") == [
        (2, 8, "unknown name 'radus' (did you mean 'radius'?)")]
    assert messages("usl(1)=qqq", "usload") == [
        (1, 8, "unknown name 'qqq': it is not a DAMES name, and no local variable qqq is "
               "assigned in #usload")]


@pytest.mark.parametrize("expr, near", [
    ("coss(ti(1))", "'cos' or 'acos'"), ("atn2(ti(1),1)", "'atan2' or 'atan'"),
    ("hypo(1,2)", "'hypot'"), ("florr(ti(1))", "'floor'"), ("sgn(1)", "'sign' or 'sin'"),
    ("maxx(1,2)", "'max'"), ("tcc(1)", "'tc' or 'ptc'"),
])
def test_a_misspelt_function_suggests_the_nearest_name(expr, near):
    (line, col, msg), = messages(f"ntc=1\ntc(1)={expr}")
    assert (line, col) == (2, 7)
    assert msg == f"unknown name '{expr.split('(')[0]}' (did you mean {near}?)"


def test_a_local_with_an_index_is_an_unknown_name():
    assert messages("eval(1)=2")[0][2] == ("unknown name 'eval' (not a function or an "
                                           "indexed variable of the language; a local "
                                           "variable takes no index)")


@pytest.mark.parametrize("text, section, words", [
    ("ti=3", "uscons", "ti needs 1 index: write ti(i); ti is a reserved name, so it cannot "
                       "be a local variable"),
    ("cos=1", "uscons", "cos is a function, a reserved name: it cannot be assigned or be a "
                        "local variable"),
    ("mod=1", "drive", "mod is a function, a reserved name"),
    ("tm=2", "drive", "tm is read-only (time); tm is a reserved name, so it cannot be a "
                      "local variable"),
    ("pi=3", "uscons", "pi is read-only (3.14159...); pi is a reserved name"),
    ("ntc=1", "usload", "ntc cannot be assigned in #usload: it belongs to #uscons; ntc is a "
                        "reserved name, so it cannot be a local variable"),
    ("usl=1", "uscons", "usl cannot be assigned in #uscons: it belongs to #usload; usl is a "
                        "reserved name"),
    ("goto=1", "uscons", "'goto' is a statement word, a reserved name: it cannot be a local "
                         "variable"),
    ("endif=1", "usload", "'endif' is a statement word, a reserved name"),
    ("if=1", "usload", "'if' is a statement word, a reserved name"),
])
def test_a_local_may_not_take_a_reserved_name(text, section, words):
    e = error(text, section)
    assert words in e.message and (e.line, e.column) == (1, 1)


def test_a_local_assigned_and_never_read_named_like_an_output_is_an_error():
    # ntcc = 1 would leave ntc at 0 without a word
    assert messages("ntcc=1\nnsc=0") == [
        (1, 1, "ntcc is assigned but never used (did you mean 'ntc' or 'tc'?): a name that "
               "is not reserved is a local variable of #uscons")]
    assert messages("scratch=1\nntc=0") == []        # unused, but like nothing reserved


def test_one_mistake_gives_one_error():
    # the broken assignment is reported; the later read of r is not
    assert [m[0] for m in messages("ntc=1\nr=2*\ntc(1)=r")] == [2]


def test_section_locals_lists_each_local_at_its_first_assignment():
    text = "ntc=1\nif(tm>0)\nang=1\nelse\nang=2\nendif\nrr=hypot(ang,1)\ntc(1)=rr+\n"
    assert section_locals(text, "uscons") == {"ang": 3, "rr": 7}


def test_no_thesis_deck_or_example_uses_a_local_so_their_meaning_is_unchanged():
    """Every name of every section of every deck and example is reserved: the language
    before locals and new functions reads them exactly as before (their results are
    tests/test_lang_decks.py's)."""
    paths = sorted(THESIS_DECKS.glob("ex*.dat")) + sorted(EXAMPLES.glob("*.dames")) + \
        sorted(EXAMPLES.glob("*.dat"))
    assert len(paths) >= 20
    for path in paths:
        m = api.load(path)
        for name in ("uscons", "usload", "drive"):
            sec, errs = parse_section(m.code.get(name) or "", name, int(m.char.nco),
                                      int(m.char.npc))
            assert errs == [] and sec.locals == {}, (path.name, name, errs)


# -- the new functions: values ------------------------------------------------------------

NEW = {   # name -> (the language's call on {a} and {b}, numpy's)
    "atan2": ("atan2({a},{b})", lambda a, b: np.arctan2(a, b)),
    "hypot": ("hypot({a},{b})", lambda a, b: np.hypot(a, b)),
    "min": ("min({a},{b})", lambda a, b: np.minimum(a, b)),
    "max": ("max({a},{b})", lambda a, b: np.maximum(a, b)),
    "sign": ("sign({a})", lambda a, b: np.sign(a)),
    "mod": ("mod({a},{b})", lambda a, b: np.mod(a, b)),
    "floor": ("floor({a})", lambda a, b: np.floor(a)),
}
POINTS = [(0.7, 1.9), (-0.7, 1.9), (0.7, -1.9), (-2.3, -0.4), (5.25, 2.0), (-5.25, 2.0),
          (0.0, 1.0), (0.0, -1.0), (2.5, 2.5), (-3.0, 3.0), (7.0, -2.0), (6.0, 3.0)]


def _section(call, a="a", b="b"):
    """tc(1) = the call, on the locals a = ti(1) and b = ti(2) (or on a and b as given)."""
    return f"ntc=1\na=ti(1)\nb=ti(2)\ntc(1)={call.format(a=a, b=b)}"


@pytest.mark.parametrize("name", NEW)
def test_a_new_function_agrees_with_numpy_fast_checked_and_on_arrays(name):
    call, ref = NEW[name]
    c = compile_section(_section(call), "uscons", M=2)
    A, B = np.array(POINTS).T
    want = ref(A, B)
    fast = [c.run([a, b])["tc"][1] for a, b in POINTS]
    checked = [c.explain([a, b], [0.0, 0.0], [0.0, 0.0], 0.0)[c.slot["tc"]][1]
               for a, b in POINTS]
    arrays = c.run_on_arrays([A, B], [np.zeros(len(A))] * 2, [np.zeros(len(A))] * 2,
                             np.zeros(len(A)), 1.0)[c.slot["tc"]][1]
    for got in (fast, checked, arrays):
        assert np.allclose(got, want, rtol=1e-15, atol=0) and all(
            isinstance(v, float) for v in np.atleast_1d(got).tolist())


@pytest.mark.parametrize("name", NEW)
def test_the_sympy_form_of_a_new_function_has_the_compiled_value(name):
    tree, errs = parse_section(_section(NEW[name][0]), "uscons", 2)
    assert errs == []
    tc = _Executor(tree, nst=1).execute()[("tc", (1,))]
    assert tc.free_symbols <= {phi(1), phi(2)}     # the locals a, b were substituted
    c = compile_section(_section(NEW[name][0]), "uscons", M=2)
    for module in ("math", "numpy"):
        f = sp.lambdify([phi(1), phi(2)], tc, modules=_LAMBDIFY[module])
        for a, b in POINTS:
            assert float(f(a, b)) == pytest.approx(c.run([a, b])["tc"][1], rel=1e-14,
                                                   abs=1e-15), (module, a, b)


@pytest.mark.parametrize("expr, expected", [
    ("mod(7,3)", 1.0), ("mod(-7,3)", 2.0), ("mod(7,-3)", -2.0), ("mod(-7,-3)", -1.0),
    ("mod(-0.5,2*pi)", 2 * math.pi - 0.5), ("mod(6,3)", 0.0), ("mod(5.5,2)", 1.5),
    ("floor(-0.5)", -1.0), ("floor(2)", 2.0), ("floor(2.999)", 2.0),
    ("sign(-3)", -1.0), ("sign(0)", 0.0), ("sign(1e-300)", 1.0),
    ("atan2(1,0)", math.pi / 2), ("atan2(0,-1)", math.pi), ("atan2(-1,-1)", -3 * math.pi / 4),
    ("hypot(3,4)", 5.0), ("min(2,-1)", -1.0), ("max(2,-1)", 2.0),
])
def test_new_function_values_and_the_sign_of_mod(expr, expected):
    # constants are folded when compiling; the same through locals at run time
    assert run(f"usl(1)={expr}", "usload")["usl"][1] == pytest.approx(expected, abs=1e-15)
    args = expr[expr.index("(") + 1:-1].split(",")
    names = ["a", "b"][:len(args)]
    text = "".join(f"{n}={v}*ti(1)\n" for n, v in zip(names, args)) + \
        f"usl(1)={expr.split('(')[0]}({','.join(names)})"
    assert run(text, "usload", ti=(1.0,))["usl"][1] == pytest.approx(expected, abs=1e-15)


def test_mod_by_zero_and_floor_of_infinity_are_errors_with_their_place():
    c = compile_section("ntc=1\nb=ti(2)\ntc(1)=mod(ti(1),b)", "uscons", M=2)
    with pytest.raises(EvaluationError) as info:
        c.run([1.0, 0.0])
    e = info.value
    assert (e.line, e.column) == (3, 7)
    assert e.message == "mod(1.0, 0.0): the divisor is zero (at tm = 0.0, nst = 1)"
    c = compile_section("usl(1)=floor(ti(1))", "usload", M=1)
    with pytest.raises(EvaluationError) as info:
        c.run([math.inf])
    assert info.value.message == "floor(inf) is not defined (at tm = 0.0, nst = 1)"


@pytest.mark.parametrize("fn, args", [("min(ti(1),1)", "nan, 1.0"), ("min(1,ti(1))", "1.0, nan"),
                                      ("max(1,ti(1))", "1.0, nan"), ("max(ti(1),1)", "nan, 1.0"),
                                      ("sign(ti(1))", "nan")])
def test_a_nan_reaching_min_max_or_sign_is_not_lost(fn, args):
    # Python's min(nan, 1) would be 1: the NaN must reach the finiteness test
    c = compile_section(f"usl(1)={fn}", "usload", M=1)
    with pytest.raises(EvaluationError) as info:
        c.run([math.nan])
    e = info.value
    assert (e.line, e.column) == (1, 8)
    assert e.message == f"{fn.split('(')[0]}({args}) gives nan (at tm = 0.0, nst = 1)"


# -- the new functions and locals: derivatives -----------------------------------------

def _fd_check(text, points, M=2, t=0.3, h=1e-6):
    """ptc and pttc derived from tc, against central differences of the compiled tc."""
    tree, errs = parse_section(text, "uscons", M)
    assert errs == []
    d = derive(tree, M)
    c = compile_section(text, "uscons", M=M)

    def tc(q, tt):
        return c.run(list(q), tm=tt)["tc"][1]
    for q in points:
        q = np.array(q, float)
        G, gt = d.position(t, q, np.zeros(M))
        for j in range(M):
            e = np.eye(M)[j] * h
            assert G[0, j] == pytest.approx((tc(q + e, t) - tc(q - e, t)) / (2 * h),
                                            rel=1e-6, abs=1e-7), (q, j)
        assert gt[0] == pytest.approx((tc(q, t + h) - tc(q, t - h)) / (2 * h), rel=1e-6,
                                      abs=1e-7)
    return d


@pytest.mark.parametrize("name", NEW)
def test_a_new_functions_derivative_agrees_with_finite_differences(name):
    # away from the kinks (a tie, a jump of floor or mod), where the branch is one
    points = [(0.45, 0.3), (-0.85, 0.45), (1.35, -0.7), (-2.15, -0.2), (4.05, 0.55)]
    _fd_check(_section(NEW[name][0], a="(a+tm)", b="(3*b)"), points)


def test_piecewise_functions_are_derived_branch_wise():
    d = _fd_check("ntc=1\ntc(1)=min(ti(1),ti(2))+3*max(ti(1),0)+sign(ti(2))*ti(1)"
                  "+floor(ti(1))*ti(2)+mod(ti(1),ti(2))",
                  [(0.3, 0.8), (0.3, -0.8), (-1.7, 2.2), (2.6, 0.7)])
    # the pieces' derivatives themselves: min takes the first argument at a tie
    G = lambda q: d.position(0.0, np.array(q, float), np.zeros(2))[0][0]  # noqa: E731
    # q = (1, 1): min -> ti(1) (1, 0); max -> 3 (3, 0); sign(1)*ti(1) -> (1, 0);
    # floor(1)*ti(2) -> (0, 1); mod(1, 1) = 1 - floor(1) -> (1, -floor(1/1)) = (1, -1)
    assert G([1.0, 1.0]).tolist() == [1 + 3 + 1 + 0 + 1, 0 + 0 + 0 + 1 - 1]


def test_locals_are_substituted_in_the_derivation_and_branch_with_the_if():
    text = ("ntc=1\nnsc=1\nr=ti(3)*cos(ti(1))\nif(ti(2)>0)\nk=r*r\nelse\nk=-hypot(r,tm)\n"
            "endif\ntc(1)=k-2*tm\nsc(1)=r-atan2(ti(2),ti(1))")
    tree, _ = parse_section(text, "uscons", 3)
    d = derive(tree, 3)
    assert d.exprs["ptc"][(1, 3)].free_symbols <= {phi(1), phi(2), phi(3), T}
    c = compile_section(text, "uscons", M=3)
    h = 1e-6
    for q in ([0.4, 0.5, 1.3], [0.4, -0.5, 1.3], [-1.1, -0.2, 0.8]):
        q = np.array(q)
        G, gt = d.position(0.6, q, np.zeros(3))
        for row, key in ((0, "tc"), (1, "sc")):
            for j in range(3):
                e = np.eye(3)[j] * h
                fd = (c.run(q + e, tm=0.6)[key][1] - c.run(q - e, tm=0.6)[key][1]) / (2 * h)
                assert G[row, j] == pytest.approx(fd, rel=1e-6, abs=1e-7)
        fd_t = (c.run(q, tm=0.6 + h)["tc"][1] - c.run(q, tm=0.6 - h)["tc"][1]) / (2 * h)
        assert gt[0] == pytest.approx(fd_t, rel=1e-6, abs=1e-7)


def test_the_derived_batch_of_the_new_functions_matches_one_state_at_a_time():
    text = ("ntc=1\nnsc=1\nr=hypot(ti(1),ti(2))\ntc(1)=mod(ti(1)+tm,2)*min(r,1)\n"
            "sc(1)=sign(ti(2))*floor(r)*ti(1)+max(ti(1),ti(2))")
    tree, _ = parse_section(text, "uscons", 2)
    d = derive(tree, 2)
    rng = np.random.default_rng(4)
    Q, Qd, t = rng.uniform(-2, 2, (8, 2)), rng.uniform(-1, 1, (8, 2)), rng.uniform(0, 1, 8)
    Gb, gtb = d.position_batch(t, Q, Qd)
    Gdb, gtdb = d.acceleration_batch(t, Q, Qd)
    for k in range(8):
        G, gt = d.position(t[k], Q[k], Qd[k])
        Gd, gtd = d.acceleration(t[k], Q[k], Qd[k])
        assert np.allclose(Gb[k], G) and np.allclose(gtb[k], gt)
        assert np.allclose(Gdb[k], Gd) and np.allclose(gtdb[k], gtd)


# -- the editor --------------------------------------------------------------------------

def test_the_editor_colours_new_functions_and_lists_them_and_the_locals(qtbot):
    pytest.importorskip("PySide6")
    from dames_gui.editors.code_editor import CodeEditor
    from dames_gui.editors.highlighter import FUNCTION_ENTRIES, FUNCTIONS

    assert {"atan2", "hypot", "min", "max", "sign", "mod", "floor", "exp", "abs"} <= \
        set(FUNCTIONS)
    assert ("mod(a,b)", "a - b*floor(a/b): the sign of b, as Python's %") in FUNCTION_ENTRIES
    ed = CodeEditor()
    qtbot.addWidget(ed)
    ed.setPlainText("rr=atan2(ti(2),ti(1))\ntc(1)=rr*tm")
    ed.highlighter.set_locals(section_locals(ed.toPlainText(), "uscons"))

    def colour(line, col):
        for r in ed.document().findBlockByNumber(line).layout().formats():
            if r.start <= col < r.start + r.length:
                return r.format.foreground().color().name()
    fn, local, var = colour(0, 3), colour(0, 0), colour(1, 10)
    assert None not in (fn, local, var) and len({fn, local, var}) == 3
    assert colour(1, 6) == local       # the read of rr


def test_a_whole_model_runs_its_locals_in_drive_and_usload(tmp_path):
    """A damped pendulum of examples/ whose #drive and #usload use locals: through
    UserCode (the run's door) and `dames check`."""
    from dames_core.cli import main as dames
    from dames_core.lang import UserCode

    m = api.load(EXAMPLES / "ex1a-pendulum-free.dames")
    m.code.drive = "c=0.5\nw=tiv(1)\nif(w>0)\nf=-c*w\nelse\nf=-2*c*w\nendif\nfpc(1)=f\nreturn\n"
    m.code.usload = "g=9.81\nusl(2)=-g*max(tm,0.5)\nreturn\n"
    uc = UserCode.from_model(m)
    q, qd = np.array([0.2]), np.array([-0.4])
    assert uc.drives(0.0, q, qd).tolist() == [pytest.approx(0.4)]
    assert uc.loads(1.5, q, qd) == {2: pytest.approx(-9.81 * 1.5)}
    path = tmp_path / "locals.dames"
    api.save(m, path)
    assert dames(["check", str(path)]) == 0
    m.code.drive = "if(tm>0)\nf=1\nendif\nfpc(1)=f\nreturn\n"
    api.save(m, path)
    assert dames(["check", str(path)]) == 1
