"""Checks of navigation.morse and navigation.boundary: the kernel rebuilds N and DN, the leaves and every zero.

The zeros of N = k beta grad(gamma) - gamma grad(beta) in B are d and the critical points of
phi = gamma / (gamma^k + beta)^(1/k); at a zero other than d (gamma > 0) Hess(phi) is a positive multiple of DN.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import (
    BALLS,
    ENCLOSE,
    SMOOTH,
    DomainError,
    Tape,
    bounds,
    box_balls,
    box_value,
    env,
    iv_add,
    iv_mul,
    nonzero,
)
from certify.kernel.boxes import (
    CertError,
    box,
    contains_point,
    evidence,
    inside,
    integer,
    keys,
    leaves,
    matrix,
    tag,
    vector,
)
from certify.kernel.calculus import add, derivative, div, mul, nonnegative, num, power, sub
from certify.kernel.component import check_component, check_path
from certify.kernel.domain import TWO_PI, _disjoint, check_domain, in_bounds, inside_translate, point_in_box, witness_in_b
from certify.kernel.linear import krawczyk_inside
from certify.kernel.poly import inertia
from certify.kernel.slopes import slope_fails, slope_tape
from certify.kernel.witness import Refuted, approx, reach, refutation


@dataclass(frozen=True)
class Field:
    """Tapes for [e_0, ..., e_{m-1}, gamma], N and DN (row-major) over the body coordinates."""

    m: int
    n: int
    levels: Tape
    N: Tape
    DN: Tape
    gamma_nonnegative: bool  # gamma >= 0 by its form (sums of squares, DIST, ...)
    slopes: Tape  # D_i gamma, D_i e_j (slopes.py)


def navigation_field(spec) -> Field:
    """N = k beta grad(gamma) - gamma grad(beta) and its Jacobian DN (field_nodes), as tapes."""
    field, jac = field_nodes(spec)
    return Field(len(spec.entries), len(spec.body), Tape(list(spec.entries) + [spec.gamma], spec.body),
                 Tape(field, spec.body), Tape(jac, spec.body), nonnegative(spec.gamma), slope_tape(spec))


def field_nodes(spec) -> tuple[list, list]:
    """(N, DN row by row) as trees: N = k beta grad(gamma) - gamma grad(beta), grad(beta) = sum_j prod_{l != j}
    e_l grad(e_j) (partial_field with every entry near)."""
    field = partial_field(spec, tuple(range(len(spec.entries))))
    return field, [derivative(f, name) for f in field for name in spec.body]


def partial_field(spec, near: tuple[int, ...]) -> list:
    """N / prod_{j not in near} e_j = k B grad(gamma) - gamma (grad(B) + B sum_{j not in near} grad(e_j) / e_j),
    B = prod_{j in near} e_j: a positive multiple of N where every e_j outside `near` is > 0 (N itself when every
    entry is near).  prod_{l != j} e_l = (e_0 ... e_{j-1}) (e_{j+1} ... e_{m-1}): shared prefix and suffix
    products, so the tape grows like the number of entries M, not M^2."""
    entries, k = spec.entries, spec.k
    close = [entries[j] for j in near]
    far = [e for j, e in enumerate(entries) if j not in near]
    prefix, suffix = [num(1)], [num(1)]
    for j in range(len(close)):
        prefix.append(mul(prefix[-1], close[j]))
        suffix.append(mul(suffix[-1], close[len(close) - 1 - j]))
    part = prefix[len(close)]
    field = []
    for name in spec.body:
        dpart = None
        for j, e in enumerate(close):
            term = mul(mul(prefix[j], suffix[len(close) - 1 - j]), derivative(e, name))
            dpart = term if dpart is None else add(dpart, term)
        dpart = num(0) if dpart is None else dpart
        logs = None
        for e in far:
            term = div(derivative(e, name), e)
            logs = term if logs is None else add(logs, term)
        bracket = dpart if logs is None else add(dpart, mul(part, logs))
        field.append(sub(mul(mul(num(k), part), derivative(spec.gamma, name)), mul(spec.gamma, bracket)))
    return field


def beta_and_total(spec) -> tuple:
    """(beta, W) as expressions: beta = e_1 ... e_m (1 with no entries), W = gamma^k + beta; phi = gamma W^(-1/k)."""
    entries = list(spec.entries)
    beta = entries[0] if entries else num(1)
    for e in entries[1:]:
        beta = mul(beta, e)
    return beta, add(power(spec.gamma, num(spec.k)), beta)


def log_gradient(spec) -> list:
    """g = grad log(gamma^k / beta) = k grad(gamma) / gamma - sum_j grad(e_j) / e_j; dphi = h g, h > 0 where gamma > 0."""
    grads = []
    for name in spec.body:
        g = mul(num(spec.k), div(derivative(spec.gamma, name), spec.gamma))
        for e in spec.entries:
            g = sub(g, div(derivative(e, name), e))
        grads.append(g)
    return grads


def _env(spec, b) -> dict:
    return env(spec.body, b)


MAX_ZEROS = 256  # the disjointness test is pairwise: this bounds it to ~32000 box comparisons
def _point(spec, p) -> dict:
    return env(spec.body, p)


def _leaf_fails(field: Field, spec, zeros, leaf, kind: str, idx, allowed: str, fast: int = 0) -> str | None:
    """Why the leaf tag fails, or None: o:j e_j < 0; x:i N_i != 0; z:q in zeros[q].box; b:i gamma > 0, N_i != 0;
    n inside int B with gamma >= 0; g:q a sign of g . v inside B (slopes.py); c another component
    (component.py checks the classes).  fast: 0 exact (Tape.run), 1 compiled balls (Tape.balls), 2 balls with
    tight products; each rigorous, so any of them proving the tag proves it."""
    if kind not in allowed or (kind in "nc") != (idx is None):
        return "tag not allowed here"
    if idx is not None and kind != "g" and idx >= (len(zeros) if kind == "z" else field.m if kind == "o" else field.n):
        return "no such zero, entry or component"
    if kind == "c":
        return None
    if kind == "z" and not inside_translate(leaf, zeros[idx].box, spec.periodic):
        return f"not inside zeros[{idx}].box"
    balls = box_balls(spec.body, leaf) if fast else None
    values = balls[0] if balls else _env(spec, leaf)
    tight = fast == 2

    def run(tape: Tape, values, mode, which=None):
        return tape.balls(values, mode, which, tight) if fast else tape.run(values, mode, which)

    if kind == "o":
        return None if run(field.levels, values, ENCLOSE, (idx,))[0] < 0 else f"e_{idx} not < 0"
    # N is built from derivative formulas, blind to a jump (atan2 across its cut): phi must be C^2 on
    # every leaf that may meet B, so gamma and every e_j are evaluated with each op inside its smooth domain
    levels = run(field.levels, values, SMOOTH)
    if kind == "z":
        return None
    if kind == "b" and not levels[field.m] > 0:
        return "gamma not > 0"
    if kind in "xb":
        return None if nonzero(run(field.N, values, ENCLOSE, (idx,))[0]) or _mean_value_excludes(
            field, spec, leaf, values, idx, balls, tight) else f"N_{idx} may vanish"
    if kind == "g":
        return slope_fails(field.slopes, spec.k, levels, values, idx, field.n, run)
    if not all(v > 0 for v in levels[:field.m]):
        return "not inside int B"
    return None if field.gamma_nonnegative or levels[field.m] >= 0 else "gamma not >= 0"


def _mean_value_excludes(field: Field, spec, leaf, values, i: int, balls, tight: bool = False) -> bool:
    """N_i(m) + sum_j DN_ij(leaf) (leaf_j - m_j) excludes 0, m the leaf's midpoint: the mean value theorem (N is
    C^1 on the leaf, gamma and every e_j being smooth there) puts N_i(leaf) inside it.  balls: box_balls of the
    leaf (the ball evaluation), or None (exact)."""
    n = field.n
    row_slots = tuple(i * n + j for j in range(n))
    if balls is not None:
        acc = field.N.balls(balls[1], ENCLOSE, (i,), tight)[0]
        for d_ij, offset in zip(field.DN.balls(values, ENCLOSE, row_slots, tight), balls[2]):
            acc += d_ij * offset
        return nonzero(acc)
    m = tuple((lo + hi) / 2 for lo, hi in leaf)
    acc = field.N.run(_point(spec, m), ENCLOSE, (i,))[0]
    row = field.DN.run(values, ENCLOSE, row_slots)
    for j, ((lo, hi), mj) in enumerate(zip(leaf, m)):
        acc = iv_add(acc, iv_mul(row[j], box_value(lo - mj, hi - mj)))
    return nonzero(acc)


def leaf_failure(field: Field, spec, zeros, leaf, kind: str, idx, allowed: str) -> str | None:
    """Why the leaf tag fails, or None: tried with balls first (unless BALLS is off), then with tight products,
    then exactly, so the leaf is accepted when a rigorous evaluation proves its tag and rejected only when the
    exact one fails too."""
    for fast in (1, 2) if BALLS.get() else ():
        try:
            if _leaf_fails(field, spec, zeros, leaf, kind, idx, allowed, fast) is None:
                return None
        except (ArithmeticError, ValueError):  # DomainError or an enclosure arb could not form: go on
            pass
    try:
        return _leaf_fails(field, spec, zeros, leaf, kind, idx, allowed, False)
    except DomainError as err:
        return f"domain error: {err}"


def check_leaves(field: Field, spec, zeros, tree, root, allowed: str) -> int:
    """Every leaf's tag holds; with `[body] component`, "c" leaves are allowed and the classes are checked."""
    rebuilt, kinds = leaves(tree, root), []
    allowed = allowed + "g" + ("c" if spec.component else "")
    for pos, (leaf, text) in enumerate(rebuilt):
        kind, idx = tag(text, f"leaf {pos}")
        failure = leaf_failure(field, spec, zeros, leaf, kind, idx, allowed)
        if failure:
            raise CertError("tree", f"leaf {pos} ({text}): {failure}")
        kinds.append((leaf, kind))
    if spec.component:
        check_component(spec, kinds, root)
        held = {idx for (_, text) in rebuilt for kind, idx in [tag(text, "leaf")] if kind == "z"}
        if held != set(range(len(zeros))):
            raise CertError("component", "a listed zero has no \"z\" leaf, so it is not shown to lie in B")
    return len(rebuilt)


