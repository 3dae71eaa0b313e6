"""The deck reader and writer against deck-format.md and the eleven thesis decks."""
from __future__ import annotations

import re
import time

import numpy as np
import pytest

from conftest import THESIS_DECKS
from dames_core.errors import FileFormatError, ModelError
from dames_core.io import read_model, write_model
from dames_core.io.deck import MAX_COUNT, format_deck, parse_deck

DECKS = sorted(THESIS_DECKS.glob("*.dat"))

# (nel, nl, nco, nj, kd, ntf, nvm, npc) as printed in Appendix A (NOTES.md for the repairs)
COUNTS = {
    "ex1a": (1, 0, 1, 2, 1, 3, 0, 1), "ex1b": (1, 0, 1, 2, 1, 3, 0, 1),
    "ex1c": (1, 0, 1, 2, 1, 3, 0, 1), "ex2": (2, 0, 2, 3, 1, 6, 0, 2),
    "ex3": (8, 1, 7, 8, 1, 11, 0, 2), "ex4": (2, 0, 2, 3, 1, 1, 0, 0),
    "ex5": (9, 2, 6, 8, 1, 21, 0, 0), "ex6": (5, 1, 3, 5, 3, 12, 0, 1),
    "ex7": (7, 1, 5, 7, 3, 22, 0, 3), "ex8a": (31, 5, 15, 27, 3, 90, 0, 5),
    "ex8b": (31, 5, 15, 27, 3, 90, 0, 5),
}

# A small deck (thesis example 1) to damage in the error tests; line numbers matter.
GOOD = """\
; a pendulum
1 0 1 2 0.005 2.5 1 3 9.81 2.07e8 0 1
1 1.0 0 0.0 1 1 2 4 5 5 1 2 3
  0.0 0 0.0 0 1.0 1.0
1 0 0 0
2 1 0 1 1
1 -1.4 0 4 1 1
#uscons
ntc=0
return
#end
"""


def damaged(line: int, old: str, new: str, occurrence: int = 0) -> tuple:
    """GOOD with the ``occurrence``-th token ``old`` on ``line`` replaced; (text, column)."""
    lines = GOOD.splitlines()
    starts = [m.start() for m in re.finditer(r"[^\s,]+", lines[line - 1])
              if m.group() == old]
    col = starts[occurrence]
    lines[line - 1] = lines[line - 1][:col] + new + lines[line - 1][col + len(old):]
    return "\n".join(lines) + "\n", col + 1


def deck_error(text: str) -> FileFormatError:
    with pytest.raises(FileFormatError) as info:
        parse_deck(text, path="bad.dat")
    return info.value


def assert_at(err: FileFormatError, line: int, col: int, record: str, field: str | None):
    assert (err.line, err.column, err.record, err.field) == (line, col, record, field)
    where = f"bad.dat, line {line}, col {col}: {record}" + (f", field {field}" if field else "")
    assert str(err).startswith(where + ": "), str(err)


@pytest.mark.parametrize("path", DECKS, ids=lambda p: p.stem)
def test_every_thesis_deck_loads_with_its_counts(path):
    m = read_model(path)
    c = m.char
    key = path.stem.split("-")[0]
    assert (c.nel, c.nl, c.nco, c.nj, c.kd, c.ntf, c.nvm, c.npc) == COUNTS[key]
    assert [len(m.elements), len(m.loops), len(m.joints), len(m.variable_masses),
            len(m.primaries), len(m.estimates)] == [c.nel, c.nl, c.nj, c.nvm, c.npc,
                                                    c.nco - c.npc]
    assert [e.ne for e in m.elements] == list(range(1, c.nel + 1))
    assert [j.jn for j in m.joints] == list(range(1, c.nj + 1))
    assert m.code.uscons.strip().endswith("return")
    assert m.comments.startswith("DAMES deck -- thesis Example")
    assert m.source == str(path)


