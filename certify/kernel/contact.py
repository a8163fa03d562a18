"""contact.smooth_cover (Smooth Contact Cover, paper 3.3), checked for every direction w of dphi(b).

smooth_cover (dim B = 2, S a circle), P(s; a, b) = (cos a, sin a) . c(s, b): in every cell each branch holds
one zero of D_s P with P D_s^2 P < 0 and the pieces keep |P| below the branches' value on the rest of the
circle, so every maximiser of |pi(., b)| is a branch zero: D_s pi = 0, pi D_s^2 pi < 0.  REFUTED "flat": at
b in int B with dphi != 0 the only maximiser s0 of |pi(., b)| has D_s^j pi(s0) = 0 for j < m (m even >= 4);
"endpoint" (an interval S): the only maximiser is an end of S, where D_s pi != 0.
"""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import ENCLOSE, SMOOTH, Tape, bounds, box_value, env, lower_abs, make, nonzero, to_fmpq
from certify.kernel.boxes import CertError, box, evidence, integer, keys, leaves, rational, vector
from certify.kernel.calculus import (
    add,
    call,
    collapse,
    derivative,
    free_vars,
    integer_slope,
    mul,
    num,
    periodic,
    simplify,
    sub,
    substitute,
)
from certify.kernel.contact_cover_n import check_cover_n
from certify.kernel.contact_separated import (
    Separated,
    check_separated_cell,
    check_transform,
    covers_period,
    spans_cover,
    transform_map,
)
from certify.kernel.contact_vertical import check_vertical
from certify.kernel.domain import TWO_PI, c_not_periodic_in, check_domain, headings_periodic, witness_in_b
from certify.kernel.navigation import log_gradient
from certify.kernel.witness import Refuted, approx, refutation

ALPHA, SIGMA, MAX_ORDER = "@alpha", "@s", 8


class _Cover:
    """P, D_s P, D_s^2 P per anchor a at s = z_a(b) + sigma, over (alpha, sigma, y) with b = T y."""

    def __init__(self, spec, anchors, transform):
        s, zs = spec.steering_coordinate(), spec.branches()
        self.ys, to_y = transform_map(spec, transform)

        self.z_raw = [num(0) if a is None else zs[integer(a, 0, len(zs) - 1, f"anchors[{i}]")]
                      for i, a in enumerate(anchors)]
        self.z, self.tapes, self.diffs = [collapse(to_y(z)) for z in self.z_raw], [], {}
        for z in self.z_raw:
            shifted = [collapse(to_y(substitute(cj, s, add(z, ("var", SIGMA))))) for cj in spec.c]
            p = collapse(add(mul(call("cos", ("var", ALPHA)), shifted[0]), mul(call("sin", ("var", ALPHA)), shifted[1])))
            dp = collapse(simplify(derivative(p, SIGMA)))
            self.tapes.append((Tape([p, dp, collapse(simplify(derivative(dp, SIGMA)))], (ALPHA, SIGMA) + self.ys),
                               (p, dp)))
        self.levels = Tape([collapse(to_y(e)) for e in spec.entries], self.ys)
        trees = [t for _, ts in self.tapes for t in ts] + self.z
        self.body_dependent = any(free_vars(t) & set(self.ys) for t in trees)

    def offset(self, a: int, primary: int, values: dict):
        """z_a - z_primary over the leaf."""
        if (a, primary) not in self.diffs:
            self.diffs[a, primary] = Tape([collapse(sub(self.z[a], self.z[primary]))], self.ys)
        return self.diffs[a, primary].run(values)[0]


def _elements(raw, branch: bool, where: str, count: int):
    """[anchor, lo, hi] pieces, or [anchor, lo, hi, m, Y, parts] branches, lo < hi."""
    size = 6 if branch else 3
    if not isinstance(raw, list) or len(raw) > 256 or not all(isinstance(x, list) and len(x) == size for x in raw):
        raise CertError("format", f"{where}: expected at most 256 entries [anchor, lo, hi{', m, Y, parts' if branch else ''}]")
    out = []
    for i, item in enumerate(raw):
        nums = [rational(x, f"{where}[{i}]") for x in item[1:min(size, 5)]]
        if not nums[0] < nums[1]:
            raise CertError("format", f"{where}[{i}]: lo must be < hi")
        out.append((integer(item[0], 0, count - 1, f"{where}[{i}] anchor"), *nums) + (
            (integer(item[5], 1, 64, f"{where}[{i}] parts"),) if branch else ()))
    return out


