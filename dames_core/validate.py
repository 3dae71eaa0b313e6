"""validate(model) -> every problem of a model at once, each with its place.

A problem names the thesis record (``characteristic``, ``element``, ``loop``,
``joint``, ``variable mass``, ``primary``, ``estimates``, ``code``), its number
(element 3 -> 3; the record's position for variable masses; None for singletons)
and the field: the thesis's own name (``nii``, ``N4``, ``ivl``, ``nco`` ...); an
entry of a list field carries its 1-based position: ``lpe(3)`` is the third element
of a loop, ``mpe(2)`` of a joint path, ``nedec(1)`` of a primary record.  Problems
of the code sections are located as ``#uscons line 3, col 5``.

Checks that build on others (loop closure, geometry, rank) are skipped for records
already found broken, so one mistake is reported once, where it is.
"""
from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass, replace
from itertools import chain, compress

import numpy as np

from . import indeterminacy
from .errors import LanguageError, Problem
from .freedoms import SLOT_NAMES, SLOTS, FreedomRoles, freedom_roles
from .geometry import Columns, Geometry, Lookup, ModelColumns
from .io.deck import MAX_COUNT
from .lang.usercode import UserCode, compile_model_code
from .model import INTS, REAL, RECORD_LISTS, Characteristic, PrimaryCoordinate

_RANK_RTOL = 1e-9         # singular values below this fraction of the largest count as 0
_AXIS_ERROR_DEG = 1.0     # shared translation axes further apart than this are an error


class _Report:
    """Collects problems; knows which records are broken so later checks skip them."""

    def __init__(self):
        self.problems: list[Problem] = []
        self.broken: set = set()   # (record, number) and (record, number, field) with an error
        self.broken_numbers: dict = {}   # (record, field) -> numbers with an error there
        self.broken_records: set = set()   # the records with an error (their kinds)

    def error(self, record, number, field, message):
        self.problems.append(Problem(record, number, field, message, "error"))
        self.broken.update({(record, number), (record, number, field)})
        self.broken_numbers.setdefault((record, field), set()).add(number)
        self.broken_records.add(record)

    def numbers_broken(self, record, *fields) -> set:
        """The numbers of the records with an error on any of ``fields``."""
        return set().union(*(self.broken_numbers.get((record, f), ()) for f in fields))

    def code_error(self, exc: LanguageError):
        """An error of a code section, at its section, line and column."""
        section = exc.section.lstrip("#") if exc.section else None
        self.problems.append(Problem("code", None, None, exc.message, "error", section,
                                     exc.line, exc.column))
        self.broken.update({("code", None), ("code", None, None)})

    def warn(self, record, number, field, message):
        self.problems.append(Problem(record, number, field, message, "warning"))

    def ok(self, record, number, *fields) -> bool:
        """No error on the record (or, when fields are given, on those fields)."""
        if fields:
            return not any((record, number, f) in self.broken for f in fields)
        return (record, number) not in self.broken


@dataclass
class Checked:
    """What :func:`check` found, and what it built on the way for a run to start from
    (:func:`dames_core.assembly.prepare` makes an Assembly of it)."""

    problems: list
    roles: FreedomRoles | None = None
    #: the use table grouped by freedom number (:func:`_grouped_uses`), for the checks
    grouped: tuple | None = None
    #: the topology checks' warnings (they read the topology alone)
    topology_warnings: tuple = ()
    geometry: Geometry | None = None
    sections: dict | None = None          #: the compiled code sections
    counts: tuple | None = None           #: (ntc, nsc) from #uscons at the initial state

    @property
    def errors(self) -> bool:
        return any(p.severity == "error" for p in self.problems)


def validate(model) -> list[Problem]:
    """Every problem of ``model``: errors and warnings, grouped by check (the problems
    of :func:`dames_core.assembly.prepare`)."""
    return check(model).problems


def check(model, topology=None) -> Checked:
    """Every problem of ``model``, and the parts built on the way.  A problem of a
    record of a deck has the deck's line and column of that field (or of its record).

    ``topology``: the :class:`~dames_core.assembly.Topology` of an Assembly whose
    topology ``model`` has (:meth:`~dames_core.assembly.Assembly.with_values`): the
    checks that read the topology alone are not run again; their warnings, the freedom
    roles, the code sections and the index arrays are the topology's."""
    found = _check(model, topology)
    _locate(found.problems, model.locations)
    return found


def _locate(problems: list, locations: dict):
    """Give each record problem the deck line and column of its field (or record)."""
    if not locations:
        return
    for p in problems:
        if p.section is None and p.line is None:
            at = locations.get((p.record, p.number, p.field)) or \
                locations.get((p.record, p.number, None))
            if at is not None:
                p.line, p.column = at


def _check(model, topology) -> Checked:
    r = _Report()
    out = Checked(r.problems)
    columns = ModelColumns(model)   # each record field read once, for every check
    if not _number_types(model, columns, r):
        return out   # every later check counts and computes with these
    virtual = columns.elements.virtual()
    _characteristic(model, virtual, r)
    if topology is not None:   # its warnings again, new objects (a caller may edit its list)
        out.roles, out.grouped = topology.roles, topology.grouped
        out.topology_warnings = topology.warnings
        r.problems.extend(replace(p, line=None, column=None) for p in topology.warnings)
    else:
        before = len(r.problems)
        out.roles, out.grouped = _topology(model, columns, r)
        out.topology_warnings = tuple(r.problems[before:])
    if not 0 <= model.char.nco <= MAX_COUNT or model.char.npc > MAX_COUNT:
        return out   # reported; there is no geometry to look at (nor user code to run:
        # it would allocate npc drives)
    q0 = np.asarray(model.initial_coordinates(), dtype=float)
    out.geometry = geometry = Geometry(
        model, columns, topology.geometry_index if topology is not None else None)
    if not virtual.all():   # (virtual elements may have any length)
        _element_lengths(model, geometry, q0, r)
    _freedom_axes(model, out.roles, out.grouped, geometry, q0, r)
    _loose_elements(model, geometry, q0, r)
    out.sections = topology.sections if topology is not None else _code(model, r)
    out.counts = _constraint_count(model, r, out.sections,
                                   topology.fixed_counts if topology is not None else None)
    _loop_independence(model, geometry, q0, r)
    if not out.errors:   # a kd = 1 structure whose driving loads depend on EA, EI
        r.problems.extend(indeterminacy.problems(model, geometry, out.roles, q0))
    return out


