"""Benchmark of the interval engine: ratios against baselines measured in the same run.

1. Interval enclosures of the unicycle's critical map N over 10^6 boxes, against float
   evaluation of the same program at 10^6 points, in chunks of the size the interval
   engine uses (a fair baseline: unchunked 8 MB arrays are several times slower), and
   for reference unchunked (aim: at most 30x slower than the chunked floats).
2. The same enclosures against python-flint arb balls, box by box on a sample, with the
   program compiled once to straight-line calls and its constants built once (the fair
   baseline), and through the shared interpreter `execute` for reference.
3. The same enclosures against a reference backend with np.nextafter outward rounding
   after every operation and a TwoSum exactness mask on every sum (the engine's
   previous rounding, kept here as the baseline of the padded rounding).
4. CPU time to produce the navigation.morse and navigation.boundary certificates for
   each of the paper's systems, from a freshly loaded spec (aim: under 10 s).

Run: python benchmarks/bench_interval.py [--boxes N] [--arb-sample N]
Times are CPU seconds of this process (time.process_time), the best of a few repeats;
nothing is asserted.
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction
from pathlib import Path

import numpy as np
from flint import arb, ctx, fmpq

from certify.engines.arb_eval import execute
from certify.engines.interval.backend import IntervalFunction
from certify.engines.interval.bnb import Budget
from certify.expr.numeric import Compiled
from certify.obligations.declaration import SearchContext
from certify.obligations.navigation import search_boundary, search_morse
from certify.system import load_system

ROOT = Path(__file__).resolve().parents[1]


def best(fn, repeats=3):
    """The least CPU time of `repeats` calls (other jobs on the machine do not count)."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def straight_line_arb(program):
    """The program as a list of closures over arb balls, constants built once: the fair arb baseline."""
    steps, consts = [], {}
    for k, ins in enumerate(program.code):
        op, a = ins.op, ins.args
        if op == "var":
            steps.append(lambda regs, vals, i=ins.param: vals[i])
        elif op == "rat":
            consts[k] = arb(fmpq(*Fraction(ins.param).as_integer_ratio()))
            steps.append(lambda regs, vals, c=consts[k]: c)
        elif op == "add":
            steps.append(lambda regs, vals, a=a: sum((regs[i] for i in a[1:]), regs[a[0]]))
        elif op == "mul":
            def product(regs, vals, a=a):
                r = regs[a[0]]
                for i in a[1:]:
                    r = r * regs[i]
                return r
            steps.append(product)
        elif op == "neg":
            steps.append(lambda regs, vals, i=a[0]: -regs[i])
        elif op == "ipow":
            steps.append(lambda regs, vals, i=a[0], e=ins.param: regs[i] ** e)
        else:
            raise NotImplementedError(op)
    outputs = program.outputs

    def run(vals):
        regs = []
        for step in steps:
            regs.append(step(regs, vals))
        return [regs[o] for o in outputs]

    return run


def arb_box_eval(program, lo, hi):
    """Every output of the program over one box, with arb balls (mid +- rad) as inputs."""
    vals = [arb(fmpq(*Fraction(0.5 * (a + b)).as_integer_ratio()), 0.5 * (b - a)) for a, b in zip(lo, hi)]
    return execute(program, vals)

def _next_sum(s, a, b, direction):
    exact = (s - a == b) & (s - b == a)
    return np.where(exact, s, np.nextafter(s, direction))


def _next_mul(a, b):
    al, ah = a
    bl, bh = b
    p = (al * bl, al * bh, ah * bl, ah * bh)
    lo = np.nextafter(np.fmin(np.fmin(p[0], p[1]), np.fmin(p[2], p[3])), -np.inf)
    hi = np.nextafter(np.fmax(np.fmax(p[0], p[1]), np.fmax(p[2], p[3])), np.inf)
    return lo, hi


