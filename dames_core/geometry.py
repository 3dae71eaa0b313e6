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

import numpy as np
import scipy.sparse as sp


DEG = np.pi / 180.0
_DENSE_LIMIT = 250_000   # incidence matrices smaller than this many entries are dense
#: index lists from this many entries are converted with numpy; shorter ones one value
#: at a time, which costs less than numpy's ~1 us a call for a few values
NUMPY_FROM = 64


def _signed_index(n: int) -> tuple[int, float]:
    """A signed 1-based coordinate number -> (0-based index or -1, sign)."""
    n = int(n)
    if n == 0:
        return -1, 0.0
    return abs(n) - 1, (1.0 if n > 0 else -1.0)




def _pairs(x, y):
    """(..., n, 2) with x and y along the last axis (cheaper than np.stack for short
    vectors)."""
    out = np.empty(x.shape + (2,))
    out[..., 0] = x
    out[..., 1] = y
    return out


def _coordinate_matrix(signed_numbers, M: int):
    """(nel, M) matrix with sign at column |n|-1 of each row, from signed numbers."""
    rows, cols, vals = [], [], []
    for r, n in enumerate(signed_numbers):
        k, s = _signed_index(n)
        if 0 <= k < M:
            rows.append(r); cols.append(k); vals.append(s)
    return rows, cols, vals


def _int_array(values):
    """``values`` as an int64 array when they are all integers numpy can hold, else None
    (the callers then take the slower path that converts each value with int())."""
    try:
        a = np.asarray(values)
    except (OverflowError, ValueError, TypeError):
        return None
    if a.ndim == 1 and a.size == 0:
        return np.zeros(0, np.int64)
    if a.ndim != 1 or a.dtype.kind not in "iub" or a.dtype == np.uint64:
        return None
    return a.astype(np.int64, copy=False)


def _matrix(rows, cols, vals, shape, dense, repeats=True):
    """The (rows, cols) -> vals matrix, repeated entries summed: dense or CSR.
    ``repeats=False`` promises that no (row, col) comes twice (a cheaper dense fill)."""
    if not dense:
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


def signed_lists(lists):
    """Lists of signed numbers as (row of each entry, the entries flat), int arrays; None
    when an entry is no integer numpy holds (then loop over the lists instead)."""
    lists = [s if isinstance(s, list) else list(s) for s in lists]
    lengths = np.fromiter(map(len, lists), np.int64, len(lists))
    flat = _int_array(list(chain.from_iterable(lists)))
    if flat is None:
        return None
    return np.repeat(np.arange(len(lists)), lengths), flat


def _lookup(numbers, index: dict):
    """index[n] for an int array of numbers (-1 where n is not a key)."""
    keys = _int_array(list(index))
    if keys is None or not keys.size:
        return np.full(numbers.shape, -1, np.int64)
    vals = np.fromiter(index.values(), np.int64, len(index))
    lo, hi = int(keys.min()), int(keys.max())
    if hi - lo <= 4 * keys.size + 64:   # numbered about 1..n, as usual: a table
        table = np.full(hi - lo + 1, -1, np.int64)
        table[keys - lo] = vals
        inside = (numbers >= lo) & (numbers <= hi)
        return np.where(inside, table[np.where(inside, numbers - lo, 0)], -1)
    order = np.argsort(keys)
    keys, vals = keys[order], vals[order]
    pos = np.minimum(np.searchsorted(keys, numbers), keys.size - 1)
    return np.where(keys[pos] == numbers, vals[pos], -1)