def _topology(model, columns, r):
    """The checks of the numbers, records, loops, paths and freedoms, which read the
    topology alone; returns the freedom roles and their grouped uses."""
    c = model.char
    elements = _numbered(columns.elements, "ne", c.nel, "element", "nel", r)
    joints = _numbered(columns.joints, "jn", c.nj, "joint", "nj", r)
    _numbered(columns.loops, "ln", c.nl, "loop", "nl", r)
    _element_records(model, columns.elements, joints, r)
    _loops(model, columns, elements, r)
    _joint_paths(model, columns, elements, r)
    _variable_masses(model, columns, elements, joints, r)
    roles = freedom_roles(model, columns.elements)
    grouped = _grouped_uses(roles)   # read by both freedom checks
    _restrained_number(model, roles, grouped, r)
    _freedom_places(roles, grouped, r)
    _primaries(model, elements, roles, r)
    return roles, grouped


# -- helpers ---------------------------------------------------------------------------
def _signed_ends(element, signed: int) -> tuple[int, int]:
    """(start, end) joints of an element traversed with the sign of ``signed``."""
    if signed > 0:
        return int(element.nii), int(element.nti)
    return int(element.nti), int(element.nii)


def _signed_name(signed: int) -> str:
    return f"element {signed}" if signed > 0 else f"element {-signed} (reversed)"


def _rows(mask) -> list:
    """The rows where the bool array ``mask`` holds, ascending."""
    return mask.nonzero()[0].tolist()


def _listing(numbers) -> str:
    numbers = [str(n) for n in numbers]
    return numbers[0] if len(numbers) == 1 else ", ".join(numbers[:-1]) + " and " + numbers[-1]


class _Numbered:
    """The records of one list by their numbers: the first record of each number (a
    repeated number is reported at the later records)."""

    def __init__(self, cols, numbers, first, attr):
        self.records, self.numbers, self.first = cols.records, numbers, first
        #: the row of the first record of each of an int array of numbers (-1: none)
        self.rows = cols.lookup(attr, first=True)

    @functools.cached_property
    def _by_number(self) -> dict:
        return dict(zip(self.numbers[self.first].tolist(), compress(self.records, self.first)))

    def __contains__(self, number) -> bool:
        return number in self._by_number

    def __getitem__(self, number):
        return self._by_number[number]

    def __bool__(self) -> bool:
        return bool(self.records)


def _numbered(cols: Columns, attr, count, record, count_field, r) -> _Numbered:
    """Numbers unique and in 1..count.  Misnumbered records stay in the result, so
    references to them are not reported again."""
    numbers, rows = cols.ints(attr), cols.lookup(attr)
    distinct = rows.distinct
    if distinct and (not numbers.size or rows.lo >= 1 and rows.hi <= count):
        return _Numbered(cols, numbers, np.ones(numbers.size, bool), attr)
    first = np.ones(numbers.size, bool)
    if not distinct:
        first[:] = False
        first[np.unique(numbers, return_index=True)[1]] = True
    for i in _rows(~first | (numbers < 1) | (numbers > count)):
        n = int(numbers[i])
        if not first[i]:
            r.error(record, n, attr, f"two {record} records have the number {n}")
        else:
            r.error(record, n, attr, f"{record} number {n} is outside 1..{count_field} "
                                     f"(= {count})")
    return _Numbered(cols, numbers, first, attr)


# -- the numbers' types ----------------------------------------------------------------------
#: whole numbers beyond this size are no numbers of a model (and int64 holds them)
MAX_WHOLE = 2**53


def _number_types(model, columns, r) -> bool:
    """Counts are integers; the other integral fields whole numbers DAMES can hold (a
    float 2.0 is 2), ``Element.N`` six of them, a list field a list of them; real
    fields finite numbers.  The readers make sure of it; a model built in Python may
    not (a NaN gravity would surface as a LAPACK error).  Once they are, every later
    check reads the fields as int() and float() make them: the arrays of ``columns``
    are filled from this check's reading."""
    before = len(r.problems)
    c = model.char
    for name in c.INTEGER_FIELDS:
        value = getattr(c, name)
        if type(value) is not int and (isinstance(value, bool) or
                                       not isinstance(value, numbers.Integral)):
            r.error("characteristic", None, name,
                    f"{name} = {value!r} must be a whole number")
    groups = [(Characteristic, Columns([c]), False)] + \
        [(cls, getattr(columns, attr), True) for attr, (cls, _) in RECORD_LISTS.items()]
    wholes, reals, found = _Reading(), _Reading(), []
    for g, (cls, cols, integral) in enumerate(groups):
        if not len(cols):
            continue
        for place, a in enumerate(cls.ATTRIBUTES):
            if a.kind == REAL:
                reals.add(g, place, cols, a, "reals", cols.values(a.attr))
            elif integral:
                odd = _read_integral(g, place, cols, a, wholes)
                found += [(g, i, place, *rest) for i, *rest in odd] if odd else ()
    found += wholes.failing(_bad_wholes, _whole_problem)
    found += reals.failing(_not_finite, lambda v: None if _finite(v) else _NOT_FINITE)
    for g, i, _, _, field, value, why in sorted(found, key=lambda x: x[:4]):
        cls, cols, _ = groups[g]
        number = _record_number(cls, cols, i)
        owner = f" of primary coordinate phi{number}" if cls is PrimaryCoordinate and \
            why != _NOT_FINITE else ""
        r.error(cls.RECORD, number, field, f"{field} = {value!r}{owner} {why}")
    for i, value in enumerate(model.estimates, 1):
        if not _finite(value):
            r.error("estimates", None, f"estimate({i})",
                    f"the initial estimate {value!r} must be a finite number")
    if len(r.problems) != before:
        return False
    wholes.keep(np.int64, int)
    reals.keep(float, float)
    return True


