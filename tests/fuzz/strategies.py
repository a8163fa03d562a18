"""Hypothesis strategies for the error contract: mutants of the shipped specs and of shipped certificates.

A spec mutant starts from a paper spec (parsed with tomllib) and changes one thing: a
deleted key or table, a value of another type, a non-finite or huge number, unicode, an
injection payload or a grammar-generated expression in an expression key, an unknown
key; or it damages the TOML text itself (truncation, a stray byte, a duplicated line,
deep nesting).  A certificate mutant changes one node of a certificate's JSON tree.
Every mutant carries a one-line description, printed on failure, that replays it.
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
from pathlib import Path

from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
SPECS = {name: ROOT / "systems" / f"{name}.toml" for name in ("unicycle", "beads", "torus_interior_maximum")}
BASES = {name: tomllib.loads(path.read_text()) for name, path in SPECS.items()}
CANARY = "CERTIFY_FUZZ_CANARY"

# expression keys per table, and the names each may use
EXPRESSION_KEYS = {("dynamics", "c"), ("dynamics", "delta"), ("body", "obstacles"), ("navigation", "gamma"),
                   ("contact", "branches"), ("plans.drive", "u0"), ("plans.drive", "u1")}

PAYLOADS = [
    f"__import__('os').system('touch {CANARY}')", f"open('{CANARY}', 'w')", "exec('1')", "eval('1')",
    "().__class__.__bases__[0].__subclasses__()", "lambda: 0", "x if 1 else 0", "[x for x in ()]", "u0.real",
    "u0[0]", "'text'", '"text"', "1 @ 2", "u0; import os", f"$(touch {CANARY})", f"`touch {CANARY}`", "${HOME}",
    "%(x)s", "{0.__class__}", "u0\x00", "\u202eu0", "u0 # comment", "sin(" * 200 + "u0" + ")" * 200,
    "1" * 5000, "9" * 61, "1e301", "1e-301", "0^0", "0^-1", "(-1)^(1/2)", "log(-1)", "sqrt(-2)", "1/0",
    "u0/(u0-u0)", "tan(pi/2)", "atan2(0, 0)", "bump(1 - 1e-300)", "exp(exp(exp(10)))", "cos(1e300)",
    "0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05^0.05",
    "cos(cos(exp(1e300)))", "DIST(exp(1e300))", "u0 + 0*(((sqrt(cos(atan2(1e300, -1e100))))^(-1))^(-100))",
    "u0 + 0*((1e-300)^(bump(atan2(tan(3)^(-100), 1e-30))))", "u0 + 0*(bump(tan(abs(exp(pi^100)))))",
    "(log(t1 + 1/2))^(1/3)", "x^x^x^x", "u0^(1/3)", "abs(u0)^100^100", "DIST(DIST(DIST(DIST(u0))))",
    "bump(bump(bump(bump(bump(u0)))))", "u0**-1", "u0 ** ** 2", "", "   ", "()", "u0,", "sin()", "atan2(u0)",
]

_leaf = st.sampled_from(["0", "1", "2", "0.05", "3", "1e300", "1e-300", "pi", "1e-30", "100", "u0", "u1", "s",
                         "x", "y", "t1", "t2", "r", "rho", "eps", "v"])
_unary = st.sampled_from(["sin", "cos", "tan", "exp", "log", "sqrt", "abs", "bump", "DIST", "xi", "-"])


def _extend(inner):
    return st.one_of(
        st.tuples(_unary, inner).map(lambda t: f"-({t[1]})" if t[0] == "-" else f"{t[0]}({t[1]})"),
        st.tuples(inner, st.sampled_from(["+", "-", "*", "/", "^", "**"]), inner).map(lambda t: f"({t[0]}){t[1]}({t[2]})"),
        st.tuples(inner, inner).map(lambda t: f"atan2({t[0]}, {t[1]})"),
    )


expressions = st.recursive(_leaf, _extend, max_leaves=10)

_numbers = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, 0.0, -0.0, 10**30, -(10**30), 2**63,
                     -1, 0, 1, 1e-300, 3.141592653589793]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**40), max_value=10**40),
)
_strings = st.one_of(st.sampled_from(PAYLOADS), st.text(max_size=40), expressions)
scalars = st.one_of(_numbers, _strings, st.booleans())
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                       st.dictionaries(st.sampled_from(["a", "center", "radius", "x"]),
                                                                       inner, max_size=3)), max_leaves=6)


# a small TOML writer (the standard library reads TOML but does not write it) ------------------
_BARE = re.compile(r"[A-Za-z0-9_-]+")


def _key(k: str) -> str:
    return k if _BARE.fullmatch(k) else json.dumps(k, ensure_ascii=False)


def _value(v) -> str:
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
        return json.dumps(v, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def to_toml(data: dict) -> str:
    lines = []
    scalars_first = {k: v for k, v in data.items() if not isinstance(v, dict)}
    for k, v in scalars_first.items():
        lines.append(f"{_key(k)} = {_value(v)}")

    def table(prefix: str, body: dict):
        lines.append(f"[{prefix}]")
        subs = {}
        for k, v in body.items():
            if isinstance(v, dict) and k in ("sphere_world", "drive"):
                subs[k] = v
            else:
                lines.append(f"{_key(k)} = {_value(v)}")
        for k, v in subs.items():
            table(f"{prefix}.{_key(k)}", v)

    for k, v in data.items():
        if isinstance(v, dict):
            table(_key(k), v)
    return "\n".join(lines) + "\n"


# spec mutants -------------------------------------------------------------------------------
def _paths(data: dict, prefix=()):
    """Every (table..., key) path to a value in the spec tree, and every table."""
    out = []
    for k, v in data.items():
        out.append(prefix + (k,))
        if isinstance(v, dict):
            out += _paths(v, prefix + (k,))
        elif isinstance(v, list):
            out += [prefix + (k, i) for i in range(len(v))]
    return out


def _set(data, path, value):
    node = data
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _delete(data, path):
    node = data
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]


@st.composite
def spec_mutants(draw) -> tuple[str, str, str]:
    """(base spec name, TOML text, description) of one mutant."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    kind = draw(st.sampled_from(["replace", "replace", "expression", "expression", "expression", "delete", "add_key",
                                 "text"]))
    if kind == "text":
        text = SPECS[name].read_text()
        how = draw(st.sampled_from(["truncate", "byte", "duplicate_line", "nest", "header"]))
        pos = draw(st.integers(min_value=0, max_value=len(text)))
        if how == "truncate":
            text = text[:pos]
        elif how == "byte":
            text = text[:pos] + draw(st.sampled_from(["\x00", "\ufeff", "\u2028", "[", "]", "=", '"', "'''", "\\",
                                                      "\x7f", "\ud7ff", "#"])) + text[pos:]
        elif how == "duplicate_line":
            lines = text.splitlines()
            i = draw(st.integers(min_value=0, max_value=len(lines) - 1))
            text = "\n".join(lines[:i + 1] + [lines[i]] + lines[i + 1:]) + "\n"
        elif how == "nest":
            depth = draw(st.sampled_from([10, 100, 2000]))
            text += f"\n[extra]\nx = {'[' * depth}{']' * depth}\n"
        else:
            text += "\n" + draw(st.sampled_from(["[system]", "[[inputs]]", "[body.sphere_world.x]", "[a.b.c]",
                                                 "[plans.drive.u0]"])) + "\n"
        return name, text, f"{name}: text {how} at {pos}"
    paths = _paths(data)
    if kind == "expression":
        choices = [p for p in paths if len(p) > 1 and ((p[0], p[1]) in EXPRESSION_KEYS or p[0] == "functions")
                   or (len(p) > 2 and (f"{p[0]}.{p[1]}", p[2]) in EXPRESSION_KEYS)]
        if not choices:
            kind = "replace"
        else:
            path = draw(st.sampled_from(sorted(choices, key=str)))
            node = data
            for p in path:
                node = node[p]
            new = draw(st.one_of(st.sampled_from(PAYLOADS), expressions))
            if isinstance(node, list) and node:  # one entry of a list of expressions, keeping its length
                path = path + (draw(st.integers(min_value=0, max_value=len(node) - 1)),)
            _set(data, path, new)
            return name, to_toml(data), f"{name}: {'.'.join(map(str, path))} = {new!r}"
    path = draw(st.sampled_from(sorted(paths, key=str)))
    if kind == "delete":
        _delete(data, path)
        return name, to_toml(data), f"{name}: delete {'.'.join(map(str, path))}"
    if kind == "add_key":
        parent = path[:-1] if path[:-1] else (path[0],)
        node = data
        for p in parent:
            node = node[p]
        if isinstance(node, dict):
            key = draw(st.sampled_from(["extra", "k2", "obstacle", "delta ", "__class__", "coords\u00e9"]))
            node[key] = draw(scalars)
            return name, to_toml(data), f"{name}: add {'.'.join(map(str, parent))}.{key}"
    new = draw(values)
    _set(data, path, new)
    return name, to_toml(data), f"{name}: {'.'.join(map(str, path))} = {new!r:.200}"


