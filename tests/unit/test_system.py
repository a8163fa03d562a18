"""The System built from a spec: phi, its gradient, pi = dphi . c, and the log-form numerics.

Claims checked (paper, section 3): for the unicycle pi(s, b) = grad(phi)(b) . (cos s, sin s);
the log-form g = grad log(gamma^k / beta) is a positive multiple of grad(phi) (factor
phi (1 - phi^k) / k); for the beads, pi at the branch r = t1 is dphi/dt1 and vanishes
away from both beads; the numerics stay finite in the free space for k up to 100;
sphere-world entries dilate by robot_radius; gamma defaults per body space.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy

from certify.expr.functions import DIST
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[2]
UNICYCLE_TEXT = (ROOT / "systems" / "unicycle.toml").read_text()
BEADS_TEXT = (ROOT / "systems" / "beads.toml").read_text()


def _interior(system, n, seed=0):
    rng = np.random.default_rng(seed)
    lo = np.array([float(a) for a, _ in system.body_box])
    hi = np.array([float(b) for _, b in system.body_box])
    pts = lo[:, None] + (hi - lo)[:, None] * rng.random((len(lo), n))
    inside = system.numeric.inside(pts)
    d = np.array([float(q) for q in system.destination])[:, None]
    far_from_d = np.sqrt(np.sum((pts - d) ** 2, axis=0)) > 1e-2
    return pts[:, inside & far_from_d]


def _variant(tmp_path, text, name, *edits):
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    return load_system(path)


def _phi_fd_gradient(ns, B, h=1e-6):
    out = np.zeros_like(B)
    for i in range(B.shape[0]):
        e = np.zeros_like(B)
        e[i] = h
        out[i] = (ns.phi(B + e) - ns.phi(B - e)) / (2 * h)
    return out


def test_unicycle_grad_phi_matches_a_finite_difference_of_phi(unicycle):
    ns = unicycle.numeric
    B = _interior(unicycle, 400)
    assert B.shape[1] > 200
    fd = _phi_fd_gradient(ns, B)
    exact = ns.grad_phi(B)
    scale = np.max(np.abs(exact), axis=0) + 1e-12
    assert np.all(np.abs(fd - exact) <= 1e-5 * scale + 1e-9)


def test_unicycle_pi_is_grad_phi_dot_heading(unicycle):
    ns = unicycle.numeric
    B = _interior(unicycle, 300, seed=1)
    S = np.random.default_rng(2).uniform(0, 2 * np.pi, (1, B.shape[1]))
    c, dc, d2c = ns.c_parts(S, B)
    assert np.allclose(c, [np.cos(S[0]), np.sin(S[0])], rtol=0, atol=1e-15)
    assert np.allclose(dc, [-np.sin(S[0]), np.cos(S[0])], rtol=0, atol=1e-15)
    assert np.allclose(d2c, -c, rtol=0, atol=1e-15)
    fd = _phi_fd_gradient(ns, B)
    pi_fd = fd[0] * np.cos(S[0]) + fd[1] * np.sin(S[0])
    phi = ns.phi(B)
    factor = phi * ns.one_minus_F(B) / unicycle.k  # grad(phi) = factor * g, factor > 0 inside B
    assert np.all(factor > 0)
    pi_from_log = factor * ns.pi_log(S, B)
    assert np.allclose(pi_from_log, pi_fd, rtol=1e-5, atol=1e-9 * np.max(np.abs(pi_fd)))
    # the plan's projection is pi_log ("log"), a positive multiple of pi: same sign everywhere
    p = ns.projection(S, B)
    big = np.abs(pi_fd) > 1e-6
    assert np.all(np.sign(p[big]) == np.sign(pi_fd[big]))


def test_unicycle_phi_projection_is_pi_literally(tmp_path, unicycle):
    system = _variant(tmp_path, UNICYCLE_TEXT, "phi_projection",
                      ("steer_gain = 4.0", 'projection = "phi"\nsteer_gain = 4.0'))
    ns = system.numeric
    B = _interior(system, 100, seed=3)
    S = np.full((1, B.shape[1]), 0.7)
    g = ns.grad_phi(B)
    assert np.allclose(ns.projection(S, B), g[0] * np.cos(0.7) + g[1] * np.sin(0.7), rtol=1e-12, atol=1e-300)


def test_symbolic_log_gradient_agrees_with_the_numerics(unicycle):
    b = np.array([[1.3], [2.1]])
    subs = {unicycle.body_syms[0]: sympy.Rational(13, 10), unicycle.body_syms[1]: sympy.Rational(21, 10)}
    g_sym = [float(sympy.N(gi.xreplace(subs), 30)) for gi in unicycle.log_gradient]
    assert np.allclose(unicycle.numeric.g(b)[:, 0], g_sym, rtol=1e-12)
    # N = k beta grad(gamma) - gamma grad(beta) = beta * gamma * g (same zeros away from d and the boundary)
    beta = float(sympy.N(unicycle.beta.xreplace(subs), 30))
    gamma = float(sympy.N(unicycle.gamma.xreplace(subs), 30))
    N = [float(sympy.N(ni.xreplace(subs), 30)) for ni in unicycle.critical_map]
    assert np.allclose(N, beta * gamma * np.array(g_sym), rtol=1e-12)


def test_critical_map_vanishes_at_the_destination(paper_systems):
    for system in paper_systems.values():
        subs = {b: sympy.Rational(q.numerator, q.denominator) for b, q in zip(system.body_syms, system.destination)}
        assert all(sympy.simplify(n.xreplace(subs)) == 0 for n in system.critical_map)


def test_beads_pi_at_the_branch_is_the_partial_derivative(beads):
    ns = beads.numeric
    B = _interior(beads, 400, seed=4)
    assert B.shape[1] > 100
    g = ns.g(B)
    for i in range(2):  # branch z_i(b) = t_i: the arm sits on bead i
        S = B[i:i + 1]
        c, _, _ = ns.c_parts(S, B)
        other = 1 - i
        assert np.all(c[i] == 1.0)  # xi(DIST(0)) = bump(0) = 1
        assert np.all(c[other] == 0.0)  # DIST(t1 - t2) >= rho^2 > eps: the other bead is out of reach
        p, dp, _ = ns.pi_log_derivatives(S, B, g)
        assert np.array_equal(p, g[i])
        assert np.allclose(dp, 0.0, atol=1e-12)  # r = t_i is a critical point of s -> pi(s, b)
    far = ((B[0] + B[1]) / 2 + np.pi)[None, :]  # roughly opposite both beads
    dist = np.minimum((1 - np.cos(far[0] - B[0])) / 2, (1 - np.cos(far[0] - B[1])) / 2)
    assert np.all(ns.pi_log(far, B)[dist > 0.05] == 0.0)


def test_beads_branch_hints_are_the_bead_angles(beads):
    assert beads.branches == beads.body_syms


@pytest.mark.parametrize("k", [1, 2, 4, 10, 30, 100])
def test_numerics_are_finite_in_the_free_space_for_large_k(tmp_path, k):
    for text, name, old in ((UNICYCLE_TEXT, "unicycle", "k = 4"), (BEADS_TEXT, "beads", "k = 2")):
        system = _variant(tmp_path, text, f"{name}_k{k}", (old, f"k = {k}"))
        ns = system.numeric
        B = _interior(system, 2000, seed=k)
        near = _near_boundary(system)
        B = np.concatenate([B, near], axis=1)
        assert np.all(ns.inside(B))
        S = np.random.default_rng(k).uniform(0, 2 * np.pi, (1, B.shape[1]))
        for value in (ns.log_phi(B), ns.g(B), ns.pi_log(S, B), ns.psi(B), ns.grad_phi(B)):
            assert np.all(np.isfinite(value)), (name, k)
        lp = ns.log_phi(B)
        assert np.all(lp <= 1e-12)  # 0 <= phi <= 1 on B, up to rounding (log phi -> 0 for large k)


def _near_boundary(system):
    """Points at relative distance 1e-9 inside each obstacle boundary (off the destination)."""
    if system.body_space == "torus":
        t = np.linspace(0.1, 2 * np.pi - 0.1, 50)
        # DIST(t1 - t2) = rho^2 exactly at |t1 - t2| = 2 asin(rho); step just outside the band
        gap = 2 * np.arcsin(0.5) * (1 + 1e-9)
        return np.array([t, t + gap])
    sw = system.spec.sphere_world
    angles = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    pts = []
    ws = sw.workspace
    r = float(ws.radius - sw.robot_radius) * (1 - 1e-9)
    pts.append(np.array([float(ws.center[0]) + r * np.cos(angles), float(ws.center[1]) + r * np.sin(angles)]))
    for d in sw.disks:
        r = float(d.radius + sw.robot_radius) * (1 + 1e-9)
        pts.append(np.array([float(d.center[0]) + r * np.cos(angles), float(d.center[1]) + r * np.sin(angles)]))
    return np.concatenate(pts, axis=1)


def test_sphere_world_entries_dilate_by_the_robot_radius(tmp_path):
    system = _variant(tmp_path, UNICYCLE_TEXT, "robot", ("robot_radius = 0.0", "robot_radius = 0.1"))
    x, y = system.body_syms
    rho = sympy.Rational(1, 10)
    expected = [(5 - rho) ** 2 - (x**2 + y**2),
                (x - 2) ** 2 + y**2 - (1 + rho) ** 2,
                (x + 2) ** 2 + (y - 1) ** 2 - (sympy.Rational(7, 10) + rho) ** 2,
                x**2 + (y + sympy.Rational(5, 2)) ** 2 - (sympy.Rational(4, 5) + rho) ** 2]
    assert len(system.obstacles) == len(expected)
    for got, want in zip(system.obstacles, expected):
        assert sympy.expand(got - want) == 0
    assert system.body_box == ((Fraction(-49, 10), Fraction(49, 10)),) * 2
    assert system.euler_characteristic == 1 - 3
    # a point 1.05 from the first disk's centre is free without dilation, blocked with it
    inside = system.numeric.inside(np.array([[3.05], [0.0]]))
    assert not inside[0]
    assert load_system(ROOT / "systems" / "unicycle.toml").numeric.inside(np.array([[3.05], [0.0]]))[0]


def test_default_gamma_per_body_space(unicycle, beads):
    x, y = unicycle.body_syms
    assert sympy.expand(unicycle.gamma - ((x - sympy.Rational(7, 2)) ** 2 + y**2)) == 0
    t1, t2 = beads.body_syms
    d2 = sympy.Rational(3141592653589793, 10**15)  # the spec's decimal, kept exact
    assert beads.destination == (Fraction(0), Fraction(3141592653589793, 10**15))
    assert sympy.simplify(beads.gamma - (DIST(t1) + DIST(t2 - d2))) == 0
    assert beads.body_box[0][1] > 2 * sympy.pi.evalf(30)  # the torus root box covers a full period


def test_declared_gamma_replaces_the_default(tmp_path):
    system = _variant(tmp_path, UNICYCLE_TEXT, "gamma", ("k = 4", 'k = 4\ngamma = "(x - 3.5)^4 + y^4"'))
    x, y = system.body_syms
    assert sympy.expand(system.gamma - ((x - sympy.Rational(7, 2)) ** 4 + y**4)) == 0


def test_system_fields_of_the_unicycle(unicycle):
    assert unicycle.name == "unicycle" and unicycle.k == 4
    assert unicycle.steer_coords == ("s",) and unicycle.body_coords == ("x", "y")
    assert unicycle.U0 == (Fraction(-1), Fraction(1)) and unicycle.U1 == (Fraction(-1), Fraction(1))
    assert unicycle.delta == unicycle.u0
    assert unicycle.plans.drive_u0 == unicycle.v and unicycle.plans.drive_u1 == 0
    assert unicycle.steer_box[0][0] == 0 and unicycle.steer_box[0][1] > 2 * sympy.pi.evalf(30)
    import hashlib

    assert unicycle.spec_sha256 == hashlib.sha256((ROOT / "systems" / "unicycle.toml").read_bytes()).hexdigest()
