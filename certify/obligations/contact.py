"""Complete Contact and Smooth Contact Cover (paper 3.3): interval search for the kernel's certificates.

Both claims are certified for every direction w of dphi(b), so neither needs phi:
pi(s, b) = dphi(b) c(s, b) = |dphi(b)| w . c(s, b) with w = dphi / |dphi|.

contact.complete: for all b in B, sum_i c(z_i(b), b) c(z_i(b), b)^T >= kappa2 I with probe
headings z_i (the [contact] branches, else constant headings): a discrete contact
Gramian.  Then for b outside E_phi some probe has |pi(z_i(b), b)| >= sqrt(kappa2 / m) |dphi|.

contact.smooth_cover (dim B = 2): over cells of (a, b), w = (cos a, sin a), a parametric
Krawczyk test in s encloses the maximisers of |P| = |w . c(., b)| (branch intervals with
P D_s^2 P < 0), and pieces cover the rest of the circle with |P| below the branch value.
Branch hints anchor s = z_i(b) + sigma; on a torus with coordinate hints the cells run
over y with b = T y (T unimodular), so that b enters only through differences.
A maximiser that is flat (D_s^2 pi = 0 at the only maximiser, for instance a gripper
bump flat at 0) gives a rigorous REFUTED certificate instead.
"""

from __future__ import annotations

import math
import time
from fractions import Fraction

import numpy as np
import sympy

from certify.engines import sampling
from certify.engines.arb_eval import arb_float, run_arb, sign_of
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.expr.numeric import run
from certify.expr.program import Program
from certify.system import TWO_PI_UP
from certify.verdict import Evidence, Witness

DYADIC = 2 ** 24
SAFETY = 1e-6  # relative room left for the kernel's (different) enclosures


def dyadic(x: float, den: int = DYADIC) -> Fraction:
    return Fraction(round(x * den), den)


def _frac_str(values) -> list[str]:
    return [str(Fraction(v)) for v in values]


# -- a subdivision with a chosen split rule (pre-order tree of docs/certificates.md) ----------


class BudgetExceeded(Exception):
    pass


def subdivide(root_lo, root_hi, classify, split_dims, budget=None, progress=None):
    """Pre-order tree over the root box: classify(lo, hi) -> tag or None (split).

    Splits the widest coordinate among `split_dims` at its exact float midpoint (the
    kernel rebuilds the same boxes in rationals).  Raises BudgetExceeded with a reason.
    """
    max_boxes = getattr(budget, "max_boxes", 200_000)
    seconds = getattr(budget, "seconds", 60.0)
    t0 = time.monotonic()
    tree, stack, nodes = [], [(np.array(root_lo, float), np.array(root_hi, float))], 0
    total = float(np.prod([root_hi[d] - root_lo[d] for d in split_dims])) or 1.0
    done = 0.0
    while stack:
        lo, hi = stack.pop()
        nodes += 1
        if nodes > max_boxes:
            raise BudgetExceeded(f"box budget of {max_boxes} boxes ran out")
        if nodes % 256 == 0 and time.monotonic() - t0 > seconds:
            raise BudgetExceeded(f"time budget of {seconds:g} s ran out after {nodes} boxes")
        tag = classify(lo, hi)
        if tag is not None:
            tree.append(tag)
            done += float(np.prod([hi[d] - lo[d] for d in split_dims]))
            if progress is not None and nodes % 64 == 0:
                progress(done / total, 1.0)
            continue
        d = max(split_dims, key=lambda i: (hi[i] - lo[i], -i))
        mid = (lo[d] + hi[d]) * 0.5
        if not lo[d] < mid < hi[d]:
            raise BudgetExceeded("a box reached the smallest float width")
        left_hi, right_lo = hi.copy(), lo.copy()
        left_hi[d], right_lo[d] = mid, mid
        tree.append(int(d))
        stack.append((right_lo, hi))
        stack.append((lo, left_hi))
    if progress is not None:
        progress(1.0, 1.0)
    return tree, nodes


def _body_root(system):
    if system.body_box is None:
        return None
    return [float(a) for a, _ in system.body_box], [float(b) for _, b in system.body_box]


def _interior_samples(system, n, seed=0):
    if system.body_box is None:
        return None
    pts = sampling.sobol(system.body_box, n, seed)
    return pts[:, system.numeric.inside(pts)]


# -- contact.complete -------------------------------------------------------------------------


def _probe_sets(system):
    s = system.steer_syms[0]
    n = len(system.body_syms)
    if system.branches:
        yield [{"branch": i} for i in range(len(system.branches))], list(system.branches)
    for m in (2 * n, 4 * n, 8 * n):
        heads = [dyadic(2 * math.pi * i / m, 2 ** 10) for i in range(m)]
        yield [{"s": str(h)} for h in heads], [sympy.Rational(h.numerator, h.denominator) for h in heads]
    del s


