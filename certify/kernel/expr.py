"""The kernel's own reader of the spec expression language, producing exact tuple trees.

    expr := term (("+" | "-") term)*      term := unary (("*" | "/") unary)*
    unary := ("-" | "+") unary | power     power := atom (("^" | "**") unary)?   (right-assoc., -x^2 = -(x^2))
    atom := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"

Trees: ("num", Fraction) | ("pi",) | ("var", name) | ("neg", a) | (op, a, b) for op in add sub mul div pow
| ("call", fname, (arg, ...)).  Constants and `[functions]` are inlined; nothing is evaluated as Python.
"""

from __future__ import annotations

import re
from fractions import Fraction

from certify.kernel.balls import DomainError, Tape  # noqa: F401  (the expression language in one import)
from certify.kernel.calculus import derivative, free_vars, simplify, substitute  # noqa: F401

Node = tuple
MAX_TEXT, MAX_DEPTH, MAX_EXPONENT, MAX_SIZE, MAX_DIGITS, MAX_DECIMAL_EXPONENT = 4000, 60, 100, 20000, 60, 300
BUILTINS = {"sin": 1, "cos": 1, "tan": 1, "exp": 1, "log": 1, "sqrt": 1, "abs": 1, "atan2": 2, "DIST": 1, "bump": 1}
_TOKEN = re.compile(r"[ \t\r\n]*(?:(?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
                    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<op>\*\*|[-+*/^(),]))")
_BINARY = {"+": "add", "-": "sub", "*": "mul", "/": "div"}


class ExprError(ValueError):
    """Text outside the expression language."""

    def __init__(self, message: str, text: str = ""):
        super().__init__(f"{message} (in {text!r})" if text else message)
        self.text = text


def const_fraction(node: Node) -> Fraction | None:
    """The exact value of a node built from numbers by + - * / and integer powers, else None."""
    op = node[0]
    if op == "num":
        return node[1]
    if op == "neg":
        a = const_fraction(node[1])
        return None if a is None else -a
    if op not in ("add", "sub", "mul", "div", "pow"):
        return None
    a, b = const_fraction(node[1]), const_fraction(node[2])
    if a is None or b is None or (op == "div" and b == 0):
        return None
    if op == "pow":
        ok = b.denominator == 1 and abs(b) <= MAX_EXPONENT and (a != 0 or b > 0)
        return a ** int(b) if ok else None
    return a + b if op == "add" else a - b if op == "sub" else a * b if op == "mul" else a / b


def node_size(node: Node) -> int:
    """Number of nodes of the tree, shared subtrees counted each time they occur."""
    children = node[2] if node[0] == "call" else [a for a in node[1:] if isinstance(a, tuple)]
    return 1 + sum(node_size(a) for a in children)


