"""The fourteen obligations of OBLIGATIONS.md: id, the claim in the paper's notation, domain.

Each id maps to its checkers (certify.obligations.<family>), tried in order: exact
decisions, then sampling (falsification), then proof engines (interval, SOS).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Obligation:
    id: str
    title: str
    claim: str
    domain: str  # "B", "Q", "U", "S", "spec"


OBLIGATIONS: dict[str, Obligation] = {o.id: o for o in [
    Obligation("structure.decoupled_obstacles", "Decoupled Obstacles",
               "Q = S x B: no obstacle entry and not gamma depends on the steering variables", "spec"),
    Obligation("inputs.decoupled", "Decoupled Inputs", "u0 = 0 implies delta(0, u1) = 0 for every u1 in U1", "U"),
    Obligation("inputs.full_steering_range", "Full Steering Range", "U1 contains a neighbourhood of 0", "U"),
    Obligation("inputs.full_driving_range", "Full Driving Range",
               "[-dl, dl] lies in Im delta for a certified dl > 0", "U"),
    Obligation("navigation.destination", "Destination", "d lies in the interior of B (every e_j(d) > 0)", "B"),
    Obligation("navigation.boundary", "Boundary",
               "0 <= phi <= 1 on B, phi = 1 exactly on the boundary, no critical point near the boundary", "B"),
    Obligation("navigation.morse", "Morse",
               "every critical point of phi is nondegenerate, d is the only minimum, and the list with its "
               "indices is complete: #min - #saddle + #max = chi(B)", "B"),
    Obligation("contact.complete", "Complete Contact",
               "for every b not in E_phi some s has pi(s, b) != 0", "B"),
    Obligation("contact.smooth_cover", "Smooth Contact Cover",
               "for every b not in E_phi some r in C_phi(b) has D_s pi(r, b) = 0 and pi * D_s^2 pi < 0", "B"),
    Obligation("plan.drive.realizes", "DRIVE realises delta",
               "the [plans.drive] inputs lie in U and give delta(u0(v), u1(v)) = v for |v| <= drive_gain", "U"),
    Obligation("plan.drive.decrease", "DRIVE decreases phi",
               "under DRIVE d/dt phi = pi * delta(p(q)) <= 0 on Q, with equality only where pi = 0", "Q"),
    Obligation("plan.steer.decrease", "STEER decreases gamma_c",
               "under STEER (u0 = 0, b fixed) gamma_c = DIST(s - z(b)) strictly decreases away from its "
               "critical points", "Q"),
    Obligation("plan.done.decrease", "DONE decreases gamma_n",
               "under DONE gamma_n = DIST(s - n) strictly decreases away from s = n and s = n + pi; b fixed", "S"),
    Obligation("brockett.obstruction", "Brockett obstruction",
               "some small velocity is not in the image of the vector field near (n, d): no continuous "
               "feedback stabilises (n, d), so switching is necessary", "Q"),
]}

IDS: tuple[str, ...] = tuple(OBLIGATIONS)