def check_complete(system, budget=None, progress=None) -> Evidence:
    """contact.complete by a discrete contact Gramian: sum_i c(z_i) c(z_i)^T - kappa2 I > 0 on B."""
    if len(system.steer_syms) != 1:
        return Evidence("interval", None, "contact.complete is implemented for one steering coordinate")
    t0 = time.monotonic()
    s, body, n = system.steer_syms[0], system.body_syms, len(system.body_syms)
    reasons = []
    for probes, heads in _probe_sets(system):
        vectors = [[sympy.sympify(cj).xreplace({s: z}) for cj in system.c] for z in heads]
        gram = [[sum(v[j] * v[k] for v in vectors) for k in range(n)] for j in range(n)]
        free = set().union(*[sympy.sympify(e).free_symbols for row in gram for e in row]) & set(body)
        kappa2 = _kappa2(system, gram, bool(free))
        if kappa2 is None:
            reasons.append(f"{len(probes)} probes: the probe Gramian is singular somewhere")
            continue
        entries = [gram[j][k] - (kappa2 if j == k else 0) for j in range(n) for k in range(j, n)]
        fn = IntervalFunction([sympy.Rational(kappa2.numerator, kappa2.denominator) * 0 + e for e in entries], body)
        detail = {"probes": len(probes), "kappa2": float(kappa2),
                  "bound": f"max_i |pi(z_i(b), b)| >= {math.sqrt(float(kappa2) / len(probes)):.4g} |dphi(b)|",
                  "excluded": []}
        if not free:
            lo, hi = fn(np.zeros((1, n)), np.zeros((1, n)))
            if not _definite_float(lo[0], hi[0], n):
                reasons.append(f"{len(probes)} probes: not certified positive definite")
                continue
            cert = {"probes": probes, "kappa2": str(kappa2), "domain": None, "tree": ["p"]}
            return Evidence("interval", "PROVED", f"the probe Gramian of {len(probes)} headings is >= "
                            f"{float(kappa2):.4g} I for every b (c does not depend on b), so some heading has "
                            "pi != 0 wherever dphi != 0", certificate=cert, detail=detail)
        root = _body_root(system)
        if root is None:
            return Evidence("interval", None, "B is not known to be bounded: declare [body] bounds")
        levels = IntervalFunction(list(system.obstacles), body)

        def classify(lo, hi):
            elo, ehi = levels(lo[None, :], hi[None, :])
            out = np.flatnonzero(ehi[0] < 0)
            if out.size:
                return f"o:{int(out[0])}"
            glo, ghi = fn(lo[None, :], hi[None, :])
            return "p" if _definite_float(glo[0], ghi[0], n) else None

        try:
            tree, nodes = subdivide(root[0], root[1], classify, list(range(n)), budget, progress)
        except BudgetExceeded as exc:
            reasons.append(f"{len(probes)} probes: {exc}")
            continue
        leaves = sum(isinstance(t, str) for t in tree)
        detail |= {"leaves": leaves, "boxes": nodes, "seconds": round(time.monotonic() - t0, 3)}
        cert = {"probes": probes, "kappa2": str(kappa2),
                "domain": {"lo": _frac_str(root[0]), "hi": _frac_str(root[1])}, "tree": tree}
        return Evidence("interval", "PROVED", f"the probe Gramian of {len(probes)} headings is >= "
                        f"{float(kappa2):.4g} I on B ({leaves} leaves), so some heading has pi != 0 wherever "
                        "dphi != 0", certificate=cert, detail=detail)
    return Evidence("interval", None, "; ".join(reasons) or "no probe set worked")


def _kappa2(system, gram, body_dependent) -> Fraction | None:
    """Half the smallest eigenvalue of the probe Gramian seen at sample points of B (a guess)."""
    n = len(system.body_syms)
    flat = [gram[j][k] for j in range(n) for k in range(n)]
    prog = Program.from_sympy(flat, system.body_syms)
    if body_dependent:
        pts = _interior_samples(system, 2048)
        if pts is None or pts.shape[1] == 0:
            return None
    else:
        pts = np.zeros((n, 1))
    vals = np.array([np.broadcast_to(v, pts.shape[1]) for v in run(prog, list(pts))])
    mats = vals.T.reshape(-1, n, n)
    if not np.all(np.isfinite(mats)):
        return None
    lam = float(np.min(np.linalg.eigvalsh(mats)))
    if not lam > 1e-9:
        return None
    return dyadic(lam / 2, 2 ** 16) if dyadic(lam / 2, 2 ** 16) > 0 else None


def _definite_float(lo, hi, n) -> bool:
    a = {}
    pos = 0
    for j in range(n):
        for k in range(j, n):
            a[j, k] = a[k, j] = (np.float64(lo[pos]), np.float64(hi[pos]))
            pos += 1
    if any(np.isnan(a[key][0]) or np.isnan(a[key][1]) for key in a):
        return False
    if n == 1:
        return bool(a[0, 0][0] > 0)
    if n == 2:
        det = A.sub(A.mul(a[0, 0], a[1, 1]), A.mul(a[0, 1], a[0, 1]))
        return bool(a[0, 0][0] > 0 and det[0] > SAFETY)
    for j in range(n):
        rest = sum(max(abs(a[j, k][0]), abs(a[j, k][1])) for k in range(n) if k != j)
        if not a[j, j][0] - rest > SAFETY:
            return False
    return True


# -- contact.smooth_cover -----------------------------------------------------------------------