class Columns:
    """Fields of many records of one list as arrays, each field read once: validate(), the
    freedom roles and the geometry of a run share one reading (fetching one field of
    1e5 elements costs ~5 ms).  Field by field rather than a tuple per record: 1e5 new
    tuples set off the garbage collector over the whole model."""

    def __init__(self, records):
        self.records = records
        self._values, self._types, self._arrays = {}, {}, {}

    def __len__(self):
        return len(self.records)

    def values(self, name) -> list:
        if name not in self._values:
            self._values[name] = vals = list(map(attrgetter(name), self.records))
            self._types[name] = set(map(type, vals))
        return self._values[name]

    def array(self, name, types=(int,), dtype=np.int64):
        """The field as an array; None when a value's type is not one of ``types``
        (the callers then read value by value, keeping int()'s and float()'s meaning)."""
        vals = self.values(name)
        if not self._types[name] <= set(types):
            return None
        key = (name, np.dtype(dtype).char)
        if key not in self._arrays:
            try:
                self._arrays[key] = np.fromiter(vals, dtype, len(vals))
            except OverflowError:
                self._arrays[key] = None
        return self._arrays[key]

    def slots(self, name="N", width=6):
        """A tuple field of ``width`` plain ints per record as an (n, width) array, or None."""
        key = (name, "slots")
        if key not in self._arrays:
            vals, out = self.values(name), None
            if self._types[name] == {tuple} and set(map(len, vals)) == {width} and \
                    set(map(type, chain.from_iterable(vals))) == {int}:
                try:
                    out = np.fromiter(chain.from_iterable(vals), np.int64,
                                      width * len(vals)).reshape(-1, width)
                except OverflowError:
                    pass
            self._arrays[key] = out
        return self._arrays[key]

    def virtual(self):
        """Which elements are virtual (ar = ami = 0), or None (then ask each record)."""
        ar, ami = (self.array(n, (int, float), float) for n in ("ar", "ami"))
        return None if ar is None or ami is None else (ar == 0) & (ami == 0)


def value_rows(records, fields, width: int) -> np.ndarray:
    """(width, n): ``width`` real fields of every record (``fields``: their attrgetter) as
    C-contiguous float rows, in one conversion (a numpy call a field costs more for a
    few records)."""
    return np.array(list(map(fields, records)), float).reshape(-1, width).T.copy()


def element_columns(model) -> Columns | None:
    """The :class:`Columns` of the model's elements when there are enough to pay for
    numpy (else None: one value at a time is cheaper)."""
    return Columns(model.elements) if len(model.elements) >= NUMPY_FROM else None


_SIGNED = ("ivl", "ialv", "igiv", "igtv")
_VALUES = attrgetter("cl", "alc", "gic", "gtc")
_SCALE = np.array([[1.0], [DEG], [DEG], [DEG]])   # cl as it is, the angles to radians


def _read_columns(cols: Columns) -> dict | None:
    """The element fields the geometry reads, as arrays; None when one is no plain
    number (then every value goes through int() or float(), as it always did)."""
    out = {n: cols.array(n) for n in ("ne", "nii", "nti") + _SIGNED}
    out.update({n: cols.array(n, (int, float), float) for n in ("cl", "alc", "gic", "gtc")})
    out["virtual"] = cols.virtual()
    return None if any(v is None for v in out.values()) else out


def _incidence(lists, e_index, nrows, nel, table=None):
    """(nrows, nel): +-1 where row r's signed list names an element (sums repeats);
    ``table``: the lists' :func:`signed_lists` when already made (lists unused)."""
    if table is None:
        lists = list(lists)
        table = signed_lists(lists) if sum(map(len, lists)) >= NUMPY_FROM else None
    if table is not None:
        rows, signed = table
        cols = _lookup(np.abs(signed), e_index)
        keep = (cols >= 0) & (signed != 0)   # validate() reports unknown elements
        rows, cols, vals = rows[keep], cols[keep], np.sign(signed[keep]).astype(float)
    else:
        rows, cols, vals = [], [], []
        for r, signed in enumerate(lists):
            for s in map(int, signed):
                i = e_index.get(abs(s)) if s else None
                if i is not None:
                    rows.append(r); cols.append(i); vals.append(1.0 if s > 0 else -1.0)
    return _matrix(rows, cols, vals, (nrows, nel), nrows * nel <= _DENSE_LIMIT)


