"""A refutation of Smooth Contact Cover on an interval S: the only maximiser of |pi(., b)| is an end of S.

There D_s pi(s0, b) is not 0 (|pi| still grows towards the end), so no r in C_phi(b) = {s0} has
D_s pi(r, b) = 0.  The search samples b in B and headings on a grid of S, keeps a b whose maximiser is an
end with |pi| clearly below that value elsewhere, and hands the kernel (certify.kernel.contact, REFUTED
"endpoint") the point, a radius near the end on which |pi| grows towards it, and pieces covering the rest of S
where |pi| stays below |pi(s0, b)|.  Floats only propose.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from certify.engines.certificate_numbers import dyadic
from certify.obligations.contact_domain import interior_samples
from certify.verdict import Evidence, Witness

GRID, PIECES, STARTS = 257, 128, 2048


def refute_endpoint(system) -> Evidence | None:
    """A REFUTED certificate {"reason": "endpoint", ...} for contact.smooth_cover, or None if none was found."""
    if system.steering_space != "interval" or len(system.steer_syms) != 1:
        return None
    pts = interior_samples(system, STARTS)
    if pts is None or pts.shape[1] == 0:
        return None
    ns = system.numeric
    lo, hi = (float(x) for x in system.steer_box[0])
    ss = np.linspace(lo, hi, GRID)
    with np.errstate(all="ignore"):
        g = ns.g(pts)
        values = np.stack([ns.pi_log(np.full((1, pts.shape[1]), s), pts, g) for s in ss])  # (GRID, N)
    size = np.abs(values)
    best = np.nanargmax(np.where(np.isfinite(size), size, -np.inf), axis=0)
    at_end = (best == 0) | (best == GRID - 1)
    ok = at_end & np.all(np.isfinite(values), axis=0) & (np.linalg.norm(g, axis=0) > 0)
    if not np.any(ok):
        return None
    near = 4  # grid steps next to the end where |pi| must grow towards it
    rest = np.where(best == 0, np.max(size[near:], axis=0), np.max(size[:-near], axis=0))
    ratio = np.where(ok, rest / np.maximum(size[best, np.arange(size.shape[1])], 1e-300), np.inf)
    q = int(np.argmin(ratio))
    if not ratio[q] < 0.999:
        return None
    end = "lo" if best[q] == 0 else "hi"
    s_lo, s_hi = (Fraction(x) for x in system.steer_box[0])
    radius = (s_hi - s_lo) * near / (GRID - 1)
    edges = [s_lo + (s_hi - s_lo) * Fraction(i, PIECES) for i in range(PIECES + 1)]
    cut = s_hi - radius if end == "hi" else s_lo + radius
    pieces = [[a, b] for a, b in zip(edges[:-1], edges[1:])]
    pieces = [[max(a, cut), b] if end == "lo" else [a, min(b, cut)] for a, b in pieces
              if (b > cut if end == "lo" else a < cut)]
    point = [dyadic(float(x), 2 ** 30) for x in pts[:, q]]
    cert = {"reason": "endpoint", "point": [str(x) for x in point], "end": end, "radius": str(radius),
            "pieces": [[str(a), str(b)] for a, b in pieces if a < b]}
    where = ", ".join(f"{name} = {float(x):.6g}" for name, x in zip(system.body_coords, point))
    s0 = float(s_lo if end == "lo" else s_hi)
    return Evidence("interval", "REFUTED", f"at b = ({where}) the only maximiser of |pi(., b)| is the end "
                    f"{system.steer_coords[0]} = {s0:g} of S, where D_s pi != 0 (Smooth Contact Cover fails)",
                    certificate=cert, witness=Witness((s0,) + tuple(float(x) for x in point),
                                                      tuple(system.steer_coords) + tuple(system.body_coords),
                                                      "maximiser_at_end_of_S", {"end": end}))
