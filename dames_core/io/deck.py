"""The thesis's input deck (``.dat``), exactly as docs/deck-format.md says.

Numeric part: numbers separated by white space and/or commas, ``;`` comments,
read by count in record order (records may wrap lines or share them).  Code
part: from the first line whose first token is a section header (``#uscons``,
``#usload``, ``#drive``), each section ending at ``#end`` and kept verbatim.

Beyond the format, two comment conventions keep a round trip lossless: the
comment lines before the first number become ``Model.comments`` (the writer's
own ``; --- characteristic record`` header excepted), and a first comment line
``; title: ...`` carries ``Model.title``.

Every record is read and written from its class's ``SCHEMA`` (:mod:`dames_core.model`),
a field of all the records of a kind at a time (a 10^5-freedom frame's deck holds 2
million numbers); from the first record with a number its field does not take, the deck
is read number by number, which names that number (line, column, record, field).  Where
each field stood goes to ``Model.locations`` (a :class:`DeckLocations`).

A deck names no unit system (DAMES never converts values, the user keeps them
consistent): it is inferred from gr, inch-pound-second near 386.09 in/s² and SI
near 9.81 m/s² (:func:`infer_units`), and ``Model.units_inferred_from`` says so.
"""
from __future__ import annotations

import math
import numbers
import re
from collections.abc import Mapping
from operator import attrgetter
from pathlib import Path
from typing import Iterator

import numpy as np

from ..errors import FileFormatError, ModelError, Problem
from ..model import (COUNT, ESTIMATE, INT, INTS, REAL, RECORD_LISTS, SECTION_NAMES,
                     Characteristic, CodeSections, Model, from_fields)
from .atomic import atomic_open