class GeometryIndex:
    """The topology's index arrays: what a model's numbers alone decide (the coordinate
    numbers of the lengths and angles, the loops, the paths, the joints at the element
    ends, which elements are virtual).  Built once per topology and shared, read-only,
    by every :class:`Geometry` of it (an :class:`~dames_core.assembly.Assembly` and
    those of :meth:`~dames_core.assembly.Assembly.with_values`)."""

    def __init__(self, model, read: dict | None = None):
        els = list(model.elements)
        self.M = M = int(model.char.nco)
        self.nel = nel = len(els)
        self.nl = nl = len(model.loops)
        self.element_numbers = read["ne"].tolist() if read else [int(e.ne) for e in els]
        self.joint_numbers = [int(j.jn) for j in model.joints]
        self.nj = len(self.joint_numbers)
        self.element_index = e_index = {ne: i for i, ne in enumerate(self.element_numbers)}
        self.joint_index = j_index = {jn: i for i, jn in enumerate(self.joint_numbers)}
        dense = nel * max(M, 1) <= _DENSE_LIMIT

        # SL, SA, SGI, SGT from ivl, ialv, igiv, igtv: one pass over the four together
        if read:
            n = np.stack([read[k] for k in _SIGNED]).T.ravel()
        else:
            signed = [(e.ivl, e.ialv, e.igiv, e.igtv) for e in els]
            n = _int_array([x for four in signed for x in four]) if 4 * nel >= NUMPY_FROM \
                else None
        # their entries (rows ascending, cols, signs) are kept: dynamics selects with them
        if n is None and dense:   # few, or not all numpy integers: one value at a time
            out = [np.zeros((nel, M)) for _ in range(4)]
            entries = [([], [], []) for _ in range(4)]
            for r, four in enumerate(signed):
                if four == (0, 0, 0, 0):
                    continue   # (most often: a fixed element)
                for S, (rows, cols, vals), number in zip(out, entries, four):
                    k, sign = _signed_index(number)
                    if 0 <= k < M:
                        S[r, k] = sign
                        rows.append(r); cols.append(k); vals.append(sign)
        elif n is None:
            entries = [_coordinate_matrix([four[i] for four in signed], M) for i in range(4)]
            out = [_matrix(*e, (nel, M), dense, False) for e in entries]
        else:   # the same entries as _coordinate_matrix, without a Python loop
            n = n.reshape(nel, 4).T
            k = np.abs(n) - 1
            rows = [np.flatnonzero((ki >= 0) & (ki < M)) for ki in k]
            entries = [(r, ki[r], np.sign(ni[r]).astype(float)) for r, ki, ni in zip(rows, k, n)]
            out = [_matrix(*e, (nel, M), dense, False) for e in entries]
        self.SL, self.SA, self.SGI, self.SGT = out
        #: (rows, cols, signs) of SL and SA: lists or int/float arrays, one entry a row at most
        self.SL_entries, self.SA_entries = (tuple(e) for e in entries[:2])

        self.C = _incidence([lp.elements for lp in model.loops], e_index, nl, nel)
        # the paths are copied now (P is built on first use: validate() never needs it,
        # and a chain's holds nj^2 / 2 entries); as arrays when long
        paths = [j.path for j in model.joints]
        table = signed_lists(paths) if sum(map(len, paths)) >= NUMPY_FROM else None
        self._paths = (table, None if table is not None else [list(p) for p in paths])
        # joints at the ends of every element (-1 when the joint number is unknown)
        if read:
            self.nii = _lookup(read["nii"], j_index).astype(int)
            self.nti = _lookup(read["nti"], j_index).astype(int)
            self.virtual = read["virtual"]
        else:
            self.nii = np.array([j_index.get(int(e.nii), -1) for e in els], dtype=int)
            self.nti = np.array([j_index.get(int(e.nti), -1) for e in els], dtype=int)
            self.virtual = np.array([e.is_virtual for e in els], dtype=bool)
        read_only(self.SL, self.SA, self.SGI, self.SGT, self.C, self.nii, self.nti,
                  self.virtual, *self.SL_entries, *self.SA_entries)

    @functools.cached_property
    def P(self):
        """(nj, nel): the joint-path incidence, +-1 where a joint's path names an element."""
        table, paths = self._paths
        return read_only(_incidence(paths, self.element_index, self.nj, self.nel, table))


