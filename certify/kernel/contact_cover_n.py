"""contact.smooth_cover, the "cover_n" form: nondegenerate global maximisers for every direction (any dim S, B).

Directions: every w != 0 in R^n (n = dim B) is a positive multiple of v = w / |w|_inf, a point of a face
{v_k = sign} of the cube [-1, 1]^n, and p_v = v . c(., b) has the maximisers of p_w = w . c(., b), the
same signs, and the same definiteness of its Hessian.  Evidence {"form": "cover_n", "s_domain", "faces",
"cells"}: one face per (axis k, sign), each a bisection tree over the other v's in [-1, 1] (and the
body coordinates, with a root box containing B, when c depends on b); its leaves are "c:i" (cell i) or
"o:j" (e_j < 0 on the body box: no point of B).  A cell {"branches", "tree"} holds, for every (v, b) of
its leaf (s in S's coordinates), branches {"zero": {"box" R_i, "m", "Y"}, "concave" R'_i, "P", "parts"}:

  Krawczyk: K = m - Y grad p(m) + (I - Y D^2 p(R_i)) (R_i - m) lies inside the interior of R_i (inside S
  on an interval S), so grad p(., v, b) has exactly one zero r_i in R_i;  R_i inside R'_i, p has one sign
  sigma on R'_i and P^T (sigma D^2 p) P (P rational, det P != 0; null: the identity) has a negative
  diagonal strictly dominating its rows on each of the parts^m equal sub-boxes tiling R'_i, so sigma D^2 p
  is negative definite on R'_i: |p| = sigma p is strictly concave on the convex R'_i and r_i is its unique
  maximiser on R'_i, so |p(r_i)| >= |p(m_i)|.  "tree", a bisection tree over s_domain (a box containing S,
  sides longer than 2 pi on a torus, c visibly 2 pi-periodic in each angle), has leaves "r:i" inside R'_i
  after shifts by whole turns and "p:i" where sigma_i v . (c(m_i) - c(s)) > 0 and sigma_i v . (c(m_i) +
  c(s)) > 0 (each v_j multiplies one difference, so the size of v cancels): |p(s)| < |p(m_i)| there.

Then the maximum M of |p| over S is not reached on a "p" leaf (|p| < |p(m_i)| <= |p(r_i)| <= M); a point x
with |p(x)| = M lies (shifted) in some R'_i, where |p(x)| <= |p(r_i)| <= M forces x = r_i.  So every global
maximiser of |p| is a zero r_i with D_s p(r_i) = 0 and p D_s^2 p(r_i) negative definite: for w = dphi(b),
b in B not in E_phi, every r in C_phi(b) has the property Smooth Contact Cover asks of one.  A degenerate
maximiser (gimbal lock: D^2 p singular) fails the definiteness test, so such a direction never proves.
"""

from __future__ import annotations

from itertools import product

from flint import fmpq

from certify.kernel.balls import (
    ENCLOSE,
    SMOOTH,
    DomainError,
    Tape,
    bounds,
    env,
    iv_mul,
    iv_sum,
    to_fmpq,
)
from certify.kernel.boxes import CertError, box, contains_point, inside, integer, keys, leaves, matrix, vector
from certify.kernel.calculus import add, collapse, derivative, free_vars, mul, num, simplify, sub, substitute
from certify.kernel.domain import TWO_PI, c_not_periodic_in, check_domain, turns
from certify.kernel.linear import det, krawczyk_inside

MAX_CELLS, MAX_BRANCHES, MAX_PARTS, SHIFTS = 100_000, 16, 8, range(-2, 3)


def negative_definite(h, p) -> bool:
    """Every symmetric matrix with entries in the intervals h[i][j] is negative definite: M = P^T h P has
    a negative diagonal strictly dominating each row (Gershgorin), and P is invertible (det P != 0)."""
    k = len(h)
    if p is not None:
        if det(p) == 0:
            return False
        h = [[iv_sum(iv_mul(to_fmpq(p[a][i]), iv_mul(h[a][b], to_fmpq(p[b][j]))) for a in range(k) for b in range(k))
              for j in range(k)] for i in range(k)]
    for i in range(k):
        off = sum((max(abs(e) for e in bounds(h[i][j])) for j in range(k) if j != i), fmpq(0))
        if not bounds(h[i][i])[1] + off < 0:
            return False
    return True