#: larger counts are refused before anything is allocated
MAX_COUNT = 10**6
#: characteristic fields that size the model (must be 0 <= n <= MAX_COUNT)
COUNT_FIELDS = tuple(n.name for n in Characteristic.SCHEMA if n.kind == COUNT)

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_NON_FINITE = re.compile(r"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_HEADERS = {f"#{name}": name for name in SECTION_NAMES}
_TITLE = "title:"
_CHAR_HEADER = "--- characteristic record"

#: the writer's record headers (the thesis decks use the same wording)
HEADERS = {
    "characteristic": f"; {_CHAR_HEADER}: " + " ".join(Characteristic.FIELDS),
    "elements": "; --- element records: ne cl ivl alc ialv nii nti N1..N6 gic igiv gtc igtv ar ami",
    "loops": "; --- loop records: ln nle elements (clockwise)",
    "joints": "; --- joint records: jn xma xmoi npe path",
    "variable_masses": "; --- variable-mass records: mnv im1 im2 den",
    "primaries": "; --- primary-coordinate records: k ti tiv npf nedc elements",
    "estimates": "; --- initial estimates of the ordinary coordinates",
}
#: a record of each list in the reader's messages ('joint 2': the second joint record)
_LABELS = {"elements": "element", "loops": "loop", "joints": "joint",
           "variable_masses": "variable mass", "primaries": "primary coordinate"}
#: a list's entry in the reader's and writer's messages ('p2': a joint path's second
#: element; a Problem from validate and Model.locations say 'mpe(2)')
_ENTRY = {"lpe": "e", "mpe": "p", "nedec": "e"}


class _Numbers:
    """The numeric tokens (their texts, and each one's line and column), consumed by
    count; every error says where and which field."""

    def __init__(self, texts: list, lines, cols, path, end_line: int, end_what: str):
        self.texts, self.lines, self.cols, self.path = texts, lines, cols, path
        self.pos = 0
        self.end_line, self.end_what = end_line, end_what
        self.last: int | None = None   # the index of the number taken last

    def error(self, message: str, k: int | None, record: str, field: str | None):
        """A FileFormatError at token ``k`` (None: at the end of the numeric data)."""
        line, col = (int(self.lines[k]), int(self.cols[k])) if k is not None else \
            (self.end_line, 1)
        return FileFormatError(message, path=self.path, line=line, column=col,
                               record=record, field=field)

    def take(self, record: str, field: str, kind: str = "real"):
        """The next number as ``kind`` (a schema kind): 'real', 'int' (integral) or 'count'
        (0..MAX_COUNT)."""
        if self.pos >= len(self.texts):
            raise self.error(f"unexpected end of the numeric data ({self.end_what}): "
                             f"expected {record}, field {field}", None, record, field)
        k = self.last = self.pos
        self.pos += 1
        return self.value(k, record, field, kind)

    def value(self, k: int, record: str, field: str, kind: str):
        """Token ``k`` as ``kind``: the one home of what a number of the deck may be."""
        want = "a number" if kind == "real" else "an integer"
        text = self.texts[k]
        if _NON_FINITE.fullmatch(text):
            raise self.error(f"expected a finite number, got '{text}'", k, record, field)
        if not _NUMBER.fullmatch(text):
            raise self.error(f"expected {want}, got '{text}'", k, record, field)
        value = float(text)
        if not math.isfinite(value):
            raise self.error(f"the number '{text}' is too large", k, record, field)
        if kind == "real":
            return value
        if not value.is_integer():
            raise self.error(f"expected an integer, got '{text}'", k, record, field)
        # int(text) keeps every digit of a long integer; float() would round it
        n = int(text) if re.fullmatch(r"[+-]?\d+", text) else int(value)
        if kind == "count" and not 0 <= n <= MAX_COUNT:
            why = "cannot be negative" if n < 0 else f"is more than DAMES can hold ({MAX_COUNT})"
            raise self.error(f"{field} = {n} {why}", k, record, field)
        return n

    def check_done(self, counts: str):
        if self.pos < len(self.texts):
            extra = len(self.texts) - self.pos
            raise self.error(f"{extra} extra number(s) after the last record, starting with "
                             f"'{self.texts[self.pos]}' (the counts {counts} are used up; "
                             f"check them)", self.pos, "end of the numeric data", None)


# -- the numeric part at once -------------------------------------------------------------
# A deck's numbers are read as arrays, not one by one (a frame's millions of numbers;
# docs/performance.md, "Issue 23").  The separators are what str.split() and the regex \s take for
# white space (one definition: Py_UNICODE_ISSPACE) and the comma.
_WHITE = (0x9, 0xA, 0xB, 0xC, 0xD, 0x1C, 0x1D, 0x1E, 0x1F, 0x20, 0x85, 0xA0, 0x1680,
          *range(0x2000, 0x200B), 0x2028, 0x2029, 0x202F, 0x205F, 0x3000)
_SEPARATOR = np.zeros(0x3002, bool)      # code point -> a separator? (0x3001 on: no)
_SEPARATOR[list(_WHITE) + [ord(",")]] = True
#: the characters of a number's token in a Latin-1 numeric part (_NUMBER's \d also takes
#: other scripts' digits: a numeric part with other characters is matched token by token)
_NUMBER_CHARS = np.zeros(256, bool)
_NUMBER_CHARS[list(b"0123456789+-.eE")] = True


def _tokens(numeric: str):
    """(texts, lines, cols, plain) of the numeric part's tokens (its lines joined by
    newlines, comments cut off): line and column 1-based, as int32 arrays; ``plain``:
    every token is made of the characters 0-9 + - . e E only (see :func:`_values`)."""
    texts = numeric.replace(",", " ").split()
    try:
        buf = np.frombuffer(numeric.encode("latin-1"), np.uint8)
    except UnicodeEncodeError:
        buf = np.frombuffer(numeric.encode("utf-32-le", "surrogatepass"), np.uint32)
    sep = _SEPARATOR[buf] if buf.dtype == np.uint8 else \
        _SEPARATOR[np.minimum(buf, _SEPARATOR.size - 1)]
    first = ~sep
    first[1:] &= sep[:-1]
    starts = np.flatnonzero(first)
    assert starts.size == len(texts)   # the same tokens, two ways
    newlines = np.flatnonzero(buf == 10)
    line0 = np.searchsorted(newlines, starts)            # newlines before each token
    line_start = np.concatenate([[-1], newlines])[line0] + 1
    plain = buf.dtype == np.uint8 and bool(np.all(_NUMBER_CHARS[buf] | sep))
    return texts, (line0 + 1).astype(np.int32), (starts - line_start + 1).astype(np.int32), plain


class _Irregular(Exception):
    """The arrays do not read the deck from record ``row`` of list ``key`` (a key of
    RECORD_LISTS, or 'estimates') on, at token ``pos``: every record before it is good,
    and the number-by-number reading from there finds and names the first error.  Key
    None: read the whole deck number by number."""

    def __init__(self, key=None, row=0, pos=None):
        super().__init__(key, row, pos)
        self.key, self.row, self.pos = key, row, pos


def _values(texts: list, plain: bool) -> np.ndarray:
    """Every token's value; NaN for a token that is not a finite number.

    ``plain``: every token is made of 0-9 + - . e E only; then float() accepts exactly
    the tokens _NUMBER does (float's grammar with these characters: no 'nan', 'inf' or
    '_'), and one call per token is all the checking.
    """
    values = None
    if plain:
        try:
            values = np.fromiter(map(float, texts), np.float64, len(texts))
        except ValueError:   # a token that is not a number: look at each
            pass
    if values is None:
        values = np.array([float(t) if _NUMBER.fullmatch(t) else math.nan for t in texts],
                          np.float64).reshape(-1)
    values[~np.isfinite(values)] = np.nan    # ('1e999': too large)
    return values


#: the standard gravity in each unit system a deck may be written in (m/s², in/s²)
GRAVITY = {"SI": 9.80665, "IPS": 9.80665 / 0.0254}
#: how near gr must be to one of GRAVITY (relative) to tell the unit system
GRAVITY_TOLERANCE = 0.01


def infer_units(gr) -> str | None:
    """The unit system a model's gr tells (a deck names none): 'IPS' within 1 % of
    386.09 in/s², 'SI' within 1 % of 9.81 m/s²; None for any other gr (0 in a model
    without weights, or another system)."""
    try:
        gr = abs(float(gr))
    except (TypeError, ValueError):
        return None
    for system, g in GRAVITY.items():
        if abs(gr - g) <= GRAVITY_TOLERANCE * g:
            return system
    return None


def apply_inferred_units(model: Model) -> Model:
    """A model read from a file that stored no unit system: its settings.units from its
    gr when gr tells one (``model.units_inferred_from`` = gr), else the default."""
    units = infer_units(model.char.gr)
    if units is not None:
        model.settings.units = units
        model.units_inferred_from = float(model.char.gr)
    return model


def read_deck(path) -> Model:
    """Read a deck file; any error is a FileFormatError naming line, column, record, field."""
    path = Path(path)
    model = parse_deck(_read_text(path), path=str(path))
    model.source = str(path)
    return model


def parse_deck(text: str, path: str | None = None) -> Model:
    # only CR/LF end a line (str.splitlines would also split at form feeds, and the line
    # numbers in messages would no longer match the user's editor)
    lines = re.split(r"\r\n|\r|\n", text)
    if lines and lines[-1] == "":
        lines.pop()
    code_start = next((i for i, ln in enumerate(lines)
                       if "#" in ln and _first_word(ln).lower() in _HEADERS), len(lines))
    texts, tok_lines, tok_cols, plain = _tokens(
        "\n".join([ln.split(";", 1)[0] for ln in lines[:code_start]]))
    end_what = (f"the code part starts at line {code_start + 1}" if code_start < len(lines)
                else "the file ends")
    nums = _Numbers(texts, tok_lines, tok_cols, path,
                    min(code_start + 1, max(len(lines), 1)), end_what)
    model = _read_records(nums, plain)
    first_data = int(tok_lines[0]) - 1 if texts else code_start
    model.title, model.comments = _leading_comments(lines[:first_data])
    model.code = _read_code(lines, code_start, path)
    return apply_inferred_units(model)


def _read_records(nums: _Numbers, plain: bool) -> Model:
    """The records and estimates after the characteristic record: all at once as arrays
    (:func:`_lists_at_once`); in a deck the arrays do not read (a token that is not a
    finite number, a count or an integer that is not one, too few numbers) number by
    number from the first record that is not good (:func:`_lists_in_order`), which raises
    the first error where it stands."""
    model = Model()
    rec = "characteristic record"
    char = model.char = _read_record(nums, Characteristic, rec)
    if char.npc > char.nco:   # (npc is the record's last number: nothing read after it)
        raise nums.error(f"npc = {char.npc} is more than nco = {char.nco} (the primary "
                         f"coordinates are among the nco coordinates)",
                         nums.last, rec, "npc")
    kinds = [_Kind(Characteristic.RECORD, Characteristic, [0], nums.pos, None)]
    after_char = nums.pos
    try:
        kinds += _lists_at_once(nums, _values(nums.texts, plain), model)
    except _Irregular as stop:
        if stop.key is not None:
            nums.pos = stop.pos
            _lists_in_order(nums, model, stop)   # raises at the first error
        # (not raised: the arrays were wrong about the deck; read it all number by number)
        nums.pos = after_char
        kinds += _lists_in_order(nums, model)
    nums.check_done(f"nel={char.nel} nl={char.nl} nj={char.nj} nvm={char.nvm} "
                    f"npc={char.npc} nco-npc={char.nco - char.npc}")
    model.locations = DeckLocations(nums.lines[:nums.pos], nums.cols[:nums.pos], kinds)
    return model


def _lists_in_order(nums: _Numbers, model: Model, resume: _Irregular | None = None) -> list:
    """The record lists and the estimates read number by number from ``nums.pos`` (the
    reference reading: :func:`_lists_at_once` reads the same decks to the same model);
    their _Kinds.  ``resume`` (an _Irregular): start at its record, to raise the first
    error (the records and _Kinds so read are incomplete)."""
    char, kinds = model.char, []
    keys = list(RECORD_LISTS)
    skip = 0 if resume is None else \
        keys.index(resume.key) if resume.key in keys else len(keys)
    for k, (key, (cls, count)) in enumerate(RECORD_LISTS.items()):
        if k < skip:
            continue
        first = resume.row if resume is not None and k == skip else 0
        records, starts = [], []
        for i in range(first + 1, getattr(char, count) + 1):
            starts.append(nums.pos)
            records.append(_read_record(nums, cls, f"{_LABELS[key]} {i}"))
        setattr(model, key, records)
        numbers = [getattr(r, cls.NUMBER) for r in records] if cls.NUMBER else None
        kinds.append(_Kind(cls.RECORD, cls, starts, nums.pos, numbers))
    start = nums.pos
    model.estimates = [nums.take("initial estimates", f"{ESTIMATE.name}{j}")
                       for j in range(1, char.nco - char.npc + 1)]
    kinds.append(_Kind("estimates", None, [start] if model.estimates else [], nums.pos, None))
    if resume is not None:
        nums.check_done(f"nel={char.nel} nl={char.nl} nj={char.nj} nvm={char.nvm} "
                        f"npc={char.npc} nco-npc={char.nco - char.npc}")
    return kinds


def _lists_at_once(nums: _Numbers, values: np.ndarray, model: Model) -> list:
    """The record lists and the estimates from the tokens' ``values`` (NaN: not a finite
    number), a field of all the records of a kind at a time; their _Kinds.  _Irregular
    at the first record with a number that is not what its field takes, or where the
    numbers run out: :func:`_lists_in_order` then says which."""
    char, kinds, pos, total = model.char, [], nums.pos, len(values)
    for key, (cls, count) in RECORD_LISTS.items():
        n = getattr(char, count)
        starts, sizes, complete = _layout(cls, values, pos, n)
        c = _list_at(cls)
        fields = []        # per SCHEMA field: its tokens (a list: its entries' and their rows)
        for j, f in enumerate(cls.SCHEMA):
            if f.kind == INTS:
                fields.append(_entries(starts[:complete] + j + 1, sizes[:complete]))
            else:
                fields.append((starts[:complete] + j + (sizes[:complete] if j > c else 0),
                               None))
        bad = [_bad_rows(values, at, INT if f.kind == INTS else f.kind, rows)
               for f, (at, rows) in zip(cls.SCHEMA, fields)]
        row = min([complete] + [int(b[0]) for b in bad if b.size])
        if row < n:
            raise _Irregular(key, row, int(starts[row]))
        columns = [_lists(nums, values, at, sizes) if f.kind == INTS else
                   _column(nums, values, at, f.kind)
                   for f, (at, _) in zip(cls.SCHEMA, fields)]
        args, j = [], 0    # the dataclass's fields in order (SCHEMA flattens the tuples)
        for a in cls.ATTRIBUTES:
            width = len(a.parts) or 1
            args.append(list(zip(*columns[j:j + width])) if a.parts else columns[j])
            j += width
        setattr(model, key, list(map(cls, *args)) if n else [])
        numbers = columns[cls.FIELDS.index(cls.NUMBER)] if cls.NUMBER else None
        end = int(starts[n])
        kinds.append(_Kind(cls.RECORD, cls, starts[:n], end, numbers))
        pos = end
    m = char.nco - char.npc
    if pos + m > total or np.isnan(values[pos:pos + m]).any():
        raise _Irregular("estimates", 0, pos)
    model.estimates = values[pos:pos + m].tolist()
    kinds.append(_Kind("estimates", None, [pos] if m else [], pos + m, None))
    nums.pos = pos + m
    return kinds


def _list_at(cls) -> int:
    """The SCHEMA index of the record's list (its count's token offset), or len(SCHEMA)."""
    return next((j for j, f in enumerate(cls.SCHEMA) if f.kind == INTS), len(cls.SCHEMA))


def _layout(cls, values, pos: int, n: int):
    """(starts, sizes, complete) of ``n`` records of ``cls`` from token ``pos``: the token
    each record starts at (and the token after the last: n + 1 of them), its list's
    length (0 without one), and how many records are laid out: n, or the first record
    whose count is not one or that the numbers do not hold (starts are good up to it)."""
    span = len(cls.SCHEMA)     # the tokens of a record besides its list's entries
    c = _list_at(cls)
    total = len(values)
    if c == span:              # no list: every record has the same length
        starts = pos + span * np.arange(n + 1, dtype=np.int64)
        sizes = np.zeros(n, np.int64)
        complete = min(n, max(total - pos, 0) // span)
        return starts, sizes, complete
    starts, sizes = np.empty(n + 1, np.int64), np.zeros(n, np.int64)
    p = starts[0] = pos        # a list: each record's count tells where the next starts
    for i in range(n):
        size = values[p + c] if p + c < total else math.nan
        if not 0 <= size <= MAX_COUNT or not size.is_integer() or p + span + size > total:
            return starts, sizes, i
        sizes[i] = size
        p = starts[i + 1] = p + span + int(size)
    return starts, sizes, n


def _entries(first, sizes):
    """(tokens, rows) of the lists' entries of records whose entries start at tokens
    ``first``: each entry's token and its record's row."""
    bounds = np.concatenate([[0], np.cumsum(sizes)])
    within = np.arange(bounds[-1]) - np.repeat(bounds[:-1], sizes)
    return np.repeat(first, sizes) + within, np.repeat(np.arange(sizes.size), sizes)


def _bad_rows(values, at, kind: str, rows=None) -> np.ndarray:
    """The rows (ascending; ``rows``: of each token, else one a token) whose token at
    ``at`` the field of ``kind`` does not take: not a finite number; for an integral
    field, not an integer; for a count, beyond 0..MAX_COUNT."""
    v = values[at]
    bad = np.isnan(v)
    if kind != REAL:
        bad |= np.trunc(v) != v
    if kind == COUNT:
        bad |= (v < 0) | (v > MAX_COUNT)
    found = np.flatnonzero(bad)
    return found if rows is None else rows[found]


#: integers below this are exact in a float, so the float's value is the token's
_EXACT_INT = 2.0 ** 53


def _column(nums: _Numbers, values, at, kind: str) -> list:
    """The values at tokens ``at`` (the field takes them: :func:`_bad_rows`) as ``kind``
    (Python floats or ints)."""
    v = values[at]
    if kind == REAL:
        return v.tolist()
    if np.all(np.abs(v) < _EXACT_INT):
        return v.astype(np.int64).tolist()
    return [nums.value(int(k), "", "", kind) for k in at]   # long integers, every digit


def _lists(nums: _Numbers, values, at, sizes) -> list:
    """The lists (of integers) of the records, from their entries' tokens ``at``."""
    bounds = np.concatenate([[0], np.cumsum(sizes)]).tolist()
    flat = _column(nums, values, at, INT)
    return [flat[a:b] for a, b in zip(bounds[:-1], bounds[1:])]


def _read_record(nums: _Numbers, cls, label: str):
    """The next record of ``cls``, its SCHEMA's fields in order (a list after its count)."""
    values = []
    for n in cls.SCHEMA:
        if n.kind != INTS:
            values.append(nums.take(label, n.name, n.kind))
            continue
        size = nums.take(label, n.count, COUNT)
        values.append([nums.take(label, f"{_ENTRY[n.name]}{j}", INT)
                       for j in range(1, size + 1)])
    return from_fields(cls, values)


_ESTIMATE_ENTRY = re.compile(r"estimate\((\d+)\)$")
_LIST_ENTRY = re.compile(r"(\w+)\((\d+)\)$")   # 'lpe(2)'


class _Kind:
    """Where the records of one kind stood: the token each record starts at (and the
    token after the last), their numbers as read, and the layout of their fields."""

    def __init__(self, record, cls, starts, end, numbers):
        self.record = record
        self.starts = np.append(np.asarray(starts, np.int64), end).astype(np.int32)
        self.rows = _first_rows(numbers) if numbers is not None else None
        #: field -> its token's offset in the record; a list's entries follow its count
        #: (the fields after a list are offset by its length: ``after``)
        self.offsets, self.after, self.entries, self.names = {}, set(), {}, []
        if cls is None:   # the estimates: one run of numbers
            return
        offset, past_list = 0, False
        for n in cls.SCHEMA:
            name = n.count if n.kind == INTS else n.name
            self.offsets[name] = offset
            self.names.append(name)
            if past_list:
                self.after.add(name)
            offset += 1
            if n.kind == INTS:
                self.entries[n.name] = offset
                self.names.append(n.name + "()")
                past_list = True
        self.fixed = offset   # tokens a record holds besides its list's entries

    def row(self, number):
        """The row of the (first) record of ``number``, or None."""
        n = len(self.starts) - 1
        if self.rows is None:   # numbered by position (or a single record: None)
            if number is None:
                return 0 if n == 1 and self.record != "variable mass" else None
            if self.record != "variable mass" or not _integral(number):
                return None
            return int(number) - 1 if 1 <= number <= n else None
        if not _integral(number):
            return None
        return self.rows.get(int(number))

    def offset(self, field, span) -> int | None:
        """The token offset of ``field`` in a record of ``span`` tokens, or None."""
        if field is None:
            return 0
        if not self.offsets:   # the estimates
            m = _ESTIMATE_ENTRY.match(field)
            return int(m.group(1)) - 1 if m and 1 <= int(m.group(1)) <= span else None
        if field in self.offsets:
            return self.offsets[field] + (span - self.fixed if field in self.after else 0)
        m = _LIST_ENTRY.match(field)
        if m and m.group(1) in self.entries and 1 <= int(m.group(2)) <= span - self.fixed:
            return self.entries[m.group(1)] + int(m.group(2)) - 1
        return None

    def fields(self, span) -> Iterator[str]:
        """The fields of a record of ``span`` tokens, in deck order."""
        if not self.offsets:
            yield from (f"estimate({j})" for j in range(1, span + 1))
            return
        for name in self.names:
            if name.endswith("()"):
                yield from (f"{name[:-2]}({j})" for j in range(1, span - self.fixed + 1))
            else:
                yield name


def _integral(number) -> bool:
    return isinstance(number, numbers.Integral) or \
        isinstance(number, float) and number.is_integer()


class _FirstRows:
    """number -> the row of the first record of that number, from an int array of the
    numbers in order."""

    def __init__(self, numbers):
        self.numbers = numbers
        self.order = np.argsort(numbers, kind="stable").astype(np.int32)
        self.sorted = numbers[self.order]

    def get(self, number):
        pos = int(np.searchsorted(self.sorted, number))
        if pos < self.sorted.size and self.sorted[pos] == number:
            return int(self.order[pos])
        return None

    def firsts(self):
        """The rows that are the first of their number, ascending."""
        keep = np.ones(self.sorted.size, bool)
        keep[1:] = self.sorted[1:] != self.sorted[:-1]
        return np.sort(self.order[keep])


def _first_rows(numbers):
    """:class:`_FirstRows` of the records' numbers (a dict when one is beyond int64)."""
    try:
        return _FirstRows(np.array(numbers, np.int64))
    except OverflowError:
        rows = {}
        for i, n in enumerate(numbers):
            rows.setdefault(n, i)
        return rows


class DeckLocations(Mapping):
    """``Model.locations`` of a deck: (record, number, field) -> (line, column), 1-based,
    as :class:`~dames_core.model.Model` documents it, held compactly: the line and
    column of each token, and per record kind the token each record starts at; a
    field is found by its offset in the schema's order (a list's entries by their
    count).  Immutable, so a copy of a model shares it."""

    def __init__(self, lines, cols, kinds):
        self._line = np.asarray(lines, np.int32)
        self._col = np.asarray(cols, np.int32)
        self._kinds = {k.record: k for k in kinds}

    def __getitem__(self, key):
        record, number, field = key
        kind = self._kinds.get(record)
        row = kind.row(number) if kind is not None else None
        if row is None:
            raise KeyError(key)
        start, end = int(kind.starts[row]), int(kind.starts[row + 1])
        offset = kind.offset(field, end - start)
        if offset is None:
            raise KeyError(key)
        return int(self._line[start + offset]), int(self._col[start + offset])

    def _records(self):
        """(kind, number, start, end) of each record that has its places (of records
        sharing a number, the first)."""
        for kind in self._kinds.values():
            n = len(kind.starts) - 1
            if isinstance(kind.rows, _FirstRows):
                rows = kind.rows.firsts().tolist()
            elif isinstance(kind.rows, dict):
                rows = sorted(kind.rows.values())
            else:
                rows = range(n)
            for row in rows:
                yield kind, row, int(kind.starts[row]), int(kind.starts[row + 1])

    def __iter__(self):
        for kind, row, start, end in self._records():
            number = self._number(kind, row)
            yield kind.record, number, None
            for field in kind.fields(end - start):
                yield kind.record, number, field

    def _number(self, kind, row):
        if isinstance(kind.rows, _FirstRows):
            return int(kind.rows.numbers[row])
        if isinstance(kind.rows, dict):
            return next(n for n, r in kind.rows.items() if r == row)
        return row + 1 if kind.record == "variable mass" else None

    def __len__(self):
        return sum(1 + sum(1 for _ in kind.fields(end - start))
                   for kind, _, start, end in self._records())

    def __bool__(self):
        return bool(self._line.size)

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self


def _leading_comments(block: list) -> tuple:
    """(title, comments) from the comment lines before the first number."""
    texts = []
    for ln in block:
        s = ln.strip()
        texts.append(s[1:].removeprefix(" ").rstrip() if s.startswith(";") else "")
    while texts and (not texts[-1] or texts[-1].startswith(_CHAR_HEADER)):
        texts.pop()
    title = ""
    if texts and texts[0].startswith(_TITLE):
        title = texts.pop(0)[len(_TITLE):].strip()
    return title, "\n".join(texts)


def _first_word(line: str) -> str:
    parts = line.split(None, 1)
    return parts[0] if parts else ""


def _read_code(lines: list, start: int, path) -> CodeSections:
    code, seen = CodeSections(), {}
    current, body, header_line = None, [], 0
    for i in range(start, len(lines)):
        word = _first_word(lines[i]).lower()
        if current is None:
            if word in _HEADERS:
                current, body, header_line = _HEADERS[word], [], i + 1
                if current in seen:
                    raise FileFormatError(f"a second #{current} section (the first is at line "
                                          f"{seen[current]})", path=path, line=i + 1, column=1,
                                          record=f"#{current}")
                seen[current] = i + 1
            elif word and not word.startswith(";"):
                raise FileFormatError(
                    f"'{word}' is outside any code section (a section starts with #uscons, "
                    f"#usload or #drive and ends with #end)", path=path, line=i + 1,
                    column=lines[i].find(word[0]) + 1, record="code part")
        elif word == "#end":
            setattr(code, current, "".join(b + "\n" for b in body))
            current = None
        elif word in _HEADERS:
            raise FileFormatError(f"#{current} (line {header_line}) has no #end before {word}",
                                  path=path, line=i + 1, column=1, record=f"#{current}")
        else:
            body.append(lines[i])
    if current is not None:
        raise FileFormatError(f"#{current} has no #end (the file ends first)", path=path,
                              line=header_line, column=1, record=f"#{current}")
    return code


def _read_text(path: Path) -> str:
    data = path.read_bytes()
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("latin-1")  # old DOS decks; every byte is a character


# -- writing ----------------------------------------------------------------------------------

def write_deck(model: Model, path) -> None:
    """Write ``model`` as a deck, atomically; it reads back to an equal model."""
    _check_writable(model)
    with atomic_open(path, "w") as f:
        f.write("".join(line + "\n" for line in deck_lines(model)))


def format_deck(model: Model) -> str:
    _check_writable(model)
    return "".join(line + "\n" for line in deck_lines(model))


def deck_lines(model: Model) -> Iterator[str]:
    """The deck's lines, one record per line; reals by repr() so they round-trip exactly."""
    c = model.char
    if model.title:
        yield f"; {_TITLE} {' '.join(model.title.split())}"
    if model.comments:
        for text in model.comments.split("\n"):
            yield f"; {text}".rstrip()
    yield HEADERS["characteristic"]
    yield _record_line(c)
    for key, (cls, _) in RECORD_LISTS.items():
        records = getattr(model, key)
        # (the joints' header never says none: a mechanism has joints)
        yield HEADERS[key] + ("" if records or key == "joints" else " -- none")
        yield from _record_lines(cls, records)
    yield HEADERS["estimates"] + ("" if model.estimates else " -- none")
    if model.estimates:
        yield " ".join(repr(float(x)) for x in model.estimates)
    for name in SECTION_NAMES:
        text = model.code.get(name)
        yield f"#{name}"
        if text:
            yield text[:-1] if text.endswith("\n") else text
        yield "#end"


def _record_line(rec) -> str:
    """A record's numbers in SCHEMA order, a list after its count."""
    return _record_lines(type(rec), [rec])[0]


def _record_lines(cls, records) -> list:
    """The lines of ``records`` of ``cls`` (:func:`_record_line` each), formatted a field
    of all the records at a time."""
    columns = []
    for a in cls.ATTRIBUTES:
        values = list(map(attrgetter(a.attr), records))
        if a.kind == INTS:
            columns.append([" ".join([str(len(v)), *map(_as_int, v)]) for v in values])
        elif a.parts:
            columns += [_texts(list(place), a.integral) for place in zip(*values)]
        else:
            columns.append(_texts(values, a.integral))
    return list(map(" ".join, zip(*columns)))


def _texts(values: list, integral: bool) -> list:
    return list(map(_as_int, values)) if integral else list(map(repr, map(float, values)))


def _as_int(v) -> str:
    return str(int(v))  # _check_writable has made sure it is integral


def _is_finite(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _is_integral(v) -> bool:
    return _is_finite(v) and float(v).is_integer()


def _check_writable(model: Model) -> None:
    """A deck is read by count, so counts and records must agree or it will not read back."""
    c = model.char
    have = {count: len(getattr(model, key)) for key, (_, count) in RECORD_LISTS.items()}
    problems = [Problem("characteristic", None, name,
                        f"{name} = {getattr(c, name)} but the model has {n} such record(s); "
                        f"a deck is read by count, so it would not read back")
                for name, n in have.items() if getattr(c, name) != n]
    if len(model.estimates) != c.nco - c.npc:
        problems.append(Problem("estimates", None, None,
                                f"{len(model.estimates)} initial estimate(s) but nco - npc = "
                                f"{c.nco - c.npc}; a deck would not read back"))
    for rec, number, name, v, integral in ([] if _plain_numbers(model) else _fields(model)):
        if integral and not _is_integral(v):
            problems.append(Problem(rec, number, name, f"must be an integer, not {v!r}"))
        elif not integral and not _is_finite(v):
            problems.append(Problem(rec, number, name, f"must be a finite number, not {v!r}"))
    if problems:
        raise ModelError(problems)


def _plain_numbers(model: Model) -> bool:
    """Every number of the deck a Python int in an integral field, an int or finite float in
    a real one: nothing for :func:`_fields` to find (which looks number by number)."""
    records = [(Characteristic, [model.char])] + \
        [(cls, getattr(model, key)) for key, (cls, _) in RECORD_LISTS.items()]
    columns = [(n, list(map(attrgetter(n.attr), recs))) for cls, recs in records
               for n in cls.ATTRIBUTES]
    columns.append((ESTIMATE, model.estimates))
    for n, values in columns:
        if n.parts:   # a tuple of places (N1..N6): each of its length
            if not all(type(v) is tuple and len(v) == len(n.parts) for v in values):
                return False
        if n.kind == INTS and not all(type(v) is list for v in values):
            return False
        if n.parts or n.kind == INTS:
            values = [x for v in values for x in v]
        if n.integral:
            if not all(type(v) is int for v in values):
                return False
        elif not {type(v) for v in values} <= {float, int}:
            return False
        else:
            try:
                if not np.all(np.isfinite(np.asarray(values, np.float64))):
                    return False
            except OverflowError:     # an int beyond a float
                return False
    return True


def _fields(model: Model):
    """(record, number, field, value, integral?) for every number a deck would hold; the
    number is the record's position."""
    c = model.char
    for n in Characteristic.SCHEMA:
        yield Characteristic.RECORD, None, n.name, n.get(c), n.integral
    for key, (cls, _) in RECORD_LISTS.items():
        for i, rec in enumerate(getattr(model, key), 1):
            for n in cls.SCHEMA:
                if n.kind == INTS:
                    for j, v in enumerate(n.get(rec), 1):
                        yield cls.RECORD, i, f"{_ENTRY[n.name]}{j}", v, True
                else:
                    yield cls.RECORD, i, n.name, n.get(rec), n.integral
    for j, v in enumerate(model.estimates, 1):
        yield "estimates", None, f"{ESTIMATE.name}{j}", v, False
