"""What a report says in words: assumptions, key facts and critical points, from Results and the System."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction

from certify.verdict import Result, Verdict

# Fact keys (substrings) that name something a proof assumes rather than something it found.
ASSUMPTION_HINTS = ("exclu", "radius", "radii", "budget", "projection", "bounds", "assum", "neighbourhood",
                    "neighborhood", "tolerance", "declared", "cutoff", "window")

# Fact keys shown in the "margin or key fact" column, most telling first.
KEY_FACTS = ("margin", "driving_floor", "floor", "margins", "min_margin", "min_ratio", "max_curvature",
             "critical_points", "boxes", "leaves")

PLANAR_KINDS = {0: "minimum", 1: "saddle", 2: "maximum"}


@dataclass(frozen=True)
class Assumption:
    """One thing the verdicts rely on: where it comes from, and what it says."""

    source: str
    title: str
    text: str


@dataclass(frozen=True)
class CriticalPoint:
    """A certified zero of N (a critical point of phi, or d) with its Morse index."""

    point: tuple[float, ...]
    index: int | None
    kind: str
    phi: float | None


def humanise(key: str) -> str:
    return key.replace("_", " ")


def number(v) -> float | None:
    """A float for a JSON number or an exact rational string "p/q"; None otherwise."""
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return float(v)
    if isinstance(v, Fraction):
        return float(v)
    if isinstance(v, str):
        try:
            return float(Fraction(v))
        except (ValueError, ZeroDivisionError):
            return None
    return None


def fmt(v, limit: int = 8) -> str:
    """A short human form of a fact value: 4 significant digits, long lists cut with a count."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int,)) and not isinstance(v, bool):
        return str(v)
    if isinstance(v, (float, Fraction)):
        x = float(v)
        return f"{x:.4g}" if math.isfinite(x) else str(x)
    if isinstance(v, str):
        exact = number(v) if "/" in v else None
        return f"{exact:.4g} (= {v})" if exact is not None else v
    if isinstance(v, dict):
        items = [f"{humanise(str(k))}: {fmt(x, limit)}" for k, x in v.items()]
        return "; ".join(items[:limit]) + (f"; ... ({len(items)} entries)" if len(items) > limit else "")
    if isinstance(v, (list, tuple)):
        if not v:
            return "none"
        items = [fmt(x, limit) for x in v[:limit]]
        tail = f", ... ({len(v)} items)" if len(v) > limit else ""
        return "[" + ", ".join(items) + tail + "]"
    if v is None:
        return "none"
    return str(v)


def key_fact(result: Result) -> str:
    """The one fact that best summarises a result: a margin, a floor, a count, else the first fact."""
    facts = result.facts or {}
    if result.witness is not None:
        pt = ", ".join(f"{c} = {x:.4g}" for c, x in zip(result.witness.coords, result.witness.point))
        return f"witness ({result.witness.kind}): {pt}"
    for key in KEY_FACTS:
        if key in facts:
            value = facts[key]
            if key == "critical_points" and isinstance(value, list):
                return f"{len(value)} critical points (with d)"
            if key == "margins" and isinstance(value, list) and value:
                nums = [n for n in (number(x) for x in value) if n is not None]
                if nums:
                    return f"smallest margin {min(nums):.4g}"
            return f"{humanise(key)} = {fmt(value)}"
    for key, value in facts.items():
        if not is_assumption(key):
            return f"{humanise(key)} = {fmt(value, 4)}"
    return ""


def is_assumption(key: str) -> bool:
    low = key.lower()
    return any(h in low for h in ASSUMPTION_HINTS)


def result_assumptions(results: list[Result]) -> list[Assumption]:
    """Facts of the engines that are assumptions (excluded neighbourhoods, radii, budgets, ...)."""
    out = []
    for r in results:
        for key, value in (r.facts or {}).items():
            if is_assumption(key):
                out.append(Assumption(r.id, humanise(key), fmt(value, 12)))
    return out


def other_facts(result: Result, clock: bool = True) -> list[tuple[str, str]]:
    """The facts of one result that are findings, not assumptions, in display form; clock=False leaves out the
    clock readings (pipeline.is_clock: a reproducible report)."""
    from certify.pipeline import is_clock

    return [(humanise(k), fmt(v)) for k, v in (result.facts or {}).items()
            if not is_assumption(k) and k != "critical_points" and (clock or not is_clock(k))]


