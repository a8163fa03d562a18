"""`[body] component = "destination"`: B is the connected component of the free space F = {every e_j >= 0} that
holds d, certified on the leaves of a tree over the root box with no topology library.

The leaves are split into B-leaves (every tag but "o:j" and "c"), other-component leaves ("c") and leaves
certified outside F ("o:j", which need no class).  The checks: no B-leaf meets a "c" leaf as closed boxes
(modulo 2 pi on a torus: a "c" box is translated by 2 pi k, 2 pi enclosed by rationals, so a near miss counts
as a meeting), and d (modulo 2 pi) lies in a B-leaf.

Claim.  Let F_B be the points of F in B-leaves.  F_B is closed in F (a finite union of closed boxes).  It is open
in F: a point p of F_B has a lift inside the root box's interior (every side is longer than 2 pi); the leaves
holding that lift cover a neighbourhood of it, none is "o" (e_j < 0 on its closed box) nor "c" (it would meet
a B-leaf at p), so the neighbourhood's points of F are in F_B.  So F_B is a union of components of F, and it
holds d: F_B contains B.  The navigation certificates then prove their claims over F_B, a superset of B;
navigation.morse ("d is the only minimum") makes F_B exactly B (see navigation.py).

The meeting test is a grid hash (cells of one dyadic size per coordinate) with exact comparisons of the
candidate pairs; its work (cells visited plus pairs compared) is counted against MAX_COMPONENT_WORK.
"""

from __future__ import annotations

from fractions import Fraction
from itertools import product
from math import ceil, prod

from flint import fmpq

from certify.kernel.balls import DomainError, env
from certify.kernel.boxes import CertError, box
from certify.kernel.domain import TWO_PI, point_in_box

# 2 pi enclosed by short rationals (checked against the kernel's own enclosure): translates stay cheap to compare
TURN = (Fraction(6283185307, 10**9), Fraction(6283185308, 10**9))
if not (TURN[0] <= TWO_PI[0] and TWO_PI[1] <= TURN[1]):
    raise AssertionError("TURN does not enclose 2 pi")
MAX_COMPONENT_WORK = 30_000_000  # cells visited + pairs compared: a count, the same on every machine


def _meets(a, b) -> bool:
    return all(alo <= bhi and blo <= ahi for (alo, ahi), (blo, bhi) in zip(a, b))


def _q(x) -> fmpq:
    return fmpq(x.numerator, x.denominator)


def _exact_box(b) -> tuple:
    """The box with fmpq endpoints (the same rationals; fmpq arithmetic is C-level)."""
    return tuple((_q(lo), _q(hi)) for lo, hi in b)


def _turns(root) -> list[list[tuple]]:
    """Per coordinate, the enclosures (k TURN_lo, k TURN_hi) sorted, of 2 pi k for |k| <= the root side / 6 + 1."""
    out = []
    for rlo, rhi in root:
        reach = ceil((rhi - rlo) / 6) + 1  # 2 pi > 6
        out.append([(min(k * _q(TURN[0]), k * _q(TURN[1])), max(k * _q(TURN[0]), k * _q(TURN[1])))
                    for k in range(-reach, reach + 1)])
    return out


def _translates(spec, leaf, root, turns) -> list:
    """The leaf and (on a torus) its translates by 2 pi k that meet the root box, each enlarged to hold every
    translate by the rational enclosure of 2 pi k (turns: _turns(root))."""
    if not spec.periodic:
        return [leaf]
    out: list[tuple] = [()]
    for (lo, hi), (rlo, rhi), shifts in zip(leaf, root, turns):
        sides = []
        for t_lo, t_hi in shifts:
            side = (lo + t_lo, hi + t_hi)
            if side[0] <= rhi and rlo <= side[1]:
                sides.append(side)
        out = [b + (s,) for b in out for s in sides]
    return out


def _near_mod(x: float, lo: float, hi: float, periodic: bool) -> bool:
    """x within 1e-6 of [lo, hi], modulo 2 pi when periodic (floats: a filter before the exact test)."""
    if periodic:
        x = lo + (x - lo) % 6.283185307179586
        return x <= hi + 1e-6 or x >= lo + 6.283185307179586 - 1e-6
    return lo - 1e-6 <= x <= hi + 1e-6