def dense(m):
    """``m`` as a dense array (a scipy.sparse matrix converted, a dense one as it is)."""
    return m.toarray() if sp.issparse(m) else m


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
        elif sp.issparse(x):
            read_only(*(getattr(x, name, None) for name in ("data", "indices", "indptr")))
    return values[0] if values else None


class Geometry:
    """The model's vectorised geometric terms: its values (cl, alc, gic, gtc) over the
    topology's :class:`GeometryIndex`."""

    def __init__(self, model, columns: Columns | None = None,
                 index: GeometryIndex | None = None):
        cols = columns if columns is not None else element_columns(model)
        read = _read_columns(cols) if cols is not None else None
        if read:
            self.cl = read["cl"].copy()
            self.alc, self.gic, self.gtc = (read[n] * DEG for n in ("alc", "gic", "gtc"))
        else:   # one conversion of the four fields of every element
            self.cl, self.alc, self.gic, self.gtc = \
                value_rows(model.elements, _VALUES, 4) * _SCALE
        read_only(self.cl, self.alc, self.gic, self.gtc)
        #: the topology's index arrays (shared by every geometry of that topology)
        self.index = ix = index if index is not None else GeometryIndex(model, read)
        self.M, self.nel, self.nl, self.nj = ix.M, ix.nel, ix.nl, ix.nj
        self.element_numbers, self.joint_numbers = ix.element_numbers, ix.joint_numbers
        self.element_index, self.joint_index = ix.element_index, ix.joint_index
        self.SL, self.SA, self.SGI, self.SGT = ix.SL, ix.SA, ix.SGI, ix.SGT
        self.SL_entries, self.SA_entries = ix.SL_entries, ix.SA_entries
        self.C, self.nii, self.nti, self.virtual = ix.C, ix.nii, ix.nti, ix.virtual
        self._last_joints = None   # (state, joint_kinematics) of the last state asked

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
        gi, gt = self.freedom_angles(q)
        return np.stack([gi, gi, gi + 90 * DEG, gt, gt, gt + 90 * DEG], axis=-1)

    def element_vectors(self, q, trig=None):
        """The element vectors v (nel, 2); ``trig`` = :meth:`trig` (q) when known."""
        L, c, s = self.trig(q) if trig is None else trig
        return _pairs(L * c, L * s)

    def trig(self, q):
        """(L, cos th, sin th), each (nel,): what the element terms of one q share."""
        L, th = self.lengths_angles(q)
        return L, np.cos(th), np.sin(th)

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
            a[2] -= L * thd * thd
            b[2] *= L
            b[2] += 2.0 * a[1] * thd
        b[1] *= L
        r = x.shape[0]
        out = np.empty((2 * r,) + th.shape)
        out[0], out[1] = a[0] * c, a[0] * s
        for j in range(1, r):
            out[2 * j] = a[j] * c - b[j] * s
            out[2 * j + 1] = a[j] * s + b[j] * c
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

    def loop_terms(self, q):
        """(loop_residual, loop_jacobian) from one pass over the elements."""
        trig = L, c, s = self.trig(q)
        dvx, dvy = self._jacobian_rows(trig)
        J = np.stack([_sum_rows(self.C, dvx), _sum_rows(self.C, dvy)], axis=-2)  # x, y of each loop
        J = J.reshape(J.shape[:-3] + (2 * self.nl, self.M))
        return self._per_loop(np.array([L * c, L * s])), J

    def loop_jdot_qd(self, q, qd):
        """(2 nl,): J-dot times phi-dot, the velocity terms of the acceleration equation."""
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
        dvx, dvy = self._jacobian_rows(self.trig(q))
        return _sum_rows(self.P, dvx), _sum_rows(self.P, dvy)
