"""Isolating the zeros of the critical map N = k beta grad(gamma) - gamma grad(beta) in B.

The zeros of N in int B are the destination d and the critical points of
phi = gamma / (gamma^k + beta)^(1/k) (paper, section 3); N never forms gamma^k, so
this works for large k.  A zero is found in floats (Newton from the centres of boxes
that branch and bound could not exclude) and then certified by Krawczyk on a box X
about it: K(X) inside int X gives exactly one zero in X and every member of DN(X)
nonsingular.  Its Morse index is the inertia of a symmetric member of DN(X) (computed
in floats here, for the search; the kernel recomputes it exactly).  A zero that no box
certifies (a degenerate critical point, for instance) is remembered as a failed
candidate: the boxes near it are left undecided, so nothing is claimed there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np
import sympy

from certify.engines import small_linalg
from certify.engines.interval import arith as A
from certify.engines.interval.backend import IntervalFunction
from certify.engines.interval.bnb import STUCK, UNDECIDED
from certify.engines.interval.critical_map import critical_program
from certify.engines.interval.krawczyk import float_inverse, krawczyk, morse_index
from certify.expr.numeric import run as run_float
from certify.expr.program import Program

TWO_PI = 2 * math.pi
# radii tried for a Krawczyk box, as fractions of the domain's scale (largest first)
RADII = tuple(2.0 ** -k for k in range(5, 34))
# K(X) must lie in X shrunk about m by this factor: room for the kernel's enclosures
SHRINK = 0.75


@dataclass(frozen=True)
class IsolatedZero:
    """A certified zero of N: exactly one zero in [lo, hi], DN nonsingular on it."""

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    m: tuple[Fraction, ...]
    Y: tuple[tuple[Fraction, ...], ...]
    index: int
    is_destination: bool
    radius: float

    @property
    def centre(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self.m)


# a Newton limit with some entry e_j this small is taken for a zero of N on the boundary of B (a corner)
BOUNDARY_TOL = 1e-6

# a tag is given only when its sign holds with this relative margin: the kernel's own
# enclosures (exact rationals, arb at the transcendental functions, its own expression
# forms) may differ from these by rounding-level amounts, never more than this
TAG_MARGIN = 2.0 ** -20


def clearly_positive(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return A.positive((lo, hi)) & (lo > TAG_MARGIN * np.maximum(np.abs(lo), np.abs(hi)))


def clearly_negative(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return clearly_positive(-hi, -lo)


def clearly_nonzero(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return clearly_positive(lo, hi) | clearly_negative(lo, hi)


class CriticalMaps:
    """The expressions of one system compiled for intervals and floats.

    main: [e_1..e_M, N_1..N_n, gamma]; jet: [N_1..N_n, DN (row-major)].
    """

    def __init__(self, system):
        syms = tuple(system.body_syms)
        self.syms = syms
        self.n = len(syms)
        self.M = len(system.obstacles)
        # N and DN with shared prefix and suffix products of the entries (linear in M, critical_map.py)
        self.main = IntervalFunction((), syms, program=critical_program(system, "eNg"))
        self.jet = IntervalFunction((), syms, program=critical_program(system, "ND"))
        self._float_newton = self.jet.program
        self.k = int(system.k)
        # D_i gamma, D_i e_0, ..., D_i e_{M-1} for i = 0..n-1 (the leaf tags "p:i" and "m:i")
        self.slopes = IntervalFunction([sympy.diff(f, b) for b in syms for f in (system.gamma, *system.obstacles)], syms)
        self._float_obstacles = Program.from_sympy(list(system.obstacles) or [sympy.Integer(1)], syms)

    # floats (search only) -----------------------------------------------------
    def float_N_DN(self, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """N (c, n) and DN (c, n, n) at points P (c, n), in floats."""
        n = self.n
        with np.errstate(all="ignore"):
            out = np.stack(run_float(self._float_newton, list(P.T)), axis=1)
        return out[:, :n], out[:, n:].reshape(-1, n, n)

    def float_inside(self, P: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            e = np.stack(run_float(self._float_obstacles, list(P.T)), axis=1)
        return np.all(e > 0, axis=1)

    def newton(self, P: np.ndarray, iters: int = 40, approximate: bool = False):
        """Newton's method on N from the rows of P; returns the points and a mask of those
        that converged (last step tiny relative to the point).  approximate=True also
        returns the last step sizes: Newton converges only linearly to a degenerate zero,
        and such a point must still be recognised as a candidate."""
        P = np.array(P, dtype=float)
        ok = np.ones(P.shape[0], dtype=bool)
        step_norm = np.full(P.shape[0], np.inf)
        for _ in range(iters):
            if not np.any(ok):
                break
            Nv, J = self.float_N_DN(P[ok])
            good = np.all(np.isfinite(J), axis=(1, 2)) & np.all(np.isfinite(Nv), axis=1)
            step = np.zeros_like(Nv)
            if np.any(good):
                sol, solved = small_linalg.solve(J[good], Nv[good][..., None])  # not LAPACK: same bits on every machine
                step[good] = np.where(solved[:, None], sol[..., 0], 0.0)
                good[good] = solved
            idx = np.flatnonzero(ok)
            P[idx] -= step
            sn = np.max(np.abs(step), axis=1)
            step_norm[idx] = np.where(good, sn, np.inf)
            ok[idx[~good]] = False
            ok[idx[good & (sn <= 1e-15 * (1 + np.max(np.abs(P[idx]), axis=1)))]] = False
        conv = np.isfinite(step_norm) & (step_norm <= 1e-11 * (1 + np.max(np.abs(P), axis=1)))
        conv &= np.all(np.isfinite(P), axis=1)
        if approximate:
            return P, conv, step_norm
        return P, conv


def _box_about(m_lo: np.ndarray, m_hi: np.ndarray, r: float) -> tuple[np.ndarray, np.ndarray]:
    return A.down(m_lo - r), A.up(m_hi + r)


def _periodic_shifts(periodic: tuple[bool, ...]) -> list[np.ndarray]:
    """Translations by -2pi, 0, 2pi in the periodic coordinates (an over-approximation of
    2pi with a margin: boxes this close are treated as overlapping)."""
    shifts = [np.zeros(len(periodic))]
    for i, p in enumerate(periodic):
        if p:
            more = []
            for s in shifts:
                for k in (-1, 1):
                    t = s.copy()
                    t[i] = k * TWO_PI
                    more.append(t)
            shifts = shifts + more
    return shifts


class MorseSearch:
    """Stateful classifier for branch and bound on navigation.morse.

    Leaf tags, tried in this order: "o:j" (e_j < 0 on the box), "x:i" (the natural enclosure
    of N_i excludes 0), "g:q" (a sign of g . v, g = grad log(gamma^k / beta): its terms are
    ratios, never products of all M entries, so its enclosure stays tight where N's does
    not, in the interior as at the boundary), "x:i" by the mean-value form, "z:q" (the box
    lies inside the q-th certified zero box).  Boxes that stay undecided once they are small
    trigger a zero search (Newton, then Krawczyk) from their centres; Newton limits on the
    boundary of B (corners, where N vanishes too) are set aside as `corners`.
    """

    def __init__(self, maps: CriticalMaps, domain_lo, domain_hi, periodic: tuple[bool, ...],
                 canonical_lo, canonical_hi, destination: tuple[Fraction, ...], scale: float):
        self.maps = maps
        self.domain_lo = np.asarray(domain_lo, dtype=float)
        self.domain_hi = np.asarray(domain_hi, dtype=float)
        self.periodic = periodic
        self.can_lo = np.asarray(canonical_lo, dtype=float)
        self.can_hi = np.asarray(canonical_hi, dtype=float)
        self.destination = destination
        self.scale = scale
        self.zeros: list[IsolatedZero] = []
        self.failed: list[tuple[float, ...]] = []
        self.corners: list[tuple[float, ...]] = []  # zeros of N on the boundary of B (Newton's limits), set aside
        self._known_key: tuple[int, int, int] | None = None
        self._known_pts = np.zeros((0, maps.n))
        self.seam_conflicts: list[tuple[float, ...]] = []
        self._z_lo = np.zeros((0, maps.n))
        self._z_hi = np.zeros((0, maps.n))
        self._shifts = _periodic_shifts(periodic)
        self.thresholds = [scale * 2.0 ** -k for k in (6, 9, 12, 15)]
        self.stuck_width = scale * 2.0 ** -16
        self.stuck_reach = scale * 2.0 ** -7
        self.admit = None  # with [body] component: points (rows) -> mask of those in B's coarse leaves

    # certification of one zero -----------------------------------------------
    def certify(self, m: tuple[Fraction, ...] | np.ndarray, is_destination: bool) -> IsolatedZero | None:
        """Try Krawczyk boxes of decreasing radius about m; return the largest that works."""
        n = self.maps.n
        if is_destination:
            ml = np.array([float(A.rational(q)[0]) for q in m])
            mh = np.array([float(A.rational(q)[1]) for q in m])
            m_exact = tuple(Fraction(q) for q in m)
        else:
            ml = mh = np.asarray(m, dtype=float)
            m_exact = tuple(Fraction(float(v)) for v in ml)
        radii = np.array(RADII) * self.scale
        c = radii.size
        m_lo = np.repeat(ml[None, :], c, axis=0)
        m_hi = np.repeat(mh[None, :], c, axis=0)
        x_lo, x_hi = _box_about(m_lo, m_hi, radii[:, None])
        _, J = self.maps.float_N_DN(0.5 * (ml + mh)[None, :])
        Y1 = float_inverse(J)[0]
        if not np.all(np.isfinite(Y1)):
            return None
        Y = np.repeat(Y1[None], c, axis=0)
        fm_lo, fm_hi = self.maps.jet(m_lo[:1], m_hi[:1])
        fm = (np.repeat(fm_lo[:, :n], c, axis=0), np.repeat(fm_hi[:, :n], c, axis=0))
        jx_lo, jx_hi = self.maps.jet(x_lo, x_hi)
        jac = (jx_lo[:, n:].reshape(c, n, n), jx_hi[:, n:].reshape(c, n, n))
        kr = krawczyk(fm, jac, (m_lo, m_hi), (x_lo, x_hi), Y, shrink=SHRINK)
        e_lo, e_hi = self.maps.main(x_lo, x_hi)
        M = self.maps.M
        ok = kr.unique & np.all(clearly_positive(e_lo[:, :M], e_hi[:, :M]), axis=1)
        if not is_destination:
            ok &= clearly_positive(e_lo[:, M + n], e_hi[:, M + n])
        inside = np.all((x_lo > self.can_lo) & (x_hi < self.can_hi), axis=1)
        for k in np.flatnonzero(ok):
            if not inside[k]:
                continue
            if self._overlaps(x_lo[k], x_hi[k]):
                continue
            idx = int(morse_index(jac[0][k:k + 1], jac[1][k:k + 1])[0])
            if idx < 0:
                continue
            Yq = tuple(tuple(Fraction(float(v)) for v in row) for row in Y[k])
            return IsolatedZero(tuple(x_lo[k].tolist()), tuple(x_hi[k].tolist()), m_exact, Yq, idx, is_destination,
                        float(radii[k]))
        if np.any(ok & ~inside):
            self.seam_conflicts.append(tuple(float(v) for v in 0.5 * (ml + mh)))
        return None

    def _overlaps(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        if not self.zeros:
            return False
        for s in self._shifts:
            if np.any(np.all((self._z_lo + s <= hi) & (lo <= self._z_hi + s), axis=1)):
                return True
        return False

    def add(self, z: IsolatedZero) -> None:
        self.zeros.append(z)
        self._z_lo = np.vstack([self._z_lo, np.array(z.lo)[None]])
        self._z_hi = np.vstack([self._z_hi, np.array(z.hi)[None]])

    def _known(self, p: np.ndarray, tol: float) -> bool:
        key = (len(self.zeros), len(self.failed), len(self.corners))
        if self._known_key != key:  # the lists only grow: rebuild the array when one did
            pts = [z.centre for z in self.zeros] + list(self.failed) + list(self.corners)
            self._known_pts, self._known_key = np.asarray(pts, dtype=float).reshape(-1, self.maps.n), key
        if not self._known_pts.shape[0]:
            return False
        d = np.abs(self._known_pts - p[None, :])
        for i, per in enumerate(self.periodic):
            if per:
                d[:, i] = np.minimum(d[:, i] % TWO_PI, TWO_PI - d[:, i] % TWO_PI)
        return bool(np.any(np.max(d, axis=1) <= tol))

    def _canonical(self, p: np.ndarray) -> np.ndarray:
        q = p.copy()
        for i, per in enumerate(self.periodic):
            if per:
                q[i] = self.can_lo[i] + (q[i] - self.can_lo[i]) % TWO_PI
        return q

    def _at_corner(self, P: np.ndarray) -> np.ndarray:
        """Rows of P with some entry e_j <= BOUNDARY_TOL (floats)."""
        if not self.maps.M or not P.shape[0]:
            return np.zeros(P.shape[0], dtype=bool)
        with np.errstate(all="ignore"):
            e = np.stack(run_float(self.maps._float_obstacles, list(P.T)), axis=1)
        return np.min(e, axis=1) <= BOUNDARY_TOL

    def discover(self, starts: np.ndarray) -> None:
        """Newton from `starts`; certify every new zero found inside B.  A point where
        Newton crawls (a degenerate zero) and no Krawczyk box works is a failed candidate."""
        P, conv, step = self.maps.newton(starts, iters=60, approximate=True)
        near = np.isfinite(step) & (step <= 1e-5 * self.scale) & np.all(np.isfinite(P), axis=1)
        # where DN is numerically singular the solve fails (no step): at a corner of B that is a corner still
        keep = conv | near | (~np.isfinite(step) & np.all(np.isfinite(P), axis=1) & self._at_corner(P))
        P, conv = P[keep], conv[keep]
        if P.shape[0] == 0:
            return
        P = np.array([self._canonical(p) for p in P])
        inside = self.maps.float_inside(P)
        if self.admit is not None:
            inside &= self.admit(P)
        P, conv = P[inside], conv[inside]
        # N = k beta grad(gamma) - gamma grad(beta) vanishes wherever two entries do (beta and grad(beta) are 0 at a
        # corner of B): Newton crawls to such points, which are no zeros in int B; they are set aside, not kept as
        # failed candidates (whose neighbourhoods stay undecided), and the "g:q" leaves cover the corners
        corner = self._at_corner(P)
        for p in P[corner]:
            if not self._known(p, 1e-3 * self.scale):
                self.corners.append(tuple(p.tolist()))
        P, conv = P[~corner], conv[~corner]
        order = np.argsort(~conv, kind="stable")  # converged points first: they certify
        for p, exact in zip(P[order], conv[order]):
            tol = (1e-7 if exact else 1e-3) * self.scale
            if self._known(p, tol):
                continue
            if not np.all((p >= self.domain_lo) & (p <= self.domain_hi)):
                continue
            z = self.certify(p, is_destination=False)
            if z is None:
                self.failed.append(tuple(p.tolist()))
            else:
                self.add(z)

    # the classifier ---------------------------------------------------------------
    def classify(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        maps = self.maps
        M, n = maps.M, maps.n
        e_lo, e_hi = maps.main(lo, hi)
        b = lo.shape[0]
        tags = np.full(b, UNDECIDED, dtype=object)
        for j in reversed(range(M)):
            tags[clearly_negative(e_lo[:, j], e_hi[:, j])] = f"o:{j}"
        und = tags == UNDECIDED
        for i in reversed(range(n)):
            ex = clearly_nonzero(e_lo[:, M + i], e_hi[:, M + i]) & und
            tags[ex] = f"x:{i}"
        und = tags == UNDECIDED
        if np.any(und):
            tags[und] = slope_tags(maps, lo[und], hi[und], e_lo[und, :M], e_hi[und, :M], e_lo[und, M + n],
                                   e_hi[und, M + n], grid=True)
            und = tags == UNDECIDED
        if np.any(und):
            tags[und] = mean_value_tags(maps, lo[und], hi[und])
            und = tags == UNDECIDED
        if not np.any(und):
            return tags
        width = np.max(hi - lo, axis=1)
        trigger = np.zeros(b, dtype=bool)
        for t in self.thresholds:
            trigger |= (width <= t) & (width > t / 2)
        trigger &= und & ~self._inside_zero(lo, hi, tags)
        if np.any(trigger):
            self.discover(0.5 * (lo[trigger] + hi[trigger]))
        self._tag_zero_boxes(lo, hi, tags)
        if self.failed:
            und = tags == UNDECIDED
            near = self._near_failed(lo, hi) & und & (width <= self.stuck_width)
            tags[near] = STUCK
        return tags

    def _inside_zero(self, lo, hi, tags) -> np.ndarray:
        if not self.zeros:
            return np.zeros(lo.shape[0], dtype=bool)
        inside = np.all((lo[:, None, :] >= self._z_lo[None]) & (hi[:, None, :] <= self._z_hi[None]), axis=2)
        return np.any(inside, axis=1)

    def _tag_zero_boxes(self, lo, hi, tags) -> None:
        if not self.zeros:
            return
        und = tags == UNDECIDED
        inside = np.all((lo[:, None, :] >= self._z_lo[None]) & (hi[:, None, :] <= self._z_hi[None]), axis=2)
        for q in reversed(range(len(self.zeros))):
            tags[und & inside[:, q]] = f"z:{q}"

    def _near_failed(self, lo, hi) -> np.ndarray:
        f = np.asarray(self.failed)
        c = 0.5 * (lo + hi)
        d = np.abs(c[:, None, :] - f[None])
        for i, per in enumerate(self.periodic):
            if per:
                d[..., i] = np.minimum(d[..., i] % TWO_PI, TWO_PI - d[..., i] % TWO_PI)
        return np.any(np.max(d, axis=2) <= self.stuck_reach, axis=1)


MV_MARGIN = 0.25  # a mean-value tag needs its enclosure this many widths away from 0
MV_PREDICT = 1.5  # the form is tried where |N_i(m)| > MV_PREDICT sum_j |DN_ij(m)| (X_j - m_j) in floats


def mean_value_tags(maps: CriticalMaps, lo, hi) -> np.ndarray:
    """Tags "x:i" from the mean-value form N_i(m) + sum_j DN_ij(X) (X_j - m_j), m the box's exact midpoint (the
    kernel tries it when the natural enclosure of N_i does not exclude 0); UNDECIDED elsewhere."""
    tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
    m = 0.5 * (lo + hi)
    # the form can only exclude 0 where |N_i(m)| exceeds sum_j |DN_ij| (X_j - m_j): predicted in floats at m (a
    # filter, no claim), the interval jet is run on those boxes only
    Nm, Jm = maps.float_N_DN(m)
    with np.errstate(all="ignore"):
        spread = np.sum(np.abs(Jm) * (0.5 * (hi - lo))[:, None, :], axis=2)
        hopeful = np.any(np.abs(Nm) > MV_PREDICT * spread, axis=1) | ~np.all(np.isfinite(Nm) & np.isfinite(spread), axis=1)
    if np.any(hopeful):
        tags[hopeful] = _mean_value_tags(maps, lo[hopeful], hi[hopeful], m[hopeful])
    return tags


def _mean_value_tags(maps: CriticalMaps, lo, hi, m) -> np.ndarray:
    n = maps.n
    tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
    f_lo, f_hi = maps.jet(m, m)
    j_lo, j_hi = maps.jet(lo, hi)
    for i in reversed(range(n)):
        acc = (f_lo[:, i], f_hi[:, i])
        for j in range(n):
            acc = A.add(acc, A.mul((j_lo[:, n + i * n + j], j_hi[:, n + i * n + j]), (lo[:, j] - m[:, j], hi[:, j] - m[:, j])))
        # the kernel's own forms of N and DN enclose differently (not only by rounding): a margin of the width
        gap = MV_MARGIN * (acc[1] - acc[0])
        tags[clearly_nonzero(*acc) & ((acc[0] > gap) | (acc[1] < -gap))] = f"x:{i}"
    return tags


def _upper_ratio(a_lo, a_hi, b_lo, b_hi):
    with np.errstate(all="ignore"):
        return np.where(a_hi >= 0, A.up(a_hi / b_lo), A.up(a_hi / b_hi))


RADIUS = 2  # direction entries of the "g:q" tags (certify/kernel/slopes.py)


def _direction_code(v: np.ndarray) -> np.ndarray:
    """q = sum_i (v_i + RADIUS) (2 RADIUS + 1)^i for integer directions v (rows)."""
    base = 2 * RADIUS + 1
    return np.sum((v + RADIUS) * base ** np.arange(v.shape[1]), axis=1)


def _candidates(maps: CriticalMaps, lo, hi, may_vanish) -> list[np.ndarray]:
    """Integer directions to try per box: the rounded sums of the unit normals of the entries that may vanish
    (at the box centre), then the coordinate axes both ways."""
    M, n = maps.M, maps.n
    c = 0.5 * (lo + hi)
    d, _ = maps.slopes(c, c)
    normals = np.zeros_like(c)
    for j in range(M):
        grad = np.stack([d[:, i * (M + 1) + 1 + j] for i in range(n)], axis=1)
        size = np.linalg.norm(grad, axis=1, keepdims=True)
        with np.errstate(all="ignore"):
            normals += np.where(may_vanish[:, j:j + 1] & (size > 0), grad / size, 0.0)
    out = []
    top = np.max(np.abs(normals), axis=1, keepdims=True)
    for r in (RADIUS, 1):
        with np.errstate(all="ignore"):
            v = np.where(top > 0, np.rint(r * normals / top), 0.0)
        out.append(np.nan_to_num(v).astype(int))
    for i in range(n):
        for sgn in (1, -1):
            v = np.zeros((lo.shape[0], n), dtype=int)
            v[:, i] = sgn
            out.append(v)
    return out


def slope_tags(maps: CriticalMaps, lo, hi, e_lo, e_hi, g_lo, g_hi, grid: bool = False) -> np.ndarray:
    """Tags "g:q" (certify/kernel/slopes.py): gamma > 0, and g . v < 0 on the box's points inside B, each e_j that
    may vanish growing along v.  The candidates first (_candidates), then with grid=True, on the boxes they leave,
    every direction of the grid (a corner where three entries vanish needs one that neither gives).  UNDECIDED
    where no direction works (e_lo, e_hi: (b, M))."""
    M, n = maps.M, maps.n
    tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
    gpos = clearly_positive(g_lo, g_hi) & np.all(e_hi > TAG_MARGIN * np.maximum(np.abs(e_lo), np.abs(e_hi)), axis=1)
    if not np.any(gpos):
        return tags
    lo, hi = lo[gpos], hi[gpos]
    d_lo, d_hi = maps.slopes(lo, hi)
    e_l, e_h, gl, gh = e_lo[gpos], e_hi[gpos], g_lo[gpos], g_hi[gpos]
    pos = clearly_positive(e_l, e_h)
    found = np.full(lo.shape[0], UNDECIDED, dtype=object)

    def along(v, c):  # enclosure of sum_i v_i D_i (column c of each row)
        a_lo = np.zeros(lo.shape[0])
        a_hi = np.zeros(lo.shape[0])
        for i in range(n):
            col_lo, col_hi = d_lo[:, i * (M + 1) + c], d_hi[:, i * (M + 1) + c]
            a_lo = a_lo + np.where(v[:, i] > 0, v[:, i] * col_lo, v[:, i] * col_hi)
            a_hi = a_hi + np.where(v[:, i] > 0, v[:, i] * col_hi, v[:, i] * col_lo)
        return A.down(a_lo), A.up(a_hi)

    for v in _candidates(maps, lo, hi, ~pos):
        todo = (found == UNDECIDED) & np.any(v != 0, axis=1)
        if not np.any(todo):
            continue
        a_lo, a_hi = along(v, 0)
        total = _upper_ratio(maps.k * a_lo, maps.k * a_hi, gl, gh)
        scale = np.abs(total)
        for j in range(M):
            a_lo, a_hi = along(v, 1 + j)
            grow = clearly_positive(a_lo, a_hi)
            with np.errstate(all="ignore"):
                term = np.where(pos[:, j], _upper_ratio(-a_hi, -a_lo, e_l[:, j], e_h[:, j]),
                                np.where(grow, A.up(-a_lo / e_h[:, j]), np.inf))
            total = total + term
            scale = scale + np.abs(term)
        with np.errstate(all="ignore"):
            ok = todo & np.isfinite(total) & (total < -TAG_MARGIN * scale)
        codes = _direction_code(v)
        for q in np.flatnonzero(ok):
            found[q] = f"g:{int(codes[q])}"
    rest = np.flatnonzero(found == UNDECIDED) if grid else np.zeros(0, dtype=int)
    if rest.size:
        codes = _grid_directions(maps, d_lo[rest], d_hi[rest], e_l[rest], e_h[rest], gl[rest], gh[rest], pos[rest])
        for q, code in zip(rest.tolist(), codes.tolist()):
            if code >= 0:
                found[q] = f"g:{code}"
    tags[gpos] = found
    return tags


def _grid(n: int) -> np.ndarray:
    """Every integer direction in {-RADIUS..RADIUS}^n but 0 (rows), the shortest (sum of |v_i|) first."""
    axes = np.arange(-RADIUS, RADIUS + 1)
    V = np.stack(np.meshgrid(*([axes] * n), indexing="ij"), axis=-1).reshape(-1, n)
    V = V[np.any(V != 0, axis=1)]
    return V[np.argsort(np.sum(np.abs(V), axis=1), kind="stable")]


_GRIDS: dict[int, np.ndarray] = {}
GRID_ROWS = 256  # boxes per chunk of the exhaustive direction search (memory: rows x (2 RADIUS + 1)^n floats)


def _grid_directions(maps: CriticalMaps, d_lo, d_hi, e_l, e_h, gl, gh, pos) -> np.ndarray:
    """The code of the first grid direction v for which the "g:q" test holds on each box (-1 where none does): the
    same test as slope_tags, over all (2 RADIUS + 1)^n - 1 directions at once (a box left by the candidates)."""
    M, n = maps.M, maps.n
    V = _GRIDS.setdefault(n, _grid(n))
    Vp, Vn = np.maximum(V, 0).T.astype(float), np.minimum(V, 0).T.astype(float)
    codes = _direction_code(V)
    out = np.full(d_lo.shape[0], -1, dtype=int)
    for s in range(0, d_lo.shape[0], GRID_ROWS):
        rows = slice(s, s + GRID_ROWS)

        def along(c, rows=rows):  # enclosures of sum_i v_i D_i (column c), (b, K)
            cl = d_lo[rows][:, [i * (M + 1) + c for i in range(n)]]
            ch = d_hi[rows][:, [i * (M + 1) + c for i in range(n)]]
            with np.errstate(all="ignore"):
                a_lo, a_hi = cl @ Vp + ch @ Vn, ch @ Vp + cl @ Vn
            bad = ~(np.isfinite(a_lo) & np.isfinite(a_hi))
            return A.down(np.where(bad, -np.inf, a_lo)), A.up(np.where(bad, np.inf, a_hi))

        a_lo, a_hi = along(0)
        g_lo, g_hi = gl[rows][:, None], gh[rows][:, None]
        total = _upper_ratio(maps.k * a_lo, maps.k * a_hi, g_lo, g_hi)
        scale = np.abs(total)
        for j in range(M):
            a_lo, a_hi = along(1 + j)
            el, eh = e_l[rows, j][:, None], e_h[rows, j][:, None]
            with np.errstate(all="ignore"):
                term = np.where(pos[rows, j][:, None], _upper_ratio(-a_hi, -a_lo, el, eh),
                                np.where(clearly_positive(a_lo, a_hi), A.up(-a_lo / eh), np.inf))
            total = total + term
            scale = scale + np.abs(term)
        with np.errstate(all="ignore"):
            ok = np.isfinite(total) & (total < -TAG_MARGIN * scale)
        first = np.argmax(ok, axis=1)
        out[rows] = np.where(np.any(ok, axis=1), codes[first], -1)
    return out


def float_zeros(maps: CriticalMaps, lo, hi, periodic, per_axis: int | None = None) -> list[tuple[float, ...]]:
    """Zeros of N inside B found by Newton from a grid (floats, for planning only)."""
    n = maps.n
    per_axis = per_axis or max(4, int(round(4096 ** (1.0 / n))))
    axes = [np.linspace(a, b, per_axis + 2)[1:-1] for a, b in zip(lo, hi)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, n)
    P, conv = maps.newton(grid)
    P = P[conv]
    P = P[maps.float_inside(P)] if P.size else P
    out: list[np.ndarray] = []
    for p in P:
        q = p.copy()
        for i, per in enumerate(periodic):
            if per:
                q[i] = q[i] % TWO_PI
        if all(np.max(_circ(q - r, periodic)) > 1e-6 for r in out):
            out.append(q)
    return [tuple(p.tolist()) for p in out]


def _circ(d: np.ndarray, periodic) -> np.ndarray:
    d = np.abs(d)
    for i, per in enumerate(periodic):
        if per:
            d[i] = min(d[i] % TWO_PI, TWO_PI - d[i] % TWO_PI)
    return d


def boundary_classifier(maps: CriticalMaps):
    """Leaf tags of navigation.boundary: "o:j" (e_j < 0), "n" (every e_j > 0 and
    gamma >= 0: inside int B), "b:i" (gamma > 0 and N_i excludes 0)."""
    M, n = maps.M, maps.n

    def classify(lo, hi):
        e_lo, e_hi = maps.main(lo, hi)
        tags = np.full(lo.shape[0], UNDECIDED, dtype=object)
        g = (e_lo[:, M + n], e_hi[:, M + n])
        for i in reversed(range(n)):
            tags[clearly_positive(*g) & clearly_nonzero(e_lo[:, M + i], e_hi[:, M + i])] = f"b:{i}"
        interior = A.nonnegative(g)
        for j in range(M):
            interior &= clearly_positive(e_lo[:, j], e_hi[:, j])
        tags[interior] = "n"
        und = tags == UNDECIDED
        if np.any(und):
            tags[und] = slope_tags(maps, lo[und], hi[und], e_lo[und, :M], e_hi[und, :M], *(v[und] for v in g))
        for j in reversed(range(M)):
            tags[clearly_negative(e_lo[:, j], e_hi[:, j])] = f"o:{j}"
        return tags

    return classify
