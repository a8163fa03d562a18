"""The kernel's own reader of the spec expression language, producing exact tuple trees.

Grammar (precedence low to high; `^` and `**` are right-associative, -x^2 = -(x^2)):

    expr  := term (("+" | "-") term)*
    term  := unary (("*" | "/") unary)*
    unary := ("-" | "+") unary | power
    power := atom (("^" | "**") unary)?
    atom  := NUMBER | NAME | NAME "(" expr ("," expr)* ")" | "(" expr ")"

The tree (a published interface, also read by the sums-of-squares checker):

    ("num", Fraction) | ("pi",) | ("var", name) | ("neg", a) | ("add", a, b)
    | ("sub", a, b) | ("mul", a, b) | ("div", a, b) | ("pow", a, b)
    | ("call", fname, (arg, ...))     fname in BUILTINS

Constants are inlined as ("num", value) and the spec's `[functions]` are inlined by
substituting their argument for `x`.  Only ASCII numbers, names, the operators above,
parentheses and commas are tokens; every name must resolve; the resource caps are the
ones of the spec loader.  Nothing is ever evaluated as Python.
"""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Mapping, Union

Node = tuple
Number = Union[int, Fraction]

MAX_TEXT = 4000
MAX_DEPTH = 60
MAX_EXPONENT = 100
MAX_SIZE = 20000
MAX_NUMBER_DIGITS = 60
MAX_DECIMAL_EXPONENT = 300

BUILTINS: dict[str, int] = {"sin": 1, "cos": 1, "tan": 1, "exp": 1, "log": 1, "sqrt": 1,
                            "abs": 1, "atan2": 2, "DIST": 1, "bump": 1}


class ExprError(ValueError):
    """Text outside the expression language; `text` is the offending fragment."""

    def __init__(self, message: str, text: str = ""):
        super().__init__(f"{message} (in {text!r})" if text else message)
        self.text = text


_TOKEN = re.compile(
    r"[ \t\r\n]*(?:(?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z_0-9]*)|(?P<op>\*\*|[-+*/^(),]))"
)


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens, pos, end = [], 0, len(text.rstrip(" \t\r\n"))
    while pos < end:
        m = _TOKEN.match(text, pos)
        if not m or m.lastgroup is None:
            raise ExprError(f"unexpected character {text[pos:].lstrip(' ')[:1]!r}", text[pos:pos + 20])
        tokens.append((m.lastgroup, m.group(m.lastgroup), m.start(m.lastgroup)))
        pos = m.end()
    tokens.append(("end", "", len(text)))
    return tokens


def _number(text: str) -> Fraction:
    mantissa, _, exponent = text.lower().partition("e")
    if len(mantissa.replace(".", "").lstrip("0")) > MAX_NUMBER_DIGITS:
        raise ExprError(f"number has more than {MAX_NUMBER_DIGITS} digits", text)
    if exponent and abs(int(exponent)) > MAX_DECIMAL_EXPONENT:
        raise ExprError(f"number is out of range (|exponent| > {MAX_DECIMAL_EXPONENT})", text)
    return Fraction(text)


def const_fraction(node: Node) -> Fraction | None:
    """The exact value of a node built from numbers by + - * / and integer powers, else None."""
    op = node[0]
    if op == "num":
        return node[1]
    if op == "neg":
        a = const_fraction(node[1])
        return None if a is None else -a
    if op in ("add", "sub", "mul", "div", "pow"):
        a, b = const_fraction(node[1]), const_fraction(node[2])
        if a is None or b is None:
            return None
        if op == "add":
            return a + b
        if op == "sub":
            return a - b
        if op == "mul":
            return a * b
        if op == "div":
            return None if b == 0 else a / b
        if b.denominator == 1 and abs(b) <= MAX_EXPONENT and (a != 0 or b > 0):
            return a ** int(b)
    return None


def node_size(node: Node) -> int:
    """Number of nodes of the tree (shared subtrees counted each time they occur)."""
    if node[0] == "call":
        return 1 + sum(node_size(a) for a in node[2])
    return 1 + sum(node_size(a) for a in node[1:] if isinstance(a, tuple))


def substitute(node: Node, name: str, value: Node) -> Node:
    """node with every ("var", name) replaced by value."""
    op = node[0]
    if op == "var":
        return value if node[1] == name else node
    if op in ("num", "pi"):
        return node
    if op == "call":
        return ("call", node[1], tuple(substitute(a, name, value) for a in node[2]))
    return (op,) + tuple(substitute(a, name, value) for a in node[1:])


def free_vars(node: Node) -> frozenset[str]:
    """The names of the variables the tree mentions."""
    op = node[0]
    if op == "var":
        return frozenset((node[1],))
    if op in ("num", "pi"):
        return frozenset()
    children = node[2] if op == "call" else node[1:]
    out: frozenset[str] = frozenset()
    for child in children:
        if isinstance(child, tuple):
            out |= free_vars(child)
    return out


