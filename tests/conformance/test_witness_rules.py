"""Witnesses in B and S, 0 in U0, and zeros past the bounds: four claims the kernel used to accept.

Each spec is small and each ground truth independent of the kernel (numpy sampling, the sign changes of a finite
difference of phi):
- structure.decoupled_obstacles REFUTED at steering values outside an interval S (the entry's s-dependence, a bump
  of 10 - s, vanishes on S = [-1, 1]);
- plan.drive.decrease REFUTED at a point of the free space past [body] bounds (B = [-1, 1], where DRIVE lowers phi);
- navigation.morse PROVED with a listed zero past the bounds: the claim now counts it out of B (chi(B) = 1 holds and
  no false warning is given; a declared chi = 0 is still named wrong);
- plan.steer.decrease and plan.done.decrease with U0 = [1/2, 1]: u0 = 0 is not an input.
"""

from __future__ import annotations

import hashlib
import json
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from certify.kernel import check_certificate
from certify.kernel import navigation as nav
from certify.kernel.boxes import CertError
from certify.kernel.exact import check_decoupled_obstacles
from certify.kernel.plans import check_drive_decrease
from certify.kernel.spec import read_spec

ROOT = Path(__file__).resolve().parents[2]


def _world(steering: str, body: str, c: str, task: str, extra: str = ""):
    text = (f'[system]\nname = "w"\n[steering]\ncoords = ["s"]\n{steering}\n[body]\n{body}\n'
            f'[inputs]\nu0 = [-1, 1]\nu1 = [-1, 1]\n[dynamics]\nc = {c}\ndelta = "u0"\n[task]\n{task}\nnest = [0]\n'
            f'{extra}')
    return read_spec(text.encode())


def test_a_decoupling_witness_outside_an_interval_s_is_rejected():
    spec = _world('space = "interval"\nbounds = [[-1, 1]]',
                  'coords = ["x", "y"]\nspace = "plane"\nobstacles = ["4 - x^2 - y^2 + bump(10 - s)"]\n'
                  'bounds = [[-3, 3], [-3, 3]]', '["cos(s)", "sin(s)"]', "destination = [1, 0]", "[navigation]\nk = 2\n")
    assert np.all(10 - np.linspace(-1, 1, 10001) >= 1)  # bump(t) = 0 for t >= 1: on S the entry has no s in it
    cert = {"obligation": "structure.decoupled_obstacles", "verdict": "REFUTED",
            "evidence": {"entry": "obstacles[0]", "coordinate": "s", "point": ["10", "0", "0"], "other_steering": ["0"]}}
    with pytest.raises(CertError, match="not in S"):
        check_decoupled_obstacles(cert, spec)


LINE = 'coords = ["x"]\nspace = "plane"\nobstacles = ["{e}"]\nbounds = [[-2, 2]]'


def test_a_drive_refutation_past_the_bounds_is_rejected():
    spec = _world('space = "circle"', LINE.format(e="-(x^2 - 1)*(x - 4)*(x - 6)"), '["x^4/100"]', "destination = [0]",
                  '[navigation]\nk = 1\n[plans]\ndrive_gain = 1\nprojection = "phi"\n[plans.drive]\nu0 = "v - 4*v^3"\n'
                  'u1 = "0"\n')

    def phi(x):
        g, b = x ** 2, -(x ** 2 - 1) * (x - 4) * (x - 6)
        return g / (g + b)

    xs, h = np.linspace(-1 + 1e-9, 1 - 1e-9, 20001), 1e-7  # B = [-1, 1]: DRIVE does not raise phi there
    pi = (phi(xs + h) - phi(xs - h)) / (2 * h) * xs ** 4 / 100
    v = -pi / (1 + np.abs(pi))
    assert np.max(pi * np.clip(v - 4 * v ** 3, -1, 1)) <= 1e-12
    cert = {"obligation": "plan.drive.decrease", "verdict": "REFUTED", "evidence": {"point": ["0", "9/2"]}}
    with pytest.raises(CertError, match="not inside \\[body\\] bounds"):
        check_drive_decrease(cert, spec)


