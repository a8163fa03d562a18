"""Kernel checks of contact.complete and contact.smooth_cover (docs/certificates.md, "Contact, plan and Brockett").

Both claims are checked for every direction w of dphi(b), so they never need phi:

- contact.complete: for every b in B, sum_i c(z_i(b), b) c(z_i(b), b)^T - kappa2 I is positive
  definite (z_i: probe headings, constants or [contact] branches); with w = dphi(b) != 0,
  sum_i pi(z_i(b), b)^2 >= kappa2 |dphi(b)|^2 > 0, so some s has pi(s, b) != 0.
- contact.smooth_cover (dim B = 2, S a circle): with w = (cos a, sin a) and
  P(s; a, b) = w . c(s, b), every cell of the (a, b) tree lists branch intervals where a
  Krawczyk test gives a unique zero of D_s P and P D_s^2 P < 0 (|P| strictly concave), and
  pieces covering the rest of the circle where |P| stays below the branches' certified
  value.  Hence every global maximiser r of |P| is a branch zero: D_s P(r) = 0 and
  P D_s^2 P(r) < 0.  With w = dphi(b)/|dphi(b)|, pi = |dphi| P: Smooth Contact Cover for
  every b in B outside E_phi, with no neighbourhood of E_phi excluded.
  REFUTED ("flat"): at a point b of int B with grad phi != 0, the only maximiser s0 of
  |pi(., b)| has D_s pi(s0) = ... = D_s^(m-1) pi(s0) = 0 (m even >= 4), so D_s^2 pi(s0) = 0.
"""

from __future__ import annotations

from fractions import Fraction

from flint import arb, fmpq

from certify.kernel.balls import ENCLOSE, SMOOTH, DomainError, Tape, bounds, box_value, make, nonzero, to_fmpq
from certify.kernel.boxes import CertError, box, is_int, keys, leaves, rational, tag, vector
from certify.kernel.calculus import add, call, derivative, div, mul, num, simplify, sub
from certify.kernel.calculus import periodic as is_periodic
from certify.kernel.expr import ExprError, free_vars, substitute
from certify.kernel.navigation import check_domain

ALPHA, SIGMA = "@alpha", "@s"
MAX_ORDER = 8


# -- shared helpers (also used by certify.kernel.brockett) ---------------------------------------


def _affine(node, memo: dict):
    """{name: coefficient, "": constant} when node is affine with rational coefficients, else None."""
    key = id(node)
    if key in memo:
        return memo[key][1]
    op, out = node[0], None
    if op == "num":
        out = {"": node[1]}
    elif op == "var":
        out = {node[1]: Fraction(1)}
    elif op == "neg":
        a = _affine(node[1], memo)
        out = None if a is None else {k: -v for k, v in a.items()}
    elif op in ("add", "sub"):
        a, b = _affine(node[1], memo), _affine(node[2], memo)
        if a is not None and b is not None:
            out = dict(a)
            for k, v in b.items():
                out[k] = out.get(k, 0) + (v if op == "add" else -v)
    elif op in ("mul", "div"):
        a, b = _affine(node[1], memo), _affine(node[2], memo)
        if a is not None and b is not None:
            ca = a.get("", 0) if set(a) <= {""} else None
            cb = b.get("", 0) if set(b) <= {""} else None
            if op == "div":
                if cb is not None and cb != 0:
                    out = {k: v / cb for k, v in a.items()}
            elif ca is not None:
                out = {k: v * ca for k, v in b.items()}
            elif cb is not None:
                out = {k: v * cb for k, v in a.items()}
    memo[key] = (node, out)
    return out


def _affine_tree(form: dict):
    out = num(form.get("", 0))
    for name in sorted(k for k in form if k):
        coef = form[name]
        if coef:
            out = add(out, mul(num(coef), ("var", name)))
    return out


