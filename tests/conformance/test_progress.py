"""automaton.progress: the closed-loop certificate, its kernel rules, and the claims it must never make.

A small sphere world (one disk, so E holds one saddle) gives a certificate that re-checks in about a second; each
tamper names the kernel rule that must reject it: a band rate raised, a drift or slope lowered, a leaf dropped, N or
T lowered, w_enter widened, a STEER time shortened, eta or a zero's box moved, a minimum put into E.
"""

from __future__ import annotations

import copy
from fractions import Fraction
from pathlib import Path

import pytest

import certify.obligations.progress as progress
from certify.api import load_spec
from certify.certificates import envelope
from certify.kernel import check_certificate
from certify.kernel.boxes import CertError
from certify.kernel.progress import band_width, outward, progress_bounds
from tests.conftest import coarse_progress

ROOT = Path(__file__).resolve().parents[2]
ONE_DISK = """
[system]
name = "one_disk"

[steering]
coords = ["s"]
space = "circle"

[body]
coords = ["x", "y"]
space = "plane"

[body.sphere_world]
workspace = { center = [0.0, 0.0], radius = 2.0 }
robot_radius = 0.0
disks = [{ center = [-0.6, 0.0], radius = 0.4 }]

[inputs]
u0 = [-1.0, 1.0]
u1 = [-1.0, 1.0]

[dynamics]
c = ["cos(s)", "sin(s)"]
delta = "u0"

[task]
destination = [1.0, 0.0]
nest = [0.0]

[navigation]
k = 3

[plans]
steer_gain = 4.0
nest_gain = 4.0

[plans.drive]
u0 = "v"
u1 = "0"

[automaton]
align_enter = 0.99
align_leave = 0.9
done_phi = 1e-2
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """(certificate, spec bytes) of the one-disk world, searched with a coarse tree (no refinement rounds)."""
    folder = tmp_path_factory.mktemp("progress")
    spec = folder / "one_disk.toml"
    spec.write_text(ONE_DISK)
    system = load_spec(spec)
    ev = coarse_progress(system)
    assert ev.claim == "PROVED", ev.reason
    cert = envelope(system, "automaton.progress", "PROVED", "interval", ev.certificate, folder)
    return cert, spec.read_bytes(), ev


def _verdict(cert, spec):
    return check_certificate(cert, spec)


def test_the_small_certificate_is_accepted_with_finite_bounds(small):
    cert, spec, ev = small
    verdict = _verdict(cert, spec)
    assert verdict.status == "ACCEPTED", verdict.reason
    assert "N = " in verdict.reason and "eta" in verdict.reason
    facts = ev.detail
    assert facts["N"] == cert["evidence"]["N"] and facts["critical_points_excluded"] == 1
    assert all(key in facts for key in ("N", "T", "eta", "r", "r_y", "L"))
    assert 0 < max(facts["r"], facts["r_y"]) and facts["L"] < float("inf") and facts["T"] < float("inf")


TAMPERS = {
    "rate raised": ("progress", lambda ev: ev["rates"].__setitem__(_i(ev, "rates"), str(2 * Fraction(ev["rates"][_i(ev, "rates")])))),
    "drift lowered": ("progress", lambda ev: ev["drifts"].__setitem__(_i(ev, "drifts"), str(Fraction(ev["drifts"][_i(ev, "drifts")]) / 2))),
    "slope lowered": ("progress", lambda ev: ev["slopes"].__setitem__(_i(ev, "slopes"), str(Fraction(ev["slopes"][_i(ev, "slopes")]) / 2))),
    "leaf dropped": ("tree", lambda ev: ev["tree"].pop()),
    "N lowered": ("progress", lambda ev: ev.__setitem__("N", ev["N"] - 1)),
    "T lowered": ("progress", lambda ev: ev.__setitem__("T", str(Fraction(ev["T"]) * 99 / 100))),
    "w_enter widened": ("progress", lambda ev: ev.__setitem__("w_enter", str(min(Fraction(ev["w_enter"]) * 4, Fraction(99, 100))))),
    "steer time shortened": ("progress", lambda ev: ev.__setitem__("steer_time", str(Fraction(ev["steer_time"]) / 2))),
    "done time shortened": ("progress", lambda ev: ev.__setitem__("done_time", str(Fraction(ev["done_time"]) / 2))),
    "eta shrunk": ("tree", lambda ev: ev.__setitem__("eta", str(Fraction(ev["eta"]) / 8))),
    "E box moved": ("krawczyk", lambda ev: ev["zeros"][0].__setitem__("box", {
        side: [str(Fraction(x) + Fraction(1, 2)) for x in ev["zeros"][0]["box"][side]] for side in ("lo", "hi")})),
    "band edge moved": ("progress", lambda ev: ev["bands"].__setitem__(0, str(Fraction(ev["bands"][0]) * 2))),
    "log band up to phi = 1": ("progress", lambda ev: ev["coords"].__setitem__(-1, "log")),
    "log-band rate raised": ("progress", lambda ev: _in_log_band(ev, "rates", min, 2)),
    "log-band slope lowered": ("progress", lambda ev: _in_log_band(ev, "slopes", max, Fraction(1, 2))),
    "log band recast as phi": ("progress", lambda ev: ev["coords"].__setitem__(ev["coords"].index("log"), "phi")),
    "unknown coordinate": ("format", lambda ev: ev["coords"].__setitem__(0, "psi")),
    "coordinate missing": ("format", lambda ev: ev["coords"].pop()),
    "coords absent": ("format", lambda ev: ev.pop("coords")),
}


def _in_log_band(ev, key, pick, factor):
    """Scale the least rate (or greatest slope) among the log bands by factor."""
    logs = [i for i, c in enumerate(ev["coords"]) if c == "log"]
    i = pick(logs, key=lambda j: Fraction(ev[key][j]))
    ev[key][i] = str(Fraction(ev[key][i]) * factor)


def _i(ev, key):
    values = [Fraction(x) for x in ev[key]]
    return values.index(min(values) if key == "rates" else max(values))


@pytest.mark.parametrize("name", sorted(TAMPERS))
def test_a_tampered_progress_certificate_is_rejected(small, name):
    cert, spec, _ = small
    rule, change = TAMPERS[name]
    bad = copy.deepcopy(cert)
    change(bad["evidence"])
    verdict = _verdict(bad, spec)
    assert verdict.status == "REJECTED", (name, verdict.reason)
    assert verdict.reason.startswith(f"{rule}:") or f"{rule}:" in verdict.reason, (name, verdict.reason)


def test_a_minimum_in_E_is_rejected(small):
    """E may hold saddles and maxima only: with d's own zero listed the kernel refuses (the robot could stop there)."""
    cert, spec, _ = small
    bad = copy.deepcopy(cert)
    zero = bad["evidence"]["zeros"][0]
    zero["index"] = 0
    verdict = _verdict(bad, spec)
    assert verdict.status == "REJECTED"


