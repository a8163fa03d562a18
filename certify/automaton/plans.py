"""The paper's three low-level plans (4.1) on a System, vectorised in floats for simulation.

Notation as in the paper: q = (s, b) in Q = S x B, phi the navigation function,
pi(s, b) = dphi(b) c(s, b) (10), C_phi(b) = argmax over s of |pi(s, b)| (11).

- DRIVE (4.1.3): delta(u) = v = -drive_gain p / (1 + |p|), realised by the spec's
  `[plans.drive]` inputs u0(v), u1(v); p = pi_log = g . c ("log", a positive multiple of
  pi) or p = pi = dphi . c ("phi").  Then s' = u1(v), b' = c(s, b) delta(u0(v), u1(v)).
- STEER (4.1.2): u0 = 0, so b' = 0 (Decoupled Inputs), and s' = -steer_gain sin(s - z) / 2
  towards a branch z = z_mu(b) of C_phi(b).
- DONE (4.1.1): u0 = 0 and s' = -nest_gain sin(s - n) / 2.

With m steering coordinates the plans act coordinate by coordinate (s_i' = u1_i, the DRIVE
input u1_i(v) of `[plans.drive] u1`, STEER and DONE s_i' = -gain sin(s_i - z_i) / 2 saturated to
the i-th interval of U1), and the branches z(b) are points of S.
With b fixed, STEER and DONE are the scalar flow w' = sat(-(gain / 2) sin w), w = s - target,
the input saturated to U1 as the automaton applies it; its exact solution (`rotate`) is
tan(w(t) / 2) = tan(w(0) / 2) exp(-gain t / 2) off the saturated band and a fall at the
capped rate in it; the simulator uses it instead of a numerical integrator.  Alignment ratios |pi(s, b)| / max_s |pi(., b)|
are invariant under positive rescaling of pi, so they are computed from pi_log.
Floats prove nothing: this module serves simulation only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy

from certify.expr.numeric import Compiled
from certify.expr.program import Program

TWO_PI = 2.0 * np.pi
# Newton steps from a grid point at most one grid spacing from a maximiser: quadratic
# convergence makes four enough for the value to round-off.
NEWTON_STEPS = 4


@dataclass(frozen=True)
class BodyValues:
    """Values at body points b (arrays of shape (N,) or (n, N)).

    inside: every obstacle entry e_j(b) > 0; g = grad log(gamma^k / beta);
    log_phi = log phi(b) in the log form; one_minus_F = 1 - phi^k.
    """

    e: np.ndarray
    inside: np.ndarray
    g: np.ndarray
    log_phi: np.ndarray
    one_minus_F: np.ndarray


@dataclass(frozen=True)
class Branches:
    """Candidate branches z_i(b) of C_phi(b) with |pi_log(z_i(b), b)|: arrays (K, N).

    `peak` is max over s of |pi_log(s, b)| as far as it is known (at least the best
    branch value); missing candidates have value -inf.
    """

    z: np.ndarray
    value: np.ndarray
    peak: np.ndarray


def wrap_angle(w: np.ndarray) -> np.ndarray:
    """The representative of w modulo 2 pi in [-pi, pi)."""
    return np.mod(np.asarray(w, dtype=float) + np.pi, TWO_PI) - np.pi


def _band(w0, gain: float, u1):
    """(cap, e): the automaton saturates s' to U1 = [lo, hi], so |w'| <= cap (lo caps w > 0, where the plan asks
    s' < 0; hi caps w < 0), and the saturated band of |w| is (e, pi - e), e = arcsin(min(2 cap / gain, 1)).
    lo and hi may be arrays that broadcast against w0 (one interval per steering coordinate)."""
    w0 = np.asarray(w0, dtype=float)
    if u1 is None:
        cap = np.full(w0.shape, np.inf)
    else:
        cap = np.where(w0 > 0, -np.asarray(u1[0], dtype=float), np.asarray(u1[1], dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        e = np.arcsin(np.clip(np.where(cap > 0, 2.0 * cap / gain, 0.0), 0.0, 1.0))
    return cap, e


def _potential(a, gain: float, cap, e):
    """T(a) = integral da / speed(a) for speed(a) = min((gain / 2) sin a, cap), |w| = a in (0, pi); T(0) = -inf.

    Below the band the flow is the plan's own (tan(a/2) scales by exp(-gain t / 2)); in it, a falls at the rate
    cap; above it, the plan's own flow again."""
    with np.errstate(divide="ignore", invalid="ignore"):
        low = (2.0 / gain) * np.log(np.tan(np.minimum(a, e) / 2.0))
        band = np.where(cap > 0, (np.clip(a, e, np.pi - e) - e) / np.where(cap > 0, cap, 1.0), np.inf)
        band = np.where(np.isinf(cap), 0.0, band)
        high = (2.0 / gain) * (np.log(np.tan(np.maximum(a, np.pi - e) / 2.0)) - np.log(np.tan((np.pi - e) / 2.0)))
    return low + band + high


def rotate(w0: np.ndarray, gain: float, t: np.ndarray, u1=None) -> np.ndarray:
    """Exact flow of w' = sat(-(gain / 2) sin w) for time t, |w0| <= pi, saturated to U1 = u1 (None: not at all).

    Without saturation tan(w(t) / 2) = tan(w0 / 2) exp(-gain t / 2).  With it, |w| follows the inverse of the
    potential T: T(|w(t)|) = T(|w0|) - t.  A cap <= 0 (U1 does not let s' point at the target) leaves w where
    it is: that plan cannot decrease DIST, as plan.steer/done.decrease then refute."""
    w0, t = np.asarray(w0, dtype=float), np.asarray(t, dtype=float)
    if u1 is None:
        with np.errstate(over="ignore"):
            return 2.0 * np.arctan(np.tan(w0 / 2.0) * np.exp(-gain * t / 2.0))
    cap, e = _band(w0, gain, u1)
    a0 = np.abs(w0)
    goal = _potential(a0, gain, cap, e) - t
    t_low = _potential(e, gain, cap, e)
    t_high = _potential(np.pi - e, gain, cap, e)
    with np.errstate(over="ignore", invalid="ignore"):
        below = 2.0 * np.arctan(np.exp(gain * goal / 2.0))
        inside = e + (goal - t_low) * np.where(np.isfinite(cap), cap, 0.0)
        above = 2.0 * np.arctan(np.tan((np.pi - e) / 2.0) * np.exp(gain * (goal - t_high) / 2.0))
    a = np.where(goal <= t_low, below, np.where(goal <= t_high, inside, above))
    a = np.where(cap > 0, np.minimum(a, a0), a0)
    return np.sign(w0) * a


def rotation_time(w0: np.ndarray, w1: np.ndarray, gain: float, u1=None) -> np.ndarray:
    """Time the flow of `rotate` takes from w0 to w1 (w1 between 0 and w0).

    Without saturation t = (2 / gain) log(tan(|w0| / 2) / tan(|w1| / 2)); with it, T(|w0|) - T(|w1|).  +inf when
    w1 = 0 and w0 != 0 (the target is approached, never reached) or when U1 stops the plan; 0 when |w1| >= |w0|.
    """
    a0 = np.abs(np.asarray(w0, dtype=float))
    a1 = np.abs(np.asarray(w1, dtype=float))
    cap, e = _band(w0, gain, u1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _potential(a0, gain, cap, e) - _potential(a1, gain, cap, e)
    t = np.where(cap > 0, t, np.inf)
    return np.where(a1 >= a0, 0.0, np.where(a1 == 0.0, np.inf, t))


def nest_angle(nest_tol: float) -> float:
    """The |w| at which DIST(w) = sin(w / 2)^2 equals nest_tol (nest_tol < 1)."""
    return 2.0 * float(np.arcsin(np.sqrt(min(nest_tol, 1.0))))


def steering_inputs(system) -> tuple:
    """The symbols of the steering inputs in delta: (u1,) for one steering coordinate, else one per coordinate."""
    many = getattr(system, "u1_syms", None)
    return tuple(many) if many else (system.u1,)


def steering_input_box(system) -> tuple[tuple[float, float], ...]:
    """U1 as one (lo, hi) per steering coordinate (System.U1_box; a System without it has one, U1)."""
    box = getattr(system, "U1_box", ()) or (system.U1,)
    return tuple((float(lo), float(hi)) for lo, hi in box)


def drive_u1_expressions(system) -> tuple:
    """`[plans.drive] u1`: one expression u1_i(v) per steering coordinate."""
    return tuple(getattr(system.plans, "drive_u1s", ()) or (system.plans.drive_u1,))


def branch_hints(system) -> tuple | None:
    """`[contact] branches` as one tuple z_i(b) in S per branch (None: no hints)."""
    vectors = getattr(system, "branch_vectors", None)
    if vectors is not None:
        return tuple(tuple(z) for z in vectors)
    return None if system.branches is None else tuple((z,) for z in system.branches)


@dataclass(frozen=True, eq=False)
class Plans:
    """The compiled float functions of the three plans for one System (m steering coordinates).

    Steering values are arrays of shape (N,) when m = 1 (as in the paper) or (m, N); the
    branches z_i(b) have shape (K, N) when m = 1, else (K, m, N).
    """

    system: object
    n: int
    k: int
    periodic_s: bool
    s_range: tuple[float, float]
    drive_gain: float
    steer_gain: float
    nest_gain: float
    projection: str
    nest: float | np.ndarray  # a float when m = 1, else an array of shape (m, 1)
    u1: tuple  # U1: the automaton saturates STEER's and DONE's s' to it; (lo, hi), with arrays (m, 1) when m > 1
    body_program: Compiled
    c_program: Compiled
    c_derivatives: Compiled
    drive_inputs: Compiled
    delta_program: Compiled
    branch_program: Compiled | None
    grid: int
    m: int = 1
    s_ranges: tuple = ()

    @classmethod
    def from_system(cls, system, grid: int = 64) -> Plans:
        """Compile the plans; `grid` steering samples (per coordinate when m = 1) seed the search for branches."""
        steer = tuple(system.steer_syms)
        m = len(steer)
        body_exprs = [*system.obstacles, *[d for row in system.grad_obstacles for d in row], system.gamma,
                      *system.grad_gamma]
        body_inputs = system.body_syms + system.steer_syms
        q_inputs = system.steer_syms + system.body_syms
        # first derivatives dc_i/ds_a (a-major), then the second d2c_i/ds_a ds_b; for m = 1: dc/ds, d2c/ds2
        dc = [sympy.diff(ci, sa) for sa in steer for ci in system.c]
        dc += [sympy.diff(ci, sa, sb) for sa in steer for sb in steer for ci in system.c]
        branch = None
        hints = branch_hints(system)
        if hints is not None:
            branch = Compiled(Program.from_sympy([e for z in hints for e in z], system.body_syms))
        periodic = system.steering_space != "interval"
        ranges = tuple((0.0, TWO_PI) if periodic else (float(lo), float(hi)) for lo, hi in system.steer_box)
        boxes = steering_input_box(system)
        if len(boxes) != m:
            raise ValueError(f"{system.name}: [inputs] u1 has {len(boxes)} intervals for {m} steering coordinates")
        if m == 1:
            nest, u1 = float(system.nest[0]), boxes[0]
        else:
            nest = np.array([[float(q)] for q in system.nest])
            u1 = (np.array([[lo] for lo, _ in boxes]), np.array([[hi] for _, hi in boxes]))
        inputs = steering_inputs(system)
        return cls(
            system=system, n=len(system.body_syms), k=system.k, periodic_s=periodic, s_range=ranges[0],
            drive_gain=float(system.plans.drive_gain), steer_gain=float(system.plans.steer_gain),
            nest_gain=float(system.plans.nest_gain), projection=system.plans.projection, nest=nest, u1=u1,
            body_program=Compiled(Program.from_sympy(body_exprs, body_inputs)),
            c_program=Compiled(Program.from_sympy(list(system.c), q_inputs)),
            c_derivatives=Compiled(Program.from_sympy(dc, q_inputs)),
            drive_inputs=Compiled(Program.from_sympy([system.plans.drive_u0, *drive_u1_expressions(system)],
                                                     (system.v,))),
            delta_program=Compiled(Program.from_sympy([system.delta], (system.u0, *inputs))),
            branch_program=branch, grid=grid, m=m, s_ranges=ranges,
        )

    def steering(self, S) -> np.ndarray:
        """Steering values as an array of shape (m, N)."""
        S = np.asarray(S, dtype=float)
        return S.reshape(self.m, -1) if S.ndim < 2 else S

    # body -------------------------------------------------------------------------
    def body(self, B: np.ndarray) -> BodyValues:
        """e, g and log phi at body points B of shape (n, N), in the log form of NUMERICS.md."""
        B = np.asarray(B, dtype=float)
        N = B.shape[1]
        out = self.body_program(*B, np.zeros(N))
        m, n = len(self.system.obstacles), self.n
        e = out[:m]
        de = out[m:m + m * n].reshape(m, n, N)
        gamma = out[m + m * n]
        dgamma = out[m + m * n + 1:]
        inside = np.all(e > 0, axis=0)
        with np.errstate(all="ignore"):
            safe_e = np.where(e > 0, e, 1.0)
            log_beta = np.sum(np.log(safe_e), axis=0)
            log_gamma = np.log(np.maximum(gamma, 0.0))
            lse = np.logaddexp(self.k * log_gamma, log_beta)
            log_phi = np.where(inside, log_gamma - lse / self.k, np.nan)
            one_minus_F = np.where(inside, np.exp(log_beta - lse), np.nan)
            g = self.k * dgamma / gamma - np.sum(de / safe_e[:, None, :], axis=0)
        g = np.where(inside[None, :], g, np.nan)
        return BodyValues(e=e, inside=inside, g=g, log_phi=log_phi, one_minus_F=one_minus_F)

    # contact ----------------------------------------------------------------------
    def c(self, S: np.ndarray, B: np.ndarray) -> np.ndarray:
        return self.c_program(*self.steering(S), *np.asarray(B, dtype=float))

    def contact(self, S: np.ndarray, B: np.ndarray, g: np.ndarray) -> np.ndarray:
        """pi_log(s, b) = g(b) . c(s, b); S of shape (N,) (m = 1) or (m, N), B and g of shape (n, N)."""
        return np.sum(g * self.c(S, B), axis=0)

    def contact_grid(self, S: np.ndarray, B: np.ndarray, g: np.ndarray) -> np.ndarray:
        """pi_log at many steering values per body point: S of shape (N, G) (m = 1) or (m, N, G) -> (N, G)."""
        S = np.asarray(S, dtype=float)
        N, G = S.shape[-2:]
        Bg = np.repeat(B, G, axis=1)
        gg = np.repeat(g, G, axis=1)
        return self.contact(S.reshape(self.m, -1), Bg, gg).reshape(N, G)

    def branches(self, B: np.ndarray, g: np.ndarray) -> Branches:
        """The branches z_i(b): the spec's `[contact] branches`, else numeric maximisers of |pi_log(., b)|."""
        if self.branch_program is not None:
            z = np.atleast_2d(self.branch_program(*B))
            if self.m > 1:
                z = z.reshape(-1, self.m, z.shape[-1])
            if self.periodic_s:
                z = np.mod(z, TWO_PI)
            # one evaluation for all K branches (the same float operations as K separate ones)
            K, N = z.shape[0], B.shape[1]
            flat = np.moveaxis(z, 0, -2).reshape(self.m, K * N) if self.m > 1 else z.reshape(1, K * N)
            value = np.abs(self.contact(flat, np.tile(B, (1, K)), np.tile(g, (1, K)))).reshape(K, N)
            value = np.where(np.isfinite(value), value, -np.inf)
            return Branches(z=z, value=value, peak=np.max(value, axis=0))
        if self.m > 1:
            return self._numeric_branches_vector(B, g)
        return self._numeric_branches(B, g)

    def peak(self, B: np.ndarray, g: np.ndarray) -> np.ndarray:
        """max over s of |pi_log(s, b)| (the hints' best value, else the refined best grid point)."""
        if self.branch_program is not None or self.m > 1:
            return self.branches(B, g).peak
        return self._numeric_branches(B, g, keep=1).peak

    def _numeric_branches(self, B, g, keep: int = 4) -> Branches:
        """Local maximisers of |pi_log(., b)| on a grid, refined by Newton steps on D_s pi_log = 0."""
        N = B.shape[1]
        lo, hi = self.s_range
        G = self.grid
        ss = np.linspace(lo, hi, G, endpoint=not self.periodic_s)
        vals = np.abs(self.contact_grid(np.broadcast_to(ss, (N, G)), B, g))
        if self.periodic_s:
            left, right = np.roll(vals, 1, axis=1), np.roll(vals, -1, axis=1)
        else:
            pad = np.full((N, 1), -np.inf)
            left = np.concatenate([pad, vals[:, :-1]], axis=1)
            right = np.concatenate([vals[:, 1:], pad], axis=1)
        local = (vals >= left) & (vals > right) & (vals > 0)
        score = np.where(local, vals, -np.inf)
        keep = min(keep, G)
        if keep == 1:
            order = np.argmax(score, axis=1)[:, None]
        else:
            order = np.argsort(-score, axis=1, kind="stable")[:, :keep]
        grid_z = ss[order].T  # (keep, N)
        start = np.take_along_axis(score, order, axis=1).T
        # all candidates in one flat batch: (keep * N,)
        Bk = np.tile(B, (1, keep))
        gk = np.tile(g, (1, keep))
        z = grid_z.reshape(-1).copy()
        step_cap = ss[1] - ss[0]
        n = self.n
        for _ in range(NEWTON_STEPS):
            d = self.c_derivatives(z, *Bk)
            dpi = np.sum(gk * d[:n], axis=0)
            d2pi = np.sum(gk * d[n:], axis=0)
            with np.errstate(all="ignore"):
                step = np.where(np.abs(d2pi) > 0, dpi / d2pi, 0.0)
            z = z - np.clip(np.nan_to_num(step), -step_cap, step_cap)
            if not self.periodic_s:
                z = np.clip(z, lo, hi)
        value = np.abs(self.contact(z, Bk, gk)).reshape(keep, N)
        z = z.reshape(keep, N)
        # a refinement that lost ground keeps the grid point: the grid value is a true |pi_log|
        worse = ~(value >= start)
        z = np.where(worse, grid_z, z)
        value = np.where(worse, start, value)
        if self.periodic_s:
            z = np.mod(z, TWO_PI)
        value = np.where(np.isfinite(value), value, -np.inf)
        peak = np.maximum(np.max(value, axis=0), np.max(vals, axis=1))
        return Branches(z=z, value=value, peak=peak)

    def _numeric_branches_vector(self, B, g, keep: int = 4) -> Branches:
        """m >= 2: local maximisers of |pi_log(., b)| on a product grid of S, refined by Newton steps on
        grad_s pi_log = 0 with the m x m Hessian (steps capped at one grid spacing per coordinate)."""
        m, n, N = self.m, self.n, B.shape[1]
        G = max(6, int(round(self.grid ** (2.0 / (m + 1)))))  # 16 per coordinate at m = 2 for grid = 64
        axes = [np.linspace(lo, hi, G, endpoint=not self.periodic_s) for lo, hi in self.s_ranges]
        mesh = np.stack([a.reshape(-1) for a in np.meshgrid(*axes, indexing="ij")])  # (m, G^m)
        P = mesh.shape[1]
        vals = np.abs(self.contact_grid(np.broadcast_to(mesh[:, None, :], (m, N, P)), B, g))
        vals = np.where(np.isfinite(vals), vals, -np.inf)
        keep = min(keep, P)
        order = np.argsort(-vals, axis=1, kind="stable")[:, :keep]           # (N, keep): the best grid points
        start = np.take_along_axis(vals, order, axis=1).T                     # (keep, N)
        grid_z = np.stack([mesh[a][order].T for a in range(m)], axis=1)      # (keep, m, N)
        Bk, gk = np.tile(B, (1, keep)), np.tile(g, (1, keep))
        z = np.transpose(grid_z, (1, 0, 2)).reshape(m, -1).copy()             # (m, keep * N)
        caps = np.array([[(hi - lo) / G] for lo, hi in self.s_ranges])
        for _ in range(NEWTON_STEPS):
            d = self.c_derivatives(*z, *Bk)
            grad = np.stack([np.sum(gk * d[a * n:(a + 1) * n], axis=0) for a in range(m)])  # (m, M)
            off = m * n
            H = np.stack([np.stack([np.sum(gk * d[off + (a * m + b) * n: off + (a * m + b + 1) * n], axis=0)
                                    for b in range(m)]) for a in range(m)])              # (m, m, M)
            Ht = np.moveaxis(H, -1, 0)
            ok = np.all(np.isfinite(Ht), axis=(1, 2)) & (np.abs(np.linalg.det(np.nan_to_num(Ht))) > 1e-300)
            step = np.zeros_like(z)
            if np.any(ok):
                step[:, ok] = np.linalg.solve(Ht[ok], grad[:, ok].T[..., None])[..., 0].T
            z = z - np.clip(np.nan_to_num(step), -caps, caps)
            if not self.periodic_s:
                z = np.clip(z, [[lo] for lo, _ in self.s_ranges], [[hi] for _, hi in self.s_ranges])
        value = np.abs(self.contact(z, Bk, gk)).reshape(keep, N)
        z = np.transpose(z.reshape(m, keep, N), (1, 0, 2))
        worse = ~(value >= start)
        z = np.where(worse[:, None, :], grid_z, z)
        value = np.where(worse, start, value)
        if self.periodic_s:
            z = np.mod(z, TWO_PI)
        value = np.where(np.isfinite(value), value, -np.inf)
        return Branches(z=z, value=value, peak=np.maximum(np.max(value, axis=0), np.max(vals, axis=1)))

    @staticmethod
    def alignment(pi: np.ndarray, peak: np.ndarray) -> np.ndarray:
        """|pi(s, b)| / max_s |pi(., b)|, and 0 where there is no contact information (peak 0)."""
        with np.errstate(all="ignore"):
            r = np.abs(pi) / peak
        return np.where((peak > 0) & np.isfinite(r), np.minimum(r, 1.0), 0.0)

    # DRIVE ------------------------------------------------------------------------
    def drive_field(self, Y: np.ndarray):
        """The DRIVE vector field at Y = (s, b) of shape (m + n, N).

        Returns (dY, body values at b, pi_log at (s, b)); dY is NaN where b is not in
        the interior of B, so an integrator rejects a step whose stages leave it.
        """
        S, B = Y[:self.m], Y[self.m:]
        body = self.body(B)
        c = self.c(S, B)
        pi_log = np.sum(body.g * c, axis=0)
        if self.projection == "log":
            p = pi_log
        else:
            # grad phi = phi (1 - phi^k) / k * g (NUMERICS.md), so pi = that scale times pi_log
            p = np.exp(body.log_phi) * body.one_minus_F / self.k * pi_log
        v = -self.drive_gain * p / (1.0 + np.abs(p))
        u = [np.broadcast_to(ui, v.shape) for ui in self.drive_inputs(v)]
        d = self.delta_program(*u)[0]
        dY = np.empty_like(Y)
        dY[:self.m] = u[1:]
        dY[self.m:] = c * d
        dY[:, ~body.inside] = np.nan
        return dY, body, pi_log

    def steering_moves_body(self, samples: int = 33) -> float:
        """max |delta(0, u1)| over a grid of U1 (per coordinate, their corners and axes when m > 1): nonzero
        means STEER/DONE would move b."""
        boxes = steering_input_box(self.system)
        lines = [np.linspace(lo, hi, samples if self.m == 1 else 9) for lo, hi in boxes]
        U = np.stack([a.reshape(-1) for a in np.meshgrid(*lines, indexing="ij")])
        with np.errstate(all="ignore"):
            d = np.broadcast_to(self.delta_program(np.zeros(U.shape[1]), *U)[0], U.shape[1:])
        d = np.where(np.isfinite(d), np.abs(d), np.inf)
        return float(np.max(d))
