"""On a circle of headings, c(s, b) must be 2 pi-periodic in s: otherwise it is no function on S x B.

A spec error when c takes clearly different values at s and s + 2 pi for sampled (s, b) (finite values
differing by more than 1e-6 relative).  Agreement at samples proves nothing; where a claim needs the
periodicity, the kernel checks it on the expression itself.
"""

from __future__ import annotations

import math

import numpy as np

from certify.expr.numeric import run
from certify.expr.program import Program

SAMPLES, RELATIVE = 256, 1e-6


def check_c_periodic(system) -> None:
    """Refuse `[dynamics] c` that is not 2 pi-periodic in a circular steering coordinate (a spec error)."""
    if system.steering_space != "circle":
        return
    body_box = system.body_box or tuple((-1, 1) for _ in system.body_syms)
    box = list(system.steer_box) + list(body_box)
    rng = np.random.default_rng(1)
    pts = np.array([rng.uniform(float(lo), float(hi), SAMPLES) for lo, hi in box])
    program = Program.from_sympy(list(system.c), system.steer_syms + system.body_syms)
    for k in range(len(system.steer_syms)):
        shifted = pts.copy()
        shifted[k] += 2 * math.pi
        with np.errstate(all="ignore"):
            here, there = (run(program, list(p)) for p in (pts, shifted))
        for i, (a, b) in enumerate(zip(here, there)):
            a, b = np.broadcast_to(a, SAMPLES), np.broadcast_to(b, SAMPLES)
            ok = np.isfinite(a) & np.isfinite(b)
            bad = np.flatnonzero(ok & (np.abs(a - b) > RELATIVE * (1 + np.abs(a) + np.abs(b))))
            if bad.size:
                j = int(bad[0])
                name = system.steer_coords[k]
                raise system.spec.error("dynamics", f"c[{i}]", f"is not 2*pi-periodic in the circular steering "
                                        f"coordinate {name}: {a[j]:.6g} at {name} = {pts[k, j]:.4g} but {b[j]:.6g} "
                                        f"at {name} + 2*pi", system.spec["dynamics"]["c"][i])
