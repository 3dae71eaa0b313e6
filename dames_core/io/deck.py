"""The thesis's input deck (``.dat``), exactly as docs/deck-format.md says.

Numeric part: numbers separated by white space and/or commas, ``;`` comments,
read by count in record order (records may wrap lines or share them).  Code
part: from the first line whose first token is a section header (``#uscons``,
``#usload``, ``#drive``), each section ending at ``#end`` and kept verbatim.

Beyond the format, two comment conventions keep a round trip lossless: the
comment lines before the first number become ``Model.comments`` (the writer's
own ``; --- characteristic record`` header excepted), and a first comment line
``; title: ...`` carries ``Model.title``.
"""
from __future__ import annotations

import math
import numbers
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator

from ..errors import FileFormatError, ModelError, Problem
from ..model import (SECTION_NAMES, Characteristic, CodeSections, Element, Joint, Loop, Model,
                     PrimaryCoordinate, VariableMass)
from .atomic import atomic_open

#: larger counts are refused before anything is allocated
MAX_COUNT = 10**6
#: characteristic fields that size the model (must be 0 <= n <= MAX_COUNT)
COUNT_FIELDS = ("nel", "nl", "nco", "nj", "ntf", "nvm", "npc")

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_TOKEN = re.compile(r"[^\s,]+")
_HEADERS = {f"#{name}": name for name in SECTION_NAMES}
_TITLE = "title:"
_CHAR_HEADER = "--- characteristic record"

#: the writer's record headers (the thesis decks use the same wording)
HEADERS = {
    "characteristic": f"; {_CHAR_HEADER}: " + " ".join(Characteristic.FIELDS),
    "elements": "; --- element records: ne cl ivl alc ialv nii nti N1..N6 gic igiv gtc igtv ar ami",
    "loops": "; --- loop records: ln nle elements (clockwise)",
    "joints": "; --- joint records: jn xma xmoi npe path",
    "variable_masses": "; --- variable-mass records: mnv im1 im2 den",
    "primaries": "; --- primary-coordinate records: k ti tiv npf nedc elements",
    "estimates": "; --- initial estimates of the ordinary coordinates",
}


@dataclass
class _Token:
    text: str
    line: int
    col: int


class _Numbers:
    """The numeric tokens, consumed by count; every error says where and which field."""

    def __init__(self, tokens: list, path, end_line: int, end_what: str):
        self.tokens, self.path = tokens, path
        self.pos = 0
        self.end_line, self.end_what = end_line, end_what

    def error(self, message: str, tok: _Token | None, record: str, field: str | None):
        line, col = (tok.line, tok.col) if tok else (self.end_line, 1)
        return FileFormatError(message, path=self.path, line=line, column=col,
                               record=record, field=field)

    def take(self, record: str, field: str, kind: str = "real"):
        """The next number as ``kind``: 'real', 'int' (integral) or 'count' (0..MAX_COUNT)."""
        if self.pos >= len(self.tokens):
            raise self.error(f"unexpected end of the numeric data ({self.end_what}): "
                             f"expected {record}, field {field}", None, record, field)
        tok = self.tokens[self.pos]
        self.pos += 1
        want = "a number" if kind == "real" else "an integer"
        text = tok.text
        if _NON_FINITE.fullmatch(text):
            raise self.error(f"expected a finite number, got '{text}'", tok, record, field)
        if not _NUMBER.fullmatch(text):
            raise self.error(f"expected {want}, got '{text}'", tok, record, field)
        value = float(text)
        if not math.isfinite(value):
            raise self.error(f"the number '{text}' is too large", tok, record, field)
        if kind == "real":
            return value
        if not value.is_integer():
            raise self.error(f"expected an integer, got '{text}'", tok, record, field)
        # int(text) keeps every digit of a long integer; float() would round it
        n = int(text) if re.fullmatch(r"[+-]?\d+", text) else int(value)
        if kind == "count" and not 0 <= n <= MAX_COUNT:
            why = "cannot be negative" if n < 0 else f"is more than DAMES can hold ({MAX_COUNT})"
            raise self.error(f"{field} = {n} {why}", tok, record, field)
        return n

    def check_done(self, counts: str):
        if self.pos < len(self.tokens):
            tok = self.tokens[self.pos]
            extra = len(self.tokens) - self.pos
            raise self.error(f"{extra} extra number(s) after the last record, starting with "
                             f"'{tok.text}' (the counts {counts} are used up; check them)",
                             tok, "end of the numeric data", None)


