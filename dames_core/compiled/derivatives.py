"""The derived derivatives of a #uscons as Python code: evaluated, and kept on disk,
without sympy.

:mod:`dames_core.lang.derive` makes the expressions with sympy and has
``sympy.lambdify`` print them as Python functions; :class:`CompiledDerivatives`
evaluates those functions' source (the same source, whether it was printed in this
process or read from the cache, so a cached section gives the results of a fresh
derivation bit for bit).  :func:`derivation` is the door: the cache first, sympy only
on a miss (importing sympy costs a new process about a second, more than a small
model's whole run).

A cache entry (:mod:`dames_core.compiled.cache`, kind ``derived``) is keyed by the
section's parsed statements (its text, canonically: lines and columns included), the
number of coordinates M, the text of ``lang/derive.py`` and sympy's version; it holds
the counts and each function's source with the names it reads (module attributes or
numbers), or the reason the section cannot be derived.  An entry that does not load
(corrupt, or naming what this Python cannot import) is a miss.
"""
from __future__ import annotations

import hashlib
import importlib
import types
from pathlib import Path

import numpy as np

from ..errors import EvaluationError
from . import cache

#: the four evaluators: (name, the entries of its matrix, matrix, vector)
KINDS = {"position": ("ptc", "psc", "pttc"), "acceleration": ("dptc", "dpsc", "dpttc")}
_SPATIAL = ("psc", "dpsc")
FORMAT = "derived-1"        # the layout of an entry; a change of it is a new key


class Unportable(Exception):
    """A generated function reads a name that cannot be written down as a module
    attribute or a number: it runs, but is not cached."""


# -- the generated functions as text ---------------------------------------------------
def portable(fn) -> dict:
    """{source, globals} of a ``sympy.lambdify`` function: its source text and every
    global name it reads as ``["attr", module, name]``, ``["module", name]`` or
    ``["value", number]`` (Unportable when one is none of those)."""
    import inspect
    import re
    # lambdify numbers the dummies of the list arguments by a process-wide counter:
    # named by their order instead, the text of one section is the same in every process
    dummies = {}
    source = re.sub(r"\b_Dummy_\d+\b",
                    lambda m: dummies.setdefault(m.group(), f"_arg{len(dummies) + 1}"),
                    inspect.getsource(fn))
    names = {}
    for name in sorted(_global_names(compile(source, "<derived>", "exec"))):
        if name not in fn.__globals__:
            continue          # a builtin (min, abs) or an attribute name
        names[name] = _provenance(fn.__globals__[name])
    return dict(source=source, globals=names)


def _global_names(code) -> set:
    out = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            out |= _global_names(c)
    return out


def _provenance(v) -> list:
    if isinstance(v, types.ModuleType):
        return ["module", v.__name__]
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return ["value", float(v)]
    mod, name = getattr(v, "__module__", None), getattr(v, "__name__", None)
    if isinstance(mod, str) and isinstance(name, str):
        try:
            if getattr(importlib.import_module(mod), name) is v:
                return ["attr", mod, name]
        except (ImportError, AttributeError):
            pass
    raise Unportable(f"{v!r}")


def _load(code: dict):
    """The function of :func:`portable`'s ``code`` (ValueError and the import errors of
    a name it reads propagate: a cache entry that fails is a miss)."""
    ns = {}
    for name, how in code["globals"].items():
        if how[0] == "module":
            ns[name] = importlib.import_module(how[1])
        elif how[0] == "attr":
            ns[name] = getattr(importlib.import_module(how[1]), how[2])
        elif how[0] == "value":
            ns[name] = float(how[1])
        else:
            raise ValueError(f"unknown provenance {how!r}")
    exec(compile(code["source"], "<derived #uscons>", "exec"), ns)
    fns = [v for k, v in ns.items() if isinstance(v, types.FunctionType)
           and k not in code["globals"]]
    if len(fns) != 1:
        raise ValueError("a derived function's source defines no single function")
    return fns[0]