def test_the_count_follows_the_bands():
    """progress_bounds: m = sum floor(w rho / gap) + (bands - 1), N = 2 m + 2, T = sum w / r + (m + 1) Ts + Td."""
    widths = [Fraction(49, 100), Fraction(1, 2)]
    m, n, t = progress_bounds(widths, [Fraction(1, 10), Fraction(1, 20)], [Fraction(3), Fraction(5)], Fraction(1, 10),
                              Fraction(2), Fraction(3))
    assert m == int(Fraction(49, 100) * 3 / Fraction(1, 10)) + int(Fraction(1, 2) * 5 / Fraction(1, 10)) + 1
    assert n == 2 * m + 2
    assert t == Fraction(49, 100) * 10 + Fraction(1, 2) * 20 + (m + 1) * 2 + 3


def test_a_log_band_width_bounds_the_change_of_y():
    """band_width(lo, hi, "log", k) >= log(psi(lo) / psi(hi)), psi(l) = 1 / l^k - 1, computed here in mpmath at 60
    digits, and within 1e-13 of it; where phi is flat (1 - phi ~ 2^-40) as well as in the middle of (0, 1)."""
    import mpmath

    mpmath.mp.dps = 60
    for lo, hi, k in ((Fraction(1, 10), Fraction(1, 2), 3), (1 - Fraction(1, 2 ** 40), 1 - Fraction(1, 2 ** 44), 24),
                      (Fraction(1, 1000), Fraction(2, 1000), 8)):
        def psi(x, k=k):
            return 1 / mpmath.mpf(x.numerator) ** k * mpmath.mpf(x.denominator) ** k - 1
        exact = mpmath.log(psi(lo) / psi(hi))
        width = band_width(lo, hi, "log", k)
        assert mpmath.mpf(width.numerator) / width.denominator >= exact
        assert mpmath.mpf(width.numerator) / width.denominator - exact < 1e-13
    assert band_width(Fraction(1, 4), Fraction(3, 4), "phi", 5) == Fraction(1, 2)