def collapse(node, memo: dict | None = None, amemo: dict | None = None):
    """The same function with every affine sub-expression written in lowest terms.

    Sound because an affine combination of variables with rational coefficients is the
    same function however it is written; it lets t1 + s - t1 evaluate as s over boxes.
    """
    memo = {} if memo is None else memo
    amemo = {} if amemo is None else amemo
    key = id(node)
    if key in memo:
        return memo[key][1]
    op = node[0]
    form = None if op in ("num", "var", "pi") else _affine(node, amemo)
    if form is not None:
        out = _affine_tree(form)
    elif op in ("num", "var", "pi"):
        out = node
    elif op == "call":
        out = ("call", node[1], tuple(collapse(a, memo, amemo) for a in node[2]))
    elif op == "bumpd":
        out = ("bumpd", node[1], collapse(node[2], memo, amemo))
    elif op == "sign":
        out = ("sign", collapse(node[1], memo, amemo))
    else:
        out = (op,) + tuple(collapse(a, memo, amemo) for a in node[1:])
    out = simplify(out)
    memo[key] = (node, out)
    return out


def steering_coordinate(spec) -> str:
    if len(spec.steering) != 1:
        raise CertError("contact", f"the claim is stated for one steering coordinate, the spec has {len(spec.steering)}")
    return spec.steering[0]


def hints(spec) -> tuple:
    """The [contact] branches z_i(b), read by the kernel's parser (empty when absent)."""
    table = spec.toml.get("contact", {})
    texts = table.get("branches") if isinstance(table, dict) else None
    if texts is None:
        return ()
    if not isinstance(texts, list) or not all(isinstance(t, str) for t in texts):
        raise CertError("contact", "[contact] branches is not a list of expressions")
    try:
        return tuple(spec.parse(t, spec.body) for t in texts)
    except ExprError as err:
        raise CertError("contact", f"[contact] branches: {err}") from None


def lt(a, b) -> bool:
    """a < b for certain (points, exact-endpoint intervals or arb balls)."""
    return bounds(a)[1] < bounds(b)[0]


def is_zero(v) -> bool:
    return isinstance(v, fmpq) and v == 0


def hull(values):
    los, his = zip(*(bounds(v) for v in values))
    return make(min(los), max(his))


def lower_abs(v) -> fmpq:
    """An exact lower bound of |v| (0 when v may vanish)."""
    lo, hi = bounds(v)
    if lo > 0:
        return lo
    if hi < 0:
        return -hi
    return fmpq(0)


def covers_period(items) -> bool:
    """The closed intervals [l, r] (exact rationals), shifted by multiples of 2*pi, cover the circle."""
    items = [(l, r) for l, r in items if l <= r]
    if not items:
        return False
    start = min(l for l, _ in items)
    ext = []
    for k in range(-2, 3):
        lo, hi = bounds(2 * k * arb.pi())
        # a shifted copy is shrunk to what it certainly covers
        ext += [(l + hi, r + lo) for l, r in items if l + hi <= r + lo]
    target, cur = start + bounds(2 * arb.pi())[1], start
    while cur < target:
        best = max((r for l, r in ext if l <= cur), default=None)
        if best is None or best <= cur:
            return False
        cur = best
    return True


def _periodic_shift_ok(node, name: str) -> bool:
    """node(b + 2 pi e_name) = node(b) + 2 pi m for an integer m (a heading on the circle)."""
    slope = simplify(derivative(node, name))
    return (slope[0] == "num" and slope[1].denominator == 1) or is_periodic(node, name)


def _evaluate(tape: Tape, env: dict, mode=ENCLOSE, which=None):
    try:
        return tape.run(env, mode, which)
    except DomainError as err:
        raise CertError("domain", str(err)) from None


def _env(names, bx) -> dict:
    return {name: box_value(lo, hi) for name, (lo, hi) in zip(names, bx)}


