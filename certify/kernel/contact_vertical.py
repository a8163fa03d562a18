"""REFUTED "vertical" of contact.smooth_cover: a point b* where dphi is parallel to e_v and c_v ignores a steering angle.

Evidence {"reason": "vertical", "yaw": i, "vertical": v, "height": z0, "box": X, "m": m, "Y": Y}: D_{s_i} c_v = 0
identically (the derivative tree simplifies to 0); on the box X x {b_v = z0} (X a box in the other body
coordinates) every e_j > 0 and gamma > 0 (int B, away from d) and N_v != 0; the Krawczyk test for
F = (N_j)_{j != v} in the other coordinates at b_v = z0 puts K inside the interior of X.  Then some b* of
the box has N_j(b*) = 0 for j != v, where N = k beta grad(gamma) - gamma grad(beta) is a positive multiple
of dphi: dphi(b*) = lambda e_v, lambda != 0, so b* is not in E_phi, and pi(s, b*) = lambda c_v(s, b*) has
D_{s_i} pi(., b*) = 0 for every s.  At every r of C_phi(b*) the Hessian D_s^2 pi(r, b*) has a zero row i:
it is singular, neither definite nor (dim S = 1) with pi D_s^2 pi < 0.  Smooth Contact Cover fails at b*
(on a yaw/pitch heading: gimbal lock where dphi is vertical).
"""

from __future__ import annotations

from certify.kernel.balls import ENCLOSE, SMOOTH, DomainError, env, nonzero
from certify.kernel.boxes import CertError, box, contains_point, integer, keys, matrix, rational, vector
from certify.kernel.calculus import derivative, simplify
from certify.kernel.domain import witness_in_b
from certify.kernel.linear import krawczyk_inside
from certify.kernel.navigation import navigation_field
from certify.kernel.witness import Refuted, reach, refutation


def check_vertical(cert: dict, spec) -> Refuted:
    ev = keys(cert["evidence"], {"reason", "yaw", "vertical", "height", "box", "m", "Y"}, "evidence")
    n = len(spec.body)
    if n < 2:
        raise CertError("format", "a vertical refutation needs dim B >= 2")
    body = spec.toml.get("body", {})
    if isinstance(body, dict) and "component" in body:
        raise CertError("vertical", "[body] component is set: a point of the free space may lie outside B")
    i = integer(ev["yaw"], 0, len(spec.steering) - 1, "yaw")
    v = integer(ev["vertical"], 0, n - 1, "vertical")
    if simplify(derivative(spec.c[v], spec.steering[i])) != ("num", 0):
        raise CertError("vertical", f"D_{spec.steering[i]} c_{v} does not simplify to 0: c_{v} may depend on "
                        f"{spec.steering[i]}")
    others = [j for j in range(n) if j != v]
    height, x = rational(ev["height"], "height"), box(ev["box"], n - 1, "box")
    m, y = vector(ev["m"], n - 1, "m"), matrix(ev["Y"], n - 1, "Y")
    if not contains_point(x, m):
        raise CertError("krawczyk", "m is not inside the box")

    def full(values):  # the body point (or box) with b_v = height
        out = list(values)
        out.insert(v, (height, height))
        return tuple(out)

    witness_in_b(spec, full(x), "vertical", "the box")
    field = navigation_field(spec)
    over = env(spec.body, full(x))
    try:
        levels = field.levels.run(over, SMOOTH)
        if not all(e > 0 for e in levels):
            raise CertError("vertical", "the box is not certified inside int B with gamma > 0")
        nx = field.N.run(over, SMOOTH)
        if not nonzero(nx[v]):
            raise CertError("vertical", f"N_{v} (the vertical component of dphi, up to a factor > 0) is not "
                            "certified nonzero on the box")
        nm = field.N.run(env(spec.body, full((c, c) for c in m)), ENCLOSE)
        dn = field.DN.run(over, ENCLOSE)
    except DomainError as err:
        raise CertError("vertical", f"domain error on the box: {err}") from None
    # Krawczyk for F = (N_i)_{i != v} in the coordinates other than v, b_v = height fixed
    bad = krawczyk_inside(m, y, [nm[i] for i in others], [[dn[il * n + ib] for ib in others] for il in others], x)
    if bad is not None:
        raise CertError("krawczyk", f"K is not inside the interior of the box (coordinate {spec.body[others[bad]]})")
    where = ", ".join(f"{spec.body[j]} in [{float(lo):.6g}, {float(hi):.6g}]" for j, (lo, hi) in zip(others, x))
    point = tuple(lo for lo, _ in full((c, c) for c in m))  # the Krawczyk centre m at b_v = height; b* is in the box
    return refutation(f"some b* with {where}, {spec.body[v]} = {height} has dphi(b*) parallel to e_{spec.body[v]} and "
                      f"nonzero, and c_{spec.body[v]} does not depend on {spec.steering[i]}: D_{spec.steering[i]} "
                      "pi(., b*) = 0, so D_s^2 pi(r, b*) is singular at every r of C_phi(b*): Smooth Contact Cover fails",
                      "vertical_gradient", spec.body, point, reach(full(x), point), yaw=spec.steering[i],
                      vertical=spec.body[v])
