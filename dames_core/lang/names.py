"""The vocabulary of the DAMES expression language (thesis 4.2 and 4.2.1-4.2.3).

One table says, for every variable, how many indices it takes, whether it is an
input or an output, and in which sections it may be written; another the functions.
The parser, the code generator, the derivation and the editor all read them from
here.  Every other name is a local variable of its section (``RESERVED``: the names a
local may not take).
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass

SECTIONS = ("uscons", "usload", "drive")

#: statement words; they cannot be used as variables
KEYWORDS = ("if", "else", "endif", "goto", "return")

#: function name -> (its call as the user writes it, what it gives); the number of
#: arguments is that of the call (FUNCTIONS).  docs/language.md and the editor show these.
FUNCTION_HELP = {
    "cos": ("cos(x)", "cosine (x in radians)"), "sin": ("sin(x)", "sine"),
    "tan": ("tan(x)", "tangent"), "acos": ("acos(x)", "arc cosine, 0..pi"),
    "asin": ("asin(x)", "arc sine, -pi/2..pi/2"), "atan": ("atan(x)", "arc tangent"),
    "power": ("power(x,y)", "x to the power y"), "log": ("log(x)", "natural logarithm"),
    "sqr": ("sqr(x)", "x*x"), "sqrt": ("sqrt(x)", "square root"),
    "exp": ("exp(x)", "e to the power x"), "abs": ("abs(x)", "absolute value"),
    "atan2": ("atan2(y,x)", "the angle of the point (x, y), -pi..pi"),
    "hypot": ("hypot(x,y)", "sqrt(x*x + y*y)"),
    "min": ("min(a,b)", "the smaller of a and b"), "max": ("max(a,b)", "the larger of a and b"),
    "sign": ("sign(x)", "1 if x > 0, -1 if x < 0, 0 if x = 0"),
    "mod": ("mod(a,b)", "a - b*floor(a/b): the sign of b, as Python's %"),
    "floor": ("floor(x)", "the largest whole number <= x"),
}
#: function name -> number of arguments
FUNCTIONS = {name: call.count(",") + 1 for name, (call, _) in FUNCTION_HELP.items()}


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

#: every name a local variable may not take (docs/language.md, "Local variables")
RESERVED = frozenset(VARIABLES) | frozenset(FUNCTIONS) | frozenset(KEYWORDS)


def reserved_as(name: str) -> str:
    """What a reserved name is, for the error that refuses it as a local variable."""
    if name in KEYWORDS:
        return "a statement word"
    if name in FUNCTIONS:
        return "a function"
    return f"a DAMES variable ({VARIABLES[name].meaning})"


#: the outputs each section may write (inputs ti/tiv aside)
SECTION_OUTPUTS = {s: tuple(n for n, v in VARIABLES.items()
                            if v.kind == "output" and s in v.writable_in) for s in SECTIONS}


def readable_in(var: Var, section: str) -> bool:
    """Inputs are readable everywhere; an output only in the section that writes it."""
    return var.kind == "input" or section in var.writable_in


def suggestion(name: str, section: str, indexed: bool = False, local=()) -> str:
    """' (did you mean ...?)' for a misspelt name, or ''.

    ``indexed``: the name is followed by '(', so a function or an array is meant (only
    those are offered); else any name is, the section's ``local`` names too.
    """
    pool = [n for n, v in VARIABLES.items() if readable_in(v, section)
            and (v.rank > 0 or not indexed)]
    pool += list(FUNCTIONS)
    if not indexed:
        pool += list(KEYWORDS) + [n for n in local if n != name]
    close = difflib.get_close_matches(name, pool, n=2, cutoff=0.6)
    if not close:
        return ""
    return " (did you mean " + " or ".join(f"'{c}'" for c in close) + "?)"
