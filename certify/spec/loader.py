"""Read a spec file into a validated `Spec`: every table, key, type and range checked.

Nothing in a spec is executed: TOML is parsed by tomllib, expressions stay strings here
and are parsed by certify.expr.parser when the System is built.
"""

from __future__ import annotations

import difflib
import hashlib
import re
import tomllib
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

from certify.expr.parser import BUILTINS, RESERVED
from certify.spec.errors import SpecError, locate
from certify.spec.files import InputFileError, read_input
from certify.spec.schema import (
    FREE_TABLES,
    NAME,
    REQUIRED_TABLES,
    SPHERE_WORLD_KEYS,
    SYSTEM_NAME,
    TABLES,
    ExactFloat,
    FieldError,
    exact,
    kind,
    number,
)

MAX_SPEC_BYTES = 1_000_000


@dataclass(frozen=True)
class Disk:
    center: tuple[Fraction, ...]
    radius: Fraction


@dataclass(frozen=True)
class SphereWorld:
    """The plane sphere world: workspace disk, obstacle disks, robot radius (dilation)."""

    workspace: Disk
    disks: tuple[Disk, ...]
    robot_radius: Fraction


@dataclass(frozen=True)
class Spec:
    """A validated spec: `values[table][key]` normalised, defaults filled in."""

    path: str
    text: str
    sha256: str
    values: dict[str, dict[str, Any]]
    constants: dict[str, Fraction]
    functions: dict[str, str]
    sphere_world: SphereWorld | None = None
    present: frozenset = field(default_factory=frozenset)

    def __getitem__(self, table: str) -> dict[str, Any]:
        return self.values[table]

    def error(self, table: str, key: str | None, message: str, value=None) -> SpecError:
        shown = f"[{table}] {key}" if key else f"[{table}]"
        return SpecError(self.path, shown, message, value, locate(self.text, table, key.split("[")[0] if key else None))


