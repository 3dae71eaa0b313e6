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

import numbers
from dataclasses import dataclass, replace
from itertools import chain, repeat
from operator import attrgetter, eq, not_

import numpy as np

from .errors import LanguageError, Problem
from .freedoms import SLOT_NAMES, SLOTS, FreedomRoles, freedom_roles
from .geometry import NUMPY_FROM, Columns, Geometry, _int_array, _lookup, element_columns, \
    signed_lists
from .io.deck import MAX_COUNT
from .lang.usercode import UserCode, compile_model_code
from .model import REAL

_RANK_RTOL = 1e-9         # singular values below this fraction of the largest count as 0
_AXIS_ERROR_DEG = 1.0     # shared translation axes further apart than this are an error


class _Report:
    """Collects problems; knows which records are broken so later checks skip them."""

    def __init__(self):
        self.problems: list[Problem] = []
        self.broken: set = set()   # (record, number) and (record, number, field) with an error
        self.broken_numbers: dict = {}   # (record, field) -> numbers with an error there

    def error(self, record, number, field, message):
        self.problems.append(Problem(record, number, field, message, "error"))
        self.broken.update({(record, number), (record, number, field)})
        self.broken_numbers.setdefault((record, field), set()).add(number)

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
    columns = element_columns(model)   # each element field read once, for every check
    joint_columns = Columns(model.joints) if len(model.joints) >= NUMPY_FROM else None
    if not _number_types(model, columns, joint_columns, r):
        return out   # every later check counts and computes with these
    elastic = [e for e in model.elements if not e.is_virtual]
    _characteristic(model, elastic, r)
    if topology is not None:   # its warnings again, new objects (a caller may edit its list)
        out.roles, out.grouped = topology.roles, topology.grouped
        out.topology_warnings = topology.warnings
        r.problems.extend(replace(p, line=None, column=None) for p in topology.warnings)
    else:
        before = len(r.problems)
        out.roles, out.grouped = _topology(model, columns, joint_columns, elastic, r)
        out.topology_warnings = tuple(r.problems[before:])
    if not 0 <= model.char.nco <= MAX_COUNT:
        return out   # reported; there is no geometry to look at
    q0 = np.asarray(model.initial_coordinates(), dtype=float)
    out.geometry = geometry = Geometry(
        model, columns, topology.geometry_index if topology is not None else None)
    if elastic:   # (virtual elements may have any length)
        _element_lengths(model, geometry, q0, r)
    _freedom_axes(model, out.roles, out.grouped, geometry, q0, r)
    out.sections = topology.sections if topology is not None else _code(model, r)
    out.counts = _constraint_count(model, r, out.sections,
                                   topology.fixed_counts if topology is not None else None)
    _loop_independence(model, geometry, q0, r)
    return out


def _topology(model, columns, joint_columns, elastic, r):
    """The checks of the numbers, records, loops, paths and freedoms, which read the
    topology alone; returns the freedom roles and their grouped uses."""
    elements = _numbered(model.elements, "ne", model.char.nel, "element", "nel", r, columns)
    joints = _numbered(model.joints, "jn", model.char.nj, "joint", "nj", r, joint_columns)
    _numbered(model.loops, "ln", model.char.nl, "loop", "nl", r)
    _element_records(model, columns, joints, r)
    _loops(model, elements, r)
    _joint_paths(model, elements, r)
    _variable_masses(model, elements, joints, r)
    roles = freedom_roles(model, columns, elastic)
    grouped = _grouped_uses(roles)   # read by both freedom checks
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


def _listing(numbers) -> str:
    numbers = [str(n) for n in numbers]
    return numbers[0] if len(numbers) == 1 else ", ".join(numbers[:-1]) + " and " + numbers[-1]


def _numbered(records, attr, count, record, count_field, r, columns=None) -> dict:
    """Numbers unique and in 1..count; returns number -> (first) record of that number.

    Misnumbered records stay in the map, so references to them are not reported again.
    ``columns`` (:class:`~dames_core.geometry.Columns` of ``records``): many plain-int
    numbers are checked with numpy first.
    """
    numbers = columns.array(attr) if columns is not None else None
    if numbers is not None and numbers.size and numbers.min() >= 1 and \
            numbers.max() <= count and _distinct(numbers):
        return dict(zip(numbers.tolist(), records))   # all unique and in range
    out = {}
    for x in records:
        n = int(getattr(x, attr))
        if n in out:
            r.error(record, n, attr, f"two {record} records have the number {n}")
            continue
        if not 1 <= n <= count:
            r.error(record, n, attr, f"{record} number {n} is outside 1..{count_field} "
                                     f"(= {count})")
        out[n] = x
    return out


