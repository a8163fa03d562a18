"""Checks of the interval certificates for navigation.morse and navigation.boundary.

With e_j the obstacle entries, beta = prod_j e_j and phi = gamma / (gamma^k + beta)^(1/k),
the zeros of N = k beta grad(gamma) - gamma grad(beta) in B are d and the critical
points of phi; at a zero other than d (where gamma > 0) Hess(phi) is a positive multiple
of DN, and at d DN(d) = k beta(d) Hess(gamma)(d).  The kernel rebuilds N and DN from
the spec, the leaves from the tree, and re-checks every tag, every Krawczyk box and
every index itself (docs/certificates.md, "navigation.morse" and "navigation.boundary").
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from math import ceil

from flint import arb, fmpq

from certify.kernel.balls import ENCLOSE, SMOOTH, DomainError, Tape, bounds, box_value, iv_add, iv_mul, nonzero, to_fmpq
from certify.kernel.boxes import CertError, box, contains_point, inside, is_int, keys, leaves, matrix, tag, vector
from certify.kernel.calculus import add, derivative, mul, nonnegative, num, sub
from certify.kernel.calculus import periodic as is_periodic
from certify.kernel.inertia import inertia


@dataclass(frozen=True)
class Field:
    """Tapes for [e_0, ..., e_{m-1}, gamma], N and DN (row-major) over the body coordinates."""

    m: int
    n: int
    levels: Tape
    N: Tape
    DN: Tape
    gamma_nonnegative: bool  # gamma >= 0 by its form (sums of squares, DIST, ...)


def navigation_field(spec) -> Field:
    """N = k beta grad(gamma) - gamma grad(beta), grad(beta) = sum_j prod_{l != j} e_l grad(e_j)."""
    coords, entries = spec.body, spec.entries
    beta = entries[0]
    for e in entries[1:]:
        beta = mul(beta, e)
    field = []
    for name in coords:
        dbeta = None
        for j, e in enumerate(entries):
            term = derivative(e, name)
            for l, other in enumerate(entries):
                if l != j:
                    term = mul(term, other)
            dbeta = term if dbeta is None else add(dbeta, term)
        field.append(sub(mul(mul(num(spec.k), beta), derivative(spec.gamma, name)), mul(spec.gamma, dbeta)))
    jac = [derivative(f, name) for f in field for name in coords]
    return Field(len(entries), len(coords), Tape(list(entries) + [spec.gamma], coords),
                 Tape(field, coords), Tape(jac, coords), nonnegative(spec.gamma))


def _env(spec, b) -> dict:
    return {name: box_value(lo, hi) for name, (lo, hi) in zip(spec.body, b)}


def _point(spec, p) -> dict:
    return {name: to_fmpq(v) for name, v in zip(spec.body, p)}


def _shift_range(a: Fraction, b: Fraction) -> range:
    # 2*pi > 6, so p + 2 pi k can meet [lo, hi] only for |k| <= max(|lo - p|, |hi - p|) / 6.
    bound = ceil(max(abs(a), abs(b)) / 6) + 1
    return range(-bound, bound + 1)


def _point_in_interval(p: Fraction, lo: Fraction, hi: Fraction, periodic: bool) -> str:
    """"yes", "no" or "unknown": whether p (modulo 2 pi if periodic) lies in [lo, hi]."""
    if not periodic:
        return "yes" if lo <= p <= hi else "no"
    verdict = "no"
    for k in _shift_range(lo - p, hi - p):
        shifted = arb(to_fmpq(p)) + 2 * k * arb.pi()
        if shifted >= to_fmpq(lo) and shifted <= to_fmpq(hi):
            return "yes"
        if not (shifted < to_fmpq(lo) or shifted > to_fmpq(hi)):
            verdict = "unknown"
    return verdict


def point_in_box(spec, b, p) -> str:
    states = [_point_in_interval(x, lo, hi, spec.periodic) for x, (lo, hi) in zip(p, b)]
    return "no" if "no" in states else "yes" if all(s == "yes" for s in states) else "unknown"


def _disjoint_intervals(i, j, periodic: bool) -> bool:
    if not periodic:
        return i[1] < j[0] or j[1] < i[0]
    for k in _shift_range(i[1] - j[0], i[0] - j[1]):
        shift = 2 * k * arb.pi()
        if not (arb(to_fmpq(j[0])) + shift > to_fmpq(i[1]) or arb(to_fmpq(j[1])) + shift < to_fmpq(i[0])):
            return False
    return True


def inside_translate(leaf, outer, periodic: bool) -> bool:
    """leaf inside outer, or (on a torus) inside outer + 2 pi k for an integer vector k."""
    if inside(leaf, outer) or not periodic:
        return inside(leaf, outer)
    for (lo, hi), (olo, ohi) in zip(leaf, outer):
        if olo <= lo and hi <= ohi:
            continue
        if not any(arb(to_fmpq(lo)) - 2 * k * arb.pi() >= to_fmpq(olo)
                   and arb(to_fmpq(hi)) - 2 * k * arb.pi() <= to_fmpq(ohi)
                   for k in _shift_range(lo - ohi, hi - olo) if k):
            return False
    return True


def check_domain(spec, root) -> None:
    """The root box covers B (sphere world square, declared bounds, or the whole torus)."""
    if spec.sphere_world is not None:
        w = spec.sphere_world
        reach = w.radius - w.robot_radius
        if not inside(tuple((c - reach, c + reach) for c in w.center), root):
            raise CertError("domain", "the root box does not contain the workspace square")
    elif spec.periodic:
        for i, (lo, hi) in enumerate(root):
            if not arb(to_fmpq(hi - lo)) > 2 * arb.pi():
                raise CertError("domain", f"side {i} of the root box is not longer than 2*pi")
        named = [(f"obstacles[{j}]", e) for j, e in enumerate(spec.entries)] + [("gamma", spec.gamma)]
        for what, node in named:
            for name in spec.body:
                if not is_periodic(node, name):
                    raise CertError("domain", f"{what} is not visibly 2*pi-periodic in {name}")
    elif spec.bounds is not None:
        if not inside(spec.bounds, root):
            raise CertError("domain", "the root box does not contain [body] bounds")
    else:
        raise CertError("domain", "B has no root box (a plane without sphere world or bounds)")


def _leaf_fails(field: Field, spec, zeros, leaf, kind: str, idx, allowed: str) -> str | None:
    if kind not in allowed or (kind == "n") != (idx is None):
        return "tag not allowed here"
    env = _env(spec, leaf)
    if kind == "o":
        if idx >= field.m:
            return "no such obstacle entry"
        return None if field.levels.run(env, ENCLOSE, (idx,))[0] < 0 else f"e_{idx} not < 0"
    if kind == "x":
        if idx >= field.n:
            return "no such component"
        return None if nonzero(field.N.run(env, ENCLOSE, (idx,))[0]) else f"N_{idx} may vanish"
    if kind == "z":
        if idx >= len(zeros):
            return "no such zero"
        return None if inside_translate(leaf, zeros[idx].box, spec.periodic) else f"not inside zeros[{idx}].box"
    if kind == "b":
        if idx >= field.n:
            return "no such component"
        gamma = field.levels.run(env, ENCLOSE, (field.m,))[0]
        if not gamma > 0:
            return "gamma not > 0"
        return None if nonzero(field.N.run(env, ENCLOSE, (idx,))[0]) else f"N_{idx} may vanish"
    values = field.levels.run(env, ENCLOSE)
    if not all(v > 0 for v in values[:field.m]):
        return "not inside int B"
    return None if field.gamma_nonnegative or values[field.m] >= 0 else "gamma not >= 0"


def check_leaves(field: Field, spec, zeros, tree, root, allowed: str) -> int:
    rebuilt = leaves(tree, root)
    for pos, (leaf, text) in enumerate(rebuilt):
        kind, idx = tag(text, f"leaf {pos}")
        try:
            failure = _leaf_fails(field, spec, zeros, leaf, kind, idx, allowed)
        except DomainError as err:
            failure = f"domain error: {err}"
        if failure:
            raise CertError("tree", f"leaf {pos} ({text}): {failure}")
    return len(rebuilt)


@dataclass(frozen=True)
class Zero:
    box: tuple
    m: tuple
    Y: tuple
    index: int


def _read_zero(raw, q: int, n: int) -> Zero:
    keys(raw, {"box", "m", "Y", "index"}, f"zeros[{q}]")
    if not is_int(raw["index"]) or not 0 <= raw["index"] <= n:
        raise CertError("format", f"zeros[{q}].index: expected an integer in [0, {n}]")
    return Zero(box(raw["box"], n, f"zeros[{q}].box"), vector(raw["m"], n, f"zeros[{q}].m"),
                matrix(raw["Y"], n, f"zeros[{q}].Y"), raw["index"])


def check_zero(field: Field, spec, z: Zero, q: int) -> tuple[str, bool]:
    """Krawczyk and index of zero q; returns (d in box: yes/no/unknown, gamma > 0 on the box)."""
    rule = "krawczyk"
    if not contains_point(z.box, z.m):
        raise CertError(rule, f"zero {q}: m is not inside its box")
    env, n = _env(spec, z.box), field.n
    try:
        levels = field.levels.run(env, SMOOTH)
        if not all(v > 0 for v in levels[:field.m]):
            raise CertError(rule, f"zero {q}: the box is not inside int B")
        field.N.run(env, SMOOTH)
        nm = field.N.run(_point(spec, z.m), ENCLOSE)
        dn = field.DN.run(env, ENCLOSE)
    except DomainError as err:
        raise CertError(rule, f"zero {q}: domain error: {err}") from None
    y = [[to_fmpq(v) for v in row] for row in z.Y]
    for i in range(n):
        # K_i = m_i - sum_j Y_ij N_j(m) + sum_j (delta_ij - sum_l Y_il DN_lj(X)) (X_j - m_j), exactly
        k_i = to_fmpq(z.m[i])
        for j in range(n):
            k_i = iv_add(k_i, -iv_mul(y[i][j], nm[j]))
            coeff = fmpq(1 if i == j else 0)
            for l in range(n):
                coeff = iv_add(coeff, -iv_mul(y[i][l], dn[l * n + j]))
            lo_j, hi_j = z.box[j]
            k_i = iv_add(k_i, iv_mul(coeff, box_value(lo_j - z.m[j], hi_j - z.m[j])))
        k_lo, k_hi = bounds(k_i)
        if not (k_lo > to_fmpq(z.box[i][0]) and k_hi < to_fmpq(z.box[i][1])):
            raise CertError(rule, f"zero {q}: K is not inside the interior of its box (coordinate {i})")
    member = []
    for i in range(n):
        row = []
        for j in range(n):
            a_lo, a_hi = bounds(dn[i * n + j])
            b_lo, b_hi = bounds(dn[j * n + i])
            lo, hi = max(a_lo, b_lo), min(a_hi, b_hi)
            if lo > hi:
                raise CertError("inertia", f"zero {q}: DN(box) has no symmetric member")
            row.append((lo + hi) / 2)
        member.append(row)
    neg, nul, _ = inertia(member)
    if nul:
        raise CertError("inertia", f"zero {q}: the symmetric member of DN(box) is singular")
    if neg != z.index:
        raise CertError("inertia", f"zero {q}: index is {neg}, not {z.index}")
    return point_in_box(spec, z.box, spec.destination), levels[field.m] > 0


def _check_disjoint(spec, zeros) -> None:
    for p, zp in enumerate(zeros):
        if spec.periodic and not all(arb(to_fmpq(hi - lo)) < 2 * arb.pi() for lo, hi in zp.box):
            raise CertError("disjoint", f"zeros[{p}].box is not shorter than 2*pi")
        for q in range(p):
            if not any(_disjoint_intervals(a, b, spec.periodic) for a, b in zip(zp.box, zeros[q].box)):
                raise CertError("disjoint", f"zero boxes {q} and {p} may overlap")


def _destination_is_zero(field: Field, spec) -> bool:
    try:
        values = field.N.run(_point(spec, spec.destination), ENCLOSE)
    except DomainError:
        return False
    return all(isinstance(v, fmpq) and v == 0 for v in values)


def check_morse(cert: dict, spec) -> str:
    """navigation.morse: the listed zeros are all critical points of phi, with their indices.

    PROVED: exactly one zero has index 0, it is d, every other zero has gamma > 0 and
    sum_q (-1)^index_q = chi(B).  REFUTED "spurious_minimum": a zero of index 0 with
    gamma > 0 (a strict local minimum other than d).  REFUTED "count": the complete list
    (full tree) has an alternating count different from chi(B).
    """
    refuted = cert["verdict"] == "REFUTED"
    ev = keys(cert["evidence"], {"domain", "tree", "zeros", "euler_characteristic"} | ({"reason"} if refuted else set()),
              "evidence")
    n = len(spec.body)
    reason = ev.get("reason")
    if refuted and reason not in ("spurious_minimum", "count"):
        raise CertError("format", f"evidence.reason {reason!r:.40} is not \"spurious_minimum\" or \"count\"")
    chi = ev["euler_characteristic"]
    if not (chi is None or is_int(chi)) or chi != spec.chi:
        raise CertError("euler", f"euler_characteristic {chi!r:.20} is not chi(B) = {spec.chi} of the spec")
    root = box(ev["domain"], n, "domain")
    if not isinstance(ev["zeros"], list):
        raise CertError("format", "zeros: expected a list")
    zeros = [_read_zero(raw, q, n) for q, raw in enumerate(ev["zeros"])]
    full = not refuted or reason == "count" or ev["tree"] != []
    if full:
        check_domain(spec, root)
        leaves(ev["tree"], root)
    _check_disjoint(spec, zeros)
    field = navigation_field(spec)
    found = [check_zero(field, spec, z, q) for q, z in enumerate(zeros)]
    at_d = [q for q, (d_in, _) in enumerate(found) if d_in == "yes"]
    if len(at_d) == 1 and not _destination_is_zero(field, spec):
        at_d = []
    minima = [q for q, z in enumerate(zeros) if z.index == 0]
    total = sum((-1) ** z.index for z in zeros)
    phi_points = all(q in at_d or pos for q, (_, pos) in enumerate(found))
    if not refuted:
        if len(minima) != 1 or minima != at_d:
            raise CertError("morse", f"minima {minima} are not exactly the destination's zero {at_d}")
        if not phi_points:
            raise CertError("morse", "a zero other than d does not have gamma > 0 on its box")
        if chi is None or total != chi:
            raise CertError("morse", f"alternating count {total} differs from chi(B) = {chi}")
    elif reason == "spurious_minimum":
        if not any(zeros[q].index == 0 and found[q][1] and found[q][0] == "no" for q in range(len(zeros))):
            raise CertError("morse", "no zero of index 0 with gamma > 0 away from d")
    else:
        if not phi_points or chi is None or total == chi:
            raise CertError("morse", f"the count {total} does not refute chi(B) = {chi}")
    count = check_leaves(field, spec, zeros, ev["tree"], root, "oxz") if full else 0
    return f"{len(zeros)} zeros, {count} leaves"


def check_boundary(cert: dict, spec) -> str:
    """navigation.boundary: gamma >= 0 on B, gamma > 0 and N != 0 on a neighbourhood of the boundary."""
    if cert["verdict"] != "PROVED":
        raise CertError("format", "navigation.boundary has no REFUTED form")
    ev = keys(cert["evidence"], {"domain", "tree"}, "evidence")
    root = box(ev["domain"], len(spec.body), "domain")
    check_domain(spec, root)
    count = check_leaves(navigation_field(spec), spec, [], ev["tree"], root, "obn")
    return f"{count} leaves"