def test_thesis_values_are_read_as_printed(deck):
    ex1 = read_model(deck("ex1a"))
    assert ex1.primaries[0].ti == -1.4 and ex1.char.el == 207000000.0
    assert ex1.elements[0].N == (4, 5, 5, 1, 2, 3)
    ex7 = read_model(deck("ex7"))     # NOTES.md 4.2: npf = 0 with two elements must load
    p = ex7.primaries[0]
    assert (p.k, p.ti, p.npf, p.elements) == (3, 4.5124, 0, [1, 2])
    assert ex7.estimates == [3.5174, 2.6174]
    assert ex7.loops[0].elements == [3, 4, 5, -7]
    ex8 = read_model(deck("ex8a"))
    assert ex8.elements[3].alc == -60.0 and ex8.elements[4].cl == 9.5999998e-01
    assert ex8.joints[10].path == [30, 1, 2, 7, 8]
    ex6 = read_model(deck("ex6"))     # the clamp is kept verbatim in #uscons
    assert "if(ti(3)>45)\nti(3)=45.0\nendif\n" in ex6.code.uscons
    assert ex6.code.drive.startswith(";") and "fpc(1)" in ex6.code.drive


@pytest.mark.parametrize("path", DECKS, ids=lambda p: p.stem)
def test_deck_round_trip_is_exact(path, tmp_path):
    m = read_model(path)
    out = tmp_path / "again.dat"
    write_model(m, out)
    m2 = read_model(out)
    m2.source = m.source
    assert m2 == m
    assert out.read_text() == format_deck(m2)


def test_separators_wrapping_and_shared_lines():
    one_line = ("1,0,1,2, 0.005,2.5,1,3,9.81,2.07e8,0,1 1 1.0 0 0.0 1 1 2 4,5,5,1,2,3,0.0 0 0.0 "
                "0 1.0 1.0 1 0 0 0 2 1 0 1 1 1 -1.4 0 4 1 1\n#uscons\nntc=0\nreturn\n#end\n")
    a, b = parse_deck(GOOD), parse_deck(one_line)
    b.comments = a.comments
    assert a == b


def test_integral_fields_accept_integral_spellings():
    text, _ = damaged(3, "1", "1.0", occurrence=3)   # N4
    text = text.replace(" 4 5 5 ", " 4e0 5.0 5 ")
    e = parse_deck(text).elements[0]
    assert e.N == (4, 5, 5, 1, 2, 3) and all(type(n) is int for n in e.N)


@pytest.mark.parametrize("token, message", [
    ("3.5", "expected an integer, got '3.5'"),
    ("x", "expected an integer, got 'x'"),
])
def test_non_integer_in_integral_field(token, message):
    text, col = damaged(3, "1", token, occurrence=3)   # line 3, element 1, N4
    err = deck_error(text)
    assert_at(err, 3, col, "element 1", "N4")
    assert err.message == message


@pytest.mark.parametrize("token", ["1.0.0", "abc", "1_0", "0x10", "--1"])
def test_bad_token_in_real_field(token):
    text, col = damaged(3, "1.0", token)                # element 1, cl
    err = deck_error(text)
    assert_at(err, 3, col, "element 1", "cl")
    assert err.message == f"expected a number, got '{token}'"


def test_truncated_file_names_the_missing_record():
    lines = GOOD.splitlines()
    text = "\n".join(lines[:6] + lines[7:]) + "\n"       # drop the primary record
    err = deck_error(text)
    assert_at(err, 7, 1, "primary coordinate 1", "k")   # line 7 is now #uscons
    assert "unexpected end of the numeric data" in err.message
    cut = "\n".join(GOOD.splitlines()[:3]) + "\n"       # ends inside element 1, no code part
    err = deck_error(cut)
    assert_at(err, 3, 1, "element 1", "gic")
    assert "the file ends" in err.message


def test_extra_numbers_before_the_code_part():
    text = GOOD.replace("1 -1.4 0 4 1 1", "1 -1.4 0 4 1 1 7 8")
    err = deck_error(text)
    assert_at(err, 7, 16, "end of the numeric data", None)
    assert "2 extra number(s)" in err.message and "'7'" in err.message