def read_deck(path) -> Model:
    """Read a deck file; any error is a FileFormatError naming line, column, record, field."""
    path = Path(path)
    model = parse_deck(_read_text(path), path=str(path))
    model.source = str(path)
    return model


def parse_deck(text: str, path: str | None = None) -> Model:
    # only CR/LF end a line (str.splitlines would also split at form feeds, and the line
    # numbers in messages would no longer match the user's editor)
    lines = re.split(r"\r\n|\r|\n", text)
    if lines and lines[-1] == "":
        lines.pop()
    code_start = next((i for i, ln in enumerate(lines) if _first_word(ln).lower() in _HEADERS),
                      len(lines))
    tokens = [_Token(m.group(), i + 1, m.start() + 1)
              for i, ln in enumerate(lines[:code_start])
              for m in _TOKEN.finditer(ln.split(";", 1)[0])]
    end_what = (f"the code part starts at line {code_start + 1}" if code_start < len(lines)
                else "the file ends")
    nums = _Numbers(tokens, path, min(code_start + 1, max(len(lines), 1)), end_what)
    model = _read_records(nums)
    first_data = tokens[0].line - 1 if tokens else code_start
    model.title, model.comments = _leading_comments(lines[:first_data])
    model.code = _read_code(lines, code_start, path)
    return model


def _read_records(nums: _Numbers) -> Model:
    char = Characteristic()
    rec = "characteristic record"
    for name in Characteristic.FIELDS:
        kind = ("count" if name in COUNT_FIELDS else
                "int" if name in Characteristic.INTEGER_FIELDS else "real")
        setattr(char, name, nums.take(rec, name, kind))
        if name == "npc" and char.npc > char.nco:
            raise nums.error(f"npc = {char.npc} is more than nco = {char.nco} (the primary "
                             f"coordinates are among the nco coordinates)",
                             nums.tokens[nums.pos - 1], rec, "npc")
    model = Model(char=char)
    for i in range(1, char.nel + 1):
        model.elements.append(Element.from_values(
            [nums.take(f"element {i}", f, "int" if f in Element.INTEGER_FIELDS else "real")
             for f in Element.FIELDS]))
    for i in range(1, char.nl + 1):
        rec = f"loop {i}"
        ln, nle = nums.take(rec, "ln", "int"), nums.take(rec, "nle", "count")
        model.loops.append(Loop(ln, [nums.take(rec, f"e{j}", "int") for j in range(1, nle + 1)]))
    for i in range(1, char.nj + 1):
        rec = f"joint {i}"
        jn, xma, xmoi = nums.take(rec, "jn", "int"), nums.take(rec, "xma"), nums.take(rec, "xmoi")
        npe = nums.take(rec, "npe", "count")
        model.joints.append(Joint(jn, xma, xmoi,
                                  [nums.take(rec, f"p{j}", "int") for j in range(1, npe + 1)]))
    for i in range(1, char.nvm + 1):
        rec = f"variable mass {i}"
        model.variable_masses.append(VariableMass(
            nums.take(rec, "mnv", "int"), nums.take(rec, "im1", "int"),
            nums.take(rec, "im2", "int"), nums.take(rec, "den")))
    for i in range(1, char.npc + 1):
        rec = f"primary coordinate {i}"
        k, ti, tiv = nums.take(rec, "k", "int"), nums.take(rec, "ti"), nums.take(rec, "tiv")
        npf, nedc = nums.take(rec, "npf", "int"), nums.take(rec, "nedc", "count")
        model.primaries.append(PrimaryCoordinate(
            k, ti, tiv, npf, [nums.take(rec, f"e{j}", "int") for j in range(1, nedc + 1)]))
    model.estimates = [nums.take("initial estimates", f"phi{j}")
                       for j in range(1, char.nco - char.npc + 1)]
    nums.check_done(f"nel={char.nel} nl={char.nl} nj={char.nj} nvm={char.nvm} "
                    f"npc={char.npc} nco-npc={char.nco - char.npc}")
    return model


