"""The expression language's grammar (thesis 4.2 rules 1-9) and its compile errors."""
from __future__ import annotations

import ast
import math

import pytest

from dames_core.errors import LanguageError
from dames_core.lang import compile_section, parse_section


def run(text, section="uscons", M=3, npc=2, ti=(1.0, 2.0, 3.0), tm=0.0, nst=1):
    c = compile_section(text, section, M=M, npc=npc)
    return c.run(ti, [0.0] * len(ti), [0.0] * len(ti), tm, nst)


def value(expr, **kw):
    """The value of one expression, assigned to tc(1)."""
    return run(f"tc(1)={expr}", **kw)["tc"][1]


def error(text, section="uscons", M=3, npc=2) -> LanguageError:
    with pytest.raises(LanguageError) as info:
        compile_section(text, section, M=M, npc=npc)
    return info.value


def errors(text, section="uscons", M=3, npc=2) -> list:
    return parse_section(text, section, M, npc)[1]


# -- rules 1, 3, 4, 5: comments, assignments, one statement a line, arrays -------------------

def test_comments_blank_lines_and_trailing_comments_are_ignored():
    out = run("; a comment\n\n   ntc=1 ; trailing\n;ntc=5\nnsc=2")
    assert out["ntc"] == 1.0 and out["nsc"] == 2.0


def test_two_statements_on_one_line_is_an_error_at_the_second():
    e = error("nsc=1 ntc=2")
    assert (e.section, e.line, e.column) == ("uscons", 1, 7)
    assert "one statement a line" in e.message


def test_array_assignment_with_one_and_two_indices_and_index_expressions():
    out = run("ptc(1,2)=-1.0\ntc(1)=110.-5*tm-ti(1)\npsc(2-1,1+2)=4\ntc(ti(2))=7", tm=2.0)
    assert out["ptc"] == {(1, 2): -1.0}
    assert out["tc"] == {1: 110 - 10 - 1.0, 2: 7.0}
    assert out["psc"] == {(1, 3): 4.0}


def test_names_are_case_insensitive():
    out = run("NTC=1\nIf(TM>=0)\nTc(1)=Ti(1)*PI\nEndIf\nGoTo 5\nntc=9\n5:", tm=1.0)
    assert out["ntc"] == 1.0 and out["tc"][1] == pytest.approx(math.pi)


def test_numbers_in_every_thesis_form():
    assert value("550.") == 550 and value(".0762") == 0.0762
    assert value("9.9999998e-03") == 9.9999998e-03 and value("2E2") == 200
    assert value("1.5e+1") == 15


# -- rule 8: operators and their priority --------------------------------------------------

@pytest.mark.parametrize("expr, expected", [
    ("2+3*4", 14), ("(2+3)*4", 20), ("8/4/2", 1), ("2-3-4", -5), ("2-(3-4)", 3),
    ("-2*3", -6), ("2*-3", -6), ("-3-2", -5), ("--2", 2), ("-(2+3)", -5), ("+4-1", 3),
    ("2*3/4", 1.5), ("12/(2*3)", 2), ("1-2*3+4", -1), ("-ti(1)*2", -2),
])
def test_arithmetic_precedence_and_unary_minus(expr, expected):
    assert value(expr) == pytest.approx(expected)


@pytest.mark.parametrize("cond, expected", [
    ("1=1 | 1=2 & 1=2", True),     # & binds tighter: 1=1 | (false & false)
    ("(1=1 | 1=2) & 1=2", False),
    ("1<>2", True), ("2<=2", True), ("3>=4", False), ("1<2", True), ("2>1", True),
    ("(tm>=0) & (tm<=.25)", True), ("tm>.25 & tm<.5", False),
])
def test_conditions_and_the_and_or_priority(cond, expected):
    out = run(f"tc(1)=0\nif({cond})\ntc(1)=1\nendif", tm=0.1)
    assert out["tc"][1] == (1.0 if expected else 0.0)


def test_comparisons_cannot_be_chained():
    assert "chained" in error("if(1<2<3)\nendif").message


# -- rule 9: functions --------------------------------------------------------------------

@pytest.mark.parametrize("expr, expected", [
    ("power(2,3)", 8.0), ("power(2*pi/360,2)", (2 * math.pi / 360) ** 2), ("sqr(3)", 9.0),
    ("sqrt(16)", 4.0), ("log(exp(2))", 2.0), ("log(1)", 0.0), ("abs(-3)", 3.0),
    ("cos(0)", 1.0), ("sin(pi/2)", 1.0), ("tan(pi/4)", 1.0), ("acos(1)", 0.0),
    ("asin(1)", math.pi / 2), ("atan(1)", math.pi / 4), ("exp(0)", 1.0),
])
def test_functions(expr, expected):
    assert value(expr) == pytest.approx(expected, abs=1e-15)