# -- evaluating them --------------------------------------------------------------------
class CompiledDerivatives:
    """The derived ptc ... dpsc of a #uscons, ready to evaluate.

    ``position(t, q, qd) -> (G, gt)`` and ``acceleration(t, q, qd) -> (Gdot, gtdot)``
    use the row layout of UserCode (tc rows first, then sc rows); ``position_batch``
    and ``acceleration_batch`` are the same of K states at once (t (K,), q, qd (K, M)
    -> (K, n, M), (K, n)).  ``code[kind]`` (kind: position, acceleration and their
    ``_batch``) is a function of :func:`portable` with, for one state, the ``names`` of
    its entries (for messages) and, for K states, the positions ``at`` of its entries
    in the flat layout; its ``source`` is None when every entry is zero.
    """

    def __init__(self, ntc: int, nsc: int, M: int, code: dict):
        self.ntc, self.nsc, self.M = int(ntc), int(nsc), int(M)
        self.code = code
        self._one = {k: self._evaluator(k, code[k]) for k in KINDS}
        self._many = {k: (list(code[k + "_batch"]["at"]), self._fn(code[k + "_batch"]))
                      for k in KINDS}

    def row(self, name, i) -> int:
        """The row (0-based) of entry i of ``name``: tc rows first, then sc rows."""
        return i - 1 + (self.ntc if name in _SPATIAL else 0)

    @staticmethod
    def _fn(code):
        """The function of ``code``: None when every entry is zero; the lambdified
        function itself for an :class:`Unportable` one (``fn``), else its source run."""
        if code["source"] is None:
            return None
        return code["fn"] if "fn" in code else _load(code)

    def _evaluator(self, kind, code):
        """(t, q, qd) -> (matrix, vector) of ``kind``: the flat list of the (n, M) matrix
        row by row, then the n-vector, shaped by one numpy call; its values checked."""
        n, M = self.ntc + self.nsc, self.M
        fn, names = self._fn(code), code["names"]

        def evaluate(t, q, qd):
            if fn is None:
                return np.zeros((n, M)), np.zeros(n)
            try:
                vals = fn(float(t), q.tolist(), qd.tolist())
            except (ArithmeticError, ValueError, TypeError) as exc:
                raise EvaluationError(f"a derived derivative cannot be evaluated at tm = "
                                      f"{t!r}: {exc}", section="uscons") from None
            s = sum(vals)
            if s - s != 0.0:
                bad = next(nm for nm, v in zip(names, vals) if v - v != 0.0)
                raise EvaluationError(f"the derived {bad} is not finite at tm = {t!r}",
                                      section="uscons")
            a = np.array(vals, dtype=float)
            return a[:n * M].reshape(n, M), a[n * M:]
        evaluate.names = names
        return evaluate

    def position(self, t, q, qd):
        return self._one["position"](t, q, qd)

    def acceleration(self, t, q, qd):
        return self._one["acceleration"](t, q, qd)

    def position_batch(self, t, Q, Qd):
        return self._evaluate_batch("position", t, Q, Qd)

    def acceleration_batch(self, t, Q, Qd):
        return self._evaluate_batch("acceleration", t, Q, Qd)

    def _evaluate_batch(self, kind, t, Q, Qd):
        """The layout of :meth:`_evaluator` for K states, by numpy (no checks: NaN and inf
        stay in the values)."""
        n, M = self.ntc + self.nsc, self.M
        at, fn = self._many[kind]
        K = Q.shape[0]
        out = np.zeros((K, n * M + n))
        if fn is not None:
            with np.errstate(all="ignore"):
                vals = fn(t, [Q[:, j] for j in range(M)], [Qd[:, j] for j in range(M)])
            for k, v in zip(at, vals):
                out[:, k] = v
        return out[:, :n * M].reshape(K, n, M), out[:, n * M:]

    @property
    def portable(self) -> bool:
        """Whether every function is source text that :meth:`record` can store."""
        return not any("fn" in c for c in self.code.values())

    def record(self) -> dict:
        """The cache entry of these derivatives (JSON)."""
        return dict(ntc=self.ntc, nsc=self.nsc, M=self.M, code=self.code)


# -- the door ---------------------------------------------------------------------------
_DERIVE_PY = Path(__file__).resolve().parent.parent / "lang" / "derive.py"


def _source_stamp() -> str:
    """What else decides a derivation: derive.py's text and sympy's version (read
    without importing either)."""
    try:
        text = _DERIVE_PY.read_bytes()
    except OSError:
        text = b""
    try:
        from importlib.metadata import version
        sympy = version("sympy")
    except Exception:      # not installed as a distribution: the text alone
        sympy = "?"
    return hashlib.sha256(text).hexdigest() + " sympy " + sympy


def section_key(tree, M: int) -> str:
    """The cache key of a parsed #uscons and M: its statements (``repr`` of the body is
    the text's canonical form: every node with its line and column), M, FORMAT and
    :func:`_source_stamp`."""
    return cache.key(FORMAT, _source_stamp(), str(int(M)), repr(tree.body))


def from_record(rec, M: int):
    """(CompiledDerivatives or None, the reason it is None) of a cache entry, or
    None when the entry does not load."""
    try:
        if "unavailable" in rec:
            return None, str(rec["unavailable"])
        if int(rec["M"]) != int(M):
            return None
        return CompiledDerivatives(rec["ntc"], rec["nsc"], rec["M"], rec["code"]), ""
    except Exception:     # a corrupt or foreign entry, whatever it holds: a miss
        return None


def derivation(tree, M: int):
    """(derivatives or None, the reason it is None) of a parsed #uscons with M
    coordinates: from the cache when it holds the section, else derived by sympy
    (:func:`dames_core.lang.derive.derive`) and stored, the reason as well."""
    k = section_key(tree, M) if cache.enabled() else None
    if k is not None:
        rec = cache.read_json("derived", k)
        hit = from_record(rec, M) if isinstance(rec, dict) else None
        if hit is not None:
            return hit
    from ..lang.derive import DerivationUnavailable, derive   # sympy: only on a miss
    try:
        d = derive(tree, M)
    except DerivationUnavailable as e:
        if k is not None:
            cache.write_json("derived", k, dict(unavailable=str(e)))
        return None, str(e)
    if k is not None and d.portable:
        cache.write_json("derived", k, d.record())
    return d, ""


__all__ = ["CompiledDerivatives", "derivation", "portable", "section_key", "Unportable",
           "KINDS"]
