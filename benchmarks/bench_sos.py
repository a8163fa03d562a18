"""Benchmark, in CPU seconds: certify's SOS lower bounds end to end against the bare Clarabel solve of the same
SDPs, and against the SumOfSquares package with its failures counted.

Run:  python benchmarks/bench_sos.py  (SumOfSquares needs the `bench` extra: pip install SumOfSquares picos)

For each problem, max t s.t. p - t is SOS:
- ours: `certify_lower_bound` end to end (Newton polytope basis, the SDPs through cvxpy + Clarabel,
  centring, rounding to rationals) plus the kernel's exact re-check;
- bare Clarabel: every SDP our engine solved for that problem (captured as cvxpy problems), compiled to
  Clarabel's data once outside the clock, then solved by `clarabel.DefaultSolver` directly: the work
  the solver cannot avoid, so ours / bare is what certification costs on top of the numerical solve;
- SumOfSquares (picos, its default solver), same exact polynomial; a run that raises or ends without an
  optimal status is a FAILURE, printed and counted, and the geometric means below say over how many of the
  problems they are taken.
Each figure is the median of REPEAT runs.  No assertion: figures, not tests.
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


def theirs(expr: str, variables) -> tuple[float, str | None]:
    """(CPU seconds, None) or (CPU seconds, the failure)."""
    from SumOfSquares import SOSProblem

    from certify.engines.sos.polys import read_claim

    syms = sympy.symbols(variables)
    t = sympy.Symbol("t")
    claim = read_claim(expr, variables)  # the peer gets the same exact polynomial, parsed before the clock
    poly = sympy.Poly.from_dict({m: sympy.Rational(c.numerator, c.denominator) for m, c in claim.p.items()},
                                *syms).as_expr()
    start = time.process_time()
    try:
        prob = SOSProblem()
        prob.add_sos_constraint(poly - t, list(syms))
        prob.set_objective("max", prob.sym_to_var(t))
        solution = prob.solve()
        status = str(getattr(solution, "claimedStatus", getattr(solution, "status", "")))
        failure = None if status.strip().lower() == "optimal" else f"status {status}"  # not "suboptimal"
    except Exception as exc:  # a peer failure is counted, never dropped
        failure = f"{type(exc).__name__}: {str(exc)[:60]}"
    return time.process_time() - start, failure


def ours(expr: str, variables) -> tuple[float, list, str]:
    """(CPU seconds end to end with the kernel re-check, the cvxpy problems solved, the certified bound)."""
    import cvxpy as cp

    from certify.engines.sos.claims import certify_lower_bound
    from certify.engines.sos.polys import read_claim
    from certify.kernel.sos import check

    solved, inner = [], cp.Problem.solve

    def capture(self, *args, **kwargs):
        solved.append(self)
        return inner(self, *args, **kwargs)

    cp.Problem.solve = capture
    try:
        start = time.process_time()
        claim = read_claim(expr, variables)
        ev, bound = certify_lower_bound(claim)
        ok = ev.certificate is not None and check(ev.certificate, None)[0]
        cpu = time.process_time() - start
    finally:
        cp.Problem.solve = inner
    return cpu, solved, f"{bound}" if ok else f"FAILED: UNKNOWN ({ev.reason[:40]})"


def bare(problems) -> float:
    """CPU seconds of Clarabel alone on the compiled data of `problems` (compilation outside the clock)."""
    import clarabel
    import cvxpy as cp
    import scipy.sparse as sp
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import dims_to_solver_cones

    compiled = []
    for problem in problems:
        data, _, _ = problem.get_problem_data(cp.CLARABEL)
        q = data["c"]
        P = sp.triu(data["P"]).tocsc() if "P" in data else sp.csc_matrix((q.size, q.size))
        compiled.append((P, q, data["A"], data["b"], dims_to_solver_cones(data["dims"])))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    start = time.process_time()
    for P, q, A, b, cones in compiled:
        clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    return time.process_time() - start


def main():
    print(f"{'problem':24s} {'SDPs':>4s} {'bare s':>8s} {'ours s':>8s} {'ours/bare':>9s} {'SoS s':>8s} "
          f"{'ours/SoS':>8s}  certified bound / SumOfSquares failure")
    vs_bare, vs_theirs, failures, ours_failed = [], [], [], []
    for name, (expr, variables) in PROBLEMS.items():
        runs = [ours(expr, variables) for _ in range(REPEAT)]
        t_ours = statistics.median(r[0] for r in runs)
        t_bare = statistics.median(bare(runs[0][1]) for _ in range(REPEAT))
        peer = [theirs(expr, variables) for _ in range(REPEAT)]
        failed = next((f for _, f in peer if f), None)
        t_theirs = statistics.median(t for t, _ in peer)
        if runs[0][2].startswith("FAILED"):
            ours_failed.append(name)  # no certified bound: its time is not a cost of certification
        else:
            vs_bare.append(t_ours / t_bare)
        if failed:
            failures.append(name)
        elif name not in ours_failed:
            vs_theirs.append(t_ours / t_theirs)
        shown = f"{t_ours / t_theirs:8.2f}" if not failed else f"{'FAILED':>8s}"
        print(f"{name:24s} {len(runs[0][1]):4d} {t_bare:8.4f} {t_ours:8.4f} {t_ours / t_bare:9.2f} {t_theirs:8.4f} "
              f"{shown}  {runs[0][2]}{'; SumOfSquares: ' + failed if failed else ''}")
    if vs_bare:
        print(f"geometric mean ours/bare Clarabel: {statistics.geometric_mean(vs_bare):.2f} over the {len(vs_bare)} "
              f"of {len(PROBLEMS)} problems certify certified")
    if vs_theirs:
        print(f"geometric mean ours/SumOfSquares: {statistics.geometric_mean(vs_theirs):.2f} over the {len(vs_theirs)} "
              f"of {len(PROBLEMS)} problems both solved")
    print(f"SumOfSquares failures: {len(failures)} of {len(PROBLEMS)}" + (f" ({', '.join(failures)})" if failures
                                                                        else ""))
    print(f"certify failures (no certified bound): {len(ours_failed)} of {len(PROBLEMS)}"
          + (f" ({', '.join(ours_failed)})" if ours_failed else ""))


if __name__ == "__main__":
    main()
