"""The compiled ball evaluation (kernel/arbcode.py): it encloses the truth, it never accepts a domain the exact
evaluation refuses, a non-finite ball never passes as a bound, and the checkers' verdicts do not depend on it."""

import json
import random
from fractions import Fraction
from pathlib import Path

import pytest
import sympy
from flint import arb, ctx, fmpq
from test_kernel_expr import EXPRESSIONS, _sympy

from certify.kernel import check_certificate
from certify.kernel.arbcode import Program, ball, box_balls, power_pos
from certify.kernel.balls import BALLS, CONTINUOUS, ENCLOSE, SMOOTH, DomainError, Tape, bounds, box_value, env
from certify.kernel.calculus import derivative
from certify.kernel.expr import parse
from certify.kernel.navigation import navigation_field
from certify.kernel.spec import read_spec

ROOT = Path(__file__).resolve().parents[2]
EXTRA = ["x / y", "sqrt(x)", "log(x)", "tan(2 * x)", "x^(1/3)", "x^4 - y^3", "abs(x)", "atan2(y, x)", "atan2(x, -1)",
         "bump(x) * bump(y)", "x^-3", "(x * y)^2 - 1/(1 + x^2)", "y^x"]


def _rat(x) -> sympy.Rational:
    return sympy.Rational(str(x))


def _contains(enclosure, exact) -> bool:
    lo, hi = bounds(enclosure)
    return _rat(lo) - sympy.Rational(1, 10**40) <= exact <= _rat(hi) + sympy.Rational(1, 10**40)


def _boxes(rng, n=8):
    for _ in range(n):
        lo = [Fraction(rng.randint(-40, 30), 16) for _ in range(2)]
        width = [Fraction(rng.randint(1, 16), 32) for _ in range(2)]
        yield lo, width


@pytest.mark.parametrize("text", EXPRESSIONS + EXTRA)
def test_balls_enclose_exact_values_and_refuse_every_domain_the_exact_evaluation_refuses(text):
    rng = random.Random(text)
    symbols = {n: sympy.Symbol(n, real=True) for n in ("x", "y")}
    reference = _sympy(text, ("x", "y"))
    node = parse(text, {"x", "y"}, {}, {})
    t = Tape([node, derivative(node, "x")], ("x", "y"))
    checked = 0
    for lo, width in _boxes(rng, 10):
        box = tuple((lo[i], lo[i] + width[i]) for i in range(2))
        exact_env, (balls, _, _) = env(("x", "y"), box), box_balls(("x", "y"), box)
        for mode in (ENCLOSE, CONTINUOUS, SMOOTH):
            try:
                t.run(exact_env, mode)
                exact_ok = True
            except DomainError:
                exact_ok = False
            for tight in (False, True):
                try:
                    value, slope = t.balls(balls, mode, None, tight)
                except DomainError:
                    continue
                assert exact_ok, (text, box, mode)  # balls accepted a domain the exact evaluation refuses
                checked += 1
                for _ in range(2):
                    p = {symbols[n]: _rat(box[i][0] + width[i] * Fraction(rng.randint(0, 8), 8)) for i, n in enumerate("xy")}
                    for enclosure, expr in ((value, reference), (slope, sympy.diff(reference, symbols["x"]))):
                        exact = sympy.N(expr.subs(p), 50)
                        if exact.is_real:
                            assert _contains(enclosure, exact), (text, p, mode, tight)
    assert checked, text


@pytest.mark.parametrize("text,box,mode", [
    ("1 / x", (-1, 1), ENCLOSE), ("log(x)", (0, 1), ENCLOSE), ("sqrt(x)", (-1, 1), ENCLOSE),
    ("tan(x)", (1, 2), ENCLOSE), ("tan(x)", (-7, 7), ENCLOSE), ("x^(1/2)", (-1, 1), ENCLOSE), ("x^-2", (-1, 1), ENCLOSE),
    ("atan2(x, x)", (-1, 1), ENCLOSE), ("atan2(x, -1)", (-1, 1), CONTINUOUS), ("abs(x)", (-1, 1), SMOOTH),
    ("sqrt(x)", (0, 1), SMOOTH), ("(x - 2)^x", (0, 1), ENCLOSE), ("0 * (1 / x)", (-1, 1), ENCLOSE),
    ("log(x - x)", (1, 2), ENCLOSE),
])
def test_domain_errors(text, box, mode):
    t = Tape([parse(text, {"x"}, {}, {})], ("x",))
    with pytest.raises(DomainError):
        t.balls({"x": ball(Fraction(box[0]), Fraction(box[1]))}, mode)
    with pytest.raises(DomainError):
        t.run({"x": box_value(Fraction(box[0]), Fraction(box[1]))}, mode)


def test_a_non_finite_ball_never_passes_as_a_bound():
    t = Tape([parse("x + 1", {"x"}, {}, {}), parse("x * 0", {"x"}, {}, {})], ("x",))
    for bad in (arb("nan"), arb(1) / arb(0)):
        with pytest.raises(DomainError):
            t.balls({"x": bad})
        assert not (bad > 0 or bad < 0 or bad >= 0 or bad <= 0)
        with pytest.raises(DomainError):
            bounds(bad)