def test_the_bands_met_by_a_leaf_are_exactly_those_it_meets():
    """meeting(powers, lower, upper) against the predicate powers[i] <= upper and powers[i + 1] >= lower, with
    ranges inside, outside, and with ends on the edges (a band skipped would be unsound)."""
    import random

    from certify.kernel.progress import meeting

    rng = random.Random(3)
    for _ in range(3000):
        powers = sorted({Fraction(rng.randint(0, 40), 40) for _ in range(rng.randint(2, 9))})
        if len(powers) < 2:
            continue
        pool = powers + [Fraction(rng.randint(-4, 44), 40) for _ in range(4)]
        lower, upper = sorted(rng.sample(pool, 2)) if rng.random() < 0.9 else (pool[0], pool[0])
        want = [i for i in range(len(powers) - 1) if powers[i] <= upper and powers[i + 1] >= lower]
        assert list(meeting(powers, lower, upper)) == want, (powers, lower, upper)


def test_outward_rounding_is_directed():
    x = Fraction(1, 3)
    assert outward(x, False) <= x <= outward(x, True)
    assert outward(-x, False) <= -x <= outward(-x, True)
    assert outward(x, True) - outward(x, False) < Fraction(1, 2 ** 60)


def test_a_spurious_minimum_is_never_proved():
    system = load_spec(ROOT / "systems" / "failing" / "beads_spurious_minimum.toml")
    ev = progress.search_progress(system)
    assert ev.claim is None and "spurious minimum" in ev.reason and "stuck" in ev.reason


def test_an_interval_of_headings_is_unknown_not_implemented():
    class Interval:
        name, steer_syms, steering_space = "bar", ("a",), "interval"

    assert progress._precondition(Interval()).startswith("not implemented for an interval of headings")


def test_the_probe_grid_covers_the_torus_within_the_kernel_limit():
    from certify.kernel.progress import MAX_PROBES

    assert len(progress.probe_grid(1, 6.283185307179586)) == progress.PROBES
    for m in (2, 3, 4):
        grid = progress.probe_grid(m, 6.283185307179586)
        per = round(len(grid) ** (1 / m))
        assert len(grid) == per ** m <= MAX_PROBES < (per + 1) ** m and len(set(grid)) == len(grid)
        assert all(len(p) == m for p in grid)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["unicycle", "beads", "torus_interior_maximum", "necklace3"])
def test_the_committed_progress_certificates_are_accepted(name):
    import json

    path = ROOT / "proofs" / name / "automaton.progress.json"
    cert = json.loads(path.read_bytes())
    verdict = check_certificate(cert, (ROOT / cert["spec_path"]).read_bytes())
    assert verdict.status == "ACCEPTED", verdict.reason
    assert cert["evidence"]["N"] > 0


def test_a_thin_hysteresis_gives_a_larger_N_never_a_smaller_one(small, tmp_path):
    """align_leave closer to align_enter: each DRIVE phase may be shorter, so the certified N can only grow."""
    _, _, wide = small
    spec = tmp_path / "one_disk.toml"
    spec.write_text(ONE_DISK.replace("align_leave = 0.9", "align_leave = 0.98"))
    thin = coarse_progress(load_spec(spec))
    assert thin.claim == "PROVED", thin.reason
    assert thin.detail["N"] > 4 * wide.detail["N"]


