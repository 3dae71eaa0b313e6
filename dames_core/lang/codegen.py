"""Compiling a checked section tree into a Python function, once.

The Python source is generated from the tree only: names are our own mangled
ones (``_ti``, ``_a_tc`` ...), numbers are ``repr`` of validated floats, and no
text of the user is spliced in.  ``compile()`` runs once per section.

Two versions are generated.  The *fast* one uses plain operators and ``math``;
when it raises (division by zero, a domain error) or leaves a NaN/inf behind,
the *checked* one runs again on the same inputs: every division, function,
index and assignment is guarded there and names its line, column and values.

Labels stand only at the top level of a section, so ``goto`` becomes a block
dispatch loop around structured code: ``_b = k; continue``.  A local variable ``r``
is the Python local ``_l_r`` (the parser proved it assigned before every read).
"""
from __future__ import annotations

import math
import sys

import numpy as np

from ..errors import EvaluationError, LanguageError
from .names import VARIABLES
from .parser import Assign, Bin, Call, Goto, If, Label, Local, Num, Ref, Return, Unary, \
    parse_section, refs, walk

#: the most gotos one evaluation may execute before it counts as an endless loop
MAX_JUMPS = 10**6

_PY_OP = {"=": "==", "<>": "!=", "&": "and", "|": "or"}
# Python precedence of what we emit (higher binds tighter)
_PREC = {"or": 1, "and": 2, "==": 3, "!=": 3, "<": 3, ">": 3, "<=": 3, ">=": 3,
         "+": 4, "-": 4, "*": 5, "/": 5}
_UNARY_PREC, _ATOM = 6, 9


class _Fail(Exception):
    """Raised by the checked helpers: (location id, message)."""


def _domain(name, args) -> str:
    a = ", ".join(repr(float(x)) for x in args)
    x = args[0]
    if name == "sqrt":
        return f"sqrt({a}): the square root of a negative number"
    if name == "log":
        return (f"log({a}): the logarithm of zero is -infinity" if x == 0
                else f"log({a}): the logarithm of a negative number")
    if name in ("acos", "asin"):
        return f"{name}({a}): the argument must lie between -1 and 1"
    if name == "power":
        return f"power({a}): cannot raise {args[0]!r} to the power {args[1]!r}"
    if name == "exp":
        return f"exp({a}): the result is too large"
    if name == "mod" and args[1] == 0:
        return f"mod({a}): the divisor is zero"
    return f"{name}({a}) is not defined"


def _sqr(x):
    return x * x


# min, max and sign pass a NaN on (as numpy's do), so the finiteness test still sees it
def _min(a, b):
    return a if a <= b else b if b < a else a + b


def _max(a, b):
    return a if a >= b else b if b > a else a + b


def _sign(x):
    return 1.0 if x > 0 else -1.0 if x < 0 else x * 0.0


def _floor(x):
    return float(math.floor(x))      # a float, as numpy's (math.floor gives an int)


def _mod(a, b):
    """a - b*floor(a/b), the sign of b (Python's %, numpy.mod; Fortran's MODULO)."""
    return a % b


_FAST = {"cos": math.cos, "sin": math.sin, "tan": math.tan, "acos": math.acos,
         "asin": math.asin, "atan": math.atan, "power": math.pow, "log": math.log,
         "sqr": _sqr, "sqrt": math.sqrt, "exp": math.exp, "abs": abs,
         "atan2": math.atan2, "hypot": math.hypot, "min": _min, "max": _max,
         "sign": _sign, "mod": _mod, "floor": _floor}


def _checked(name, fn):
    def guarded(*args):
        *a, loc = args
        try:
            r = fn(*a)
        except (ValueError, OverflowError, ZeroDivisionError):
            raise _Fail(loc, _domain(name, a)) from None
        if r - r != 0.0:
            raise _Fail(loc, f"{name}({', '.join(repr(float(x)) for x in a)}) gives {r!r}")
        return r
    return guarded


def _div(a, b, loc):
    if b == 0:
        raise _Fail(loc, f"division by zero: {a!r} / {b!r}")
    return a / b


def _chk(v, loc):
    if v - v != 0.0:
        raise _Fail(loc, f"the value is {v!r}, not a finite number")
    return v


def _ix(v, hi, loc):
    """A 1-based index from a computed value; ``hi`` 0 means no upper bound."""
    k = int(v) if v - v == 0.0 else None
    if k is None or k != v or k < 1:
        raise _Fail(loc, f"the index {v!r} is not a whole number from 1 up")
    if hi and k > hi:
        raise _Fail(loc, f"the index {k} is out of range 1..{hi}")
    return k


def _endless(loc):
    raise _Fail(loc, f"more than {MAX_JUMPS} gotos executed: the gotos loop endlessly "
                     f"(this is the goto that was executing)")