def _transform(system):
    """b = T y on a torus whose hints are two distinct body coordinates: y0 = b_h, y1 = b_o - b_h."""
    if system.body_space != "torus" or not system.branches or len(system.body_syms) != 2:
        return None
    body = list(system.body_syms)
    if not all(h in body for h in system.branches[:2]) or len(set(system.branches[:2])) != 2:
        return None
    h = body.index(system.branches[0])
    return [[1, 0], [1, 1]] if h == 0 else [[1, 1], [1, 0]]


class CoverModel:
    """P(sigma; a, y) = (cos a, sin a) . c(z_anchor(b) + sigma, b), b = T y, compiled per anchor."""

    def __init__(self, system):
        self.system = system
        s, body = system.steer_syms[0], system.body_syms
        self.alpha, self.sigma = sympy.Symbol("alpha_", real=True), sympy.Symbol("sigma_", real=True)
        self.T = _transform(system)
        if self.T is None:
            self.ys = tuple(body)
            bmap = {}
        else:
            self.ys = tuple(sympy.Symbol(f"y{i}_", real=True) for i in range(len(body)))
            bmap = {b: sum(self.T[i][j] * self.ys[j] for j in range(len(body))) for i, b in enumerate(body)}
        self.anchors = list(range(len(system.branches))) if system.branches else [None]
        self.z, self.fns, self.floats = [], [], []
        free = set()
        for a in self.anchors:
            z = sympy.Integer(0) if a is None else sympy.sympify(system.branches[a])
            self.z.append(z.xreplace(bmap))
            shifted = [sympy.sympify(cj).xreplace({s: z + self.sigma}).xreplace(bmap) for cj in system.c]
            p = sympy.cos(self.alpha) * shifted[0] + sympy.sin(self.alpha) * shifted[1]
            dp = sympy.diff(p, self.sigma)
            d2p = sympy.diff(dp, self.sigma)
            syms = (self.alpha, self.sigma) + self.ys
            self.fns.append(IntervalFunction([p, dp, d2p], syms))
            self.floats.append(Program.from_sympy([p, dp, d2p], syms))
            free |= p.free_symbols
        free |= set().union(*[sympy.sympify(za - zp).free_symbols for za in self.z for zp in self.z])
        self.relevant = [1 + j for j, y in enumerate(self.ys) if y in free]
        self.levels = IntervalFunction([sympy.sympify(e).xreplace(bmap) for e in system.obstacles], self.ys)
        self.offsets = {(a, p): IntervalFunction([self.z[a] - self.z[p]], self.ys)
                        for a in range(len(self.anchors)) for p in range(len(self.anchors))}

    def values(self, a, alpha, sigma, y):
        out = run(self.floats[a], [alpha, sigma, *y])
        return [np.broadcast_to(o, np.broadcast(alpha, sigma).shape) for o in out]

    def enclose(self, a, a_lo, a_hi, s_lo, s_hi, y_lo, y_hi):
        """Enclosures of (P, DP, D2P) over boxes; s_lo, s_hi arrays of k pieces."""
        k = len(s_lo)
        lo = np.column_stack([np.full(k, a_lo), s_lo] + [np.full(k, v) for v in y_lo])
        hi = np.column_stack([np.full(k, a_hi), s_hi] + [np.full(k, v) for v in y_hi])
        return self.fns[a](lo, hi)


def subdivide_batched(root_lo, root_hi, classify, split_dims, budget=None, progress=None):
    """Like `subdivide`, breadth first: classify(lo, hi) gets every box of a level at once
    (arrays (N, dim)) and returns a tag or None per box.  Returns (pre-order tree, boxes)."""
    max_boxes = getattr(budget, "max_boxes", 200_000)
    seconds = getattr(budget, "seconds", 60.0)
    t0 = time.monotonic()
    los, his = [np.array(root_lo, float)], [np.array(root_hi, float)]
    level, split, tags = [0], {}, {}
    total = float(np.prod([root_hi[d] - root_lo[d] for d in split_dims])) or 1.0
    done = 0.0
    while level:
        if len(los) > max_boxes:
            raise BudgetExceeded(f"box budget of {max_boxes} boxes ran out")
        if time.monotonic() - t0 > seconds:
            raise BudgetExceeded(f"time budget of {seconds:g} s ran out after {len(los)} boxes")
        out = classify(np.array([los[i] for i in level]), np.array([his[i] for i in level]))
        nxt = []
        for i, tag in zip(level, out):
            lo, hi = los[i], his[i]
            if tag is not None:
                tags[i] = tag
                done += float(np.prod([hi[d] - lo[d] for d in split_dims]))
                continue
            d = max(split_dims, key=lambda j: (hi[j] - lo[j], -j))
            mid = (lo[d] + hi[d]) * 0.5
            if not lo[d] < mid < hi[d]:
                raise BudgetExceeded("a box reached the smallest float width")
            left_hi, right_lo = hi.copy(), lo.copy()
            left_hi[d], right_lo[d] = mid, mid
            split[i] = (d, len(los), len(los) + 1)
            los += [lo, right_lo]
            his += [left_hi, hi]
            nxt += [len(los) - 2, len(los) - 1]
        level = nxt
        if progress is not None:
            progress(done / total, 1.0)
    tree, stack = [], [0]
    while stack:
        i = stack.pop()
        if i in tags:
            tree.append(tags[i])
        else:
            d, left, right = split[i]
            tree.append(int(d))
            stack += [right, left]
    return tree, len(los)