def test_outward_agrees_with_its_definition():
    """outward(x) is floor or ceil of x / 2^shift, times 2^shift, shift = bits(num) - bits(den) - BITS."""
    import random

    from certify.kernel.progress import BITS

    rng = random.Random(7)
    for _ in range(2000):
        x = Fraction(rng.randint(-10 ** 40, 10 ** 40), rng.randint(1, 10 ** rng.randint(1, 60)))
        if x == 0:
            continue
        shift = x.numerator.bit_length() - x.denominator.bit_length() - BITS
        scaled = x / Fraction(2) ** shift
        assert outward(x, False) == (scaled.numerator // scaled.denominator) * Fraction(2) ** shift
        assert outward(x, True) == -((-scaled.numerator) // scaled.denominator) * Fraction(2) ** shift


def test_phi_k_bounds_keep_their_distance_from_one():
    """Where gamma^k >> beta (k = 24, phi^k within 2^-64 of 1) the bounds of phi^k on a small box stay below 1 and
    enclose the exact value gamma^k / (gamma^k + beta) at its corners (rationals, computed here)."""
    from certify.kernel.progress import Leaves
    from certify.kernel.spec import read_spec

    spec = read_spec(ONE_DISK.replace("k = 3", "k = 24").encode())
    tool = Leaves(spec, Fraction(9, 10))
    lo, hi = (Fraction(-3, 2), Fraction(-299, 200)), (Fraction(1), Fraction(201, 200))
    lower, upper, _ = tool.phik((lo, hi))
    assert upper < 1 and 1 - upper > Fraction(1, 10 ** 22)
    for x in lo:
        for y in hi:
            gamma = (x - 1) ** 2 + y ** 2
            beta = (4 - x ** 2 - y ** 2) * ((x + Fraction(3, 5)) ** 2 + y ** 2 - Fraction(4, 25))
            exact = gamma ** 24 / (gamma ** 24 + beta)
            assert 1 - exact < Fraction(1, 2 ** 64) and lower <= exact <= upper


SEAM = 'c = ["(2 - s / (2 * pi)) * cos(s) + sqrt(629 / 100 - s) / 1000", "(2 - s / (2 * pi)) * sin(s) + sqrt(629 / 100 - s) / 1000"]'


def test_a_c_not_periodic_in_the_heading_is_never_proved(tmp_path, small):
    """c smooth on [0, 2 pi] but not 2 pi-periodic in s (the loader's sampled periodicity test skips the NaN of the
    sqrt past 2 pi): the maximiser of |pi(., b)| can sit at the seam s = 0 with pi_s != 0, where STEER from one side
    never reaches align_enter (a(z - w_enter) = 0.51 at b = (-1.46, 0.89), simulated runs stuck in STEER past T).
    The search says UNKNOWN, and the kernel rejects a certificate for it (rule domain) before any leaf."""
    from certify.kernel.progress import check_progress
    from certify.kernel.spec import read_spec

    path = tmp_path / "seam.toml"
    path.write_text(ONE_DISK.replace('c = ["cos(s)", "sin(s)"]', SEAM))
    ev = progress.search_progress(load_spec(path))
    assert ev.claim is None and "periodic in s" in ev.reason, ev.reason
    cert, _, _ = small
    with pytest.raises(CertError) as err:
        check_progress(cert, read_spec(path.read_bytes()))
    assert err.value.rule == "domain" and "periodic in s" in str(err.value)


def test_c_must_be_periodic_in_a_torus_body():
    from certify.kernel.progress import stated_dynamics
    from certify.kernel.spec import read_spec

    text = (ROOT / "systems" / "beads.toml").read_text()
    stated_dynamics(read_spec(text.encode()))
    bent = text.replace('c = ["xi(DIST(r - t1))", "xi(DIST(r - t2))"]', 'c = ["xi(DIST(r - t1)) + t1 / 100", "xi(DIST(r - t2))"]')
    assert bent != text
    with pytest.raises(CertError) as err:
        stated_dynamics(read_spec(bent.encode()))
    assert "periodic in t1" in str(err.value)


def test_a_claim_with_branch_hints_states_what_it_rests_on(small):
    """With [contact] branches the automaton steers to the best hint and measures its alignment against it: the
    kernel's claim says it rests on contact.smooth_cover (that the best hint is a maximiser), and says nothing of it
    without hints."""
    cert, spec, _ = small
    assert "branches" not in check_certificate(cert, spec).reason
    beads = ROOT / "proofs" / "beads" / "automaton.progress.json"
    import json

    verdict = check_certificate(json.loads(beads.read_bytes()), (ROOT / "systems" / "beads.toml").read_bytes())
    assert verdict.status == "ACCEPTED" and "[contact] branches" in verdict.reason and "smooth_cover" in verdict.reason


def test_u1_without_zero_inside_names_the_cause(tmp_path):
    """U1 = [0, 1]: STEER cannot turn backwards; the search says so (it used to report a division by zero)."""
    path = tmp_path / "one_way.toml"
    text = ONE_DISK.replace("u1 = [-1.0, 1.0]", "u1 = [0.0, 1.0]")
    assert text != ONE_DISK
    path.write_text(text)
    ev = progress.search_progress(load_spec(path))
    assert ev.claim is None and "not a neighbourhood of 0" in ev.reason, ev.reason
