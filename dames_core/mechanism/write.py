"""A mechanism description's plain data written as a TOML mechanism file
(docs/mechanism.md, "Writing a mechanism file from a program").

``tomllib`` reads TOML but the standard library writes none, so :func:`to_toml` writes
the value kinds a description holds: tables (``[points]``, ``[links.crank]``), arrays of
tables (``[[drivers]]``), numbers, strings, booleans and arrays; a table inside an
array is written inline (``{ a = 1 }``).  The contract is the round trip
``parse_toml(to_toml(d))[0] == d``: floats by ``repr`` (the shortest text that reads
back as the same double), strings escaped, and at every level the plain keys before
the sub-tables (TOML reads a key after a ``[header]`` as that table's).
"""
from __future__ import annotations

import math
import re

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")
#: the keys a mechanism file writes first at the top level, in the order docs/mechanism.md
#: shows them (the rest follow in the data's order)
_FIRST = ("title", "units", "gravity", "pyslvs", "analysis", "points", "ground", "links",
          "sliders", "drivers", "springs", "loads")


class TomlWriteError(ValueError):
    """A value TOML cannot hold (None, an object), with the key path where it is."""


def to_toml(data: dict) -> str:
    """The TOML text of a mechanism description's plain data (as :func:`parse_toml`
    returns it, or a project's ``mechanism`` object)."""
    if not isinstance(data, dict):
        raise TomlWriteError(f"a mechanism description is a table (dict), got "
                             f"{type(data).__name__}")
    order = [k for k in _FIRST if k in data] + [k for k in data if k not in _FIRST]
    out: list[str] = []
    _table({k: data[k] for k in order}, (), out)
    return "\n".join(out).lstrip("\n") + "\n"


def _is_table_array(v) -> bool:
    return isinstance(v, (list, tuple)) and bool(v) and all(isinstance(x, dict) for x in v)


def _table(d: dict, path: tuple, out: list) -> None:
    """The body of table ``path``: its plain keys, then its sub-tables and arrays of
    tables, each under its header."""
    for k, v in d.items():
        if not isinstance(v, dict) and not _is_table_array(v):
            out.append(f"{_key(k)} = {_value(v, path + (k,))}")
    for k, v in d.items():
        here = path + (k,)
        if isinstance(v, dict):
            plain = [x for x in v.values() if not isinstance(x, dict) and not _is_table_array(x)]
            # a header only where it holds keys (or the table is empty): [links.crank]
            # needs no [links] before it
            if plain or not v:
                out.append("")
                out.append(f"[{_dotted(here)}]")
            _table(v, here, out)
        elif _is_table_array(v):
            for item in v:
                out.append("")
                out.append(f"[[{_dotted(here)}]]")
                _table(item, here, out)


def _dotted(path: tuple) -> str:
    return ".".join(_key(str(p)) for p in path)


def _key(k) -> str:
    if not isinstance(k, str):
        raise TomlWriteError(f"a key must be a string, got {k!r}")
    return k if _BARE.match(k) else _string(k)


def _value(v, path: tuple) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v, multiline="\n" in v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, path + (i,)) for i, x in enumerate(v)) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x, path + (k,))}"
                                for k, x in v.items()) + " }" if v else "{}"
    where = ".".join(str(p) for p in path) or "the top level"
    raise TomlWriteError(f"{where}: TOML cannot hold {type(v).__name__} {v!r}")


_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\f": "\\f", "\r": "\\r"}


def _string(s: str, multiline: bool = False) -> str:
    """A basic string; with newlines, a multi-line basic string (the newline after the
    opening quotes is not part of the value), as a pyslvs expression is written."""
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ch == "\n":
            out.append("\n" if multiline else "\\n")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    body = "".join(out)
    return f'"""\n{body}"""' if multiline else f'"{body}"'
