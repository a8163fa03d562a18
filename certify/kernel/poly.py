"""Exact polynomials with rational coefficients: the kernel's algebra for sum-of-squares checks.

A polynomial in the coordinates (y_1, ..., y_n) is a dict mapping exponent tuples to
nonzero Fractions.  Expressions arrive as the tuple trees of certify.kernel.expr and are
converted here; anything that is not a polynomial is refused.  Trigonometric
coordinates are lifted: cos(x) and sin(x) of a declared variable x become the
coordinates "cos(x)" and "sin(x)", tied by cos(x)^2 + sin(x)^2 = 1, so that a claim
proved for every point of the lifted set holds at (x, cos x, sin x) for every real x.
Standard library and python-flint only.
"""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Iterable, Mapping, Sequence

Poly = dict  # dict[tuple[int, ...], Fraction]; no zero coefficients are stored

MAX_POWER = 200
_RATIONAL = re.compile(r"-?\d{1,4000}(?:/\d{1,4000})?\Z")


class PolyError(ValueError):
    """An expression or certificate entry that is not an exact polynomial object."""


# -- arithmetic ---------------------------------------------------------------------------


def constant(c, n: int) -> Poly:
    c = Fraction(c)
    return {(0,) * n: c} if c else {}


def variable(i: int, n: int) -> Poly:
    e = [0] * n
    e[i] = 1
    return {tuple(e): Fraction(1)}


def add(p: Poly, q: Poly) -> Poly:
    out = dict(p)
    for m, c in q.items():
        s = out.get(m, 0) + c
        if s:
            out[m] = s
        else:
            out.pop(m, None)
    return out


def scale(p: Poly, c) -> Poly:
    c = Fraction(c)
    return {m: v * c for m, v in p.items()} if c else {}


def sub(p: Poly, q: Poly) -> Poly:
    return add(p, scale(q, -1))


def mul(p: Poly, q: Poly) -> Poly:
    out: dict = {}
    for m1, c1 in p.items():
        for m2, c2 in q.items():
            m = tuple(a + b for a, b in zip(m1, m2))
            out[m] = out.get(m, 0) + c1 * c2
    return {m: c for m, c in out.items() if c}


def power(p: Poly, k: int, n: int) -> Poly:
    result, base = constant(1, n), p
    while k:
        if k & 1:
            result = mul(result, base)
        k >>= 1
        if k:
            base = mul(base, base)
    return result


def diff(p: Poly, i: int) -> Poly:
    """The partial derivative d p / d y_i."""
    out = {}
    for m, c in p.items():
        if m[i]:
            e = list(m)
            e[i] -= 1
            out[tuple(e)] = c * m[i]
    return out


def degree(p: Poly) -> int:
    return max((sum(m) for m in p), default=0)


def evaluate(p: Poly, point: Sequence):
    """p at a point; exact for Fractions, rigorous for arb balls (any ring with + and *)."""
    total = None
    for m, c in sorted(p.items()):
        term = c if not _is_ball(point) else _ball(c)
        for v, e in zip(point, m):
            if e:
                term = term * v**e
        total = term if total is None else total + term
    if total is None:
        return _ball(0) if _is_ball(point) else Fraction(0)
    return total


def _is_ball(point) -> bool:
    return any(type(v).__name__ == "arb" for v in point)


def _ball(c: Fraction):
    import flint

    return flint.arb(flint.fmpq(c.numerator, c.denominator))


# -- certificate encoding -------------------------------------------------------------------


def rational(text) -> Fraction:
    """An exact rational written "p" or "p/q" (a string, or a JSON integer)."""
    if isinstance(text, bool):
        raise PolyError(f"expected a rational, got {text!r}")
    if isinstance(text, int):
        return Fraction(text)
    if not isinstance(text, str) or not _RATIONAL.match(text):
        raise PolyError(f"expected an exact rational 'p' or 'p/q', got {str(text)[:40]!r}")
    value = Fraction(text)
    if value.denominator == 0:
        raise PolyError("zero denominator")
    return value


def exponent(entry, n: int) -> tuple[int, ...]:
    if not isinstance(entry, list) or len(entry) != n:
        raise PolyError(f"expected a list of {n} exponents, got {str(entry)[:40]}")
    if not all(isinstance(e, int) and not isinstance(e, bool) and 0 <= e <= MAX_POWER for e in entry):
        raise PolyError(f"exponents must be integers in [0, {MAX_POWER}], got {str(entry)[:40]}")
    return tuple(entry)


def from_terms(terms, n: int) -> Poly:
    """Decode [[exponents, "coefficient"], ...] (repeated monomials are added)."""
    if not isinstance(terms, list):
        raise PolyError("a polynomial must be a list of [exponents, coefficient] pairs")
    out: Poly = {}
    for term in terms:
        if not isinstance(term, list) or len(term) != 2:
            raise PolyError("a polynomial term must be [exponents, coefficient]")
        out = add(out, {exponent(term[0], n): rational(term[1])} if rational(term[1]) else {})
    return out


def to_terms(p: Poly) -> list:
    return [[list(m), str(c)] for m, c in sorted(p.items())]


def to_text(p: Poly, coords: Sequence[str]) -> str:
    """p written in the expression language, monomials in sorted order (deterministic)."""
    if not p:
        return "0"
    parts = []
    for m, c in sorted(p.items(), reverse=True):
        factors = [f"{v}^{e}" if e > 1 else v for v, e in zip(coords, m) if e]
        mag = abs(c)
        coef = "" if (mag == 1 and factors) else (f"({mag})" if mag.denominator != 1 else str(mag))
        body = "*".join(([coef] if coef else []) + factors)
        parts.append(("- " if c < 0 else "+ ") + body)
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