def test_function_argument_counts_are_checked():
    assert "takes 2 arguments, got 1" in error("tc(1)=power(2)").message
    assert "takes 1 argument, got 2" in error("tc(1)=cos(1,2)").message
    assert "is a function" in error("tc(1)=cos").message
    assert "is a function" in error("cos=1").message


# -- rule 2: names, sections, read-only ---------------------------------------------------

def test_unknown_name_suggests_the_closest():
    e = error("ntc=1\ntcc(1)=2")
    assert (e.line, e.column) == (2, 1)
    assert "unknown name 'tcc'" in e.message and "did you mean 'tc'" in e.message
    assert "'sin'" in error("tc(1)=sinn(1)").message


@pytest.mark.parametrize("text, section, words", [
    ("tm=1", "uscons", "read-only"), ("pi=3", "uscons", "read-only"),
    ("nst=2", "uscons", "read-only"), ("tia(1)=0", "uscons", "read-only"),
    ("ti(1)=0", "drive", "read-only except in #uscons"),
    ("tiv(1)=0", "usload", "read-only except in #uscons"),
    ("usl(1)=0", "uscons", "belongs to #usload"), ("fpc(1)=0", "usload", "belongs to #drive"),
    ("tc(1)=0", "drive", "belongs to #uscons"), ("fpc(1)=tc(1)", "drive", "belongs to #uscons"),
    ("ntc=1", "usload", "belongs to #uscons"),
])
def test_writing_read_only_names_and_section_permissions(text, section, words):
    e = error(text, section)
    assert words in e.message and e.section == section and e.line == 1


def test_each_section_writes_its_outputs():
    assert run("usl(36)=10\nusl(37)=-5", "usload")["usl"] == {36: 10.0, 37: -5.0}
    assert run("fpc(1)=(0.370-ti(1))*100.0", "drive")["fpc"][1] == pytest.approx(-63.0)
    out = run("if(ti(3)>2)\nti(3)=2\nendif\ntiv(1)=5")
    assert out["ti"][2] == 2.0 and out["tiv"][0] == 5.0


@pytest.mark.parametrize("text, words", [
    ("tc(1)=ti(1,2)", "ti needs 1 index"), ("ptc(1)=0", "ptc needs 2 indices"),
    ("tc(1)=tm(1)", "tm takes no index"), ("tc(1)=ti", "ti needs 1 index"),
    ("tc=1", "tc needs 1 index"), ("ntc(1)=1", "ntc takes no index"),
])
def test_wrong_number_of_indices(text, words):
    assert words in error(text).message


@pytest.mark.parametrize("text, section, words", [
    ("tc(1)=ti(4)", "uscons", "coordinate 4 does not exist (there are 3)"),
    ("ptc(1,5)=1", "uscons", "coordinate 5 does not exist"),
    ("fpc(3)=1", "drive", "there are 2 primary coordinates"),
    ("tc(0)=1", "uscons", "whole number from 1 up"), ("tc(1.5)=1", "uscons", "whole number"),
])
def test_constant_indices_are_checked_when_compiling(text, section, words):
    assert words in error(text, section).message


def test_types_numbers_versus_conditions():
    assert "must be a condition" in error("if(tm)\nendif").message
    assert "must be a number" in error("tc(1)=tm>1").message
    assert "must be a condition" in error("if((tm>1) & 2)\nendif").message
    assert "must be a number" in error("tc(1)=(tm>1)+1").message


# -- rules 6, 7: goto, labels, if/else/endif -----------------------------------------------

def test_goto_to_a_missing_label():
    e = error("goto 30\n10:\n20:")
    assert (e.line, e.column) == (1, 1)
    assert "no label 30:" in e.message and "10:, 20:" in e.message


def test_duplicate_label():
    e = error("10:\nntc=1\n10:")
    assert e.line == 3 and "defined twice (first at line 1)" in e.message


def test_label_must_not_be_inside_an_if_block():
    assert "labels must stand outside" in error("if(tm>0)\n10:\nendif").message


@pytest.mark.parametrize("text, line, words", [
    ("if(tm>0)\nntc=1", 1, "has no endif"), ("endif", 1, "endif without a matching if"),
    ("else", 1, "else without a matching if"),
    ("if(tm>0)\nelse\nelse\nendif", 3, "a second else for the if at line 1"),
    ("ntc=1\nif(tm>0)\nif(tm>1)\nendif", 2, "has no endif"),
])
def test_unbalanced_if_else_endif(text, line, words):
    e = error(text)
    assert e.line == line and words in e.message


def _branches(text):
    """tc(1) at tm = 0 (A true), 1 (B true), 2 (neither)."""
    return [run(text, tm=t)["tc"][1] for t in (0.0, 1.0, 2.0)]


