"""Element vectors, loop terms and joint paths (thesis 3.1.1), vectorised.

Every element is the vector ``v_e = L_e (cos th_e, sin th_e)`` with

    L_e  = cl_e  + sL_e * phi[kL_e]           (eq. 3; no term when ivl = 0)
    th_e = alc_e * pi/180 + sA_e * phi[kA_e]  (eq. 4; no term when ialv = 0)

Both are linear in phi, so dL/dphi = ``SL`` and dth/dphi = ``SA`` are constant
(nel, M) matrices with one entry per row at most.  A loop is the signed sum of its
element vectors (eq. 1-2): ``C @ v`` with the loop incidence ``C`` (nl, nel); a
joint's position is the signed sum along its path: ``P @ v`` with ``P`` (nj, nel).
Velocities and accelerations follow from

    dv/dt   = Ld e + L thd n
    d2v/dt2 = (Ldd - L thd^2) e + (L thdd + 2 Ld thd) n,    e = (cos, sin), n = (-sin, cos)

which also gives the loop Jacobian (eq. 5-8) and the J-dot * phi-dot term of the
acceleration equation (eq. 9-12 contracted with phi-dot, exact).

Index arrays are built once per model; nothing here loops over elements.
"""
from __future__ import annotations

import functools
import math
from itertools import chain
from operator import attrgetter

import sys

import numpy as np


DEG = np.pi / 180.0
_DENSE_LIMIT = 250_000   # incidence matrices smaller than this many entries are dense


def _pairs(x, y):
    """(..., n, 2) with x and y along the last axis (cheaper than np.stack for short
    vectors)."""
    out = np.empty(x.shape + (2,))
    out[..., 0] = x
    out[..., 1] = y
    return out


def _matrix(rows, cols, vals, shape, dense, repeats=True):
    """The (rows, cols) -> vals matrix, repeated entries summed: dense or CSR.
    ``repeats=False`` promises that no (row, col) comes twice (a cheaper dense fill)."""
    if not dense:
        import scipy.sparse as sp   # (a large model only: scipy's import is 0.3 s of CPU)
        return sp.csr_array((vals, (rows, cols)), shape=shape)
    if not len(rows):   # (a model without loops)
        return np.zeros(shape)
    if not repeats:
        out = np.zeros(shape)
        out[rows, cols] = vals
        return out
    flat = np.bincount(np.asarray(rows, np.int64) * shape[1] + np.asarray(cols, np.int64),
                       weights=np.asarray(vals, float), minlength=shape[0] * shape[1])
    return flat.astype(float, copy=False).reshape(shape)   # (int when there is no entry)


class Lookup:
    """Where numbers stand in an int array of keys (record numbers): ``Lookup(keys)(n)``
    gives for each of the int array ``n`` the position of the key equal to it, -1 where
    none is; of repeated keys the last position (``first=True``: the first one)."""

    def __init__(self, keys, first: bool = False):
        self.keys = keys = np.asarray(keys, np.int64)
        self.table = None
        #: no key repeats (then first and last are the same)
        self.distinct = True
        if not keys.size:
            return
        #: the smallest and the largest key
        self.lo, self.hi = lo, hi = int(keys.min()), int(keys.max())
        if hi - lo <= 4 * keys.size + 64:   # numbered about 1..n, as usual: a table
            table = np.full(hi - lo + 3, -1, np.int64)   # (-1 at both ends: not a key)
            table[keys - (lo - 1)] = np.arange(keys.size)
            if np.count_nonzero(table >= 0) == keys.size:
                self.table, self._offset = table, lo - 1
                return
        self.distinct = False
        self.order = np.argsort(keys, kind="stable")
        self.ordered = keys[self.order]
        self.side = "left" if first else "right"

    def __call__(self, numbers) -> np.ndarray:
        if self.table is not None:   # (take clips to the ends, which say "not a key")
            return self.table.take(np.subtract(numbers, self._offset, dtype=np.int64),
                                   mode="clip")
        numbers = np.asarray(numbers, np.int64)
        if not self.keys.size:
            return np.full(numbers.shape, -1, np.int64)
        pos = np.searchsorted(self.ordered, numbers, side=self.side)
        if self.side == "right":
            pos -= 1
        pos = np.clip(pos, 0, self.keys.size - 1)
        return np.where(self.ordered[pos] == numbers, self.order[pos], -1)


