"""The root box of B and its translates: the domain every tree of a certificate must cover.

A sphere world's box holds the workspace; a plane's `[body] bounds` must have no point of B on a face (each face
bisected until some e_j < 0 is certified); a torus box has every side longer than 2 pi, with every entry and
gamma visibly 2 pi-periodic.  Boxes on a torus are compared modulo 2 pi.
"""

from __future__ import annotations

from fractions import Fraction
from math import ceil

from certify.kernel.balls import PI, DomainError, Tape, env
from certify.kernel.boxes import CertError, inside
from certify.kernel.calculus import periodic

TWO_PI = tuple(2 * Fraction(int(p.p), int(p.q)) for p in PI)  # TWO_PI[0] < 2 pi < TWO_PI[1]


def turns(k: int) -> tuple[Fraction, Fraction]:
    """Exact rational bounds of 2 pi k."""
    return min(k * TWO_PI[0], k * TWO_PI[1]), max(k * TWO_PI[0], k * TWO_PI[1])


def _shifts(a, b) -> range:
    # 2 pi > 6, so p + 2 pi k can meet [lo, hi] only for |k| <= max(|lo - p|, |hi - p|) / 6
    bound = ceil(max(abs(a), abs(b)) / 6) + 1
    return range(-bound, bound + 1)


def _disjoint(i, j, periodic: bool) -> bool:
    ks = _shifts(i[1] - j[0], i[0] - j[1]) if periodic else (0,)
    return all(j[0] + turns(k)[0] > i[1] or j[1] + turns(k)[1] < i[0] for k in ks)


def inside_translate(leaf, outer, periodic: bool) -> bool:
    """leaf inside outer, or (on a torus) inside outer + 2 pi k for an integer vector k."""
    return all((olo <= lo and hi <= ohi) or (periodic and any(
        lo - turns(k)[1] >= olo and hi - turns(k)[0] <= ohi for k in _shifts(lo - ohi, hi - olo) if k))
        for (lo, hi), (olo, ohi) in zip(leaf, outer))


def point_in_box(spec, b, p) -> str:
    """"yes", "no" or "unknown": whether p (modulo 2 pi on a torus) lies in the box b."""
    point = tuple((x, x) for x in p)
    if inside_translate(point, b, spec.periodic):
        return "yes"
    return "no" if any(_disjoint(x, side, spec.periodic) for x, side in zip(point, b)) else "unknown"


MAX_FACE_BOXES, MAX_FACE_DEPTH = 20_000, 40
_FACES_CHECKED: dict[str, bool] = {}  # spec sha256 -> faces certified (the check depends on the spec only)


def _face_outside(spec, levels: Tape, face, depth: int, budget: list) -> tuple | None:
    """None if some e_j < 0 on every point of the face box (bisected), else a sub-box where that is not certified."""
    stack = [(face, 0)]
    while stack:
        b, level = stack.pop()
        values = levels.run(env(spec.body, b))
        if any(v < 0 for v in values):
            continue
        wide = max(range(len(b)), key=lambda i: b[i][1] - b[i][0])
        budget[0] -= 1
        if level >= depth or budget[0] <= 0 or b[wide][1] == b[wide][0]:
            return b
        lo, hi = b[wide]
        mid = (lo + hi) / 2
        stack += [(b[:wide] + ((mid, hi),) + b[wide + 1:], level + 1), (b[:wide] + ((lo, mid),) + b[wide + 1:], level + 1)]
    return None


def check_faces(spec) -> None:
    """[body] bounds holds B: no point of B lies on a face of the box (some e_j < 0 at each face point, certified by
    bisecting the face).  Then the free points inside the box are open and closed in the free space, a union of
    its components that holds d, and B means that union.  A box that touches or cuts B is not certified."""
    if spec.sha256 in _FACES_CHECKED:
        return
    budget = [MAX_FACE_BOXES]
    try:
        levels = Tape(list(spec.entries), spec.body)
    except DomainError as err:
        raise CertError("domain", f"[body] bounds: the obstacle entries: {err}") from None
    for i, (lo, hi) in enumerate(spec.bounds):
        for side in (lo, hi):
            face = spec.bounds[:i] + ((side, side),) + spec.bounds[i + 1:]
            try:
                bad = _face_outside(spec, levels, face, MAX_FACE_DEPTH, budget)
            except DomainError as err:
                raise CertError("domain", f"[body] bounds: the face {spec.body[i]} = {side}: domain error: {err}") from None
            if bad is not None:
                where = ", ".join(f"{spec.body[j]} in [{float(a):.6g}, {float(b):.6g}]" for j, (a, b) in enumerate(bad))
                raise CertError("domain", f"[body] bounds: the face {spec.body[i]} = {side} is not certified outside B "
                                f"near ({where}); the box may cut or touch the free space: enlarge [body] bounds")
    _FACES_CHECKED[spec.sha256] = True


def c_not_periodic_in(spec, names) -> str | None:
    """The first of `names` in which some c_j is not visibly 2 pi-periodic (calculus.periodic, syntactic), or None."""
    return next((name for name in names if not all(periodic(cj, name) for cj in spec.c)), None)


def headings_periodic(spec, rule: str, why: str = "a heading is a point of S only modulo 2*pi") -> None:
    """On a circle (torus) of headings c is visibly 2 pi-periodic in every steering coordinate (calculus.periodic,
    syntactic), so any real standing for a heading (a probe, a branch value, a point past a seam) is a point of S."""
    name = None if spec.steering_bounds is not None else c_not_periodic_in(spec, spec.steering)
    if name is not None:
        raise CertError(rule, f"c is not visibly 2*pi-periodic in {name}: {why}")


def in_bounds(spec, region) -> bool:
    """region inside a plane's [body] bounds (True where none are declared or B is a torus)."""
    return spec.bounds is None or spec.periodic or inside(region, spec.bounds)


def witness_in_b(spec, region, rule: str, what: str = "the witness") -> None:
    """A refutation's witness (a box of body coordinates: a point, a segment, a box) holds points of B only: on a plane
    with [body] bounds B is the free space inside them (free points past a face are not B), so the witness must lie
    inside the bounds; with [body] component B is the component of d, which a free point need not be in (CertError:
    such a refutation needs a path from d, as navigation.morse's has)."""
    if spec.component:
        raise CertError(rule, f"[body] component is set: {what} may lie in the free space outside B")
    if not in_bounds(spec, region):
        raise CertError(rule, f"{what} is not inside [body] bounds (B is the free space inside them)")


def check_domain(spec, root) -> None:
    """The root box covers B (sphere world square, declared bounds whose faces miss B, or the whole torus)."""
    if spec.sphere_world is not None:
        w = spec.sphere_world
        reach = w.radius - w.robot_radius
        if not inside(tuple((c - reach, c + reach) for c in w.center), root):
            raise CertError("domain", "the root box does not contain the workspace square")
    elif spec.periodic:
        if not all(hi - lo > TWO_PI[1] for lo, hi in root):
            raise CertError("domain", "a side of the root box is not longer than 2*pi")
        for what, node in [(f"obstacles[{j}]", e) for j, e in enumerate(spec.entries)] + [("gamma", spec.gamma)]:
            for name in spec.body:
                if not periodic(node, name):
                    raise CertError("domain", f"{what} is not visibly 2*pi-periodic in {name}")
    elif spec.bounds is None or not inside(spec.bounds, root):
        raise CertError("domain", "the root box does not contain [body] bounds (a plane needs them)")
    else:
        check_faces(spec)
