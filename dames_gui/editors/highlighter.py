"""Syntax colours for the DAMES expression language (thesis 4.2), and the names the
editor's variables list shows.  The statement words and functions are the language's
own (dames_core.lang.names); a section's local variables are set per editor."""
from __future__ import annotations

import re

from PySide6.QtGui import QColor, QFont, QSyntaxHighlighter, QTextCharFormat

from dames_core.lang.names import FUNCTION_HELP, KEYWORDS

FUNCTIONS = tuple(FUNCTION_HELP)
#: (call, meaning) of every function, for the variables list
FUNCTION_ENTRIES = tuple(FUNCTION_HELP.values())

#: the variables each section may use, with what they mean (thesis 4.2.1-4.2.3)
COMMON_VARIABLES = (
    ("tm", "time"),
    ("ti(i)", "position of coordinate phi i"),
    ("tiv(i)", "velocity of coordinate phi i"),
    ("tia(i)", "acceleration of coordinate phi i"),
    ("pi", "3.14159..."),
)
SECTION_VARIABLES = {
    "uscons": (
        ("ntc", "number of time-dependent constraints"),
        ("nsc", "number of path and length constraints"),
        ("nst", "1: positions and partials; 2: acceleration terms"),
        ("tc(i)", "time-dependent motion generator g_i (residual)"),
        ("ptc(i,j)", "d g_i / d phi j"),
        ("pttc(i)", "d g_i / d t"),
        ("dptc(i,j)", "d/dt of ptc(i,j)"),
        ("dpttc(i)", "d/dt of pttc(i)"),
        ("sc(i)", "path or length constraint S_i (residual)"),
        ("psc(i,j)", "d S_i / d phi j"),
        ("dpsc(i,j)", "d/dt of psc(i,j)"),
    ),
    "usload": (("usl(i)", "external load in the direction of freedom i"),),
    "drive": (("fpc(i)", "driving force or torque of the i-th primary coordinate"),),
}
VARIABLE_NAMES = {n.split("(")[0] for group in SECTION_VARIABLES.values() for n, _ in group}
VARIABLE_NAMES |= {n.split("(")[0] for n, _ in COMMON_VARIABLES}


def _format(colour, bold=False, italic=False) -> QTextCharFormat:
    f = QTextCharFormat()
    f.setForeground(QColor(colour))
    if bold:
        f.setFontWeight(QFont.Bold)
    f.setFontItalic(italic)
    return f


class DamesHighlighter(QSyntaxHighlighter):
    """Keywords, functions, variables, numbers, labels and ';' comments."""

    RULES = (
        (re.compile(r"\b(?:%s)\b" % "|".join(KEYWORDS), re.I), _format("#7a1fa2", bold=True)),
        (re.compile(r"\b(?:%s)\b(?=\s*\()" % "|".join(FUNCTIONS), re.I), _format("#00695c")),
        (re.compile(r"\b(?:%s)\b" % "|".join(sorted(VARIABLE_NAMES)), re.I),
         _format("#1a4fa0", bold=True)),
        (re.compile(r"(?<![\w.])(?:\d+\.?\d*|\.\d+)(?:[eEdD][+-]?\d+)?"), _format("#b35900")),
        (re.compile(r"^\s*\d+\s*:"), _format("#7a1fa2", italic=True)),   # a goto label
        (re.compile(r"^\s*#\w+"), _format("#555555", bold=True)),        # section marks
    )
    COMMENT = _format("#6a8f3a", italic=True)
    LOCAL = _format("#8a4b08")

    def __init__(self, document):
        super().__init__(document)
        self._locals = None        # the pattern of the section's local variables, or None
        self.local_names: tuple = ()

    def set_locals(self, names) -> None:
        """Colour these names as the section's local variables (re-colours if changed)."""
        names = tuple(sorted(names))
        if names == self.local_names:
            return
        self.local_names = names
        self._locals = re.compile(r"\b(?:%s)\b" % "|".join(names), re.I) if names else None
        self.rehighlight()

    def highlightBlock(self, text: str) -> None:
        code, _, _ = text.partition(";")
        rules = self.RULES if self._locals is None else \
            self.RULES[:3] + ((self._locals, self.LOCAL),) + self.RULES[3:]
        for pattern, fmt in rules:
            for m in pattern.finditer(code):
                self.setFormat(m.start(), m.end() - m.start(), fmt)
        if len(code) < len(text):
            self.setFormat(len(code), len(text) - len(code), self.COMMENT)