@pytest.mark.parametrize("field, value, message", [
    ("nel", str(MAX_COUNT + 1), f"nel = {MAX_COUNT + 1} is more than DAMES can hold"),
    ("nel", "10000000000000000000000", "is more than DAMES can hold"),
    ("nj", "-1", "nj = -1 cannot be negative"),
    ("npc", "2", "npc = 2 is more than nco = 1"),
])
def test_absurd_counts_are_refused_at_once(field, value, message):
    names = "nel nl nco nj dt tt kd ntf gr el nvm npc".split()
    tokens = GOOD.splitlines()[1].split()
    tokens[names.index(field)] = value
    line = " ".join(tokens)
    text = GOOD.replace(GOOD.splitlines()[1], line)
    col = len(" ".join(tokens[:names.index(field)] + [""])) + 1
    start = time.perf_counter()
    err = deck_error(text)
    assert time.perf_counter() - start < 0.5      # refused before allocating anything
    assert_at(err, 2, col, "characteristic record", field)
    assert message in err.message


@pytest.mark.parametrize("token, message", [
    ("nan", "expected a finite number, got 'nan'"),
    ("-Inf", "expected a finite number, got '-Inf'"),
    ("1e999", "the number '1e999' is too large"),
])
def test_non_finite_numbers(token, message):
    text, col = damaged(2, "9.81", token)               # gr
    err = deck_error(text)
    assert_at(err, 2, col, "characteristic record", "gr")
    assert err.message == message


def test_nested_record_fields_are_named():
    text, col = damaged(6, "1", "q", occurrence=2)      # joint 2, path element p1
    assert_at(deck_error(text), 6, col, "joint 2", "p1")
    text, col = damaged(7, "-1.4", "?")                 # primary 1, ti
    assert_at(deck_error(text), 7, col, "primary coordinate 1", "ti")


def test_code_sections_are_kept_verbatim_and_absent_ones_are_empty():
    code = ("#drive\n; the torque\nfpc(1)=0.5*6.264184*tiv(1)\t ; damped\nreturn\n#end\n"
            "\n; between sections\n#uscons  ; the constraints\nntc=0\n\nreturn\n#END\n")
    m = parse_deck(GOOD.split("#uscons")[0] + code)
    assert m.code.drive == "; the torque\nfpc(1)=0.5*6.264184*tiv(1)\t ; damped\nreturn\n"
    assert m.code.uscons == "ntc=0\n\nreturn\n"
    assert m.code.usload == ""


@pytest.mark.parametrize("code, line, message", [
    ("#uscons\nntc=0\nreturn\n", 8, "#uscons has no #end"),
    ("#uscons\nreturn\n#end\n#uscons\n#end\n", 11, "a second #uscons section"),
    ("#uscons\nreturn\n#usload\n#end\n", 10, "#uscons (line 8) has no #end before #usload"),
    ("#uscons\nreturn\n#end\nfpc(1)=0\n", 11, "'fpc(1)=0' is outside any code section"),
])
def test_code_part_errors(code, line, message):
    err = deck_error(GOOD.split("#uscons")[0] + code)
    assert err.line == line and err.column == 1
    assert message in err.message


def test_comments_and_title_round_trip():
    m = parse_deck(GOOD)
    assert m.comments == "a pendulum" and m.title == ""
    m.title = "Simple pendulum"
    m.comments = "first line\n\n    indented line"
    text = format_deck(m)
    assert text.startswith("; title: Simple pendulum\n; first line\n;\n;     indented line\n")
    assert parse_deck(text) == m


def test_reals_are_written_exactly():
    m = parse_deck(GOOD)
    m.char.dt = 0.1 + 0.2
    m.elements[0].cl = 1e-300
    m.primaries[0].ti = -2.8048001e+02
    m.joints[1].xma = 1 / 3
    back = parse_deck(format_deck(m))
    assert (back.char.dt, back.elements[0].cl, back.primaries[0].ti, back.joints[1].xma) == \
           (0.1 + 0.2, 1e-300, -2.8048001e+02, 1 / 3)


