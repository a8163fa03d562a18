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
are all capped.  Constant subexpressions must be finite reals that a fixed number of
arb operations decides (certify.expr.constants): sqrt(-1), log(0), exp(1e300) and towers
of transcendental constants are refused before sympy folds them, since sympy's folding of
such constants can recurse without bound or take exponential time.
"""

from __future__ import annotations

import difflib
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import sympy

from certify.expr import constants
from certify.expr.constants import ConstantError
from certify.expr.functions import DIST, bump, bump_derivative

MAX_TEXT = 4000
MAX_DEPTH = 60
MAX_EXPONENT = 100
MAX_SIZE = 20000
MAX_NUMBER_DIGITS = 60
MAX_DECIMAL_EXPONENT = 300
MAX_NUMBER_BITS = 4096
MAX_EXPONENT_BITS = 256
MAX_FUNCTION_NESTING = 20
# what sympy may raise while folding a constant that slipped past the arb check
_FOLDING_ERRORS = (RecursionError, OverflowError, TypeError, ValueError, ArithmeticError, MemoryError)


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
    text: str = ""
    scope: Scope | None = None  # the names the body may use (the functions defined before it)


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
        raise ExprError(f"number {text[:40]!r} has more than {MAX_NUMBER_DIGITS} digits", text[:40])
    if exponent and (len(exponent.lstrip("+-").lstrip("0")) > 6 or abs(int(exponent)) > MAX_DECIMAL_EXPONENT):
        raise ExprError(f"number {text[:40]!r} is out of range (|exponent| > {MAX_DECIMAL_EXPONENT})", text[:40])
    return sympy.Rational(text)


# sympy heads of constant subexpressions, and how certify.expr.constants evaluates them
_HEADS = {sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.cot: "cot", sympy.exp: "exp",
          sympy.log: "log", sympy.Abs: "abs", sympy.sign: "sign", sympy.atan: "atan", sympy.atan2: "atan2"}


class _Parser:
    def __init__(self, text: str, scope: Scope, nesting: int = 0, balls: dict | None = None):
        self.text = text
        self.scope = scope
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0
        self.nesting = nesting  # how many user-function bodies enclose this text
        self.balls = {} if balls is None else balls  # constant -> (arb ball, depth of non-rational operations)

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

    # constants -------------------------------------------------------------
    def ball(self, value, where: str):
        """(arb ball, depth) of a constant built by this parser (or by sympy folding one)."""
        if value.is_Rational:
            return constants.rational(int(value.p), int(value.q)), 0
        known = self.balls.get(value)
        if known is not None:
            return known
        if value is sympy.pi or value is sympy.E:
            return constants.named(str(value)), 0
        if value.is_Add or value.is_Mul:
            op, parts = ("add" if value.is_Add else "mul"), value.args
        elif value.is_Pow:
            op, parts = "pow", value.args
        elif value.func in _HEADS:
            op, parts = _HEADS[value.func], value.args
        elif value.func is bump:
            op, parts = "bump", value.args
        elif value.func is bump_derivative and value.args[0].is_Integer:
            return self.fold("bump", value.args[1:], where, int(value.args[0]))
        else:
            raise ExprError(f"cannot evaluate the constant {str(value)[:40]} rigorously", where)
        return self.fold(op, parts, where)

    def fold(self, op: str, parts, where: str, param: int = 0):
        """Decide the constant op(parts) with arb balls before sympy folds it; remember its ball."""
        if all(p.is_Rational for p in parts) and (op in ("add", "mul") or (op == "pow" and parts[1].is_Integer)):
            return None, 0  # exact rational arithmetic: sympy computes it, _check_bits bounds it
        pairs = [self.ball(p, where) for p in parts]
        try:
            ball = constants.apply(op, tuple(b for b, _ in pairs), param)
        except ConstantError as exc:
            raise ExprError(f"{exc} (write a number instead)" if "decide" in str(exc) else str(exc), where) from None
        rational_op = op in ("add", "mul") or (op == "pow" and parts[1].is_Integer)
        depth = max((d for _, d in pairs), default=0) + (0 if rational_op else 1)
        if depth > constants.MAX_CONSTANT_DEPTH:
            raise ExprError(f"a constant nests more than {constants.MAX_CONSTANT_DEPTH} functions or powers"
                            " (write its value as a number)", where)
        return ball, depth

    def build(self, op: str, args, make, where: str, param: int = 0):
        """make(*args), with every constant result decided first (constants.py) and sympy's folding guarded."""
        constant = all(a.is_number for a in args)
        if constant:
            ball, depth = self.fold(op, args, where, param)
        try:
            value = make(*args)
        except _FOLDING_ERRORS as exc:
            raise ExprError(f"cannot fold this constant ({type(exc).__name__})", where) from None
        if value.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
            raise ExprError("a constant subexpression is not finite (a pole or division by zero)", where)
        if value.has(sympy.I):
            raise ExprError("a constant subexpression is not real (a root or log of a negative number)", where)
        if constant and not value.is_Rational and ball is not None:
            self.balls[value] = (ball, depth)
        _check_bits(value, self.text)
        return value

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
            if op == "-":
                rhs = self.build("mul", (sympy.S.NegativeOne, rhs), sympy.Mul, self.text[:40])
            value = self.build("add", (value, rhs), sympy.Add, self.text[:40])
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
            if op == "/":
                rhs = self.build("inv", (rhs,), lambda a: sympy.Pow(a, -1), self.text[:40])
            value = self.build("mul", (value, rhs), sympy.Mul, self.text[:40])
            size = _grow(size + rsize + 1, self.text)
        return value, size

    def unary(self):
        kind, val, _ = self.peek()
        if kind == "op" and val in ("-", "+"):
            self.take()
            self.enter()
            value, size = self.unary()
            self.depth -= 1
            if val == "-":
                value = self.build("mul", (sympy.S.NegativeOne, value), sympy.Mul, self.text[:40])
            return value, size + 1
        return self.power()

    def power(self):
        base, bsize = self.atom()
        kind, val, pos = self.peek()
        if kind == "op" and val in ("^", "**"):
            self.take()
            self.enter()
            exponent, esize = self.unary()
            self.depth -= 1
            where = self.text[pos:pos + 20]
            if exponent.is_number:
                if _bits(exponent) > MAX_EXPONENT_BITS:
                    raise ExprError(f"a constant exponent may have at most {MAX_EXPONENT_BITS} bits", where)
                ball, _ = self.ball(exponent, where)
                if not abs(ball) <= MAX_EXPONENT:
                    raise ExprError(f"exponent {str(exponent)[:40]} is outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]"
                                    " (or too close to its ends to decide)", where)
                # estimate before computing: an exact power of a big number is computed eagerly
                if _bits(base) * max(1, int(abs(ball).upper().ceil().unique_fmpz())) > MAX_NUMBER_BITS:
                    raise ExprError(f"a number in this power would exceed {MAX_NUMBER_BITS} bits", where)
                if base == 0 and not ball > 0:
                    raise ExprError("0 raised to a non-positive power", where)
            value = self.build("pow", (base, exponent), sympy.Pow, where)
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
            return self.inline(fn, args[0]), grown
        if name in BUILTINS:
            arity, make = BUILTINS[name]
            if len(args) != arity:
                raise ExprError(f"function {name!r} takes {arity} argument{'s' if arity > 1 else ''},"
                                f" given {len(args)}", name)
            if name == "DIST":  # (1 - cos t) / 2, built one guarded operation at a time
                c = self.build("cos", (args[0],), sympy.cos, name)
                d = self.build("add", (sympy.S.One, self.build("mul", (sympy.S.NegativeOne, c), sympy.Mul, name)),
                               sympy.Add, name)
                return self.build("mul", (sympy.Rational(1, 2), d), sympy.Mul, name), _grow(size, self.text)
            op = {"sqrt": "sqrt", "abs": "abs"}.get(name, name)
            return self.build(op, tuple(args), make, name), _grow(size, self.text)
        raise ExprError(f"unknown function {name!r}{_suggest(name, sorted(set(BUILTINS) | set(self.scope.functions)))}",
                        name)

    def inline(self, fn: UserFunction, arg):
        """The body of `fn` with its parameter bound to `arg`: the body's text is parsed again, so every
        constant it makes from `arg` goes through the same checks as one written out."""
        if fn.scope is None:  # built by hand, not by make_function
            try:
                return fn.body.xreplace({fn.param: arg})
            except _FOLDING_ERRORS as exc:
                raise ExprError(f"cannot fold this constant ({type(exc).__name__})", fn.name) from None
        if self.nesting >= MAX_FUNCTION_NESTING:
            raise ExprError(f"functions call each other more than {MAX_FUNCTION_NESTING} levels deep", fn.name)
        inner = Scope(symbols={"x": arg}, constants=fn.scope.constants, functions=fn.scope.functions)
        try:
            value, _ = _Parser(fn.text, inner, self.nesting + 1, self.balls).parse()
        except ExprError as exc:
            message = exc.message if exc.message.startswith("in ") else f"in {fn.name}(...): {exc.message}"
            raise ExprError(message, exc.text) from None
        return value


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


