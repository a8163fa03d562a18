"""A whitelisted parser for the spec's expression language, producing sympy expressions.

Grammar (precedence low to high; `^` and `**` are right-associative, -x^2 = -(x^2)):

    expr  := term (("+" | "-") term)*
    term  := unary (("*" | "/") unary)*
    unary := ("-" | "+") unary | power
    power := atom (("^" | "**") unary)?
    atom  := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"

Nothing is ever passed to eval, exec, sympify or parse_expr: the tokenizer accepts
only numbers, names, the operators above, parentheses and commas, and every name
must resolve in the `Scope` given by the caller.  Numbers stay exact (decimal text
becomes a sympy Rational).  Resources are bounded: text length, nesting depth,
constant exponents, the bits of every exact number built, and the size of the built
tree (user functions are inlined, so an argument counts once per use of the parameter)
are all capped.  Constant subexpressions must be real: sqrt(-1) is refused.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable, Mapping

import sympy

from certify.expr.functions import DIST, bump

MAX_TEXT = 4000
MAX_DEPTH = 60
MAX_EXPONENT = 100
MAX_SIZE = 20000
MAX_NUMBER_DIGITS = 60
MAX_DECIMAL_EXPONENT = 300
MAX_NUMBER_BITS = 4096
MAX_EXPONENT_BITS = 256


class ExprError(ValueError):
    """An expression that is not in the language; `text` is the offending fragment."""

    def __init__(self, message: str, text: str = ""):
        super().__init__(message)
        self.message = message
        self.text = text


def _atan2(y, x):
    return sympy.atan2(y, x)


BUILTINS: dict[str, tuple[int, Callable]] = {
    "sin": (1, sympy.sin),
    "cos": (1, sympy.cos),
    "tan": (1, sympy.tan),
    "exp": (1, sympy.exp),
    "log": (1, sympy.log),
    "sqrt": (1, sympy.sqrt),
    "abs": (1, sympy.Abs),
    "atan2": (2, _atan2),
    "DIST": (1, DIST),
    "bump": (1, bump),
}

RESERVED = {"pi", "v", "x"} | set(BUILTINS)


@dataclass(frozen=True)
class UserFunction:
    """A spec `[functions]` entry: body is an expression in the symbol `param`."""

    name: str
    param: sympy.Symbol
    body: sympy.Expr
    size: int
    uses: int = 1  # occurrences of the parameter in the body's text: each copies the argument


@dataclass(frozen=True)
class Scope:
    """Names an expression may use: symbols (coordinates, inputs, v, x), constants, functions."""

    symbols: Mapping[str, sympy.Symbol] = field(default_factory=dict)
    constants: Mapping[str, sympy.Expr] = field(default_factory=dict)
    functions: Mapping[str, UserFunction] = field(default_factory=dict)

    def names(self) -> list[str]:
        return sorted(set(self.symbols) | set(self.constants) | set(self.functions) | set(BUILTINS) | {"pi"})


_TOKEN = re.compile(
    r"[ \t\r\n]*(?:(?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)|(?P<name>[A-Za-z_][A-Za-z_0-9]*)"
    r"|(?P<op>\*\*|[-+*/^(),]))"
)


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens = []
    pos = 0
    stripped_end = len(text.rstrip(" \t\r\n"))
    while pos < stripped_end:
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            bad = text[pos:].lstrip(" \t\r\n")[:20]
            raise ExprError(f"unexpected character {bad[:1]!r}", bad)
        kind = m.lastgroup
        tokens.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    tokens.append(("end", "", len(text)))
    return tokens


def _exact_number(text: str) -> sympy.Rational:
    mantissa, _, exponent = text.lower().partition("e")
    digits = mantissa.replace(".", "").lstrip("0")
    if len(digits) > MAX_NUMBER_DIGITS:
        raise ExprError(f"number {text!r} has more than {MAX_NUMBER_DIGITS} digits", text)
    if exponent and abs(int(exponent)) > MAX_DECIMAL_EXPONENT:
        raise ExprError(f"number {text!r} is out of range (|exponent| > {MAX_DECIMAL_EXPONENT})", text)
    return sympy.Rational(text)


class _Parser:
    def __init__(self, text: str, scope: Scope):
        self.text = text
        self.scope = scope
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0

    # helpers -------------------------------------------------------------
    def peek(self):
        return self.tokens[self.i]

    def take(self):
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, op: str):
        kind, val, pos = self.take()
        if val != op or kind != "op":
            found = val if kind != "end" else "end of text"
            raise ExprError(f"expected {op!r} but found {found!r}", self.text[pos:pos + 20])

    def enter(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError(f"expression nests deeper than {MAX_DEPTH} levels", self.text[:40])

    # grammar ---------------------------------------------------------------
    def parse(self) -> tuple[sympy.Expr, int]:
        node = self.expr()
        kind, val, pos = self.peek()
        if kind != "end":
            raise ExprError(f"unexpected {val!r} after a complete expression", self.text[pos:pos + 20])
        return node

    def expr(self):
        self.enter()
        value, size = self.term()
        while self.peek()[1] in ("+", "-") and self.peek()[0] == "op":
            op = self.take()[1]
            rhs, rsize = self.term()
            value = value + rhs if op == "+" else value - rhs
            _check_bits(value, self.text)
            size = _grow(size + rsize + 1, self.text)
        self.depth -= 1
        return value, size

    def term(self):
        value, size = self.unary()
        while self.peek()[1] in ("*", "/") and self.peek()[0] == "op":
            op = self.take()[1]
            rhs, rsize = self.unary()
            if op == "/" and rhs == 0:
                raise ExprError("division by zero", self.text)
            _check_bits(value, self.text)
            _check_bits(rhs, self.text)
            value = value * rhs if op == "*" else value / rhs
            _check_bits(value, self.text)
            size = _grow(size + rsize + 1, self.text)
        return value, size

    def unary(self):
        kind, val, _ = self.peek()
        if kind == "op" and val in ("-", "+"):
            self.take()
            self.enter()
            value, size = self.unary()
            self.depth -= 1
            return (-value if val == "-" else value), size + 1
        return self.power()

    def power(self):
        base, bsize = self.atom()
        kind, val, pos = self.peek()
        if kind == "op" and val in ("^", "**"):
            self.take()
            self.enter()
            exponent, esize = self.unary()
            self.depth -= 1
            if exponent.is_number:
                if not exponent.is_real:
                    raise ExprError("a constant exponent must be real", self.text[pos:pos + 20])
                if _bits(exponent) > MAX_EXPONENT_BITS:
                    raise ExprError(f"a constant exponent may have at most {MAX_EXPONENT_BITS} bits",
                                    self.text[pos:pos + 20])
                if abs(float(exponent)) > MAX_EXPONENT:
                    raise ExprError(f"exponent {exponent} is outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]",
                                    self.text[pos:pos + 20])
                # estimate before computing: an exact power of a big number is computed eagerly
                if _bits(base) * max(1, abs(int(exponent))) > MAX_NUMBER_BITS:
                    raise ExprError(f"a number in this power would exceed {MAX_NUMBER_BITS} bits",
                                    self.text[pos:pos + 20])
            if base == 0 and exponent.is_number and exponent <= 0:
                raise ExprError("0 raised to a non-positive power", self.text[pos:pos + 20])
            value = sympy.Pow(base, exponent)
            _check_bits(value, self.text)
            _check_real(value, self.text[pos:pos + 20])
            return value, _grow(bsize + esize + 1, self.text)
        return base, bsize

    def atom(self):
        kind, val, pos = self.take()
        if kind == "num":
            return _exact_number(val), 1
        if kind == "op" and val == "(":
            self.enter()
            value = self.expr()
            self.depth -= 1
            self.expect(")")
            return value
        if kind == "name":
            if self.peek()[1] == "(" and self.peek()[0] == "op":
                return self.call(val, pos)
            return self.name(val, pos)
        found = val if kind != "end" else "end of text"
        raise ExprError(f"unexpected {found!r}", self.text[pos:pos + 20])

    def name(self, name: str, pos: int):
        scope = self.scope
        if name in scope.symbols:
            return scope.symbols[name], 1
        if name in scope.constants:
            return scope.constants[name], 1
        if name == "pi":
            return sympy.pi, 1
        if name in BUILTINS or name in scope.functions:
            raise ExprError(f"function {name!r} used without arguments", name)
        raise ExprError(f"unknown name {name!r}{_suggest(name, scope.names())}", name)

    def call(self, name: str, pos: int):
        self.expect("(")
        args, size = [], 1
        if not (self.peek()[0] == "op" and self.peek()[1] == ")"):
            while True:
                arg, asize = self.expr()
                args.append(arg)
                size += asize
                if self.peek()[0] == "op" and self.peek()[1] == ",":
                    self.take()
                    continue
                break
        self.expect(")")
        if name in self.scope.functions:
            fn = self.scope.functions[name]
            if len(args) != 1:
                raise ExprError(f"function {name!r} takes 1 argument, given {len(args)}", name)
            grown = _grow(fn.size + fn.uses * size, self.text)
            value = fn.body.xreplace({fn.param: args[0]})
            _check_bits(value, self.text)
            _check_real(value, name)
            return value, grown
        if name in BUILTINS:
            arity, make = BUILTINS[name]
            if len(args) != arity:
                raise ExprError(f"function {name!r} takes {arity} argument{'s' if arity > 1 else ''},"
                                f" given {len(args)}", name)
            value = make(*args)
            _check_real(value, name)
            return value, _grow(size, self.text)
        raise ExprError(f"unknown function {name!r}{_suggest(name, sorted(set(BUILTINS) | set(self.scope.functions)))}",
                        name)


def _grow(size: int, text: str) -> int:
    if size > MAX_SIZE:
        raise ExprError(f"expression grows beyond {MAX_SIZE} nodes (after inlining functions)", text[:40])
    return size


@lru_cache(maxsize=1 << 16)
def _bits(value) -> int:
    """The largest bit length of a rational inside `value` (0 if there is none)."""
    if value.is_Rational:
        return max(abs(int(value.p)).bit_length(), int(value.q).bit_length())
    if not value.args:
        return 0
    return max((_bits(a) for a in value.args), default=0)


def _check_bits(value, text: str) -> None:
    if _bits(value) > MAX_NUMBER_BITS:
        raise ExprError(f"a number in this expression exceeds {MAX_NUMBER_BITS} bits", text[:40])


def _check_real(value, text: str) -> None:
    # only constant subexpressions can leave the reals: every symbol is real
    if not value.is_number:
        return
    if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExprError("a constant subexpression is not finite (a pole or division by zero)", text[:40])
    if value.has(sympy.I) or value.is_extended_real is False:
        raise ExprError("a constant subexpression is not real (a root or log of a negative number)", text[:40])


def _suggest(name: str, candidates: list[str]) -> str:
    close = difflib.get_close_matches(name, candidates, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def parse_expression(text: str, scope: Scope) -> sympy.Expr:
    """Parse `text` in `scope`; raise ExprError naming the offending fragment."""
    expr, _ = parse_sized(text, scope)
    return expr


def parse_sized(text: str, scope: Scope) -> tuple[sympy.Expr, int]:
    if not isinstance(text, str):
        raise ExprError(f"expected an expression string, got {type(text).__name__}", repr(text)[:40])
    if len(text) > MAX_TEXT:
        raise ExprError(f"expression is longer than {MAX_TEXT} characters", text[:40])
    if not text.strip():
        raise ExprError("empty expression", text)
    expr, size = _Parser(text, scope).parse()
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExprError("expression is not finite (it divides by zero or overflows)", text[:40])
    return expr, size


def make_function(name: str, text: str, scope: Scope) -> UserFunction:
    """Build a `[functions]` entry: an expression in the reserved name x."""
    x = sympy.Symbol("x", real=True)
    inner = Scope(symbols={"x": x}, constants=scope.constants, functions=scope.functions)
    body, size = parse_sized(text, inner)
    uses = sum(1 for kind, val, _ in _tokenize(text) if kind == "name" and val == "x")
    return UserFunction(name=name, param=x, body=body, size=size, uses=max(uses, 1))