def nextafter_reference(program, lo_list, hi_list):
    """The program's ops that N uses (rat, var, add, mul, neg, ipow 2) with one
    np.nextafter step per rounded result; timing baseline only."""
    regs = []
    for ins in program.code:
        op, args = ins.op, ins.args
        if op == "var":
            r = (lo_list[ins.param], hi_list[ins.param])
        elif op == "rat":
            f = np.float64(float(ins.param))
            r = (np.nextafter(f, -np.inf), np.nextafter(f, np.inf))
        elif op == "add":
            r = regs[args[0]]
            for i in args[1:]:
                b = regs[i]
                r = (_next_sum(r[0] + b[0], r[0], b[0], -np.inf), _next_sum(r[1] + b[1], r[1], b[1], np.inf))
        elif op == "mul":
            r = regs[args[0]]
            for i in args[1:]:
                r = _next_mul(r, regs[i])
        elif op == "neg":
            r = (-regs[args[0]][1], -regs[args[0]][0])
        elif op == "ipow" and ins.param == 2:
            lo, hi = regs[args[0]]
            m = np.maximum(np.maximum(lo, -hi), 0.0)
            big = np.maximum(-lo, hi)
            r = (np.maximum(np.nextafter(m * m, -np.inf), 0.0), np.nextafter(big * big, np.inf))
        else:
            raise NotImplementedError(op)
        regs.append(r)
    return [regs[o] for o in program.outputs]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--boxes", type=int, default=1_000_000)
    ap.add_argument("--arb-sample", type=int, default=2_000)
    args = ap.parse_args()

    system = load_system(ROOT / "systems/unicycle.toml")
    f = IntervalFunction(list(system.critical_map), system.body_syms)
    g = Compiled(f.program)
    rng = np.random.default_rng(0)
    n = args.boxes
    centres = rng.uniform(-5, 5, (n, 2))
    half = 10.0 ** rng.uniform(-6, -2, (n, 1))
    lo, hi = centres - half, centres + half
    xs, ys = np.ascontiguousarray(centres[:, 0]), np.ascontiguousarray(centres[:, 1])

    chunk = 16384

    def floats_in_chunks():
        for s in range(0, n, chunk):
            g(xs[s:s + chunk], ys[s:s + chunk])

    t_float_whole = best(lambda: g(xs, ys))
    t_float = best(floats_in_chunks)
    t_iv = best(lambda: f(lo, hi))
    print(f"N of {system.name} ({len(f.program)} instructions), {n} boxes / points, CPU seconds")
    print(f"  float evaluation, chunks of {chunk} : {t_float:8.3f} s   (unchunked: {t_float_whole:.3f} s)")
    print(f"  interval enclosures over {n} boxes: {t_iv:8.3f} s   ratio {t_iv / t_float:6.1f}x slower than the "
          f"chunked floats (aim <= 30x; against unchunked floats {t_iv / t_float_whole:.1f}x, unfair)")

    lo_cols, hi_cols = np.ascontiguousarray(lo.T), np.ascontiguousarray(hi.T)

    def reference():
        with np.errstate(all="ignore"):
            for s in range(0, n, chunk):
                nextafter_reference(f.program, list(lo_cols[:, s:s + chunk]), list(hi_cols[:, s:s + chunk]))

    t_ref = best(reference)
    print(f"  nextafter reference over {n} boxes : {t_ref:8.3f} s   padded rounding is {t_ref / t_iv:5.1f}x faster")

    ctx.prec = 53
    k = args.arb_sample
    balls = [[arb(fmpq(*Fraction(0.5 * (a + b)).as_integer_ratio()), 0.5 * (b - a)) for a, b in zip(lo[i], hi[i])]
             for i in range(k)]
    fast = straight_line_arb(f.program)
    t0 = time.process_time()
    for vals in balls:
        fast(vals)
    t_arb = (time.process_time() - t0) / k
    t0 = time.process_time()
    for i in range(k):
        arb_box_eval(f.program, lo[i], hi[i])
    t_interp = (time.process_time() - t0) / k
    per_box = t_iv / n
    print(f"  arb balls (53 bits), straight-line code, box by box: {t_arb * 1e6:8.1f} us per box (sample of {k}); "
          f"through the interpreter with per-box constants {t_interp * 1e6:.1f} us")
    print(f"  numpy intervals                   : {per_box * 1e6:8.3f} us per box   "
          f"ratio {t_arb / per_box:6.0f}x faster than straight-line arb (against the interpreter "
          f"{t_interp / per_box:.0f}x, unfair)")

    print("certificates (fresh spec load, engine only):")
    for rel in ("systems/unicycle.toml", "systems/beads.toml"):
        for name, fn in (("navigation.morse", search_morse), ("navigation.boundary", search_boundary)):
            t0 = time.process_time()
            s = load_system(ROOT / rel)
            ev = fn(s, SearchContext(budget=Budget()))
            dt = time.process_time() - t0
            leaves = ev.detail.get("leaves")
            print(f"  {s.name:10s} {name:20s} {dt:6.2f} CPU-s  claim {ev.claim}  leaves {leaves}  (aim < 10 s)")


if __name__ == "__main__":
    main()