class CoverN:
    """p = v . c(s, b), grad_s p and D_s^2 p over (v, s, b), with the face and body facts the checker needs."""

    def __init__(self, spec):
        self.spec, self.n, self.ms = spec, len(spec.body), len(spec.steering)
        self.vs = tuple(f"@v{j}" for j in range(self.n))
        p = num(0)
        for vj, cj in zip(self.vs, spec.c):
            p = add(p, mul(("var", vj), cj))
        p = collapse(p)
        grad = [collapse(simplify(derivative(p, s))) for s in spec.steering]
        hess = [collapse(simplify(derivative(g, s))) for g in grad for s in spec.steering]
        self.tape = Tape([p] + grad + hess, self.vs + tuple(spec.steering) + tuple(spec.body))
        self.body_dependent = any(free_vars(cj) & set(spec.body) for cj in spec.c)
        self.levels = None
        if self.body_dependent:  # "o" leaves: B as a set of body points
            try:
                self.levels = Tape(list(spec.entries), spec.body)
            except DomainError as err:
                raise CertError("domain", f"c depends on b and the obstacle entries are not functions of b alone: "
                                f"{err}") from None
        self.ts = tuple(f"@t{i}" for i in range(self.ms))
        at_t = []
        for cj in spec.c:
            for s, t in zip(spec.steering, self.ts):
                cj = substitute(cj, s, ("var", t))
            at_t.append(cj)
        minus, plus = num(0), num(0)  # v . (c(t) - c(s)) and v . (c(t) + c(s)), each v_j met once per component
        for vj, cs, ct in zip(self.vs, spec.c, at_t):
            minus = add(minus, mul(("var", vj), sub(ct, cs)))
            plus = add(plus, mul(("var", vj), add(ct, cs)))
        self.compare = Tape([collapse(minus), collapse(plus)], self.vs + tuple(spec.steering) + self.ts + tuple(spec.body))

    def run(self, base: dict, s_values, mode, which):
        """Outputs `which` (0: p, 1..m: grad, then D^2 p row by row) at the s box or point."""
        return self.tape.run(base | env(self.spec.steering, s_values), mode, which)

    def grad_hess(self, base: dict, s_values, mode):
        ms = self.ms
        out = self.run(base, s_values, mode, tuple(range(1, 1 + ms + ms * ms)))
        return out[:ms], [out[ms + i * ms:ms + (i + 1) * ms] for i in range(ms)]


def _in_concave(leaf, concave, circle: bool) -> bool:
    """The S-leaf lies in R' after a shift of each angle by whole turns (no shift on an interval S)."""
    for (lo, hi), (clo, chi) in zip(leaf, concave):
        options = SHIFTS if circle else (0,)
        if not any(lo + turns(k)[0] >= clo and hi + turns(k)[1] <= chi for k in options):
            return False
    return True


def _branch(cov: CoverN, raw, where: str, base: dict):
    """One branch: the Krawczyk zero box R and the concave box R'; returns (R', m, the sign of p on R')."""
    spec, ms = cov.spec, cov.ms
    keys(raw, {"zero", "concave", "P", "parts"}, where)
    zero = keys(raw["zero"], {"box", "m", "Y"}, f"{where}.zero")
    r, m, y = box(zero["box"], ms, f"{where}.zero.box"), vector(zero["m"], ms, "m"), matrix(zero["Y"], ms, "Y")
    concave = box(raw["concave"], ms, f"{where}.concave")
    p = None if raw["P"] is None else matrix(raw["P"], ms, f"{where}.P")
    if not contains_point(r, m) or not inside(r, concave):
        raise CertError("krawczyk", f"{where}: m is not in the zero box R, or R is not inside R'")
    if spec.steering_bounds is not None and not inside(r, spec.steering_bounds):
        raise CertError("krawczyk", f"{where}: the zero box R is not inside S")
    bad = krawczyk_inside(m, y, cov.grad_hess(base, m, ENCLOSE)[0], cov.grad_hess(base, r, SMOOTH)[1], r)
    if bad is not None:
        raise CertError("krawczyk", f"{where}: K is not inside the interior of R (coordinate {bad})")
    parts, signs = integer(raw["parts"], 1, MAX_PARTS, f"{where}.parts"), set()
    for corner in product(range(parts), repeat=ms):  # the sub-boxes tile R'
        sub = tuple((lo + (hi - lo) * j / parts, lo + (hi - lo) * (j + 1) / parts) for (lo, hi), j in zip(concave, corner))
        pc = cov.run(base, sub, SMOOTH, (0,))[0]
        sign = 1 if pc > 0 else -1 if pc < 0 else 0
        signs.add(sign)
        if not sign or len(signs) > 1:
            raise CertError("concave", f"{where}: p does not keep one sign on R'")
        hess = cov.grad_hess(base, sub, SMOOTH)[1]
        if not negative_definite([[iv_mul(fmpq(sign), e) for e in row] for row in hess], p):
            raise CertError("concave", f"{where}: p D_s^2 p is not certified negative definite on R' (part {corner})")
    return concave, m, sign


