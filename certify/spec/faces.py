"""`[body] bounds` must hold B: a point of the free space on a face of the box is a spec error.

The claim the kernel certifies (certify.kernel.navigation.check_faces) is that no point of B lies on a face:
then the free points inside the box are open and closed in the free space, a union of its components that
holds d, and B means that union.  Here the loader looks for the opposite before anything runs: sampled face
points where every obstacle entry is > 0, re-evaluated at the exact rational point with arb balls.  A point so
certified is free and on the face, so the box cuts the free space and the spec is refused naming `bounds`.
Finding none proves nothing; the kernel decides.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines.arb_eval import ArbDomainError, run_arb, sign_of
from certify.expr.numeric import run
from certify.expr.program import Program

SAMPLES_PER_FACE = 1024


def free_point_on_a_face(system) -> tuple[int, Fraction, tuple[Fraction, ...]] | None:
    """(coordinate i, the face value, an exact point of B on the face x_i = value, certified free), or None."""
    if any(e.free_symbols - set(system.body_syms) for e in system.obstacles):
        return None  # entries that depend on s: structure.decoupled_obstacles is refuted instead
    program = Program.from_sympy(list(system.obstacles), system.body_syms)
    box, n = system.body_box, len(system.body_syms)
    rng = np.random.default_rng(0)
    for i in range(n):
        for side in box[i]:
            pts = np.array([rng.uniform(float(lo), float(hi), SAMPLES_PER_FACE) for lo, hi in box])
            pts[i] = float(side)
            with np.errstate(all="ignore"):
                values = np.array([np.broadcast_to(v, pts.shape[1]) for v in run(program, list(pts))])
            margin = np.where(np.all(np.isfinite(values), axis=0), np.min(values, axis=0), -np.inf)
            best = int(np.argmax(margin))
            if not margin[best] > 0:
                continue
            point = tuple(Fraction(side) if j == i else Fraction(float(pts[j, best])) for j in range(n))
            try:
                signs = [sign_of(v) for v in run_arb(program, point)]
            except (ArbDomainError, ValueError, ZeroDivisionError):
                continue
            if all(s == 1 for s in signs):
                return i, Fraction(side), point
    return None


def check_bounds_faces(system) -> None:
    """Refuse a declared `[body] bounds` box with a certified free point on a face (a spec error)."""
    if not system.body_box_declared:
        return
    found = free_point_on_a_face(system)
    if found is None:
        return
    i, side, point = found
    where = ", ".join(f"{name} = {float(q):.6g}" for name, q in zip(system.body_coords, point))
    raise system.spec.error("body", "bounds", f"the box cuts the free space: ({where}) lies on the face "
                            f"{system.body_coords[i]} = {float(side):g} with every obstacle entry > 0 there; "
                            "B must lie strictly inside the bounds (enlarge them)",
                            [[float(a), float(b)] for a, b in system.body_box])