def lookup(numbers, keys, first: bool = False) -> np.ndarray:
    """:class:`Lookup` of ``keys`` asked once."""
    return Lookup(keys, first)(numbers)


_getter = functools.lru_cache(maxsize=None)(attrgetter)


class Columns:
    """The fields of the records of one list as arrays, each field read once: validate(),
    the freedom roles and the geometry share one reading.  Read field by field, not a
    tuple per record (1e5 new tuples set off the garbage collector).

    The arrays hold what int() and float() make of the values.  validate()'s number
    check has made sure of what that needs (it reports every other value): each
    integral value a whole number DAMES can hold, each tuple field (``Element.N``) of
    its full width, each list a list of such numbers."""

    def __init__(self, records):
        self.records = records
        self._values, self._arrays = {}, {}

    def __len__(self):
        return len(self.records)

    def values(self, name) -> list:
        """The field's values as they are."""
        vals = self._values.get(name)
        if vals is None:
            self._values[name] = vals = list(map(_getter(name), self.records))
        return vals

    def _array(self, key, make):
        if key not in self._arrays:
            self._arrays[key] = read_only(make())
        return self._arrays[key]

    def keep(self, name, kind, array) -> None:
        """Keep a reading of the field made elsewhere (validate()'s number check reads
        every field at once): ``kind`` 'ints', 'reals', 'slots' or 'lists', the form of
        that method's answer; 'flat' and 'lengths': the parts of a list field's)."""
        self._arrays[(name, kind)] = array

    def ints(self, name) -> np.ndarray:
        """An integral field as an int64 array."""
        return self._array((name, "ints"), lambda: np.fromiter(
            self.values(name), np.int64, len(self.records)))

    def reals(self, name) -> np.ndarray:
        """A real field as a float array."""
        return self._array((name, "reals"), lambda: np.fromiter(
            self.values(name), float, len(self.records)))

    def slots(self, name="N", width=6) -> np.ndarray:
        """A tuple field of ``width`` integers per record as an (n, width) int64 array."""
        return self._array((name, "slots"), lambda: np.fromiter(
            chain.from_iterable(self.values(name)), np.int64,
            width * len(self.records)).reshape(-1, width))

    def lists(self, name):
        """A list field as (the row of each entry, the entries flat, each list's length),
        int64 arrays; the rows ascend."""
        def make():
            vals = self.values(name)
            lengths = self._arrays.get((name, "lengths"))
            if lengths is None:
                lengths = np.fromiter(map(len, vals), np.int64, len(vals))
            flat = self._arrays.get((name, "flat"))
            if flat is None:
                flat = np.fromiter(chain.from_iterable(vals), np.int64, int(lengths.sum()))
            return np.repeat(np.arange(len(vals)), lengths), flat, lengths
        return self._array((name, "lists"), make)

    def stack(self, names) -> np.ndarray:
        """Integral fields as the rows of one (len(names), n) int64 array."""
        return self._array((tuple(names), "stack"),
                           lambda: np.stack([self.ints(name) for name in names]))

    def lookup(self, name, first: bool = False) -> Lookup:
        """The :class:`Lookup` of an integral field (the records' numbers)."""
        key = (name, "lookup", first)
        if key not in self._arrays:
            rows = self._arrays.get((name, "lookup", not first))
            self._arrays[key] = rows if rows is not None and rows.distinct else \
                Lookup(self.ints(name), first)
        return self._arrays[key]

    def virtual(self) -> np.ndarray:
        """Which elements are virtual (ar = ami = 0)."""
        return self._array(("virtual", "b"),
                           lambda: (self.reals("ar") == 0) & (self.reals("ami") == 0))


class ModelColumns:
    """The :class:`Columns` of each record list of a model."""

    def __init__(self, model):
        self.elements = Columns(model.elements)
        self.loops = Columns(model.loops)
        self.joints = Columns(model.joints)
        self.variable_masses = Columns(model.variable_masses)
        self.primaries = Columns(model.primaries)