@dataclass(frozen=True)
class Zero:
    box: tuple
    m: tuple
    Y: tuple
    index: int


def _read_zero(raw, q: int, n: int) -> Zero:
    keys(raw, {"box", "m", "Y", "index"}, f"zeros[{q}]")
    return Zero(box(raw["box"], n, f"zeros[{q}].box"), vector(raw["m"], n, f"zeros[{q}].m"),
                matrix(raw["Y"], n, f"zeros[{q}].Y"), integer(raw["index"], 0, n, f"zeros[{q}].index"))


def check_zero(field: Field, spec, z: Zero, q: int) -> tuple[str, bool]:
    """Krawczyk and index of zero q; returns (d in the box: yes/no/unknown, gamma > 0 on the box)."""
    if not contains_point(z.box, z.m):
        raise CertError("krawczyk", f"zero {q}: m is not inside its box")
    over, n = _env(spec, z.box), field.n
    try:
        levels = field.levels.run(over, SMOOTH)
        if not all(v > 0 for v in levels[:field.m]):
            raise CertError("krawczyk", f"zero {q}: the box is not inside int B")
        field.N.run(over, SMOOTH)  # N is C^1 on the box
        nm, dn = field.N.run(_point(spec, z.m)), field.DN.run(over)
    except DomainError as err:
        raise CertError("krawczyk", f"zero {q}: domain error: {err}") from None
    bad = krawczyk_inside(z.m, z.Y, nm, [dn[l * n:(l + 1) * n] for l in range(n)], z.box)
    if bad is not None:
        raise CertError("krawczyk", f"zero {q}: K is not inside the interior of its box (coordinate {bad})")
    member: list[list] = []  # the midpoint of DN(box) intersected with its transpose: a symmetric member
    for i in range(n):
        member.append([])
        for j in range(n):
            (a_lo, a_hi), (b_lo, b_hi) = bounds(dn[i * n + j]), bounds(dn[j * n + i])
            if max(a_lo, b_lo) > min(a_hi, b_hi):
                raise CertError("inertia", f"zero {q}: DN(box) has no symmetric member")
            member[i].append((max(a_lo, b_lo) + min(a_hi, b_hi)) / 2)
    neg, nul, _ = inertia(member)
    if nul:
        raise CertError("inertia", f"zero {q}: the symmetric member of DN(box) is singular")
    if neg != z.index:
        raise CertError("inertia", f"zero {q}: index is {neg}, not {z.index}")
    return point_in_box(spec, z.box, spec.destination), levels[field.m] > 0


