"""Symbolic calculus on the kernel's expression trees: simplifying constructors, d/dx, rewriting, syntactic tests.

Besides the reader's nodes, derivatives use ("bumpd", n, a) = bump^(n)(a) and ("sign", a) = abs'(a).
Simplification drops only identically vanishing terms (0 * a, a + 0, a^1, ...).
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

Node = tuple
LEAVES = ("num", "pi", "var")
TRIG = ("sin", "cos", "tan", "DIST")
PI_KEY = "@pi"  # the key of pi in affine forms (no variable can be named so)


def num(value) -> Node:
    return ("num", Fraction(value))


ZERO, ONE, TWO = num(0), num(1), num(2)


def _is(node: Node, value) -> bool:
    return node[0] == "num" and node[1] == value


def neg(a):
    return num(-a[1]) if a[0] == "num" else a[1] if a[0] == "neg" else ("neg", a)


def add(a, b):
    if a[0] == "num" and b[0] == "num":
        return num(a[1] + b[1])
    return b if _is(a, 0) else a if _is(b, 0) else ("add", a, b)


def sub(a, b):
    if a[0] == "num" and b[0] == "num":
        return num(a[1] - b[1])
    return a if _is(b, 0) else neg(b) if _is(a, 0) else ("sub", a, b)


def mul(a, b):
    if a[0] == "num" and b[0] == "num":
        return num(a[1] * b[1])
    if _is(a, 0) or _is(b, 0):
        return ZERO
    for one, other in ((a, b), (b, a)):
        if _is(one, 1):
            return other
        if _is(one, -1):
            return neg(other)
    return ("mul", a, b)


def div(a, b):
    if a[0] == "num" and b[0] == "num" and b[1] != 0:
        return num(a[1] / b[1])
    return a if _is(b, 1) else ZERO if _is(a, 0) and not _is(b, 0) else ("div", a, b)


def power(a, b):
    if _is(b, 1) or _is(b, 0):
        return a if _is(b, 1) else ONE
    if a[0] == b[0] == "num" and b[1].denominator == 1 and abs(b[1]) <= 100 and (a[1] != 0 or b[1] > 0):
        return num(a[1] ** int(b[1]))
    return ("pow", a, b)


def call(name: str, *args: Node) -> Node:
    return ("call", name, tuple(args))


_BUILD: dict[str, Callable[..., Node]] = {"neg": neg, "add": add, "sub": sub, "mul": mul, "div": div, "pow": power}


def kids(node: Node) -> tuple:
    op = node[0]
    return () if op in LEAVES else node[2] if op == "call" else node[2:] if op == "bumpd" else node[1:]


def remake(node: Node, new: list) -> Node:
    op = node[0]
    return node if op in LEAVES else ("call", node[1], tuple(new)) if op == "call" else (
        ("bumpd", node[1], new[0]) if op == "bumpd" else (op, *new))


def fold(node: Node, fn, memo: dict | None = None):
    """fn(node, [fold of each child]) bottom-up; each shared subtree is visited once."""
    memo = {} if memo is None else memo
    key = id(node)
    if key not in memo:
        memo[key] = (node, fn(node, [fold(k, fn, memo) for k in kids(node)]))
    return memo[key][1]


def _build(node: Node, new: list) -> Node:
    return _BUILD[node[0]](*new) if node[0] in _BUILD else remake(node, new)


def simplify(node: Node) -> Node:
    """The same function, rebuilt with the simplifying constructors."""
    return fold(node, _build)


def substitute(node: Node, name: str, value: Node) -> Node:
    """node with every ("var", name) replaced by value."""
    return fold(node, lambda n, new: value if n == ("var", name) else remake(n, new))


def free_vars(node: Node, memo: dict | None = None) -> frozenset:
    """The names of the variables the tree mentions."""
    return fold(node, lambda n, new: frozenset((n[1],)) if n[0] == "var" else frozenset().union(*new), memo)


def derivative(node: Node, var: str) -> Node:
    """d node / d var by the rules of calculus; bump^(n)' = bump^(n+1), DIST' = sin / 2."""
    fv: dict = {}

    def d(e: Node, de: list) -> Node:
        op = e[0]
        if op in LEAVES or op == "sign":
            return ONE if e == ("var", var) else ZERO
        if op in ("neg", "add", "sub"):
            return _BUILD[op](*de)
        a = e[2] if op == "bumpd" else e[1] if op != "call" else e[2][0]
        if op == "mul":
            return add(mul(de[0], e[2]), mul(a, de[1]))
        if op == "div":
            return sub(div(de[0], e[2]), div(mul(a, de[1]), power(e[2], TWO)))
        if op == "pow":
            b = e[2]
            if var not in free_vars(b, fv):
                return mul(mul(b, power(a, sub(b, ONE))), de[0])
            return mul(e, add(mul(de[1], call("log", a)), div(mul(b, de[0]), a)))
        if op == "bumpd":
            return mul(("bumpd", e[1] + 1, a), de[0])
        if e[1] == "atan2":
            y, x = e[2]
            return div(sub(mul(x, de[0]), mul(y, de[1])), add(power(x, TWO), power(y, TWO)))
        if _is(de[0], 0):
            return ZERO
        outer = {"sin": lambda: call("cos", a), "cos": lambda: neg(call("sin", a)),
                 "tan": lambda: add(ONE, power(call("tan", a), TWO)), "exp": lambda: e,
                 "log": lambda: div(ONE, a), "sqrt": lambda: div(ONE, mul(TWO, e)), "abs": lambda: ("sign", a),
                 "DIST": lambda: div(call("sin", a), TWO), "bump": lambda: ("bumpd", 1, a)}[e[1]]()
        return mul(outer, de[0])

    return fold(node, d)


def integer_slope(node: Node, var: str) -> bool:
    slope = simplify(derivative(node, var))
    return slope[0] == "num" and slope[1].denominator == 1


def periodic(node: Node, var: str) -> bool:
    """Sufficient, syntactic: every occurrence of var lies in sin, cos, tan or DIST of A with dA/dvar an integer."""
    fv: dict = {}
    return fold(node, lambda n, new: var not in free_vars(n, fv) or (n[0] != "var" and (
        (n[0] == "call" and n[1] in TRIG and integer_slope(n[2][0], var)) or all(new))))


def nonnegative(node: Node) -> bool:
    """Sufficient, syntactic: node >= 0 where defined (even powers, DIST, abs, sqrt, exp, bump, pi, numbers >= 0)."""
    op = node[0]
    if op in ("num", "pi"):
        return op == "pi" or node[1] >= 0
    if op in ("add", "mul", "div"):
        return nonnegative(node[1]) and nonnegative(node[2])
    if op == "pow":
        e = node[2]
        return (e[0] == "num" and e[1].denominator == 1 and e[1] % 2 == 0) or nonnegative(node[1])
    return op == "call" and node[1] in ("DIST", "abs", "sqrt", "exp", "bump")


def affine(node: Node, memo: dict | None = None):
    """{name: coefficient, "": constant} when node is affine with rational coefficients (pi as a name), else None."""

    def form(n, new):
        op = n[0]
        if op in ("num", "var", "pi"):  # pi is a constant symbol: t + pi - t - pi collapses to 0
            return {"": n[1]} if op == "num" else {PI_KEY if op == "pi" else n[1]: Fraction(1)}
        if None in new or op not in ("neg", "add", "sub", "mul", "div"):
            return None
        if op in ("neg", "add", "sub"):
            out = {k: -v for k, v in new[0].items()} if op == "neg" else dict(new[0])
            for k, v in (new[1].items() if op != "neg" else ()):
                out[k] = out.get(k, 0) + (v if op == "add" else -v)
            return out
        a, b = new
        const = [f.get("", 0) if set(f) <= {""} else None for f in new]
        if op == "div":
            return {k: v / const[1] for k, v in a.items()} if const[1] else None
        if const[0] is not None or const[1] is not None:
            scale, other = (const[0], b) if const[0] is not None else (const[1], a)
            return {k: v * scale for k, v in other.items()}
        return None

    return fold(node, form, memo)


def collapse(node: Node) -> Node:
    """The same function with every affine sub-expression written in lowest terms (t1 + s - t1 becomes s)."""
    amemo: dict = {}

    def rewrite(n, new):
        f = None if n[0] in LEAVES else affine(n, amemo)
        if f is None:
            return _build(n, new)
        out = num(f.get("", 0))
        for name in sorted(k for k in f if k and f[k]):
            out = add(out, mul(num(f[name]), ("pi",) if name == PI_KEY else ("var", name)))
        return out

    return fold(node, rewrite)