def value_rows(records, fields, width: int) -> np.ndarray:
    """(width, n): ``width`` real fields of every record (``fields``: their attrgetter) as
    C-contiguous float rows, in one conversion."""
    return np.array(list(map(fields, records)), float).reshape(-1, width).T.copy()


_SIGNED = ("ivl", "ialv", "igiv", "igtv")


def _incidence(table, element_rows, nrows, nel):
    """(nrows, nel): +-1 where row r's signed list names an element (sums repeats);
    ``table``: the lists as :meth:`Columns.lists` gives them, ``element_rows`` the
    :class:`Lookup` of the element numbers."""
    rows, signed, _ = table
    if not rows.size:
        return _matrix(rows, rows, rows, (nrows, nel), nrows * nel <= _DENSE_LIMIT)
    cols = element_rows(np.abs(signed))
    keep = (cols >= 0) & (signed != 0)   # validate() reports unknown elements
    rows, cols, vals = rows[keep], cols[keep], np.sign(signed[keep]).astype(float)
    return _matrix(rows, cols, vals, (nrows, nel), nrows * nel <= _DENSE_LIMIT)


class GeometryIndex:
    """The topology's index arrays: what a model's numbers alone decide (the coordinate
    numbers of the lengths and angles, the loops, the paths, the joints at the element
    ends, which elements are virtual).  Built once per topology and shared, read-only,
    by every :class:`Geometry` of it (an :class:`~dames_core.assembly.Assembly` and
    those of :meth:`~dames_core.assembly.Assembly.with_values`)."""

    def __init__(self, model, columns: ModelColumns | None = None):
        cols = columns if columns is not None else ModelColumns(model)
        els, joints = cols.elements, cols.joints
        self.M = M = int(model.char.nco)
        self.nel = nel = len(els)
        self.nl = nl = len(cols.loops)
        ne, jn = els.ints("ne"), joints.ints("jn")
        self.element_numbers, self.joint_numbers = ne.tolist(), jn.tolist()
        self.nj = len(self.joint_numbers)
        self.element_index = {n: i for i, n in enumerate(self.element_numbers)}
        #: the row of each element number (the last element so numbered), as arrays
        self.element_rows = els.lookup("ne")
        self.joint_index = {n: i for i, n in enumerate(self.joint_numbers)}
        dense = nel * max(M, 1) <= _DENSE_LIMIT

        # SL, SA, SGI, SGT from ivl, ialv, igiv, igtv, all four at once; their entries
        # (rows ascending, cols, signs) are kept: dynamics selects with them
        signed = els.stack(_SIGNED)   # (4, nel)
        k = np.abs(signed) - 1
        which, rows = np.nonzero((k >= 0) & (k < M))   # which matrix, then rows ascending
        cols_, signs = k[which, rows], np.sign(signed[which, rows]).astype(float)
        ends = np.searchsorted(which, np.arange(5))
        entries = [(rows[a:b], cols_[a:b], signs[a:b]) for a, b in zip(ends[:-1], ends[1:])]
        if dense:
            out = np.zeros((4, nel, M))
            out[which, rows, cols_] = signs
            self.SL, self.SA, self.SGI, self.SGT = out
        else:
            self.SL, self.SA, self.SGI, self.SGT = (_matrix(*e, (nel, M), False)
                                                    for e in entries)
        #: (rows, cols, signs) of SL and SA, int/float arrays, one entry a row at most
        self.SL_entries, self.SA_entries = entries[:2]

        self.C = _incidence(cols.loops.lists("elements"), self.element_rows, nl, nel)
        # the paths are kept (P is built on first use: validate() never needs it, and a
        # chain's holds nj^2 / 2 entries)
        self._paths = joints.lists("path")
        # joints at the ends of every element (-1 when the joint number is unknown)
        joint_rows = joints.lookup("jn")
        self.nii = joint_rows(els.ints("nii")).astype(int)
        self.nti = joint_rows(els.ints("nti")).astype(int)
        self.virtual = els.virtual()
        read_only(self.SL, self.SA, self.SGI, self.SGT, self.C, self.nii, self.nti,
                  self.virtual, *self.SL_entries, *self.SA_entries)

    @functools.cached_property
    def P(self):
        """(nj, nel): the joint-path incidence, +-1 where a joint's path names an element."""
        return read_only(_incidence(self._paths, self.element_rows, self.nj, self.nel))

    def selector_sums(self, which):
        """(2 nel, r M) or None: the element sums of SL (rows 0..nel-1) and of SA (rows
        nel..) along the rows of the incidence ``which`` ("C": the loops, "P": the joint
        paths, r its rows), ``T[e, i M + m] = S[i, e] SL[e, m]``: one state's summed
        dv/dphi is then one product (:meth:`Geometry._summed_jacobians`).  None when S,
        SL or SA is sparse, or T would be large or empty (the element-by-element path then)."""
        sums = self.__dict__.setdefault("_selector_sums", {})
        if which not in sums:
            S = self.C if which == "C" else self.P
            T = None
            if all(isinstance(x, np.ndarray) for x in (S, self.SL, self.SA)) and \
                    0 < 2 * self.nel * S.shape[0] * self.M <= _DENSE_LIMIT:
                T = read_only(np.ascontiguousarray(np.concatenate(
                    [S.T[:, :, None] * self.SL[:, None, :],
                     S.T[:, :, None] * self.SA[:, None, :]]).reshape(2 * self.nel, -1)))
            sums[which] = T
        return sums[which]