def test_else_if_with_its_own_endifs_is_plain_nesting():
    # the repaired thesis form: the statement after the inner endif is still in the else
    text = "if(tm=0)\ntc(1)=1\nelse\nif(tm=1)\ntc(1)=2\nendif\ntc(1)=tc(1)+10\nendif"
    assert _branches(text) == [1, 12, 10]


def test_else_if_sharing_one_endif_closes_the_chain():
    # the thesis's Example 3 form: one endif ends the whole else-if chain
    text = "if(tm=0)\ntc(1)=1\nelse\n; a comment between\nif(tm=1)\ntc(1)=2\nendif\n" \
           "tc(1)=tc(1)+10"
    assert _branches(text) == [11, 12, 10]


def test_a_long_else_if_chain_takes_only_the_endifs_it_lacks():
    text = ("if(tm=0)\ntc(1)=1\nelse\nif(tm=1)\ntc(1)=2\nelse\nif(tm=2)\ntc(1)=3\nendif\n"
            "tc(1)=tc(1)+10\nendif")
    # 3 ifs, 2 endifs: the first endif closes the two inner ifs, the second the outer
    assert _branches(text) == [1, 12, 13]


def test_an_if_not_straight_after_else_is_not_chained():
    e = error("if(tm=0)\ntc(1)=1\nelse\ntc(1)=5\nif(tm=1)\ntc(1)=2\nendif")
    assert e.line == 1 and "has no endif" in e.message


def test_all_errors_of_a_section_are_reported_in_order():
    errs = errors("tcc(1)=1\nntc=\ngoto 7\ntm=1")
    assert [e.line for e in errs] == [1, 2, 3, 4]


# -- syntax errors say what was expected -------------------------------------------------

@pytest.mark.parametrize("text, words", [
    ("tc(1)=", "expected a number, a name or '('"), ("tc(1)=2+", "expected a number"),
    ("tc(1)=(2", "expected ')'"), ("goto", "goto needs a label number"),
    ("goto x", "goto needs a label number"), ("10.5:", "a label is a whole number"),
    ("if tm>0", "if(condition)"), ("tc(1) 2", "expected '=' (an assignment)"),
    ("tc(1)=2 3", "expected the end of the line"), ("tc(1)==2", "expected a number"),
    ("tc(1)=1e999", "too large"), ("return 5", "end of the line after return"),
])
def test_syntax_errors_say_what_was_expected(text, words):
    assert words in error(text).message


# -- nothing but the language gets through ----------------------------------------------

@pytest.mark.parametrize("text, words", [
    ("tc(1)=__import__('os')", "'_'"), ("tc(1)=ti.real", "'.'"),
    ("tc(1)=a.b", "'.'"), ('tc(1)="x"', "no strings"), ("tc(1)='x'", "no strings"),
    ("tc(1)=lambda", "unknown name 'lambda'"), ("tc(1)=eval(1)", "unknown name 'eval'"),
    ("exec(1)=1", "unknown name 'exec'"), ("tc(1)=exec", "unknown name 'exec'"),
    ("tc(1)=ti[1]", "round brackets"),
    ("tc(1)=2^3", "power(x,y)"), ("tc(1)=1 # x", "section directive"),
    ("#usload", "is its #end missing"), ("tc(1)=open(1)", "unknown name 'open'"),
])
def test_injection_attempts_are_language_errors(text, words):
    assert words in error(text).message


@pytest.mark.parametrize("expr", ["(" * 5000 + "1" + ")" * 5000, "-" * 5000 + "1",
                                  "+".join(["1"] * 5000), "sqr(" * 3000 + "1" + ")" * 3000],
                         ids=["brackets", "signs", "long sum", "calls"])
def test_very_deep_or_long_expressions_are_language_errors(expr):
    with pytest.raises(LanguageError, match="nested|too long"):
        compile_section(f"tc(1)={expr}", "uscons", M=3)


def test_deeply_nested_ifs_are_a_language_error():
    text = "if(tm>0)\n" * 40 + "endif\n" * 40
    assert "nested more than" in error(text).message


def test_the_generated_python_holds_only_our_own_names():
    text = ("ntc=1\nif((tm>=0) & (tm<.5) | nst=2)\ntc(1)=sqrt(abs(ti(1)))/power(2,tiv(2))\n"
            "else\nptc(1,ti(1))=-log(2)\nendif\ngoto 9\n9:\nreturn")
    c = compile_section(text, "uscons", M=3)
    for src in (c.source, c.checked_source):
        names = {n.id for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Name)}
        assert all(n.startswith("_") or n == "len" for n in names), names
        assert not [n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.Attribute)]
