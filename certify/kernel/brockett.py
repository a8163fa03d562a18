"""brockett.obstruction: (0, eps v) keeps a certified distance from f(N x U) near (n, d).

With f(q, u) = (u1, c(s, b) delta(u0, u1)) and D = (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 on the box N, Lagrange
gives |(0, eps v) - f(q, u)| >= |eps| sqrt(mu) for every q in N, u in U: f(N x U) holds no neighbourhood of 0,
so no continuous feedback stabilises (n, d) (Brockett) and the hierarchy's switching is necessary.
"""

from __future__ import annotations

from certify.kernel.balls import Tape, bounds, env
from certify.kernel.boxes import CertError, evidence, leaves, rational, vector
from certify.kernel.calculus import add, collapse, mul, num, sub


def check_obstruction(cert: dict, spec) -> str:
    """{"v", "mu", "radius", "tree"}: 0 < mu <= |v|^2, 0 < radius <= 1, D >= 0 on every "d" leaf."""
    ev = evidence(cert, {"v", "mu", "radius", "tree"})
    v, mu, r = vector(ev["v"], len(spec.body), "v"), rational(ev["mu"], "mu"), rational(ev["radius"], "radius")
    norm2 = sum(x * x for x in v)
    if not (0 < mu <= norm2 and 0 < r <= 1):
        raise CertError("brockett", f"mu = {mu} must satisfy 0 < mu <= |v|^2 = {norm2} and radius {r} lie in (0, 1]")
    cc, vc = num(0), num(0)
    for vj, cj in zip(v, spec.c):
        cc, vc = add(cc, mul(cj, cj)), add(vc, mul(num(vj), cj))
    names = spec.steering + spec.body
    tape = Tape([collapse(sub(mul(num(norm2 - mu), cc), mul(vc, vc)))], names)
    rebuilt = leaves(ev["tree"], tuple((x - r, x + r) for x in spec.nest + spec.destination), "|d")
    for pos, (leaf, _, _) in enumerate(rebuilt):
        if not bounds(tape.run(env(names, leaf))[0])[0] >= 0:
            raise CertError("brockett", f"leaf {pos}: (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 is not certified")
    return (f"(0, eps v) with v = ({', '.join(str(x) for x in v)}) stays at distance >= |eps| sqrt({mu}) from "
            f"f(N x U), N the box of radius {r} about (n, d) ({len(rebuilt)} leaves): Brockett's condition fails")
