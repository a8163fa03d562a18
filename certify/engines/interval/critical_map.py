"""The critical map N and its Jacobian DN as straight-line definitions: linear in the number M of entries.

N_i = k beta D_i gamma - gamma D_i beta with beta = e_0 ... e_{M-1} (paper, section 3).  sympy flattens
products, so D_i beta written out is M products of M - 1 entries and DN, its derivative, about M^3 terms:
building and lowering it dominated the engine's time from M = 8 on.  Here the products are shared instead,
with P_j = e_0 ... e_{j-1} (prefix) and S_j = e_j ... e_{M-1} (suffix):

    beta = P_M,  Q_j = prod_{l != j} e_l = P_j S_{j+1},  D_a beta = sum_j Q_j D_a e_j,
    D_a P_{j+1} = D_a P_j e_j + P_j D_a e_j,  D_a S_j = D_a e_j S_{j+1} + e_j D_a S_{j+1},
    D_a Q_j = D_a P_j S_{j+1} + P_j D_a S_{j+1},  D_ab beta = sum_j (D_b Q_j D_a e_j + Q_j D_ab e_j),
    DN_ia = k (D_a beta D_i gamma + beta D_ia gamma) - (D_a gamma D_i beta + gamma D_ia beta).

Claim: the outputs are exactly N and DN (the product rule, term by term), as functions; as interval
programs the nested sums enclose no wider than the expanded ones (a (b + c) lies in a b + a c).  The
kernel builds its own N and DN (certify/kernel/navigation.py); these serve the search only.
"""

from __future__ import annotations

import sympy

from certify.expr.program import Program


def critical_program(system, outputs: str) -> Program:
    """A program over the body coordinates with outputs chosen by `outputs`, a string of parts in order:
    "e" the entries e_0..e_{M-1}, "N" N_0..N_{n-1}, "D" DN row-major, "g" gamma."""
    syms = tuple(system.body_syms)
    n, entries, gamma = len(syms), list(system.obstacles), system.gamma
    M, k = len(entries), sympy.Integer(system.k)
    fresh = iter(sympy.numbered_symbols("_cm"))
    defs: list[tuple[sympy.Symbol, sympy.Expr]] = []

    def define(expr) -> sympy.Expr:
        if expr.is_Symbol or expr.is_Number:
            return expr
        s = next(fresh)
        defs.append((s, expr))
        return s

    # the entries, gamma and their first and second derivatives, sharing common subexpressions
    base = [*entries, gamma]
    base += [sympy.diff(f, a) for f in base for a in syms]
    base += [sympy.diff(f, a, b) for f in [*entries, gamma] for a in syms for b in syms]
    reps, reduced = sympy.cse(base, symbols=sympy.numbered_symbols("_cmb"), order="canonical")
    defs.extend(reps)
    reduced = [define(f) for f in reduced]
    E, G = reduced[:M], reduced[M]
    first = reduced[M + 1:M + 1 + (M + 1) * n]
    second = reduced[M + 1 + (M + 1) * n:]
    DE = [first[j * n:(j + 1) * n] for j in range(M)]
    DG = first[M * n:]
    DDE = [second[j * n * n:(j + 1) * n * n] for j in range(M)]
    DDG = second[M * n * n:]

    one, zero = sympy.Integer(1), sympy.Integer(0)
    P, DP = [one], [[zero] * n]
    for j in range(M):
        P.append(define(P[j] * E[j]))
        DP.append([define(DP[j][a] * E[j] + P[j] * DE[j][a]) for a in range(n)])
    S, DS = [one] * (M + 1), [[zero] * n for _ in range(M + 1)]
    for j in reversed(range(M)):
        S[j] = define(E[j] * S[j + 1])
        DS[j] = [define(DE[j][a] * S[j + 1] + E[j] * DS[j + 1][a]) for a in range(n)]
    beta = P[M]
    Q = [define(P[j] * S[j + 1]) for j in range(M)]
    DQ = [[define(DP[j][a] * S[j + 1] + P[j] * DS[j + 1][a]) for a in range(n)] for j in range(M)]
    Dbeta = [define(sympy.Add(*[Q[j] * DE[j][a] for j in range(M)])) for a in range(n)]
    DDbeta = [[define(sympy.Add(*[DQ[j][b] * DE[j][a] + Q[j] * DDE[j][a * n + b] for j in range(M)]))
               for b in range(n)] for a in range(n)]
    N = [k * beta * DG[i] - G * Dbeta[i] for i in range(n)]
    DN = [k * (Dbeta[a] * DG[i] + beta * DDG[i * n + a]) - (DG[a] * Dbeta[i] + G * DDbeta[i][a])
          for i in range(n) for a in range(n)]
    parts = {"e": list(E), "N": N, "D": DN, "g": [G]}
    return Program.from_definitions(defs, [f for key in outputs for f in parts[key]], syms)