class _Reading:
    """The values of many fields of many records, read by numpy at once: one array of
    all of them, and where each field's values lie in it."""

    def __init__(self):
        self.values: list = []
        self.fields: list = []   # (group, place, cols, attribute, kind, start, lengths)

    def add(self, group, place, cols, a, kind, values, lengths=None):
        self.fields.append((group, place, cols, a, kind, len(self.values), lengths))
        self.values += values

    def failing(self, bad_of, problem) -> list:
        """(group, row, place, entry, field, value, what is wrong) of every value that
        ``bad_of`` (array -> where wrong, or None: look at each value) finds wrong;
        ``problem(value)`` says what is wrong (None: nothing)."""
        if not self.values:
            return []
        self.array = a = _read(lambda: np.asarray(self.values))
        bad = bad_of(a, self.values) if a is not None and a.ndim == 1 else None
        if bad is False:
            return []
        at = range(len(self.values)) if bad is None else _rows(bad)
        out = []
        for k in at:
            why = problem(self.values[k])
            if why is not None:
                out.append(self._place(k) + (self.values[k], why))
        if bad is None and not out:
            self.array = None   # (converted value by value when kept)
        return out

    def _place(self, k) -> tuple:
        """(group, row, place, entry, field) of the ``k``-th value."""
        starts = [f[5] for f in self.fields]
        group, place, cols, a, kind, start, lengths = \
            self.fields[int(np.searchsorted(starts, k, side="right")) - 1]
        k -= start
        if kind == "slots":
            row, j = divmod(k, len(a.parts))
            return group, row, place, j, a.parts[j].name
        if kind == "lists":
            ends = np.cumsum(lengths)
            row = int(np.searchsorted(ends, k, side="right"))
            j = k - (int(ends[row - 1]) if row else 0) + 1
            return group, row, place, j, f"{a.name}({j})"
        return group, k, place, 0, a.name

    def keep(self, dtype, convert) -> None:
        """Give each field's Columns its array (the values found fine)."""
        if not self.values:
            return
        a = getattr(self, "array", None)
        a = a.astype(dtype) if a is not None else \
            np.fromiter(map(convert, self.values), dtype, len(self.values))
        a.setflags(write=False)   # (and so each field's view of it)
        ends = [f[5] for f in self.fields[1:]] + [len(self.values)]
        for (_, _, cols, attr, kind, start, lengths), end in zip(self.fields, ends):
            part = a[start:end]
            if kind == "slots":
                cols.keep(attr.attr, kind, part.reshape(-1, len(attr.parts)))
            elif kind == "lists":
                lengths.setflags(write=False)
                cols.keep(attr.attr, "flat", part)
                cols.keep(attr.attr, "lengths", lengths)
            else:
                cols.keep(attr.attr, kind, part)


def _read_integral(group, place, cols, a, wholes) -> list:
    """Add an integral field's values to ``wholes``; (row, entry, field, value, what is
    wrong) of the records whose field has the wrong shape (a tuple field of another
    width, a list field that is no list)."""
    vals = cols.values(a.attr)
    if a.parts:
        width = len(a.parts)
        if set(map(type, vals)) <= {tuple, list} and set(map(len, vals)) <= {width}:
            wholes.add(group, place, cols, a, "slots", list(chain.from_iterable(vals)))
            return []
        names = f"{a.parts[0].name}..{a.parts[-1].name}"
        out = []
        for i, v in enumerate(vals):
            if not isinstance(v, (tuple, list)) or len(v) != width:
                out.append((i, 0, a.name, v, f"must hold the {width} numbers {names}"))
            else:
                out += [(i, j, p.name, x, why) for j, (p, x) in enumerate(zip(a.parts, v))
                        if (why := _whole_problem(x)) is not None]
        return out
    if a.kind == INTS:
        if set(map(type, vals)) <= {list, tuple}:
            lengths = np.fromiter(map(len, vals), np.int64, len(vals))
            wholes.add(group, place, cols, a, "lists", list(chain.from_iterable(vals)),
                       lengths)
            return []
        out = []
        for i, v in enumerate(vals):
            if not isinstance(v, (list, tuple)):
                out.append((i, 0, a.name, v, "must be a list of whole numbers"))
            else:
                out += [(i, j, f"{a.name}({j})", x, why) for j, x in enumerate(v, 1)
                        if (why := _whole_problem(x)) is not None]
        return out
    wholes.add(group, place, cols, a, "ints", vals)
    return []


_NOT_FINITE = "must be a finite number"


def _record_number(cls, cols, i):
    """The number a problem of the ``i``-th record gives (its position when it has no
    number field, or that field is no number)."""
    if cls.NUMBER is None:
        return None if cls is Characteristic else i + 1
    raw = cols.values(cls.NUMBER)[i]
    if isinstance(raw, numbers.Integral) or isinstance(raw, numbers.Real) and \
            math.isfinite(raw):
        return int(raw)
    return i + 1


def _read(read):
    """``read()``, or None when numpy cannot read the values (a list where a number
    belongs, numbers beyond its integers)."""
    try:
        return read()
    except (ValueError, TypeError, OverflowError):
        return None


def _not_finite(a, values):
    """Where the array ``a`` of real ``values`` holds no finite number (False: nowhere);
    None when numpy's reading cannot tell (a bool or a string reads as a number too)."""
    if a.dtype.kind not in "fi" or not set(map(type, values)) <= _REAL_TYPES:
        return None
    if a.dtype.kind == "i" or np.isfinite(a.sum()):   # (a sum is finite when each value is)
        return False
    return ~np.isfinite(a)


_REAL_TYPES = {float, int, np.float64}


def _finite(value) -> bool:
    if type(value) is float:   # the usual case, without the abstract-class checks
        return value - value == 0.0   # inf - inf and nan - nan are nan
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and \
        bool(np.isfinite(value))


def _whole_problem(value) -> str | None:
    """What is wrong with ``value`` as a whole number (None: nothing)."""
    if isinstance(value, numbers.Integral):
        return None if abs(int(value)) <= MAX_WHOLE else _TOO_LARGE
    if isinstance(value, numbers.Real) and math.isfinite(value) and \
            float(value).is_integer():
        return None if abs(value) <= MAX_WHOLE else _TOO_LARGE
    return "must be a whole number"


_TOO_LARGE = f"is more than DAMES can hold (2**{MAX_WHOLE.bit_length() - 1})"


def _bad_wholes(a, values):
    """Where the array ``a`` (numpy's reading of integral values) holds no whole number
    DAMES can hold; None when numpy's reading cannot tell (then look at each value)."""
    if a.dtype.kind in "iub":
        if a.dtype.kind == "b" or -MAX_WHOLE <= a.min() and a.max() <= MAX_WHOLE:
            return False
        return (a > MAX_WHOLE) | (a < -MAX_WHOLE)
    if a.dtype.kind == "f":
        with np.errstate(invalid="ignore"):
            return ~(np.isfinite(a) & (a == np.round(a)) & (np.abs(a) <= MAX_WHOLE))
    return None


