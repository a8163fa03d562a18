"""Held-out checks of navigation.morse in dimension 3 and 4 against an independent computation.

n-bead necklaces (B the component of d) and 3-D ball worlds that the engine was not tuned on: a PROVED verdict
must list exactly the critical points that multi-start scipy root finding on g finds (same points, modulo 2 pi,
inside the certified boxes, and the same Morse indices); a REFUTED verdict's minimum must be one of them, of
index 0 (necklace3_whole: the whole free space, whose other cyclic order holds minima of its own).  The
certificates are re-checked by the kernel.  Slow: each case runs the interval search (necklace4, the 4-bead
necklace of benchmarks/bench_dims.py, the slowest: minutes).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

from certify.engines.interval.bnb import Budget
from certify.kernel import check_certificate
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_morse
from certify.system import load_system

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1] / "benchmarks"))
import independent_critical as ind  # noqa: E402
from dims_specs import ball_world, necklace  # noqa: E402

sys.path.insert(0, str(HERE / "adversarial"))
import craft  # noqa: E402

P = math.pi
BALLS3 = [((2.0, 0.0, 0.0), 1.0), ((-2.0, 1.0, 0.5), 0.7), ((0.0, -2.5, -0.5), 0.8)]
CASES = {
    "necklace3_off": (lambda: necklace(3, [0.4, 1.9, 4.4], k=2, name="heldout"), ind.Necklace([0.4, 1.9, 4.4], 2)),
    "necklace3_k1": (lambda: necklace(3, [0, 2 * P / 3, 4 * P / 3], k=1, name="heldout"),
                     ind.Necklace([0, 2 * P / 3, 4 * P / 3], 1)),
    "necklace3_wide": (lambda: necklace(3, [1.0, 3.0, 5.0], k=3, rho=0.6, name="heldout"),
                       ind.Necklace([1.0, 3.0, 5.0], 3, rho=0.6)),
    "necklace3_whole": (lambda: necklace(3, [0.3, 2.2, 4.0], k=2, component=False, name="heldout"),
                        ind.Necklace([0.3, 2.2, 4.0], 2, component=False)),
    "necklace4": (lambda: necklace(4, [0, P / 2, P, 3 * P / 2], k=2, name="heldout"),
                  ind.Necklace([0, P / 2, P, 3 * P / 2], 2)),
    "balls3d_one": (lambda: ball_world(3, [((1.0, 0.5, 0.0), 1.0)], [-3.0, 0.0, 0.0], k=3, name="heldout"),
                    ind.BallWorld([-3.0, 0.0, 0.0], 3, [((1.0, 0.5, 0.0), 1.0)], 5.0)),
    "balls3d_three_k2": (lambda: ball_world(3, BALLS3, [3.5, 0.0, 0.0], k=2, name="heldout"),
                         ind.BallWorld([3.5, 0.0, 0.0], 2, BALLS3, 5.0)),
    "balls3d_two": (lambda: ball_world(3, [((0.0, 1.5, 0.0), 1.0), ((0.0, -1.5, 0.5), 1.0)], [3.0, 0.0, -1.0], k=4,
                                       name="heldout"),
                    ind.BallWorld([3.0, 0.0, -1.0], 4, [((0.0, 1.5, 0.0), 1.0), ((0.0, -1.5, 0.5), 1.0)], 5.0)),
}


def _inside(point, box, periodic: bool) -> bool:
    for x, (lo, hi) in zip(point, zip(box["lo"], box["hi"])):
        lo, hi = float(eval_q(lo)), float(eval_q(hi))
        if periodic:
            x = lo + (x - lo) % (2 * P)
        if not lo - 1e-9 <= x <= hi + 1e-9:
            return False
    return True


def eval_q(text: str) -> float:
    top, _, bottom = text.partition("/")
    return int(top) / int(bottom or 1)


@pytest.mark.slow
@pytest.mark.parametrize("case", sorted(CASES))
def test_morse_agrees_with_independent_root_finding(case, tmp_path):
    make, world = CASES[case]
    path = tmp_path / "heldout.toml"
    path.write_text(make())
    evidence = search_morse(load_system(path), SearchContext(budget=Budget(4_000_000, 1200.0)))
    expected = ind.critical_points(world, starts=300 if world.n > 3 else 200)
    assert evidence.claim in ("PROVED", "REFUTED"), evidence.reason
    data = path.read_bytes()
    cert = craft.envelope(data, "heldout", "navigation.morse", evidence.claim, "interval", evidence.certificate)
    assert check_certificate(cert, data).verdict == evidence.claim
    if evidence.claim == "PROVED":
        zeros = cert["evidence"]["zeros"]
        assert sorted(z["index"] for z in zeros) == sorted(i for _, i in expected), (zeros, expected)
        for point, index in expected:
            holding = [z for z in zeros if _inside(point, z["box"], world.periodic)]
            assert len(holding) == 1 and holding[0]["index"] == index, (point, index)
    else:
        minimum = evidence.witness.point
        spurious = [p for p, i in expected if i == 0 and not world.same(p, world.d, 1e-4)]
        assert any(world.same(minimum, p, 1e-3) for p in spurious), (minimum, expected)
