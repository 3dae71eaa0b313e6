"""Running compiled sections: control flow, state writes and every run-time error."""
from __future__ import annotations

import math
import time

import pytest

from dames_core.errors import EvaluationError
from dames_core.lang import MAX_JUMPS, compile_section


def section(text, name="uscons", M=3, npc=2):
    return compile_section(text, name, M=M, npc=npc)


def run(text, tm=0.0, ti=(1.0, 2.0, 3.0), nst=1, **kw):
    return section(text, **kw).run(ti, [0.0] * len(ti), [0.0] * len(ti), tm, nst)


def failure(text, tm=0.5, ti=(1.0, 2.0, 3.0), **kw) -> EvaluationError:
    with pytest.raises(EvaluationError) as info:
        run(text, tm=tm, ti=ti, **kw)
    e = info.value
    assert e.time == tm and f"tm = {tm!r}" in e.message
    return e


# -- control flow -----------------------------------------------------------------------

def test_goto_skips_forward_and_nst_selects_the_acceleration_part():
    text = "ntc=1\nif(nst=2)\ngoto 10\nendif\ntc(1)=1\ngoto 20\n10:\ndpttc(1)=2\n20:\nreturn"
    pos, acc = run(text, nst=1), run(text, nst=2)
    assert pos["tc"] == {1: 1.0} and pos["dpttc"] == {}
    assert acc["tc"] == {} and acc["dpttc"] == {1: 2.0}


def test_a_backward_goto_loops_until_its_condition_fails():
    out = run("tc(1)=0\n10:\ntc(1)=tc(1)+1\nif(tc(1)<5)\ngoto 10\nendif")
    assert out["tc"][1] == 5.0


def test_return_ends_the_section_and_end_ends_the_text():
    out = run("ntc=1\nif(tm>1)\nreturn\nendif\nntc=2\n#end\nntc=3 this is not code", tm=2.0)
    assert out["ntc"] == 1.0
    assert run("ntc=1\nif(tm>1)\nreturn\nendif\nntc=2\n#end\nignored", tm=0.0)["ntc"] == 2.0


def test_a_header_line_of_the_same_section_is_accepted():
    assert run("#uscons\nntc=4\nreturn\n#end")["ntc"] == 4.0


def test_outputs_are_readable_after_writing_and_zero_before():
    out = run("tc(2)=tc(1)+3\ntc(1)=tc(2)*2\nptc(1,1)=ptc(1,2)")
    assert out["tc"] == {1: 6.0, 2: 3.0} and out["ptc"] == {(1, 1): 0.0}


def test_writes_to_ti_and_tiv_change_the_callers_lists():
    sec = section("if(ti(3)>45)\nti(3)=45.0\nendif\ntiv(1)=-tiv(1)")
    ti, tiv = [0.5, 6.0, 50.0], [2.0, 0.0, 0.0]
    sec(ti, tiv, [0.0] * 3, 0.0, 1.0)
    assert ti == [0.5, 6.0, 45.0] and tiv == [-2.0, 0.0, 0.0]


def test_computed_indices():
    out = run("ntc=2\ntc(nst+1)=ti(nst)\nptc(nst,ti(2)+1)=1", nst=1)
    assert out["tc"] == {2: 1.0} and out["ptc"] == {(1, 3): 1.0}


def test_the_fast_and_the_checked_code_agree():
    text = ("ntc=2\nif((tm>=0) & (tm<.5))\ntc(1)=sqrt(ti(1))*sin(tm)/power(ti(2),2)\nelse\n"
            "tc(1)=log(ti(3))-acos(tm/10)\nendif\ntc(2)=atan(ti(1))-exp(-tm)+abs(-tm)*sqr(2)")
    sec = section(text)
    for tm in (0.1, 0.7, 3.0):
        fast = sec([1.5, 2.5, 3.5], [0.0] * 3, [0.0] * 3, tm, 1.0)
        checked = sec.explain([1.5, 2.5, 3.5], [0.0] * 3, [0.0] * 3, tm, 1.0)
        assert fast == checked
        assert fast[sec.slot["tc"]][2] == pytest.approx(
            math.atan(1.5) - math.exp(-tm) + 4 * tm, rel=1e-15)