def _int_matrix(raw, n: int):
    if not isinstance(raw, list) or len(raw) != n or not all(
            isinstance(r, list) and len(r) == n and all(is_int(x) for x in r) for r in raw):
        raise CertError("format", f"transform: expected a {n}x{n} integer matrix")
    return tuple(tuple(r) for r in raw)


def _det(m) -> int:
    if len(m) == 1:
        return m[0][0]
    return sum((-1) ** j * m[0][j] * _det(tuple(r[:j] + r[j + 1:] for r in m[1:])) for j in range(len(m)))


# -- contact.complete -------------------------------------------------------------------------


def check_complete(cert: dict, spec) -> str:
    if cert["verdict"] != "PROVED":
        raise CertError("format", "contact.complete has no REFUTED form")
    ev = keys(cert["evidence"], {"probes", "kappa2", "domain", "tree"}, "evidence")
    s = steering_coordinate(spec)
    n, zs = len(spec.body), hints(spec)
    kappa2 = rational(ev["kappa2"], "kappa2")
    if kappa2 <= 0:
        raise CertError("complete", "kappa2 must be > 0")
    probes = ev["probes"]
    if not isinstance(probes, list) or not probes or len(probes) > 64:
        raise CertError("format", "probes: expected a list of 1 to 64 probes")
    vectors = []
    for i, raw in enumerate(probes):
        if isinstance(raw, dict) and set(raw) == {"branch"}:
            j = raw["branch"]
            if not is_int(j) or not 0 <= j < len(zs):
                raise CertError("format", f"probes[{i}]: no [contact] branch {j!r:.20}")
            z = zs[j]
        else:
            z = num(rational(keys(raw, {"s"}, f"probes[{i}]")["s"], f"probes[{i}].s"))
        vectors.append([collapse(substitute(cj, s, z)) for cj in spec.c])
    gram = []
    for j in range(n):
        for k in range(j, n):
            entry = num(-kappa2 if j == k else 0)
            for v in vectors:
                entry = add(entry, mul(v[j], v[k]))
            gram.append(collapse(entry))
    body_free = not any(free_vars(e) & set(spec.body) for e in gram)
    tape = Tape(gram, spec.body)
    levels = Tape(list(spec.entries), spec.body)
    if body_free:
        if ev["domain"] is not None or ev["tree"] != ["p"]:
            raise CertError("format", "no probe vector depends on b: domain must be null and tree [\"p\"]")
        if not _definite(_evaluate(tape, {}), n):
            raise CertError("complete", "the probe Gramian minus kappa2 I is not certified positive definite")
        return f"{len(vectors)} probes, kappa2 = {kappa2}, for every b"
    root = box(ev["domain"], n, "domain")
    check_domain(spec, root)
    if spec.periodic:
        for e in gram:
            for name in spec.body:
                if not is_periodic(e, name):
                    raise CertError("domain", f"a probe Gramian entry is not visibly 2*pi-periodic in {name}")
    count = 0
    for pos, (leaf, text) in enumerate(leaves(ev["tree"], root)):
        kind, idx = tag(text, f"leaf {pos}")
        env = _env(spec.body, leaf)
        if kind == "o" and idx is not None and idx < len(spec.entries):
            if not lt(_evaluate(levels, env, ENCLOSE, (idx,))[0], fmpq(0)):
                raise CertError("tree", f"leaf {pos} ({text}): e_{idx} not < 0")
        elif kind == "p" and idx is None:
            if not _definite(_evaluate(tape, env), n):
                raise CertError("tree", f"leaf {pos} (p): the Gramian is not certified positive definite")
        else:
            raise CertError("tree", f"leaf {pos}: tag {text!r:.20} not allowed here")
        count += 1
    return f"{len(vectors)} probes, kappa2 = {kappa2}, {count} leaves"