def branch_level(cover: _Cover, base: dict, branch: tuple, where: str):
    """A lower bound of |P| at the branch's zero over the cell (base: its box as intervals), after checking one sign
    of P D_s^2 P < 0 on [lo, hi] (the union of its parts' enclosures) and Krawczyk's K = m - y DP(m) + (1 - y D2P)
    ([lo, hi] - m) inside the interior of [lo, hi]: a unique zero of DP there, which maximises the strictly concave
    |P| (|P(s*)| >= |P(m)|)."""
    a, lo, hi, m, y, parts = branch
    if not lo <= m <= hi:
        raise CertError("krawczyk", f"{where}: m is not in [lo, hi]")
    tape, d2, sign = cover.tapes[a][0], None, None
    for j in range(parts):  # the union of the parts' enclosures encloses [lo, hi]
        part = box_value(lo + (hi - lo) * j / parts, lo + (hi - lo) * (j + 1) / parts)
        p, _, d2j = tape.run(base | {SIGMA: part}, SMOOTH)
        here = 1 if (p > 0 and d2j < 0) else -1 if (p < 0 and d2j > 0) else None
        if here is None or sign not in (None, here):
            raise CertError("cover", f"{where}: P D_s^2 P < 0 is not certified on part {j}")
        sign, d2 = here, d2j if d2 is None else make(min(bounds(d2)[0], bounds(d2j)[0]), max(bounds(d2)[1], bounds(d2j)[1]))
    pm, dpm = tape.run(base | {SIGMA: to_fmpq(m)}, ENCLOSE, (0, 1))
    assert d2 is not None  # parts >= 1: the loop above ran
    k = to_fmpq(m) - to_fmpq(y) * dpm + (1 - to_fmpq(y) * d2) * box_value(lo - m, hi - m)
    if not (to_fmpq(lo) < k < to_fmpq(hi)):
        raise CertError("krawczyk", f"{where}: K is not inside the interior of [lo, hi]")
    return lower_abs(pm)


def _check_cell(cover: _Cover, raw, q: int, leaf) -> None:
    """Branches: one sign of P D^2 P < 0, Krawczyk; level L > 0; pieces |P| < L; spans cover the circle."""
    if not isinstance(raw, dict) or set(raw) != {"primary", "branches", "pieces"}:
        raise CertError("format", f"cells[{q}]: expected exactly the keys primary, branches, pieces")
    count = len(cover.tapes)
    primary = integer(raw["primary"], 0, count - 1, f"cells[{q}].primary")
    branches = _elements(raw["branches"], True, f"cells[{q}].branches", count)
    pieces = _elements(raw["pieces"], False, f"cells[{q}].pieces", count)
    if not branches:
        raise CertError("cover", f"cell {q}: no branch")
    base, level = env((ALPHA,) + cover.ys, leaf), fmpq(0)
    for i, branch in enumerate(branches):
        level = max(level, branch_level(cover, base, branch, f"cell {q} branch {i}"))
    if not level > 0:
        raise CertError("cover", f"cell {q}: no branch value is certified > 0")
    for i, (a, lo, hi) in enumerate(pieces):
        p = cover.tapes[a][0].run(base | {SIGMA: box_value(lo, hi)}, ENCLOSE, (0,))[0]
        if not (-level < p < level):
            raise CertError("cover", f"cell {q} piece {i}: |P| is not certified below the branch value")
    ys = {y: base[y] for y in cover.ys}
    if not spans_cover([(a, lo, hi) for a, lo, hi, *_ in branches + pieces], lambda a: cover.offset(a, primary, ys)):
        raise CertError("cover", f"cell {q}: the branches and pieces do not cover the circle for every b of the cell")


