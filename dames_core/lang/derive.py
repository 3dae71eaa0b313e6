"""Deriving ptc, pttc, dptc, dpttc, psc, dpsc from tc and sc with sympy.

#uscons is executed symbolically with nst = 1: ti(j) -> phi_j, tm -> t.  An if
whose condition the state decides (``nst=2``, constants) takes its branch; a
condition on ti/tm splits the state, and the branches join again as
``sympy.Piecewise`` (so derivatives are taken branch-wise, as the user means).
A forward goto sends its state to the label's block, where the incoming states
join the same way.  A backward goto (a loop) stops the derivation, and so do an
index that depends on the state, counts ntc/nsc that depend on a branch, and
constraints that use tiv or tia: the caller then keeps the hand-written entries.

A local variable holds its expression in the state like any other name, so reading
it substitutes that expression.  min, max and sign are ``Piecewise`` and floor a
:class:`Floor` whose derivative is 0 (mod(a, b) = a - b*floor(a/b)): all derived
branch-wise, as abs is (its derivative is sign).

The results are compiled with ``sympy.lambdify`` (plain ``math``, no ``cse`` so
that an untaken branch is never evaluated).
"""
from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..compiled.derivatives import KINDS, CompiledDerivatives, Unportable, portable
from .parser import Assign, Bin, Call, Goto, If, Label, Local, Num, Ref, Return, Unary

T = sp.Symbol("t", real=True)


class DerivationUnavailable(Exception):
    """The section cannot be derived; ``str(e)`` says why."""


def phi(j):
    return sp.Symbol(f"phi{j}", real=True)


def phid(j):
    return sp.Symbol(f"phid{j}", real=True)


def _acc(j):
    return sp.Symbol(f"phidd{j}", real=True)


class Floor(sp.floor):
    """floor(x) derived branch-wise: its derivative is 0 (sympy leaves floor's unevaluated).
    Lambdified through ``_LAMBDIFY`` (the printers know the name ``floor`` only)."""

    def fdiff(self, argindex=1):
        return sp.Integer(0)


def _mod(a, b):
    """mod(a, b) = a - b*floor(a/b) (the sign of b, as codegen's): d/da 1, d/db -floor(a/b)."""
    return a - b * Floor(a / b)


_FUNCS = {"cos": sp.cos, "sin": sp.sin, "tan": sp.tan, "acos": sp.acos, "asin": sp.asin,
          "atan": sp.atan, "power": lambda x, y: x ** y, "log": sp.log,
          "sqr": lambda x: x ** 2, "sqrt": sp.sqrt, "exp": sp.exp, "abs": sp.Abs,
          "atan2": sp.atan2, "hypot": lambda x, y: sp.sqrt(x ** 2 + y ** 2),
          # at a tie the first argument's branch: its derivative is the one taken
          "min": lambda a, b: sp.Piecewise((a, a <= b), (b, True)),
          "max": lambda a, b: sp.Piecewise((a, a >= b), (b, True)),
          "sign": lambda x: sp.Piecewise((1, x > 0), (-1, x < 0), (0, True)),
          "floor": Floor, "mod": _mod}
#: lambdify's modules: the name Floor as math's or numpy's floor (module functions, so
#: the printed code is portable: dames_core.compiled.derivatives caches it)
_LAMBDIFY = {"math": [{"Floor": math.floor}, "math"],
             "numpy": [{"Floor": np.floor}, "numpy"]}
_REL = {"=": sp.Eq, "<>": sp.Ne, "<": sp.Lt, ">": sp.Gt, "<=": sp.Le, ">=": sp.Ge}
_ARITH = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b,
          "/": lambda a, b: a / b}
_INPUT_SYMBOL = {"ti": phi, "tiv": phid, "tia": _acc}


def number(v: float):
    """An exact Integer for whole numbers (so sin(2*pi) is 0), else the float itself."""
    return sp.Integer(int(v)) if v == int(v) and abs(v) < 1e15 else sp.Float(v)


@dataclass
class _State:
    pc: object    # the path condition
    env: dict     # (name, index tuple) -> expression


def _default(key):
    name, idx = key
    make = _INPUT_SYMBOL.get(name)
    return make(idx[0]) if make else sp.Integer(0)


def _join(states, conds=None):
    """One state from disjoint ones: values differing between them become Piecewise."""
    if len(states) == 1:
        return states[0]
    conds = conds or [s.pc for s in states]
    env = {}
    for key in set().union(*(s.env for s in states)):
        vals = [s.env.get(key, _default(key)) for s in states]
        if all(v == vals[0] for v in vals[1:]):
            env[key] = vals[0]
        else:
            env[key] = sp.Piecewise(*zip(vals[:-1], conds[:-1]), (vals[-1], True))
    return _State(sp.Or(*(s.pc for s in states)), env)