def _definite(upper: list, n: int) -> bool:
    """The symmetric interval matrix (upper triangle, row-major) is positive definite."""
    a = {}
    pos = 0
    for j in range(n):
        for k in range(j, n):
            a[j, k] = a[k, j] = upper[pos]
            pos += 1
    if n == 1:
        return lt(0, a[0, 0])
    if n == 2:
        return lt(0, a[0, 0]) and lt(0, a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1])
    for j in range(n):
        rest = fmpq(0)
        for k in range(n):
            if k != j:
                rest += max(abs(x) for x in bounds(a[j, k]))
        if not bounds(a[j, j])[0] - rest > 0:
            return False
    return True


# -- contact.smooth_cover -----------------------------------------------------------------------


class _Cover:
    """The spec's P(s; alpha, b) = (cos alpha, sin alpha) . c(z_a(b) + s, b), per anchor."""

    def __init__(self, spec, anchors, transform):
        self.spec = spec
        s = steering_coordinate(spec)
        zs = hints(spec)
        n = len(spec.body)
        if transform is None:
            self.ys = tuple(spec.body)
            body_map = {}
        else:
            self.ys = tuple(f"@y{i}" for i in range(n))
            body_map = {}
            for i, name in enumerate(spec.body):
                expr = num(0)
                for j, y in enumerate(self.ys):
                    if transform[i][j]:
                        expr = add(expr, mul(num(transform[i][j]), ("var", y)))
                body_map[name] = expr

        def to_y(node):
            for name, expr in body_map.items():
                node = substitute(node, name, expr)
            return node

        self.to_y = to_y
        self.z, self.tapes, self.z_raw = [], [], []
        for i, a in enumerate(anchors):
            if a is None:
                z = num(0)
            elif is_int(a) and 0 <= a < len(zs):
                z = zs[a]
            else:
                raise CertError("format", f"anchors[{i}]: no [contact] branch {a!r:.20}")
            self.z_raw.append(z)
            self.z.append(collapse(to_y(z)))
            shifted = [collapse(to_y(substitute(cj, s, add(z, ("var", SIGMA))))) for cj in spec.c]
            p = collapse(add(mul(call("cos", ("var", ALPHA)), shifted[0]), mul(call("sin", ("var", ALPHA)), shifted[1])))
            dp = collapse(simplify(derivative(p, SIGMA)))
            d2p = collapse(simplify(derivative(dp, SIGMA)))
            self.tapes.append((Tape([p, dp, d2p], (ALPHA, SIGMA) + self.ys), (p, dp, d2p)))
        self.levels = Tape([collapse(to_y(e)) for e in spec.entries], self.ys)
        self.diffs: dict = {}
        trees = [t for _, ts in self.tapes for t in ts] + self.z
        self.body_dependent = any(free_vars(t) & set(self.ys) for t in trees)

    def offset(self, a: int, primary: int, env: dict):
        if (a, primary) not in self.diffs:
            self.diffs[a, primary] = Tape([collapse(sub(self.z[a], self.z[primary]))], self.ys)
        return _evaluate(self.diffs[a, primary], env)[0]


def _read_elements(raw, size: int, where: str, count: int):
    """[anchor, lo, hi] pieces, or [anchor, lo, hi, m, Y, parts] branches."""
    if not isinstance(raw, list) or len(raw) > 256:
        raise CertError("format", f"{where}: expected a list of at most 256 entries")
    out = []
    for i, item in enumerate(raw):
        if not isinstance(item, list) or len(item) != size or not is_int(item[0]) or not 0 <= item[0] < count:
            raise CertError("format", f"{where}[{i}]: expected [anchor, lo, hi{', m, Y, parts' if size == 6 else ''}]")
        nums = [rational(x, f"{where}[{i}]") for x in item[1:min(size, 5)]]
        if size == 6:
            if not is_int(item[5]) or not 1 <= item[5] <= 64:
                raise CertError("format", f"{where}[{i}]: parts must be an integer in [1, 64]")
            nums.append(item[5])
        if not nums[0] < nums[1]:
            raise CertError("format", f"{where}[{i}]: lo must be < hi")
        out.append((item[0], *nums))
    return out