def _characteristic(model, virtual, r):
    c = model.char
    counts = (("nel", model.elements, "element records"), ("nl", model.loops, "loop records"),
              ("nj", model.joints, "joint records"),
              ("nvm", model.variable_masses, "variable-mass records"),
              ("npc", model.primaries, "primary-coordinate records"))
    for name, records, what in counts:
        if getattr(c, name) != len(records):
            r.error("characteristic", None, name,
                    f"{name} = {getattr(c, name)} but there are {len(records)} {what}")
    if c.nco < 0:
        r.error("characteristic", None, "nco", f"nco = {c.nco} cannot be negative")
    elif c.nco > MAX_COUNT:   # the coordinates would be allocated: refused before
        r.error("characteristic", None, "nco",
                f"nco = {c.nco} is more than DAMES can hold ({MAX_COUNT})")
    elif c.npc > c.nco:
        r.error("characteristic", None, "npc",
                f"npc = {c.npc} primary coordinates exceed the nco = {c.nco} coordinates")
    want = c.nco - len(model.primaries)
    if want >= 0 and len(model.estimates) != want:
        r.error("estimates", None, None,
                f"there are {len(model.estimates)} initial estimates but nco - npc = "
                f"{c.nco} - {len(model.primaries)} = {want} ordinary coordinates need one each")
    if c.kd not in (0, 1, 2, 3):
        r.error("characteristic", None, "kd", f"kd = {c.kd} is no analysis: use 0 kinematic, "
                                               "1 dynamic, 2 static or 3 static equilibrium")
    if c.kd in (0, 1):
        if not c.dt > 0:
            r.error("characteristic", None, "dt",
                    f"the time increment dt = {c.dt} must be positive for a time history")
        elif not c.tt >= c.dt:
            r.error("characteristic", None, "tt",
                    f"the total time tt = {c.tt} is shorter than one increment dt = {c.dt}")
    if not virtual.all() and c.kd in (1, 2) and not c.el > 0:
        elastic = (~virtual).nonzero()[0][:5].tolist()
        r.error("characteristic", None, "el",
                f"the modulus of elasticity el = {c.el} must be positive: elements "
                f"{_listing(model.elements[i].ne for i in elastic)} are elastic")


# -- element records -----------------------------------------------------------------------
def _element_records(model, cols, joints, r):
    nco = model.char.nco
    for i in _rows(_failing_elements(cols, joints, nco)):
        e = model.elements[i]
        ne = int(e.ne)
        for name, what in (("nii", "initial"), ("nti", "terminal")):
            j = int(getattr(e, name))
            if j not in joints:
                r.error("element", ne, name,
                        f"element {ne} names joint {j} as its {what} joint, but there is no "
                        f"joint {j}")
        if int(e.nii) == int(e.nti):
            r.error("element", ne, "nti", f"element {ne} starts and ends at joint {e.nii}")
        for name in ("ivl", "ialv", "igiv", "igtv"):
            k = int(getattr(e, name))
            if abs(k) > nco >= 0:   # a negative nco is reported once, above
                r.error("element", ne, name,
                        f"{name} = {k} names coordinate phi{abs(k)}, but there are only "
                        f"nco = {nco} coordinates")
        for name in ("ar", "ami"):
            if getattr(e, name) < 0:
                r.error("element", ne, name,
                        f"{name} = {getattr(e, name)} of element {ne} cannot be negative")
        if (e.ar == 0) != (e.ami == 0) and e.ar >= 0 and e.ami >= 0:
            zero = "ar" if e.ar == 0 else "ami"
            r.warn("element", ne, zero,
                   f"element {ne} has {zero} = 0 but is not virtual (ar = {e.ar}, ami = "
                   f"{e.ami}): it has no {'axial' if zero == 'ar' else 'bending'} stiffness")
        virtual = e.is_virtual
        for name, n in zip(SLOT_NAMES, e.N):
            if int(n) < 0:
                r.error("element", ne, name,
                        f"freedom number {name} = {n} of element {ne} cannot be negative")
            elif int(n) == 0 and not virtual:
                r.error("element", ne, name,
                        f"element {ne} is elastic (ar = {e.ar}, ami = {e.ami}) but has no "
                        f"freedom number in {name}; only virtual elements (ar = ami = 0) "
                        "may use 0")


def _failing_elements(cols, joints, nco) -> np.ndarray:
    """Which elements :func:`_element_records` finds a problem with (or a warning)."""
    ends = cols.stack(("nii", "nti"))
    bad = (ends[0] == ends[1]) | (joints.rows(ends).min(axis=0) < 0)
    if nco >= 0:
        bad |= np.abs(cols.stack(_SIGNED)).max(axis=0) > nco
    ar, ami = cols.reals("ar"), cols.reals("ami")
    bad |= (np.minimum(ar, ami) < 0) | ((ar == 0) != (ami == 0))
    least = cols.slots().min(axis=1) if len(cols) else np.zeros(0, np.int64)
    bad |= (least < 0) | ((least == 0) & ~cols.virtual())
    return bad


_SIGNED = ("ivl", "ialv", "igiv", "igtv")


def _element_lengths(model, geometry, q0, r):
    """Elastic elements need a positive length at the initial estimates.

    An error where the structure is analysed (kd 1, 2); a warning for kd 0 and 3, which
    never build it and whose position solve moves the estimates (Example 8 starts its
    contact elements 2, 8, 14, 20 at length 0).
    """
    structure = model.char.kd in (1, 2)
    report = r.error if structure else r.warn
    why = ("it must be positive" if structure else
           f"the structure would need a positive one (kd = {model.char.kd} does not build it)")
    L, _ = geometry.lengths_angles(q0)
    for i in _rows(~geometry.virtual & ~(L > 0)):
        e, length = model.elements[i], L[i]
        if r.ok("element", int(e.ne)):
            field = "ivl" if int(e.ivl) else "cl"
            report("element", int(e.ne), field,
                   f"elastic element {e.ne} has the length {length:.6g} at the initial "
                   f"estimates (cl = {e.cl}, ivl = {e.ivl}); {why}")


# -- topology ------------------------------------------------------------------------------
def _known_elements(rec, signed_list, field, elements, r, record, number) -> bool:
    """Every entry names an existing element; report the others."""
    good = True
    for pos, s in enumerate(signed_list, 1):
        if int(s) == 0 or abs(int(s)) not in elements:
            r.error(record, number, f"{field}({pos})",
                    f"{record} {number} names element {s}, but there is no element "
                    f"{abs(int(s))}")
            good = False
    return good


def _ends_known(signed, r) -> bool:
    """The elements' joints are valid (else their element record was reported)."""
    bad = r.numbers_broken("element", "nii", "nti")
    return not bad or bad.isdisjoint(abs(s) for s in signed)


