"""A parameter grid over spec keys, and the spec files it generates.

A grid axis is a spec key written as a path, `table.key`, `table.sub.key`, with `[i]` for
a list entry (`navigation.k`, `constants.rho`, `body.sphere_world.disks[1].radius`), and
its values are TOML values (`2,4,8`, `0.4, 0.5`, `[1.0, 0.0], [2.0, 0.0]`): they are read
by tomllib, never evaluated.  The grid is the product of its axes, in the order given, the
last axis varying fastest.  Each grid point of each base spec is a variant: the base spec
read by tomllib, the axis values set, `[system] name` set to `<name>-<i>`, and written by
`certify.spec.writer.to_toml` as a file inside the project, so every certificate of the
sweep names a spec file that the kernel reads.  A key that the base spec does not have,
the wrong kind of value, or a variant the loader refuses is a `GridError` naming the axis.
"""

from __future__ import annotations

import itertools
import re
import tomllib
from dataclasses import dataclass

from certify.spec.files import read_input

_SEGMENT = re.compile(r"([A-Za-z0-9_-]+)((?:\[\d+\])*)")
_INDEX = re.compile(r"\[(\d+)\]")
MAX_POINTS = 10_000
MAX_GRID_BYTES = 1_000_000  # a --grid-file is read only when it is a regular file of at most this size


class GridError(ValueError):
    """A bad grid axis: the message names the option (or file), the key and the value."""


@dataclass(frozen=True)
class Axis:
    key: str                        # as written: body.sphere_world.disks[1].radius
    path: tuple[str | int, ...]     # ("body", "sphere_world", "disks", 1, "radius")
    values: tuple                   # TOML values
    source: str                     # "--grid navigation.k=2,4" or "grid.toml: [grid] navigation.k"


@dataclass(frozen=True)
class Variant:
    name: str                       # the variant's [system] name
    base: str                       # the base spec's path
    params: tuple[tuple[str, object], ...]
    text: str                       # the generated spec text


def parse_path(key: str, source: str) -> tuple[str | int, ...]:
    """`a.b[2].c` as ("a", "b", 2, "c"); anything else is a GridError."""
    path: list[str | int] = []
    for part in key.split("."):
        m = _SEGMENT.fullmatch(part)
        if not m:
            raise GridError(f"{source}: {key!r} is not a spec key (write table.key, table.sub.key or list[i].key)")
        path.append(m.group(1))
        path.extend(int(i) for i in _INDEX.findall(m.group(2)))
    if len(path) < 2 or not isinstance(path[0], str):
        raise GridError(f"{source}: {key!r} is not a spec key (write table.key, e.g. navigation.k)")
    if path[:2] == ["system", "name"]:
        raise GridError(f"{source}: [system] name cannot be swept (each variant is named <name>-<i>)")
    return tuple(path)


def parse_values(text: str, source: str) -> tuple:
    """Comma-separated TOML values: `2,4,8`; `[1.0, 0.0], [2.0, 0.0]` (two lists)."""
    try:
        values = tomllib.loads(f"v = [{text}]")["v"]
    except tomllib.TOMLDecodeError as exc:
        raise GridError(f"{source}: {text!r} is not a comma-separated list of TOML values ({exc})") from None
    if not values:
        raise GridError(f"{source}: no values")
    return tuple(values)


def axis_from_option(option: str) -> Axis:
    """One `--grid KEY=V1,V2,...` option."""
    source = f"--grid {option}"
    key, eq, text = option.partition("=")
    if not eq:
        raise GridError(f"{source}: expected KEY=V1,V2,... (e.g. navigation.k=2,4,8)")
    key = key.strip()
    return Axis(key, parse_path(key, source), parse_values(text, source), source)


def axes_from_file(path: str) -> list[Axis]:
    """The `[grid]` table of a TOML file: `"navigation.k" = [2, 4, 8]`, one key per axis."""
    try:
        data = tomllib.loads(read_input(path, MAX_GRID_BYTES).decode("utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise GridError(f"--grid-file {path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise GridError(f"--grid-file {path}: not TOML ({exc})") from None
    grid = data.get("grid")
    if not isinstance(grid, dict) or set(data) != {"grid"}:
        raise GridError(f"--grid-file {path}: expected one table [grid] of \"key\" = [values] (found "
                        f"{', '.join(map(repr, data)) or 'nothing'})")
    axes = []
    for key, values in grid.items():
        source = f"--grid-file {path}: [grid] {key!r}"
        if not isinstance(values, list) or not values:
            shown = "a table" if isinstance(values, dict) else repr(values)[:80]  # a dotted key nests tables
            raise GridError(f"{source}: must be a non-empty list of values, got {shown} (quote a dotted key: "
                            '"navigation.k" = [...])')
        axes.append(Axis(key, parse_path(key, source), tuple(values), source))
    return axes


def check_axes(axes: list[Axis]) -> None:
    seen: dict[tuple, str] = {}
    points = 1
    for axis in axes:
        if axis.path in seen:
            raise GridError(f"{axis.source}: {axis.key} is already an axis ({seen[axis.path]})")
        seen[axis.path] = axis.source
        points *= len(axis.values)
    if points > MAX_POINTS:
        raise GridError(f"the grid has {points} points, more than {MAX_POINTS}")


def _kind(value) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a table"
    return type(value).__name__


def set_value(data: dict, axis: Axis, value, spec: str) -> None:
    """Set `axis` to `value` in the spec's tables; the key must exist (except a new key of an existing table)."""
    node = data
    for i, step in enumerate(axis.path):
        last = i == len(axis.path) - 1
        where = f"{axis.source}: {spec} has no {'.'.join(map(str, axis.path[:i + 1]))}"
        if isinstance(step, int):
            if not isinstance(node, list) or step >= len(node):
                size = f" (a list of {len(node)})" if isinstance(node, list) else ""
                raise GridError(f"{where}{size}")
        elif not isinstance(node, dict) or (step not in node and not (last and i >= 1)):
            raise GridError(where)
        if last:
            old = node[step] if isinstance(step, int) or step in node else None
            if old is not None and _kind(old) != _kind(value):
                raise GridError(f"{axis.source}: {axis.key} is {_kind(old)} in {spec}, got {value!r} ({_kind(value)})")
            node[step] = value  # type: ignore[index]
        else:
            node = node[step]  # type: ignore[index]


def variants(base: str, text: str, axes: list[Axis]) -> list[Variant]:
    """Every grid point of one base spec, as spec text (not yet validated by the loader)."""
    from certify.spec.writer import TomlValueError, to_toml

    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise GridError(f"{base}: not TOML ({exc})") from None
    name = data.get("system", {}).get("name") if isinstance(data.get("system"), dict) else None
    if not isinstance(name, str):
        raise GridError(f"{base}: [system] name is missing")
    out = []
    points = list(itertools.product(*(a.values for a in axes)))
    width = len(str(len(points) - 1))
    for i, point in enumerate(points):
        copy = tomllib.loads(text)
        for axis, value in zip(axes, point):
            set_value(copy, axis, value, base)
        suffix = f"-{i:0{width}d}"
        vname = name[:64 - len(suffix)] + suffix
        copy["system"]["name"] = vname
        params = tuple((a.key, v) for a, v in zip(axes, point))
        try:
            body = to_toml(copy)
        except TomlValueError as exc:
            raise GridError(f"{base}: {exc}") from None
        header = f"# generated by certify sweep from {base}: " + ", ".join(f"{k} = {v!r}" for k, v in params) + "\n"
        out.append(Variant(vname, base, params, header.replace("\r", " ") + body))
    return out