class _CoverSearch:
    """Batched classification of (alpha, y) boxes into cells of the cover certificate."""

    H = (0.5, 0.35, 0.25, 0.15, 0.1, 0.06)
    PARTS = 16
    GRID = 96

    def __init__(self, model: CoverModel):
        self.m = model
        self.cells: list = []
        self.gaps: list[float] = []

    def _rows(self, a, a_lo, a_hi, s_lo, s_hi, y_lo, y_hi):
        """Enclosures (lo, hi) of (P, DP, D2P) over rows of boxes (all arrays of one length)."""
        lo = np.column_stack([a_lo, s_lo] + [y_lo[:, j] for j in range(y_lo.shape[1])])
        hi = np.column_stack([a_hi, s_hi] + [y_hi[:, j] for j in range(y_hi.shape[1])])
        return self.m.fns[a](lo, hi)

    def classify(self, lo, hi):
        m = self.m
        n = len(lo)
        tags: list = [None] * n
        a_lo, a_hi, y_lo, y_hi = lo[:, 0], hi[:, 0], lo[:, 1:], hi[:, 1:]
        active = np.ones(n, bool)
        if m.relevant and len(m.system.obstacles):
            elo, ehi = m.levels(y_lo, y_hi)
            for i in range(n):
                out = np.flatnonzero(ehi[i] < 0)
                if out.size:
                    tags[i], active[i] = f"o:{int(out[0])}", False
        idx = np.flatnonzero(active)
        if not idx.size:
            return tags
        branches = self._branches(idx, a_lo, a_hi, y_lo, y_hi)
        keep = [k for k, i in enumerate(idx) if branches[k]]
        if not keep:
            return tags
        idx = idx[keep]
        branches = [branches[k] for k in keep]
        values = np.array([max(level for _, level in brs) for brs in branches])
        levels = values * (1 - 1e-2)  # room for the kernel's own enclosures
        pieces = self._pieces(idx, a_lo, a_hi, y_lo, y_hi, levels, branches)
        for k, i in enumerate(idx):
            brs = [b for b, _ in branches[k]]
            primary = brs[0][0]
            if pieces[k] is None or not self._covers(brs, pieces[k][0], primary, y_lo[i], y_hi[i]):
                continue
            self.gaps.append(1 - pieces[k][1] / values[k])
            self.cells.append({"primary": primary,
                               "branches": [[b[0]] + [str(v) for v in b[1:5]] + [b[5]] for b in brs],
                               "pieces": [[a, str(lo_), str(hi_)] for a, lo_, hi_ in pieces[k][0]]})
            tags[i] = f"c:{len(self.cells) - 1}"
        return tags

    def _candidates(self, idx, a_lo, a_hi, y_lo, y_hi):
        """Per box: [(anchor, sigma centre)] near the maximisers of |P| at the box centre."""
        m = self.m
        grid = np.linspace(-math.pi, math.pi, 720, endpoint=False)
        ac = 0.5 * (a_lo[idx] + a_hi[idx])
        yc = 0.5 * (y_lo[idx] + y_hi[idx])
        k, g = len(idx), grid.size
        found = [[] for _ in range(k)]
        best = np.zeros(k)
        for a in range(len(m.anchors)):
            vals = m.values(a, np.repeat(ac, g), np.tile(grid, k), [np.repeat(yc[:, j], g) for j in range(yc.shape[1])])
            ap = np.abs(vals[0]).reshape(k, g)
            best = np.maximum(best, ap.max(axis=1))
            peak = (ap >= np.roll(ap, 1, axis=1)) & (ap >= np.roll(ap, -1, axis=1)) & (ap > 0)
            if m.anchors[a] is not None:
                peak &= np.abs(grid)[None, :] <= 0.35
            for r, c in zip(*np.nonzero(peak)):
                found[r].append((a, float(grid[c]), float(ap[r, c])))
        out = []
        for r in range(k):
            cands = [(a, c) for a, c, v in found[r] if v >= 0.5 * best[r]]
            out.append(self._refine(cands, ac[r], yc[r]))
        return out

    def _refine(self, cands, ac, yc):
        out = []
        for a, c in cands:
            s = c
            for _ in range(12):
                _, dp, d2p = self.m.values(a, np.array([ac]), np.array([s]), [np.array([v]) for v in yc])
                if not (np.isfinite(dp[0]) and np.isfinite(d2p[0]) and d2p[0] != 0):
                    break
                step = float(dp[0] / d2p[0])
                if abs(step) > 0.1:
                    break
                s -= step
                if abs(step) < 1e-13:
                    break
            out.append((a, s if abs(s - c) < 0.2 else c))
        return out

    def _branches(self, idx, a_lo, a_hi, y_lo, y_hi):
        """Per box: [((a, lo, hi, m, Y, parts), level)] for the candidates that pass."""
        m = self.m
        cands = self._candidates(idx, a_lo, a_hi, y_lo, y_hi)
        result = [[] for _ in idx]
        H, parts = self.H, self.PARTS
        for a in range(len(m.anchors)):
            jobs = [(r, c) for r, cs in enumerate(cands) for aa, c in cs if aa == a]
            if not jobs:
                continue
            rows_s_lo, rows_s_hi, box_of = [], [], []
            meta = []
            for r, c in jobs:
                mid = dyadic(c, 2 ** 20)
                meta.append([])
                for h in H:
                    lo, hi = dyadic(c - h, 2 ** 12), dyadic(c + h, 2 ** 12)
                    edges = [float(lo + (hi - lo) * j / parts) for j in range(parts + 1)]
                    rows_s_lo += edges[:-1]
                    rows_s_hi += edges[1:]
                    box_of += [r] * parts
                    meta[-1].append((lo, hi))
                rows_s_lo.append(float(mid))
                rows_s_hi.append(float(mid))
                box_of.append(r)
                meta[-1].append(mid)
            box_of = np.array(box_of)
            bi = idx[box_of]
            (plo, dlo, d2lo), (phi, dhi, d2hi) = (np.hsplit(x, 3) for x in
                                                  self._rows(a, a_lo[bi], a_hi[bi], np.array(rows_s_lo),
                                                             np.array(rows_s_hi), y_lo[bi], y_hi[bi]))
            plo, phi, dlo, dhi, d2lo, d2hi = (v[:, 0] for v in (plo, phi, dlo, dhi, d2lo, d2hi))
            pos = 0
            for (r, c), info in zip(jobs, meta):
                mid = info[-1]
                mrow = pos + len(H) * parts
                chosen = None
                for hpos, (lo, hi) in enumerate(info[:-1]):
                    sl = slice(pos + hpos * parts, pos + (hpos + 1) * parts)
                    neg = np.all((plo[sl] > 0) & (d2hi[sl] < 0))
                    posi = np.all((phi[sl] < 0) & (d2lo[sl] > 0))
                    if not (neg or posi):
                        continue
                    d2 = (float(np.min(d2lo[sl])), float(np.max(d2hi[sl])))
                    # Y: the inverse of the middle of D2P's hull keeps 1 - Y D2P small
                    y = dyadic(2.0 / (d2[0] + d2[1]), 2 ** 20)
                    yy, mm = A.rational(y), A.rational(mid)
                    k = A.add(A.sub(mm, A.mul(yy, (dlo[mrow], dhi[mrow]))),
                              A.mul(A.sub(A.point(1.0), A.mul(yy, d2)), A.sub((float(lo), float(hi)), mm)))
                    width = float(hi - lo)
                    if not (k[0] > float(lo) + 0.2 * width and k[1] < float(hi) - 0.2 * width):
                        continue
                    level = min(abs(plo[mrow]), abs(phi[mrow])) if plo[mrow] * phi[mrow] > 0 else 0.0
                    if level > 0:
                        chosen = ((a, lo, hi, mid, y, parts), float(level))
                        break
                if chosen is not None:
                    result[r].append(chosen)
                pos = mrow + 1
        return result

    def _pieces(self, idx, a_lo, a_hi, y_lo, y_hi, levels, branches):
        """Per box: ([(a, lo, hi)], largest |P| bound on them): few pieces with |P| < level that,
        with the branches, cover the circle (None when they cannot)."""
        m = self.m
        grid = [dyadic(-math.pi + 2 * math.pi * i / self.GRID, 2 ** 12) for i in range(self.GRID + 1)]
        grid[0], grid[-1] = dyadic(-math.pi - 0.01, 2 ** 12), dyadic(math.pi + 0.01, 2 ** 12)
        base = list(zip(grid[:-1], grid[1:]))
        runs = [[] for _ in idx]  # (anchor, [spans]) contiguous accepted spans
        for a in range(len(m.anchors)):
            spans = [list(base) for _ in idx]
            accepted = [[] for _ in idx]
            for _ in range(3):
                ok, _top = self._test(a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels)
                for r in range(len(idx)):
                    accepted[r] += [sp for sp, good in zip(spans[r], ok[r]) if good]
                    spans[r] = [half for (lo, hi), good in zip(spans[r], ok[r]) if not good
                                for half in ((lo, (lo + hi) / 2), ((lo + hi) / 2, hi))]
            for r in range(len(idx)):
                cur = []
                for lo, hi in sorted(accepted[r]):
                    if cur and cur[-1][1] == lo:
                        cur.append((lo, hi))
                    else:
                        if cur:
                            runs[r].append((a, cur))
                        cur = [(lo, hi)]
                if cur:
                    runs[r].append((a, cur))
        chosen = [self._select(runs[r], branches[r], y_lo[i], y_hi[i]) for r, i in enumerate(idx)]
        # compress each chosen run into as few spans as still pass (batched halving)
        out = [[[], 0.0] for _ in idx]
        for a in range(len(m.anchors)):
            todo = [[members for aa, members in (chosen[r] or []) if aa == a] for r in range(len(idx))]
            for _ in range(8):
                spans = [[(span_run[0][0], span_run[-1][1]) for span_run in todo[r]] for r in range(len(idx))]
                ok, top = self._test(a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels)
                nxt = [[] for _ in idx]
                for r in range(len(idx)):
                    for members, span, good, tp in zip(todo[r], spans[r], ok[r], top[r]):
                        if good:
                            out[r][0].append((a, span[0], span[1]))
                            out[r][1] = max(out[r][1], tp)
                        elif len(members) == 1:
                            raise AssertionError("an accepted piece failed its own test")
                        else:
                            half = len(members) // 2
                            nxt[r] += [members[:half], members[half:]]
                todo = nxt
                if not any(todo):
                    break
            for r in range(len(idx)):
                for members in todo[r]:
                    ok, top = self._test(a, idx[r:r + 1], [members], a_lo, a_hi, y_lo, y_hi, levels[r:r + 1])
                    out[r][0] += [(a, lo, hi) for lo, hi in members]
                    out[r][1] = max([out[r][1]] + top[0])
        return [None if chosen[r] is None else out[r] for r in range(len(idx))]

    def _select(self, runs, branches, y_lo, y_hi):
        """A few runs that, with the branches, cover the circle (greedy sweep), or None.

        Spans of one anchor are merged before the anchor's offset is applied, as the
        kernel does, so a branch and the runs beside it count as one unit."""
        primary = branches[0][0][0]
        units = []
        for a in sorted({b[0] for b, _ in branches} | {a for a, _ in runs}):
            items = [((float(b[1]), float(b[2])), None) for b, _ in branches if b[0] == a]
            items += [((float(run[0][0]), float(run[-1][1])), (a, run)) for aa, run in runs if aa == a]
            items.sort(key=lambda x: x[0])
            groups = []
            for (lo, hi), member in items:
                if groups and lo <= groups[-1][1]:
                    groups[-1][1] = max(groups[-1][1], hi)
                    groups[-1][2].append(member)
                else:
                    groups.append([lo, hi, [member]])
            for lo, hi, members in groups:
                units.append((self._guaranteed(a, primary, lo, hi, y_lo, y_hi), [x for x in members if x is not None]))
        units = [(g, u) for g, u in units if g[0] <= g[1]]
        if not units:
            return None
        start = min(g[0] for g, _ in units)
        ext = [((g[0] + k * 2 * math.pi + 1e-9 * abs(k), g[1] + k * 2 * math.pi - 1e-9 * abs(k)), u)
               for g, u in units for k in range(-2, 3)]
        cur, target, picked = start, start + 2 * math.pi + 1e-9, []
        while cur < target:
            best = max(((g[1], u) for g, u in ext if g[0] <= cur), default=None, key=lambda x: x[0])
            if best is None or best[0] <= cur:
                return None
            cur = best[0]
            picked += [x for x in best[1] if x not in picked]
        return picked

    def _guaranteed(self, a, primary, lo, hi, y_lo, y_hi):
        olo, ohi = self.m.offsets[a, primary](y_lo[None, :], y_hi[None, :])
        return float(ohi[0, 0]) + lo + 1e-9, float(olo[0, 0]) + hi - 1e-9

    def _test(self, a, idx, spans, a_lo, a_hi, y_lo, y_hi, levels):
        rows = [(r, lo, hi) for r, sp in enumerate(spans) for lo, hi in sp]
        ok = [[] for _ in idx]
        top = [[] for _ in idx]
        if not rows:
            return ok, top
        rr = np.array([r for r, _, _ in rows])
        bi = idx[rr]
        (plo, _, _), (phi, _, _) = (np.hsplit(x, 3) for x in self._rows(
            a, a_lo[bi], a_hi[bi], np.array([float(lo) for _, lo, _ in rows]),
            np.array([float(hi) for _, _, hi in rows]), y_lo[bi], y_hi[bi]))
        plo, phi = plo[:, 0], phi[:, 0]
        bar = levels[rr]
        good = (phi < bar) & (plo > -bar)
        mag = np.maximum(np.abs(plo), np.abs(phi))
        for j, r in enumerate(rr):
            ok[r].append(bool(good[j]))
            top[r].append(float(mag[j]))
        return ok, top

    def _covers(self, branches, pieces, primary, y_lo, y_hi):
        groups: dict = {}
        for a, lo, hi, *_ in list(branches) + list(pieces):
            groups.setdefault(a, []).append((float(lo), float(hi)))
        items = []
        for a, spans in groups.items():
            olo, ohi = self.m.offsets[a, primary](y_lo[None, :], y_hi[None, :])
            olo, ohi = float(olo[0, 0]), float(ohi[0, 0])
            merged = []
            for lo, hi in sorted(spans):
                if merged and lo <= merged[-1][1]:
                    merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
                else:
                    merged.append((lo, hi))
            items += [(ohi + lo + 1e-9, olo + hi - 1e-9) for lo, hi in merged]
        items = [(l, r) for l, r in items if l <= r]
        if not items:
            return False
        start = min(l for l, _ in items)
        ext = [(l + k * 2 * math.pi + 1e-9 * abs(k), r + k * 2 * math.pi - 1e-9 * abs(k))
               for l, r in items for k in range(-2, 3)]
        cur, target = start, start + 2 * math.pi + 1e-9
        while cur < target:
            best = max((r for l, r in ext if l <= cur), default=None)
            if best is None or best <= cur:
                return False
            cur = best
        return True