def _walks(table, elements, cols, r):
    """Which signed element lists (``table``: :meth:`Columns.lists`) surely pass the
    per-entry checks of _loops and _joint_paths: every entry an element with valid
    joints, each one starting where the previous one ends.  The lists not found clean
    take the per-entry checks, which report in order.

    Returns arrays (clean, empty, first start joint, last end joint), one entry a list;
    an empty list counts as clean."""
    rows, signed, lengths = table
    n = lengths.size
    if not rows.size:   # (no list has an entry)
        return np.ones(n, bool), np.ones(n, bool), np.full(n, -1), np.full(n, -1)
    idx = elements.rows(np.abs(signed))
    wrong = (idx < 0) | (signed == 0)
    bad = r.numbers_broken("element", "nii", "nti")
    if bad:
        wrong |= Lookup(list(bad))(np.abs(signed)) >= 0
    idx = np.maximum(idx, 0)
    nii, nti = (cols.ints(name)[idx] if len(cols) else idx for name in ("nii", "nti"))
    forward = signed > 0
    start = np.where(forward, nii, nti)
    end = np.where(forward, nti, nii)
    new_row = np.ones(rows.size, bool)   # rows ascend: each list is one run
    new_row[1:] = rows[1:] != rows[:-1]
    wrong[1:] |= ~new_row[1:] & (end[:-1] != start[1:])
    clean = np.ones(n, bool)
    clean[rows[wrong]] = False
    first, last = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    heads = new_row.nonzero()[0]
    tails = np.append(heads[1:], rows.size) - 1
    first[rows[heads]] = start[heads]
    last[rows[heads]] = end[tails]
    return clean, lengths == 0, first, last


def _chain(signed, elements, r, record, number, field, failure) -> list:
    """Report every link where one element does not start where the previous one ends.

    Returns the (start, end) joints of the signed elements.
    """
    ends = [_signed_ends(elements[abs(s)], s) for s in signed]
    for pos in range(len(signed) - 1):
        if ends[pos][1] != ends[pos + 1][0]:
            r.error(record, number, f"{field}({pos + 2})",
                    f"{failure}: {_signed_name(signed[pos])} ends at joint {ends[pos][1]} but "
                    f"{_signed_name(signed[pos + 1])} starts at joint {ends[pos + 1][0]}")
    return ends


def _loops(model, columns, elements, r):
    if not model.loops:
        return
    clean, empty, first, last = _walks(columns.loops.lists("elements"), elements,
                                       columns.elements, r)
    closed = clean & ~empty & (last == first)   # with known elements: nothing to report
    for i in _rows(~closed):
        lp = model.loops[i]
        ln, signed = int(lp.ln), [int(s) for s in lp.elements]
        if not signed:
            r.error("loop", ln, "nle", f"loop {ln} has no elements")
            continue
        if not _known_elements(lp, signed, "lpe", elements, r, "loop", ln) or \
                not _ends_known(signed, r):
            continue
        ends = _chain(signed, elements, r, "loop", ln, "lpe", f"loop {ln} does not close")
        if ends[-1][1] != ends[0][0]:
            r.error("loop", ln, f"lpe({len(signed)})",
                    f"loop {ln} does not close: its last {_signed_name(signed[-1])} ends at "
                    f"joint {ends[-1][1]} but its first {_signed_name(signed[0])} starts at "
                    f"joint {ends[0][0]}")


def _joint_paths(model, columns, elements, r):
    """Every path runs from the base joint (the one with an empty path) to its joint."""
    cols = columns.joints
    jn = cols.ints("jn")
    clean, empty, first, last = _walks(cols.lists("path"), elements, columns.elements, r)
    bases = jn[empty].tolist()
    if not bases and model.joints:
        r.error("joint", None, "npe", "no joint has an empty path, so there is no base "
                                      "joint at the origin")
    elif len(bases) > 1:
        for n in bases[1:]:
            r.error("joint", n, "npe",
                    f"joint {n} has an empty path, like joint {bases[0]}: only the base "
                    "joint at the origin may have one")
    if bases:   # (one, unless reported above)
        clean &= first == bases[0] if len(bases) == 1 else Lookup(bases)(first) >= 0
    walks = empty | clean & (last == jn)   # runs from the base to its joint
    fine = walks & (np.minimum(cols.reals("xma"), cols.reals("xmoi")) >= 0)
    for i in _rows(~fine):
        j = model.joints[i]
        n = int(j.jn)
        if j.xma < 0 or j.xmoi < 0:
            name = "xma" if j.xma < 0 else "xmoi"
            r.error("joint", n, name, f"the lumped {'mass' if name == 'xma' else 'inertia'} "
                                      f"{name} = {getattr(j, name)} cannot be negative")
        if walks[i]:
            continue
        signed = [int(s) for s in j.path]
        if not _known_elements(j, signed, "mpe", elements, r, "joint", n) or \
                not _ends_known(signed, r):
            continue
        start = _signed_ends(elements[abs(signed[0])], signed[0])[0]
        if bases and start not in bases:
            r.error("joint", n, "mpe(1)",
                    f"the path of joint {n} must start at the base joint {bases[0]}, but "
                    f"{_signed_name(signed[0])} starts at joint {start}")
        ends = _chain(signed, elements, r, "joint", n, "mpe",
                      f"the path of joint {n} is broken")
        if ends[-1][1] != n:
            r.error("joint", n, f"mpe({len(signed)})",
                    f"the path of joint {n} ends at joint {ends[-1][1]}, not at joint {n}")


def _variable_masses(model, columns, elements, joints, r):
    cols, els = columns.variable_masses, columns.elements
    if not len(cols):
        return
    mnv = cols.ints("mnv")
    at_joint = joints.rows(mnv) >= 0
    fine = at_joint & (cols.reals("den") >= 0)
    for name in ("im1", "im2"):
        row = elements.rows(cols.ints(name))
        known = row >= 0
        row = np.maximum(row, 0)
        meets = (els.ints("nii")[row] == mnv) | (els.ints("nti")[row] == mnv) \
            if len(els) else np.zeros(mnv.size, bool)
        fine &= known & meets
    for i in _rows(~fine):
        pos, vm = i + 1, model.variable_masses[i]
        mnv = int(vm.mnv)
        if mnv not in joints:
            r.error("variable mass", pos, "mnv",
                    f"variable mass {pos} is lumped at joint {mnv}, but there is no joint {mnv}")
        for name in ("im1", "im2"):
            ne = int(getattr(vm, name))
            if ne not in elements:
                r.error("variable mass", pos, name,
                        f"variable mass {pos} names element {ne}, but there is no element {ne}")
            elif mnv in joints and mnv not in (int(elements[ne].nii), int(elements[ne].nti)):
                e = elements[ne]
                r.error("variable mass", pos, name,
                        f"element {ne} (joints {e.nii} -> {e.nti}) does not meet joint {mnv} "
                        f"where variable mass {pos} is lumped")
        if vm.den < 0:
            r.error("variable mass", pos, "den",
                    f"the linear density den = {vm.den} cannot be negative")


