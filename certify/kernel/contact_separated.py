"""contact.smooth_cover, the separated form: grippers that never act together (any dim B, S a circle).

A cell on a leaf Y of body points (b = T y) holds arcs [anchor a, component i, lo, hi, m, Y, parts]: for
s = z_a(b) + sigma, sigma in [lo, hi], c_j(s, b) = 0 exactly for every j != i, c_i D_s^2 c_i < 0 with one
sign on every part and the Krawczyk test encloses a zero of D_s c_i in (lo, hi); pieces [anchor a, lo, hi]
on which sum_j |c_j| < L, where L_i is the largest lower bound of |c_i(m)| over the arcs of component i
(every component needs one) and L = min_i L_i > 0; and the spans, shifted by z_a - z_primary, cover the
circle for every b of the leaf.

Claim, for every b of the leaf and every vector w != 0, so for w = dphi(b) whatever B and phi are: let
p(s) = w . c(s, b) and M = max_s |p|.  An arc of component i holds its zero s_i with |p(s_i)| =
|w_i| |c_i(s_i)| >= |w_i| L_i, so M >= |w|_inf L > 0; on a piece |p| <= |w|_inf sum_j |c_j| < |w|_inf L <= M.
So every maximiser r of |p| (every point of C_phi(b)) lies on an arc of some component i, where p = w_i c_i:
w_i != 0 and r maximises the strictly concave |c_i| on the arc, so r = s_i, D_s p(r) = 0 and
p D_s^2 p(r) = w_i^2 c_i D_s^2 c_i < 0.  No direction of dphi enters, so no neighbourhood of E_phi is
excluded and the tree may cover the whole free space (a superset of B).
"""

from __future__ import annotations

from flint import fmpq

from certify.kernel.balls import ENCLOSE, PI, SMOOTH, Tape, bounds, box_value, env, lower_abs, to_fmpq
from certify.kernel.boxes import CertError, integer, is_int, rational
from certify.kernel.calculus import add, collapse, derivative, free_vars, mul, num, simplify, substitute
from certify.kernel.linear import det

SIGMA = "@s"


def transform_map(spec, transform):
    """(y names, node -> node with b = T y substituted) for a transform T (None: y = b)."""
    n = len(spec.body)
    ys = tuple(spec.body) if transform is None else tuple(f"@y{i}" for i in range(n))

    def to_y(node):
        for i, name in enumerate(spec.body if transform is not None else ()):
            image = num(0)
            for j, y in enumerate(ys):
                image = add(image, mul(num(transform[i][j]), ("var", y)))
            node = substitute(node, name, image)
        return node

    return ys, to_y


def check_transform(spec, transform) -> None:
    """None, or an integer n x n matrix T with det = +-1 on a torus: y in a box with every side longer than
    2 pi then reaches every point b = T y of the torus (modulo 2 pi), as T maps Z^n onto Z^n."""
    n = len(spec.body)
    if transform is None:
        return
    if not (isinstance(transform, list) and len(transform) == n and all(
            isinstance(r, list) and len(r) == n and all(is_int(x) for x in r) for r in transform)):
        raise CertError("format", f"transform: expected a {n}x{n} integer matrix")
    if not spec.periodic or abs(det(transform)) != 1:
        raise CertError("domain", "a transform b = T y needs a torus and an integer T with det = +-1")


