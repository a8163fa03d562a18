"""contact.complete (Complete Contact, paper 3.3), checked for every direction of dphi(b) (phi is never needed).

PROVED: sum_i c(z_i(b), b) c(z_i(b), b)^T - kappa2 I > 0 on B, so sum_i pi(z_i(b), b)^2 >= kappa2 |dphi|^2 > 0:
some probe heading z_i (a point of S) has pi != 0 wherever dphi != 0.  REFUTED "stuck": a segment in int B on
which only c_i moves the body and D_i phi changes sign while dphi stays nonzero (intermediate value theorem).
"""

from __future__ import annotations

from fractions import Fraction

from flint import fmpq

from certify.kernel.balls import ENCLOSE, SMOOTH, Tape, bounds, env, nonzero
from certify.kernel.boxes import CertError, box, evidence, integer, leaves, rational, vector
from certify.kernel.calculus import add, collapse, free_vars, mul, num, periodic, substitute
from certify.kernel.contact_separated import check_transform, transform_map
from certify.kernel.domain import TWO_PI, check_domain, headings_periodic, witness_in_b
from certify.kernel.navigation import log_gradient
from certify.kernel.witness import Refuted, centre, reach, refutation


def _definite(upper: list, n: int) -> bool:
    """The symmetric interval matrix (upper triangle, row-major) is positive definite (n >= 3: diagonal dominance)."""
    pos = iter(upper)
    a = {}
    for j in range(n):
        for k in range(j, n):
            a[j, k] = a[k, j] = next(pos)
    if n <= 2:
        return a[0, 0] > 0 and (n == 1 or a[0, 0] * a[1, 1] - a[0, 1] * a[0, 1] > 0)
    return all(bounds(a[j, j])[0] > sum(max(abs(x) for x in bounds(a[j, k])) for k in range(n) if k != j)
               for j in range(n))


def steering_range(spec) -> tuple:
    """A box of steering values that holds S: the bounds, or [0, 2 pi] per coordinate on a circle."""
    if spec.steering_bounds is not None:
        return spec.steering_bounds
    return tuple((Fraction(0), TWO_PI[1]) for _ in spec.steering)


def _check_stuck(cert: dict, spec) -> Refuted:
    """REFUTED {"moving": i, "segment": BOX}: c_j = 0 exactly on S x segment for every j != i, the segment (one
    coordinate varying) lies in int B with gamma > 0, g_i changes sign strictly between its ends and some g_j,
    j != i, is nonzero on all of it.  By the intermediate value theorem g_i(b*) = 0 at some b* of the segment:
    pi_log(s, b*) = g(b*) . c(s, b*) = 0 for every s in S while dphi(b*) = h g(b*) != 0: Complete Contact fails."""
    ev = evidence(cert, {"probes", "kappa2", "domain", "tree"}, {"moving", "segment"})
    n = len(spec.body)
    i, seg = integer(ev["moving"], 0, n - 1, "moving"), box(ev["segment"], n, "segment")
    varying = [j for j, (lo, hi) in enumerate(seg) if lo != hi]
    if len(varying) != 1:
        raise CertError("format", "segment: exactly one coordinate must vary")
    witness_in_b(spec, seg, "complete", "the segment")
    names = spec.steering + spec.body
    over = env(names, steering_range(spec) + seg)
    c = Tape(list(spec.c), names)
    values = c.run(over)
    if not all(isinstance(v, fmpq) and v == 0 for j, v in enumerate(values) if j != i):
        raise CertError("complete", f"c_j is not exactly 0 on S x segment for every j != {i}")
    m, grads = len(spec.entries), log_gradient(spec)
    tape = Tape(list(spec.entries) + [spec.gamma] + grads, spec.body)
    whole = tape.run(env(spec.body, seg), SMOOTH)  # smooth on the segment: g_i is continuous there
    if not all(v > 0 for v in whole[:m + 1]):
        raise CertError("complete", "the segment is not certified inside int B with gamma > 0")
    if not any(nonzero(v) for j, v in enumerate(whole[m + 1:]) if j != i):
        raise CertError("complete", "no other component of grad phi is certified nonzero on the segment")
    ends = [tape.run(env(spec.body, corner), ENCLOSE, (m + 1 + i,))[0]
            for corner in (tuple(lo for lo, _ in seg), tuple(hi for _, hi in seg))]
    if not ((ends[0] > 0 and ends[1] < 0) or (ends[0] < 0 and ends[1] > 0)):
        raise CertError("complete", f"D_{spec.body[i]} phi does not change sign strictly along the segment")
    j = varying[0]
    mid = centre(seg)
    return refutation(f"on the segment {spec.body[j]} in [{seg[j][0]}, {seg[j][1]}] some b has D_{spec.body[i]} phi = 0 "
                      f"and dphi != 0, while only c_{i} is nonzero on S: pi(s, b) = 0 for every s, Complete Contact fails",
                      "no_contact", spec.body, mid, reach(seg, mid), moving=spec.body[i], along=spec.body[j],
                      segment=[float(seg[j][0]), float(seg[j][1])])