@lru_cache(maxsize=1 << 16)
def _scale(value) -> int:
    """The largest |log2| of a nonzero rational inside `value`, about (0 if there is none)."""
    if value.is_Rational:
        p, q = abs(int(value.p)), int(value.q)
        return abs(p.bit_length() - q.bit_length()) if p else 0
    if not value.args:
        return 0
    return max((_scale(a) for a in value.args), default=0)


MAX_SCALE = 1000  # 2^1000 ~ 1e301: a constant of an expression beyond that (or a nonzero one below 1e-301) has no
# float to run on (floats stop near 1.8e308; the engines and the simulator evaluate in them)


def _check_bits(value, text: str) -> None:
    if _bits(value) > MAX_NUMBER_BITS:
        raise ExprError(f"a number in this expression exceeds {MAX_NUMBER_BITS} bits", text[:40])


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
    try:
        expr, size = _Parser(text, scope).parse()
    except ExprError:
        raise
    except _FOLDING_ERRORS as exc:  # RecursionError: sympy's own recursion on a deep tree
        raise ExprError(f"cannot build this expression ({type(exc).__name__}: {str(exc)[:60]})", text[:40]) from None
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExprError("expression is not finite (it divides by zero or overflows)", text[:40])
    if _scale(expr) > MAX_SCALE:
        raise ExprError("a number of this expression is beyond about 1e301 in magnitude (or a nonzero one below "
                        "1e-301): the engines evaluate in floats, which stop near 1.8e308", text[:40])
    return expr, size


def make_function(name: str, text: str, scope: Scope) -> UserFunction:
    """Build a `[functions]` entry: an expression in the reserved name x."""
    x = sympy.Symbol("x", real=True)
    inner = Scope(symbols={"x": x}, constants=scope.constants, functions=scope.functions)
    body, size = parse_sized(text, inner)
    uses = sum(1 for kind, val, _ in _tokenize(text) if kind == "name" and val == "x")
    return UserFunction(name=name, param=x, body=body, size=size, uses=max(uses, 1), text=text, scope=scope)