def _leading_comments(block: list) -> tuple:
    """(title, comments) from the comment lines before the first number."""
    texts = []
    for ln in block:
        s = ln.strip()
        texts.append(s[1:].removeprefix(" ").rstrip() if s.startswith(";") else "")
    while texts and (not texts[-1] or texts[-1].startswith(_CHAR_HEADER)):
        texts.pop()
    title = ""
    if texts and texts[0].startswith(_TITLE):
        title = texts.pop(0)[len(_TITLE):].strip()
    return title, "\n".join(texts)


def _first_word(line: str) -> str:
    parts = line.split(None, 1)
    return parts[0] if parts else ""


def _read_code(lines: list, start: int, path) -> CodeSections:
    code, seen = CodeSections(), {}
    current, body, header_line = None, [], 0
    for i in range(start, len(lines)):
        word = _first_word(lines[i]).lower()
        if current is None:
            if word in _HEADERS:
                current, body, header_line = _HEADERS[word], [], i + 1
                if current in seen:
                    raise FileFormatError(f"a second #{current} section (the first is at line "
                                          f"{seen[current]})", path=path, line=i + 1, column=1,
                                          record=f"#{current}")
                seen[current] = i + 1
            elif word and not word.startswith(";"):
                raise FileFormatError(
                    f"'{word}' is outside any code section (a section starts with #uscons, "
                    f"#usload or #drive and ends with #end)", path=path, line=i + 1,
                    column=lines[i].find(word[0]) + 1, record="code part")
        elif word == "#end":
            setattr(code, current, "".join(b + "\n" for b in body))
            current = None
        elif word in _HEADERS:
            raise FileFormatError(f"#{current} (line {header_line}) has no #end before {word}",
                                  path=path, line=i + 1, column=1, record=f"#{current}")
        else:
            body.append(lines[i])
    if current is not None:
        raise FileFormatError(f"#{current} has no #end (the file ends first)", path=path,
                              line=header_line, column=1, record=f"#{current}")
    return code


def _read_text(path: Path) -> str:
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # old DOS decks; every byte is a character


# -- writing ----------------------------------------------------------------------------------

def write_deck(model: Model, path) -> None:
    """Write ``model`` as a deck, atomically; it reads back to an equal model."""
    _check_writable(model)
    with atomic_open(path, "w") as f:
        for line in deck_lines(model):
            f.write(line + "\n")


def format_deck(model: Model) -> str:
    _check_writable(model)
    return "".join(line + "\n" for line in deck_lines(model))


def deck_lines(model: Model) -> Iterator[str]:
    """The deck's lines, one record per line; reals by repr() so they round-trip exactly."""
    c = model.char
    if model.title:
        yield f"; {_TITLE} {' '.join(model.title.split())}"
    if model.comments:
        for text in model.comments.split("\n"):
            yield f"; {text}".rstrip()
    yield HEADERS["characteristic"]
    yield _numbers([getattr(c, f) for f in Characteristic.FIELDS],
                   [f in Characteristic.INTEGER_FIELDS for f in Characteristic.FIELDS])
    yield HEADERS["elements"] + ("" if model.elements else " -- none")
    ints = [f in Element.INTEGER_FIELDS for f in Element.FIELDS]
    for e in model.elements:
        yield _numbers(e.values(), ints)
    yield HEADERS["loops"] + ("" if model.loops else " -- none")
    for lp in model.loops:
        yield _ints([lp.ln, lp.nle, *lp.elements])
    yield HEADERS["joints"]
    for j in model.joints:
        yield _numbers([j.jn, j.xma, j.xmoi, j.npe, *j.path], [1, 0, 0] + [1] * (j.npe + 1))
    yield HEADERS["variable_masses"] + ("" if model.variable_masses else " -- none")
    for v in model.variable_masses:
        yield _numbers([v.mnv, v.im1, v.im2, v.den], [1, 1, 1, 0])
    yield HEADERS["primaries"] + ("" if model.primaries else " -- none")
    for p in model.primaries:
        yield _numbers([p.k, p.ti, p.tiv, p.npf, p.nedc, *p.elements],
                       [1, 0, 0] + [1] * (p.nedc + 2))
    yield HEADERS["estimates"] + ("" if model.estimates else " -- none")
    if model.estimates:
        yield " ".join(repr(float(x)) for x in model.estimates)
    for name in SECTION_NAMES:
        text = model.code.get(name)
        yield f"#{name}"
        if text:
            yield text[:-1] if text.endswith("\n") else text
        yield "#end"


