"""The 4-bead necklace's corners in the navigation.morse search (certify/engines/interval/critical.py).

Where three beads touch (three entries e_j vanish), N = k beta grad(gamma) - gamma grad(beta) vanishes too, so
Newton lands there: such a limit is set aside as a corner, not kept as a failed candidate (whose neighbourhood
would stay undecided).  The boxes about a corner need a "g:q" leaf whose direction grows all three gaps, which
neither rounded normal sum nor a coordinate axis gives: the exhaustive grid search finds one, and the kernel's own
leaf test accepts it.
"""

from __future__ import annotations

import math
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np

from certify.engines.interval.critical import MorseSearch, slope_tags
from certify.kernel.navigation import _leaf_fails, navigation_field
from certify.kernel.spec import read_spec
from certify.obligations.navigation import _maps
from certify.system import load_system

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from dims_specs import necklace  # noqa: E402

P = math.pi
CORNER = np.array([0.1, 0.1 + P / 3, 0.1 + 2 * P / 3, 0.1 + P])  # gaps pi/3, pi/3, pi/3 (contacts), pi


def _setup(tmp_path):
    path = tmp_path / "necklace4.toml"
    path.write_text(necklace(4, [0, P / 2, P, 3 * P / 2], k=2))
    system = load_system(path)
    return path, system, _maps(system)


def test_newton_limits_at_a_corner_are_set_aside(tmp_path):
    _, system, maps = _setup(tmp_path)
    lo, hi = np.full(4, -P), np.full(4, 3 * P)
    state = MorseSearch(maps, lo, hi, (True,) * 4, lo, hi, tuple(system.destination), 2 * P)
    # a limit of Newton seen in the search (beads 4, 1, 2, 3 touching, floats put it just inside B)
    state.discover(np.array([[0.12438072022775604, 1.1715782714243543, 4.313170925014144, 5.360368476210744]]))
    assert state.failed == [] and state.zeros == []
    assert len(state.corners) == 1
    e = state.maps.main(np.array(state.corners), np.array(state.corners))[0][0, :state.maps.M]
    assert np.sum(np.abs(e) < 1e-9) == 3


def test_corner_box_gets_a_slope_leaf_the_kernel_accepts(tmp_path):
    path, _, maps = _setup(tmp_path)
    r = 2.0 ** -10
    # a box with the corner on its closed boundary side: gaps in [pi/3, pi/3 + ~r]
    lo, hi = CORNER[None] + np.array([[-r, 0.0, r, 2 * r]]), CORNER[None] + np.array([[0.0, r, 2 * r, 3 * r]])
    e_lo, e_hi = maps.main(lo, hi)
    M, n = maps.M, maps.n
    tag = slope_tags(maps, lo, hi, e_lo[:, :M], e_hi[:, :M], e_lo[:, M + n], e_hi[:, M + n], grid=True)[0]
    assert tag.startswith("g:")
    spec = read_spec(path.read_bytes())
    leaf = tuple((Fraction(float(a)), Fraction(float(b))) for a, b in zip(lo[0], hi[0]))
    field = navigation_field(spec)
    assert _leaf_fails(field, spec, [], leaf, "g", int(tag[2:]), "g") is None
    assert _leaf_fails(field, spec, [], leaf, "g", int(tag[2:]) + 1, "g") is not None  # another direction fails