# certificate mutants ------------------------------------------------------------------------
def _json_paths(obj, prefix=()):
    out = [prefix]
    if isinstance(obj, dict):
        for k, v in obj.items():
            out += _json_paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj[:50]):
            out += _json_paths(v, prefix + (i,))
    return out


def _tweak(value, draw):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + draw(st.sampled_from([1, -1, 2, 10**9]))
    if isinstance(value, float):
        return draw(st.sampled_from([value * 1.0000001, -value, value + 1e-12, 0.0]))
    if isinstance(value, str):
        if re.fullmatch(r"-?[0-9]+(/[0-9]+)?", value):
            num, _, den = value.partition("/")
            return draw(st.sampled_from([f"{int(num) + 1}/{den or 1}", f"{num}/{int(den or 1) + 1}", f"-{value}",
                                         f"{num}0/{den or 1}", "0", value + " "]))
        return draw(st.sampled_from([value + "x", value[:-1], value.upper(), "", "PROVED", "REFUTED", "1/0",
                                     "../" + value, value + "\x00"]))
    if value is None:
        return draw(st.sampled_from([0, "", [], {}]))
    return draw(st.sampled_from([None, 0, "0", [], {}]))


@st.composite
def certificate_mutants(draw, certificates: dict) -> tuple[str, dict, str]:
    """(name, mutated certificate object, description); `certificates` maps a name to its object."""
    name = draw(st.sampled_from(sorted(certificates)))
    cert = copy.deepcopy(certificates[name])
    paths = [p for p in _json_paths(cert) if p]
    path = draw(st.sampled_from(paths))
    parent = cert
    for p in path[:-1]:
        parent = parent[p]
    old = parent[path[-1]]
    kind = draw(st.sampled_from(["tweak", "tweak", "tweak", "delete", "type", "duplicate", "add"]))
    if kind == "delete":
        del parent[path[-1]]
    elif kind == "type":
        parent[path[-1]] = draw(st.sampled_from([None, True, 0, -1, 1.5, "", "x", [], {}, [old], {"v": old}]))
    elif kind == "duplicate" and isinstance(old, list) and old:
        old.append(copy.deepcopy(old[draw(st.integers(min_value=0, max_value=len(old) - 1))]))
    elif kind == "add" and isinstance(parent, dict):
        parent[draw(st.sampled_from(["extra", "witness", "proof", "verdict2"]))] = draw(scalars)
    else:
        kind = "tweak"
        parent[path[-1]] = _tweak(old, draw)
    return name, cert, f"{name}: {kind} at {'/'.join(map(str, path))}"