class Separated:
    """c_j, D_s c_j, D_s^2 c_j (j < n) per anchor a at s = z_a(b) + sigma, over (sigma, y) with b = T y."""

    def __init__(self, spec, anchors, transform):
        s, zs, n = spec.steering_coordinate(), spec.branches(), len(spec.body)
        self.n = n
        self.ys, to_y = transform_map(spec, transform)
        self.z_raw = [zs[integer(a, 0, len(zs) - 1, f"anchors[{i}]")] if a is not None else num(0)
                      for i, a in enumerate(anchors)]
        self.z = [collapse(to_y(z)) for z in self.z_raw]
        self.tapes, self.diffs, trees = [], {}, list(self.z)
        for z in self.z_raw:
            rows = [collapse(to_y(substitute(cj, s, add(z, ("var", SIGMA))))) for cj in spec.c]
            d1 = [collapse(simplify(derivative(r, SIGMA))) for r in rows]
            d2 = [collapse(simplify(derivative(r, SIGMA))) for r in d1]
            self.tapes.append(Tape(rows + d1 + d2, (SIGMA,) + self.ys))
            trees += rows + d1
        self.levels = Tape([collapse(to_y(e)) for e in spec.entries], self.ys)
        self.body_dependent = any(free_vars(t) & set(self.ys) for t in trees)

    def offset(self, a: int, primary: int, values: dict):
        """z_a - z_primary over the leaf."""
        if (a, primary) not in self.diffs:
            self.diffs[a, primary] = Tape([collapse(add(self.z[a], mul(num(-1), self.z[primary])))], self.ys)
        return self.diffs[a, primary].run(values)[0]


def _items(raw, size: int, where: str, count: int, n: int) -> list:
    """Arcs [anchor, component, lo, hi, m, Y, parts] (size 7) or pieces [anchor, lo, hi] (size 3), lo < hi."""
    if not isinstance(raw, list) or len(raw) > 256 or not all(isinstance(x, list) and len(x) == size for x in raw):
        raise CertError("format", f"{where}: expected at most 256 lists of {size} entries")
    out = []
    for i, item in enumerate(raw):
        head: list = [integer(item[0], 0, count - 1, f"{where}[{i}] anchor")]
        if size == 7:
            head.append(integer(item[1], 0, n - 1, f"{where}[{i}] component"))
        nums = [rational(x, f"{where}[{i}]") for x in item[len(head):len(head) + (4 if size == 7 else 2)]]
        if not nums[0] < nums[1]:
            raise CertError("format", f"{where}[{i}]: lo must be < hi")
        tail = [integer(item[6], 1, 64, f"{where}[{i}] parts")] if size == 7 else []
        out.append(tuple(head + nums + tail))
    return out


def _arc_level(cover: Separated, arc, base: dict, where: str) -> fmpq:
    """The arc's checks; returns the certified lower bound of |c_i| at its zero (>= |c_i(m)|)."""
    a, i, lo, hi, m, y, parts = arc
    n, tape = cover.n, cover.tapes[arc[0]]
    if not lo <= m <= hi:
        raise CertError("krawczyk", f"{where}: m is not in [lo, hi]")
    whole = tape.run(base | {SIGMA: box_value(lo, hi)}, ENCLOSE, tuple(j for j in range(n) if j != i))
    if not all(isinstance(v, fmpq) and v == 0 for v in whole):
        raise CertError("cover", f"{where}: some c_j, j != {i}, is not exactly 0 on the arc")
    sign, d2 = None, None
    for j in range(parts):  # the union of the parts' enclosures encloses [lo, hi]
        part = box_value(lo + (hi - lo) * j / parts, lo + (hi - lo) * (j + 1) / parts)
        p, d2j = tape.run(base | {SIGMA: part}, SMOOTH, (i, 2 * n + i))
        here = 1 if (p > 0 and d2j < 0) else -1 if (p < 0 and d2j > 0) else None
        if here is None or sign not in (None, here):
            raise CertError("cover", f"{where}: c_{i} D_s^2 c_{i} < 0 is not certified on part {j}")
        d2 = d2j if d2 is None else box_value(min(bounds(d2)[0], bounds(d2j)[0]), max(bounds(d2)[1], bounds(d2j)[1]))
        sign = here
    pm, dpm = tape.run(base | {SIGMA: to_fmpq(m)}, ENCLOSE, (i, n + i))
    assert d2 is not None  # parts >= 1
    k = to_fmpq(m) - to_fmpq(y) * dpm + (1 - to_fmpq(y) * d2) * box_value(lo - m, hi - m)
    if not (to_fmpq(lo) < k < to_fmpq(hi)):
        raise CertError("krawczyk", f"{where}: K is not inside the interior of [lo, hi]")
    return lower_abs(pm)  # the zero maximises the strictly concave |c_i| on the arc: |c_i(s_i)| >= |c_i(m)|