def is_sparse(m) -> bool:
    """Whether ``m`` is a scipy.sparse matrix (never, where scipy.sparse was not
    imported: a small model's run does not load it)."""
    sp = sys.modules.get("scipy.sparse")
    return sp is not None and sp.issparse(m)


def dense(m):
    """``m`` as a dense array (a scipy.sparse matrix converted, a dense one as it is)."""
    return m.toarray() if is_sparse(m) else m


def _along(x, S):
    """S (rows, n) applied along the last axis of x: (n,) -> (rows,), and (..., n) ->
    (..., rows) in one product for any leading axes (K states, their rates); S dense
    or sparse."""
    if x.ndim == 1:
        return np.asarray(S @ x)
    if x.ndim == 2:
        return np.asarray(x @ S.T)
    y = np.asarray(x.reshape(math.prod(x.shape[:-1]), x.shape[-1]) @ S.T)
    return y.reshape(x.shape[:-1] + (S.shape[0],))


def _velocity_part(L, Ld, thd):
    """(a, b) of d2v/dt2's velocity terms, a e + b n: -L thd^2 along the element, 2 Ld thd
    across it (J-dot qd of eq. 19; d2v/dt2 adds Ldd e + L thdd n)."""
    return -(L * thd * thd), 2.0 * Ld * thd


def _turned(a, b, c, s):
    """a e + b n with e = (c, s), n = (-s, c): its (x, y)."""
    return a * c - b * s, a * s + b * c


def _sum_rows(S, rows):
    """S (r, nel) times element rows: (w, nel) -> (r, w) (as S @ rows.T), and (w, K,
    nel) -> (K, r, w) for K states (one product along the rows)."""
    if rows.ndim == 2:
        return np.asarray(S @ np.ascontiguousarray(rows.T))
    return np.moveaxis(_along(rows, S), 0, -1)


def read_only(*values):
    """Make the numpy arrays in ``values`` (dense or sparse, also inside tuples)
    read-only: a topology's parts are shared, no run may change them.  Returns the
    first value."""
    for x in values:
        if isinstance(x, np.ndarray):
            x.setflags(write=False)
        elif isinstance(x, tuple):
            read_only(*x)
        elif is_sparse(x):
            read_only(*(getattr(x, name, None) for name in ("data", "indices", "indptr")))
    return values[0] if values else None