def check_smooth_cover(system, budget=None, progress=None) -> Evidence:
    """contact.smooth_cover: certified for every direction of dphi, or refuted at a flat maximiser."""
    if len(system.steer_syms) != 1 or system.steering_space != "circle":
        return Evidence("interval", None, "smooth contact cover is implemented for one circular steering coordinate")
    if len(system.body_syms) != 2:
        return Evidence("interval", None, "smooth contact cover is implemented for dim B = 2")
    t0 = time.monotonic()
    flat = _flat_candidate(system)
    if flat is not None:
        refuted = _refute_flat(system, *flat)
        if refuted is not None:
            return refuted
        where = ", ".join(f"{x:.4f}" for x in flat[0])
        return Evidence("interval", None, f"the maximiser of |pi(., b)| is flat at the sample b = ({where}) (pi D_s^2 pi "
                        "~ 0 there), so no cover exists to certify, but the refutation was not certified")
    model = CoverModel(system)
    search = _CoverSearch(model)
    dims = [0] + model.relevant
    root_lo = [0.0] + ([0.0] * len(model.ys) if model.T is not None else [])
    root_hi = [float(TWO_PI_UP)] + ([float(TWO_PI_UP)] * len(model.ys) if model.T is not None else [])
    if model.relevant and model.T is None:
        root = _body_root(system)
        if root is None:
            return Evidence("interval", None, "B is not known to be bounded: declare [body] bounds")
        root_lo, root_hi = [0.0] + root[0], [float(TWO_PI_UP)] + root[1]
    elif not model.relevant:
        root_lo, root_hi = [0.0], [float(TWO_PI_UP)]

    def classify(lo, hi):
        if not model.relevant:
            lo = np.hstack([lo, np.zeros((len(lo), len(model.ys)))])
            hi = np.hstack([hi, np.zeros((len(hi), len(model.ys)))])
        return search.classify(lo, hi)

    try:
        tree, nodes = subdivide_batched(root_lo, root_hi, classify, dims, budget, progress)
    except BudgetExceeded as exc:
        return Evidence("interval", None, f"no cover certificate: {exc}",
                        detail={"cells_found": len(search.cells)})
    margin = min(search.gaps) if search.gaps else 0.0
    cert = {"anchors": model.anchors, "transform": model.T,
            "domain": {"lo": _frac_str(root_lo), "hi": _frac_str(root_hi)}, "tree": tree, "cells": search.cells}
    leaves = sum(isinstance(t, str) for t in tree)
    detail = {"cells": len(search.cells), "leaves": leaves, "boxes": nodes, "margin": round(float(margin), 6),
              "excluded": [], "seconds": round(time.monotonic() - t0, 3),
              "note": "certified for every direction of dphi, so no neighbourhood of E_phi is excluded"}
    return Evidence("interval", "PROVED", f"every maximiser of |pi(., b)| is a nondegenerate branch for every b in B "
                    f"outside E_phi ({len(search.cells)} cells; |pi| off the branches stays below "
                    f"{1 - margin:.3f} of the branch value)", certificate=cert, detail=detail)