class _Executor:
    def __init__(self, tree, nst):
        self.tree, self.nst = tree, nst
        self.incoming = defaultdict(list)
        self.exits = []

    def fail(self, node, why):
        raise DerivationUnavailable(f"line {node.line}: {why}")

    # expressions
    def value(self, n, env):
        if isinstance(n, Num):
            return number(n.value)
        if isinstance(n, Ref):
            if n.name == "pi":
                return sp.pi
            if n.name == "tm":
                return T
            if n.name == "nst":
                return sp.Integer(self.nst)
            key = (n.name, self.indices(n, env))
            return env.get(key, _default(key))
        if isinstance(n, Local):      # assigned on every path here (the parser proves it)
            v = env.get((n.name, ()))
            if v is None:
                self.fail(n, f"the local variable {n.name} is not assigned on this path")
            return v
        if isinstance(n, Unary):
            v = self.value(n.operand, env)
            return -v if n.op == "-" else v
        if isinstance(n, Call):
            return _FUNCS[n.fn](*(self.value(a, env) for a in n.args))
        if isinstance(n, Bin):
            a, b = self.value(n.left, env), self.value(n.right, env)
            if n.op in _ARITH:
                return _ARITH[n.op](a, b)
            if n.op in _REL:
                return _REL[n.op](a, b)
            return sp.And(a, b) if n.op == "&" else sp.Or(a, b)
        raise TypeError(n)

    def indices(self, ref, env):
        out = []
        for ix in ref.index:
            v = self.value(ix, env)
            if not (v.is_number and v.is_real and v == int(v)):
                self.fail(ix, f"the index of {ref.name} depends on the state")
            out.append(int(v))
        return tuple(out)

    # statements
    def run(self, stmts, st, block):
        for s in stmts:
            if st is None:
                return None   # unreachable after a goto or return
            if isinstance(s, Assign):
                t = s.target
                key = (t.name, ()) if isinstance(t, Local) else (t.name, self.indices(t, st.env))
                st.env[key] = self.value(s.expr, st.env)
            elif isinstance(s, If):
                st = self.branch(s, st, block)
            elif isinstance(s, Goto):
                target = self.block_of[s.label]
                if target <= block:
                    self.fail(s, f"goto {s.label} jumps backwards (a loop)")
                self.incoming[target].append(st)
                return None
            elif isinstance(s, Return):
                self.exits.append(st)
                return None
        return st

    def branch(self, s, st, block):
        c = self.value(s.cond, st.env)
        if c in (sp.true, True):
            return self.run(s.then, st, block)
        if c in (sp.false, False):
            return self.run(s.orelse, st, block)
        a = self.run(s.then, _State(sp.And(st.pc, c), dict(st.env)), block)
        b = self.run(s.orelse, _State(sp.And(st.pc, sp.Not(c)), dict(st.env)), block)
        alive = [x for x in (a, b) if x is not None]
        if len(alive) == 2:
            return _join(alive, [c, True])
        return alive[0] if alive else None

    def execute(self):
        blocks, self.block_of = [[]], {}
        for s in self.tree.body:
            if isinstance(s, Label):
                self.block_of[s.label] = len(blocks)
                blocks.append([])
            else:
                blocks[-1].append(s)
        live = _State(sp.true, {})
        for k, blk in enumerate(blocks):
            arriving = ([live] if live is not None else []) + self.incoming.pop(k, [])
            live = self.run(blk, _join(arriving), k) if arriving else None
        if live is not None:
            self.exits.append(live)
        if not self.exits:
            raise DerivationUnavailable("the section never ends")
        return _join(self.exits).env


def _count(env, name):
    v = env.get((name, ()), sp.Integer(0))
    if not (v.is_number and v == int(v) and v >= 0):
        raise DerivationUnavailable(f"{name} is not a fixed whole number ({v})")
    return int(v)


def _ddt(e, M):
    """The total time derivative of e(phi, t) along phidot."""
    free = e.free_symbols
    return sum((sp.diff(e, phi(k)) * phid(k) for k in range(1, M + 1) if phi(k) in free),
               sp.Integer(0)) + sp.diff(e, T)


