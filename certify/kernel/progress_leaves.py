"""automaton.progress: the kernel's numbers on one leaf of the progress tree (certify.kernel.progress states the claim).

On a leaf (a box of B) the evaluator bounds phi^k = gamma^k / (gamma^k + beta) over the leaf and B (each e_j >= 0
there), and on a drive leaf with probe heading s_i: the DRIVE rate r (a lower bound of -d/dt phi where the alignment
a >= align_leave), the rate r_y (a lower bound of d/dt y there, y = log(beta / gamma^k), which rises as phi falls:
phi^k = 1 / (1 + e^y)), the alignment drift L (an upper bound of |d/dt a|), the curvature K (an upper bound of the
infinity norm max_a sum_b |f_sa sb| of f's Hessian in s over S x leaf, over P_lo; m = dim S steering coordinates, K =
max |f_ss| / P_lo for m = 1) and P_lo, a lower bound of |f(s_i, b)| (s_i a point of S); every bound rounded outward
(outward, BITS).

The form of f on a leaf, from its level ranges alone: the entries e_j within a factor INTERIOR on the leaf (all > 0)
are far, the others near.  With none near f = pi_log = g . c (g = grad log(gamma^k / beta)); else f = N . c / F, F the
product of the far e_j (navigation.partial_field: N / F = k B grad(gamma) - gamma (grad(B) + B sum_far grad(e_j) / e_j),
B the product of the near e_j; with none far, N . c itself).  Each is a positive multiple of N . c on the leaf, so
the alignment, the drift and K are those of the automaton; pi_log = f / (gamma B) and pi = F f / (k W^(1 + 1/k))
bound the rates with F between the products of the far entries' bounds (F cancels from pi_log: next to one wall
the rate of y does not pay for the width of the other entries' products).

Evaluation: every tape of a leaf (levels, the field with its Jacobian, the headings) runs as a compiled arb ball
program (Tape.balls, BITS_BALL = 128 bits; N and DN near the boundary with products of wide balls by their
endpoints); the dot products and the mean-value form combine the balls (wide products by endpoints).  The level
ranges, |f| and its derivatives' bounds are the exact ends of their balls; every number of the leaf (phi^k's beta
and psi, the rates, the drift, K) is a monotone expression in such bounds of positive quantities, evaluated in balls
and read once from the safe end, rounded outward to BITS bits.  Where a ball evaluation raises DomainError (a
domain it cannot decide, a non-finite value) that step of the leaf (the levels, or the fields and the contact
bound together) runs exactly (Tape.run, intervals.py) instead.  Balls are rigorous (arbcode.py), so every number
is a bound all the same; the rule depends on the leaf alone (not on BALLS, a search shortcut or the machine), so the
search and the kernel, which share this class, derive the same numbers.  fast=False (tests) runs every tape
exactly.

Why r_y: grad y = grad(beta) / beta - k grad(gamma) / gamma = -N / (gamma beta), so under DRIVE (b' = c v,
v = -gain p / (1 + |p|), p of the sign of f) d/dt y = -pi_log v = gain |pi_log| |p| / (1 + |p|), pi_log = N . c / (gamma beta):
scale-free where phi is flat (phi close to 1 far from d when gamma^k >> beta), where the rate of phi is not.
"""

from __future__ import annotations

from fractions import Fraction

from flint import arb, ctx, fmpq

from certify.kernel.arbcode import BITS as BITS_BALL
from certify.kernel.arbcode import ZERO, ball, to_ball
from certify.kernel.arbcode import _mul as ball_mul
from certify.kernel.balls import (
    ENCLOSE,
    SMOOTH,
    DomainError,
    Tape,
    ball_env,
    bounds,
    box_value,
    env,
    iv_add,
    iv_mul,
)
from certify.kernel.boxes import CertError
from certify.kernel.calculus import derivative
from certify.kernel.complete import steering_range
from certify.kernel.navigation import log_gradient, partial_field
from certify.kernel.plans import _drive