# -- the flat-maximiser refutation ---------------------------------------------------------------


def _flat_candidate(system, samples: int = 64):
    """A sample b whose maximiser of |pi_log| is flat (pi D^2 pi / pi^2 ~ 0) at a hint, if any."""
    if not system.branches:
        return None
    pts = _interior_samples(system, samples)
    if pts is None or pts.shape[1] == 0:
        return None
    ns = system.numeric
    g = ns.g(pts)
    ok = np.all(np.isfinite(g), axis=0) & (np.sqrt(np.sum(g * g, axis=0)) > 1e-6)
    best = None
    for i in np.flatnonzero(ok):
        b = pts[:, i:i + 1]
        heads = [float(run(Program.from_sympy([z], system.body_syms), list(b))[0][0]) for z in system.branches]
        vals = [ns.pi_log_derivatives(np.array([[h]]), b, g[:, i:i + 1]) for h in heads]
        mags = [abs(float(v[0][0])) for v in vals]
        top = int(np.argmax(mags))
        others = sorted(mags)[-2] if len(mags) > 1 else 0.0
        s_star, value, _ = ns.contact_max(b, g=g[:, i:i + 1])
        if mags[top] < 0.999 * float(value[0]) or others > 0.8 * mags[top]:
            continue
        p, _, d2p = vals[top]
        curvature = float(p[0] * d2p[0] / max(p[0] ** 2, 1e-300))
        if abs(curvature) < 1e-9:
            gap = mags[top] - others
            if best is None or gap > best[0]:
                best = (gap, b[:, 0], top)
    return None if best is None else (best[1], best[2])