# -- the characteristic record -----------------------------------------------------------
def _number_types(model, columns, joints, r) -> bool:
    """Counts are integers, real fields finite numbers.  The readers make sure of it; a
    model built in Python may not (a NaN gravity would surface as a LAPACK error)."""
    before = len(r.problems)
    c = model.char
    if set(map(type, map(getattr, repeat(c), c.INTEGER_FIELDS))) != {int}:
        for name in c.INTEGER_FIELDS:
            value = getattr(c, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                r.error("characteristic", None, name,
                        f"{name} = {value!r} must be a whole number")
    groups = (("characteristic", [c], None, lambda i, x: None),
              ("element", model.elements, columns, lambda i, x: x.ne),
              ("joint", model.joints, joints, lambda i, x: x.jn),
              ("variable mass", model.variable_masses, None, lambda i, x: i),
              ("primary", model.primaries, None, lambda i, x: x.k))
    # the usual case: nothing to report, no look at each value (the groups of a few
    # records all at once)
    few_finite = _all_finite_by_value([recs for _, recs, cols, _ in groups if cols is None])
    for record, recs, cols, number in groups:
        if cols is None and few_finite or _all_finite(recs, cols):
            continue
        for i, rec in enumerate(recs, 1):
            for name in _float_fields(type(rec))[0]:
                value = getattr(rec, name)
                if not (type(value) is float and value - value == 0.0) and not _finite(value):
                    r.error(record, number(i, rec), name,
                            f"{name} = {getattr(rec, name)!r} must be a finite number")
    for i, value in enumerate(model.estimates, 1):
        if not _finite(value):
            r.error("estimates", None, f"estimate({i})",
                    f"the initial estimate {value!r} must be a finite number")
    return len(r.problems) == before


_FLOAT_FIELDS: dict = {}   # record class -> its float fields (fields() is slow per record)


def _all_finite(records, columns) -> bool:
    """Every float field of ``records`` (of one class) is a finite float: many with numpy
    (``columns``), a few by one sum.  False says: check them record by record."""
    records = list(records)
    if not records:
        return True
    if columns is not None:
        if len(set(map(type, records))) != 1:
            return False
        names = _float_fields(type(records[0]))[0]
        for name in names:
            col = columns.array(name, (float,), float)
            if col is None or not np.isfinite(col).all():
                return False
        return True
    return _all_finite_by_value([records])


def _all_finite_by_value(record_lists) -> bool:
    """:func:`_all_finite` of a few lists of records (each of one class), by one sum."""
    values = []
    for records in record_lists:
        if records:
            cls = type(records[0])
            if set(map(type, records)) != {cls}:
                return False
            values += chain.from_iterable(map(_float_fields(cls)[1], records))
    if not set(map(type, values)) <= {float}:
        return False
    total = sum(values)   # nan or inf when any value is (or the sum overflows: then look)
    return total - total == 0.0


def _float_fields(cls) -> tuple:
    """(the float fields of ``cls``, a function giving a record's values of them as a
    tuple): one call a record instead of one getattr a field."""
    if cls not in _FLOAT_FIELDS:
        names = tuple(a.attr for a in cls.ATTRIBUTES if a.kind == REAL)
        read = attrgetter(*names) if len(names) > 1 else \
            (lambda rec: (getattr(rec, names[0]),)) if names else (lambda rec: ())
        _FLOAT_FIELDS[cls] = names, read
    return _FLOAT_FIELDS[cls]


def _finite(value) -> bool:
    if type(value) is float:   # the usual case, without the abstract-class checks
        return value - value == 0.0   # inf - inf and nan - nan are nan
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and \
        bool(np.isfinite(value))


def _characteristic(model, elastic, r):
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
    if elastic and c.kd in (1, 2) and not c.el > 0:
        r.error("characteristic", None, "el",
                f"the modulus of elasticity el = {c.el} must be positive: elements "
                f"{_listing(e.ne for e in elastic[:5])} are elastic")


# -- element records -----------------------------------------------------------------------
def _element_records(model, columns, joints, r):
    nco = model.char.nco
    for e in _elements_to_check(model, columns, joints):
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


def _elements_to_check(model, columns, joints) -> list:
    """The elements :func:`_element_records` may find a problem with: with numpy, the
    ones failing a check (in order); all of them when a field is no plain number; of a
    few elements, none or all (:func:`_elements_to_check_by_value`).
    """
    els, nco = model.elements, model.char.nco
    if columns is None:
        return _elements_to_check_by_value(els, nco, joints)
    cols = {name: columns.array(name) for name in
            ("ne", "nii", "nti", "ivl", "ialv", "igiv", "igtv")}
    ar, ami = (columns.array(name, (int, float), float) for name in ("ar", "ami"))
    N = columns.slots()
    if any(c is None for c in cols.values()) or ar is None or ami is None or N is None:
        return els
    nii, nti = cols["nii"], cols["nti"]
    bad = nii == nti
    if not joints.keys() >= {*columns.values("nii"), *columns.values("nti")}:
        try:   # (isin costs more than the set, which tells when every joint is known)
            known = np.fromiter(joints, np.int64, len(joints))
        except OverflowError:
            return els
        bad |= ~np.isin(nii, known) | ~np.isin(nti, known)
    if nco >= 0:
        for name in ("ivl", "ialv", "igiv", "igtv"):
            bad |= np.abs(cols[name]) > nco
    bad |= (ar < 0) | (ami < 0) | ((ar == 0) != (ami == 0))
    virtual = (ar == 0) & (ami == 0)
    bad |= (N < 0).any(axis=1) | ((N == 0).any(axis=1) & ~virtual)
    return [els[i] for i in np.flatnonzero(bad)]


_ELEMENT_CHECKED = attrgetter("nii", "nti", "ivl", "ialv", "igiv", "igtv", "ar", "ami", "N")


def _elements_to_check_by_value(els, nco, joints) -> list:
    """:func:`_elements_to_check` for a few elements: none when every check passes for
    all of them, tested field by field over the whole list (loops in C, no Python per
    element); else all of them.  The raw values are compared, not int() of them: a value
    that passes here passes the checks after int() too (a float joint number in
    ``joints`` equals its int; abs(int(k)) <= abs(k); an elastic N >= 1 has int(N) >= 1)."""
    if not els:
        return els
    nii, nti, ivl, ialv, igiv, igtv, ar, ami, N = zip(*map(_ELEMENT_CHECKED, els))
    try:
        slots = list(chain.from_iterable(N))
        fine = joints.keys() >= {*nii, *nti} and not any(map(eq, nii, nti)) and \
            (nco < 0 or max(map(abs, ivl + ialv + igiv + igtv)) <= nco) and \
            min(ar) >= 0 and min(ami) >= 0 and all(map(eq, map(not_, ar), map(not_, ami))) \
            and (min(slots) >= 1 or min(slots) >= 0 and all(min(n) >= 1 for n, a in zip(N, ar)
                                                             if a))   # only virtual 0s
    except (TypeError, ValueError):   # a value that is no number (or an empty N): look
        return els
    return [] if fine else els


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
    for i in np.flatnonzero(~geometry.virtual & ~(L > 0)).tolist():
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


def _clean_walks(lists, elements, r):
    """Which signed element lists surely pass the per-entry checks of _loops and
    _joint_paths: every entry an element with valid joints, each one starting where the
    previous one ends.  The lists not found clean take the per-entry checks, which
    report in order.

    Returns lists (clean, empty, first start joint, last end joint), one entry per
    list (no tuple per list: 1e5 new tuples set off the garbage collector), or None
    when an entry is no integer numpy holds; an empty list counts as clean.  Many lists
    at once with numpy (a frame's 1e5 joint paths), a few one by one (cheaper than
    numpy's ~1 us a call).
    """
    if not elements or not lists:
        return None
    if len(lists) < 2 * NUMPY_FROM:   # (one by one costs ~1 us a list: 2x numpy's calls)
        return _clean_walks_by_value(lists, elements, r)
    table = signed_lists(lists)
    bad = r.numbers_broken("element", "nii", "nti")
    known = {n: i for i, n in enumerate(elements) if n not in bad}
    ends = _int_array([int(x) for e in elements.values() for x in (e.nii, e.nti)])
    if table is None or ends is None:
        return None
    rows, signed = table
    n = len(lists)
    if not rows.size:
        return [True] * n, [True] * n, [-1] * n, [-1] * n
    idx = _lookup(np.abs(signed), known)
    wrong = np.zeros(n, bool)
    wrong[rows[(idx < 0) | (signed == 0)]] = True
    idx = np.maximum(idx, 0)
    nii, nti = ends[0::2][idx], ends[1::2][idx]   # (2-D fancy indexing is 10x slower)
    forward = signed > 0
    start = np.where(forward, nii, nti)
    end = np.where(forward, nti, nii)
    new_row = np.ones(rows.size, bool)   # rows ascend: each list is one run
    new_row[1:] = rows[1:] != rows[:-1]
    wrong[rows[1:][~new_row[1:] & (end[:-1] != start[1:])]] = True
    heads = np.flatnonzero(new_row)
    tails = np.append(heads[1:], rows.size) - 1
    first, last = np.full(n, -1, np.int64), np.full(n, -1, np.int64)
    first[rows[heads]] = start[heads]
    last[rows[heads]] = end[tails]
    empty = np.ones(n, bool)
    empty[rows] = False
    return (~wrong).tolist(), empty.tolist(), first.tolist(), last.tolist()


def _clean_walks_by_value(lists, elements, r):
    """:func:`_clean_walks` for a few lists, one by one.  Joint paths mostly extend
    another joint's path (a chain's hold nj^2 / 2 entries): a path whose head (all but
    its last entry) is a clean walk seen before is checked by its last link alone."""
    bad = r.numbers_broken("element", "nii", "nti")
    oriented = {}   # signed element number -> (start, end) joints traversed that way
    for n, e in elements.items():
        if n > 0 and n not in bad:
            oriented[n], oriented[-n] = (e.nii, e.nti), (e.nti, e.nii)
    if not set(map(type, chain.from_iterable(oriented.values()))) <= {int}:
        return None   # the per-entry checks convert them
    get = oriented.get   # a float 2.0 finds element 2, as int(2.0) does; 2.5 finds none
    walks = {(): ()}   # entries -> (start, end) of their walk, None: not clean; () empty
    out = []
    try:
        for signed in lists:
            key = tuple(signed)
            walk = walks.get(key, False)
            if walk is False:
                head, pair = walks.get(key[:-1], False), get(key[-1])
                if head is False:   # not seen: walk every entry
                    walk = _walk(key, get)
                elif head is None or pair is None:
                    walk = None
                elif head == ():
                    walk = pair
                else:
                    walk = (head[0], pair[1]) if pair[0] == head[1] else None
                walks[key] = walk
            out.append(walk)
    except TypeError:   # an entry no number can be (a list): the per-entry checks say so
        return None
    return ([w is not None for w in out], [w == () for w in out],
            [w[0] if w else -1 for w in out], [w[1] if w else -1 for w in out])


def _walk(signed, get):
    """The (start, end) joints of a walk along the signed elements; None when one is
    unknown or does not start where the previous one ends."""
    start = prev = None
    for s in signed:
        pair = get(s)
        if pair is None:
            return None
        if prev is None:
            start = pair[0]
        elif pair[0] != prev:
            return None
        prev = pair[1]
    return start, prev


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


def _loops(model, elements, r):
    walks = _clean_walks([lp.elements for lp in model.loops], elements, r) or \
        (repeat(False),) * 4   # (then none is clean)
    for lp, clean, empty, first, last in zip(model.loops, *walks):
        if clean and not empty and last == first:
            continue   # closes with known elements: nothing to report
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


def _joint_paths(model, elements, r):
    """Every path runs from the base joint (the one with an empty path) to its joint."""
    bases = [int(j.jn) for j in model.joints if not j.path]
    if not bases and model.joints:
        r.error("joint", None, "npe", "no joint has an empty path, so there is no base "
                                      "joint at the origin")
    elif len(bases) > 1:
        for jn in bases[1:]:
            r.error("joint", jn, "npe",
                    f"joint {jn} has an empty path, like joint {bases[0]}: only the base "
                    "joint at the origin may have one")
    walks = _clean_walks([j.path for j in model.joints], elements, r) or \
        (repeat(False),) * 4   # (then none is clean)
    base = set(bases)
    for j, clean, empty, first, last in zip(model.joints, *walks):
        clean = empty or clean and (not base or first in base) and last == int(j.jn)
        if clean and j.xma >= 0 and j.xmoi >= 0:
            continue   # and no negative mass: nothing to report
        jn = int(j.jn)
        if j.xma < 0 or j.xmoi < 0:
            name = "xma" if j.xma < 0 else "xmoi"
            r.error("joint", jn, name, f"the lumped {'mass' if name == 'xma' else 'inertia'} "
                                       f"{name} = {getattr(j, name)} cannot be negative")
        if clean:
            continue   # runs from the base to its joint: nothing to report
        signed = [int(s) for s in j.path]
        if not signed or not _known_elements(j, signed, "mpe", elements, r, "joint", jn) or \
                not _ends_known(signed, r):
            continue
        start = _signed_ends(elements[abs(signed[0])], signed[0])[0]
        if bases and start not in bases:
            r.error("joint", jn, "mpe(1)",
                    f"the path of joint {jn} must start at the base joint {bases[0]}, but "
                    f"{_signed_name(signed[0])} starts at joint {start}")
        ends = _chain(signed, elements, r, "joint", jn, "mpe",
                      f"the path of joint {jn} is broken")
        if ends[-1][1] != jn:
            r.error("joint", jn, f"mpe({len(signed)})",
                    f"the path of joint {jn} ends at joint {ends[-1][1]}, not at joint {jn}")


def _variable_masses(model, elements, joints, r):
    for pos, vm in enumerate(model.variable_masses, 1):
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
    numbers = grouped[1][grouped[2]].tolist() if grouped is not None else roles.numbers()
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


def _distinct(a) -> bool:
    """No value of the int array ``a`` comes twice (a count when they are about 1..n)."""
    if not a.size:
        return True
    lo, hi = int(a.min()), int(a.max())
    if lo >= 0 and hi <= 4 * a.size + 64:
        return int(np.bincount(a).max()) <= 1
    return np.unique(a).size == a.size


def _grouped_uses(roles):
    """The use table sorted by freedom number (element order kept within one number) and
    the start of each number's run; None when the roles were read value by value or
    element numbers repeat (a use's joint is then that of the last element so numbered).
    """
    t = roles.table
    if t is None or not _distinct(t.element_ne):
        return None
    order = np.argsort(t.number, kind="stable")
    number = t.number[order]
    heads = np.flatnonzero(np.r_[True, number[1:] != number[:-1]]) if number.size else \
        np.zeros(0, np.int64)
    return order, number, heads


def _mixed_freedoms(roles, grouped) -> list:
    """Sorted freedom numbers used at more than one joint or both as a rotation and a
    translation: all of them when numpy cannot tell."""
    if grouped is None:
        return sorted(roles.uses)
    order, number, heads = grouped
    if not number.size:
        return []
    joint, rotation = roles.table.joint[order], roles.table.slot[order] % 3 == 0
    mixed = (np.minimum.reduceat(joint, heads) != np.maximum.reduceat(joint, heads)) | \
        (np.minimum.reduceat(rotation, heads) != np.maximum.reduceat(rotation, heads))
    mixed &= number[heads] != roles.restrained   # held at every support: never reported
    return number[heads[mixed]].tolist()


def _shared_translations(roles, grouped, geometry, q0, r) -> list:
    """Sorted freedom numbers that :func:`_freedom_axes` must look at: shared, first used
    as a translation, and with a use off the first one's axis or an element reported
    at one of its slots (all of them when numpy cannot tell)."""
    if grouped is None:
        return sorted(roles.uses)
    order, number, heads = grouped
    if not number.size:
        return []
    t = roles.table
    slot, ne = t.slot[order], t.ne[order]
    sizes = np.diff(np.r_[heads, number.size])
    first = np.repeat(heads, sizes)   # the first use of each use's number
    look = (sizes >= 2) & (slot[heads] % 3 != 0) & (number[heads] != roles.restrained)
    reported = np.zeros(number.size, bool)
    for s, name in enumerate(SLOT_NAMES):   # the loop skips a number with a reported slot
        broken = r.broken_numbers.get(("element", name))
        if broken:
            reported |= (slot == s) & np.isin(ne, np.fromiter(broken, np.int64, len(broken)))
    look &= ~np.logical_or.reduceat(reported, heads)
    if not look.any():
        return []
    row = _lookup(ne, geometry.element_index)
    angles = geometry.slot_angles(q0)[row, slot]
    off = np.degrees(np.angle(np.exp(1j * (angles - angles[first]))))
    odd = np.logical_or.reduceat(np.abs(off) > 1e-6, heads)
    return number[heads[look & odd]].tolist()


def _freedom_axes(model, roles, grouped, geometry, q0, r):
    """Shared translations point the same way (Example 8's joint 27 is 0.12 deg off)."""
    slot_angles = row = None   # built when a translation is shared
    for n in _shared_translations(roles, grouped, geometry, q0, r):
        uses = roles.uses[n]
        if n == roles.restrained or uses[0][2] == "rotation" or len(uses) < 2 or \
                any(not r.ok("element", ne, _slot(end, kind)) for ne, end, kind in uses):
            continue   # restrained, a rotation, used once, or already reported
        if slot_angles is None:
            slot_angles = geometry.slot_angles(q0)
            row = {int(e.ne): i for i, e in enumerate(model.elements)}
        first = f"element {uses[0][0]} {_slot(uses[0][1], uses[0][2])}"
        angles = [slot_angles[row[ne], SLOTS.index((end, kind))] for ne, end, kind in uses]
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
        if k != p.k or npf != p.npf:   # (a float 2.0 is 2; int() would make 2.5 a 2)
            name, value = ("k", p.k) if k != p.k else ("npf", p.npf)
            r.error("primary", k, name, f"{name} = {value!r} of primary coordinate phi{k} "
                                        "must be a whole number")
            continue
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
    not run.  ``counts``: (ntc, nsc) when they are known whatever the values (a #uscons
    that reads no state: :func:`~dames_core.lang.usercode.counts_are_fixed`)."""
    c = model.char
    if c.kd not in (0, 1, 3) or sections is None:
        return None   # static analysis (kd = 2) solves no position; or the code is reported
    try:   # runs #uscons once at the initial state; derivatives are the run's business
        uc = UserCode(model, sections, derive=False, check=False, counts=counts)
    except LanguageError as exc:
        r.code_error(exc)
        return None
    h, w = int(uc.ntc), int(uc.nsc)
    free = c.nco - (len(model.primaries) if model.kind in ("forward", "equilibrium") else 0)
    q = len(model.loops)   # the loop records, should nl disagree (reported above)
    if free != 2 * q + h + w:
        lhs = "nco" if free == c.nco else "nco - npc"
        r.error("characteristic", None, "nco",
                f"the equations do not match the unknowns: {lhs} = {free} but "
                f"2 nl + ntc + nsc = 2*{q} + {h} + {w} = {2 * q + h + w} "
                f"(nl loops, ntc and nsc from #uscons)")
    return h, w


def _loop_independence(model, geometry, q0, r):
    """The loop Jacobian at the initial estimates has rank 2 nl; else name the loop."""
    if not model.loops or model.M == 0:
        return
    coordinates_ok = all(r.ok("element", int(e.ne), "ivl", "ialv") for e in model.elements)
    loops_ok = all(r.ok("loop", int(lp.ln)) for lp in model.loops)
    if not (coordinates_ok and loops_ok) or len(q0) != model.M:
        return
    J = geometry.loop_jacobian(q0)
    scale = np.linalg.norm(J, 2) if J.size else 0.0
    rank_before = 0
    for i, lp in enumerate(model.loops):
        rank = int(np.linalg.matrix_rank(J[: 2 * i + 2], tol=_RANK_RTOL * scale)) if scale else 0
        if rank - rank_before < 2:
            others = (f" together with loop{'s' if i > 1 else ''} "
                      f"{_listing(int(x.ln) for x in model.loops[:i])}" if i else "")
            r.error("loop", int(lp.ln), None,
                    f"loop {lp.ln} is not independent{others}: its two closure equations "
                    f"add {rank - rank_before} instead of 2 to the rank of the loop Jacobian "
                    "at the initial estimates")
        rank_before = rank