def covers_period(items) -> bool:
    """The closed intervals [l, r] (fmpq), shifted by multiples of 2 pi, certainly cover the circle."""
    items = [(l, r) for l, r in items if l <= r]
    if not items:
        return False
    ext = []
    for k in range(-2, 3):
        lo, hi = sorted((2 * k * PI[0], 2 * k * PI[1]))
        ext += [(l + hi, r + lo) for l, r in items if l + hi <= r + lo]  # what a shifted copy certainly covers
    start = min(l for l, _ in items)
    cur, target = start, start + 2 * PI[1]
    while cur < target:
        best = max((r for l, r in ext if l <= cur), default=None)
        if best is None or best <= cur:
            return False
        cur = best
    return True


def spans_cover(spans, offset) -> bool:
    """The (anchor, lo, hi) spans, merged per anchor a and shifted by offset(a) = z_a - z_primary over the
    leaf, keeping only what holds for every b of the leaf, cover the circle."""
    groups: dict[int, list] = {}
    for a, lo, hi in spans:
        groups.setdefault(a, []).append((lo, hi))
    certain: list = []
    for a, items in groups.items():
        shift_lo, shift_hi = bounds(offset(a))
        merged: list = []
        for lo, hi in sorted(items):
            if merged and lo <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
            else:
                merged.append((lo, hi))
        certain += [(shift_hi + to_fmpq(lo), shift_lo + to_fmpq(hi)) for lo, hi in merged]
    return covers_period(certain)


def check_separated_cell(cover: Separated, raw, q: int, leaf) -> None:
    """Arcs, the level L > 0 with an arc per component, pieces with sum_j |c_j| < L, and the cover of the circle."""
    if not isinstance(raw, dict) or set(raw) != {"primary", "arcs", "pieces"}:
        raise CertError("format", f"cells[{q}]: expected exactly the keys primary, arcs, pieces")
    count, n = len(cover.tapes), cover.n
    primary = integer(raw["primary"], 0, count - 1, f"cells[{q}].primary")
    arcs = _items(raw["arcs"], 7, f"cells[{q}].arcs", count, n)
    pieces = _items(raw["pieces"], 3, f"cells[{q}].pieces", count, n)
    base = env(cover.ys, leaf)
    best: dict[int, fmpq] = {}
    for pos, arc in enumerate(arcs):
        value = _arc_level(cover, arc, base, f"cell {q} arc {pos}")
        best[arc[1]] = max(best.get(arc[1], fmpq(0)), value)
    if set(best) != set(range(n)):
        raise CertError("cover", f"cell {q}: some component of c has no arc")
    level = min(best.values())
    if not level > 0:
        raise CertError("cover", f"cell {q}: the level L is not certified > 0")
    for pos, (a, lo, hi) in enumerate(pieces):
        values = cover.tapes[a].run(base | {SIGMA: box_value(lo, hi)}, ENCLOSE, tuple(range(n)))
        total = sum((max(abs(x) for x in bounds(v)) for v in values), fmpq(0))
        if not total < level:
            raise CertError("cover", f"cell {q} piece {pos}: sum_j |c_j| is not certified below L")
    ys = {y: base[y] for y in cover.ys}
    if not spans_cover([(x[0], x[2], x[3]) for x in arcs] + pieces, lambda a: cover.offset(a, primary, ys)):
        raise CertError("cover", f"cell {q}: the arcs and pieces do not cover the circle for every b of the cell")