def _cover_rest(enclose, c_fn, s0, radius, level):
    """Absolute intervals covering the circle outside [s0 - radius, s0 + radius] with |pi| < |pi(s0)|."""
    two_pi = Fraction(2 * 314159266, 10 ** 8)  # a rational just above 2 pi
    start, end = s0 + radius, s0 - radius + two_pi
    pieces, stack = [], [(start, end)]
    while stack:
        lo, hi = stack.pop()
        if len(pieces) > 2000 or hi - lo < Fraction(1, 2 ** 16):
            return None
        plo, phi = enclose(c_fn, np.array([float(lo)]), np.array([float(hi)]))
        if phi[0] < level * (1 - SAFETY) and plo[0] > -level * (1 - SAFETY):
            pieces.append([str(lo), str(hi)])
        else:
            mid = (lo + hi) / 2
            stack += [(mid, hi), (lo, mid)]
    return pieces


def _kernel_accepts(system, evidence) -> bool:
    """Whether the trusted checker accepts the refutation (the engine keeps the first that it does)."""
    from pathlib import Path

    from certify.kernel import contact as kernel_contact
    from certify.kernel.spec import read_spec

    from flint import ctx

    from certify.kernel import PRECISION

    cert = {"verdict": "REFUTED", "obligation": "contact.smooth_cover", "evidence": evidence}
    try:
        with ctx.workprec(PRECISION):
            kernel_contact.check_smooth_cover(cert, read_spec(Path(system.spec_path).read_bytes()))
    except Exception:  # a rejection of any kind: try the next candidate
        return False
    return True