def check_morse(cert: dict, spec) -> str | Refuted:
    """navigation.morse: the listed zeros are exactly the critical points of phi in B, with their indices.

    PROVED: one zero of index 0, at d; the others have gamma > 0; the tree shows the list complete.  Then
    sum_q (-1)^index_q = chi(B) by Poincare-Hopf (grad phi points outward on the boundary, which
    navigation.boundary certifies), so a declared chi that differs is a wrong spec value, named in the summary,
    never a refutation of phi.  chi must be known (declared or a sphere world's) for PROVED, as the spec format
    says.  REFUTED "spurious_minimum": a zero of index 0 with gamma > 0 away from d.
    """
    refuted = cert["verdict"] == "REFUTED"
    base = {"domain", "tree", "zeros", "euler_characteristic"}
    ev = evidence(cert, base, base | {"reason"} | ({"path"} if spec.component else set()))
    n, reason, chi = len(spec.body), ev.get("reason"), ev["euler_characteristic"]
    if refuted and reason != "spurious_minimum":
        raise CertError("format", f"evidence.reason {reason!r:.40} is not \"spurious_minimum\" (a count that differs "
                        "from a declared chi refutes the declared value, not phi)")
    if not (chi is None or type(chi) is int) or chi != spec.chi:
        raise CertError("euler", f"euler_characteristic {chi!r:.20} is not chi(B) = {spec.chi} of the spec")
    root = box(ev["domain"], n, "domain")
    if not isinstance(ev["zeros"], list) or len(ev["zeros"]) > MAX_ZEROS:
        raise CertError("format", f"zeros: expected a list of at most {MAX_ZEROS} zeros")
    zeros = [_read_zero(raw, q, n) for q, raw in enumerate(ev["zeros"])]
    full = not refuted or ev["tree"] != []
    if full:
        check_domain(spec, root)
        leaves(ev["tree"], root)
    for p, zp in enumerate(zeros):
        if spec.periodic and not all(hi - lo < TWO_PI[0] for lo, hi in zp.box):
            raise CertError("disjoint", f"zeros[{p}].box is not shorter than 2*pi")
        for q in range(p):
            if not any(_disjoint(a, b, spec.periodic) for a, b in zip(zp.box, zeros[q].box)):
                raise CertError("disjoint", f"zero boxes {q} and {p} may overlap")
    field = navigation_field(spec)
    found = [check_zero(field, spec, z, q) for q, z in enumerate(zeros)]
    # on a plane with [body] bounds B is the free space inside them: a zero box (free: every e_j > 0 on it) lies
    # inside the bounds or, as no face point is free (check_faces), wholly outside them, a zero of N that is not in B
    faced = spec.bounds is not None and spec.sphere_world is None and not spec.periodic and not spec.component
    in_b = [not faced or inside(z.box, spec.bounds) for z in zeros]
    at_d = [q for q, (d_in, _) in enumerate(found) if d_in == "yes"]
    if len(at_d) == 1 and not all(isinstance(v, fmpq) and v == 0 for v in field.N.run(_point(spec, spec.destination))):
        at_d = []
    minima = [q for q, z in enumerate(zeros) if z.index == 0 and in_b[q]]
    total = sum((-1) ** z.index for q, z in enumerate(zeros) if in_b[q])
    phi_points = all(q in at_d or pos or not in_b[q] for q, (_, pos) in enumerate(found))
    if not refuted:
        if len(minima) != 1 or minima != at_d:
            raise CertError("morse", f"minima {minima} are not exactly the destination's zero {at_d}")
        if not phi_points:
            raise CertError("morse", "a zero other than d does not have gamma > 0 on its box")
        if chi is None:
            raise CertError("morse", "chi(B) is unknown: the spec declares no euler_characteristic")
        if spec.component and not field.gamma_nonnegative:
            raise CertError("component", "gamma is not visibly >= 0: phi = 1 on the boundary of each component is "
                            "not known, so d being the only minimum does not make B one component")
    else:
        spurious = [q for q, (z, (d_in, pos)) in enumerate(zip(zeros, found)) if z.index == 0 and pos and d_in == "no"]
        if not spurious:
            raise CertError("morse", "no zero of index 0 with gamma > 0 away from d")
        if spec.component:
            shown = spurious[check_path(field, spec, ev["path"], [zeros[q] for q in spurious])]
        else:  # one of them must lie in B
            shown = next((q for q in spurious if in_bounds(spec, zeros[q].box)), -1)
            if shown < 0:
                raise CertError("morse", "every spurious minimum's box is not inside [body] bounds (B is the free "
                                "space inside them)")
    count = check_leaves(field, spec, zeros, ev["tree"], root, "oxz") if full else 0
    past = "" if all(in_b) else f" ({len(in_b) - sum(in_b)} of them past [body] bounds, not in B)"
    if not refuted and total != chi:
        return (f"{len(zeros)} zeros{past}, {count} leaves; WARNING: the declared euler_characteristic {chi} is wrong: "
                f"the certified complete list gives chi(B) = {total} (Poincare-Hopf)")
    if refuted:
        z = zeros[shown]
        radius = reach(z.box, z.m)  # the Krawczyk centre m and the box holding the zero
        return refutation(f"zeros[{shown}] is a zero of N of index 0 with gamma > 0 away from d, in B: a spurious "
                          f"local minimum of phi ({len(zeros)} zeros{past}, {count} leaves)", "minimum", spec.body,
                          z.m, radius, **_phi_at(spec, z.m), index=0, box_radius=float(radius))
    return f"{len(zeros)} zeros{past}, {count} leaves"