def _check_cell(cover: _Cover, raw, q: int, leaf) -> None:
    cell = keys(raw, {"primary", "branches", "pieces"}, f"cells[{q}]")
    count = len(cover.tapes)
    primary = cell["primary"]
    if not is_int(primary) or not 0 <= primary < count:
        raise CertError("format", f"cells[{q}].primary: no anchor {primary!r:.20}")
    branches = _read_elements(cell["branches"], 6, f"cells[{q}].branches", count)
    pieces = _read_elements(cell["pieces"], 3, f"cells[{q}].pieces", count)
    if not branches:
        raise CertError("cover", f"cell {q}: no branch")
    base = _env((ALPHA,) + cover.ys, leaf)
    level = fmpq(0)
    for i, (a, lo, hi, m, y, parts) in enumerate(branches):
        if not lo <= m <= hi:
            raise CertError("krawczyk", f"cell {q} branch {i}: m is not in [lo, hi]")
        tape = cover.tapes[a][0]
        d2, sign = None, None
        # [lo, hi] in `parts` equal parts: the union of their enclosures encloses [lo, hi]
        for j in range(parts):
            left, right = lo + (hi - lo) * j / parts, lo + (hi - lo) * (j + 1) / parts
            p, _, d2j = _evaluate(tape, base | {SIGMA: box_value(left, right)}, SMOOTH)
            here = 1 if (lt(0, p) and lt(d2j, 0)) else -1 if (lt(p, 0) and lt(0, d2j)) else None
            if here is None or (sign is not None and here != sign):
                raise CertError("cover", f"cell {q} branch {i}: P D_s^2 P < 0 is not certified on part {j}")
            sign, d2 = here, d2j if d2 is None else hull([d2, d2j])
        pm, dpm = _evaluate(tape, base | {SIGMA: to_fmpq(m)}, ENCLOSE, (0, 1))
        k = to_fmpq(m) - to_fmpq(y) * dpm + (1 - to_fmpq(y) * d2) * box_value(lo - m, hi - m)
        if not (lt(to_fmpq(lo), k) and lt(k, to_fmpq(hi))):
            raise CertError("krawczyk", f"cell {q} branch {i}: K is not inside the interior of [lo, hi]")
        # the zero s* maximises the strictly concave |P| on [lo, hi]: |P(s*)| >= |P(m)|
        level = max(level, lower_abs(pm))
    if not level > 0:
        raise CertError("cover", f"cell {q}: no branch value is certified > 0")
    for i, (a, lo, hi) in enumerate(pieces):
        p = _evaluate(cover.tapes[a][0], base | {SIGMA: box_value(lo, hi)}, ENCLOSE, (0,))[0]
        if not (lt(p, level) and lt(-level, p)):
            raise CertError("cover", f"cell {q} piece {i}: |P| is not certified below the branch value {level}")
    groups: dict = {}
    for a, lo, hi, *_ in branches + pieces:
        groups.setdefault(a, []).append((lo, hi))
    guaranteed = []
    yenv = {name: base[name] for name in cover.ys}
    for a, spans in groups.items():
        shift_lo, shift_hi = bounds(cover.offset(a, primary, yenv))
        for lo, hi in _merge(spans):
            guaranteed.append((shift_hi + to_fmpq(lo), shift_lo + to_fmpq(hi)))
    if not covers_period(guaranteed):
        raise CertError("cover", f"cell {q}: the branches and pieces do not cover the circle for every b of the cell")


def _merge(spans):
    out = []
    for lo, hi in sorted(spans):
        if out and lo <= out[-1][1]:
            out[-1] = (out[-1][0], max(out[-1][1], hi))
        else:
            out.append((lo, hi))
    return out