def _refute_flat(system, b_float, anchor):
    s, body = system.steer_syms[0], system.body_syms
    b = [dyadic(float(x), 2 ** 20) for x in b_float]
    subs = {sym: sympy.Rational(q.numerator, q.denominator) for sym, q in zip(body, b)}
    s0 = sympy.sympify(system.branches[anchor]).xreplace(subs)
    if not s0.is_Rational:
        return None
    s0 = Fraction(int(s0.p), int(s0.q))
    derivs = [list(system.c)]
    for _ in range(8):
        derivs.append([sympy.diff(cj, s) for cj in derivs[-1]])
    g_prog = Program.from_sympy(list(system.log_gradient), body)
    try:
        g = run_arb(g_prog, b)
    except ValueError:
        return None
    order = None
    for j in range(1, 9):
        vals = run_arb(Program.from_sympy(derivs[j], (s,) + body), [s0] + b)
        if any(sign_of(v) is None for v in vals):
            return None
        if any(sign_of(v) != 0 for v in vals):
            order = j
            break
    if order is None or order % 2 or order < 4:
        return None
    c0 = run_arb(Program.from_sympy(derivs[0], (s,) + body), [s0] + b)
    p0 = sum(gi * ci for gi, ci in zip(g, c0))
    if sign_of(p0) not in (1, -1):
        return None
    sign, level = sign_of(p0), abs(arb_float(p0))
    gf = np.array([arb_float(v) for v in g])
    c_fn = IntervalFunction(derivs[0], (s,) + body)
    dm_fn = IntervalFunction(derivs[order], (s,) + body)
    bl = np.array([float(x) for x in b])

    def enclose(fn, lo, hi):
        k = len(lo)
        los = np.column_stack([lo] + [np.full(k, v) for v in bl])
        his = np.column_stack([hi] + [np.full(k, v) for v in bl])
        clo, chi = fn(los, his)
        tlo, thi = np.zeros(k), np.zeros(k)
        for j, gj in enumerate(gf):
            plo, phi = A.mul((np.full(k, gj), np.full(k, gj)), (clo[:, j], chi[:, j]))
            tlo, thi = A.add((tlo, thi), (plo, phi))
        pad = 1e-9 * np.abs(gf).sum()
        return tlo - pad, thi + pad

    cert = None
    for radius in (Fraction(1, 4), Fraction(1, 8), Fraction(1, 16), Fraction(1, 32), Fraction(1, 64), Fraction(1, 128)):
        lo, hi = np.array([float(s0 - radius)]), np.array([float(s0 + radius)])
        dlo, dhi = enclose(dm_fn, lo, hi)
        plo, phi = enclose(c_fn, lo, hi)
        signed_dm_hi = dhi[0] if sign > 0 else -dlo[0]
        signed_p_lo = plo[0] if sign > 0 else -phi[0]
        if not (signed_dm_hi < 0 and signed_p_lo > -level * (1 - SAFETY)):
            continue
        pieces = _cover_rest(enclose, c_fn, s0, radius, level)
        if pieces is None:
            continue
        candidate = {"reason": "flat", "point": [str(q) for q in b], "anchor": anchor, "s0": None, "order": order,
                     "radius": str(radius), "pieces": pieces}
        if _kernel_accepts(system, candidate):
            cert = candidate
            break
    if cert is None:
        return None
    where = ", ".join(f"{float(q):.4f}" for q in b)
    witness = Witness((float(s0),) + tuple(float(q) for q in b), system.steer_coords + system.body_coords,
                      "flat_contact", {"order": order, "pi_log": arb_float(p0)})
    return Evidence("interval", "REFUTED", f"at b = ({where}) the only maximiser of |pi(., b)| is "
                    f"{system.steer_coords[0]} = {float(s0):.4f}, where D_s^2 pi = 0 (first nonzero derivative "
                    f"of order {order}): Smooth Contact Cover fails", certificate=cert, witness=witness,
                    detail={"order": order, "point": [float(q) for q in b], "s0": float(s0)})
