"""The user code of a model, compiled once per run (docs/design.md, "The user code contract").

Rows of g, G, gt are tc(1..ntc) then sc(1..nsc); columns of G are phi1..phiM.
With ``derive`` on (and the derivation possible) ptc ... dpsc come from sympy and
the hand-written entries are only compared (one warning per entry); otherwise the
hand-written entries are used and missing ones are 0, as in the thesis.

#uscons also runs on K states at once (``position_batch``, ``acceleration_batch``:
the batched kinematics, :mod:`dames_core.accel.batch`), through the same row layout
and the same derivative test as one state.
"""
from __future__ import annotations

import functools

import numpy as np

from ..errors import EvaluationError, LanguageError
from ..model import SECTION_NAMES
from .codegen import CompiledSection
from .parser import Assign, If, parse_section, refs, walk

#: a hand-written entry u differs from the derived d when |u-d| > ATOL + RTOL*max(|u|,|d|).
#: RTOL allows the thesis's constants rounded to 4-5 digits (Example 5: 2.4674 = 2*pi*0.3927)
ATOL, RTOL = 1e-6, 1e-4
_SPATIAL = ("sc", "psc", "dpsc")   # rows after the ntc time-dependent ones
_STATE = {"ti", "tiv", "tia", "tm", "nst"}


class ArrayModeUnavailable(Exception):
    """#uscons cannot run on arrays of states: it writes ti/tiv, or a condition or an
    index depends on the state or the time (the message says what failed)."""


def mismatch(u, d):
    """Whether a hand-written entry u differs from the derived d (scalars or arrays,
    elementwise; NaN differs)."""
    return ~(np.abs(u - d) <= ATOL + RTOL * np.maximum(np.abs(u), np.abs(d)))


def _initial_state(model):
    M = model.char.nco
    q = np.array(model.initial_coordinates(), dtype=float).reshape(M)
    return q, np.array(model.initial_velocities(), dtype=float).reshape(M)


@functools.lru_cache(maxsize=64)   # kept with the compiled section (a tree walk a run)
def _reads_state(sec: CompiledSection) -> bool:
    """Whether any statement of the section reads the state (else its outputs are
    the same at every call: a #drive that only sets fpc to constants)."""
    for s in walk(sec.tree.body):
        exprs = (s.cond,) if isinstance(s, If) else \
            (s.target, s.expr) if isinstance(s, Assign) else ()
        if any(r.name in _STATE for e in exprs for r in refs(e)):
            return True
    return False


_COMPILED: dict = {}     # (name, text, M, npc) -> CompiledSection, the 64 last used


def _compile_section(name, text, M, npc):
    """(CompiledSection or None, [LanguageError, ...]).  A section that compiles is kept
    for the next run of the same text (check, run, sweeps): it holds no state of a run.
    Errors are not kept (each caller gets its own exception objects)."""
    key = (name, text, M, npc)
    sec = _COMPILED.pop(key, None)
    if sec is not None:
        _COMPILED[key] = sec      # the most recently used last: evicted last
        return sec, []
    tree, errs = parse_section(text, name, M, npc)
    if errs:
        return None, list(errs)
    try:
        sec = CompiledSection(tree, M, npc)
    except LanguageError as e:
        return None, [e]
    if len(_COMPILED) >= 64:
        _COMPILED.pop(next(iter(_COMPILED)))
    _COMPILED[key] = sec
    return sec, []


@functools.lru_cache(maxsize=64)
def _derivation(sec, M):
    """(Derivatives or None, the reason it is None) of a compiled #uscons, kept with it."""
    from ..compiled.derivatives import derivation   # the on-disk cache; sympy on a miss
    return derivation(sec.tree, M)


def compile_model_code(model) -> tuple:
    """({section: CompiledSection}, [every LanguageError]): the sections for
    ``UserCode(model, sections)`` when the list is empty (validate() checks, then counts)."""
    M, npc = int(model.char.nco), int(model.char.npc)
    compiled, errors = {}, []
    for name in SECTION_NAMES:
        sec, errs = _compile_section(name, model.code.get(name) or "", M, npc)
        errors.extend(errs)
        if sec is not None:
            compiled[name] = sec
    return compiled, errors


def counts_are_fixed(sections) -> bool:
    """Whether #uscons gives the same ntc and nsc to every model with these sections: it
    reads and writes no state (so its counts need not be run for again)."""
    cons = sections["uscons"]
    return not _reads_state(cons) and not cons.writes_state


