"""Canonical TOML text of a spec given as a Python dict, read back by tomllib to the same dict.

The text is what the kernel hashes and re-reads for a spec built in code, so each value is
written exactly: a float as its shortest round-trip decimal (`repr`, the text the loader
and the kernel both read as an exact rational), an int in full, a string with TOML's
escapes.  Tables are written in the order given, each table's plain keys before its
sub-tables; `tomllib.loads(to_toml(d)) == d` for every dict of TOML values (str, int,
float, bool, date and time, list, dict; a tuple is written as a list).  Anything TOML cannot hold
(None, a Fraction, an array object, a non-string key) is a `TomlValueError` naming the key.
"""

from __future__ import annotations

import datetime
import math
import numbers
import re
from collections.abc import Mapping

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+\Z")
_ESCAPES = {"\\": "\\\\", '"': '\\"', "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


class TomlValueError(ValueError):
    """A value TOML cannot hold: `path` is the chain of keys and list indexes that leads to it."""

    def __init__(self, path: tuple, message: str, value=None):
        self.path = path
        self.message = message
        self.value = value
        super().__init__(f"{key_path(path)}: {message}")


def key_path(path: tuple) -> str:
    """The loader's way to name a place: `[table.sub] key[i].inner` (table names are the leading dict keys)."""
    if not path:
        return ""
    table = [str(path[0])]
    rest = list(path[1:])
    if len(rest) >= 2 and isinstance(rest[0], str) and isinstance(rest[1], str):
        table.append(rest.pop(0))
    key = ""
    for part in rest:
        key += f"[{part}]" if isinstance(part, int) else (f".{part}" if key else str(part))
    return f"[{'.'.join(table)}]" + (f" {key}" if key else "")


def to_toml(data: Mapping) -> str:
    """The canonical TOML document of `data` (a mapping of tables), one trailing newline.

    Values nested past the interpreter's recursion limit raise RecursionError, as tomllib does.
    """
    lines = _document(data)
    return "\n".join(lines).strip("\n") + "\n"


def _document(data: Mapping) -> list[str]:
    _check_keys(data, ())
    lines = [f"{_key(k)} = {_value(v, (k,))}" for k, v in data.items() if not isinstance(v, Mapping)]
    for k, v in data.items():
        if isinstance(v, Mapping):
            lines += _table((k,), v)
    return lines


def _table(path: tuple, table: Mapping) -> list[str]:
    _check_keys(table, path)
    lines = ["", "[" + ".".join(_key(p) for p in path) + "]"]
    # a spec's tables nest one level ([body.sphere_world], [plans.drive]); dicts below that are inline tables
    sub = len(path) < 2
    lines += [f"{_key(k)} = {_value(v, path + (k,))}" for k, v in table.items()
              if not (sub and isinstance(v, Mapping))]
    for k, v in table.items():
        if sub and isinstance(v, Mapping):
            lines += _table(path + (k,), v)
    return lines


def _check_keys(table: Mapping, path: tuple) -> None:
    for k in table:
        if not isinstance(k, str):
            raise TomlValueError(path + (repr(k),), f"keys must be strings, got {type(k).__name__}", k)
        _string(k, path + (k,))


def _key(k: str) -> str:
    return k if _BARE_KEY.match(k) else _string(k, ())


def _string(text: str, path: tuple) -> str:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        raise TomlValueError(path, "is not valid Unicode text (a lone surrogate)", text) from None
    out = []
    for ch in text:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04X}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _float(value: float) -> str:
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    text = getattr(value, "text", None)  # an ExactFloat (read by the loader) keeps the decimal it was written as
    if text is not None:
        return text
    return float.__repr__(value)  # shortest round-trip decimal; always has a '.' or an exponent


def _value(value, path: tuple) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return _string(value, path)
    if isinstance(value, int):
        return int.__repr__(value)
    if isinstance(value, float):
        return _float(value)
    if isinstance(value, numbers.Integral):
        return int.__repr__(int(value))  # numpy's integers are Integral without being int
    if isinstance(value, (datetime.date, datetime.time)) and not (
            isinstance(value, datetime.time) and value.tzinfo is not None):
        return value.isoformat()  # TOML's dates and times are RFC 3339, as isoformat writes them
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v, path + (i,)) for i, v in enumerate(value)) + "]"
    if isinstance(value, Mapping):
        _check_keys(value, path)
        return "{" + ", ".join(f"{_key(k)} = {_value(v, path + (k,))}" for k, v in value.items()) + "}"
    if value is None:
        raise TomlValueError(path, "TOML has no null value: leave the key out to get its default", value)
    kind = type(value).__name__
    hint = " (a number must be an int or a float)" if isinstance(value, numbers.Number) else \
        " (use .tolist() for an array)" if hasattr(value, "tolist") else ""
    raise TomlValueError(path, f"a {kind} cannot be written as TOML: expected str, int, float, bool, list or "
                         f"dict{hint}", value)