# -- freedom numbers -------------------------------------------------------------------------
def _freedom_places(roles, grouped, r):
    """Each active or primary freedom sits at one joint, either as a rotation or a shift."""
    for n in _mixed_freedoms(roles, grouped):
        if n == roles.restrained:
            continue
        uses = roles.uses[n]
        joints = roles.joints_of(n)
        if len(joints) > 1:
            ne, end, kind = next(u for u in uses if roles.joint_at(u) != roles.joint_at(uses[0]))
            r.error("element", ne, _slot(end, kind),
                    f"freedom {n} ({roles.role(n)}) is used at joints {_listing(joints)}, but a "
                    f"freedom sits at one joint ({_uses_text(uses)})")
            continue
        odd = [u for u in uses if (u[2] == "rotation") != (uses[0][2] == "rotation")]
        if odd:
            ne, end, kind = odd[0]
            r.error("element", ne, _slot(end, kind),
                    f"freedom {n} is used both as a rotation and as a translation "
                    f"({_uses_text(uses)})")
    # counted, not listed: a mistyped restrained number (1e9) must not build a huge list
    top = roles.restrained or 0
    numbers = grouped[1][grouped[2]].tolist()
    used = {n for n in set(numbers) | set(roles.primary) if 0 < n < top}
    n_unused = max(top - 1, 0) - len(used)
    if n_unused:
        shown = [n for n in range(1, min(top, len(used) + 12)) if n not in used][:10]
        more = n_unused - len(shown)
        text = _listing(shown) if not more else f"{', '.join(map(str, shown))} and {more} more"
        r.warn("element", None, None,
               f"freedom number{'s' if n_unused > 1 else ''} {text} below the "
               f"restrained number {roles.restrained} {'are' if n_unused > 1 else 'is'} "
               "used by no elastic element")


def _restrained_number(model, roles, grouped, r):
    """The largest number used is the restrained one (docs/theory.md, "Freedom numbers
    and their roles"): warn when that changes the meaning of the next one below it, R2,
    which then counts as an active (or primary) freedom.  Either R2 sits at several
    joints, as the restrained number may and a freedom of the stiffness matrix may not,
    or R is beyond ``ntf``'s count: ``ntf`` + the primary freedoms + 1 (every thesis
    example and shipped model keeps its restrained number within it; Example 8 has
    ntf = the restrained number).  A mistyped large number (14 for 13) is the usual
    cause."""
    order, number, heads = grouped
    if heads.size < 2 or roles.restrained is None:
        return
    R, R2 = roles.restrained, int(number[heads[-2]])
    ntf, n_primary = model.char.ntf, len(roles.primary)
    # roles.joints_of(R2) from R2's run of the grouped table (joints_of would build the
    # use lists of every freedom, linear in the model for one number)
    joints = sorted(set(roles.table.joint[order[heads[-2]:heads[-1]]].tolist()))
    if len(joints) > 1:
        why = (f"it is used at joints {_listing(joints)}, but a freedom of the stiffness "
               "matrix sits at one joint")
    elif ntf > 0 and R > ntf + n_primary + 1:
        why = (f"ntf = {ntf} with {n_primary} primary freedom{'s' if n_primary != 1 else ''}"
               f" leaves {ntf + n_primary + 1} as the restrained number, not {R}")
    else:
        return
    elements = sorted({ne for ne, _, _ in roles.uses[R2]})
    shown = ", ".join(map(str, elements[:6])) + (f" and {len(elements) - 6} more"
                                                 if len(elements) > 6 else "")
    at_r = _uses_text(roles.uses[R][:4]) + (" ..." if len(roles.uses[R]) > 4 else "")
    first = roles.uses[R][0]
    r.warn("element", first[0], _slot(first[1], first[2]),
           f"freedom {R} is the largest number used, so it is the restrained number; "
           f"{R2} (used by element{'s' if len(elements) > 1 else ''} {shown}) is then "
           f"{'an' if roles.role(R2) == 'active' else 'a'} {roles.role(R2)} freedom: {why}. "
           f"If {R2} is meant to be restrained, number {at_r} below it as an active "
           f"freedom, or give {'it' if len(roles.uses[R]) == 1 else 'them'} {R2} too")


def _grouped_uses(roles):
    """The use table sorted by freedom number (element order kept within one number) and
    the start of each number's run: (order, sorted numbers, heads)."""
    t = roles.table
    order = np.argsort(t.number, kind="stable")
    number = t.number[order]
    new = np.ones(number.size, bool)   # where a number's run starts
    np.not_equal(number[1:], number[:-1], out=new[1:])
    heads = new.nonzero()[0]
    return order, number, heads


def _mixed_freedoms(roles, grouped) -> list:
    """Sorted freedom numbers used at more than one joint or both as a rotation and a
    translation."""
    order, number, heads = grouped
    if not number.size:
        return []
    joint, rotation = roles.table.joint[order], roles.table.slot[order] % 3 == 0
    mixed = (np.minimum.reduceat(joint, heads) != np.maximum.reduceat(joint, heads)) | \
        (np.minimum.reduceat(rotation, heads) != np.maximum.reduceat(rotation, heads))
    mixed &= number[heads] != roles.restrained   # held at every support: never reported
    return number[heads[mixed]].tolist()


def _shared_translations(roles, grouped, geometry, q0, r) -> list:
    """Sorted freedom numbers whose shared translation axes are not parallel at ``q0``:
    first used as a translation, not restrained, with no element reported at one of
    their slots, and a use off the first one's axis."""
    order, number, heads = grouped
    if not number.size:
        return []
    t = roles.table
    slot, ne = t.slot[order], t.ne[order]
    sizes = np.diff(heads, append=number.size)
    first = np.repeat(heads, sizes)   # the first use of each use's number
    look = (sizes >= 2) & (slot[heads] % 3 != 0) & (number[heads] != roles.restrained)
    reported = np.zeros(number.size, bool)
    for s, name in enumerate(SLOT_NAMES):
        broken = r.broken_numbers.get(("element", name))
        if broken:
            reported |= (slot == s) & (Lookup(list(broken))(ne) >= 0)
    look &= ~np.logical_or.reduceat(reported, heads)
    if not look.any():
        return []
    row = geometry.index.element_rows(ne)
    angles = geometry.slot_angles(q0)[row, slot]
    off = np.degrees(np.angle(np.exp(1j * (angles - angles[first]))))
    odd = np.logical_or.reduceat(np.abs(off) > 1e-6, heads)
    return number[heads[look & odd]].tolist()


#: an element in no loop and no path whose end is further than this fraction of the
#: model's size from its terminal joint is reported (the loops' closure at the thesis's
#: estimates is off by up to 14 % of the size (Example 7), but no shipped model has such
#: an element; a wrong angle of 16 degrees is 28 % of the element's length)
_LOOSE_RTOL = 1e-2