def check_smooth_cover(cert: dict, spec) -> str:
    if cert["verdict"] == "REFUTED":
        return _check_flat(cert, spec)
    ev = keys(cert["evidence"], {"anchors", "transform", "domain", "tree", "cells"}, "evidence")
    n = len(spec.body)
    if n != 2:
        raise CertError("cover", f"the cover certificate is stated for dim B = 2, the spec has {n}")
    if spec.steering_space != "circle":
        raise CertError("cover", "the cover certificate is stated for a circle of headings")
    anchors = ev["anchors"]
    if not isinstance(anchors, list) or not anchors or len(anchors) > 16:
        raise CertError("format", "anchors: expected a list of 1 to 16 anchors")
    transform = ev["transform"]
    if transform is not None:
        transform = _int_matrix(transform, n)
        if not spec.periodic or abs(_det(transform)) != 1:
            raise CertError("domain", "a transform b = T y needs a torus and an integer T with det = +-1")
    cover = _Cover(spec, anchors, transform)
    cells = ev["cells"]
    if not isinstance(cells, list):
        raise CertError("format", "cells: expected a list")
    dim = 1 + (n if cover.body_dependent else 0)
    root = box(ev["domain"], dim, "domain")
    if not arb(to_fmpq(root[0][1] - root[0][0])) > 2 * arb.pi():
        raise CertError("domain", "the direction side of the root box is not longer than 2*pi")
    if cover.body_dependent:
        check_domain(spec, root[1:])
        if spec.periodic:
            for name in spec.body:
                if not all(is_periodic(cj, name) for cj in spec.c):
                    raise CertError("domain", f"c is not visibly 2*pi-periodic in {name}")
                if not all(_periodic_shift_ok(z, name) for z in cover.z_raw):
                    raise CertError("domain", f"a branch heading does not move by whole turns in {name}")
    count = 0
    for pos, (leaf, text) in enumerate(leaves(ev["tree"], root)):
        kind, idx = tag(text, f"leaf {pos}")
        if idx is None:
            raise CertError("tree", f"leaf {pos}: tag {text!r:.20} not allowed here")
        if kind == "o" and cover.body_dependent and idx < len(spec.entries):
            value = _evaluate(cover.levels, _env(cover.ys, leaf[1:]), ENCLOSE, (idx,))[0]
            if not lt(value, fmpq(0)):
                raise CertError("tree", f"leaf {pos} ({text}): e_{idx} not < 0")
        elif kind == "c" and idx < len(cells):
            full = leaf if cover.body_dependent else leaf + tuple((Fraction(0), Fraction(0)) for _ in cover.ys)
            _check_cell(cover, cells[idx], idx, full)
        else:
            raise CertError("tree", f"leaf {pos}: tag {text!r:.20} not allowed here")
        count += 1
    return f"every maximiser of |pi(., b)| is a nondegenerate branch ({count} leaves, {len(cells)} cells)"


# -- the flat-maximiser refutation ---------------------------------------------------------------