def check_complete(cert: dict, spec) -> str | Refuted:
    """Probes z_i (branch or constant headings) with sum_i c c^T - kappa2 I positive definite on every "p" leaf.

    Each probe must be a point of S; on an interval S only constant probes {"s": r} with r in S are taken."""
    if cert["verdict"] == "REFUTED":
        return _check_stuck(cert, spec)
    moved = isinstance(cert["evidence"], dict) and "transform" in cert["evidence"]  # b = T y (a torus)
    ev = evidence(cert, {"probes", "kappa2", "domain", "tree"} | ({"transform"} if moved else set()))
    n, ns, zs = len(spec.body), len(spec.steering), spec.branch_vectors()
    headings_periodic(spec, "domain", "a probe heading (a branch value, any rational) is a point of S only modulo 2*pi")
    kappa2 = rational(ev["kappa2"], "kappa2")
    if kappa2 <= 0:
        raise CertError("complete", "kappa2 must be > 0")
    if not isinstance(ev["probes"], list) or not 1 <= len(ev["probes"]) <= 64:
        raise CertError("format", "probes: expected a list of 1 to 64 probes")
    vectors = []
    for i, raw in enumerate(ev["probes"]):
        if isinstance(raw, dict) and set(raw) == {"branch"}:
            if spec.steering_bounds is not None:
                raise CertError("complete", f"probes[{i}]: a branch probe on an interval S may leave S")
            z = zs[integer(raw["branch"], 0, len(zs) - 1, f"probes[{i}].branch")]
        elif isinstance(raw, dict) and set(raw) == {"s"}:
            # a point of S: one rational (dim S = 1) or a list of dim S rationals
            point = vector(raw["s"], ns, f"probes[{i}].s") if isinstance(raw["s"], list) or ns > 1 else (
                rational(raw["s"], f"probes[{i}].s"),)
            z = tuple(num(x) for x in point)
            if not spec.in_steering(point):
                raise CertError("complete", f"probes[{i}]: s = {list(point)} is not in S = [steering] bounds")
        else:
            raise CertError("format", f"probes[{i}]: expected {{\"branch\": i}} or {{\"s\": r}}")
        row = list(spec.c)
        for name, zi in zip(spec.steering, z):
            row = [substitute(cj, name, zi) for cj in row]
        vectors.append([collapse(cj) for cj in row])
    gram = []
    for j in range(n):
        for k in range(j, n):
            entry = num(-kappa2 if j == k else 0)
            for v in vectors:
                entry = add(entry, mul(v[j], v[k]))
            gram.append(collapse(entry))
    tape, levels = Tape(gram, spec.body), Tape(list(spec.entries), spec.body)
    if not any(free_vars(e) & set(spec.body) for e in gram):
        if ev["domain"] is not None or ev["tree"] != ["p"]:
            raise CertError("format", "no probe vector depends on b: domain must be null and tree [\"p\"]")
        if not _definite(tape.run({}), n):
            raise CertError("complete", "the probe Gramian minus kappa2 I is not certified positive definite")
        return f"{len(vectors)} probes, kappa2 = {kappa2}, for every b"
    root = box(ev["domain"], n, "domain")
    check_domain(spec, root)
    if spec.periodic and not all(periodic(e, name) for e in gram for name in spec.body):
        raise CertError("domain", "a probe Gramian entry is not visibly 2*pi-periodic")
    if moved:  # the entries and the Gramian are 2 pi-periodic: a leaf of y stands for the points T y of the torus
        if ev["transform"] is None:
            raise CertError("format", "transform: null is spelled by leaving the key out")
        check_transform(spec, ev["transform"])
        names, to_y = transform_map(spec, ev["transform"])
        tape, levels = Tape([collapse(to_y(e)) for e in gram], names), Tape([collapse(to_y(e)) for e in spec.entries], names)
    else:
        names = spec.body
    rebuilt = leaves(ev["tree"], root, "o|p")
    for pos, (leaf, kind, idx) in enumerate(rebuilt):
        values = env(names, leaf)
        if kind == "o" and not (idx < len(spec.entries) and levels.run(values, ENCLOSE, (idx,))[0] < 0):
            raise CertError("tree", f"leaf {pos} (o:{idx}): e_{idx} is not certified < 0")
        if kind == "p" and not _definite(tape.run(values), n):
            raise CertError("tree", f"leaf {pos} (p): the Gramian is not certified positive definite")
    return f"{len(vectors)} probes, kappa2 = {kappa2}, {len(rebuilt)} leaves"
