"""The progress leaf numbers on balls (Leaves, the default) and exactly (Leaves(..., fast=False)): both rigorous.

For a three-disk sphere world (test_progress's one-disk world with two more disks), on random leaves of B, the
test evaluates phi^k, N, g = grad log(gamma^k / beta) and f = N . c / F (or g . c; F the product of the entries
within a factor INTERIOR on the leaf) at many points of each leaf with
python-flint arb at 320 bits, straight from the disk geometry (not through the kernel's tapes), and checks that
every bound of both paths holds there: the range of phi^k, P_lo <= |f(probe, b)|, |f(probe, centre)| <= the
centre bound, |f_ss(s, b)| <= K P_lo for every heading s; and where the automaton drives (|f| >= align_leave
P_lo) the DRIVE rates of phi and of y and the drift's moving term (D_b f by central differences), on random and
near-wall leaves.  The two paths agree up to rounding (relative 1e-2 on
rate, r_y and P_lo); a ball evaluation that raises DomainError is replaced by the exact one (the same numbers as
fast=False); the "o:j" test agrees with the exact one.
"""

from __future__ import annotations

import random
from fractions import Fraction

import pytest
from flint import arb, ctx, fmpq

import certify.kernel.balls as balls
from certify.kernel.balls import DomainError
from certify.kernel.boxes import CertError
from certify.kernel.progress import Leaves, thresholds
from certify.kernel.progress_leaves import INTERIOR
from certify.kernel.spec import read_spec
from tests.conformance.test_progress import ONE_DISK

R0, DEST, K = Fraction(2), (Fraction(1), Fraction(0)), 3
DISKS = [((Fraction(-3, 5), Fraction(0)), Fraction(2, 5)), ((Fraction(3, 10), Fraction(9, 10)), Fraction(1, 4)),
         ((Fraction(1, 5), Fraction(-1)), Fraction(3, 10))]
DISK_TEXT = ", ".join(f"{{ center = [{float(c[0])}, {float(c[1])}], radius = {float(r)} }}" for c, r in DISKS)
SPEC = ONE_DISK.replace("disks = [{ center = [-0.6, 0.0], radius = 0.4 }]", f"disks = [{DISK_TEXT}]")
assert DISK_TEXT in SPEC
PREC = 320
HEADINGS = [Fraction(j, 8) for j in range(51)]  # 0 .. 6.25 rad


def _q(x: Fraction) -> arb:
    return arb(fmpq(x.numerator, x.denominator))


def _entries(x: Fraction, y: Fraction) -> list[Fraction]:
    return [R0 ** 2 - x * x - y * y] + [(x - c[0]) ** 2 + (y - c[1]) ** 2 - r * r for c, r in DISKS]


def _truth(x: Fraction, y: Fraction):
    """(phi^k, N, g, [e_j]) at (x, y) in arb (PREC bits), from the geometry: e_0 = R^2 - |b|^2, e_i = |b - c_i|^2 - r_i^2,
    gamma = |b - d|^2, N = k beta grad(gamma) - gamma grad(beta), g = k grad(gamma) / gamma - sum_j grad(e_j) / e_j."""
    bx, by = _q(x), _q(y)
    e = [_q(R0 ** 2) - bx * bx - by * by] + [(bx - _q(c[0])) ** 2 + (by - _q(c[1])) ** 2 - _q(r * r) for c, r in DISKS]
    de = [(-2 * bx, -2 * by)] + [(2 * (bx - _q(c[0])), 2 * (by - _q(c[1]))) for c, _ in DISKS]
    gamma = (bx - _q(DEST[0])) ** 2 + (by - _q(DEST[1])) ** 2
    dgamma = (2 * (bx - _q(DEST[0])), 2 * (by - _q(DEST[1])))
    beta = arb(1)
    for v in e:
        beta *= v
    dbeta = []
    for i in range(2):
        total = arb(0)
        for j in range(len(e)):
            rest = arb(1)
            for m, v in enumerate(e):
                if m != j:
                    rest *= v
            total += rest * de[j][i]
        dbeta.append(total)
    big_n = [K * beta * dgamma[i] - gamma * dbeta[i] for i in range(2)]
    g = None
    if all(v > 0 for v in e) and gamma > 0:
        g = [K * dgamma[i] / gamma - sum((de[j][i] / e[j] for j in range(len(e))), arb(0)) for i in range(2)]
    return gamma ** K / (gamma ** K + beta), big_n, g, e


def _leaves(count: int, seed: int):
    rng, out = random.Random(seed), []
    while len(out) < count:
        side = Fraction(1, rng.choice([8, 16, 64]))
        x, y = Fraction(rng.randint(-64, 63), 32), Fraction(rng.randint(-64, 63), 32)
        out.append(((x, x + side), (y, y + side)))
    return out