def test_balls_contain_their_boxes_and_comparisons_hold_for_every_point():
    rng = random.Random(3)
    for _ in range(500):
        a = Fraction(rng.randint(-10**6, 10**6), rng.randint(1, 10**6))
        b = a + Fraction(rng.randint(0, 10**6), rng.randint(1, 10**9))
        x = ball(a, b)
        lo, hi = bounds(x)
        assert lo <= fmpq(a.numerator, a.denominator) and fmpq(b.numerator, b.denominator) <= hi
        whole, centre, offsets = box_balls(("u",), ((a, b),))
        assert bounds(whole["u"])[0] <= lo + (hi - lo) and bounds(centre["u"])[0] <= fmpq(((a + b) / 2).numerator,
                                                                                         ((a + b) / 2).denominator)
        assert bounds(offsets[0])[1] >= fmpq(((b - a) / 2).numerator, ((b - a) / 2).denominator)
    straddle = ball(Fraction(-1), Fraction(2))
    assert not straddle > 0 and not straddle < 0 and not straddle >= 0 and not straddle <= 2 - 3
    assert bounds(power_pos(straddle, 2))[0] <= 0 and bounds(power_pos(straddle, 2))[1] >= 4
    cube = bounds(power_pos(ball(Fraction(-3), Fraction(-2)), 3))
    assert cube[0] <= -27 and -8 <= cube[1] < fmpq(-799, 100)


def _exact(end: arb) -> Fraction:
    """An exact arb (a ball's endpoint) as a Fraction."""
    m, e = end.man_exp()
    return Fraction(int(m)) * Fraction(2) ** int(e)


def test_the_square_encloses_every_square_and_is_tight():
    """_square (a program's x^2) holds x^2 for every point of the ball, on balls of every sign (straddling 0 too)
    and width, and is the tight range [min, max of x^2 over the ball] up to rounding at BITS bits (the ball
    product's lower end lies 2 r^2 below).  The range is computed here exactly, from the ball's exact endpoints;
    rounding is of the midpoint at BITS bits and of the radius (30-bit magnitudes in arb, summed) upwards."""
    from certify.kernel.arbcode import BITS, _ipow, _square, power_pos

    rng = random.Random(11)
    assert _ipow(2) is _square
    narrow = 0
    with ctx.workprec(BITS):
        for _ in range(2000):
            mid = Fraction(rng.randint(-10**9, 10**9), rng.randint(1, 10**6))
            rad = Fraction(rng.randint(0, 10**6), 10 ** rng.randint(0, 40))
            x = arb(fmpq(mid.numerator, mid.denominator), fmpq(rad.numerator, rad.denominator))
            got = _square(x)
            assert power_pos(x, 2).mid() == got.mid() and power_pos(x, 2).rad() == got.rad()
            # the ball's exact ends (lower() and upper() round outward at the working precision)
            lo, hi = _exact(x.mid()) - _exact(x.rad()), _exact(x.mid()) + _exact(x.rad())
            for t in (Fraction(0), Fraction(1, 3), Fraction(1)):
                point = lo + (hi - lo) * t
                assert _exact(got.lower()) <= point * point <= _exact(got.upper())
            top = max(lo * lo, hi * hi)
            bottom = Fraction(0) if lo <= 0 <= hi else min(lo * lo, hi * hi)
            r = (hi - lo) / 2
            # rounding: of the midpoint at BITS bits, and of the radius (30-bit magnitudes in arb) upwards
            slack = top * Fraction(1, 2 ** (BITS - 8)) + _exact(got.rad()) * Fraction(1, 2 ** 24)
            narrow += x.rel_accuracy_bits() > 8
            assert _exact(got.upper()) <= top + slack
            assert _exact(got.lower()) >= bottom - slack
            if r * r > slack:  # the ball product's lower end would fail the test: the check can see it
                assert _exact((x * x).lower()) < bottom - slack
    assert narrow > 100  # narrow balls too, where the ball product is closest to the range


def test_near_entries_is_the_factor_rule_in_integers():
    """progress_leaves.near_entries: j is near unless INTERIOR lo_j >= hi_j > 0 (exactly, for any rationals)."""
    from certify.kernel.progress_leaves import INTERIOR, near_entries

    rng = random.Random(5)
    for _ in range(2000):
        ranges = [tuple(sorted(Fraction(rng.randint(-50, 50), rng.randint(1, 40)) for _ in range(2)))
                  for _ in range(4)]
        assert near_entries(ranges, 3) == tuple(j for j, (lo, hi) in enumerate(ranges[:3])
                                                if not (INTERIOR * lo >= hi and hi > 0))


SPECS = ["systems/unicycle.toml", "systems/beads.toml", "systems/necklace3.toml",
         "tests/conformance/fixtures/systems/disk1.toml"]