def check_smooth_cover(cert: dict, spec) -> str | Refuted:
    """PROVED: every cell on its leaf of the (alpha, y) tree, or of the y tree in the "separated" form
    (certify.kernel.contact_separated, any dim B), or the "cover_n" form (certify.kernel.contact_cover_n,
    any dim S and dim B); REFUTED "flat", "endpoint" or "vertical" at one point b."""
    if cert["verdict"] == "REFUTED":
        reason = cert["evidence"].get("reason") if isinstance(cert["evidence"], dict) else None
        if reason == "vertical":
            return check_vertical(cert, spec)
        return _check_endpoint(cert, spec) if reason == "endpoint" else _check_flat(cert, spec)
    if isinstance(cert["evidence"], dict) and cert["evidence"].get("form") == "cover_n":
        return check_cover_n(cert, spec)
    separated = isinstance(cert["evidence"], dict) and "form" in cert["evidence"]
    ev = evidence(cert, {"anchors", "transform", "domain", "tree", "cells"} | ({"form"} if separated else set()))
    n = len(spec.body)
    if separated and ev["form"] != "separated":
        raise CertError("format", "evidence.form: the only named form is \"separated\"")
    if spec.steering_space != "circle" or len(spec.steering) != 1 or not (separated or n == 2):
        raise CertError("cover", "the cover certificate is stated for a circle of headings and dim B = 2 "
                        "(the separated form: any dim B)")
    anchors, transform = ev["anchors"], ev["transform"]
    if not isinstance(anchors, list) or not 1 <= len(anchors) <= 16:
        raise CertError("format", "anchors: expected a list of 1 to 16 anchors")
    check_transform(spec, transform)
    s = spec.steering_coordinate()
    if c_not_periodic_in(spec, [s]):
        raise CertError("domain", f"c is not visibly 2*pi-periodic in the heading {s}: the cover of one turn proves nothing")
    cover = Separated(spec, anchors, transform) if separated else _Cover(spec, anchors, transform)
    cells, head = ev["cells"], 0 if separated else 1  # head: the direction side of the root box
    if not isinstance(cells, list):
        raise CertError("format", "cells: expected a list")
    on_body = separated or cover.body_dependent
    root = box(ev["domain"], head + (n if on_body else 0), "domain")
    if not separated and not root[0][1] - root[0][0] > TWO_PI[1]:
        raise CertError("domain", "the direction side of the root box is not longer than 2*pi")
    if on_body:
        check_domain(spec, root[head:])
        name = c_not_periodic_in(spec, spec.body if spec.periodic else ())
        if name is not None:
            raise CertError("domain", f"c is not visibly 2*pi-periodic in {name}")
        for name in spec.body if spec.periodic else ():
            if not all(integer_slope(z, name) or periodic(z, name) for z in cover.z_raw):
                raise CertError("domain", f"a branch heading does not move by whole turns in {name}")
    rebuilt = leaves(ev["tree"], root, "oc|")
    for pos, (leaf, kind, idx) in enumerate(rebuilt):
        if kind == "o" and on_body and idx < len(spec.entries):
            if not cover.levels.run(env(cover.ys, leaf[head:]), ENCLOSE, (idx,))[0] < 0:
                raise CertError("tree", f"leaf {pos} (o:{idx}): e_{idx} is not certified < 0")
        elif kind == "c" and idx < len(cells) and isinstance(cover, Separated):
            check_separated_cell(cover, cells[idx], idx, leaf)
        elif kind == "c" and idx < len(cells) and isinstance(cover, _Cover):
            _check_cell(cover, cells[idx], idx, leaf if on_body else leaf + ((0, 0),) * n)
        else:
            raise CertError("tree", f"leaf {pos}: tag {kind}:{idx} not allowed here")
    what = "a maximiser of an arc where one gripper acts alone" if separated else "a nondegenerate branch"
    return f"every maximiser of |pi(., b)| is {what} ({len(rebuilt)} leaves, {len(cells)} cells)"