def _cells(b, root, h) -> list[range]:
    """The grid cells (per coordinate, a range of indices) a closed box meets (fmpq boxes)."""
    return [range(int(((lo - rlo) / step).floor()), int(((hi - rlo) / step).floor()) + 1)
            for (lo, hi), (rlo, _), step in zip(b, root, h)]


def check_component(spec, rebuilt, root) -> str:
    """rebuilt: the (box, kind) leaves.  Raises CertError unless B-leaves and "c" leaves never meet and d is in a
    B-leaf; returns a summary."""
    ours = [leaf for leaf, kind in rebuilt if kind not in ("o", "c")]
    others = [leaf for leaf, kind in rebuilt if kind == "c"]
    d = tuple(float(x) for x in spec.destination)
    close = [leaf for leaf in ours if all(_near_mod(x, float(lo), float(hi), spec.periodic) for x, (lo, hi) in
                                          zip(d, leaf))]  # a float filter; the exact test decides
    if not any(point_in_box(spec, leaf, spec.destination) == "yes" for leaf in close):
        raise CertError("component", "d is not certified to lie in a leaf of B (a leaf other than \"o:j\" and \"c\")")
    if not others:
        return f"{len(ours)} leaves of B, no other component"
    # one cell size per coordinate: the median side of the "c" leaves, a dyadic fraction of the root side
    h = []
    for i, (rlo, rhi) in enumerate(root):
        sides = sorted(leaf[i][1] - leaf[i][0] for leaf in others)
        step = Fraction(rhi - rlo)
        while step / 2 >= sides[len(sides) // 2]:
            step /= 2
        h.append(step)
    work = [0]

    def spend(n: int) -> None:
        work[0] += n
        if work[0] > MAX_COMPONENT_WORK:
            raise CertError("component", f"the adjacency check exceeds its budget of {MAX_COMPONENT_WORK} steps")

    grid: dict[tuple, list] = {}
    root, cell = _exact_box(root), [_q(step) for step in h]
    turns = _turns(root) if spec.periodic else []
    others, ours = [_exact_box(b) for b in others], [_exact_box(b) for b in ours]
    for leaf in others:
        for b in _translates(spec, leaf, root, turns):
            cells = _cells(b, root, cell)
            spend(prod(len(r) for r in cells))
            for key in product(*cells):
                grid.setdefault(key, []).append(b)
    for leaf in ours:
        cells = _cells(leaf, root, cell)
        spend(prod(len(r) for r in cells))
        for key in product(*cells):
            near = grid.get(key, [])
            spend(len(near))
            if any(_meets(leaf, b) for b in near):
                where = ", ".join(f"{name} in [{float(lo):.6g}, {float(hi):.6g}]" for name, (lo, hi) in
                                  zip(spec.body, leaf))
                raise CertError("component", f"a leaf of B ({where}) meets a leaf of another component (\"c\")")
    return f"{len(ours)} leaves of B, {len(others)} of other components, none meeting"


MAX_PATH = 100_000


def check_path(field, spec, raw, targets: list) -> int:
    """B is the component of d: a chain of boxes inside int B (every e_j > 0), each meeting the next (in R^n, no
    translation), the first holding d (modulo 2 pi), the last meeting a target zero's box, joins d to that zero.
    Returns the index in `targets` of the first zero the last box meets."""
    if not isinstance(raw, list) or not 0 < len(raw) <= MAX_PATH:
        raise CertError("format", f"path: expected a list of 1 to {MAX_PATH} boxes")
    chain = [box(b, field.n, f"path[{i}]") for i, b in enumerate(raw)]
    for i, b in enumerate(chain):
        try:
            values = field.levels.run(env(spec.body, b))
        except DomainError as err:
            raise CertError("component", f"path[{i}]: domain error: {err}") from None
        if not all(v > 0 for v in values[:field.m]):
            raise CertError("component", f"path[{i}] is not certified inside int B")
        if i and not all(lo <= b_hi and b_lo <= hi for (lo, hi), (b_lo, b_hi) in zip(chain[i - 1], b)):
            raise CertError("component", f"path[{i}] does not meet path[{i - 1}]")
    if point_in_box(spec, chain[0], spec.destination) != "yes":
        raise CertError("component", "path[0] does not hold d")
    met = [q for q, z in enumerate(targets)
           if all(lo <= z_hi and z_lo <= hi for (lo, hi), (z_lo, z_hi) in zip(chain[-1], z.box))]
    if not met:
        raise CertError("component", "the last box of the path meets no spurious minimum's box")
    return met[0]
