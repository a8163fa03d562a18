"""Kernel check of brockett.obstruction: a velocity at certified distance from the image near (n, d).

f(q, u) = (u1, c(s, b) delta(u0, u1)).  The certificate gives a vector v in R^n (n = dim B),
mu with 0 < mu <= |v|^2, a radius r and a tree over the box N = [n - r, n + r] x [d - r, d + r]
whose every leaf ("d") has D = (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 (rigorous enclosure).
For q in N and any real delta, |eps v - delta c|^2 >= eps^2 (|v|^2 - (v . c)^2 / |c|^2)
>= eps^2 mu (Lagrange; when c = 0 it is eps^2 |v|^2), so for every u in U and every eps:
|(0, eps v) - f(q, u)| >= |eps| sqrt(mu).  Hence f(N x U) contains no neighbourhood of 0:
Brockett's necessary condition fails at (n, d), no continuous feedback stabilises it, and
the switching of the paper's hierarchy is necessary.
"""

from __future__ import annotations



from certify.kernel.balls import ENCLOSE, DomainError, Tape, bounds, box_value
from certify.kernel.boxes import CertError, keys, leaves, rational, tag, vector
from certify.kernel.calculus import add, mul, num, sub
from certify.kernel.contact import collapse


def check_obstruction(cert: dict, spec) -> str:
    if cert["verdict"] != "PROVED":
        raise CertError("format", "brockett.obstruction has no REFUTED form")
    ev = keys(cert["evidence"], {"v", "mu", "radius", "tree"}, "evidence")
    n = len(spec.body)
    v = vector(ev["v"], n, "v")
    mu = rational(ev["mu"], "mu")
    r = rational(ev["radius"], "radius")
    norm2 = sum(x * x for x in v)
    if not 0 < mu <= norm2:
        raise CertError("brockett", f"mu = {mu} must satisfy 0 < mu <= |v|^2 = {norm2}")
    if not 0 < r <= 1:
        raise CertError("brockett", f"radius {r} must lie in (0, 1]")
    cc, vc = num(0), num(0)
    for vj, cj in zip(v, spec.c):
        cc = add(cc, mul(cj, cj))
        vc = add(vc, mul(num(vj), cj))
    gap = collapse(sub(mul(num(norm2 - mu), cc), mul(vc, vc)))
    names = tuple(spec.steering) + tuple(spec.body)
    tape = Tape([gap], names)
    centre = tuple(spec.nest) + tuple(spec.destination)
    root = tuple((x - r, x + r) for x in centre)
    count = 0
    for pos, (leaf, text) in enumerate(leaves(ev["tree"], root)):
        kind, idx = tag(text, f"leaf {pos}")
        if kind != "d" or idx is not None:
            raise CertError("tree", f"leaf {pos}: tag {text!r:.20} not allowed here")
        env = {name: box_value(lo, hi) for name, (lo, hi) in zip(names, leaf)}
        try:
            value = tape.run(env, ENCLOSE)[0]
        except DomainError as err:
            raise CertError("domain", f"leaf {pos}: {err}") from None
        if not bounds(value)[0] >= 0:
            raise CertError("brockett", f"leaf {pos}: (|v|^2 - mu) |c|^2 - (v . c)^2 >= 0 is not certified")
        count += 1
    return (f"(0, eps v) with v = ({', '.join(str(x) for x in v)}) stays at distance >= |eps| sqrt({mu}) from "
            f"f(N x U), N the box of radius {r} about (n, d) ({count} leaves): Brockett's condition fails")