def _phi_at(spec, point) -> dict:
    """{"phi": phi(point)} (phi = gamma (gamma^k + beta)^(-1/k)), shown with a spurious minimum; {} where it cannot
    be evaluated: a displayed value, never a condition of the verdict."""
    phi = mul(spec.gamma, power(beta_and_total(spec)[1], num(Fraction(-1, spec.k))))
    try:
        return {"phi": approx(Tape([phi], spec.body).run(_point(spec, point))[0])}
    except (ValueError, ArithmeticError):  # DomainError is an ArithmeticError
        return {}


def check_boundary(cert: dict, spec) -> str | Refuted:
    """navigation.boundary: gamma >= 0 on B; gamma > 0 on a neighbourhood of the boundary, and N != 0 at every point
    of int B in it (on the boundary itself N may vanish: at a corner of B, where two e_j vanish, beta and grad beta
    do, so N = 0 there although phi = 1 is no critical value in int B).

    REFUTED {"point": b}: every e_j(b) >= 0 (b in B) and gamma(b) < 0, so phi < 0 there."""
    ev = evidence(cert, {"domain", "tree"}, {"point"})
    if cert["verdict"] == "REFUTED":
        point = vector(ev["point"], len(spec.body), "point")
        witness_in_b(spec, tuple((x, x) for x in point), "boundary", "the point")
        values = Tape(list(spec.entries) + [spec.gamma], spec.body).run(_point(spec, point))
        if not all(v >= 0 for v in values[:-1]) or not values[-1] < 0:
            raise CertError("boundary", "the point is not certified in B with gamma < 0")
        return refutation("gamma < 0 at a point of B, so phi < 0 there", "gamma_negative", spec.body, point,
                          gamma=approx(values[-1]))
    root = box(ev["domain"], len(spec.body), "domain")
    check_domain(spec, root)
    return f"{check_leaves(navigation_field(spec), spec, [], ev['tree'], root, 'obn')} leaves"
