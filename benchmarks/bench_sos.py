"""Benchmark: SOS construction + solve time against the SumOfSquares package, and exact re-check time.

Run:  python benchmarks/bench_sos.py  (needs the `bench` extra: pip install SumOfSquares picos)

For each problem, the same lower-bound program max t s.t. p - t is SOS is built and
solved by SumOfSquares (picos; its default solver) and by certify's engine (cvxpy +
Clarabel); both are timed in this run.  Printed: the ratio ours / theirs (aim <= 0.5),
and the kernel's exact re-check time over our solve time (aim <= 1).  No assertion.
"""

from __future__ import annotations

import statistics
import time

import sympy

PROBLEMS = {
    "parrilo quartic": ("2*x^4 + 2*x^3*y - x^2*y^2 + 5*y^4", ("x", "y")),
    "x^4+x^2-3x^2y^2+y^6": ("x^4 + x^2 - 3*x^2*y^2 + y^6", ("x", "y")),
    "motzkin*(x^2+y^2+1)": ("(x^4*y^2 + x^2*y^4 - 3*x^2*y^2 + 1)*(x^2 + y^2 + 1)", ("x", "y")),
    "goldstein-price/1000": (
        "(1 + (x + y + 1)^2*(19 - 14*x + 3*x^2 - 14*y + 6*x*y + 3*y^2))"
        "*(30 + (2*x - 3*y)^2*(18 - 32*x + 12*x^2 + 48*y - 36*x*y + 27*y^2))/1000", ("x", "y")),
    "quartic, 4 variables": ("(x^2 + y^2 + z^2 + w^2)^2 - x*y*z*w + x + w", ("x", "y", "z", "w")),
}
REPEAT = 3


def theirs(expr: str, variables) -> float:
    from SumOfSquares import SOSProblem

    syms = sympy.symbols(variables)
    t = sympy.Symbol("t")
    # The peer gets the same exact polynomial, as a sympy expression (parsed before timing).
    from certify.engines.sos.polys import read_claim
    claim = read_claim(expr, variables)
    poly = sympy.Poly.from_dict({m: sympy.Rational(c.numerator, c.denominator) for m, c in claim.p.items()},
                                *syms).as_expr()
    start = time.perf_counter()
    prob = SOSProblem()
    prob.add_sos_constraint(poly - t, list(syms))
    prob.set_objective("max", prob.sym_to_var(t))
    prob.solve()
    return time.perf_counter() - start


def ours(expr: str, variables) -> tuple[float, float, float, str]:
    from certify.engines.sos.claims import certify_lower_bound
    from certify.engines.sos.polys import read_claim
    from certify.kernel.sos import check

    claim = read_claim(expr, variables)
    ev, bound = certify_lower_bound(claim)
    tm = ev.detail["timings"]
    build_solve = tm.get("build", 0.0) + tm.get("solve", 0.0)
    start = time.perf_counter()
    ok = ev.certificate is not None and check(ev.certificate, None)[0]
    recheck = time.perf_counter() - start
    return build_solve, recheck, tm.get("rationalize", 0.0), f"{bound}" if ok else f"UNKNOWN ({ev.reason[:40]})"


def main():
    print(f"{'problem':24s} {'theirs s':>9s} {'ours s':>9s} {'ours/theirs':>11s} {'recheck s':>9s} "
          f"{'recheck/solve':>13s}  certified bound")
    ratios, rechecks = [], []
    for name, (expr, variables) in PROBLEMS.items():
        try:
            t_theirs = statistics.median(theirs(expr, variables) for _ in range(REPEAT))
        except Exception as exc:  # a peer failure is reported, not hidden
            t_theirs = float("nan")
            print(f"  ({name}: SumOfSquares failed: {type(exc).__name__}: {str(exc)[:60]})")
        runs = [ours(expr, variables) for _ in range(REPEAT)]
        t_ours = statistics.median(r[0] for r in runs)
        t_check = statistics.median(r[1] for r in runs)
        ratio = t_ours / t_theirs if t_theirs == t_theirs else float("nan")
        ratios.append(ratio)
        if not runs[0][3].startswith("UNKNOWN"):
            rechecks.append(t_check / t_ours)
        print(f"{name:24s} {t_theirs:9.4f} {t_ours:9.4f} {ratio:11.2f} {t_check:9.4f} {t_check / t_ours:13.2f}  "
              f"{runs[0][3]}")
    finite = [r for r in ratios if r == r]
    if finite:
        print(f"geometric mean ours/theirs: {statistics.geometric_mean(finite):.2f} (aim <= 0.5)")
    if rechecks:
        print(f"geometric mean recheck/solve (certified problems): {statistics.geometric_mean(rechecks):.3f} (aim <= 1)")


if __name__ == "__main__":
    main()