def _loose_elements(model, geometry, q0, r):
    """Every element in no loop and no joint path ends where its terminal joint is: its
    start joint's position (from that joint's path) plus its vector, at the initial
    estimates, against its terminal joint's position (from its path)."""
    tied = {abs(int(e)) for lp in model.loops for e in lp.elements} | \
        {abs(int(e)) for j in model.joints for e in j.path}
    loose = [i for i, e in enumerate(model.elements) if int(e.ne) not in tied]
    if not loose or "joint" in r.broken_records or "loop" in r.broken_records or \
            len(q0) != model.M:
        return
    broken = r.numbers_broken("element", "ne", "nii", "nti", "ivl", "ialv")
    g = geometry
    loose = [i for i in loose if int(model.elements[i].ne) not in broken and
             g.nii[i] >= 0 and g.nti[i] >= 0]
    if not loose:
        return
    pos, v = g.joint_positions(q0), g.element_vectors(q0)
    size = max(np.abs(pos).max(initial=0.0), np.abs(g.lengths_angles(q0)[0]).max(initial=0.0))
    if not size > 0:
        return
    at = np.asarray(loose, np.int64)
    ends, joints = pos[g.nii[at]] + v[at], pos[g.nti[at]]
    gaps = np.hypot(*(ends - joints).T)
    for k in np.flatnonzero(gaps > _LOOSE_RTOL * size).tolist():
        i, end, joint, d = loose[k], ends[k], joints[k], float(gaps[k])
        e = model.elements[i]
        ne, nii, nti = int(e.ne), int(e.nii), int(e.nti)
        r.warn("element", ne, None,
               f"element {ne} ends at ({end[0]:.4g}, {end[1]:.4g}), {d:.3g} from joint "
               f"{nti} at ({joint[0]:.4g}, {joint[1]:.4g}), where its path puts it "
               f"({100 * d / size:.2g} % of the model's size {size:.3g}, at the initial "
               f"estimates): check its cl, alc (ivl, ialv) and the paths of joints "
               f"{nii} and {nti}; it is in no loop and no joint path, so nothing else "
               "ties it to its joints")


def _freedom_axes(model, roles, grouped, geometry, q0, r):
    """Shared translations point the same way (Example 8's joint 27 is 0.12 deg off)."""
    numbers = _shared_translations(roles, grouped, geometry, q0, r)
    if not numbers:
        return
    slot_angles = geometry.slot_angles(q0)
    for n in numbers:
        uses = roles.uses[n]
        first = f"element {uses[0][0]} {_slot(uses[0][1], uses[0][2])}"
        rows = geometry.index.element_rows([ne for ne, _, _ in uses])
        angles = [slot_angles[i, SLOTS.index((end, kind))]
                  for i, (_, end, kind) in zip(rows.tolist(), uses)]
        for (ne, end, kind), a in zip(uses[1:], angles[1:]):
            off = np.degrees(np.angle(np.exp(1j * (a - angles[0]))))
            if abs(off) > 1e-6:
                text = (f"freedom {n} is a translation of {first} along "
                        f"{np.degrees(angles[0]) % 360:.6g} deg and of element {ne} "
                        f"{_slot(end, kind)} along {np.degrees(a) % 360:.6g} deg at the initial "
                        f"estimates: shared translations need parallel axes (gic, gtc)")
                report = r.error if abs(off) > _AXIS_ERROR_DEG else r.warn
                report("element", ne, _slot(end, kind), text)


def _slot(end: str, kind: str) -> str:
    return SLOT_NAMES[SLOTS.index((end, kind))]


def _uses_text(uses) -> str:
    return ", ".join(f"element {ne} {_slot(end, kind)}" for ne, end, kind in uses)


def _primaries(model, elements, roles, r):
    nco = model.char.nco
    ks, seen = [int(p.k) for p in model.primaries], set()
    for p, k in zip(model.primaries, ks):
        npf = int(p.npf)
        if not 1 <= k <= nco:
            r.error("primary", k, "k", f"primary coordinate phi{k} is outside 1..nco (= {nco})")
        elif k in seen:
            r.error("primary", k, "k", f"two primary records name coordinate phi{k}")
        seen.add(k)
        if npf < 0:
            r.error("primary", k, "npf", f"the primary freedom npf = {npf} cannot be negative")
            continue
        if npf == 0:
            r.warn("primary", k, "npf", f"primary coordinate phi{k} names no freedom "
                                        "(npf = 0): no driving load can act on it through "
                                        "the structure")
            continue
        if npf == roles.restrained:
            r.error("primary", k, "npf",
                    f"the primary freedom {npf} of phi{k} is the restrained number (the "
                    "largest freedom number used by an elastic element)")
        if not p.elements:
            r.error("primary", k, "nedc",
                    f"primary coordinate phi{k} lists no element at its freedom {npf}")
        for pos, ne in enumerate(p.elements, 1):
            ne, field = int(ne), f"nedec({pos})"
            if ne not in elements:
                r.error("primary", k, field, f"primary coordinate phi{k} names element {ne}, "
                                             f"but there is no element {ne}")
            elif elements[ne].is_virtual:
                r.error("primary", k, field, f"primary coordinate phi{k} names element {ne}, "
                                             "which is virtual (ar = ami = 0)")
            elif npf not in [int(n) for n in elements[ne].N]:
                r.error("primary", k, field,
                        f"element {ne} does not use the primary freedom {npf} of phi{k} "
                        f"(its freedoms are {' '.join(str(n) for n in elements[ne].N)})")
    last = set(range(nco - len(model.primaries) + 1, nco + 1))
    if model.primaries and set(ks) != last and all(1 <= k <= nco for k in ks):
        r.warn("primary", None, "k",
               f"the primary coordinates {_listing(sorted(ks))} are not numbered last "
               f"({_listing(sorted(last))}), as the thesis asks for forward dynamics")


# -- code and counts -------------------------------------------------------------------------
def _code(model, r):
    """Every compile error of the three sections, at its line and column (any kd: a
    static analysis runs #usload too).  Returns the compiled sections when all compile."""
    sections, errors = compile_model_code(model)
    for exc in errors:
        r.code_error(exc)
    return None if errors else sections


