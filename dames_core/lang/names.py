"""The vocabulary of the DAMES expression language (thesis 4.2 and 4.2.1-4.2.3).

One table says, for every variable, how many indices it takes, whether it is an
input or an output, and in which sections it may be written.  The parser, the
code generator and the derivation all read it from here.
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass

SECTIONS = ("uscons", "usload", "drive")

#: statement words; they cannot be used as variables
KEYWORDS = ("if", "else", "endif", "goto", "return")

#: function name -> number of arguments
FUNCTIONS = {
    "cos": 1, "sin": 1, "tan": 1, "acos": 1, "asin": 1, "atan": 1,
    "power": 2, "log": 1, "sqr": 1, "sqrt": 1, "exp": 1, "abs": 1,
}


@dataclass(frozen=True)
class Var:
    name: str
    rank: int                # 0 scalar, 1 or 2 indices
    kind: str                # 'input' (readable everywhere) or 'output'
    writable_in: tuple       # sections that may assign it
    meaning: str
    coord_axis: tuple = ()   # which index positions count coordinates 1..M

    def signature(self) -> str:
        if self.rank == 0:
            return self.name
        return f"{self.name}({', '.join('ij'[:self.rank])})"


_CONS = ("uscons",)
VARIABLES = {v.name: v for v in (
    Var("ti", 1, "input", _CONS, "position of coordinate i", (0,)),
    Var("tiv", 1, "input", _CONS, "velocity of coordinate i", (0,)),
    Var("tia", 1, "input", (), "acceleration of coordinate i", (0,)),
    Var("tm", 0, "input", (), "time"),
    Var("nst", 0, "input", (), "2 while the acceleration terms are evaluated, else 1"),
    Var("pi", 0, "input", (), "3.14159..."),
    Var("ntc", 0, "output", _CONS, "number of time-dependent constraints"),
    Var("nsc", 0, "output", _CONS, "number of spatial constraints"),
    Var("tc", 1, "output", _CONS, "time-dependent constraint residual g_i"),
    Var("ptc", 2, "output", _CONS, "d g_i / d phi_j", (1,)),
    Var("pttc", 1, "output", _CONS, "d g_i / d t"),
    Var("dptc", 2, "output", _CONS, "d/dt (d g_i / d phi_j)", (1,)),
    Var("dpttc", 1, "output", _CONS, "d/dt (d g_i / d t)"),
    Var("sc", 1, "output", _CONS, "spatial constraint residual S_i"),
    Var("psc", 2, "output", _CONS, "d S_i / d phi_j", (1,)),
    Var("dpsc", 2, "output", _CONS, "d/dt (d S_i / d phi_j)", (1,)),
    Var("usl", 1, "output", ("usload",), "external load along freedom i"),
    Var("fpc", 1, "output", ("drive",), "driving load of primary coordinate i"),
)}

#: the outputs each section may write (inputs ti/tiv aside)
SECTION_OUTPUTS = {s: tuple(n for n, v in VARIABLES.items()
                            if v.kind == "output" and s in v.writable_in) for s in SECTIONS}


def readable_in(var: Var, section: str) -> bool:
    """Inputs are readable everywhere; an output only in the section that writes it."""
    return var.kind == "input" or section in var.writable_in


def suggestion(name: str, section: str) -> str:
    """' (did you mean ...?)' for a misspelt name, or ''."""
    pool = [n for n, v in VARIABLES.items() if readable_in(v, section)]
    pool += list(FUNCTIONS) + list(KEYWORDS)
    close = difflib.get_close_matches(name, pool, n=2, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(f"'{c}'" for c in close) + "?)"