def heading_tape(spec) -> Tape:
    """[c_j, D_{s_a} c_j (a < m), D_{s_a} D_{s_b} c_j (a <= b < m), D_b0 c_j, ...] over (s, b), grouped by kind
    (a, then b, fastest after j; m = dim S: for m = 1 [c, D_s c, D_s^2 c, D_b c])."""
    steering = spec.steering
    nodes = list(spec.c) + [derivative(c, s) for s in steering for c in spec.c]
    nodes += [derivative(derivative(c, s), t) for a, s in enumerate(steering) for t in steering[a:] for c in spec.c]
    nodes += [derivative(c, name) for name in spec.body for c in spec.c]
    return Tape(nodes, steering + spec.body)


def hessian_pairs(m: int) -> list[tuple[int, int]]:
    """The (a, b), a <= b < m, of heading_tape's second derivatives, in its order."""
    return [(a, b) for a in range(m) for b in range(a, m)]


INTERIOR = 4  # an e_j within this factor on the leaf (all > 0) is far (divided out of f), else near: any factor is
# sound (e_j > 0 on the leaf is all the forms need); 4 was chosen over 2 and 8 on sphere worlds (M = 12, before the
# partial form: 29% fewer boxes than 2 for 8% more N; 8 doubled N)


def near_entries(ranges, m: int) -> tuple[int, ...]:
    """The entries j < m not within a factor INTERIOR on the leaf (ranges: level_ranges of the leaf)."""
    return tuple(j for j, (lo, hi) in enumerate(ranges[:m]) if not _within(lo, hi))


def _within(lo, hi) -> bool:
    """INTERIOR lo >= hi > 0: for exact balls (level_ranges) in arb (INTERIOR a power of 2: exact), for rationals in
    integers (denominators are positive)."""
    if isinstance(lo, arb):
        with ctx.workprec(BITS_BALL):  # exact ends of BITS_BALL bits times a power of 2: exact at this precision
            return bool(hi > 0 and INTERIOR * lo >= hi)
    return hi.numerator > 0 and INTERIOR * lo.numerator * hi.denominator >= hi.numerator * lo.denominator


BITS = 64  # kernel-side bounds are rounded outward to this many bits, so the exact arithmetic stays small


