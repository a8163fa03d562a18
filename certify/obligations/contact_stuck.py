"""A refutation of Complete Contact: a body that can move along one coordinate only.

When every component c_j of c but one (c_i) vanishes on S x B, pi(s, b) = g(b) . c(s, b) (up to the factor
h > 0 of dphi = h g) is g_i(b) c_i(s, b), and it is 0 for every s wherever g_i(b) = 0.  If another component
of g is nonzero there, b is not a critical point of phi and Complete Contact fails at b.  The search finds a
short segment along one coordinate on which g_i changes sign and some g_j (j != i) stays away from 0; the
kernel (certify.kernel.contact, "REFUTED" form of contact.complete) checks c_j = 0 exactly on S x segment,
the segment inside int B, the sign change of g_i at its ends and g_j != 0 on it, and concludes by the
intermediate value theorem.  Floats only propose the segment.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines import sampling
from certify.engines.certificate_numbers import rational_strings
from certify.expr.numeric import run
from certify.expr.program import Program
from certify.obligations.contact_domain import interior_samples
from certify.verdict import Evidence, Witness

SCAN, BISECTIONS, STARTS = 33, 50, 256


def moving_coordinate(system, samples: int = 512) -> int | None:
    """The one body coordinate i with c_i not identically 0 on sampled points of S x B, or None."""
    if system.body_box is None:
        return None
    box = list(system.steer_box) + list(system.body_box)
    pts = sampling.sobol(box, samples, 0)
    with np.errstate(all="ignore"):
        values = run(Program.from_sympy(list(system.c), system.steer_syms + system.body_syms), list(pts))
    moving = [j for j, v in enumerate(values) if not np.all(np.asarray(v) == 0)]
    return moving[0] if len(moving) == 1 else None


def _zero_along(ns, b: np.ndarray, i: int, along: int, half: float):
    """A float zero t* of t -> g_i(b + t e_along) for |t| <= half with the segment in int B, or None."""
    ts = np.linspace(-half, half, SCAN)
    pts = np.repeat(b[:, None], SCAN, axis=1)
    pts[along] += ts
    inside = ns.inside(pts)
    with np.errstate(all="ignore"):
        gi = ns.g(pts)[i]
    for a in range(SCAN - 1):
        if inside[a] and inside[a + 1] and np.isfinite(gi[a]) and np.isfinite(gi[a + 1]) and gi[a] * gi[a + 1] < 0:
            lo, hi, sign_lo = ts[a], ts[a + 1], np.sign(gi[a])
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                p = b.copy()
                p[along] += mid
                value = ns.g(p[:, None])[i, 0]
                if np.sign(value) == sign_lo:
                    lo = mid
                else:
                    hi = mid
            return 0.5 * (lo + hi)
    return None


def refute_stuck(system) -> Evidence | None:
    """A REFUTED certificate {"moving": i, "segment": BOX} for contact.complete, or None if none was found."""
    i = moving_coordinate(system)
    if i is None:
        return None
    pts = interior_samples(system, 4096)
    if pts is None or pts.shape[1] == 0:
        return None
    ns, n = system.numeric, len(system.body_syms)
    with np.errstate(all="ignore"):
        g = ns.g(pts)
    other = np.max(np.abs(np.delete(g, i, axis=0)), axis=0) if n > 1 else np.zeros(pts.shape[1])
    ratio = other / np.maximum(np.max(np.abs(g), axis=0), 1e-300)  # near 1 close to the curve g_i = 0
    order = np.argsort(-np.where(np.isfinite(ratio), ratio, -1), kind="stable")[:STARTS]
    widths = [float(b - a) for a, b in system.body_box]
    for along in range(n):
        for q in order:
            b = pts[:, q].copy()
            t = _zero_along(ns, b, i, along, 0.1 * widths[along])
            if t is None:
                continue
            delta = 1e-7 * widths[along]
            lo, hi = b.copy(), b.copy()
            lo[along] += t - delta
            hi[along] += t + delta
            lo_q = [Fraction(float(x)) for x in lo]
            hi_q = [Fraction(float(x)) for x in hi]
            for j in range(n):
                if j != along:
                    hi_q[j] = lo_q[j]
            cert = {"moving": i, "segment": {"lo": rational_strings(lo_q), "hi": rational_strings(hi_q)}}
            mid = tuple(float(x) for x in 0.5 * (lo + hi))
            where = ", ".join(f"{name} = {x:.6g}" for name, x in zip(system.body_coords, mid))
            return Evidence("interval", "REFUTED",
                            f"at b = ({where}) D_{system.body_coords[i]} phi = 0 while dphi != 0, and only "
                            f"c_{i} moves the body: pi(s, b) = 0 for every s in S (Complete Contact fails)",
                            certificate=cert, witness=Witness(mid, tuple(system.body_coords), "no_contact",
                                                              {"moving": system.body_coords[i]}))
    return None