def _regular_point(spec, point, rule: str = "flat") -> tuple:
    """(env at b, g(b)): b in int B with gamma > 0 and g = grad log(gamma^k / beta) != 0, so dphi = h g != 0."""
    witness_in_b(spec, tuple((x, x) for x in point), rule, "the point")
    at_b = env(spec.body, point)
    grads = log_gradient(spec)  # dphi = h g with h > 0 inside B where gamma > 0
    values, m = Tape(list(spec.entries) + [spec.gamma] + grads, spec.body).run(at_b), len(spec.entries)
    if not all(v > 0 for v in values[:m + 1]):
        raise CertError(rule, "the point is not certified inside int B with gamma > 0")
    g = values[m + 1:]
    if not any(nonzero(v) for v in g):
        raise CertError(rule, "grad phi is not certified nonzero at the point")
    return at_b, g


def _pi_log(spec, order: int, at_b: dict, g):
    """value, j -> (g . D_s^j c(value, b), the row D_s^j c) (terms with an exactly zero factor dropped)."""
    s, n = spec.steering_coordinate(), len(spec.body)
    derivs = [list(spec.c)]
    for _ in range(order):
        derivs.append([simplify(derivative(cj, s)) for cj in derivs[-1]])
    tape = Tape([t for row in derivs for t in row], (s,) + spec.body)

    def pi_log(value, j: int, mode=ENCLOSE):
        row, total = tape.run(at_b | {s: value}, mode)[j * n:(j + 1) * n], fmpq(0)
        for gi, ci in zip(g, row):
            total = total if isinstance(ci, fmpq) and ci == 0 else total + gi * ci
        return total, row

    return pi_log


def _below(pi_log, raw, level, where: str) -> list:
    """The pieces [lo, hi] on which |pi| is certified below `level` (exact rational spans)."""
    if not isinstance(raw, list) or len(raw) > 4096 or not all(isinstance(x, list) and len(x) == 2 for x in raw):
        raise CertError("format", "pieces: expected a list of at most 4096 intervals [lo, hi]")
    spans = []
    for i, (lo, hi) in enumerate(raw):
        lo, hi = rational(lo, f"pieces[{i}]"), rational(hi, f"pieces[{i}]")
        if not lo < hi or not -level < pi_log(box_value(lo, hi), 0)[0] < level:
            raise CertError(where, f"piece {i}: not an interval where |pi| is certified below |pi(s0, b)|")
        spans.append((lo, hi))
    return spans


def _check_endpoint(cert: dict, spec) -> Refuted:
    """REFUTED "endpoint" (an interval S): at b, |pi(., b)| is largest only at an end s0 of S, where D_s pi != 0.

    Near s0 (radius r inside S) sign(pi(s0)) D_s pi keeps the sign that makes |pi| grow towards s0, and the
    pieces, with |pi| below |pi(s0)|, cover the rest of S: so C_phi(b) = {s0} and no maximiser has D_s pi = 0."""
    ev = keys(cert["evidence"], {"reason", "point", "end", "radius", "pieces"}, "evidence")
    if spec.steering_bounds is None or len(spec.steering) != 1 or ev["end"] not in ("lo", "hi"):
        raise CertError("format", "an endpoint refutation needs one interval steering coordinate and end lo or hi")
    (s_lo, s_hi), radius = spec.steering_bounds[0], rational(ev["radius"], "radius")
    if not 0 < radius <= s_hi - s_lo:
        raise CertError("format", "radius must lie in (0, the length of S]")
    point = vector(ev["point"], len(spec.body), "point")
    at_b, g = _regular_point(spec, point, "endpoint")
    pi_log = _pi_log(spec, 1, at_b, g)
    s0 = s_hi if ev["end"] == "hi" else s_lo
    p0 = pi_log(to_fmpq(s0), 0)[0]
    if not nonzero(p0):
        raise CertError("endpoint", "pi(s0, b) is not certified nonzero")
    sign, level = (1 if p0 > 0 else -1), lower_abs(p0)
    near = (s0 - radius, s0) if ev["end"] == "hi" else (s0, s0 + radius)
    slope = sign * pi_log(box_value(*near), 1, SMOOTH)[0]
    if not (slope > 0 if ev["end"] == "hi" else slope < 0):
        raise CertError("endpoint", "near s0, |pi| is not certified to grow strictly towards the end of S")
    spans = sorted(_below(pi_log, ev["pieces"], level, "endpoint") + [near])
    reach = s_lo
    for lo, hi in spans:
        if lo > reach:
            break
        reach = max(reach, hi)
    if reach < s_hi:
        raise CertError("endpoint", "the pieces and the interval near s0 do not cover S")
    return refutation(f"at b = ({', '.join(str(v) for v in point)}) the only maximiser of |pi(., b)| is the end "
                      f"{ev['end']} = {s0} of S, where D_s pi != 0: Smooth Contact Cover fails", "maximiser_at_end_of_S",
                      spec.steering + spec.body, (s0, *point), end=ev["end"], pi_log=approx(p0))


