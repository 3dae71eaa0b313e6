"""Random text never escapes as anything but the language's own errors, and the fast
and the checked compiled code always agree."""
from __future__ import annotations

import math

from hypothesis import HealthCheck, given, settings, strategies as st

from dames_core.errors import EvaluationError, LanguageError
from dames_core.lang import compile_section

ATOMS = ["ti(1)", "ti(2)", "tiv(1)", "tm", "nst", "pi", "2", ".5", "1e3", "0", "tc(1)",
         "ptc(1,2)"]
FUNCS = ["cos", "sin", "tan", "acos", "asin", "atan", "log", "sqr", "sqrt", "exp", "abs"]


def expressions():
    leaf = st.sampled_from(ATOMS)
    return st.recursive(leaf, lambda sub: st.one_of(
        st.tuples(sub, st.sampled_from("+-*/"), sub).map(lambda t: f"({t[0]}{t[1]}{t[2]})"),
        st.tuples(st.sampled_from(FUNCS), sub).map(lambda t: f"{t[0]}({t[1]})"),
        st.tuples(sub, sub).map(lambda t: f"power({t[0]},{t[1]})"),
        sub.map(lambda e: f"-{e}")), max_leaves=12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(expr=expressions(), cond=expressions(), tm=st.floats(-3, 3), x=st.floats(-2, 2))
def test_fast_and_checked_code_agree_or_fail_the_same_way(expr, cond, tm, x):
    text = f"ntc=1\nif({cond}>0)\ntc(1)={expr}\nelse\nptc(1,2)={expr}*2\nendif"
    sec = compile_section(text, "uscons", M=2)
    args = ([x, 0.5], [0.25, -1.0], [0.0, 0.0], tm, 1.0)
    try:
        fast = sec(*args)
    except EvaluationError as e:
        assert e.line in (2, 3, 5) and e.column is not None and "tm =" in e.message
        return
    checked = sec.explain(*args)
    assert fast == checked
    for d in fast[sec.slot["tc"]], fast[sec.slot["ptc"]]:
        assert all(math.isfinite(v) for v in d.values())


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="tipcmnsgoe()=+-*/<>&|;:.,0123456789 _'\"#[]^!\nlfdr", max_size=60))
def test_any_text_gives_a_section_or_a_language_error(text):
    try:
        sec = compile_section(text, "uscons", M=2)
    except LanguageError as e:
        assert e.section == "uscons" and e.message
        return
    try:
        sec.run([0.1, 0.2], tm=0.3)
    except EvaluationError as e:
        assert e.section == "uscons"