def check_cell(cov: CoverN, raw, q: int, base: dict, s_root) -> None:
    """The branches and the S tree of cell q over the parameters `base` (v and b)."""
    where, circle = f"cell {q}", cov.spec.steering_bounds is None
    keys(raw, {"branches", "tree"}, f"cells[{q}]")
    if not isinstance(raw["branches"], list) or not 1 <= len(raw["branches"]) <= MAX_BRANCHES:
        raise CertError("format", f"cells[{q}].branches: expected 1 to {MAX_BRANCHES} branches")
    try:
        found = [_branch(cov, b, f"{where} branch {i}", base) for i, b in enumerate(raw["branches"])]
        for pos, (leaf, kind, idx) in enumerate(leaves(raw["tree"], s_root, "rp|")):
            if idx >= len(found):
                raise CertError("tree", f"{where} S-leaf {pos}: no branch {idx}")
            concave, m, sign = found[idx]
            if kind == "r" and not _in_concave(leaf, concave, circle):
                raise CertError("cover", f"{where} S-leaf {pos}: not inside the concave box of branch {idx} "
                                "(modulo whole turns)")
            if kind == "p":
                at = base | env(cov.spec.steering, leaf) | env(cov.ts, m)
                if not all(sign * d > 0 for d in cov.compare.run(at, ENCLOSE)):
                    raise CertError("cover", f"{where} S-leaf {pos}: |p| is not certified below |p(m_{idx})|")
    except DomainError as err:
        raise CertError("domain", f"{where}: domain error: {err}") from None


def _faces(raw, n: int) -> list:
    """The 2n faces (axis, sign, domain, tree), each (axis, sign) exactly once."""
    if not isinstance(raw, list) or len(raw) != 2 * n:
        raise CertError("format", f"faces: expected {2 * n} faces, one per axis and sign")
    out, seen = [], set()
    for i, face in enumerate(raw):
        keys(face, {"axis", "sign", "domain", "tree"}, f"faces[{i}]")
        axis, sign = integer(face["axis"], 0, n - 1, f"faces[{i}].axis"), face["sign"]
        if sign not in (1, -1) or type(sign) is not int or (axis, sign) in seen:
            raise CertError("format", f"faces[{i}]: sign must be 1 or -1, each (axis, sign) once")
        seen.add((axis, sign))
        out.append((axis, sign, face["domain"], face["tree"]))
    return out


def check_cover_n(cert: dict, spec) -> str:
    """PROVED: every face of the direction cube is covered by cells (and leaves outside the free space)."""
    ev = keys(cert["evidence"], {"form", "s_domain", "faces", "cells"}, "evidence")
    n, ms, circle = len(spec.body), len(spec.steering), spec.steering_bounds is None
    cov = CoverN(spec)
    s_root = box(ev["s_domain"], ms, "s_domain")
    if circle:
        if not all(hi - lo > TWO_PI[1] for lo, hi in s_root):
            raise CertError("domain", "s_domain: a side is not longer than 2*pi")
        name = c_not_periodic_in(spec, spec.steering)
        if name is not None:
            raise CertError("domain", f"c is not visibly 2*pi-periodic in the steering angle {name}")
    elif not inside(spec.steering_bounds, s_root):
        raise CertError("domain", "s_domain does not contain S")
    cells = ev["cells"]
    if not isinstance(cells, list) or len(cells) > MAX_CELLS:
        raise CertError("format", f"cells: expected a list of at most {MAX_CELLS} cells")
    used = 0
    for axis, sign, raw_domain, tree in _faces(ev["faces"], n):
        others = [j for j in range(n) if j != axis]
        root = box(raw_domain, n - 1 + (n if cov.body_dependent else 0), f"face ({axis}, {sign}) domain")
        if not all(lo <= -1 and hi >= 1 for lo, hi in root[:n - 1]):
            raise CertError("domain", f"face ({axis}, {sign}): the direction side does not contain [-1, 1]")
        if cov.body_dependent:
            check_domain(spec, root[n - 1:])
            name = c_not_periodic_in(spec, spec.body if spec.periodic else ())
            if name is not None:
                raise CertError("domain", f"c is not visibly 2*pi-periodic in {name}")
        for pos, (leaf, kind, idx) in enumerate(leaves(tree, root, "co|")):
            body = leaf[n - 1:] if cov.body_dependent else tuple((fmpq(0), fmpq(0)) for _ in range(n))
            if kind == "o" and cov.levels is not None and idx < len(spec.entries):
                if not cov.levels.run(env(spec.body, body), ENCLOSE, (idx,))[0] < 0:
                    raise CertError("tree", f"face ({axis}, {sign}) leaf {pos}: e_{idx} is not certified < 0")
                continue
            if kind != "c" or idx >= len(cells):
                raise CertError("tree", f"face ({axis}, {sign}) leaf {pos}: tag {kind}:{idx} not allowed here")
            v = {cov.vs[axis]: fmpq(sign)} | env([cov.vs[j] for j in others], leaf[:n - 1])
            check_cell(cov, cells[idx], idx, v | env(spec.body, body), s_root)
            used += 1
    return (f"for every direction of dphi and every b of B, every global maximiser of |pi(., b)| is nondegenerate "
            f"({used} cells on {2 * n} faces of the direction cube, dim S = {ms})")