def _check_flat(cert: dict, spec) -> Refuted:
    """At b: e_j > 0, gamma > 0, g = grad log(gamma^k / beta) != 0; D_s^j c(s0, b) = 0 for 0 < j < m; Taylor."""
    ev = evidence(cert, set(), {"reason", "point", "anchor", "s0", "order", "radius", "pieces"})
    spec.steering_coordinate()
    n = len(spec.body)
    if ev["reason"] != "flat" or spec.steering_space != "circle":
        raise CertError("format", "evidence.reason must be \"flat\", for a circle of headings")
    headings_periodic(spec, "domain", "the pieces' cover of one turn (shifted by whole turns) says nothing of S")
    order, point, radius = integer(ev["order"], 4, MAX_ORDER, "order"), vector(ev["point"], n, "point"), rational(
        ev["radius"], "radius")
    if order % 2 or not 0 < radius < 1:
        raise CertError("format", "order must be even and radius in (0, 1)")
    at_b, g = _regular_point(spec, point)
    if ev["anchor"] is not None:
        zs = spec.branches()
        if ev["s0"] is not None:
            raise CertError("format", "anchor: a [contact] branch index with s0 null")
        s0 = Tape([zs[integer(ev["anchor"], 0, len(zs) - 1, "anchor")]], spec.body).run(at_b)[0]
        if not isinstance(s0, fmpq):
            raise CertError("flat", "the branch heading at the point is not an exact rational")
    else:
        s0 = to_fmpq(rational(ev["s0"], "s0"))
    pi_log = _pi_log(spec, order, at_b, g)

    for j in range(1, order):
        if not all(isinstance(c, fmpq) and c == 0 for c in pi_log(s0, j)[1]):
            raise CertError("flat", f"D_s^{j} c(s0, b) is not exactly 0")
    p0 = pi_log(s0, 0)[0]
    if not nonzero(p0):
        raise CertError("flat", "pi(s0, b) is not certified nonzero")
    sign, level, s0f = (1 if p0 > 0 else -1), lower_abs(p0), Fraction(int(s0.p), int(s0.q))
    near = box_value(s0f - radius, s0f + radius)
    if not (sign * pi_log(near, order, SMOOTH)[0] < 0 and -level < sign * pi_log(near, 0, SMOOTH)[0]):
        raise CertError("flat", "near s0 the Taylor remainder does not keep |pi| below |pi(s0)|")
    spans = [(to_fmpq(s0f - radius), to_fmpq(s0f + radius))]
    spans += [(to_fmpq(lo), to_fmpq(hi)) for lo, hi in _below(pi_log, ev["pieces"], level, "flat")]
    if not covers_period(spans):
        raise CertError("flat", "the pieces and the Taylor interval do not cover the circle")
    return refutation(f"at b = ({', '.join(str(v) for v in point)}) the only maximiser s0 = {s0} of |pi(., b)| has "
                      f"D_s^2 pi(s0, b) = 0 (first nonzero derivative of order {order}): Smooth Contact Cover fails",
                      "flat_contact", spec.steering + spec.body, (s0, *point), order=order, pi_log=approx(p0))
