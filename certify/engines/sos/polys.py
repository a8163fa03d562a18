"""Claims on polynomials, read from text with the spec parser and turned into exact polynomials.

A claim is "p >= 0 on K" (or "p >= t on K") with K = {g_i >= 0, h_j = 0} given by
constraint texts "lhs >= rhs", "lhs <= rhs", "lhs == rhs".  sin(x), cos(x) and DIST(x)
of a declared variable x are lifted to coordinates cos(x), sin(x) with
cos(x)^2 + sin(x)^2 = 1 (the same lifting the kernel applies, certify.kernel.poly).
Polynomials are dicts {exponent tuple: Fraction}, the kernel's representation.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from math import comb

import sympy

from certify.expr.parser import ExprError, Scope, parse_expression
from certify.kernel import poly as P


class ClaimError(ValueError):
    """A claim that is not a polynomial claim this engine can state (a usage error)."""


@dataclass(frozen=True)
class Claim:
    """p >= 0 (or p >= lower bound) on {g_i >= 0, h_j = 0}, in lifted coordinates."""

    expression: str
    variables: tuple[str, ...]
    constraints: tuple[str, ...]
    coords: tuple[str, ...]
    p: dict
    inequalities: tuple[dict, ...]
    equalities: tuple[dict, ...]      # the user's, then cos^2 + sin^2 - 1 per lifted variable

    def text(self, lower_bound: Fraction | None = None) -> dict:
        """The claim as the certificate records it (texts as written)."""
        out = {"expression": self.expression, "variables": list(self.variables),
               "constraints": list(self.constraints)}
        if lower_bound is not None:
            out["lower_bound"] = str(lower_bound)
        return out

    @property
    def user_equalities(self) -> int:
        return len(self.equalities) - sum(c.startswith("cos(") for c in self.coords)


def read_claim(expression: str, variables, constraints=()) -> Claim:
    """Parse the claim's texts (never evaluated as Python); raise ClaimError with a clear message."""
    variables = tuple(variables)
    if not variables:
        raise ClaimError("give the variables with --vars")
    for v in variables:
        if not v.isidentifier() or not v.isascii() or v == "pi" or v in _RESERVED:
            raise ClaimError(f"{v!r} cannot be a variable name")
    if len(set(variables)) != len(variables):
        raise ClaimError(f"variables {list(variables)} repeat a name")
    syms = {v: sympy.Symbol(v, real=True) for v in variables}
    scope = Scope(symbols=syms)
    expr = _parse(expression, scope, "the expression")
    sides = []
    for text in constraints:
        try:
            lhs, op, rhs = P.relation(text)
        except P.PolyError as exc:
            raise ClaimError(str(exc)) from None
        sides.append((_parse(lhs, scope, repr(text)), op, _parse(rhs, scope, repr(text))))
    trig = _trig_variables([expr] + [s for a, _, b in sides for s in (a, b)], syms)
    coords = list(variables)
    for v in variables:
        if v in trig:
            coords += [f"cos({v})", f"sin({v})"]
    coords = tuple(coords)
    lift = {}
    for v in trig:
        lift[sympy.cos(syms[v])] = sympy.Symbol(f"cos({v})", real=True)
        lift[sympy.sin(syms[v])] = sympy.Symbol(f"sin({v})", real=True)
    gens = [syms.get(c) or sympy.Symbol(c, real=True) for c in coords]
    p = to_poly(expr, gens, lift, "the expression")
    ineqs, eqs = [], []
    for (a, op, b), text in zip(sides, constraints):
        d = to_poly(a - b if op != "<=" else b - a, gens, lift, repr(text))
        (eqs if op == "==" else ineqs).append(d)
    eqs += P.trig_identities(coords)
    return Claim(expression, variables, tuple(constraints), coords, p, tuple(ineqs), tuple(eqs))


_RESERVED = {"sin", "cos", "tan", "exp", "log", "sqrt", "abs", "atan2", "DIST", "bump"}


def _parse(text: str, scope: Scope, what: str):
    try:
        return parse_expression(text, scope)
    except ExprError as exc:
        raise ClaimError(f"{what}: {exc.message}" + (f" (at {exc.text!r})" if exc.text else "")) from None


def _trig_variables(exprs, syms) -> set[str]:
    found = set()
    for e in exprs:
        for f in e.atoms(sympy.sin, sympy.cos):
            if f.args[0] in syms.values():
                found.add(f.args[0].name)
    return found


MAX_TERMS = 100_000  # monomials an expansion may produce, bounded before sympy expands
MAX_COEFFICIENT = 10**300


def _degree_bound(e) -> int | None:
    """An upper bound on the total degree of e as a polynomial (None: not visibly a polynomial)."""
    if e.is_Symbol:
        return 1
    if e.is_number:
        return 0
    if e.is_Add or e.is_Mul:
        parts = [_degree_bound(a) for a in e.args]
        if None in parts:
            return None
        return max(parts) if e.is_Add else sum(parts)
    if e.is_Pow and e.args[1].is_Integer and e.args[1] >= 0:
        inner = _degree_bound(e.args[0])
        return None if inner is None else inner * int(e.args[1])
    return None


def to_poly(expr, gens, lift, what: str) -> dict:
    """Exact polynomial of a sympy expression in gens (after lifting sin/cos); ClaimError otherwise."""
    lifted = expr.xreplace(lift) if lift else expr
    degree = _degree_bound(lifted)
    used = len(lifted.free_symbols)
    if degree is not None and comb(used + degree, used) > MAX_TERMS:
        raise ClaimError(f"{what} has degree up to {degree} in {used} variables: its expansion could have "
                         f"{comb(used + degree, used)} terms (the cap is {MAX_TERMS})")
    lifted = sympy.expand(lifted)
    try:
        poly = sympy.Poly(lifted, *gens)
    except sympy.PolynomialError:
        raise ClaimError(f"{what} is not a polynomial in {', '.join(map(str, gens))} "
                         "(sin, cos and DIST are allowed of a bare variable only)") from None
    out = {}
    for monom, coef in poly.terms():
        if not coef.is_Rational:
            raise ClaimError(f"{what} has the coefficient {coef}, which is not rational "
                             "(write an irrational constant as a variable r with r^2 == ...)")
        value = Fraction(int(coef.p), int(coef.q))
        if abs(value) > MAX_COEFFICIENT:
            raise ClaimError(f"{what} has a coefficient beyond 1e300 (the search and the SDP work in floating point);"
                             " rescale the claim")
        out[tuple(int(e) for e in monom)] = value
    return {m: c for m, c in out.items() if c}


def substitute_decisions(parts, values) -> dict:
    """parts[0] + sum_k values[k] parts[k + 1], exactly."""
    out = dict(parts[0])
    for part, v in zip(parts[1:], values):
        out = P.add(out, P.scale(part, v))
    return out


def to_terms(p: dict) -> list:
    return [[list(m), str(c)] for m, c in sorted(p.items())]


def to_text(p: dict, coords: Sequence[str]) -> str:
    """p in the expression language, monomials in sorted order (deterministic)."""
    parts = []
    for m, c in sorted(p.items(), reverse=True):
        factors = [f"{v}^{e}" if e > 1 else v for v, e in zip(coords, m) if e]
        mag = abs(c)
        coef = "" if (mag == 1 and factors) else (f"({mag})" if mag.denominator != 1 else str(mag))
        parts.append(("- " if c < 0 else "+ ") + "*".join(([coef] if coef else []) + factors))
    text = " ".join(parts) or "+ 0"
    return text[2:] if text.startswith("+ ") else "-" + text[2:]