_NAMESPACE = {"_div": _div, "_chk": _chk, "_ix": _ix, "_endless": _endless, "_Fail": _Fail,
              **{f"_f_{n}": f for n, f in _FAST.items()},
              **{f"_c_{n}": _checked(n, f) for n, f in _FAST.items()}}
_FAST_BOUND = ", ".join(f"_f_{n}=_f_{n}" for n in _FAST)
#: numpy's counterparts of _FAST: the fast function run on arrays of states
_ARRAY = {"_f_cos": np.cos, "_f_sin": np.sin, "_f_tan": np.tan, "_f_acos": np.arccos,
          "_f_asin": np.arcsin, "_f_atan": np.arctan, "_f_power": np.power, "_f_log": np.log,
          "_f_sqr": np.square, "_f_sqrt": np.sqrt, "_f_exp": np.exp, "_f_abs": np.abs,
          "_f_atan2": np.arctan2, "_f_hypot": np.hypot, "_f_min": np.minimum,
          "_f_max": np.maximum, "_f_sign": np.sign, "_f_mod": np.mod, "_f_floor": np.floor}


class _Emitter:
    """Python source for one section, fast or checked."""

    def __init__(self, sec, checked, M, npc, locs):
        self.sec, self.checked, self.M, self.npc = sec, checked, M, npc
        self.locs = locs               # shared list of (line, col, what)
        self.lines, self.line_map = [], {}
        self.block_of = {}

    def loc(self, node, what) -> int:
        self.locs.append((node.line, node.col, what))
        return len(self.locs) - 1

    # expressions -> (source, precedence); constant sub-trees are folded to one number
    def expr(self, n):
        return self._expr(n)[:2]

    def _expr(self, n):
        """(source, precedence, value or None when not constant)."""
        if isinstance(n, Num):
            return _const(n.value)
        if isinstance(n, Ref):
            return _const(math.pi) if n.name == "pi" else (self.read(n), _ATOM, None)
        if isinstance(n, Local):
            return f"_l_{n.name}", _ATOM, None
        if isinstance(n, Unary):
            s, p, v = self._expr(n.operand)
            if v is not None:
                return _const(-v if n.op == "-" else v)
            if p < _UNARY_PREC:
                s = f"({s})"
            return (f"-{s}" if n.op == "-" else f"+{s}"), _UNARY_PREC, None
        if isinstance(n, Call):
            parts = [self._expr(a) for a in n.args]
            folded = _fold(_FAST[n.fn], [v for _, _, v in parts])
            if folded is not None:
                return _const(folded)
            args = [a for a, _, _ in parts]
            if self.checked:
                args.append(str(self.loc(n, n.fn)))
                return f"_c_{n.fn}({', '.join(args)})", _ATOM, None
            return f"_f_{n.fn}({', '.join(args)})", _ATOM, None
        if isinstance(n, Bin):
            op = _PY_OP.get(n.op, n.op)
            ls, lp, lv = self._expr(n.left)
            rs, rp, rv = self._expr(n.right)
            if op in _ARITH:
                folded = _fold(_ARITH[op], [lv, rv])
                if folded is not None:
                    return _const(folded)
            if op == "/" and self.checked:
                return f"_div({ls}, {rs}, {self.loc(n, '/')})", _ATOM, None
            prec = _PREC[op]
            if self.checked and prec == 3:
                ls, lp = f"_chk({ls}, {self.loc(n.left, 'a comparison')})", _ATOM
                rs, rp = f"_chk({rs}, {self.loc(n.right, 'a comparison')})", _ATOM
            if lp < prec:
                ls = f"({ls})"
            if rp <= prec:         # left-associative: a-(b-c) keeps its brackets
                rs = f"({rs})"
            return f"{ls} {op} {rs}", prec, None
        raise TypeError(n)

    def index(self, n: Ref):
        """The key of an array entry: '3', '(1, 2)' or a guarded computed index."""
        var = VARIABLES[n.name]
        parts = []
        for k, ix in enumerate(n.index):
            if k in var.coord_axis:
                hi = "len(_ti)"
            elif n.name == "fpc" and self.npc:
                hi = str(int(self.npc))
            else:
                hi = "0"
            if isinstance(ix, Num) and not self.checked and (hi == "0" or self.M is not None):
                parts.append(str(int(ix.value)))
            else:
                s = self.expr(ix)[0]
                parts.append(f"_ix({s}, {hi}, {self.loc(ix, 'an index')})")
        return parts[0] if len(parts) == 1 else f"({', '.join(parts)})"

    def read(self, n: Ref) -> str:
        if n.name == "tm":
            return "_tm"
        if n.name == "nst":
            return "_nst"
        if n.name == "pi":
            return repr(math.pi)
        if n.name in ("ti", "tiv", "tia"):
            return f"_{n.name}[{_zero_based(self.index(n))}]"
        if not n.index:
            return f"_s_{n.name}"
        return f"_a_{n.name}.get({self.index(n)}, 0.0)"

    # statements
    def emit(self, text, depth, node=None):
        self.lines.append("    " * depth + text)
        if node is not None:
            self.line_map[len(self.lines)] = (node.line, node.col)

    def stmts(self, body, depth, ret):
        for s in body:
            self.stmt(s, depth, ret)

    def stmt(self, s, depth, ret):
        if isinstance(s, Assign):
            value = self.expr(s.expr)[0]
            t = s.target
            if self.checked:
                value = f"_chk({value}, {self.loc(s, f'the value of {t.name}')})"
            if isinstance(t, Local):
                self.emit(f"_l_{t.name} = {value}", depth, s)
            elif t.name in ("ti", "tiv"):
                self.emit(f"_{t.name}[{_zero_based(self.index(t))}] = {value}", depth, s)
            elif t.index:
                self.emit(f"_a_{t.name}[{self.index(t)}] = {value}", depth, s)
            else:
                self.emit(f"_s_{t.name} = {value}", depth, s)
        elif isinstance(s, If):
            self.emit(f"if {self.expr(s.cond)[0]}:", depth, s)
            self.stmts(s.then, depth + 1, ret)
            if not s.then:
                self.emit("pass", depth + 1)
            if s.orelse:
                self.emit("else:", depth)
                self.stmts(s.orelse, depth + 1, ret)
        elif isinstance(s, Goto):
            self.emit(f"_b = {self.block_of[s.label]}; _n += 1", depth, s)
            self.emit(f"if _n > {MAX_JUMPS}: _endless({self.loc(s, 'goto')})", depth, s)
            self.emit("continue", depth, s)
        elif isinstance(s, Return):
            self.emit(f"return {ret}", depth, s)
        elif isinstance(s, Label):
            pass

    def function(self, outputs) -> str:
        sec = self.sec
        ret = "(" + "".join(f"{_slot(n)}, " for n in outputs) + ")"
        bound = f", *, {_FAST_BOUND}" if not self.checked else ""
        self.emit(f"def _run(_ti, _tiv, _tia, _tm, _nst{bound}):", 0)
        for n in outputs:
            self.emit(f"{_slot(n)} = {'{}' if VARIABLES[n].rank else '0.0'}", 1)
        has_goto = any(isinstance(s, Goto) for s in walk(sec.body))
        if not has_goto:
            self.stmts(sec.body, 1, ret)
            self.emit(f"return {ret}", 1)
        else:
            blocks = [[]]
            for s in sec.body:
                if isinstance(s, Label):
                    self.block_of[s.label] = len(blocks)
                    blocks.append([])
                else:
                    blocks[-1].append(s)
            self.emit("_b = 0; _n = 0", 1)
            self.emit("while True:", 1)
            for k, blk in enumerate(blocks):
                self.emit(f"if _b == {k}:", 2)
                self.stmts(blk, 3, ret)
                last = k == len(blocks) - 1
                self.emit(f"return {ret}" if last else f"_b = {k + 1}", 3)   # fall through
        return "\n".join(self.lines) + "\n"