def test_writer_refuses_a_model_whose_counts_would_not_read_back(tmp_path):
    m = parse_deck(GOOD)
    m.char.nel = 2
    m.estimates = [0.5]
    target = tmp_path / "x.dat"
    with pytest.raises(ModelError) as info:
        write_model(m, target)
    fields = {(p.record, p.field) for p in info.value.problems}
    assert fields == {("characteristic", "nel"), ("estimates", None)}
    assert not target.exists()
    m = parse_deck(GOOD)
    m.elements[0].N = (4, 5, 5.5, 1, 2, 3)
    m.joints[1].xma = float("nan")
    m.primaries[0].npf = True
    with pytest.raises(ModelError) as info:
        format_deck(m)
    assert {(p.record, p.number, p.field) for p in info.value.problems} == \
        {("element", 1, "N3"), ("joint", 2, "xma"), ("primary", 1, "npf")}


def test_crlf_bom_and_latin1_decks_read(tmp_path):
    p = tmp_path / "dos.dat"
    p.write_bytes(b"\xef\xbb\xbf" + GOOD.replace("\n", "\r\n").encode())
    assert read_model(p).code.uscons == "ntc=0\nreturn\n"
    p.write_bytes(GOOD.replace("a pendulum", "Pendel f\xfcr Tests").replace("1 0 0 0\n",
                  "1 0 0 0\n\x0c\n").encode("latin-1"))     # a DOS page break: not a line end
    text, col = damaged(7, "-1.4", "?")
    assert_at(deck_error(text.replace("1 0 0 0\n", "1 0 0 0 \x0c\n")), 7, col,
              "primary coordinate 1", "ti")
    assert read_model(p).comments == "Pendel f\u00fcr Tests"


# -- the numbers read at once (issue 23) ------------------------------------------------------

def in_order(text: str, monkeypatch):
    """``parse_deck`` with the arrays' reading turned off: every number one by one, as the
    reference reading the arrays must agree with."""
    from dames_core.io import deck as deck_module

    def irregular(*_):
        raise deck_module._Irregular
    with monkeypatch.context() as m:
        m.setattr(deck_module, "_values", irregular)
        return parse_deck(text)


def frame_deck(freedoms: int = 300) -> str:
    from bench import frames
    return format_deck(frames.frame_model(*frames.frame_size(freedoms)))


#: GOOD with a variable mass (no thesis deck has one)
WITH_MASS = GOOD.replace("2.07e8 0 1", "2.07e8 1 1").replace(
    "2 1 0 1 1\n", "2 1 0 1 1\n2 1 1 0.5\n")


@pytest.mark.parametrize("path", DECKS + ["frame", "variable mass"],
                         ids=lambda p: p if isinstance(p, str) else p.stem)
def test_the_arrays_read_what_the_numbers_one_by_one_read(path, monkeypatch):
    text = {"frame": frame_deck, "variable mass": lambda: WITH_MASS}[path]() \
        if isinstance(path, str) else path.read_text(encoding="latin-1")
    fast, slow = parse_deck(text), in_order(text, monkeypatch)
    assert fast == slow
    assert dict(fast.locations.items()) == dict(slow.locations.items())
    for a, b in zip(fast.elements, slow.elements):       # ints stay ints, reals floats
        assert [type(v) for v in a.values()] == [type(v) for v in b.values()]
    assert len(fast.variable_masses) == (path == "variable mass")


def test_the_separators_are_the_white_space_of_str_split():
    from dames_core.io.deck import _SEPARATOR
    white = [c for c in range(0x110000) if chr(c).isspace()]
    assert max(white) < _SEPARATOR.size - 1
    assert sorted(np.flatnonzero(_SEPARATOR).tolist()) == sorted(white + [ord(",")])


def test_unicode_separators_and_comments_keep_lines_and_columns(monkeypatch):
    """A deck that is not Latin-1 (an em space, a comment with an arrow) reads as the
    plain one, every token where it stands."""
    text = GOOD.replace("; a pendulum", "; a pendulum → swings").replace(
        "1 1.0 0 0.0", "1\u20031.0\u00a00\u30000.0")
    m = parse_deck(text)
    plain = parse_deck(GOOD)
    plain.comments = m.comments
    assert m == plain
    assert dict(m.locations.items()) == dict(in_order(text, monkeypatch).locations.items())
    assert m.locations[("element", 1, "alc")] == (3, 9)     # '1 1.0 0 0.0': the 4th token
    # other scripts' digits are digits to the deck format (its \d), and to float()
    text = text.replace("1\u20031.0", "1\u2003\u0661.\u0665", 1)
    m, slow = parse_deck(text), in_order(text, monkeypatch)
    assert m == slow and m.elements[0].cl == 1.5
    with pytest.raises(FileFormatError) as info:         # a lone surrogate is a bad token
        parse_deck(text.replace("2 1 0 1 1", "2 1 0 \ud800 1"))
    assert (info.value.line, info.value.column, info.value.field) == (6, 7, "npe")


