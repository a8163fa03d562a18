"""N and DN as straight-line definitions (certify/engines/interval/critical_map.py) against sympy's own forms.

The shared prefix and suffix products must give exactly the functions N = k beta grad(gamma) - gamma grad(beta)
and DN (floats at points agree to rounding), and their interval enclosures must hold the values at sampled points
of each box and be no wider than the enclosures of the expanded forms (a (b + c) lies in a b + a c).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import sympy

from certify.engines.interval.backend import IntervalFunction, run_interval
from certify.engines.interval.critical import CriticalMaps
from certify.expr.program import Program
from certify.system import load_system

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from bench_scale import write_spec  # noqa: E402
from dims_specs import necklace  # noqa: E402


def _reference(system):
    syms = tuple(system.body_syms)
    N = list(system.critical_map)
    DN = [sympy.diff(e, b) for e in N for b in syms]
    return IntervalFunction([*system.obstacles, *N, system.gamma], syms), IntervalFunction([*N, *DN], syms)


def _systems(tmp_path):
    yield load_system(write_spec(tmp_path, 3, 5, 6))
    path = tmp_path / "necklace3.toml"
    path.write_text(necklace(3, [0, 2 * math.pi / 3, 4 * math.pi / 3], k=4))
    yield load_system(path)


def test_structured_maps_equal_the_expanded_ones(tmp_path):
    rng = np.random.default_rng(3)
    for system in _systems(tmp_path):
        maps = CriticalMaps(system)
        main, jet = _reference(system)
        n = maps.n
        centres = rng.uniform(-6, 6, (40, n))
        for f, g in ((maps.main, main), (maps.jet, jet)):
            a, b = f(centres, centres)[0], g(centres, centres)[0]
            scale = np.maximum(np.abs(a), np.abs(b)) + 1e-300
            assert np.max(np.abs(a - b) / scale) < 1e-9
            lo, hi = centres - 0.05, centres + 0.05
            (f_lo, f_hi), (g_lo, g_hi) = f(lo, hi), g(lo, hi)
            # enclosures: they hold the values at random points of each box ...
            for _ in range(5):
                p = lo + rng.uniform(0, 1, lo.shape) * (hi - lo)
                v = g(p, p)[0]
                slack = 1e-9 * (np.abs(v) + 1e-300)
                assert np.all((f_lo <= v + slack) & (v - slack <= f_hi))
            # ... and are no wider than the expanded forms' (up to rounding)
            assert np.all((f_hi - f_lo) <= (g_hi - g_lo) * (1 + 1e-9) + 1e-300)


def test_program_from_definitions_keeps_only_what_the_outputs_use():
    x, a, b, c = sympy.symbols("x a b c")
    prog = Program.from_definitions([(a, x * x + 1), (b, a * a), (c, sympy.sin(x))], [b + a], (x,))
    assert not any(ins.op == "sin" for ins in prog.code)
    ((lo, hi),) = run_interval(prog, [np.array([2.0])], [np.array([2.0])])
    assert lo[0] <= 30.0 <= hi[0]  # a = 5, b = 25
