"""Exact rational polynomials (dict: exponent tuple -> nonzero Fraction) and the exact inertia of a matrix.

cos(x), sin(x) (and DIST(x) = (1 - cos x)/2) of a declared variable x are lifted to coordinates "cos(x)",
"sin(x)" tied by cos(x)^2 + sin(x)^2 = 1, so a claim on the lifted set holds at (x, cos x, sin x), x real.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from fractions import Fraction
from typing import Any

from flint import arb, ctx, fmpq, fmpq_mat

from certify.kernel.boxes import CertError, integer, rational

Poly = dict
MAX_POWER = 200


class PolyError(ValueError):
    """An expression or certificate entry that is not an exact polynomial object."""


def constant(c, n: int) -> Poly:
    return {(0,) * n: Fraction(c)} if c else {}


def variable(i: int, n: int) -> Poly:
    return {tuple(int(j == i) for j in range(n)): Fraction(1)}


def add(p: Poly, q: Poly) -> Poly:
    out = dict(p)
    for m, c in q.items():
        out[m] = out.get(m, 0) + c
        if not out[m]:
            del out[m]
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
    result = constant(1, n)
    for _ in range(k):
        result = mul(result, p)
    return result


def diff(p: Poly, i: int) -> Poly:
    """The partial derivative d p / d y_i."""
    return {m[:i] + (m[i] - 1,) + m[i + 1:]: c * m[i] for m, c in p.items() if m[i]}


def degree(p: Poly) -> int:
    return max((sum(m) for m in p), default=0)


def evaluate(p: Poly, point: Sequence):
    """p at a point: exact for Fractions, rigorous for arb balls."""
    balls = any(isinstance(v, arb) for v in point)
    total = arb(0) if balls else Fraction(0)
    for m, c in sorted(p.items()):
        term: Any = arb(fmpq(c.numerator, c.denominator)) if balls else c
        for v, e in zip(point, m):
            term = term * v ** e if e else term
        total = total + term
    return total


def exponent(entry, n: int) -> tuple[int, ...]:
    if not isinstance(entry, list) or len(entry) != n:
        raise CertError("format", f"expected a list of {n} exponents, got {str(entry)[:40]}")
    return tuple(integer(e, 0, MAX_POWER, "exponent") for e in entry)


def from_terms(terms, n: int) -> Poly:
    """Decode [[exponents, "coefficient"], ...] (repeated monomials are added)."""
    if not isinstance(terms, list) or not all(isinstance(t, list) and len(t) == 2 for t in terms):
        raise PolyError("a polynomial must be a list of [exponents, coefficient] pairs")
    out: Poly = {}
    for e, c in terms:
        out = add(out, {exponent(e, n): rational(c, "coefficient")})
    return out


def _trig_var(node):
    """x for sin/cos/DIST of x or -x (with the sign), else None."""
    if node[0] == "call" and node[1] in ("sin", "cos", "DIST") and len(node[2]) == 1:
        arg, sign = (node[2][0][1], -1) if node[2][0][0] == "neg" else (node[2][0], 1)
        if arg[0] == "var":
            return arg[1], sign
    return None


def lifted_coordinates(variables: Sequence[str], nodes) -> tuple[str, ...]:
    """The declared variables, then cos(x), sin(x) for each x met under sin, cos or DIST."""
    trig: set[str] = set()

    def collect(node):
        found = _trig_var(node)
        if found:
            trig.add(found[0])
        elif node[0] == "call":
            for a in node[2]:
                collect(a)
        else:
            for a in node[1:]:
                if isinstance(a, tuple):
                    collect(a)

    for node in nodes:
        collect(node)
    return tuple(variables) + tuple(f"{f}({v})" for v in variables if v in trig for f in ("cos", "sin"))


def trig_identities(coords: Sequence[str]) -> list[Poly]:
    """cos(x)^2 + sin(x)^2 - 1 for each lifted pair, in coordinate order."""
    n = len(coords)
    return [add(add(power(variable(i, n), 2, n), power(variable(coords.index("sin(" + c[4:]), n), 2, n)), constant(-1, n))
            for i, c in enumerate(coords) if c.startswith("cos(")]


def from_node(node, coords: Sequence[str]) -> Poly:
    """The polynomial of an expression tree in the given (possibly lifted) coordinates."""
    index, n = {name: i for i, name in enumerate(coords)}, len(coords)

    def constant_of(p: Poly, what: str) -> Fraction:
        if any(sum(m) for m in p):
            raise PolyError(f"{what} is not polynomial")
        return next(iter(p.values()), Fraction(0))

    def conv(nd) -> Poly:
        kind = nd[0]
        if kind == "num":
            return constant(nd[1], n)
        if kind == "var" and nd[1] in index:
            return variable(index[nd[1]], n)
        if kind in ("neg", "add", "sub", "mul"):
            args = [conv(a) for a in nd[1:]]
            return scale(args[0], -1) if kind == "neg" else {"add": add, "sub": sub, "mul": mul}[kind](*args)
        if kind == "div":
            den = constant_of(conv(nd[2]), "division by a non-constant")
            if not den:
                raise PolyError("division by zero is not polynomial")
            return scale(conv(nd[1]), 1 / den)
        if kind == "pow":
            k = constant_of(conv(nd[2]), "a power with a non-constant exponent")
            if k.denominator != 1 or not 0 <= k <= MAX_POWER:
                raise PolyError(f"exponent {k} is not an integer in [0, {MAX_POWER}]")
            return power(conv(nd[1]), int(k), n)
        found = _trig_var(nd)
        if found and f"cos({found[0]})" in index:
            (x, sign), name = found, nd[1]
            c = variable(index[f"cos({x})"], n)
            if name == "cos":
                return c
            return scale(variable(index[f"sin({x})"], n), sign) if name == "sin" else scale(sub(constant(1, n), c), Fraction(1, 2))
        if kind == "var":
            raise PolyError(f"{nd[1]!r} is not a declared variable")
        raise PolyError(f"{nd[1] if kind == 'call' else kind}(...) is not polynomial "
                        "(only sin, cos and DIST of a bare variable are lifted)")

    return conv(node)


def relation(text: str) -> tuple[str, str, str]:
    """Split "lhs >= rhs", "lhs <= rhs" or "lhs == rhs" at its one relation."""
    if not isinstance(text, str):
        raise PolyError("a constraint must be a string")
    found = [(m.start(), m.group()) for m in re.finditer(r">=|<=|==", text)]
    if len(found) != 1 or any(ch in "<>=" for ch in text[:found[0][0]] + text[found[0][0] + 2:]):
        raise PolyError(f"constraint {text[:60]!r} must contain exactly one of >=, <=, ==")
    pos, op = found[0]
    return text[:pos], op, text[pos + 2:]


def point_values(point, coords: Sequence[str], prec: int = 128):
    """Coordinate values at a point of the declared variables: exact, or arb balls if lifted."""
    if not any(c.startswith("cos(") for c in coords):
        return [point[c] for c in coords]
    with ctx.workprec(prec):
        out = []
        for c in coords:
            x = point[c[4:-1] if c.startswith(("cos(", "sin(")) else c]
            ball = arb(fmpq(x.numerator, x.denominator))
            out.append(ball.cos() if c.startswith("cos(") else ball.sin() if c.startswith("sin(") else ball)
        return out


def inertia(rows) -> tuple[int, int, int]:
    """(negative, zero, positive) eigenvalue counts of a symmetric rational matrix, exactly.

    det(t I - A) is real-rooted for symmetric A, so Descartes' rule of signs counts its positive roots
    (sign changes of p(t)/t^z) and negative roots (those of p(-t)/t^z) exactly; z is the root 0's order.
    """
    n = len(rows)
    if any(len(row) != n for row in rows):
        raise ValueError("inertia needs a square matrix")
    a = fmpq_mat(n, n, [v if isinstance(v, fmpq) else fmpq(Fraction(v).numerator, Fraction(v).denominator)
                        for row in rows for v in row])
    if any(a[i, j] != a[j, i] for i in range(n) for j in range(i)):
        raise ValueError("inertia needs a symmetric matrix")
    coeffs = (a.charpoly().coeffs() if n else [fmpq(1)]) + [fmpq(0)] * n
    zero = next(i for i, c in enumerate(coeffs) if c != 0)
    rest = coeffs[zero:n + 1]

    def changes(cs):
        signs = [c > 0 for c in cs if c != 0]
        return sum(a != b for a, b in zip(signs, signs[1:]))

    positive, negative = changes(rest), changes([c if i % 2 == 0 else -c for i, c in enumerate(rest)])
    if positive + negative + zero != n:
        raise ArithmeticError("characteristic polynomial is not real-rooted")
    return negative, zero, positive