def _suggest(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def load_spec(path: str | Path) -> Spec:
    """Load and validate; raise SpecError (one clear message) on anything off-contract."""
    shown = str(path)
    p = Path(path)
    try:
        data = read_input(p, MAX_SPEC_BYTES)
    except FileNotFoundError:
        raise SpecError(shown, "", "no such file") from None
    except InputFileError as exc:
        raise SpecError(shown, "", exc.strerror if not exc.errno else f"cannot read: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise SpecError(shown, "", f"file is not UTF-8 text (byte {data[exc.start]:#04x} at offset {exc.start})",
                        line=line) from None
    try:
        raw = tomllib.loads(text, parse_float=ExactFloat)  # floats keep their decimal text: read exactly, as the kernel
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"line (\d+)", msg)
        line = int(m.group(1)) if m else None
        twice = _given_twice(text, line) if msg.startswith("Cannot overwrite a value") else ""
        raise SpecError(shown, "", f"not valid TOML: {msg}{twice}", line=line) from None
    except ValueError as exc:  # ExactFloat: a number longer than 400 characters or with an exponent beyond 400
        raise SpecError(shown, "", f"not valid TOML for a spec: {exc}") from None
    except RecursionError:
        # tomllib recurses once per nested array or inline table
        raise SpecError(shown, "", "not valid TOML for a spec: values nest too deeply") from None
    if _depth(raw) > MAX_DEPTH:  # dotted keys a.b.c... nest tables without recursion in tomllib
        raise SpecError(shown, "", f"not valid TOML for a spec: tables or values nest more than {MAX_DEPTH} deep")
    return _validate(shown, text, hashlib.sha256(data).hexdigest(), raw)


MAX_DEPTH = 32  # the spec format nests at most four tables and two arrays deep


def _given_twice(text: str, line: int | None) -> str:
    """": [table] key is given twice" for tomllib's "Cannot overwrite a value" at `line` (1-based): the key written
    on that line, under the last table header above it; "" where the line holds no plain `key =`."""
    lines = text.split("\n")
    if line is None or not 1 <= line <= len(lines):
        return ""
    key = re.match(r"\s*([A-Za-z0-9_.-]+)\s*=", lines[line - 1])
    if key is None:
        return ""
    header = next((h.group(1).strip() for h in (re.match(r"\s*\[([^\[\]]+)\]", x) for x in reversed(lines[:line - 1]))
                   if h), None)
    return f": {f'[{header}] ' if header else ''}{key.group(1)} is given twice"


def _depth(value, limit: int = MAX_DEPTH + 1) -> int:
    """How deep tables and arrays nest in value (counted up to limit, iteratively: no recursion)."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, level = stack.pop()
        if isinstance(item, (dict, list)):
            level += 1
            deepest = max(deepest, level)
            if level < limit:
                stack.extend((v, level) for v in (item.values() if isinstance(item, dict) else item))
    return deepest


def _quoted_header_line(text: str, name: str) -> int | None:
    """The line of the first table header that spells `name` in quotes (["plans.drive"] or ['plans.drive'])."""
    for at, line in enumerate(text.splitlines(), 1):
        if line.lstrip().startswith("[") and (f'"{name}"' in line or f"'{name}'" in line):
            return at
    return None


def _validate(path: str, text: str, sha: str, raw: dict) -> Spec:
    def err(table, key, message, value=None):
        shown = f"[{table}] {key}" if key else f"[{table}]"
        return SpecError(path, shown, message, value, locate(text, table, re.split(r"[\[.]", key)[0] if key else None))

    known = set(TABLES) | set(FREE_TABLES) | {"body.sphere_world"}
    flat: dict[str, Any] = {}
    for name, value in raw.items():
        if "." in name:  # ["plans.drive"]: one top-level table named with a dot, not [plans] drive
            raise SpecError(path, f'["{name}"]', "a quoted table name with a dot is one table, not a sub-table: "
                            f"write [{name}] without quotes", line=_quoted_header_line(text, name))
        if name in ("plans", "body") and isinstance(value, dict):
            for sub in ("drive",) if name == "plans" else ("sphere_world",):
                if sub in value and isinstance(value[sub], dict):
                    flat[f"{name}.{sub}"] = value[sub]
            flat[name] = {k: v for k, v in value.items()
                          if not (k in ("drive", "sphere_world") and isinstance(v, dict))}
        else:
            flat[name] = value
    for name, value in flat.items():
        if name not in known:
            raise SpecError(path, f"[{name}]", f"unknown table{_suggest(name, sorted(known))}",
                            line=locate(text, name, None))
        if not isinstance(value, dict):
            raise err(name, None, f"must be a table, got {kind(value)}")
    for name in REQUIRED_TABLES:
        if name not in flat:
            raise SpecError(path, f"[{name}]", "missing required table")

    values: dict[str, dict[str, Any]] = {}
    for table, fields in TABLES.items():
        given = flat.get(table, {})
        out: dict[str, Any] = {}
        for key, value in given.items():
            if key not in fields:
                raise err(table, key, f"unknown key{_suggest(key, fields)}", value)
            try:
                out[key] = fields[key].check(value)
            except FieldError as exc:
                raise err(table, key, str(exc), value) from None
        for key, f in fields.items():
            if key not in out:
                if f.required:
                    raise err(table, key, "missing required key")
                out[key] = f.default
        values[table] = out

    sysname = values["system"]["name"]
    if not SYSTEM_NAME.match(sysname) or len(sysname) > 64:
        raise err("system", "name", "must match [a-z0-9_-]+ (at most 64 characters)", sysname)

    steer, body = values["steering"], values["body"]
    inputs = {"u0", "u1"} | set(steering_input_names(len(steer["coords"])))
    taken = set(steer["coords"]) | set(body["coords"]) | inputs
    if set(steer["coords"]) & set(body["coords"]):
        raise err("body", "coords", "steering and body coordinates must have distinct names", list(body["coords"]))
    for coords, table in ((steer["coords"], "steering"), (body["coords"], "body")):
        for c in coords:
            if c in (RESERVED - {"x"}) or c in inputs:
                raise err(table, "coords", f"{c!r} is a reserved name", list(coords))
    if steer["space"] == "interval":
        if steer["bounds"] is None:
            raise err("steering", "bounds", "an interval steering space needs bounds = [[lo, hi], ...]")
        if len(steer["bounds"]) != len(steer["coords"]):
            raise err("steering", "bounds", f"needs one [lo, hi] per steering coordinate ({len(steer['coords'])}), "
                      f"got {len(steer['bounds'])}", [[float(lo), float(hi)] for lo, hi in steer["bounds"]])
    elif steer["bounds"] is not None:
        raise err("steering", "bounds", "bounds apply to an interval steering space only")
    if body["bounds"] is not None:
        if body["space"] != "plane":
            raise err("body", "bounds", "bounds apply to a plane body space only")
        if len(body["bounds"]) != len(body["coords"]):
            raise err("body", "bounds", f"needs one [lo, hi] per body coordinate ({len(body['coords'])}), "
                      f"got {len(body['bounds'])}", [[float(lo), float(hi)] for lo, hi in body["bounds"]])

    constants = _free_table(flat.get("constants", {}), "constants", taken, err)
    functions = _free_table(flat.get("functions", {}), "functions", taken | set(constants), err)
    for name, value in functions.items():
        if not isinstance(value, str):
            raise err("functions", name, "must be an expression string in x", value)

    nb, ns = len(body["coords"]), len(steer["coords"])
    if len(values["dynamics"]["c"]) != nb:
        raise err("dynamics", "c", f"needs one entry per body coordinate ({nb}), got {len(values['dynamics']['c'])}")
    if len(values["task"]["destination"]) != nb:
        raise err("task", "destination", f"needs {nb} numbers (one per body coordinate)",
                  [float(q) for q in values["task"]["destination"]])
    if body["bounds"] is not None and len(body["bounds"]) == nb and not all(
            lo < x < hi for x, (lo, hi) in zip(values["task"]["destination"], body["bounds"])):
        raise err("task", "destination", "must lie strictly inside [body] bounds (B is the free space inside the "
                  "box)", [float(q) for q in values["task"]["destination"]])
    if len(values["task"]["nest"]) != ns:
        raise err("task", "nest", f"needs {ns} number{'s' if ns > 1 else ''} (one per steering coordinate)",
                  [float(q) for q in values["task"]["nest"]])
    _check_per_steering(values, ns, err)
    auto = values["automaton"]
    if auto["align_leave"] >= auto["align_enter"]:
        raise err("automaton", "align_leave", f"must be < align_enter = {float(auto['align_enter'])} "
                  "(hysteresis; a single threshold chatters)", float(auto["align_leave"]))

    sphere = None
    if "body.sphere_world" in flat:
        sphere = _sphere_world(flat["body.sphere_world"], body, err)
        if body["obstacles"] is not None:
            raise err("body", "obstacles", "give either obstacles or [body.sphere_world], not both")
        if body["bounds"] is not None:
            raise err("body", "bounds", "a sphere world has its own box (the workspace): give either bounds or "
                      "[body.sphere_world], not both", [[float(lo), float(hi)] for lo, hi in body["bounds"]])
    elif body["obstacles"] is None:
        raise err("body", "obstacles", "missing: give obstacles or a [body.sphere_world] table")
    elif not body["obstacles"]:
        raise err("body", "obstacles", "needs at least one entry")
    if sphere is not None:
        # a ball in R^n with M disjoint ball-shaped holes: chi = 1 + (-1)^(n-1) M (1 - M in the plane); that free
        # space is connected for n >= 2, while in R^1 it is M + 1 intervals and the component of d is one (chi 1)
        computed = 1 + (-1) ** (len(body["coords"]) - 1) * len(sphere.disks)
        if len(body["coords"]) == 1 and body.get("component") == "destination":
            computed = 1
        declared = values["navigation"]["euler_characteristic"]
        if declared is not None and declared != computed:
            raise err("navigation", "euler_characteristic", f"differs from chi(B) = {computed} of the sphere world "
                      f"({len(body['coords'])}-dimensional, {len(sphere.disks)} holes); drop the key or fix it",
                      declared)
        values["navigation"]["euler_characteristic"] = computed

    return Spec(path=path, text=text, sha256=sha, values=values, constants=constants, functions=functions,
                sphere_world=sphere, present=frozenset(flat))


def steering_input_names(ns: int) -> tuple[str, ...]:
    """The names of the steering inputs in `[dynamics] delta`: `u1` when dim S = 1, else u1_1, ..., u1_m
    (the i-th one drives the i-th steering coordinate, s_i' = u1_i)."""
    return ("u1",) if ns == 1 else tuple(f"u1_{i + 1}" for i in range(ns))


def _check_per_steering(values: dict, ns: int, err) -> None:
    """The keys with one entry per steering coordinate: [inputs] u1, [plans.drive] u1, [contact] branches."""
    plural = f"one per steering coordinate ({ns})"

    def shown(value):
        return [shown(v) for v in value] if isinstance(value, tuple) else float(value) if isinstance(value, Fraction) else value

    u1 = values["inputs"]["u1"]
    if isinstance(u1[0], tuple) and len(u1) != ns:
        raise err("inputs", "u1", f"needs one [lo, hi] per steering coordinate ({ns}), got {len(u1)}", shown(u1))
    if not isinstance(u1[0], tuple) and ns > 1:
        raise err("inputs", "u1", f"needs [[lo, hi], ...], one interval per steering coordinate ({ns})", shown(u1))
    drive = values["plans.drive"]["u1"]
    if isinstance(drive, tuple) and len(drive) != ns:
        raise err("plans.drive", "u1", f"needs {ns} expressions, {plural}, got {len(drive)}", list(drive))
    if isinstance(drive, str) and ns > 1:
        raise err("plans.drive", "u1", f"needs a list of expressions, {plural}", drive)
    branches = values["contact"]["branches"]
    if branches:
        for i, z in enumerate(branches):
            if isinstance(z, tuple) and len(z) != ns:
                raise err("contact", "branches", f"branches[{i}] needs {ns} expressions, {plural}, got {len(z)}", list(z))
            if isinstance(z, str) and ns > 1:
                raise err("contact", "branches", f"branches[{i}] needs a list of expressions, {plural}", z)


def _free_table(table: dict, name: str, taken: set, err) -> dict:
    out = {}
    for key, value in table.items():
        if not NAME.match(key):
            raise err(name, key, "is not a valid name", value)
        if key in RESERVED or key in BUILTINS or key in taken:
            raise err(name, key, f"{key!r} is reserved or already a coordinate/input/constant name", value)
        if name == "constants":
            try:
                out[key] = exact(value)
            except FieldError as exc:
                raise err(name, key, str(exc), value) from None
        else:
            out[key] = value
    return out


def _sphere_world(table: dict, body: dict, err) -> SphereWorld:
    t = "body.sphere_world"
    for key in table:
        if key not in SPHERE_WORLD_KEYS:
            raise err(t, key, f"unknown key{_suggest(key, SPHERE_WORLD_KEYS)}", table[key])
    if body["space"] != "plane":
        raise err("body", "space", "a sphere world needs space = \"plane\"", body["space"])
    n = len(body["coords"])

    def disk(value, key) -> Disk:
        if not isinstance(value, dict) or set(value) != {"center", "radius"}:
            raise err(t, key, "expected { center = [..], radius = r }", value)
        center = value["center"]
        if not isinstance(center, list) or len(center) != n:
            raise err(t, f"{key}.center", f"needs {n} numbers, one per body coordinate", center)
        try:
            center = tuple(exact(v) for v in center)
        except FieldError as exc:
            raise err(t, f"{key}.center", str(exc), value["center"]) from None
        try:
            radius = number(0, lo_open=True)(value["radius"])
        except FieldError as exc:
            raise err(t, f"{key}.radius", str(exc), value["radius"]) from None
        return Disk(center, radius)

    if "workspace" not in table:
        raise err(t, "workspace", "missing required key")
    ws = disk(table["workspace"], "workspace")
    disks_raw = table.get("disks", [])
    if not isinstance(disks_raw, list) or len(disks_raw) > 32:
        raise err(t, "disks", "expected a list of at most 32 { center, radius } tables")
    disks = tuple(disk(d, f"disks[{i}]") for i, d in enumerate(disks_raw))
    try:
        rho = number(0)(table.get("robot_radius", 0))
    except FieldError as exc:
        raise err(t, "robot_radius", str(exc), table.get("robot_radius")) from None
    if rho >= ws.radius:
        raise err(t, "robot_radius", f"must be smaller than the workspace radius {float(ws.radius)}", float(rho))

    def dist2(a, b):
        return sum((x - y) ** 2 for x, y in zip(a, b))

    for i, d in enumerate(disks):
        # the dilated disk must stay strictly inside the shrunk workspace
        if dist2(d.center, ws.center) >= (ws.radius - d.radius - 2 * rho) ** 2 or d.radius + 2 * rho >= ws.radius:
            raise err(t, f"disks[{i}]", "leaves the workspace (after dilation by robot_radius)",
                      {"center": [float(c) for c in d.center], "radius": float(d.radius)})
        for j in range(i):
            e = disks[j]
            if dist2(d.center, e.center) <= (d.radius + e.radius + 2 * rho) ** 2:
                raise err(t, f"disks[{i}]", f"overlaps disks[{j}] (after dilation by robot_radius)",
                          {"center": [float(c) for c in d.center], "radius": float(d.radius)})
    return SphereWorld(ws, disks, rho)