@pytest.mark.parametrize("chi,warned", [(1, False), (0, True)])
def test_a_listed_zero_past_the_bounds_is_not_counted_in_b(chi, warned):
    e = "-(x^2 - 1)*(x - 4)*(x - 8)*((x - 6)^2 + 1/10)"
    spec = _world('space = "circle"', LINE.format(e=e), '["1"]', "destination = [0]",
                  f"[navigation]\nk = 2\neuler_characteristic = {chi}\n")

    def dphi(x, h=1e-6):
        def phi(y):
            return y ** 2 / ((y ** 2) ** 2 - (y ** 2 - 1) * (y - 4) * (y - 8) * ((y - 6) ** 2 + 0.1)) ** 0.5
        return (phi(x + h) - phi(x - h)) / (2 * h)

    xs = np.linspace(-1 + 1e-6, 1 - 1e-6, 40001)
    assert len(np.nonzero(np.diff(np.sign(dphi(xs))))[0]) == 1  # in B phi has one critical point, d = 0
    lo, hi = 5.5, 6.5  # and one more in the free part [4, 8] past the bounds, a maximum
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if np.sign(dphi(mid)) == np.sign(dphi(lo)) else (lo, mid)
    field = nav.navigation_field(spec)

    def zero(c, r, index):
        c = F(c).limit_denominator(10 ** 9)
        y = F(1 / float(field.DN.run({"x": c})[0])).limit_denominator(10 ** 9)
        return {"box": {"lo": [str(c - r)], "hi": [str(c + r)]}, "m": [str(c)], "Y": [[str(y)]], "index": index}

    zeros = [zero(0, F(1, 1000), 0), zero(lo, F(1, 10 ** 6), 1)]
    parsed = [nav._read_zero(z, q, 1) for q, z in enumerate(zeros)]
    tree: list = []

    def build(b, depth):  # the tags the kernel's own leaf test accepts, bisecting where none does
        for t in ("o:0", "z:0", "z:1", "x:0", "g:1", "g:3"):
            kind, _, idx = t.partition(":")
            if nav.leaf_failure(field, spec, parsed, b, kind, int(idx), "oxzg") is None:
                tree.append(t)
                return
        assert depth < 40, b
        a, c = b[0]
        tree.append(0)
        build(((a, (a + c) / 2),), depth + 1)
        build((((a + c) / 2, c),), depth + 1)

    build(((F(-2), F(2)),), 0)
    cert = {"obligation": "navigation.morse", "verdict": "PROVED", "evidence": {
        "domain": {"lo": ["-2"], "hi": ["2"]}, "tree": tree, "zeros": zeros, "euler_characteristic": chi}}
    said = nav.check_morse(cert, spec)
    assert "1 of them past [body] bounds, not in B" in said, said
    assert ("WARNING" in said) == warned, said


@pytest.mark.parametrize("obligation", ["plan.steer.decrease", "plan.done.decrease"])
def test_the_plans_with_u0_fixed_at_zero_need_zero_in_u0(obligation):
    cert = json.loads((ROOT / "proofs" / "unicycle" / f"{obligation}.json").read_bytes())
    text = (ROOT / "systems" / "unicycle.toml").read_text()
    assert check_certificate(cert, text.encode()).status == "ACCEPTED"
    assert "u0 = [-1.0, 1.0]" in text
    bent = text.replace("u0 = [-1.0, 1.0]", "u0 = [0.5, 1.0]", 1).encode()
    verdict = check_certificate(dict(cert, spec_sha256=hashlib.sha256(bent).hexdigest()), bent)
    assert verdict.status == "REJECTED" and "0 is not in U0" in verdict.reason, verdict.reason


def test_a_minimum_past_the_bounds_is_not_a_refutation_in_the_search():
    """The search counts zeros as the kernel does: a certified zero box wholly past a plane's declared bounds is a zero
    of N outside B, so it is neither a spurious minimum nor counted in the summary (navigation._past_bounds)."""
    from types import SimpleNamespace

    from certify.obligations.navigation import _past_bounds

    plane = SimpleNamespace(body_box_declared=True, component=None, body_box=((F(-2), F(2)),))
    assert _past_bounds(plane, SimpleNamespace(lo=(5.9,), hi=(6.1,)))
    assert not _past_bounds(plane, SimpleNamespace(lo=(0.9,), hi=(1.1,)))
    assert not _past_bounds(SimpleNamespace(body_box_declared=False, component=None, body_box=None),
                            SimpleNamespace(lo=(5.9,), hi=(6.1,)))