@dataclass
class Derivatives(CompiledDerivatives):
    """The derived entries and their compiled evaluators
    (:class:`~dames_core.compiled.derivatives.CompiledDerivatives`: position,
    acceleration and their ``_batch``, evaluated from the source lambdify prints, which
    the on-disk cache keeps).

    ``exprs[name]`` maps each index (as in the language: ``(i, j)`` or ``i``) to
    its expression, zero entries left out.
    """
    ntc: int
    nsc: int
    M: int
    exprs: dict

    def __post_init__(self):
        code = {}
        for kind, names3 in KINDS.items():
            flat, names = self._layout(names3)
            code[kind] = dict(_printed(flat, "math", self.M), names=names)
            at = [k for k, ex in enumerate(flat) if ex != 0]
            code[kind + "_batch"] = dict(_printed([flat[k] for k in at], "numpy", self.M),
                                         at=at)
        CompiledDerivatives.__init__(self, self.ntc, self.nsc, self.M, code)

    def _layout(self, names3):
        """(flat expressions, their entry names): the (n, M) matrix of names3[0] and [1]
        row by row, then the n-vector of names3[2]."""
        n, M = self.ntc + self.nsc, self.M
        flat = [sp.Integer(0)] * (n * M + n)
        names = [""] * len(flat)
        for name in names3:
            for key, ex in self.exprs[name].items():
                k = self.row(name, key[0]) * M + key[1] - 1 if isinstance(key, tuple) else \
                    n * M + self.row(name, key)
                flat[k], names[k] = ex, _entry_name(name, key)
        return flat, names


def _printed(flat, modules, M) -> dict:
    """The function of the list ``flat`` (lambdify with ``modules``, no ``cse`` so that
    an untaken branch is never evaluated) as :func:`~dames_core.compiled.derivatives.portable`
    code, or with the function itself (``fn``) when it is not portable; source None
    when every entry is zero."""
    if not any(flat):
        return dict(source=None, globals={})
    fn = sp.lambdify(_ARGS(M), flat, modules=_LAMBDIFY[modules], cse=False)
    try:
        return portable(fn)
    except Unportable:
        return dict(source="", globals={}, fn=fn)


def _ARGS(M):
    """lambdify's arguments: tm, ti(1..M), tiv(1..M)."""
    return (T, [phi(k) for k in range(1, M + 1)], [phid(k) for k in range(1, M + 1)])


def _entry_name(name, key) -> str:
    idx = key if isinstance(key, tuple) else (key,)
    return f"{name}({','.join(str(i) for i in idx)})"


def _put(ex, name, dname, key, d, M):
    """Store a partial and its total time derivative, leaving zeros out."""
    if d.has(sp.Derivative):      # one that sympy left unevaluated cannot be compiled
        raise DerivationUnavailable(f"sympy cannot differentiate {_entry_name(name, key)}")
    if d != 0:
        ex[name][key] = d
        dd = _ddt(d, M)
        if dd.has(sp.Derivative):
            raise DerivationUnavailable(f"sympy cannot differentiate {_entry_name(name, key)}")
        if dd != 0:
            ex[dname][key] = dd


def derive(tree, M: int) -> Derivatives:
    """Symbolic tc/sc of a #uscons tree and their derivatives (DerivationUnavailable)."""
    try:
        env = _Executor(tree, nst=1).execute()
        ntc, nsc = _count(env, "ntc"), _count(env, "nsc")
        tc = [env.get(("tc", (i,)), sp.Integer(0)) for i in range(1, ntc + 1)]
        sc = [env.get(("sc", (i,)), sp.Integer(0)) for i in range(1, nsc + 1)]
        allowed = {T} | {phi(k) for k in range(1, M + 1)}
        for name, vals in (("tc", tc), ("sc", sc)):
            for i, e in enumerate(vals, start=1):
                extra = e.free_symbols - allowed
                if extra:
                    raise DerivationUnavailable(
                        f"{name}({i}) uses {', '.join(sorted(map(str, extra)))}: only "
                        f"ti(1..{M}) and tm can be derived")
                if e.has(sp.zoo, sp.nan, sp.oo, -sp.oo):
                    raise DerivationUnavailable(f"{name}({i}) is not finite: {e}")
        ex = {k: {} for k in ("ptc", "pttc", "dptc", "dpttc", "psc", "dpsc")}
        for i, g in enumerate(tc, start=1):
            for j in range(1, M + 1):
                _put(ex, "ptc", "dptc", (i, j), sp.diff(g, phi(j)), M)
            _put(ex, "pttc", "dpttc", i, sp.diff(g, T), M)
        for i, s in enumerate(sc, start=1):
            for j in range(1, M + 1):
                _put(ex, "psc", "dpsc", (i, j), sp.diff(s, phi(j)), M)
        return Derivatives(ntc, nsc, M, ex)
    except DerivationUnavailable:
        raise
    except (ArithmeticError, TypeError, ValueError, RecursionError, NotImplementedError,
            AttributeError) as exc:
        raise DerivationUnavailable(f"sympy could not derive the section: {exc}") from None


__all__ = ["derive", "Derivatives", "DerivationUnavailable", "phi", "phid", "T"]