def check_model_code(model) -> list:
    """Every compile error of the model's three sections (an empty list when all is well)."""
    return compile_model_code(model)[1]


class UserCode:
    """The three sections of a model, ready to evaluate (see the module docstring)."""

    def __init__(self, model, sections, derive=True, check=True, counts=None):
        """``counts``: (ntc, nsc) of these sections at this model's initial state when
        known (an Assembly's), else #uscons runs once at the initial state to give them."""
        self.M, self.npc = int(model.char.nco), int(model.char.npc)
        self.sections = sections
        self.check = check
        self.warnings: list = []
        self._warned: set = set()
        self._zeros = [0.0] * self.M
        cons = sections["uscons"]
        self._cons, self._load, self._drive = cons, sections["usload"], sections["drive"]
        self._constant = {name: not _reads_state(sec) for name, sec in sections.items()}
        self._cache = {}       # section name -> outputs of a constant section
        self._checked = {}     # 'position'/'acceleration' -> the last time checked
        if counts is None:
            q, qd = _initial_state(model)
            out = self._run(cons, 0.0, q, qd, 1.0)
            counts = tuple(self._count(out, n) for n in ("ntc", "nsc"))
        self.ntc, self.nsc = counts
        self.n = self.ntc + self.nsc
        self.derivatives, self.derivation_note = None, "derivation is off"
        if derive:
            self._derive()

    def _derive(self):
        """The derivatives of #uscons from sympy, or the warning why there are none."""
        self.derivatives, why = _derivation(self._cons, self.M)
        if self.derivatives is not None:
            self.derivation_note = "derived with sympy"
        else:
            self.derivation_note = why
            self.warnings.append(f"#uscons: the derivatives could not be derived "
                                 f"({why}); the hand-written entries are used")
        if self.derivatives and (self.derivatives.ntc, self.derivatives.nsc) != \
                (self.ntc, self.nsc):
            self.derivation_note = "the derived counts differ from the initial run"
            self.warnings.append(f"#uscons: {self.derivation_note}; the hand-written "
                                 f"entries are used")
            self.derivatives = None

    @classmethod
    def from_model(cls, model, derive=True, check=True) -> "UserCode":
        sections, errors = compile_model_code(model)
        if errors:
            first = errors[0]
            if len(errors) > 1:
                first = LanguageError(f"{first.message} (and {len(errors) - 1} more error(s) "
                                      f"in the code)", section=first.section, line=first.line,
                                      column=first.column)
            raise first
        return cls(model, sections, derive=derive, check=check)

    def _checking(self, kind, t) -> bool:
        """Whether to compare the hand-written derivatives now: at the first evaluation
        of every time step (Newton's further iterations at that t are not re-checked)."""
        if not self.check or self._checked.get(kind) == t:
            return False
        self._checked[kind] = t
        return True

    def constant(self, name) -> bool:
        """Whether section ``name`` gives the same outputs whatever the state and time."""
        return self._constant[name]

    # -- running a section ------------------------------------------------------------------
    def _run_cached(self, name, sec, t, q, qd, nst=1.0, qdd=None):
        """_run of q, qd (and qdd) as float arrays, once only for a constant section (it
        writes no state: it reads none)."""
        if name in self._cache:
            return self._cache[name]
        out = self._run(sec, t, np.asarray(q, float), np.asarray(qd, float), nst,
                        None if qdd is None else np.asarray(qdd, float))
        if self._constant[name] and not sec.writes_state:
            self._cache[name] = out
        return out

    def _run(self, sec: CompiledSection, t, q, qd, nst, qdd=None):
        ti, tiv = q.tolist(), qd.tolist()
        tia = qdd.tolist() if qdd is not None else self._zeros
        out = sec(ti, tiv, tia, float(t), nst)
        if sec.writes_state:
            q[:] = ti
            qd[:] = tiv
        return out

    @staticmethod
    def _output(sec, out, name) -> dict:
        k = sec.slot.get(name)
        return out[k] if k is not None else {}

    def _count(self, out, name) -> int:
        k = self._cons.slot.get(name)
        v = out[k] if k is not None else 0.0
        if v != int(v) or v < 0:
            line, col = self._cons.tree.first_write.get(name, (None, None))
            raise EvaluationError(f"{name} must be a whole number >= 0, got {v!r}",
                                  section="uscons", line=line, column=col)
        return int(v)

    def _rows(self, name, entries, count, offset, vec, mat=None):
        """Put tc/sc-style entries (row i, or (i, j)) into vec or mat rows offset+i-1
        (of one state, or along the last axes of K states' (K, n) and (K, n, M))."""
        for key, v in entries.items():
            i = key[0] if mat is not None else key
            if i > count:
                raise self._row_error(name, key)
            if mat is None:
                vec[..., offset + i - 1] = v
            else:
                mat[..., offset + i - 1, key[1] - 1] = v

    def _row_error(self, name, key) -> EvaluationError:
        idx = key if isinstance(key, tuple) else (key,)
        line, col = self._cons.tree.first_write.get(name, (None, None))
        what, count = ("nsc", self.nsc) if name in _SPATIAL else ("ntc", self.ntc)
        return EvaluationError(f"{name}({','.join(map(str, idx))}) is assigned but {what} = "
                               f"{count}", section="uscons", line=line, column=col)

    def _matrix(self, out, tname, sname, vname, lead=()):
        G, gv = np.zeros(lead + (self.n, self.M)), np.zeros(lead + (self.n,))
        self._rows(tname, self._output(self._cons, out, tname), self.ntc, 0, None, G)
        self._rows(sname, self._output(self._cons, out, sname), self.nsc, self.ntc, None, G)
        self._rows(vname, self._output(self._cons, out, vname), self.ntc, 0, gv)
        return G, gv

    def _written(self, out, G, gv, names):
        """(name, key, hand-written u, derived d) of every hand-written entry of names
        (matrix, matrix, vector) next to the derived G, gv (of one state, or of K
        states: then u and d along the first axis)."""
        for name, arr in zip(names, (G, G, gv)):
            offset = self.ntc if name in _SPATIAL else 0
            count = self.nsc if name in _SPATIAL else self.ntc
            for key, u in self._output(self._cons, out, name).items():
                two = isinstance(key, tuple)
                i = key[0] if two else key
                if i > count:
                    raise self._row_error(name, key)
                d = arr[..., offset + i - 1, key[1] - 1] if two else arr[..., offset + i - 1]
                yield name, key, u, d

    def _compare(self, t, out, G, gv, names):
        for name, key, u, d in self._written(out, G, gv, names):
            if (name, key) not in self._warned and mismatch(u, d):
                self._warned.add((name, key))
                two = isinstance(key, tuple)
                label = f"{name}({','.join(map(str, key)) if two else key})"
                self.warnings.append(f"#uscons: the hand-written {label} = {float(u):.10g} "
                                     f"differs from the derived {float(d):.10g} at tm = "
                                     f"{float(t):.6g} (the derived value is used)")

    def differs(self, out, G, gv, names) -> bool:
        """Whether a hand-written entry of K states' outputs ``out`` (of
        :meth:`position_batch` or :meth:`acceleration_batch`) differs from the derived
        one at some state: the test :meth:`position` warns by, without warning."""
        return any(np.any(mismatch(u, d)) for _, _, u, d in self._written(out, G, gv, names))

    def checkpoint(self):
        """The derivative check's record (the warnings given, the entries and times
        checked), for :meth:`rollback`."""
        return list(self.warnings), set(self._warned), dict(self._checked)

    def rollback(self, saved):
        """Back to a :meth:`checkpoint` (a run that starts again gives its warnings
        again)."""
        self.warnings[:], self._warned, self._checked = saved[0], set(saved[1]), dict(saved[2])

    # -- the contract ---------------------------------------------------------------------
    def position(self, t, q, qd):
        """(g, G, gt) at nst = 1; clamps the section makes are written into q and qd."""
        if not self.n and not self._cons.writes_state:
            # no rows and no clamps: nothing of its run is read (a loop model's Newton
            # asks at every iteration)
            return np.zeros(0), np.zeros((0, self.M)), np.zeros(0)
        out = self._run(self._cons, t, q, qd, 1.0)
        g = np.zeros(self.n)
        self._rows("tc", self._output(self._cons, out, "tc"), self.ntc, 0, g)
        self._rows("sc", self._output(self._cons, out, "sc"), self.nsc, self.ntc, g)
        if self.derivatives is None:
            G, gt = self._matrix(out, "ptc", "psc", "pttc")
        else:
            G, gt = self.derivatives.position(t, q, qd)
            if self._checking("position", t):
                self._compare(t, out, G, gt, ("ptc", "psc", "pttc"))
        return g, G, gt

    def acceleration_terms(self, t, q, qd):
        """(Gdot, gtdot) at nst = 2: G qdd + Gdot qd + gtdot = 0."""
        der = self.derivatives
        if der is not None and not self.check and not self._cons.writes_state:
            return der.acceleration(t, q, qd)
        out = self._run(self._cons, t, q, qd, 2.0)
        if der is None:
            return self._matrix(out, "dptc", "dpsc", "dpttc")
        Gd, gtd = der.acceleration(t, q, qd)
        if self._checking("acceleration", t):
            self._compare(t, out, Gd, gtd, ("dptc", "dpsc", "dpttc"))
        return Gd, gtd

    # -- K states at once ----------------------------------------------------------------
    def _run_batch(self, t, Q, Qd, nst):
        """#uscons's outputs of K states (t (K,), Q, Qd (K, M)): ArrayModeUnavailable
        when the section cannot run on arrays."""
        if self._cons.writes_state:
            raise ArrayModeUnavailable("#uscons writes ti/tiv")
        K = Q.shape[0]
        ti = [Q[:, j] for j in range(self.M)]
        tiv = [Qd[:, j] for j in range(self.M)]
        try:
            with np.errstate(all="ignore"):
                return self._cons.run_on_arrays(ti, tiv, [np.zeros(K)] * self.M, t,
                                                float(nst))
        except Exception as e:   # a condition on an array, an index from the state ...
            raise ArrayModeUnavailable(f"#uscons in array mode: {type(e).__name__}") from None

    def position_batch(self, t, Q, Qd):
        """(g (K, n), G (K, n, M), gt (K, n), the section's outputs for :meth:`differs`)
        of K states: :meth:`position` of each, without its derivative check and its
        checks of the values (NaN and inf stay).  ArrayModeUnavailable when #uscons
        cannot run on arrays."""
        K = Q.shape[0]
        out = self._run_batch(t, Q, Qd, 1.0)
        g = np.zeros((K, self.n))
        self._rows("tc", self._output(self._cons, out, "tc"), self.ntc, 0, g)
        self._rows("sc", self._output(self._cons, out, "sc"), self.nsc, self.ntc, g)
        if self.derivatives is None:
            G, gt = self._matrix(out, "ptc", "psc", "pttc", (K,))
        else:
            G, gt = self.derivatives.position_batch(t, Q, Qd)
        return g, G, gt, out

    def acceleration_batch(self, t, Q, Qd):
        """(Gdot (K, n, M), gtdot (K, n), the outputs for :meth:`differs` or None) of K
        states: :meth:`acceleration_terms` of each (no derivative check; the outputs come
        with the derived values while ``check`` is on)."""
        K = Q.shape[0]
        der = self.derivatives
        if der is None:
            out = self._run_batch(t, Q, Qd, 2.0)
            return (*self._matrix(out, "dptc", "dpsc", "dpttc", (K,)), None)
        Gd, gtd = der.acceleration_batch(t, Q, Qd)
        return Gd, gtd, self._run_batch(t, Q, Qd, 2.0) if self.check else None

    def loads(self, t, q, qd, qdd=None) -> dict:
        """{freedom number: usl(i)}."""
        out = self._run_cached("usload", self._load, t, q, qd, 1.0, qdd)
        usl = self._output(self._load, out, "usl")
        return {int(k): float(v) for k, v in usl.items()} if usl else {}

    def drives(self, t, q, qd) -> np.ndarray:
        """fpc(1..npc) as an array."""
        out = self._run_cached("drive", self._drive, t, q, qd)
        f = np.zeros(self.npc)
        for k, v in self._output(self._drive, out, "fpc").items():
            f[k - 1] = v      # k <= npc is checked when compiling or running
        return f


def derivative_report(model, t, q, qd) -> list:
    """The hand-written derivatives that differ from the derived ones at one state.

    Each item is a sentence; when nothing can be derived the one item says why.
    """
    uc = UserCode.from_model(model, derive=True, check=True)
    if uc.derivatives is None:
        return [f"#uscons: nothing was derived: {uc.derivation_note}"]
    start = len(uc.warnings)
    q, qd = np.array(q, float), np.array(qd, float)
    uc.position(t, q.copy(), qd.copy())
    uc.acceleration_terms(t, q.copy(), qd.copy())
    return uc.warnings[start:]


__all__ = ["UserCode", "ArrayModeUnavailable", "check_model_code", "derivative_report",
           "mismatch", "ATOL", "RTOL"]