class _Parser:
    def __init__(self, text: str, variables, constants, functions):
        self.text, self.variables, self.constants, self.functions = text, variables, constants, functions
        self.tokens = _tokenize(text)
        self.i = 0
        self.depth = 0
        self.sizes: dict[str, int] = {}

    def peek_op(self, *ops: str) -> bool:
        kind, val, _ = self.tokens[self.i]
        return kind == "op" and val in ops

    def take(self):
        tok = self.tokens[self.i]
        self.i += 1
        return tok

    def expect(self, op: str):
        kind, val, pos = self.take()
        if kind != "op" or val != op:
            raise ExprError(f"expected {op!r} but found {val or 'end of text'!r}", self.text[pos:pos + 20])

    def enter(self):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise ExprError(f"expression nests deeper than {MAX_DEPTH} levels", self.text[:40])

    def grow(self, size: int) -> int:
        if size > MAX_SIZE:
            raise ExprError(f"expression grows beyond {MAX_SIZE} nodes", self.text[:40])
        return size

    def parse(self):
        node, _ = self.expr()
        kind, val, pos = self.tokens[self.i]
        if kind != "end":
            raise ExprError(f"unexpected {val!r} after a complete expression", self.text[pos:pos + 20])
        return node

    def expr(self):
        self.enter()
        node, size = self.term()
        while self.peek_op("+", "-"):
            op = "add" if self.take()[1] == "+" else "sub"
            rhs, rsize = self.term()
            node, size = (op, node, rhs), self.grow(size + rsize + 1)
        self.depth -= 1
        return node, size

    def term(self):
        node, size = self.unary()
        while self.peek_op("*", "/"):
            op = "mul" if self.take()[1] == "*" else "div"
            rhs, rsize = self.unary()
            if op == "div" and const_fraction(rhs) == 0:
                raise ExprError("division by zero", self.text[:40])
            node, size = (op, node, rhs), self.grow(size + rsize + 1)
        return node, size

    def unary(self):
        if self.peek_op("-", "+"):
            sign = self.take()[1]
            self.enter()
            node, size = self.unary()
            self.depth -= 1
            return (("neg", node) if sign == "-" else node), size + 1
        return self.power()

    def power(self):
        base, bsize = self.atom()
        if not self.peek_op("^", "**"):
            return base, bsize
        pos = self.take()[2]
        self.enter()
        exponent, esize = self.unary()
        self.depth -= 1
        value = const_fraction(exponent)
        if value is not None and abs(value) > MAX_EXPONENT:
            raise ExprError(f"exponent {value} is outside [-{MAX_EXPONENT}, {MAX_EXPONENT}]",
                            self.text[pos:pos + 20])
        if const_fraction(base) == 0 and value is not None and value <= 0:
            raise ExprError("0 raised to a non-positive power", self.text[pos:pos + 20])
        return ("pow", base, exponent), self.grow(bsize + esize + 1)

    def atom(self):
        kind, val, pos = self.take()
        if kind == "num":
            return ("num", _number(val)), 1
        if kind == "op" and val == "(":
            self.enter()
            node = self.expr()
            self.depth -= 1
            self.expect(")")
            return node
        if kind == "name":
            if self.peek_op("("):
                return self.call(val)
            return self.name(val)
        raise ExprError(f"unexpected {val or 'end of text'!r}", self.text[pos:pos + 20])

    def name(self, name: str):
        if name in self.variables:
            return ("var", name), 1
        if name in self.constants:
            return ("num", Fraction(self.constants[name])), 1
        if name == "pi":
            return ("pi",), 1
        if name in BUILTINS or name in self.functions:
            raise ExprError(f"function {name!r} used without arguments", name)
        raise ExprError(f"unknown name {name!r}", name)

    def call(self, name: str):
        self.expect("(")
        args, size = [], 1
        if not self.peek_op(")"):
            while True:
                arg, asize = self.expr()
                args.append(arg)
                size += asize
                if not self.peek_op(","):
                    break
                self.take()
        self.expect(")")
        if name in self.functions:
            if len(args) != 1:
                raise ExprError(f"function {name!r} takes 1 argument, given {len(args)}", name)
            param, body = self.functions[name]
            if name not in self.sizes:
                self.sizes[name] = node_size(body)
            return substitute(body, param, args[0]), self.grow(size + self.sizes[name])
        if name in BUILTINS:
            if len(args) != BUILTINS[name]:
                raise ExprError(f"function {name!r} takes {BUILTINS[name]} argument(s), given {len(args)}", name)
            return ("call", name, tuple(args)), self.grow(size)
        raise ExprError(f"unknown function {name!r}", name)


def parse(text: str, variables: set[str] | frozenset[str], constants: Mapping[str, Number],
          functions: Mapping[str, tuple[str, Node]]) -> Node:
    """Read `text` into a tree; raise ExprError for anything outside the language."""
    if not isinstance(text, str):
        raise ExprError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_TEXT:
        raise ExprError(f"expression is longer than {MAX_TEXT} characters", text[:40])
    if not text.strip(" \t\r\n"):
        raise ExprError("empty expression", text)
    return _Parser(text, variables, constants, functions).parse()


# The calculus and the rigorous evaluation live beside the reader; re-exported here so
# that "the expression language" is one import for the kernel's users.
from certify.kernel.calculus import derivative, simplify  # noqa: E402
from certify.kernel.balls import DomainError, Tape  # noqa: E402

__all__ = ["Node", "ExprError", "BUILTINS", "parse", "free_vars", "const_fraction", "substitute",
           "node_size", "derivative", "simplify", "DomainError", "Tape"]
