"""Splitting a code section into lines of tokens.

One statement a line; ``;`` starts a comment.  Names are letters and digits
only (no ``_``, ``.``, quotes), so nothing Python-like can get through: a
character outside the language is an error with its line and column.
Names are lower-cased (the language is case-insensitive).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass

from ..errors import LanguageError


@dataclass(frozen=True, slots=True)
class Token:
    kind: str      # 'num', 'name', 'op', 'eol'
    text: str      # the lower-cased text (for 'num' the source text)
    line: int      # 1-based within the section
    col: int       # 1-based
    value: float = 0.0


_NUMBER = re.compile(r"(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9]*")
_OPS = ("<>", "<=", ">=", "(", ")", ",", "+", "-", "*", "/", "=", "<", ">", "&", "|", ":")

_WHY = {
    '"': "the language has no strings", "'": "the language has no strings",
    ".": "a '.' may only be part of a number", "_": "names are letters and digits only",
    "[": "use round brackets for indices", "]": "use round brackets for indices",
    "^": "use power(x,y)", "!": "'not equal' is written <>", "#": "a section directive "
    "(#uscons, #usload, #drive, #end) must stand at the start of its own line",
}


#: longest statement (its comment excluded): the parser's depth limit is reached long
#: before, and lexing a megabyte line would take seconds
MAX_LINE_CHARS = 10_000


def tokenize_line(text: str, line: int, section: str) -> list:
    """The tokens of one line, ending with an 'eol' token; comments dropped."""
    if len(text) > MAX_LINE_CHARS and len(text.split(";", 1)[0]) > MAX_LINE_CHARS:
        raise LanguageError(f"the line is too long (more than {MAX_LINE_CHARS} characters); "
                            f"split it over several statements", section=section, line=line,
                            column=MAX_LINE_CHARS + 1)
    toks, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if c in " \t\r\f\v":
            i += 1
            continue
        if c == ";":
            break
        m = _NUMBER.match(text, i)
        if m:
            value = float(m.group(0))
            if not math.isfinite(value):
                raise LanguageError(f"the number {m.group(0)} is too large",
                                    section=section, line=line, column=i + 1)
            toks.append(Token("num", m.group(0), line, i + 1, value))
            i = m.end()
            continue
        m = _NAME.match(text, i)
        if m:
            toks.append(Token("name", m.group(0).lower(), line, i + 1))
            i = m.end()
            continue
        op = next((o for o in _OPS if text.startswith(o, i)), None)
        if op is None:
            why = _WHY.get(c, "it is not part of the language")
            raise LanguageError(f"unexpected character {c!r}: {why}",
                                section=section, line=line, column=i + 1)
        toks.append(Token("op", op, line, i + 1))
        i += len(op)
    toks.append(Token("eol", "end of line", line, len(text.rstrip()) + 1))
    return toks


def section_lines(text: str, section: str):
    """(line number, text) of each line holding a statement, up to ``#end``.

    A leading header line naming this section (``#uscons``) is skipped, so the
    body alone or the body with its header may be given.
    """
    out, seen_statement = [], False
    for no, raw in enumerate(text.splitlines(), start=1):
        body = raw.split(";", 1)[0].strip()
        if not body:
            continue
        word = body.split(None, 1)[0].lower()
        if word.startswith("#"):
            if word == "#end":
                break
            if word == "#" + section and not seen_statement:
                continue
            raise LanguageError(f"unexpected '{word}' inside #{section}"
                                + (" (is its #end missing?)" if word[1:] in
                                   ("uscons", "usload", "drive") else ""),
                                section=section, line=no, column=raw.find("#") + 1)
        seen_statement = True
        out.append((no, raw))
    return out