def _zero_based(key: str) -> str:
    return str(int(key) - 1) if key.isdigit() else f"{key} - 1"


_ARITH = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b,
          "/": lambda a, b: a / b}


def _fold(fn, values):
    """fn(*values) when all are constants and the result is finite, else None.

    A constant that fails (1/0) is left to fail when it runs, with its location.
    """
    if any(v is None for v in values):
        return None
    try:
        r = fn(*values)
    except (ArithmeticError, ValueError):
        return None
    return r if r - r == 0.0 else None


def _const(v):
    return repr(float(v)), (_UNARY_PREC if math.copysign(1.0, v) < 0 else _ATOM), float(v)


def _slot(name) -> str:
    return f"_a_{name}" if VARIABLES[name].rank else f"_s_{name}"


def _mentioned(sec) -> tuple:
    """The outputs a section reads or writes, in the vocabulary's order."""
    seen = set()
    for s in walk(sec.body):
        for e in ((s.target, s.expr) if isinstance(s, Assign) else
                  (s.cond,) if isinstance(s, If) else ()):
            seen.update(r.name for r in refs(e))
    return tuple(n for n, v in VARIABLES.items() if v.kind == "output" and n in seen)


class CompiledSection:
    """One section, compiled: call it with the state, get its outputs.

    ``section(ti, tiv, tia, tm, nst)`` takes lists of floats (0-based storage of
    coordinates 1..M; assignments to ti/tiv change them in place) and returns a
    tuple, one slot per name in ``outputs``: a float for ``ntc``/``nsc``, a dict
    ``{index: value}`` for arrays (``{(i, j): v}`` for two indices).
    """

    def __init__(self, tree, M=None, npc=None):
        self.tree = tree
        self.name = tree.name
        self.outputs = _mentioned(tree)
        self.slot = {n: k for k, n in enumerate(self.outputs)}
        self.writes_state = bool(tree.written & {"ti", "tiv"})
        self.locs = []
        fast, checked = (_Emitter(tree, c, M, npc, self.locs) for c in (False, True))
        self.source = fast.function(self.outputs)
        self.checked_source = checked.function(self.outputs)
        self._line_map = checked.line_map
        self._fast = _build(self.source, f"<#{self.name}>")
        self._checked = _build(self.checked_source, f"<#{self.name} checked>")
        self._finite = _build(_finite_source(self.outputs, self.writes_state), "<finite>",
                              "_finite")

    def __call__(self, ti, tiv, tia, tm, nst=1.0):
        saved = (list(ti), list(tiv)) if self.writes_state else None
        try:
            out = self._fast(ti, tiv, tia, tm, nst)
            if self._finite(out, ti, tiv):
                return out
        except (ArithmeticError, ValueError, IndexError, _Fail):
            pass
        if saved:
            ti[:], tiv[:] = saved
        return self.explain(ti, tiv, tia, tm, nst)

    def run_on_arrays(self, ti, tiv, tia, tm, nst):
        """The section on K states at once: ``ti``, ``tiv``, ``tia`` lists of (K,)
        arrays, ``tm`` (K,), with numpy's functions in place of math's; the outputs as
        from a call (their values arrays, or floats where constant).  No checks: the
        values may be NaN or inf.  A condition on the state or the time, or an index
        computed from them, raises (an array has no truth value), as may anything
        else; a section that writes ti/tiv must not be run so."""
        return self._fast(ti, tiv, tia, tm, nst, **_ARRAY)

    def explain(self, ti, tiv, tia, tm, nst=1.0):
        """Run the checked version: the same results, or an EvaluationError saying where."""
        try:
            return self._checked(ti, tiv, tia, tm, nst)
        except _Fail as e:
            loc, message = e.args
            line, col, _ = self.locs[loc]
        except Exception as e:   # not expected: say where it happened all the same
            tb = sys.exc_info()[2]
            while tb.tb_next is not None and tb.tb_frame.f_code.co_name != "_run":
                tb = tb.tb_next
            line, col = self._line_map.get(tb.tb_lineno, (None, None))
            message = f"{type(e).__name__}: {e}"
        err = EvaluationError(f"{message} (at tm = {tm!r}, nst = {int(nst)})",
                              section=self.name, line=line, column=col)
        err.time = tm
        raise err

    def run(self, ti=(), tiv=(), tia=(), tm=0.0, nst=1.0) -> dict:
        """Convenience: the outputs as a dict name -> value (copies the inputs)."""
        ti, tiv = [float(x) for x in ti], [float(x) for x in tiv]
        tia = [float(x) for x in tia] or [0.0] * len(ti)
        tiv = tiv or [0.0] * len(ti)
        out = self(ti, tiv, tia, float(tm), float(nst))
        res = dict(zip(self.outputs, out))
        if self.writes_state:
            res["ti"], res["tiv"] = ti, tiv
        return res