def _box_text(box) -> str:
    return " x ".join(f"[{float(lo):.6g}, {float(hi):.6g}]" for lo, hi in box)


def system_assumptions(system, options) -> list[Assumption]:
    """What every verdict of this run relies on, read off the System and the run options."""
    out = []
    if system.body_box_declared:
        out.append(Assumption("[body] bounds", "declared bounds box",
                              f"B is assumed to lie inside the declared box {_box_text(system.body_box)}; "
                              "the proofs cover that box only."))
    elif system.body_box is None:
        out.append(Assumption("[body]", "no bounds",
                              "B is not known to be bounded: obligations over B cannot be sampled or proved."))
    elif system.body_space == "torus":
        out.append(Assumption("[body] space", "torus",
                              f"every body coordinate is 2*pi-periodic; root box {_box_text(system.body_box)} "
                              "(each side at least 2*pi, so it covers the torus)."))
    else:
        out.append(Assumption("[body.sphere_world]", "workspace box",
                              f"B lies in the workspace disk, inside the square {_box_text(system.body_box)}."))
    chi = system.euler_characteristic
    declared = _declares_chi(system)
    if chi is None:
        out.append(Assumption("[navigation]", "Euler characteristic",
                              "chi(B) is neither declared nor computable: navigation.morse cannot be PROVED."))
    else:
        how = "declared in the spec" if declared else "computed (sphere world: 1 - number of disks)"
        out.append(Assumption("[navigation]", "Euler characteristic", f"chi(B) = {chi}, {how}."))
    proj = system.plans.projection
    what = ("p = pi_log = g . c with g = grad log(gamma^k / beta), a positive multiple of pi = dphi c"
            if proj == "log" else "p = pi = dphi c, computed from grad phi literally")
    out.append(Assumption("[plans] projection", f"projection = {proj}", what + "."))
    out.append(Assumption("run", "budgets",
                          f"{options.samples} samples (seed {options.seed}) for falsification; "
                          f"{options.seconds:g} s and {options.max_boxes} boxes per proof engine call. "
                          "A budget that runs out leaves the obligation UNKNOWN."))
    return out


def _declares_chi(system) -> bool:
    from certify.spec.errors import locate

    header = locate(system.spec.text, "navigation", None)
    line = locate(system.spec.text, "navigation", "euler_characteristic")
    return header is not None and line is not None and line != header


def critical_points(results: list[Result]) -> tuple[list[CriticalPoint], bool]:
    """The critical points listed by navigation.morse, and whether the kernel checked the list."""
    for r in results:
        if r.id != "navigation.morse":
            continue
        raw = (r.facts or {}).get("critical_points")
        if not isinstance(raw, list):
            return [], False
        out = []
        for item in raw:
            if not isinstance(item, dict):
                continue
            pt = item.get("point")
            if not isinstance(pt, (list, tuple)):
                continue
            coords = tuple(number(x) for x in pt)
            if any(c is None for c in coords):
                continue
            idx = item.get("index")
            idx = idx if isinstance(idx, int) and not isinstance(idx, bool) else None
            kind = item.get("kind") or PLANAR_KINDS.get(idx, "critical point")
            out.append(CriticalPoint(coords, idx, str(kind), number(item.get("phi"))))
        # Kernel-checked only when a certificate was accepted: PROVED, or REFUTED from a certificate.
        return out, r.verdict is Verdict.PROVED or (r.verdict is Verdict.REFUTED and bool(r.certificate))
    return [], False


def candidates(results: list[Result]) -> list[tuple[float, ...]]:
    """Uncertified candidate spurious minima the sampling pass saw (navigation.morse facts)."""
    for r in results:
        if r.id == "navigation.morse":
            raw = (r.facts or {}).get("candidates")
            if isinstance(raw, list):
                pts = []
                for p in raw:
                    if isinstance(p, (list, tuple)):
                        nums = tuple(number(x) for x in p)
                        if all(n is not None for n in nums):
                            pts.append(nums)
                return pts
    return []