def _points(leaf, rng, count: int = 24):
    (x0, x1), (y0, y1) = leaf
    pts = [(x0, y0), (x0, y1), (x1, y0), (x1, y1), ((x0 + x1) / 2, (y0 + y1) / 2)]
    pts += [(x0 + (x1 - x0) * Fraction(rng.randint(0, 256), 256), y0 + (y1 - y0) * Fraction(rng.randint(0, 256), 256))
            for _ in range(count)]
    return [p for p in pts if all(v >= 0 for v in _entries(*p))]  # points of B


@pytest.fixture(scope="module")
def tools():
    spec = read_spec(SPEC.encode())
    lam = thresholds(spec)["align_leave"]
    return spec, Leaves(spec, lam), Leaves(spec, lam, fast=False)


def _drive_or_none(tool, leaf, probe):
    try:
        return tool.drive(leaf, probe)
    except (CertError, DomainError):
        return None


def _heading(s: Fraction):
    return _q(s).cos(), _q(s).sin()


def test_both_paths_bound_the_sampled_truth(tools):
    spec, fast, exact = tools
    rng, checked, drives = random.Random(7), 0, 0
    with ctx.workprec(PREC):
        for leaf in _leaves(90, 3):
            points = _points(leaf, rng)
            if not points:
                continue
            truth = {p: _truth(*p) for p in points}
            ranges = fast.level_ranges(leaf)
            far = [j for j, (lo, hi) in enumerate(ranges[:len(spec.entries)]) if INTERIOR * lo >= hi > 0]
            interior = len(far) == len(spec.entries)

            def form(big_n, g, e, far=far, interior=interior):
                """f's field on the leaf: g away from the boundary, else N / prod of the far e_j."""
                if interior:
                    return g
                scale = arb(1)
                for j in far:
                    scale *= e[j]
                return [v / scale for v in big_n]
            for tool in (fast, exact):
                lower, upper, _ = tool.phik(leaf)
                for p in points:
                    value = truth[p][0]
                    assert _q(lower) <= value and value <= _q(upper), (leaf, p, lower, upper, value)
                    checked += 1
            probe = Fraction(rng.randint(0, 50), 8)
            values = [_drive_or_none(tool, leaf, probe) for tool in (fast, exact)]
            cp, sp = _heading(probe)
            for got in values:
                if got is None:
                    continue
                drives += 1
                k_leaf, lower, upper, p_lo, at_centre = got[2], got[3], got[4], got[5], got[6]
                for p in points:
                    phik, big_n, g, e = truth[p]
                    assert _q(lower) <= phik and phik <= _q(upper)
                    field = form(big_n, g, e)
                    assert field is not None
                    f_probe = field[0] * cp + field[1] * sp
                    assert _q(p_lo) <= abs(f_probe), (leaf, p, p_lo, f_probe)
                    for s in HEADINGS:  # f_ss = -f for c = (cos s, sin s)
                        cs, ss = _heading(s)
                        assert abs(field[0] * cs + field[1] * ss) <= _q(k_leaf) * _q(p_lo)
                centre = ((leaf[0][0] + leaf[0][1]) / 2, (leaf[1][0] + leaf[1][1]) / 2)
                _, big_n, g, e = _truth(*centre)
                field = form(big_n, g, e)
                assert abs(field[0] * cp + field[1] * sp) <= _q(at_centre)
            if all(v is not None for v in values):  # the two paths agree up to rounding
                for i in (0, 5, 7):
                    a, b = values[0][i], values[1][i]
                    assert abs(a - b) <= abs(b) / 100, (leaf, i, float(a), float(b))
    assert checked > 1000 and drives > 40, (checked, drives)


def _near_wall_leaves(count: int, seed: int):
    """Small boxes with a corner near a circle of B's boundary (the near-entry form N . c / F there)."""
    import math

    rng, out, walls = random.Random(seed), [], [((Fraction(0), Fraction(0)), R0)] + DISKS
    while len(out) < count:
        (cx, cy), r = rng.choice(walls)
        t, side = rng.random() * 2 * math.pi, Fraction(1, rng.choice([64, 256, 1024]))
        x = Fraction(round((float(cx) + float(r) * math.cos(t)) * 4096), 4096) - side * Fraction(rng.randint(0, 8), 8)
        y = Fraction(round((float(cy) + float(r) * math.sin(t)) * 4096), 4096) - side * Fraction(rng.randint(0, 8), 8)
        out.append(((x, x + side), (y, y + side)))
    return out


