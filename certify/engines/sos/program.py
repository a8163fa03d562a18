"""SOS programs: affine polynomial targets, Gram blocks with multipliers, equality multipliers.

One constraint states, for decision scalars t,

    target_0 + sum_k t_k target_k = sum_b (V_b^T z_b)^T R_b (V_b^T z_b) * prod_{i in I_b} g_i
                                    + sum_j lambda_j h_j,      R_b PSD,

where z_b is a monomial vector and V_b (rational, full column rank, default I) restricts
the Gram matrix Q_b = V_b R_b V_b^T to a face of the PSD cone (facial reduction at known
zeros).  A program is a list of constraints sharing t, with an optional linear objective.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from math import comb

from certify.engines.sos import basis as B
from certify.kernel import poly as P


@dataclass(frozen=True)
class Block:
    multiplier: tuple[int, ...]
    basis: tuple[B.Mono, ...]
    face: tuple[tuple[Fraction, ...], ...] | None = None   # rows of V (len(basis) x r), None = identity

    @property
    def size(self) -> int:
        return len(self.face[0]) if self.face else len(self.basis)


@dataclass(frozen=True)
class Constraint:
    coords: tuple[str, ...]
    target: tuple[dict, ...]
    inequalities: tuple[dict, ...]
    equalities: tuple[dict, ...]
    blocks: tuple[Block, ...]
    lambda_bases: tuple[tuple[B.Mono, ...], ...]
    degree: int = 0


@dataclass(frozen=True)
class Program:
    constraints: tuple[Constraint, ...]
    decisions: int = 0
    objective: tuple[Fraction, ...] | None = None   # minimise objective . t
    names: tuple[str, ...] = field(default=())


def default_degree(target: Sequence[dict], inequalities: Sequence[dict], equalities: Sequence[dict]) -> int:
    """The smallest even degree covering the target and every constraint."""
    d = max([P.degree(t) for t in target] + [P.degree(g) for g in inequalities]
            + [P.degree(h) for h in equalities] + [0])
    return d + (d % 2)


# Caps on the SDP, checked before anything is handed to the solver: Clarabel aborts the process (a
# Rust allocation failure) when it runs out of memory, and its scaling of a PSD cone of side n is a
# dense matrix of (n (n + 1) / 2)^2 numbers (5.7 GB for n = 231).
MAX_GRAM_SIDE = 80  # Clarabel: 3 s at a side of 66, 60 s at 120 (time grows like side^5 or faster)
MAX_CONE_ENTRIES = 20_000_000  # sum over blocks of (side (side + 1) / 2)^2: about 160 MB of scalings
MAX_FACE_ENTRIES = 20_000_000  # nonzeros of V kron V, the facial reduction of one block
MAX_EQUATIONS = 600  # coefficient equations, solved densely over the rationals; bounds every basis and multiplier


class TooLarge(ValueError):
    """An SDP beyond the caps, refused before it is built (a usage error: lower the degree)."""


def _count_upto(n: int, degree: int) -> int:
    return comb(n + degree, n) if degree >= 0 else 0


def check_size(n: int, target: Sequence[dict], inequalities: Sequence[dict] = (), equalities: Sequence[dict] = (),
               degree: int | None = None) -> None:
    """Raise TooLarge when the Putinar program at `degree` could exceed the caps (counts only, nothing built)."""
    degree = default_degree(target, inequalities, equalities) if degree is None else degree
    active = len(B.active_coordinates(list(target) + list(inequalities) + list(equalities), n))
    if _count_upto(active, degree) > MAX_EQUATIONS:
        raise TooLarge(f"degree {degree} in {active} coordinates gives up to {_count_upto(active, degree)} coefficient "
                       f"equations, solved exactly over the rationals (the cap is {MAX_EQUATIONS}); lower --degree "
                       f"or use fewer variables")


def _check_blocks(blocks, degree: int) -> None:
    for b in blocks:
        nonzeros = sum(1 for row in b.face or () for x in row if x) ** 2
        if nonzeros > MAX_FACE_ENTRIES:
            raise TooLarge(f"degree {degree}: the facial reduction of a Gram block of side {len(b.basis)} needs "
                           f"{nonzeros} nonzeros (the cap is {MAX_FACE_ENTRIES}); lower --degree")
    sides = [b.size for b in blocks]
    entries = sum((k * (k + 1) // 2) ** 2 for k in sides)
    if max(sides, default=0) > MAX_GRAM_SIDE or entries > MAX_CONE_ENTRIES:
        raise TooLarge(f"degree {degree} needs Gram blocks of sides {sides[:8]}{'...' if len(sides) > 8 else ''} "
                       f"(the caps are a side of {MAX_GRAM_SIDE} and {MAX_CONE_ENTRIES} entries of cone scalings, "
                       f"the solver's memory); lower --degree or use fewer variables")


def build_constraint(coords, target, inequalities=(), equalities=(), degree: int | None = None,
                     products: bool = False, zeros: Sequence[Sequence[Fraction]] = (),
                     directions: Sequence[Sequence[Fraction]] = ()) -> Constraint:
    """Putinar's form at the given degree (each sigma_b g_b of degree <= degree).

    Unconstrained targets get the Newton-polytope basis; on a variety the bases skip
    monomials reducible modulo the equalities.  `zeros` are exact points of K where the
    target vanishes: there every sigma_b with g_b > 0 must vanish, so z_b(x0) is in the
    kernel of Q_b and the block is restricted to the orthogonal complement.  `directions`
    (unconstrained targets only) are exact v where the target's top-degree form vanishes:
    there the top-degree monomials of z at v are in the kernel of Q.
    """
    n = len(coords)
    target = tuple(target)
    inequalities, equalities = tuple(inequalities), tuple(equalities)
    degree = default_degree(target, inequalities, equalities) if degree is None else degree
    check_size(n, target, inequalities, equalities, degree)
    active = B.active_coordinates(list(target) + list(inequalities) + list(equalities), n)
    mults: list[tuple[int, ...]] = [()] + [(i,) for i in range(len(inequalities))]
    if products:
        mults += [(i, j) for i in range(len(inequalities)) for j in range(i + 1, len(inequalities))]
    blocks = []
    for mult in mults:
        g = P.constant(1, n)
        for i in mult:
            g = P.mul(g, inequalities[i])
        half = (degree - P.degree(g)) // 2
        if half < 0:
            continue
        if not inequalities and not equalities and not mult:
            support = set().union(*[set(t) for t in target])
            monos = B.newton_half_basis(support, n)
        else:
            monos = B.reduce_modulo(B.monomials_upto(n, half, active), equalities)
        if monos:
            rows = [[_monomial_value(m, z) for m in monos] for z in zeros if P.evaluate(g, list(z)) > 0]
            if directions and not inequalities and not equalities and not mult:
                top = max(sum(m) for m in monos)
                if 2 * top == max(P.degree(t) for t in target):
                    rows += [[_monomial_value(m, v) if sum(m) == top else Fraction(0) for m in monos]
                             for v in directions]
            face = _face(monos, rows)
            if face != ():
                blocks.append(Block(mult, tuple(monos), face))
    _check_blocks(blocks, degree)
    lambdas = tuple(tuple(B.monomials_upto(n, degree - P.degree(h), active)) for h in equalities)
    return Constraint(tuple(coords), target, inequalities, equalities, tuple(blocks), lambdas, degree)


def _face(monos, rows):
    """Rows of a rational basis V of {v : r . v = 0 for every row r}; None if no row; () if trivial."""
    if not rows:
        return None
    from math import lcm

    import flint

    ints = []
    for r in rows:
        den = lcm(*(x.denominator for x in r))
        ints.append([int(x * den) for x in r])
    null, nullity = flint.fmpz_mat(ints).nullspace()
    if nullity == 0:
        return ()
    cols = [[Fraction(int(null[i, j])) for i in range(len(monos))] for j in range(nullity)]
    if nullity == len(monos):
        return None
    return tuple(tuple(cols[j][i] for j in range(nullity)) for i in range(len(monos)))


def _monomial_value(m, z) -> Fraction:
    v = Fraction(1)
    for x, e in zip(z, m):
        if e:
            v *= Fraction(x) ** e
    return v