def test_long_integers_keep_every_digit():
    big = 2 ** 63 + 1                        # beyond a float's exact integers and int64
    m = parse_deck(GOOD.replace("2 1 0 1 1", f"{big} 1 0 1 1"))
    assert m.joints[1].jn == big and type(m.joints[1].jn) is int


@pytest.mark.parametrize("where", ["an element's cl", "a joint's path", "a path's count"])
def test_an_error_deep_in_a_large_deck_is_placed(where, monkeypatch):
    """The first bad number of a large deck at its line and column, read number by
    number from its record only (the records before it are good: the arrays say so)."""
    from dames_core.io import deck as deck_module
    read = []
    original = deck_module._read_record
    monkeypatch.setattr(deck_module, "_read_record",
                        lambda nums, cls, label: read.append(label) or original(nums, cls, label))
    lines = frame_deck(3000).splitlines()
    if where == "an element's cl":
        i = len(lines) // 3                               # an element record's line
        ne, cl, *rest = lines[i].split()
        lines[i] = " ".join([ne, "1.0.0", *rest])
        want = (i + 1, len(ne) + 2, f"element {ne}", "cl", "expected a number, got '1.0.0'")
    else:
        i = lines.index(next(ln for ln in lines if ln.startswith("; --- joint records"))) + 40
        jn, xma, xmoi, npe, p1 = lines[i].split()         # joint 40: 'jn xma xmoi 1 path'
        if where == "a joint's path":
            lines[i] = " ".join([jn, xma, xmoi, npe, "x"])
            want = (i + 1, len(" ".join([jn, xma, xmoi, npe])) + 2, "joint 40", "p1",
                    "expected an integer, got 'x'")
        else:
            lines[i] = " ".join([jn, xma, xmoi, "-1", p1])
            want = (i + 1, len(" ".join([jn, xma, xmoi])) + 2, "joint 40", "npe",
                    "npe = -1 cannot be negative")
    err = deck_error("\n".join(lines) + "\n")
    assert (err.line, err.column, err.record, err.field, err.message) == want
    assert read == ["characteristic record", want[2]]


def test_the_writer_takes_numpy_numbers_and_integral_floats_as_before():
    """Numbers that are not Python's own (numpy's, 3.0 in an integral field) take the
    writer's number-by-number check, and are written as the plain ones are."""
    m = parse_deck(GOOD)
    plain = format_deck(m)
    m.elements[0].N = (np.int64(4), 5, 5.0, 1, 2, 3)
    m.joints[1].xma = np.float64(m.joints[1].xma)
    m.joints[1].path = [np.int32(1)]
    assert format_deck(m) == plain


def test_the_writer_writes_a_large_deck_as_record_by_record():
    from bench import frames
    from dames_core.io.deck import _record_line
    from dames_core.model import RECORD_LISTS
    m = frames.frame_model(*frames.frame_size(300))
    lines = format_deck(m).splitlines()
    want = [_record_line(r) for key in RECORD_LISTS for r in getattr(m, key)]
    assert [ln for ln in lines if ln in set(want)] == want


def test_a_good_deck_is_read_at_once(monkeypatch):
    """No good deck pays for the number-by-number reading (kept for bad ones)."""
    from dames_core.io import deck as deck_module

    def refused(*_):
        raise AssertionError("read number by number")
    monkeypatch.setattr(deck_module, "_lists_in_order", refused)
    for text in [p.read_text(encoding="latin-1") for p in DECKS] + [frame_deck(), WITH_MASS]:
        parse_deck(text)
    with pytest.raises(AssertionError):
        parse_deck(GOOD.replace("1.0", "x", 1))
