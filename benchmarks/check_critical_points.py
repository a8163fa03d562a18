"""Certified critical points of sphere worlds against an independent float computation.

For seeded layouts of bench_scale.py (M disks in a workspace disk of radius 10), navigation.morse runs through
the pipeline (engine search, then the kernel's re-check); its certified critical points (other than d) are
compared with an independent computation that shares no code with the engine or the kernel: the gradient of
L = log(gamma^k / beta) (phi grows with L, so they share critical points and, there, Hessian inertia) written
out in numpy from the disk geometry, zeros found by scipy.optimize.root from a grid of starts in the free
space, deduplicated, and each one's Morse index taken as the number of negative eigenvalues of a central
finite-difference Hessian of L.  Printed per layout: the certified and the independent counts of
minima, saddles and maxima, and whether every independent zero lies in a certified zero's box (and back); with
a k too small (REFUTED, a spurious minimum), whether an independent minimum lies in the certified box.
Figures, not a test (tests/conformance/test_critical_points_independent.py runs one small layout).

    python benchmarks/check_critical_points.py [--cases 4:1,8:2,12:3] [--k 0] [--grid 40]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_scale import DEST, KS, R, layout, write_spec  # noqa: E402


class SphereWorld:
    """phi = gamma / (gamma^k + beta)^(1/k), gamma = |x - d|^2, beta = (R^2 - |x|^2) prod_j (|x - c_j|^2 - r_j^2),
    through L = log(gamma^k / beta) and its gradient: numpy only."""

    def __init__(self, disks, k: int, radius: float = R, dest=DEST):
        self.c = np.array([[x, y] for x, y, _ in disks], dtype=float).reshape(-1, 2)
        self.r = np.array([r for _, _, r in disks], dtype=float)
        self.k, self.R, self.d = k, radius, np.array(dest, dtype=float)

    def entries(self, x):
        e0 = self.R ** 2 - x @ x
        ej = np.sum((x[None] - self.c) ** 2, axis=1) - self.r ** 2
        return e0, ej

    def free(self, x) -> bool:
        e0, ej = self.entries(x)
        return bool(e0 > 0 and np.all(ej > 0))

    def g(self, x):
        """grad L = k grad(gamma)/gamma - grad(beta)/beta (a positive multiple of grad phi away from d and the boundary)."""
        gamma = (x - self.d) @ (x - self.d)
        e0, ej = self.entries(x)
        out = self.k * 2 * (x - self.d) / gamma + 2 * x / e0
        return out - np.sum(2 * (x[None] - self.c) / ej[:, None], axis=0)

    def log_ratio(self, x) -> float:
        """L = log(gamma^k / beta) = k log gamma - log beta: phi = (1 + exp(-L))^(-1/k) grows with L, so at a
        critical point Hess phi is a positive multiple of Hess L (same inertia).  log phi itself is about
        -exp(-L) / k, far below rounding where gamma^k >> beta, and its finite differences would be noise."""
        e0, ej = self.entries(x)
        return self.k * np.log((x - self.d) @ (x - self.d)) - np.log(e0) - np.sum(np.log(ej))

    def index(self, x, h: float = 1e-4) -> int:
        """Negative eigenvalues of the central finite-difference Hessian of L at x."""
        H = np.zeros((2, 2))
        f = self.log_ratio
        for i in range(2):
            for j in range(2):
                ei, ej = np.eye(2)[i] * h, np.eye(2)[j] * h
                H[i, j] = (f(x + ei + ej) - f(x + ei - ej) - f(x - ei + ej) + f(x - ei - ej)) / (4 * h * h)
        return int(np.sum(np.linalg.eigvalsh(0.5 * (H + H.T)) < 0))

    def critical_points(self, grid: int = 40) -> list[tuple[np.ndarray, int]]:
        from scipy.optimize import root

        found: list[np.ndarray] = []
        axis = np.linspace(-self.R, self.R, grid + 2)[1:-1]
        for a in axis:
            for b in axis:
                x0 = np.array([a, b])
                if not self.free(x0) or np.linalg.norm(x0 - self.d) < 1e-3:
                    continue
                sol = root(self.g, x0, method="hybr", options={"xtol": 1e-13})
                x = sol.x
                if (not sol.success or not np.all(np.isfinite(x)) or not self.free(x)
                        or np.linalg.norm(x - self.d) < 1e-6 or np.max(np.abs(self.g(x))) > 1e-7):
                    continue
                if all(np.max(np.abs(x - y)) > 1e-6 for y in found):
                    found.append(x)
        return [(x, self.index(x)) for x in found]


def certified(spec: Path):
    """(verdict, [(box lo, box hi, index)] of the zeros other than d) from the pipeline (kernel-checked)."""
    import json
    from fractions import Fraction

    from certify import pipeline
    from certify.system import load_system

    system = load_system(spec)
    with tempfile.TemporaryDirectory() as tmp:
        opts = pipeline.RunOptions(samples=2000, seed=0, proofs=Path(tmp), only=("navigation.morse",))
        (res,) = pipeline.run_system(system, opts)
        if res.verdict.value not in ("PROVED", "REFUTED") or not res.certificate:
            return res.verdict.value, []
        cert = json.loads(Path(res.certificate).read_text())
    dest = np.array([float(v) for v in system.destination])
    zeros = []
    for z in cert["evidence"]["zeros"]:
        lo = np.array([float(Fraction(v)) for v in z["box"]["lo"]])
        hi = np.array([float(Fraction(v)) for v in z["box"]["hi"]])
        if not np.all((lo <= dest) & (dest <= hi)):
            zeros.append((lo, hi, int(z["index"])))
    return res.verdict.value, zeros


def compare(m: int, seed: int, k: int | None, grid: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        verdict, zeros = "UNKNOWN", []
        for kk in ([k] if k else KS):
            verdict, zeros = certified(write_spec(Path(tmp), m, seed, kk))
            if verdict == "PROVED":
                k = kk
                break
    world = SphereWorld(layout(m, seed), k or KS[-1])
    points = world.critical_points(grid)
    held = sum(any(np.all((lo <= x) & (x <= hi)) and idx == i for lo, hi, i in zeros) for x, idx in points)
    holds = sum(any(np.all((lo <= x) & (x <= hi)) and idx == i for x, idx in points) for lo, hi, i in zeros)

    def counts(idx):
        return {name: sum(i == v for i in idx) for v, name in ((0, "min"), (1, "saddle"), (2, "max"))}

    return {"M": m, "seed": seed, "k": k, "verdict": verdict, "certified": counts([i for *_, i in zeros]),
            "independent": counts([i for _, i in points]), "independent_in_certified": f"{held}/{len(points)}",
            "certified_found": f"{holds}/{len(zeros)}",
            # PROVED: the complete lists agree; REFUTED: the certified spurious minimum holds an independent minimum
            "agree": (verdict == "PROVED" and held == len(points) == holds == len(zeros))
            or (verdict == "REFUTED" and holds == len(zeros) > 0)}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="4:1,8:2,12:3", help="M:seed pairs")
    parser.add_argument("--k", type=int, default=0, help="0: the smallest k of bench_scale's list with PROVED")
    parser.add_argument("--grid", type=int, default=40)
    args = parser.parse_args()
    ok = True
    for case in args.cases.split(","):
        m, seed = (int(v) for v in case.split(":"))
        row = compare(m, seed, args.k or None, args.grid)
        ok &= row["agree"]
        print(row, flush=True)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
