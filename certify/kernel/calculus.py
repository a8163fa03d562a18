"""Symbolic calculus on the kernel's expression trees: simplifying constructors, d/dx, periodicity.

Besides the reader's nodes, derivatives use two internal nodes:
("bumpd", n, a) is bump^(n)(a) (n >= 1) and ("sign", a) is the derivative of abs at a.
The simplifications only drop terms that vanish identically (0 * a, a + 0, a^1, ...);
the checks that need differentiability evaluate the undifferentiated expressions in the
"smooth" mode of certify.kernel.balls, so no dropped term can hide a singularity.
"""

from __future__ import annotations

from fractions import Fraction

Node = tuple

ZERO: Node = ("num", Fraction(0))
ONE: Node = ("num", Fraction(1))
TWO: Node = ("num", Fraction(2))
EXACT_POWER_CAP = 100


def num(value) -> Node:
    return ("num", Fraction(value))


def _is(node: Node, value: int) -> bool:
    return node[0] == "num" and node[1] == value


def neg(a: Node) -> Node:
    if a[0] == "num":
        return num(-a[1])
    if a[0] == "neg":
        return a[1]
    return ("neg", a)


def add(a: Node, b: Node) -> Node:
    if a[0] == "num" and b[0] == "num":
        return num(a[1] + b[1])
    if _is(a, 0):
        return b
    if _is(b, 0):
        return a
    return ("add", a, b)


def sub(a: Node, b: Node) -> Node:
    if a[0] == "num" and b[0] == "num":
        return num(a[1] - b[1])
    if _is(b, 0):
        return a
    if _is(a, 0):
        return neg(b)
    return ("sub", a, b)


def mul(a: Node, b: Node) -> Node:
    if a[0] == "num" and b[0] == "num":
        return num(a[1] * b[1])
    if _is(a, 0) or _is(b, 0):
        return ZERO
    if _is(a, 1):
        return b
    if _is(b, 1):
        return a
    if _is(a, -1):
        return neg(b)
    if _is(b, -1):
        return neg(a)
    return ("mul", a, b)


def div(a: Node, b: Node) -> Node:
    if a[0] == "num" and b[0] == "num" and b[1] != 0:
        return num(a[1] / b[1])
    if _is(b, 1):
        return a
    if _is(a, 0) and not _is(b, 0):
        return ZERO
    return ("div", a, b)


def power(a: Node, b: Node) -> Node:
    if _is(b, 1):
        return a
    if _is(b, 0):
        return ONE
    if (a[0] == "num" and b[0] == "num" and b[1].denominator == 1
            and abs(b[1]) <= EXACT_POWER_CAP and (a[1] != 0 or b[1] > 0)):
        return num(a[1] ** int(b[1]))
    return ("pow", a, b)


def call(name: str, *args: Node) -> Node:
    return ("call", name, tuple(args))


_BUILD = {"neg": neg, "add": add, "sub": sub, "mul": mul, "div": div, "pow": power}


def simplify(node: Node, memo: dict | None = None) -> Node:
    """The same function, rebuilt with the simplifying constructors."""
    memo = {} if memo is None else memo
    key = id(node)
    if key in memo:
        return memo[key][1]
    op = node[0]
    if op in ("num", "pi", "var"):
        out = node
    elif op == "call":
        out = ("call", node[1], tuple(simplify(a, memo) for a in node[2]))
    elif op == "bumpd":
        out = ("bumpd", node[1], simplify(node[2], memo))
    elif op == "sign":
        out = ("sign", simplify(node[1], memo))
    else:
        out = _BUILD[op](*(simplify(a, memo) for a in node[1:]))
    memo[key] = (node, out)
    return out


def depends(node: Node, var: str, memo: dict | None = None) -> bool:
    """Whether `var` occurs in the tree."""
    memo = {} if memo is None else memo
    key = id(node)
    if key in memo:
        return memo[key][1]
    op = node[0]
    if op == "var":
        out = node[1] == var
    elif op in ("num", "pi"):
        out = False
    elif op == "call":
        out = any(depends(a, var, memo) for a in node[2])
    elif op == "bumpd":
        out = depends(node[2], var, memo)
    else:
        out = any(depends(a, var, memo) for a in node[1:])
    memo[key] = (node, out)
    return out


