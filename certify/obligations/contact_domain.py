"""The body domain B as the contact engines see it: its root box and sample points inside it."""

from __future__ import annotations

from certify.engines import sampling


def body_root(system):
    """([lo], [hi]) floats of the declared box holding B, or None when B has no known bound."""
    if system.body_box is None:
        return None
    return [float(a) for a, _ in system.body_box], [float(b) for _, b in system.body_box]


def interior_samples(system, n: int, seed: int = 0):
    """Sobol points of the box holding B that lie in B (array (dim B, k)), or None without a box."""
    if system.body_box is None:
        return None
    pts = sampling.sobol(system.body_box, n, seed)
    return pts[:, system.numeric.inside(pts)]