def outward(x: Fraction, up: bool) -> Fraction:
    """x rounded to BITS significant bits, up or down (a rigorous upper or lower bound of x)."""
    if x == 0:
        return x
    p, q = x.numerator, x.denominator
    shift = p.bit_length() - q.bit_length() - BITS
    p, q = (p, q << shift) if shift >= 0 else (p << -shift, q)  # x / 2^shift = p / q, in integers
    whole = -((-p) // q) if up else p // q
    return Fraction(whole << shift) if shift >= 0 else Fraction(whole, 1 << -shift)


def _end(end: arb, up: bool) -> Fraction:
    """An exact arb endpoint (a dyadic man 2^exp) rounded to BITS significant bits, up or down."""
    m, e = end.man_exp()
    man, exp = int(m), int(e)
    shift = man.bit_length() - BITS
    if shift > 0:
        man, exp = (-((-man) >> shift) if up else man >> shift), exp + shift
    return Fraction(man << exp) if exp >= 0 else Fraction(man, 1 << -exp)


def _ends(v: arb) -> tuple[arb, arb]:
    if not v.is_finite():
        raise DomainError("a value that is not finite")
    return v.lower(), v.upper()


def _frac(v: fmpq, up: bool) -> Fraction:
    return outward(Fraction(int(v.p), int(v.q)), up)


def _hi(v) -> Fraction:
    """An upper bound of v (a point, an interval or a ball), rounded up to BITS bits."""
    return _end(_ends(v)[1], True) if isinstance(v, arb) else _frac(bounds(v)[1], True)


def _lo(v) -> Fraction:
    """A lower bound of v, rounded down to BITS bits."""
    return _end(_ends(v)[0], False) if isinstance(v, arb) else _frac(bounds(v)[0], False)


def _abs_hi(v) -> Fraction:
    """An upper bound of |v|, rounded up to BITS bits."""
    return max(-_lo(v), _hi(v))


def _finite(v) -> arb:
    """v (a ball, or an interval or point of intervals.py) as a ball containing it; DomainError unless finite."""
    b = to_ball(v)
    if not b.is_finite():
        raise DomainError("a value that is not finite")
    return b


def _abs_up(v) -> arb:
    """An exact ball: an upper bound of |v| (v a ball, an interval or a point)."""
    return _finite(v).abs_upper()


def _abs_down(v) -> arb:
    """An exact ball: a lower bound of |v|, 0 when v may vanish."""
    return _finite(v).abs_lower()


def ball_range(v) -> tuple[arb, arb]:
    """(lower, upper) ends of v (a ball, or an interval or point of intervals.py), exact balls, at BITS_BALL bits
    (rounded outward there): the same ends whatever the caller's precision."""
    with ctx.workprec(BITS_BALL):
        return _ends(to_ball(v))


def _floor(v: arb) -> arb:
    """max(lower end of v, 0), an exact ball."""
    low = v.lower()
    return low if low > 0 else ZERO


def _larger(a: arb, b: arb) -> arb:
    """The larger of two exact balls (their order is decided)."""
    return a if a >= b else b


def _add(a, b):
    return a + b if isinstance(a, arb) else iv_add(a, b)


def _mul(a, b):
    return ball_mul(a, b) if isinstance(a, arb) else iv_mul(a, b)


def dot(xs, ys):
    """sum_j xs_j ys_j in interval arithmetic (or in ball arithmetic for balls, wide products by endpoints)."""
    total = None
    for x, y in zip(xs, ys):
        term = _mul(x, y)
        total = term if total is None else _add(total, term)
    return fmpq(0) if total is None else total


class Leaves:
    """The kernel's numbers on a leaf: the range of phi^k, and on a "d" leaf rate, drift, curvature K, P_lo."""

    def __init__(self, spec, lam: Fraction, fast: bool = True):
        self.spec, self.lam, self.m, self.n, self.fast = spec, lam, len(spec.entries), len(spec.body), fast
        self.levels = Tape(list(spec.entries) + [spec.gamma], spec.body)
        # the field and its Jacobian in one tape (shared subexpressions), by the form (field()): outputs
        # [f_0..f_n-1, D_0 f_0, D_1 f_0, ...]
        self.headings = heading_tape(spec)
        grads = log_gradient(spec)
        self.fields: dict[tuple[int, ...], Tape] = {(): Tape(grads + [derivative(g, name) for g in grads for name in spec.body], spec.body)}
        self.gain = spec.gain("drive_gain")
        self.log = spec.plans().get("projection", "log") == "log"
        self.u1 = Tape(list(_drive(spec)[0][1:]), ("v",))  # DRIVE's s'_a = u1_a(v) (not delta(u(v)) = v)
        self.s_range = steering_range(spec)
        self.names = spec.steering + spec.body
        self.dim_s = len(spec.steering)
        n, m = self.n, self.dim_s  # heading_tape's offsets: D_s c, D_s D_s c, D_b c
        self.at_s, self.at_ss, self.at_b = n, n + m * n, n + m * n + len(hessian_pairs(m)) * n

    def field(self, near: tuple[int, ...]) -> Tape:
        """The tape of the field and its Jacobian for the entries `near` (not within a factor INTERIOR on the leaf):
        g = grad log(gamma^k / beta) when none is, else N / prod_{j not in near} e_j (navigation.partial_field; N
        itself when every entry is near), built once per set."""
        tape = self.fields.get(near)
        if tape is None:
            normal = partial_field(self.spec, near)
            tape = self.fields[near] = Tape(normal + [derivative(f, name) for f in normal for name in self.spec.body],
                                            self.spec.body)
        return tape

    def evaluate(self, tape: Tape, names, values, which=None, mode: int = SMOOTH, fast: bool = True,
                 endpoints: bool = False) -> list:
        """The outputs `which` of tape over values (name -> (lo, hi) or a point): balls (arb, BITS_BALL bits;
        endpoints: products of wide balls by their endpoints) when fast (and self.fast), else exact (intervals.py); DomainError
        where the chosen evaluation raises it."""
        if fast and self.fast:
            with ctx.workprec(BITS_BALL):  # the same balls whatever the caller's precision
                return tape.balls(ball_env(names, values), mode, which, endpoints)
        return tape.run(env(names, values), mode, which)

    def _tapes(self, tape: Tape, names, values, which=None, mode: int = SMOOTH) -> list:
        """evaluate, balls first, exactly where the balls raise DomainError."""
        try:
            return self.evaluate(tape, names, values, which, mode)
        except DomainError:
            return self.evaluate(tape, names, values, which, mode, False)

    def level_ranges(self, leaf) -> list[tuple[arb, arb]]:
        """(lower, upper) bounds of e_1..e_m, gamma over the leaf, each smooth there (SMOOTH): exact balls."""
        return [ball_range(v) for v in self._tapes(self.levels, self.spec.body, leaf)]

    def outside(self, leaf, which=None) -> int | None:
        """The first j (of which, default all) with e_j certified < 0 on the leaf (ENCLOSE), else None."""
        which = range(self.m) if which is None else which
        values = self._tapes(self.levels, self.spec.body, leaf, tuple(which), ENCLOSE)
        return next((j for j, v in zip(which, values) if v < 0), None)

    def phik(self, leaf, ranges=None) -> tuple[Fraction, Fraction, list]:
        """(lower, upper) bounds of phi^k = gamma^k / (gamma^k + beta) over the leaf and B (each e_j >= 0 there),
        with [beta_lo, beta_hi, gamma_lo, gamma_hi] (exact balls); ranges: level_ranges(leaf), computed when
        absent."""
        if ranges is None:
            ranges = self.level_ranges(leaf)
        (g_lo, g_hi), k = ranges[self.m], self.spec.k
        with ctx.workprec(BITS_BALL):  # products of exact endpoints as balls, each read in the safe direction
            g_lo = g_lo if g_lo > 0 else ZERO
            b_lo, b_hi = arb(1), arb(1)
            for lo, hi in ranges[:self.m]:  # each e_j >= 0 over the leaf and B
                b_lo = b_lo * (lo if lo > 0 else ZERO)
                b_hi = b_hi * (hi if hi > 0 else ZERO)
            beta_lo, beta_hi = _floor(b_lo), b_hi.upper()
            # phi^k = 1 / (1 + psi), psi = beta / gamma^k: psi is rounded (to BITS bits, in the safe direction),
            # not phi^k, so a phi^k within 2^-BITS of 1 (phi flat far from d, large k) keeps its distance from 1
            lower = 1 / (1 + _hi(beta_hi / g_lo ** k)) if g_lo > 0 else Fraction(0)
            upper = 1 / (1 + _lo(_floor(beta_lo / g_hi ** k))) if g_hi > 0 else Fraction(0)
        return lower, upper, [beta_lo, beta_hi, g_lo, g_hi]

    def contact_bound(self, leaf, probe: tuple, normal, dn, field: Tape, fast: bool = True) -> tuple[arb, arb]:
        """(lower bound of |f(probe, b)| over the leaf, upper bound of |f(probe, m)| at its centre m), two exact
        balls; probe: a point of S, one rational per steering coordinate): the better of the direct enclosure and
        the mean-value form f(m) + sum_i D_bi f(probe, leaf) (b_i - m_i) (f smooth)."""
        n, names, at_b = self.n, self.names, self.at_b
        h = self.evaluate(self.headings, names, tuple((p, p) for p in probe) + tuple(leaf), fast=fast)
        centre = tuple((lo + hi) / 2 for lo, hi in leaf)
        f_m = dot(self.evaluate(field, self.spec.body, centre, range(n), fast=fast),
                  self.evaluate(self.headings, names, tuple(probe) + centre, range(n), fast=fast))
        form = f_m
        for i in range(n):
            f_bi = _add(dot([dn[j * n + i] for j in range(n)], h[:n]), dot(normal, h[at_b + i * n:at_b + (i + 1) * n]))
            offset = (ball if isinstance(f_bi, arb) else box_value)(leaf[i][0] - centre[i], leaf[i][1] - centre[i])
            form = _add(form, _mul(f_bi, offset))
        return _larger(_abs_down(dot(normal, h[:n])), _abs_down(form)), _abs_up(f_m)

    def _fields(self, leaf, probe: tuple, near: tuple[int, ...], tight, fast: bool) -> tuple:
        """(P_lo, |f(probe, centre)| upper, (|f_sa| upper for each a), max_a sum_b |f_sa sb| upper, |f| upper over
        S x leaf, sum_i |D_bi f| |c_i| upper), each an exact ball: from the field of the form (field(near)) and its
        Jacobian over the leaf (CertError unless P_lo > 0, or with tight below it).  The fourth is the infinity
        norm of f's s-Hessian, which bounds its spectral norm (symmetric)."""
        field, n, m = self.field(near), self.n, self.dim_s
        # N's products of the near e_j are wide next to the boundary: there products by endpoints
        both = self.evaluate(field, self.spec.body, leaf, fast=fast, endpoints=bool(near))
        normal, dn = both[:n], both[n:]
        p_lo, at_centre = self.contact_bound(leaf, probe, normal, dn, field, fast)
        if not p_lo > 0:
            raise CertError("tree", "|f(probe, b)| is not certified > 0 on a drive leaf")
        if tight is not None and p_lo < ball(tight, tight) * at_centre:
            raise CertError("tree", "P_lo below tight |f(probe, centre)|")
        h = self.evaluate(self.headings, self.names, self.s_range + tuple(leaf), fast=fast)
        c, at_s, at_ss, at_b = h[:n], self.at_s, self.at_ss, self.at_b
        f_s = tuple(_abs_up(dot(normal, h[at_s + a * n:at_s + (a + 1) * n])) for a in range(m))
        rows = [ZERO] * m  # sum_b |f_sa sb| per row a
        for q, (a, b) in enumerate(hessian_pairs(m)):
            entry = _abs_up(dot(normal, h[at_ss + q * n:at_ss + (q + 1) * n]))
            rows[a] += entry
            if b != a:
                rows[b] += entry
        moving = ZERO  # sum_i |D_bi f| |c_i|, D_bi f = sum_j D_i normal_j c_j + normal_j D_bi c_j
        for i in range(n):
            f_bi = _add(dot([dn[j * n + i] for j in range(n)], c), dot(normal, h[at_b + i * n:at_b + (i + 1) * n]))
            moving += _abs_up(f_bi) * _abs_up(c[i])
        widest = ZERO
        for row in rows:
            widest = _larger(widest, row.upper())
        return p_lo, at_centre, f_s, widest, _abs_up(dot(normal, c)), moving.upper()

    def drive(self, leaf, probe: tuple, ranges=None, phik=None, tight=None) -> tuple[Fraction, ...]:
        """(rate, drift, K, phi^k lower, phi^k upper, P_lo, |f(probe, centre)| upper, rate_y) on a "d" leaf, probe
        s = probe (a point of S: one rational per steering coordinate).

        Away from the boundary (every e_j within a factor INTERIOR on the leaf) f is taken as pi_log = g . c (well
        conditioned), pi = h f with h = phi (1 - phi^k) / k = gamma beta / (k W^(1 + 1/k)); else f = N . c / F with
        F = prod e_j over the entries within that factor (the far ones: each > 0 on the leaf), so N . c = F f with
        F between the products of their lower and upper bounds (F = 1 when no entry is far).
        ranges and phik, when given, are level_ranges(leaf) and phik(leaf, ranges); with `tight` (a search's
        shortcut, never the kernel's) CertError as soon as P_lo < tight |f(probe, centre)|.  The fields run on balls,
        all of them exactly where a ball evaluation raises DomainError (whether or not tight is given).

        Every bound below is a monotone expression in bounds of positive quantities (lower bounds where it rises,
        upper where it falls), evaluated in balls from exact balls (BITS_BALL bits): each result ball contains the
        expression's exact value, so its lower (upper) end, rounded down (up) to BITS bits, is a lower (upper)
        bound of the quantity."""
        probe = tuple(probe) if isinstance(probe, (tuple, list)) else (probe,)  # one rational: dim S = 1
        if len(probe) != self.dim_s:
            raise CertError("tree", f"a probe of {len(probe)} coordinates for dim S = {self.dim_s}")
        if ranges is None:
            ranges = self.level_ranges(leaf)
        lower, upper, (beta_lo, beta_hi, g_lo, g_hi) = self.phik(leaf, ranges) if phik is None else phik
        if not g_lo > 0:
            raise CertError("tree", "gamma is not certified > 0 on a drive leaf")
        # the log form where every e_j stays within a factor INTERIOR on the leaf (away from the boundary), else
        # the near e_j in N's products and the far ones in the log form
        near = near_entries(ranges, self.m)
        interior = not near
        k = self.spec.k
        with ctx.workprec(BITS_BALL):  # every ball below at a fixed precision, whatever the caller's
            try:
                p_lo, at_centre, f_s, f_ss, f_hi, moving = self._fields(leaf, probe, near, tight, True)
            except DomainError:
                p_lo, at_centre, f_s, f_ss, f_hi, moving = self._fields(leaf, probe, near, tight, False)
            gain, lam, kk, root = ball(self.gain, self.gain), ball(self.lam, self.lam), arb(k), arb(fmpq(k + 1, k))
            pow_hi = ((g_hi ** k + beta_hi) ** root).upper()  # W^(1 + 1/k) over the leaf, W = gamma^k + beta
            pow_lo = ((g_lo ** k + beta_lo) ** root).lower()
            if not pow_lo > 0:
                raise CertError("tree", "gamma^k + beta is not certified > 0 on a drive leaf")
            # F = prod of the far e_j, B_near = prod of the near ones (each >= 0 over the leaf and B): N . c = F f
            far_lo, far_hi, near_lo, near_hi = arb(1), arb(1), arb(1), arb(1)
            for j, (lo, hi) in enumerate(ranges[:self.m]):
                if j in near:
                    near_lo, near_hi = near_lo * (lo if lo > 0 else ZERO), near_hi * (hi if hi > 0 else ZERO)
                else:
                    far_lo, far_hi = far_lo * lo, far_hi * hi
            far_lo, far_hi, near_lo, near_hi = far_lo.lower(), far_hi.upper(), near_lo.lower(), near_hi.upper()
            pi_log_hi: arb | None  # an upper bound of |pi_log| over S x leaf (None: none)
            if interior:  # f = pi_log, pi = h pi_log
                x_log = lam * p_lo  # |pi_log| >= x_log where a >= align_leave
                x_phi = g_lo * beta_lo / (kk * pow_hi) * x_log  # |pi| >= x_phi there
                pi_log_hi, pi_hi = f_hi, g_hi * beta_hi / (kk * pow_lo) * f_hi
            else:  # pi_log = N . c / (gamma beta) = f / (gamma B_near), pi = F f / (k W^(1 + 1/k))
                if not near_hi > 0:
                    raise CertError("tree", "the near entries are not certified > 0 anywhere on a drive leaf")
                x_log = lam * p_lo / (g_hi * near_hi)
                x_phi = lam * far_lo * p_lo / (kk * pow_hi)
                pi_log_hi = f_hi / (g_lo * near_lo) if near_lo > 0 else None
                pi_hi = far_hi * f_hi / (kk * pow_lo)
            # -d/dt phi = gain |pi| |p| / (1 + |p|), d/dt y = gain |pi_log| |p| / (1 + |p|), p = pi_log or pi
            x_log, x_phi = _floor(x_log), _floor(x_phi)  # lower bounds >= 0 (exact balls): products stay bounds
            x_p, p_hi = (x_log, pi_log_hi) if self.log else (x_phi, pi_hi)  # p_hi >= |p| over S x leaf (None: none)
            share = _floor(x_p / (1 + x_p))
            rate, rate_y = gain * x_phi * share, gain * x_log * share
            # |v| = gain |p| / (1 + |p|) <= gain p_hi / (1 + p_hi): DRIVE is slow where pi is small
            v_max = self.gain if p_hi is None else _hi(gain * p_hi.upper() / (1 + p_hi.upper()))
            u1 = self.u1.run(env(("v",), ((-v_max, v_max),)))
            s_max = [ball(h, h) for h in map(_abs_hi, u1)]  # |s'_a| = |u1_a(v)|, rounded up to BITS bits
            drift = ZERO
            for x, y in zip(f_s, s_max):
                drift += x * y
            drift = (drift + 2 * moving * ball(v_max, v_max)).upper() / p_lo
            return (_lo(rate), _hi(drift), _hi(f_ss / p_lo), lower, upper, _lo(p_lo), _hi(at_centre), _lo(rate_y))