def _constraint_count(model, r, sections, counts=None):
    """M = 2q + h + w, with h = ntc and w = nsc from one run of #uscons at the initial
    state (``sections``: :func:`_code`'s); returns (ntc, nsc), or None when #uscons was
    not run or the analysis is static (kd = 2: it solves no position of its own).
    ``counts``: (ntc, nsc) when they are known whatever the values (a #uscons that reads
    no state: :func:`~dames_core.lang.usercode.counts_are_fixed`).  Then every section
    runs once at the initial state as the run's first step runs it
    (:func:`_first_step`)."""
    c = model.char
    if c.kd not in (0, 1, 2, 3) or sections is None:
        return None   # an unknown kd is reported; or the code is reported
    try:   # runs #uscons once at the initial state; derivatives are the run's business
        uc = UserCode(model, sections, derive=False, check=False,
                      counts=counts if c.kd != 2 else None)
    except LanguageError as exc:
        r.code_error(exc)
        return None
    h, w = int(uc.ntc), int(uc.nsc)
    if c.kd != 2:
        free = c.nco - (len(model.primaries) if model.kind in ("forward", "equilibrium")
                        else 0)
        q = len(model.loops)   # the loop records, should nl disagree (reported above)
        if free != 2 * q + h + w:
            lhs = "nco" if free == c.nco else "nco - npc"
            r.error("characteristic", None, "nco",
                    f"the equations do not match the unknowns: {lhs} = {free} but "
                    f"2 nl + ntc + nsc = 2*{q} + {h} + {w} = {2 * q + h + w} "
                    f"(nl loops, ntc and nsc from #uscons)")
    _first_step(model, uc, r)
    return (h, w) if c.kd != 2 else None


#: the evaluations of the user code the first step of each analysis makes at the initial
#: state: #uscons at nst = 1 (the position solve) and at nst = 2 (the acceleration terms),
#: #usload, #drive (analyses/kinematic.py, inverse.py, static.py, forward.py, equilibrium.py)
_FIRST_STEP = {"kinematic": ("position", "acceleration"),
               "inverse": ("position", "acceleration", "loads"),
               "static": ("position", "loads"),
               "forward": ("position", "acceleration", "loads", "drives"),
               "equilibrium": ("position", "loads", "drives")}


def _first_step(model, uc: UserCode, r):
    """Every section once at the initial state (the estimates and the primary ti, tiv,
    t = 0), through the UserCode calls of the run's first step (nst = 1 for the
    positions, the loads and the drives, 2 for the acceleration terms): every problem that
    step would meet is an error here, at its section and line (not an analysis failure of
    the run).  A row 1..ntc of tc (1..nsc of sc) that the path taken at nst = 1 never
    assigns is one too (the run would stop at a singular Jacobian)."""
    q0 = np.array(model.initial_coordinates(), dtype=float)
    qd0 = np.array(model.initial_velocities(), dtype=float)
    calls = {"position": lambda: uc.position(0.0, q0.copy(), qd0.copy()),
             "acceleration": lambda: uc.acceleration_terms(0.0, q0.copy(), qd0.copy()),
             "loads": lambda: uc.loads(0.0, q0.copy(), qd0.copy(), np.zeros_like(q0)),
             "drives": lambda: uc.drives(0.0, q0.copy(), qd0.copy())}
    skip = set()
    if not (uc.n or model.loops):
        skip.add("position")       # no equation: no position solve runs #uscons
    if not uc.n:
        skip.add("acceleration")   # (ConstraintSystem.acceleration_rhs)
    if not uc.npc:
        skip.add("drives")         # (GeneralizedForces.user_values)
    steps = [s for s in _FIRST_STEP.get(model.kind, ()) if s not in skip]
    seen = set()
    for name in steps:
        try:
            calls[name]()
        except LanguageError as exc:
            key = (exc.message, exc.section, exc.line, exc.column)
            if key not in seen:
                seen.add(key)
                r.code_error(exc)
            if name == "position":
                return   # the acceleration terms would fail the same way, or after it
        else:
            if name == "position":
                _unassigned_rows(uc, q0, qd0, r)


def _unassigned_rows(uc: UserCode, q0, qd0, r):
    """ntc = h but some tc(i), i <= h, never assigned at nst = 1, t = 0 (and sc, nsc)."""
    cons = uc.sections["uscons"]
    out = cons(q0.tolist(), qd0.tolist(), [0.0] * len(q0), 0.0, 1.0)   # (on copies)
    for name, count_name, count in (("tc", "ntc", uc.ntc), ("sc", "nsc", uc.nsc)):
        k = cons.slot.get(name)
        given = set(out[k]) if k is not None else set()
        missing = [i for i in range(1, count + 1) if i not in given]
        if missing:
            line, col = cons.tree.first_write.get(count_name, (None, None))
            rows = ", ".join(f"{name}({i})" for i in missing)
            r.code_error(LanguageError(
                f"{count_name} = {count} but {rows} {'is' if len(missing) == 1 else 'are'} "
                "never assigned on the path taken at t = 0", section="uscons", line=line,
                column=col))


def _loop_independence(model, geometry, q0, r):
    """The loop Jacobian at the initial estimates has rank 2 nl; else name the loop.

    Independence is a property of the topology: when the rank drops at the estimates,
    the loop Jacobian at generic coordinates (seeded random ones) tells a dependent loop
    (the rank drops there too) from a singular starting position (it does not: the
    estimates are degenerate, e.g. all zero)."""
    if not model.loops or model.M == 0:
        return
    coordinates_ok = not r.numbers_broken("element", "ivl", "ialv")
    if not coordinates_ok or "loop" in r.broken_records or len(q0) != model.M:
        return
    dropped = _rank_drops(geometry.loop_jacobian(q0), len(model.loops))
    if not dropped:
        return
    generic = np.random.default_rng(20).uniform(0.3, 1.7, model.M)   # (deterministic)
    dependent = dict(_rank_drops(geometry.loop_jacobian(generic), len(model.loops)))
    for i, added in dropped:
        lp = model.loops[i]
        if i in dependent:
            others = (f" together with loop{'s' if i > 1 else ''} "
                      f"{_listing(int(x.ln) for x in model.loops[:i])}" if i else "")
            r.error("loop", int(lp.ln), None,
                    f"loop {lp.ln} is not independent{others}: its two closure equations "
                    f"add {dependent[i]} instead of 2 to the rank of the loop Jacobian at "
                    "any configuration (tested at random coordinates): it repeats another "
                    "loop, or too few of its elements have a varying length or angle")
        else:
            r.error("loop", int(lp.ln), None,
                    f"the initial estimates put loop {lp.ln} in a singular position: its "
                    f"two closure equations add {added} instead of 2 to the rank of the "
                    "loop Jacobian there, though the loops are independent (full rank at "
                    "random coordinates); give estimates near the assembled position (all "
                    "zero, or elements lined up, are degenerate starts)")


def _rank_drops(J, n_loops) -> list:
    """[(loop index, rank it adds < 2), ...] of the loop Jacobian J (2 rows a loop)."""
    scale = np.linalg.norm(J, 2) if J.size else 0.0
    out, rank_before = [], 0
    for i in range(n_loops):
        rank = int(np.linalg.matrix_rank(J[: 2 * i + 2], tol=_RANK_RTOL * scale)) if scale else 0
        if rank - rank_before < 2:
            out.append((i, rank - rank_before))
        rank_before = rank
    return out