def _finite_source(outputs, writes_state) -> str:
    """A function telling whether every output (and ti/tiv) is finite: one sum, one test.

    inf - inf gives nan, so a sum is finite only if every term is (or it overflows,
    which merely sends the run through the checked version).
    """
    terms = [f"sum(_o[{k}].values())" if VARIABLES[n].rank else f"_o[{k}]"
             for k, n in enumerate(outputs)]
    if writes_state:
        terms += ["sum(_ti)", "sum(_tiv)"]
    return (f"def _finite(_o, _ti, _tiv):\n    _s = {' + '.join(terms) or '0.0'}\n"
            f"    return _s - _s == 0.0\n")


def _build(source: str, filename: str, name="_run"):
    ns = dict(_NAMESPACE)
    try:
        exec(compile(source, filename, "exec"), ns)   # our generated source only
    except (SyntaxError, RecursionError, MemoryError) as e:
        raise LanguageError(f"the section is too complex to compile ({type(e).__name__})",
                            section=filename.strip("<>#").split()[0]) from None
    return ns[name]


def compile_section(text: str, section: str, M: int | None = None,
                    npc: int | None = None) -> CompiledSection:
    """Parse, check and compile a section; the first error is raised (LanguageError)."""
    tree, errors = parse_section(text, section, M, npc)
    if errors:
        raise errors[0]
    return CompiledSection(tree, M, npc)


__all__ = ["CompiledSection", "compile_section", "MAX_JUMPS"]
