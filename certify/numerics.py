"""Float evaluation of the System in log form: finite for large k everywhere inside B.

Robust formulas (OBLIGATIONS.md):  with psi = log(gamma^k / beta) = k log gamma - sum log e_j,
    log phi   = log gamma - logaddexp(k log gamma, log beta) / k
    1 - phi^k = exp(log beta - logaddexp(k log gamma, log beta))
    grad phi  = phi (1 - phi^k) / k * g,   g = grad psi
    pi_log    = g . c   (a positive multiple of pi = dphi c; same contact set)
psi has the same critical points and minima as phi and never saturates, so local search
runs on psi.  Floats prove nothing: this module serves sampling and simulation only.
Arrays: body points B have shape (n, N), steering points S shape (m, N).
"""

from __future__ import annotations

import numpy as np
import sympy

from certify.expr.numeric import Compiled
from certify.expr.program import Program


class NumericSystem:
    def __init__(self, system):
        self.system = system
        n, m = len(system.body_syms), len(system.obstacles)
        self.n, self.m = n, m
        body_exprs = [*system.obstacles, *[d for row in system.grad_obstacles for d in row], system.gamma,
                      *system.grad_gamma]
        self._body = Compiled(Program.from_sympy(body_exprs, system.body_syms + system.steer_syms))
        s = system.steer_syms
        c = list(system.c)
        dc = [sympy.diff(ci, s[0]) for ci in c] if len(s) == 1 else []
        d2c = [sympy.diff(ci, s[0], 2) for ci in c] if len(s) == 1 else []
        self._c = Compiled(Program.from_sympy(c + dc + d2c, system.steer_syms + system.body_syms))
        self._delta = Compiled(Program.from_sympy([system.delta], (system.u0, *system.u1_syms)))
        self.k = system.k

    # body parts ------------------------------------------------------------------
    def parts(self, B: np.ndarray, S: np.ndarray | None = None) -> dict:
        B = np.atleast_2d(np.asarray(B, dtype=float))
        N = B.shape[1]
        if S is None:
            S = np.zeros((len(self.system.steer_syms), N))
        out = self._body(*B, *np.atleast_2d(S))
        n, m = self.n, self.m
        e = out[:m]
        de = out[m:m + m * n].reshape(m, n, N)
        gamma = out[m + m * n]
        dgamma = out[m + m * n + 1:]
        return {"e": e, "de": de, "gamma": gamma, "dgamma": dgamma}

    def inside(self, B) -> np.ndarray:
        """True where every obstacle entry is > 0 (the interior of B), in floats."""
        return np.all(self.parts(B)["e"] > 0, axis=0)

    def _logs(self, p):
        with np.errstate(all="ignore"):
            inside = np.all(p["e"] > 0, axis=0)
            log_beta = np.where(inside, np.sum(np.log(np.where(p["e"] > 0, p["e"], 1.0)), axis=0), -np.inf)
            log_gamma = np.log(np.maximum(p["gamma"], 0.0))
            lse = np.logaddexp(self.k * log_gamma, log_beta)
        return inside, log_beta, log_gamma, lse

    def psi(self, B) -> np.ndarray:
        """psi = log(gamma^k / beta): +inf outside B, -inf at d."""
        p = self.parts(B)
        inside, log_beta, log_gamma, _ = self._logs(p)
        with np.errstate(all="ignore"):
            return np.where(inside, self.k * log_gamma - log_beta, np.inf)

    def log_phi(self, B) -> np.ndarray:
        p = self.parts(B)
        inside, log_beta, log_gamma, lse = self._logs(p)
        with np.errstate(all="ignore"):
            val = log_gamma - lse / self.k
        return np.where(inside, val, np.where(np.all(p["e"] >= 0, axis=0), 0.0, np.nan))

    def phi(self, B) -> np.ndarray:
        return np.exp(self.log_phi(B))

    def one_minus_F(self, B) -> np.ndarray:
        p = self.parts(B)
        inside, log_beta, _, lse = self._logs(p)
        with np.errstate(all="ignore"):
            return np.where(inside, np.exp(log_beta - lse), 0.0)

    def g(self, B) -> np.ndarray:
        """Log-form gradient g = k grad(gamma)/gamma - sum_j grad(e_j)/e_j, shape (n, N)."""
        p = self.parts(B)
        with np.errstate(all="ignore"):
            return self.k * p["dgamma"] / p["gamma"] - np.sum(p["de"] / p["e"][:, None, :], axis=0)

    def grad_phi(self, B) -> np.ndarray:
        lp = self.log_phi(B)
        scale = np.exp(lp) * self.one_minus_F(B) / self.k
        return scale * self.g(B)

    # contact ---------------------------------------------------------------------
    def c_parts(self, S, B):
        """c(s, b), D_s c and D_s^2 c (one steering coordinate), each of shape (n, N)."""
        S = np.atleast_2d(np.asarray(S, dtype=float))
        B = np.atleast_2d(np.asarray(B, dtype=float))
        out = self._c(*S, *B)
        n = self.n
        return out[:n], out[n:2 * n], out[2 * n:3 * n]

    def pi_log(self, S, B, g=None) -> np.ndarray:
        g = self.g(B) if g is None else g
        c, _, _ = self.c_parts(S, B)
        return np.sum(g * c, axis=0)

    def pi_log_derivatives(self, S, B, g=None):
        """(pi_log, D_s pi_log, D_s^2 pi_log) at (s, b)."""
        g = self.g(B) if g is None else g
        c, dc, d2c = self.c_parts(S, B)
        return np.sum(g * c, axis=0), np.sum(g * dc, axis=0), np.sum(g * d2c, axis=0)

    def projection(self, S, B) -> np.ndarray:
        """The plan's p: pi_log ("log") or pi = dphi c ("phi")."""
        if self.system.plans.projection == "log":
            return self.pi_log(S, B)
        c, _, _ = self.c_parts(S, B)
        return np.sum(self.grad_phi(B) * c, axis=0)

    def contact_max(self, B, grid: int = 256, g=None):
        """Approximate argmax over s of |pi_log(s, b)| (one steering coordinate).

        Returns (s_star, value, s_grid_values): grid search refined by Newton steps on
        D_s pi_log = 0.  Used to find branches when the spec gives no hints.
        """
        B = np.atleast_2d(np.asarray(B, dtype=float))
        N = B.shape[1]
        g = self.g(B) if g is None else g
        lo, hi = (float(x) for x in self.system.steer_box[0])
        if self.system.steering_space == "circle":
            hi = lo + 2 * np.pi
        ss = np.linspace(lo, hi, grid, endpoint=self.system.steering_space != "circle")
        Sg = np.repeat(ss[None, :], N, axis=0).reshape(1, -1)
        Bg = np.repeat(B, grid, axis=1)
        gg = np.repeat(g, grid, axis=1)
        vals = np.abs(self.pi_log(Sg, Bg, gg)).reshape(N, grid)
        best = np.argmax(vals, axis=1)
        s = ss[best].copy()
        for _ in range(8):
            p, dp, d2p = self.pi_log_derivatives(s[None, :], B, g)
            with np.errstate(all="ignore"):
                step = np.where(np.abs(d2p) > 1e-12, dp / d2p, 0.0)
            step = np.clip(np.nan_to_num(step), -(ss[1] - ss[0]), ss[1] - ss[0])
            s = s - step
            if self.system.steering_space != "circle":
                s = np.clip(s, lo, hi)
        value = np.abs(self.pi_log(s[None, :], B, g))
        worse = value < vals[np.arange(N), best]
        s[worse] = ss[best][worse]
        return s, np.maximum(value, vals[np.arange(N), best]), vals

    def delta(self, U0, *U1) -> np.ndarray:
        """delta(u0, u1_1, ..., u1_m): one array per steering input (one, U1, when dim S = 1)."""
        return self._delta(np.asarray(U0, float), *(np.asarray(u, float) for u in U1))[0]