def _check_flat(cert: dict, spec) -> str:
    ev = keys(cert["evidence"], {"reason", "point", "anchor", "s0", "order", "radius", "pieces"}, "evidence")
    if ev["reason"] != "flat":
        raise CertError("format", "evidence.reason must be \"flat\"")
    s = steering_coordinate(spec)
    if spec.steering_space != "circle":
        raise CertError("cover", "the refutation is stated for a circle of headings")
    n, order = len(spec.body), ev["order"]
    if not is_int(order) or order % 2 or not 4 <= order <= MAX_ORDER:
        raise CertError("format", f"order must be an even integer in [4, {MAX_ORDER}]")
    point = vector(ev["point"], n, "point")
    radius = rational(ev["radius"], "radius")
    if not 0 < radius < 1:
        raise CertError("format", "radius must lie in (0, 1)")
    env_b = {name: to_fmpq(v) for name, v in zip(spec.body, point)}
    # b in int B with gamma > 0, and g = grad log(gamma^k / beta) != 0 there: dphi = h g, h > 0
    grads = []
    for name in spec.body:
        g = mul(num(spec.k), div(derivative(spec.gamma, name), spec.gamma))
        for e in spec.entries:
            g = sub(g, div(derivative(e, name), e))
        grads.append(g)
    values = _evaluate(Tape(list(spec.entries) + [spec.gamma] + grads, spec.body), env_b)
    m = len(spec.entries)
    if not all(lt(fmpq(0), v) for v in values[:m + 1]):
        raise CertError("flat", "the point is not certified inside int B with gamma > 0")
    g = values[m + 1:]
    if not any(nonzero(v) for v in g):
        raise CertError("flat", "grad phi is not certified nonzero at the point")
    if ev["anchor"] is not None:
        zs = hints(spec)
        a = ev["anchor"]
        if ev["s0"] is not None or not is_int(a) or not 0 <= a < len(zs):
            raise CertError("format", "anchor: expected a [contact] branch index (and s0 null)")
        s0 = _evaluate(Tape([zs[a]], spec.body), env_b)[0]
        if not isinstance(s0, fmpq):
            raise CertError("flat", "the branch heading at the point is not an exact rational")
    else:
        s0 = to_fmpq(rational(ev["s0"], "s0"))
    derivs = [list(spec.c)]
    for _ in range(order):
        derivs.append([simplify(derivative(cj, s)) for cj in derivs[-1]])
    tape = Tape([t for row in derivs for t in row], (s,) + spec.body)

    def at(value, mode=ENCLOSE):
        out = _evaluate(tape, env_b | {s: value}, mode)
        return [out[j * n:(j + 1) * n] for j in range(order + 1)]

    def combine(row):
        total = fmpq(0)
        for gi, ci in zip(g, row):
            if not is_zero(ci):
                total = total + gi * ci
        return total

    exact = at(s0)
    for j in range(1, order):
        if not all(is_zero(c) for c in exact[j]):
            raise CertError("flat", f"D_s^{j} c(s0, b) is not exactly 0")
    p0 = combine(exact[0])
    if not nonzero(p0):
        raise CertError("flat", "pi(s0, b) is not certified nonzero")
    sign = 1 if lt(0, p0) else -1
    level = lower_abs(p0)
    s0f = Fraction(int(s0.p), int(s0.q))
    near = at(box_value(s0f - radius, s0f + radius), SMOOTH)
    if not (lt(sign * combine(near[order]), 0) and lt(-level, sign * combine(near[0]))):
        raise CertError("flat", "near s0 the Taylor remainder does not keep |pi| below |pi(s0)|")
    raw = ev["pieces"]
    if not isinstance(raw, list) or len(raw) > 4096:
        raise CertError("format", "pieces: expected a list of at most 4096 intervals")
    spans = [(to_fmpq(s0f - radius), to_fmpq(s0f + radius))]
    for i, item in enumerate(raw):
        if not isinstance(item, list) or len(item) != 2:
            raise CertError("format", f"pieces[{i}]: expected [lo, hi]")
        lo, hi = rational(item[0], f"pieces[{i}]"), rational(item[1], f"pieces[{i}]")
        if not lo < hi:
            raise CertError("format", f"pieces[{i}]: lo must be < hi")
        value = combine(at(box_value(lo, hi))[0])
        if not (lt(value, level) and lt(-level, value)):
            raise CertError("flat", f"piece {i}: |pi| is not certified below |pi(s0, b)|")
        spans.append((to_fmpq(lo), to_fmpq(hi)))
    if not covers_period(spans):
        raise CertError("flat", "the pieces and the Taylor interval do not cover the circle")
    shown = ", ".join(str(v) for v in point)
    return (f"at b = ({shown}) the only maximiser s0 = {s0} of |pi(., b)| has D_s^2 pi(s0, b) = 0 "
            f"(first nonzero derivative of order {order}): Smooth Contact Cover fails")