def test_the_rates_and_the_drift_hold_at_sampled_points(tools):
    """Against the geometry (arb, PREC bits): at sampled points b of a drive leaf with every e_j > 0 and headings s
    with |f(s, b)| >= align_leave P_lo (where the automaton drives), the leaf's rate <= -d/dt phi = gain |pi| |p| /
    (1 + |p|) and rate_y <= d/dt y = gain |pi_log| |p| / (1 + |p|) (p = pi_log, pi = N . c / (k W^(1 + 1/k)),
    pi_log = N . c / (gamma beta)); and the drift bound >= 2 sum_i |D_bi f| |c_i| |v| / P_lo (DRIVE's u1 = 0, D_b f
    by central differences), on random and on near-wall leaves, for both paths."""
    spec, fast, exact = tools
    lam, gain = thresholds(spec)["align_leave"], spec.gain("drive_gain")
    rng, rated, drifted, walls = random.Random(3), 0, 0, 0
    h = Fraction(1, 2 ** 80)
    for leaf in _leaves(40, 5) + _near_wall_leaves(40, 6):
        probe = Fraction(rng.randint(0, 50), 8)
        with ctx.workprec(PREC):
            ranges = fast.level_ranges(leaf)
            far = [j for j, (lo, hi) in enumerate(ranges[:len(spec.entries)]) if INTERIOR * lo >= hi > 0]
            got = [_drive_or_none(tool, leaf, probe) for tool in (fast, exact)]
            if all(g is None for g in got):
                continue
            walls += len(far) < len(spec.entries)
            pts = [p for p in _points(leaf, rng, 6) if all(v > 0 for v in _entries(*p))]

            def f_at(x, y, s, far=far):
                """(f, pi, pi_log, c) at (x, y), heading s, in the leaf's form."""
                _, big_n, g, e = _truth(x, y)
                gamma = (_q(x) - _q(DEST[0])) ** 2 + (_q(y) - _q(DEST[1])) ** 2
                beta = arb(1)
                for v in e:
                    beta *= v
                cs, ss = _heading(s)
                nc = big_n[0] * cs + big_n[1] * ss
                scale = arb(1)
                for j in far:
                    scale *= e[j]
                f = (g[0] * cs + g[1] * ss) if len(far) == len(e) else nc / scale
                w = gamma ** K + beta
                return f, nc / (K * w ** (arb(K + 1) / K)), nc / (gamma * beta), (cs, ss)
            for values in got:
                if values is None:
                    continue
                rate, drift, p_lo, rate_y = _q(values[0]), _q(values[1]), _q(values[5]), _q(values[7])
                for x, y in pts:
                    for s in HEADINGS[::5] + [probe]:
                        f, pi, pi_log, (cs, ss) = f_at(x, y, s)
                        v = _q(gain) * abs(pi_log) / (1 + abs(pi_log))
                        if abs(f) >= _q(lam) * p_lo:
                            assert rate <= v * abs(pi) and rate_y <= v * abs(pi_log), (leaf, (x, y), s, values)
                            rated += 1
                        fx = (f_at(x + h, y, s)[0] - f_at(x - h, y, s)[0]) / _q(2 * h)
                        fy = (f_at(x, y + h, s)[0] - f_at(x, y - h, s)[0]) / _q(2 * h)
                        moving = 2 * (abs(fx) * abs(cs) + abs(fy) * abs(ss)) * v / p_lo
                        assert moving.mid() <= drift.mid(), (leaf, (x, y), s, float(drift), moving)
                        drifted += 1
    assert rated > 500 and drifted > 2000 and walls > 10, (rated, drifted, walls)


def test_a_ball_domain_error_falls_back_to_the_exact_numbers(tools, monkeypatch):
    spec, fast, exact = tools
    leaves = [leaf for leaf in _leaves(40, 11) if _drive_or_none(exact, leaf, Fraction(1, 4)) is not None][:6]
    assert leaves
    want = [(exact.phik(leaf), exact.drive(leaf, Fraction(1, 4))) for leaf in leaves]

    def refuse(*args, **kwargs):
        raise DomainError("a ball that cannot decide a domain")

    monkeypatch.setattr(balls.Tape, "balls", refuse)
    assert [(fast.phik(leaf), fast.drive(leaf, Fraction(1, 4))) for leaf in leaves] == want


def test_outside_agrees_with_the_exact_test(tools):
    spec, fast, exact = tools
    inside_disk = ((Fraction(-5, 8), Fraction(-9, 16)), (Fraction(-1, 16), Fraction(0)))  # inside disk 1: e_1 < 0
    assert fast.outside(inside_disk) == exact.outside(inside_disk) == 1
    assert fast.outside(inside_disk, (0,)) is None
    for leaf in _leaves(60, 5):
        assert fast.outside(leaf) == exact.outside(leaf), leaf