def derivative(node: Node, var: str, memo: dict | None = None) -> Node:
    """d node / d var, by the rules of calculus; bump^(n)' = bump^(n+1), DIST' = sin / 2."""
    memo = {} if memo is None else memo
    dmemo: dict = {}

    def d(e: Node) -> Node:
        key = id(e)
        if key in memo:
            return memo[key][1]
        out = _d(e)
        memo[key] = (e, out)
        return out

    def _d(e: Node) -> Node:
        op = e[0]
        if op in ("num", "pi", "sign"):
            return ZERO
        if op == "var":
            return ONE if e[1] == var else ZERO
        if op == "neg":
            return neg(d(e[1]))
        if op in ("add", "sub"):
            return (add if op == "add" else sub)(d(e[1]), d(e[2]))
        if op == "mul":
            a, b = e[1], e[2]
            return add(mul(d(a), b), mul(a, d(b)))
        if op == "div":
            a, b = e[1], e[2]
            return sub(div(d(a), b), div(mul(a, d(b)), power(b, TWO)))
        if op == "pow":
            a, b = e[1], e[2]
            if not depends(b, var, dmemo):
                return mul(mul(b, power(a, sub(b, ONE))), d(a))
            return mul(e, add(mul(d(b), call("log", a)), div(mul(b, d(a)), a)))
        if op == "bumpd":
            return mul(("bumpd", e[1] + 1, e[2]), d(e[2]))
        name, args = e[1], e[2]
        a = args[0]
        da = d(a)
        if name == "atan2":
            y, x = args
            return div(sub(mul(x, d(y)), mul(y, d(x))), add(power(x, TWO), power(y, TWO)))
        if _is(da, 0):
            return ZERO
        inner = {
            "sin": lambda: call("cos", a),
            "cos": lambda: neg(call("sin", a)),
            "tan": lambda: add(ONE, power(call("tan", a), TWO)),
            "exp": lambda: e,
            "log": lambda: div(ONE, a),
            "sqrt": lambda: div(ONE, mul(TWO, e)),
            "abs": lambda: ("sign", a),
            "DIST": lambda: div(call("sin", a), TWO),
            "bump": lambda: ("bumpd", 1, a),
        }[name]()
        return mul(inner, da)

    return d(node)


def periodic(node: Node, var: str) -> bool:
    """A sufficient, syntactic test that node is 2*pi-periodic in var.

    True when every occurrence of var lies in an argument A of sin, cos, tan or DIST
    whose derivative dA/dvar simplifies to an integer constant (A(var + 2 pi) = A + 2 pi n),
    or in sub-terms built from such occurrences.
    """
    memo: dict = {}

    def per(e: Node) -> bool:
        key = id(e)
        if key in memo:
            return memo[key][1]
        out = _per(e)
        memo[key] = (e, out)
        return out

    def _per(e: Node) -> bool:
        op = e[0]
        if not depends(e, var):
            return True
        if op == "var":
            return False
        if op == "call":
            if e[1] in ("sin", "cos", "tan", "DIST"):
                slope = simplify(derivative(e[2][0], var))
                if slope[0] == "num" and slope[1].denominator == 1:
                    return True
            return all(per(a) for a in e[2])
        if op == "bumpd":
            return per(e[2])
        return all(per(a) for a in e[1:])

    return per(node)


def nonnegative(node: Node) -> bool:
    """A sufficient, syntactic test that node >= 0 wherever it is defined.

    Even integer powers, DIST, abs, sqrt, exp, bump, pi and numbers >= 0, closed under
    + * / and positive-exponent powers of such terms.
    """
    op = node[0]
    if op == "num":
        return node[1] >= 0
    if op == "pi":
        return True
    if op in ("add", "mul", "div"):
        return nonnegative(node[1]) and nonnegative(node[2])
    if op == "pow":
        exponent = node[2]
        if exponent[0] == "num" and exponent[1].denominator == 1 and exponent[1] % 2 == 0:
            return True
        return nonnegative(node[1])
    if op == "call":
        return node[1] in ("DIST", "abs", "sqrt", "exp", "bump")
    return False
