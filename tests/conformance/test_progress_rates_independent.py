"""The progress leaf rates against an independent computation: finite differences along the DRIVE flow.

For the one-disk world of test_progress (projection "log" and "phi"), on every drive leaf of the certificate and at
sampled points b of B in it and headings s with alignment a(s, b) >= align_leave, the test computes in numpy, from
the disk geometry alone, y = log(beta / gamma^k) and phi = (gamma^k / (gamma^k + beta))^(1/k), their gradients by
central differences, the DRIVE velocity b' = c(s) v with v = -gain p / (1 + |p|) (p = pi_log = -grad y . c, or
pi = grad phi . c), and checks d/dt y >= r_y and -d/dt phi >= r on the leaf (the kernel's Leaves.drive), and that
the alignment a(s, b) = |grad y . c(s)| / |grad y| (c is a unit vector, so P(b) = max_s |f| is |N| up to the
positive factor) changes along the flow (s fixed: DRIVE's u1 = 0) no faster than the leaf's drift L, up to the
finite-difference error.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from certify.api import load_spec
from certify.kernel.boxes import box, leaves
from certify.kernel.progress import Leaves, thresholds
from certify.kernel.spec import read_spec
from tests.conformance.test_progress import ONE_DISK
from tests.conftest import coarse_progress

TURN = 50  # DRIVE's s' = TURN v in test_drift_counts_the_steering_input_of_drive
K, GAIN, DEST, DISK, R0 = 3, 1.0, np.array([1.0, 0.0]), (np.array([-0.6, 0.0]), 0.4), 2.0


def _y_phi(q):
    gamma = np.sum((q - DEST) ** 2)
    beta = (R0 ** 2 - np.sum(q ** 2)) * (np.sum((q - DISK[0]) ** 2) - DISK[1] ** 2)
    return math.log(beta) - K * math.log(gamma), (gamma ** K / (gamma ** K + beta)) ** (1 / K)


def _grads(q, h=1e-6):
    gy, gp = np.zeros(2), np.zeros(2)
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        (y1, p1), (y0, p0) = _y_phi(q + e), _y_phi(q - e)
        gy[i], gp[i] = (y1 - y0) / (2 * h), (p1 - p0) / (2 * h)
    return gy, gp


@pytest.mark.parametrize("projection", ["log", "phi"])
def test_drive_leaf_rates_hold_along_the_flow(tmp_path, projection):
    text = ONE_DISK.replace("nest_gain = 4.0", f'nest_gain = 4.0\nprojection = "{projection}"')
    path = tmp_path / "one_disk.toml"
    path.write_text(text)
    system = load_spec(path)
    ev = coarse_progress(system)
    assert ev.claim == "PROVED", ev.reason
    cert = ev.certificate
    spec = read_spec(path.read_bytes())
    th = thresholds(spec)
    lam, tool = float(th["align_leave"]), Leaves(spec, th["align_leave"])
    root = box(cert["domain"], 2, "domain")
    drive = [(leaf, idx) for leaf, kind, idx in leaves(cert["tree"], root, "oed|gh") if kind == "d"]
    assert len(drive) > 10
    rng = np.random.default_rng(5)
    headings = np.linspace(0.0, 2 * math.pi, 720, endpoint=False)
    c_all = np.stack([np.cos(headings), np.sin(headings)], axis=1)
    checked = drifts = 0
    for leaf, idx in drive[::3]:
        rate_phi, drift, _, _, _, _, _, rate_y = (float(x) for x in tool.drive(leaf, Fraction(cert["probes"][idx])))
        lo = np.array([float(a) for a, _ in leaf])
        hi = np.array([float(b) for _, b in leaf])
        for q in lo + (hi - lo) * rng.random((6, 2)):
            if np.sum(q ** 2) >= R0 ** 2 - 1e-3 or np.sum((q - DISK[0]) ** 2) <= DISK[1] ** 2 + 1e-3:
                continue  # keep the finite differences inside the free space
            gy, gp = _grads(q)
            pi_log_all = -(c_all @ gy)  # pi_log = f / (gamma beta) = -grad y . c
            align = np.abs(pi_log_all) / np.max(np.abs(pi_log_all))
            for s in np.flatnonzero(align >= lam + 1e-6):
                c = c_all[s]
                p = pi_log_all[s] if projection == "log" else gp @ c  # pi = grad phi . c
                v = -GAIN * p / (1 + abs(p))
                dy, dphi = gy @ (c * v), gp @ (c * v)
                assert dy >= rate_y * (1 - 1e-5) - 1e-9, (q, s, dy, rate_y)
                assert -dphi >= rate_phi * (1 - 1e-5) - 1e-12, (q, s, -dphi, rate_phi)
                checked += 1
                if checked % 16:
                    continue  # the drift at every 16th (point, heading): two gradients more each
                step = 1e-5 * c * v / max(abs(v), 1e-12)
                ahead, back = (abs(_grads(x)[0] @ c) / np.linalg.norm(_grads(x)[0]) for x in (q + step, q - step))
                da = (ahead - back) / (2e-5) * abs(v)  # d/dt a along b' = c v
                assert abs(da) <= drift * (1 + 1e-4) + 1e-6, (q, s, da, drift)
                drifts += 1
    assert checked > 1000 and drifts >= checked // 16, (checked, drifts)


def test_drift_counts_the_steering_input_of_drive(tmp_path):
    """[plans.drive] u1 = "TURN * v" (U1 = [-TURN, TURN]): DRIVE turns s at TURN times the driving value, so the alignment drifts
    through s as well as b.  On every drive leaf, at sampled (s, b) with a >= align_leave, the finite-difference
    d/dt a along (s', b') = (TURN v, c(s) v) stays below the leaf's drift L: the kernel bounds |s'| by |u1(v)|, not
    by |delta(u(v))| = |v|."""
    text = ONE_DISK.replace('u1 = "0"', f'u1 = "{TURN} * v"').replace("u1 = [-1.0, 1.0]", f"u1 = [-{TURN}.0, {TURN}.0]")
    path = tmp_path / "turning.toml"
    path.write_text(text)
    system = load_spec(path)
    ev = coarse_progress(system)
    assert ev.claim == "PROVED", ev.reason
    cert, spec = ev.certificate, read_spec(path.read_bytes())
    th = thresholds(spec)
    lam, tool = float(th["align_leave"]), Leaves(spec, th["align_leave"])
    drive = [(leaf, idx) for leaf, kind, idx in leaves(cert["tree"], box(cert["domain"], 2, "domain"), "oed|gh")
             if kind == "d"]
    rng = np.random.default_rng(11)
    headings = np.linspace(0.0, 2 * math.pi, 360, endpoint=False)

    def align(s, q):
        gy = _grads(q)[0]
        return abs(gy @ np.array([math.cos(s), math.sin(s)])) / np.linalg.norm(gy)

    checked, worst = 0, 0.0
    for leaf, idx in drive[::2]:
        drift = float(tool.drive(leaf, Fraction(cert["probes"][idx]))[1])
        lo = np.array([float(a) for a, _ in leaf])
        hi = np.array([float(b) for _, b in leaf])
        for q in lo + (hi - lo) * rng.random((3, 2)):
            if np.sum(q ** 2) >= R0 ** 2 - 1e-2 or np.sum((q - DISK[0]) ** 2) <= DISK[1] ** 2 + 1e-2:
                continue
            gy = _grads(q)[0]
            for s in headings[::9]:
                c = np.array([math.cos(s), math.sin(s)])
                if abs(gy @ c) / np.linalg.norm(gy) < lam + 1e-6:
                    continue
                p = -(gy @ c)  # pi_log
                v = -GAIN * p / (1 + abs(p))
                h = 1e-5 / max(abs(v), 1e-12)  # a time step
                da = (align(s + TURN * v * h, q + c * v * h) - align(s - TURN * v * h, q - c * v * h)) / (2 * h)
                assert abs(da) <= drift * (1 + 1e-4) + 1e-6, (q, s, da, drift)
                worst, checked = max(worst, abs(da) / drift), checked + 1
    assert checked > 200, checked
    assert worst > 0.1, worst  # the check meets drifts of the order of L (on the old s_max = |v| it exceeded 1)