class Geometry:
    """The model's vectorised geometric terms: its values (cl, alc, gic, gtc) over the
    topology's :class:`GeometryIndex`."""

    def __init__(self, model, columns: ModelColumns | None = None,
                 index: GeometryIndex | None = None):
        cols = columns if columns is not None else ModelColumns(model)
        els = cols.elements
        self.cl = els.reals("cl").copy()
        self.alc, self.gic, self.gtc = (els.reals(n) * DEG for n in ("alc", "gic", "gtc"))
        read_only(self.cl, self.alc, self.gic, self.gtc)
        #: the topology's index arrays (shared by every geometry of that topology)
        self.index = ix = index if index is not None else GeometryIndex(model, cols)
        self.M, self.nel, self.nl, self.nj = ix.M, ix.nel, ix.nl, ix.nj
        self.element_numbers, self.joint_numbers = ix.element_numbers, ix.joint_numbers
        self.element_index, self.joint_index = ix.element_index, ix.joint_index
        self.SL, self.SA, self.SGI, self.SGT = ix.SL, ix.SA, ix.SGI, ix.SGT
        self.SL_entries, self.SA_entries = ix.SL_entries, ix.SA_entries
        self.C, self.nii, self.nti, self.virtual = ix.C, ix.nii, ix.nti, ix.virtual
        self._last_joints = None   # (state, joint_kinematics) of the last state asked
        self._last = {}            # name -> (state, value) of the last state (_last_state)

    @property
    def P(self):
        """(nj, nel): the joint-path incidence, +-1 where a joint's path names an element."""
        return self.index.P

    # -- element terms: of one state, q (M,), or of K states at once, q (K, M) ----------
    # (every term below has both forms, the K-state one the same formulas over rows; the
    # elements are the last axis of the work arrays, so each sum over elements is one
    # product and each formula one operation over all states)
    def lengths_angles(self, q):
        """Element lengths L (nel,) and orientations theta (nel,) in radians ((K, nel)
        each for K states)."""
        q = np.asarray(q, dtype=float)
        return self.cl + _along(q, self.SL), self.alc + _along(q, self.SA)

    def freedom_angles(self, q):
        """Orientations (radians) of the freedom axes at the initial and terminal ends."""
        q = np.asarray(q, dtype=float)
        return self.gic + _along(q, self.SGI), self.gtc + _along(q, self.SGT)

    def slot_angles(self, q):
        """(nel, 6): global angle of the axis of each freedom slot N1..N6 (the order of
        ``freedoms.SLOTS``): x' at gamma, y' at gamma + 90 deg; a rotation slot carries
        its end's gamma."""
        return self._last_state("slot_angles", q, self._slot_angles)

    def _slot_angles(self, q):
        gi, gt = self.freedom_angles(q)
        return np.stack([gi, gi, gi + 90 * DEG, gt, gt, gt + 90 * DEG], axis=-1)

    def element_vectors(self, q, trig=None):
        """The element vectors v (nel, 2); ``trig`` = :meth:`trig` (q) when known."""
        L, c, s = self.trig(q) if trig is None else trig
        return _pairs(L * c, L * s)

    def trig(self, q):
        """(L, cos th, sin th), each (nel,): what the element terms of one q share
        (read-only; the last single state's are kept: one evaluation asks at one q for
        the constraints, the loads, Mq and the inertial forces)."""
        return self._last_state("trig", q, self._trig)

    def _trig(self, q):
        L, th = self.lengths_angles(q)
        return L, np.cos(th), np.sin(th)

    def _last_state(self, name, q, build):
        """``build(q)`` (a tuple of arrays, or an array), kept read-only for the last
        single float state asked under ``name`` (K states are built every time)."""
        if type(q) is not np.ndarray or q.ndim != 1 or q.dtype != float:
            return build(q)
        key = q.tobytes()
        last = self._last.get(name)     # (read once: another thread may replace it)
        if last is not None and last[0] == key:
            return last[1]
        out = build(q)
        read_only(*(out if isinstance(out, tuple) else (out,)))
        self._last[name] = (key, out)
        return out

    def element_derivatives(self, q, qd, qdd=None):
        """v, dv/dt and (when qdd is given) d2v/dt2, each (nel, 2): views of
        :meth:`element_terms`."""
        out = self.element_terms(q, qd, qdd)
        return out[..., 0:2], out[..., 2:4], (None if qdd is None else out[..., 4:6])

    def element_terms(self, q, qd, qdd=None):
        """(nel, 6) v, dv/dt, d2v/dt2 side by side (x, y of each; (nel, 4) without qdd):
        :meth:`_element_rows` transposed."""
        rows = self._element_rows(q, qd, qdd)
        return np.ascontiguousarray(rows.T if rows.ndim == 2 else np.moveaxis(rows, 0, -1))

    def _element_rows(self, q, qd, qdd=None):
        """(6, nel): the rows vx, vy, dvx/dt, dvy/dt, d2vx/dt2, d2vy/dt2 ((4, nel) without
        qdd; (6, K, nel) for K states: every row contiguous).

        Each is ``a e + b n`` (e = (cos, sin), n = (-sin, cos)) with (a, b) = (L, 0),
        (Ld, L thd), (Ldd - L thd^2, L thdd + 2 Ld thd): formed for all three at once."""
        # the rates of all three in one product each (SL, SA have one entry a row at
        # most, so each row is exactly SL @ q, SL @ qd, ...)
        x = np.array([q, qd] if qdd is None else [q, qd, qdd], dtype=float)
        a, b = _along(x, self.SL), _along(x, self.SA)   # (2|3, nel): L - cl, Ld, Ldd; ...
        a[0] += self.cl
        L, thd = a[0], b[1]
        th = self.alc + b[0]
        c, s = np.cos(th), np.sin(th)
        if qdd is not None:
            va, vb = _velocity_part(L, a[1], thd)
            a[2] += va
            b[2] *= L
            b[2] += vb
        b[1] *= L
        r = x.shape[0]
        out = np.empty((2 * r,) + th.shape)
        out[0], out[1] = a[0] * c, a[0] * s
        for j in range(1, r):
            out[2 * j], out[2 * j + 1] = _turned(a[j], b[j], c, s)
        return out

    def element_jacobians(self, q, trig=None):
        """d vx/d phi and d vy/d phi, each (nel, M) (dense; views of
        :meth:`_jacobian_rows`)."""
        dvx, dvy = self._jacobian_rows(self.trig(q) if trig is None else trig)
        return np.moveaxis(dvx, 0, -1), np.moveaxis(dvy, 0, -1)

    @functools.cached_property
    def _selector_entries(self):
        """(rows, cols, signs) of SL and of SA as arrays (one entry a row at most)."""
        return tuple((np.asarray(r, np.intp), np.asarray(c, np.intp), np.asarray(v, float))
                     for r, c, v in (self.SL_entries, self.SA_entries))

    def _jacobian_rows(self, trig):
        """(dvx, dvy), each (M, nel) ((M, K, nel) for K states): dv/dphi_m of every
        element, (cos, sin) SL - L (sin, -cos) SA (eq. 5-8), entry by entry of SL, SA."""
        L, c, s = trig
        (lr, lc, ls), (ar, ac, sa) = self._selector_entries
        dvx, dvy = np.zeros((2, self.M) + c.shape)
        if c.ndim == 1:
            dvx[lc, lr], dvy[lc, lr] = c[lr] * ls, s[lr] * ls
            dvx[ac, ar] -= (L * s)[ar] * sa
            dvy[ac, ar] += (L * c)[ar] * sa
        else:                      # (the states' axis between phi_m and the elements)
            dvx[lc, :, lr], dvy[lc, :, lr] = (c[:, lr] * ls).T, (s[:, lr] * ls).T
            dvx[ac, :, ar] -= ((L * s)[:, ar] * sa).T
            dvy[ac, :, ar] += ((L * c)[:, ar] * sa).T
        return dvx, dvy

    # -- loops (eq. 1-12) ----------------------------------------------------------------
    def _per_loop(self, rows):
        """(..., 2 nl): the sums of element rows x and y (2, ..., nel) along each loop, x
        then y of every loop."""
        out = _sum_rows(self.C, rows)                # (..., nl, 2)
        return out.reshape(out.shape[:-2] + (2 * self.nl,))

    def loop_residual(self, q):
        """(2 nl,): for each loop its x sum then its y sum (f1k, f2k)."""
        L, c, s = self.trig(q)
        return self._per_loop(np.array([L * c, L * s]))

    def loop_jacobian(self, q):
        """(2 nl, M): the partial derivatives of the loop equations (eq. 5-8)."""
        return self.loop_terms(q)[1]

    def _summed_jacobians(self, which, trig):
        """(2, r, M) or None: the x and y of dv/dphi (eq. 5-8, the formula of
        :meth:`_jacobian_rows`: (c, s) SL + L (-s, c) SA) summed along the rows of the
        incidence ``which`` (GeometryIndex.selector_sums) at one state, in one product."""
        T = self.index.selector_sums(which)
        if T is None:
            return None
        L, c, s = trig
        nel = self.nel
        W = np.empty((2, 2 * nel))
        W[0, :nel], W[1, :nel] = c, s
        np.multiply(L, s, out=W[0, nel:])
        W[0, nel:] *= -1.0
        np.multiply(L, c, out=W[1, nel:])
        return (W @ T).reshape(2, -1, self.M)

    def loop_terms(self, q):
        """(loop_residual, loop_jacobian) from one pass over the elements."""
        trig = L, c, s = self.trig(q)
        F = self._per_loop(np.array([L * c, L * s]))
        J2 = self._summed_jacobians("C", trig) if np.ndim(q) == 1 else None
        if J2 is not None:          # (2, nl, M) -> x, y of each loop
            return F, J2.transpose(1, 0, 2).reshape(2 * self.nl, self.M)
        dvx, dvy = self._jacobian_rows(trig)
        J = np.stack([_sum_rows(self.C, dvx), _sum_rows(self.C, dvy)], axis=-2)  # x, y of each loop
        J = J.reshape(J.shape[:-3] + (2 * self.nl, self.M))
        return F, J

    def loop_jdot_qd(self, q, qd):
        """(2 nl,): J-dot times phi-dot, the velocity terms of the acceleration equation
        (d2v/dt2 at qdd = 0; of one state from its trig and the rates alone)."""
        if np.ndim(q) == 1:
            L, c, s = self.trig(q)
            qd = np.asarray(qd, dtype=float)
            va, vb = _velocity_part(L, _along(qd, self.SL), _along(qd, self.SA))
            return self._per_loop(np.array(_turned(va, vb, c, s)))
        return self._per_loop(self._element_rows(q, qd, np.zeros_like(q))[4:6])

    # -- joints --------------------------------------------------------------------------
    def joint_positions(self, q):
        """(nj, 2): every joint's x, y from its element path."""
        L, c, s = self.trig(q)
        return _sum_rows(self.P, np.array([L * c, L * s]))

    def joint_kinematics(self, q, qd, qdd, joints=None):
        """Joint positions, velocities and accelerations, each (nj, 2), read-only;
        ``joints``: P @ :meth:`element_terms` (q, qd, qdd), (nj, 6), when the caller has
        it (the compiled rows).

        The last single state's are kept: an output row asks twice at one state (the
        structure's inertia loads, then the row itself)."""
        key = None
        if type(q) is np.ndarray and type(qd) is np.ndarray and type(qdd) is np.ndarray \
                and q.ndim == 1:
            key = (q.tobytes(), qd.tobytes(), qdd.tobytes(), q.dtype, qd.dtype, qdd.dtype)
            last = self._last_joints   # (read once: another thread may replace it)
            if last is not None and last[0] == key:
                return last[1]
        # (nj, 6): one product
        x = _sum_rows(self.P, self._element_rows(q, qd, qdd)) if joints is None else joints
        if key is not None:
            x.setflags(write=False)      # the views below are read-only too
        out = (x[..., 0:2], x[..., 2:4], x[..., 4:6])
        if key is not None:
            self._last_joints = (key, out)
        return out

    def joint_jacobians(self, q):
        """d x_j/d phi and d y_j/d phi, each (nj, M): how joints move with the coordinates."""
        trig = self.trig(q)
        J2 = self._summed_jacobians("P", trig) if np.ndim(q) == 1 else None
        if J2 is not None:
            return J2[0], J2[1]
        dvx, dvy = self._jacobian_rows(trig)
        return _sum_rows(self.P, dvx), _sum_rows(self.P, dvy)
