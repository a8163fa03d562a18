"""Leaves "g:q" of the navigation trees: a sign of the slope g . v on the leaf's points inside B.

g = grad log(gamma^k / beta) = k grad(gamma) / gamma - sum_j grad(e_j) / e_j, and N = gamma beta g in int B.
q names an integer direction v in {-2, ..., 2}^n, v != 0: q = sum_i (v_i + 2) 5^i.  The leaf claims, from
enclosures over the whole closed leaf:

- gamma > 0 and every e_j evaluated in the SMOOTH sense, and every e_j somewhere > 0 on the leaf;
- for every e_j that may vanish on the leaf, D_v e_j = grad(e_j) . v > 0 on the leaf (each e_j <= 0 that the
  leaf meets grows strictly along v);
- the upper bound of g . v over the leaf's points with every e_j > 0 is < 0: an entry with e_j > 0 on the leaf
  contributes the enclosure of -D_v e_j / e_j, an entry that may vanish at most -(D_v e_j)_lo / e_j,hi.

Then on the leaf N = gamma beta g != 0 in int B (no zero of N there), phi = 1 at the leaf's boundary points
(beta = 0 < gamma), and every boundary point of B in the leaf is a limit of points of int B (move along v).
This holds at corners of B, where several entries vanish and N = 0 itself (beads on a necklace).
"""

from __future__ import annotations

from flint import fmpq

from certify.kernel.balls import ENCLOSE, Tape, bounds
from certify.kernel.calculus import derivative

RADIUS = 2  # direction entries in {-RADIUS, ..., RADIUS}


def direction(q: int, n: int) -> tuple[int, ...] | None:
    """The direction v named by q, or None (q out of range or v = 0)."""
    base = 2 * RADIUS + 1
    if not 0 <= q < base ** n:
        return None
    v = tuple((q // base ** i) % base - RADIUS for i in range(n))
    return v if any(v) else None


def slope_tape(spec) -> Tape:
    """Row i (i = 0..n-1) of m + 1 outputs: D_i gamma, D_i e_0, ..., D_i e_{m-1}."""
    rows = []
    for name in spec.body:
        rows.append(derivative(spec.gamma, name))
        rows.extend(derivative(e, name) for e in spec.entries)
    return Tape(rows, spec.body)


def _upper_ratio(num_lo: fmpq, num_hi: fmpq, den_lo: fmpq, den_hi: fmpq) -> fmpq:
    """The upper bound of a / b over a in [num_lo, num_hi], b in [den_lo, den_hi], den_lo > 0."""
    return num_hi / den_lo if num_hi >= 0 else num_hi / den_hi


def slope_fails(tape: Tape, k: int, levels: list, values: dict, q: int, n: int, run=Tape.run) -> str | None:
    """Why the leaf fails "g:q", or None; levels = [e_0..e_{m-1}, gamma] (SMOOTH); run: Tape.run over exact
    values or Tape.balls over balls (the rows are then read through their exact rational bounds)."""
    v, m = direction(q, n), len(levels) - 1
    if v is None:
        return f"{q} names no direction"
    g_lo, g_hi = bounds(levels[m])
    if not g_lo > 0:
        return "gamma not > 0"
    used = [i for i in range(n) if v[i]]
    rows = run(tape, values, ENCLOSE, tuple(i * (m + 1) + c for i in used for c in range(m + 1)))

    def along(c: int) -> tuple[fmpq, fmpq]:  # the enclosure of sum_i v_i D_i (gamma or e_{c-1})
        lo, hi = fmpq(0), fmpq(0)
        for pos, i in enumerate(used):
            a, b = bounds(rows[pos * (m + 1) + c])
            lo, hi = (lo + v[i] * a, hi + v[i] * b) if v[i] > 0 else (lo + v[i] * b, hi + v[i] * a)
        return lo, hi

    lo, hi = along(0)
    total = _upper_ratio(k * lo, k * hi, g_lo, g_hi)
    for j in range(m):
        e_lo, e_hi = bounds(levels[j])
        if not e_hi > 0:
            return f"e_{j} not > 0 anywhere on the leaf"
        a_lo, a_hi = along(1 + j)
        if e_lo > 0:
            total += _upper_ratio(-a_hi, -a_lo, e_lo, e_hi)
        elif a_lo > 0:
            total += -a_lo / e_hi
        else:
            return f"e_{j} may vanish on the leaf and D_v e_{j} is not > 0 (v = {v})"
    return None if total < 0 else f"g . v not < 0 on the leaf inside B (v = {v})"
