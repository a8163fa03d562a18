"""brockett.obstruction: (0, eps v) keeps a certified distance from f(N x U) near (n, d).

f(q, u) = (u1, c(s, b) delta(u0, u1)).  Two forms of the same claim, that f(N x U) holds no neighbourhood of 0,
so no continuous feedback stabilises (n, d) (Brockett) and the hierarchy's switching is necessary:

- orthogonal {"v", "mu", "radius", "tree"}: D = (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 on the box N; Lagrange gives
  |(0, eps v) - f(q, u)| >= |eps| sqrt(mu) for every q in N, u in U and every eps (needs dim B >= 2, or c = 0 on N);
- half-space {"v", "radius", "halfspace_tree"}: v . c(q) delta(u) <= 0 on the box N x U, so for every eps > 0
  |(0, eps v) - f(q, u)|^2 = eps^2 |v|^2 - 2 eps v . c delta + |c delta|^2 >= eps^2 |v|^2: every dimension,
  dim B = 1 included (the body can only be pushed one way near (n, d)).
"""

from __future__ import annotations

from certify.kernel.balls import Tape, bounds, env
from certify.kernel.boxes import CertError, evidence, leaves, rational, vector
from certify.kernel.calculus import add, collapse, mul, num, sub


def check_obstruction(cert: dict, spec) -> str:
    """Orthogonal: 0 < mu <= |v|^2, 0 < radius <= 1, D >= 0 on every "d" leaf.  Half-space: v != 0,
    0 < radius <= 1, v . c delta <= 0 on every "d" leaf of the tree over N x U0 x U1."""
    halfspace = isinstance(cert.get("evidence"), dict) and "halfspace_tree" in cert["evidence"]
    ev = evidence(cert, {"v", "radius", "halfspace_tree"} if halfspace else {"v", "mu", "radius", "tree"})
    v, r = vector(ev["v"], len(spec.body), "v"), rational(ev["radius"], "radius")
    norm2 = sum(x * x for x in v)
    cc, vc = num(0), num(0)
    for vj, cj in zip(v, spec.c):
        cc, vc = add(cc, mul(cj, cj)), add(vc, mul(num(vj), cj))
    box = tuple((x - r, x + r) for x in spec.nest + spec.destination)
    if halfspace:
        if not (norm2 > 0 and 0 < r <= 1):
            raise CertError("brockett", f"v must be nonzero and radius {r} lie in (0, 1]")
        names = spec.steering + spec.body + spec.inputs
        tape = Tape([collapse(mul(vc, spec.delta))], names)
        rebuilt = leaves(ev["halfspace_tree"], box + (spec.u0,) + spec.u1_box, "|d")
        for pos, (leaf, _, _) in enumerate(rebuilt):
            if not bounds(tape.run(env(names, leaf))[0])[1] <= 0:
                raise CertError("brockett", f"leaf {pos}: v . c delta <= 0 is not certified")
        return (f"(0, eps v) with v = ({', '.join(str(x) for x in v)}) stays at distance >= eps |v| from f(N x U) "
                f"for every eps > 0 (v . c delta <= 0 on N x U), N the box of radius {r} about (n, d) "
                f"({len(rebuilt)} leaves): Brockett's condition fails")
    mu = rational(ev["mu"], "mu")
    if not (0 < mu <= norm2 and 0 < r <= 1):
        raise CertError("brockett", f"mu = {mu} must satisfy 0 < mu <= |v|^2 = {norm2} and radius {r} lie in (0, 1]")
    names = spec.steering + spec.body
    tape = Tape([collapse(sub(mul(num(norm2 - mu), cc), mul(vc, vc)))], names)
    rebuilt = leaves(ev["tree"], box, "|d")
    for pos, (leaf, _, _) in enumerate(rebuilt):
        if not bounds(tape.run(env(names, leaf))[0])[0] >= 0:
            raise CertError("brockett", f"leaf {pos}: (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 is not certified")
    return (f"(0, eps v) with v = ({', '.join(str(x) for x in v)}) stays at distance >= |eps| sqrt({mu}) from "
            f"f(N x U), N the box of radius {r} about (n, d) ({len(rebuilt)} leaves): Brockett's condition fails")