def test_an_evaluation_of_example_4s_uscons_takes_microseconds():
    from models import deck_sections
    sec = section(deck_sections("ex4")["uscons"], M=2, npc=0)
    ti, tiv, tia = [0.03, 0.1], [0.0, 0.0], [0.0, 0.0]
    for nst in (1.0, 2.0):
        n = 20000
        t0 = time.perf_counter()
        for _ in range(n):
            sec(ti, tiv, tia, 0.3, nst)
        us = (time.perf_counter() - t0) / n * 1e6
        print(f"Example 4 #uscons, nst = {nst:g}: {us:.2f} us per evaluation")
        assert us < 50   # measured about 2-3 us; the bound allows a loaded machine


# -- run-time errors: where, which values, which time ------------------------------------

def test_division_by_zero_names_the_operation_and_its_values():
    e = failure("ntc=1\ntc(1)=2*ti(1)/(tm-0.5)")
    assert (e.section, e.line, e.column) == ("uscons", 2, 14)
    assert "division by zero: 2.0 / 0.0" in e.message


@pytest.mark.parametrize("expr, words", [
    ("sqrt(tm-1)", "sqrt(-0.5): the square root of a negative number"),
    ("log(tm-0.5)", "log(0.0): the logarithm of zero"),
    ("log(-tm)", "log(-0.5): the logarithm of a negative number"),
    ("acos(tm*4)", "acos(2.0): the argument must lie between -1 and 1"),
    ("asin(-tm*4)", "asin(-2.0): the argument must lie between -1 and 1"),
    ("power(-8,tm)", "power(-8.0, 0.5): cannot raise"),
    ("power(0,-tm)", "power(0.0, -0.5): cannot raise"),
    ("exp(tm*2000)", "exp(1000.0): the result is too large"),
])
def test_domain_errors_name_the_function_and_its_argument(expr, words):
    e = failure(f"ntc=1\ntc(1)=1+{expr}")
    assert e.line == 2 and e.column == 9 and words in e.message


def test_a_value_that_overflows_to_infinity_or_nan_is_an_error():
    e = failure("tc(1)=ti(1)\ntc(2)=1e308*(tm+10)-1e308*(tm+10)")
    assert e.line == 2 and "not a finite number" in e.message
    e = failure("ti(1)=1e308*(tm+10)", )
    assert e.line == 1 and "inf" in e.message


@pytest.mark.parametrize("text, tm, words", [
    ("tc(1)=ti(tm)", 0.5, "the index 0.5 is not a whole number"),
    ("tc(1)=ti(tm)", 7.0, "the index 7 is out of range 1..3"),
    ("tc(tm)=1", -1.0, "not a whole number from 1 up"),
    ("ptc(1,tm)=1", 4.0, "out of range 1..3"),
])
def test_computed_index_errors(text, tm, words):
    e = failure(text, tm=tm)
    assert e.line == 1 and words in e.message


def test_a_computed_fpc_index_beyond_npc():
    e = failure("fpc(tm)=1", tm=3.0, name="drive")
    assert "out of range 1..2" in e.message and e.section == "drive"


def test_an_endless_goto_loop_is_stopped():
    e = failure("ntc=1\n10:\ntc(1)=1\ngoto 10")
    assert (e.line, e.column) == (4, 1)
    assert f"more than {MAX_JUMPS} gotos" in e.message and "endlessly" in e.message


def test_an_error_leaves_the_state_as_it_was_before_the_failing_run():
    sec = section("ti(1)=5\ntc(1)=1/(tm-1)")
    ti = [1.0, 2.0, 3.0]
    with pytest.raises(EvaluationError):
        sec(ti, [0.0] * 3, [0.0] * 3, 1.0, 1.0)
    assert ti[1:] == [2.0, 3.0]    # the checked re-run started from the saved state