@pytest.mark.parametrize("path", SPECS)
def test_spec_programs_enclose_the_exact_point_values(path):
    """N, DN, the levels and the slope rows of real specs: at random rational points of random sub-boxes of the
    root, the ball over the box meets the exact (tight) point value."""
    spec_path = ROOT / path
    if not spec_path.exists():
        pytest.skip(f"{path} is not in this tree")
    spec = read_spec(spec_path.read_bytes())
    field = navigation_field(spec)
    rng = random.Random(path)
    n = len(spec.body)
    tapes = (field.levels, field.N, field.DN, field.slopes)
    hits = 0
    with ctx.workprec(128):
        for _ in range(15):
            centre = [Fraction(rng.randint(-300, 300), 100) for _ in range(n)]
            half = [Fraction(rng.randint(1, 40), 1000) for _ in range(n)]
            box = tuple((c - h, c + h) for c, h in zip(centre, half))
            whole = box_balls(spec.body, box)[0]
            for tape, tight in ((t, tight) for t in tapes for tight in (False, True)):
                try:
                    outs = tape.balls(whole, ENCLOSE, None, tight)
                except DomainError:
                    continue
                point = tuple(lo + (hi - lo) * Fraction(rng.randint(0, 16), 16) for lo, hi in box)
                exact = tape.run(env(spec.body, point))
                for o, e in zip(outs, exact):
                    (blo, bhi), (elo, ehi) = bounds(o), bounds(e)
                    assert blo <= ehi and elo <= bhi, (path, box, point)
                    hits += 1
    assert hits > 50


def _navigation_certificates():
    for base in (ROOT / "tests/conformance/fixtures", ROOT):
        for cert_path in sorted((base / "proofs").glob("*/navigation.*.json")):
            yield base, cert_path


def _status(cert, spec_bytes, balls: bool) -> str:
    token = BALLS.set(balls)
    try:
        return check_certificate(cert, spec_bytes).status
    finally:
        BALLS.reset(token)


def _tampered(cert):
    """(certificate, must be rejected): leaves retagged (either verdict, the kernels must agree), one leaf dropped
    and one zero's index changed (rejected)."""
    ev = cert["evidence"]
    tags = [i for i, item in enumerate(ev.get("tree", [])) if isinstance(item, str)]
    out = []
    if tags:
        for pos in tags[:: max(1, len(tags) // 6)]:
            for new in ("x:0", "o:0", "g:7", "n"):
                c = json.loads(json.dumps(cert))
                if c["evidence"]["tree"][pos] != new:
                    c["evidence"]["tree"][pos] = new
                    out.append((c, False))
        c = json.loads(json.dumps(cert))
        del c["evidence"]["tree"][tags[0]]
        out.append((c, True))
    if ev.get("zeros"):
        c = json.loads(json.dumps(cert))
        c["evidence"]["zeros"][0]["index"] = (c["evidence"]["zeros"][0]["index"] + 1) % (len(ev["domain"]["lo"]) + 1)
        out.append((c, True))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("base,cert_path", list(_navigation_certificates()), ids=lambda v: getattr(v, "stem", ""))
def test_balls_and_exact_kernels_agree_on_every_navigation_certificate(base, cert_path):
    cert = json.loads(cert_path.read_bytes())
    spec_bytes = (base / cert["spec_path"]).read_bytes()
    assert _status(cert, spec_bytes, True) == _status(cert, spec_bytes, False)
    for bad, rejected in _tampered(cert):
        with_balls = _status(bad, spec_bytes, True)
        assert with_balls == _status(bad, spec_bytes, False), cert_path
        assert with_balls != "ACCEPTED" or not rejected, cert_path


def test_balls_and_exact_kernels_agree_on_a_small_certificate_and_its_tampered_forms():
    base, cert_path = ROOT, ROOT / "proofs/beads/navigation.morse.json"
    cert = json.loads(cert_path.read_bytes())
    spec_bytes = (base / cert["spec_path"]).read_bytes()
    assert _status(cert, spec_bytes, True) == _status(cert, spec_bytes, False) == "ACCEPTED"
    verdicts = []
    for bad, rejected in _tampered(cert):
        with_balls = _status(bad, spec_bytes, True)
        assert with_balls == _status(bad, spec_bytes, False)
        assert with_balls != "ACCEPTED" or not rejected
        verdicts.append(with_balls)
    assert "ACCEPTED" in verdicts and "REJECTED" in verdicts  # the retags test both outcomes


def test_programs_are_compiled_once_per_slice_and_mode():
    t = Tape([parse("x * y + sin(x)", {"x", "y"}, {}, {}), parse("y^2", {"x", "y"}, {}, {})], ("x", "y"))
    values = box_balls(("x", "y"), ((Fraction(0), Fraction(1)), (Fraction(1), Fraction(2))))[0]
    t.balls(values, ENCLOSE, (1,))
    t.balls(values, ENCLOSE, (1,))
    t.balls(values, SMOOTH)
    assert len(t._programs) == 2
    program = t._programs[((1,), ENCLOSE, False)]
    assert isinstance(program, Program) and len(program.rows) == 1  # y^2 alone: the slice, not the whole tape