class _Parser:
    def __init__(self, text: str, variables, constants, functions):
        self.text, self.variables, self.constants, self.functions = text, variables, constants, functions
        self.tokens, pos, end = [], 0, len(text.rstrip(" \t\r\n"))
        while pos < end:
            m = _TOKEN.match(text, pos)
            if not m or m.lastgroup is None:
                raise ExprError(f"unexpected character {text[pos:].lstrip(' ')[:1]!r}", text[pos:pos + 20])
            self.tokens.append((m.lastgroup, m.group(m.lastgroup), m.start(m.lastgroup)))
            pos = m.end()
        self.tokens.append(("end", "", len(text)))
        self.i, self.depth = 0, 0
        self.sizes: dict = {}

    def peek(self, *ops: str) -> bool:
        kind, val, _ = self.tokens[self.i]
        return kind == "op" and val in ops

    def take(self):
        self.i += 1
        return self.tokens[self.i - 1]

    def fail(self, message: str, pos: int | None = None):
        raise ExprError(message, self.text[:40] if pos is None else self.text[pos:pos + 20])

    def expect(self, op: str):
        kind, val, pos = self.take()
        if kind != "op" or val != op:
            self.fail(f"expected {op!r} but found {val or 'end of text'!r}", pos)

    def nested(self, parse):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(f"expression nests deeper than {MAX_DEPTH} levels")
        out = parse()
        self.depth -= 1
        return out

    def grow(self, size: int) -> int:
        return size if size <= MAX_SIZE else self.fail(f"expression grows beyond {MAX_SIZE} nodes")

    def parse(self):
        node, _ = self.expr()
        kind, val, pos = self.tokens[self.i]
        if kind != "end":
            self.fail(f"unexpected {val!r} after a complete expression", pos)
        return node

    def binary(self, ops, operand):
        node, size = operand()
        while self.peek(*ops):
            op = _BINARY[self.take()[1]]
            rhs, rsize = operand()
            if op == "div" and const_fraction(rhs) == 0:
                self.fail("division by zero")
            node, size = (op, node, rhs), self.grow(size + rsize + 1)
        return node, size

    def expr(self):
        return self.nested(lambda: self.binary("+-", lambda: self.binary("*/", self.unary)))

    def unary(self):
        if not self.peek("-", "+"):
            return self.power()
        sign = self.take()[1]
        node, size = self.nested(self.unary)
        return (("neg", node) if sign == "-" else node), size + 1

    def power(self):
        base, bsize = self.atom()
        if not self.peek("^", "**"):
            return base, bsize
        pos = self.take()[2]
        exponent, esize = self.nested(self.unary)
        value = const_fraction(exponent)
        if value is not None and abs(value) > MAX_EXPONENT:
            self.fail(f"exponent {value} is outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]", pos)
        if const_fraction(base) == 0 and value is not None and value <= 0:
            self.fail("0 raised to a non-positive power", pos)
        return ("pow", base, exponent), self.grow(bsize + esize + 1)

    def atom(self):
        kind, val, pos = self.take()
        if kind == "num":
            mantissa, _, exponent = val.lower().partition("e")
            if len(mantissa.replace(".", "").lstrip("0")) > MAX_DIGITS:
                raise ExprError(f"number has more than {MAX_DIGITS} digits", val)
            if exponent and abs(int(exponent)) > MAX_DECIMAL_EXPONENT:
                raise ExprError(f"number is out of range (|exponent| > {MAX_DECIMAL_EXPONENT})", val)
            return ("num", Fraction(val)), 1
        if kind == "op" and val == "(":
            node = self.nested(self.expr)
            self.expect(")")
            return node
        if kind != "name":
            self.fail(f"unexpected {val or 'end of text'!r}", pos)
        if self.peek("("):
            return self.call(val)
        if val in self.variables:
            return ("var", val), 1
        if val in self.constants:
            return ("num", Fraction(self.constants[val])), 1
        if val == "pi":
            return ("pi",), 1
        known = val in BUILTINS or val in self.functions
        raise ExprError(f"function {val!r} used without arguments" if known else f"unknown name {val!r}", val)

    def call(self, name: str):
        self.expect("(")
        args: list = []
        size = 1
        while not (self.peek(")") and not args):
            arg, asize = self.expr()
            args.append(arg)
            size += asize
            if not self.peek(","):
                break
            self.take()
        self.expect(")")
        if name in self.functions:
            if len(args) != 1:
                raise ExprError(f"function {name!r} takes 1 argument, given {len(args)}", name)
            param, body = self.functions[name]
            self.sizes.setdefault(name, node_size(body))
            return substitute(body, param, args[0]), self.grow(size + self.sizes[name])
        if name not in BUILTINS:
            raise ExprError(f"unknown function {name!r}", name)
        if len(args) != BUILTINS[name]:
            raise ExprError(f"function {name!r} takes {BUILTINS[name]} argument(s), given {len(args)}", name)
        return ("call", name, tuple(args)), self.grow(size)


def parse(text: str, variables, constants, functions) -> Node:
    """Read `text` into a tree over the names `variables`; raise ExprError for anything outside the language."""
    if not isinstance(text, str):
        raise ExprError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_TEXT:
        raise ExprError(f"expression is longer than {MAX_TEXT} characters", text[:40])
    if not text.strip(" \t\r\n"):
        raise ExprError("empty expression", text)
    return _Parser(text, variables, constants, functions).parse()