# -- from expression trees -------------------------------------------------------------------


def lifted_coordinates(variables: Sequence[str], nodes: Iterable) -> tuple[str, ...]:
    """The declared variables, then cos(x), sin(x) for each x met under sin, cos or DIST."""
    trig: set[str] = set()
    for node in nodes:
        _collect_trig(node, trig)
    out = list(variables)
    for v in variables:
        if v in trig:
            out += [f"cos({v})", f"sin({v})"]
    return tuple(out)


def trig_identities(coords: Sequence[str]) -> list[Poly]:
    """cos(x)^2 + sin(x)^2 - 1 for each lifted pair, in coordinate order."""
    n = len(coords)
    out = []
    for i, name in enumerate(coords):
        if name.startswith("cos("):
            j = coords.index("sin(" + name[4:])
            out.append(add(add(power(variable(i, n), 2, n), power(variable(j, n), 2, n)), constant(-1, n)))
    return out


def _collect_trig(node, trig: set[str]) -> None:
    if not isinstance(node, tuple) or not node:
        return
    if node[0] == "call" and node[1] in ("sin", "cos", "DIST") and len(node[2]) == 1:
        arg = node[2][0]
        if arg[0] == "neg":
            arg = arg[1]
        if arg[0] == "var":
            trig.add(arg[1])
            return
    for child in node[1:]:
        if isinstance(child, tuple):
            if child and isinstance(child[0], str):
                _collect_trig(child, trig)
            else:
                for c in child:
                    _collect_trig(c, trig)


def from_node(node, coords: Sequence[str]) -> Poly:
    """The polynomial of an expression tree in the given (possibly lifted) coordinates."""
    index = {name: i for i, name in enumerate(coords)}
    n = len(coords)

    def conv(nd) -> Poly:
        kind = nd[0]
        if kind == "num":
            return constant(nd[1], n)
        if kind == "var":
            if nd[1] not in index:
                raise PolyError(f"{nd[1]!r} is not a declared variable")
            return variable(index[nd[1]], n)
        if kind == "neg":
            return scale(conv(nd[1]), -1)
        if kind == "add":
            return add(conv(nd[1]), conv(nd[2]))
        if kind == "sub":
            return sub(conv(nd[1]), conv(nd[2]))
        if kind == "mul":
            return mul(conv(nd[1]), conv(nd[2]))
        if kind == "div":
            den = conv(nd[2])
            if any(sum(m) for m in den) or not den:
                raise PolyError("division by a non-constant or by zero is not polynomial")
            return scale(conv(nd[1]), 1 / next(iter(den.values())))
        if kind == "pow":
            e = conv(nd[2])
            if any(sum(m) for m in e):
                raise PolyError("a power with a non-constant exponent is not polynomial")
            k = next(iter(e.values()), Fraction(0))
            if k.denominator != 1 or not 0 <= k <= MAX_POWER:
                raise PolyError(f"exponent {k} is not an integer in [0, {MAX_POWER}]")
            return power(conv(nd[1]), int(k), n)
        if kind == "call":
            return call(nd[1], nd[2])
        if kind == "pi":
            raise PolyError("pi is not a rational coefficient")
        raise PolyError(f"{kind!r} is not a polynomial operation")

    def call(name, args) -> Poly:
        if name in ("sin", "cos", "DIST") and len(args) == 1:
            arg, sign = args[0], 1
            if arg[0] == "neg":
                arg, sign = arg[1], -1
            if arg[0] == "var" and f"cos({arg[1]})" in index:
                c = variable(index[f"cos({arg[1]})"], n)
                if name == "cos":
                    return c
                if name == "sin":
                    return scale(variable(index[f"sin({arg[1]})"], n), sign)
                return scale(sub(constant(1, n), c), Fraction(1, 2))
        raise PolyError(f"{name}(...) is not polynomial (only sin, cos and DIST of a bare variable are lifted)")

    return conv(node)


def relation(text: str) -> tuple[str, str, str]:
    """Split "lhs >= rhs", "lhs <= rhs" or "lhs == rhs" at its one relation."""
    if not isinstance(text, str):
        raise PolyError("a constraint must be a string")
    found = [(m.start(), m.group()) for m in re.finditer(r">=|<=|==", text)]
    if len(found) != 1:
        raise PolyError(f"constraint {text[:60]!r} must contain exactly one of >=, <=, ==")
    pos, op = found[0]
    if any(ch in "<>=" for ch in text[:pos] + text[pos + 2:]):
        raise PolyError(f"constraint {text[:60]!r} must contain exactly one of >=, <=, ==")
    return text[:pos], op, text[pos + 2:]


def point_values(point: Mapping[str, Fraction], coords: Sequence[str], prec: int = 128):
    """Coordinate values at a point of the declared variables: exact, or arb balls if lifted."""
    if not any(c.startswith("cos(") for c in coords):
        return [point[c] for c in coords]
    import flint

    ctx = flint.ctx
    old = ctx.prec
    ctx.prec = prec
    try:
        vals = []
        for c in coords:
            if c.startswith(("cos(", "sin(")):
                x = point[c[4:-1]]
                ball = flint.arb(flint.fmpq(x.numerator, x.denominator))
                vals.append(ball.cos() if c.startswith("cos(") else ball.sin())
            else:
                vals.append(flint.arb(flint.fmpq(point[c].numerator, point[c].denominator)))
        return vals
    finally:
        ctx.prec = old