def _numbers(values, integral) -> str:
    return " ".join(_as_int(v) if i else repr(float(v)) for v, i in zip(values, integral))


def _ints(values) -> str:
    return " ".join(_as_int(v) for v in values)


def _as_int(v) -> str:
    return str(int(v))  # _check_writable has made sure it is integral


def _is_finite(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _is_integral(v) -> bool:
    return _is_finite(v) and float(v).is_integer()


def _check_writable(model: Model) -> None:
    """A deck is read by count, so counts and records must agree or it will not read back."""
    c = model.char
    have = {"nel": len(model.elements), "nl": len(model.loops), "nj": len(model.joints),
            "nvm": len(model.variable_masses), "npc": len(model.primaries)}
    problems = [Problem("characteristic", None, name,
                        f"{name} = {getattr(c, name)} but the model has {n} such record(s); "
                        f"a deck is read by count, so it would not read back")
                for name, n in have.items() if getattr(c, name) != n]
    if len(model.estimates) != c.nco - c.npc:
        problems.append(Problem("estimates", None, None,
                                f"{len(model.estimates)} initial estimate(s) but nco - npc = "
                                f"{c.nco - c.npc}; a deck would not read back"))
    for rec, number, name, v, integral in _fields(model):
        if integral and not _is_integral(v):
            problems.append(Problem(rec, number, name, f"must be an integer, not {v!r}"))
        elif not integral and not _is_finite(v):
            problems.append(Problem(rec, number, name, f"must be a finite number, not {v!r}"))
    if problems:
        raise ModelError(problems)


def _fields(model: Model):
    """(record, number, field, value, integral?) for every number a deck would hold."""
    c = model.char
    for f in Characteristic.FIELDS:
        yield "characteristic", None, f, getattr(c, f), f in Characteristic.INTEGER_FIELDS
    for i, e in enumerate(model.elements, 1):
        for f, v in zip(Element.FIELDS, e.values()):
            yield "element", i, f, v, f in Element.INTEGER_FIELDS
    for i, lp in enumerate(model.loops, 1):
        for j, v in enumerate([lp.ln, *lp.elements]):
            yield "loop", i, f"e{j}" if j else "ln", v, True
    for i, jt in enumerate(model.joints, 1):
        yield from (("joint", i, f, v, False) for f, v in (("xma", jt.xma), ("xmoi", jt.xmoi)))
        for j, v in enumerate([jt.jn, *jt.path]):
            yield "joint", i, f"p{j}" if j else "jn", v, True
    for i, vm in enumerate(model.variable_masses, 1):
        for f in ("mnv", "im1", "im2", "den"):
            yield "variable mass", i, f, getattr(vm, f), f != "den"
    for i, p in enumerate(model.primaries, 1):
        for f, v in [("k", p.k), ("ti", p.ti), ("tiv", p.tiv), ("npf", p.npf)] + \
                [(f"e{j}", e) for j, e in enumerate(p.elements, 1)]:
            yield "primary", i, f, v, f not in ("ti", "tiv")
    for j, v in enumerate(model.estimates, 1):
        yield "estimates", None, f"phi{j}", v, False
