"""The pipeline for one System: exact decisions, falsification, proof, kernel re-check.

For every obligation: run its checkers in order; a certificate goes to the kernel and,
accepted, to proofs/; only the kernel's acceptance gives PROVED or REFUTED (a sampled
witness too must come as a certificate the kernel re-checks, and the witness a REFUTED result
shows is the one the kernel checked: certify.refuted).  Everything else is UNKNOWN with the
reasons of every method tried.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

from certify import certificates, refuted
from certify.expr.program import LoweringError
from certify.kernel import Witnessed, check_certificate
from certify.obligations.declaration import SearchContext, resolve
from certify.obligations.registry import IDS, OBLIGATIONS
from certify.verdict import Evidence, Result, Verdict


@dataclass(frozen=True)
class RunOptions:
    samples: int = 20000
    seed: int = 0
    proofs: Path = Path("proofs")
    seconds: float = 60.0
    max_boxes: int = 200_000
    only: tuple[str, ...] = ()
    write: bool = True
    progress: Callable[[str, str], None] | None = None
    box_progress: Callable | None = None
    map: Callable | None = None  # where pieces of a search run (certify run --executor): map(fn, items) in order


def _cap(options, oid: str) -> float:
    """The obligation's CPU-time safety cap: --seconds times its declared cpu_share."""
    return options.seconds * OBLIGATIONS[oid].cpu_share


def _context(options, cpu_start: float, cap: float | None = None) -> SearchContext:
    """The context of the next search: the box budget, and what is left of the obligation's CPU-time cap."""
    from certify.engines.interval.bnb import Budget

    left = max((options.seconds if cap is None else cap) - (time.process_time() - cpu_start), 0.0)
    return SearchContext(budget=Budget(max_boxes=options.max_boxes, seconds=left), progress=options.box_progress,
                         seed=options.seed, samples=options.samples, map=options.map)


def run_system(system, options: RunOptions) -> list[Result]:
    ids = options.only or IDS
    system.proved.clear()  # searches are shared within this run only (its budgets), never across runs
    results = []
    for oid in ids:
        if options.progress:
            options.progress(system.name, oid)
        start = time.process_time()  # an obligation's seconds are CPU seconds of this process, like its budget
        results.append(_run_one(system, oid, options, start))
    return results


def _run_one(system, oid: str, options: RunOptions, start: float) -> Result:
    """The obligation's falsifier, then each of its provers; the kernel decides what their certificates show.

    A declared search that cannot be imported is an internal error (it propagates), never UNKNOWN."""
    declared, cpu_start = OBLIGATIONS[oid], time.process_time()
    tried: list[Evidence] = []
    if declared.falsifier is not None:
        falsifier, ctx = resolve(declared.falsifier), _context(options, cpu_start, _cap(options, oid))
        ev = _safe(lambda: falsifier(system, ctx), "sampling")
        if ev.claim == "REFUTED":  # a sampled witness counts only as a certificate the kernel accepts
            decided = _decide(system, oid, [ev], options, start, cpu_start)
            if decided.verdict is Verdict.REFUTED:
                return decided
            ev = Evidence(ev.method, None, decided.detail, detail=ev.detail)
        tried.append(ev)
    for prover in declared.provers:
        search, ctx = resolve(prover.search), _context(options, cpu_start, _cap(options, oid))
        # every method runs: the JSON and the report list each one that proved the claim
        ev = _safe(lambda search=search, ctx=ctx: search(system, ctx), prover.search.partition(":")[2])
        if ev.certificate is not None and ev.method != prover.method:
            raise RuntimeError(f"{prover.search} wrote a {ev.method!r} certificate; {oid} declares {prover.method!r}")
        tried.append(ev)
    return _decide(system, oid, tried, options, start, cpu_start)


def _safe(thunk, method) -> Evidence:
    try:
        return thunk()
    except LoweringError as exc:  # a derivative the engines cannot evaluate (DiracDelta of abs, sign)
        return Evidence(method, None, f"the claim needs a derivative that does not exist everywhere ({exc}): abs "
                        "or sign has no derivative where its argument is 0, so nothing there can be certified; "
                        "write the spec with smooth expressions")
    except Exception as exc:  # an engine failure is never evidence: UNKNOWN, with the reason
        return Evidence(method, None, f"engine error ({type(exc).__name__}: {exc})")


def _decide(system, oid, tried: list[Evidence], options, start, cpu_start: float | None = None) -> Result:
    reasons = []
    proved_by: list[str] = []
    accepted = None
    for ev in tried:
        if ev.claim in ("PROVED", "REFUTED") and ev.certificate is not None:
            cpu_left = None if cpu_start is None else _cap(options, oid) - (time.process_time() - cpu_start)
            status, verdict, why, path, witnessed = _kernel(system, oid, ev, options, cpu_left)
            if status == "ACCEPTED":
                if verdict == "PROVED":
                    proved_by.append(ev.method)
                    accepted = accepted or (ev, path)
                    continue  # the first accepted certificate is the one stored under proofs/
                if verdict == "REFUTED" and witnessed is not None:  # the kernel gives one with every REFUTED
                    witness, detail, facts = refuted.shown(ev, witnessed, why.removeprefix(f"{oid}: "))
                    result = _result(oid, Verdict.REFUTED, ev, detail, start, witness=witness,
                                     certificate=_store(path, options))
                    return replace(result, facts=facts)
            reasons.append(f"{ev.method}: {ev.reason}; {why}")
        elif ev.claim == "REFUTED":  # a witness without a certificate is never a verdict
            reasons.append(f"{ev.method}: {ev.reason}; no certificate for the kernel, so not a refutation")
        else:
            reasons.append(f"{ev.method}: {ev.reason}")
    if accepted:
        ev, path = accepted
        result = _result(oid, Verdict.PROVED, ev, ev.reason + " (re-checked by the kernel)", start,
                         certificate=_store(path, options), methods=tuple(proved_by))
        facts = {}
        for other in tried:
            facts.update(other.detail)
        facts.update(ev.detail)
        return replace(result, facts=facts)
    _drop_certificate(system, oid, options)
    if not tried:
        reasons.append("no method is available for this obligation yet")
    method = tried[-1].method if tried else "none"
    facts = {}
    for ev in tried:
        facts.update(ev.detail)
    return Result(oid, Verdict.UNKNOWN, method, "; ".join(reasons), time.process_time() - start, facts=facts)


def _result(oid, verdict, ev: Evidence, detail, start, witness=None, certificate=None, methods=()) -> Result:
    return Result(oid, verdict, ev.method, detail, time.process_time() - start, witness=witness,
                  certificate=certificate, methods=methods or (ev.method,), facts=dict(ev.detail))


def _kernel(system, oid, ev: Evidence, options, cpu_left: float | None = None
            ) -> tuple[str, str | None, str, tuple | None, Witnessed | None]:
    """(status, verdict, reason, (path, certificate) or None, the kernel's witness of a REFUTED claim or None)."""
    root = options.proofs.resolve().parent
    cert = certificates.envelope(system, oid, ev.claim, ev.method, ev.certificate, root)
    path = certificates.certificate_path(options.proofs, system.name, oid)
    verdict = check_certificate(cert, Path(system.spec_path).read_bytes(), cpu_seconds=cpu_left)
    if verdict.status == "OUT_OF_TIME":
        return verdict.status, None, (f"the CPU-time safety cap of {_cap(options, oid):g} s ran out during the kernel "
                                      "re-check (a limit of this machine, not a property of the spec: raise "
                                      "--seconds)"), None, None
    if verdict.status != "ACCEPTED":
        return verdict.status, None, f"the kernel rejected the certificate ({verdict.reason})", None, None
    return "ACCEPTED", verdict.verdict, verdict.reason, (path, cert), verdict.witness


def _store(path_and_cert, options) -> str:
    path, cert = path_and_cert
    if options.write:
        certificates.write(path, cert)
    return path.as_posix()


def _drop_certificate(system, oid, options) -> None:
    """A run that proves nothing for `oid` leaves no old certificate behind."""
    if not options.write:
        return
    path = certificates.certificate_path(options.proofs, system.name, oid)
    if path.exists():
        path.unlink()


def exit_code(results: list[Result]) -> int:
    verdicts = {r.verdict for r in results}
    if Verdict.REFUTED in verdicts:
        return 1
    if Verdict.UNKNOWN in verdicts:
        return 3
    return 0


def to_json(system, results: list[Result], reproducible: bool = False) -> dict:
    obligations = []
    for r in results:
        item = r.to_json()
        if reproducible:
            item["seconds"] = 0.0
            item["facts"] = _without_clock(item["facts"])
        obligations.append(item)
    return {"system": system.name, "spec_sha256": system.spec_sha256, "exit_code": exit_code(results),
            "obligations": obligations}


def is_clock(key: str) -> bool:
    """A fact that is a clock reading: a key named seconds or *_seconds."""
    return key == "seconds" or key.endswith("_seconds")


def _without_clock(value):
    """Drop wall-clock figures (keys named seconds or *_seconds) so the bytes depend on spec and seed only."""
    if isinstance(value, dict):
        return {k: (0.0 if is_clock(k) and isinstance(v, (int, float))
                    else _without_clock(v)) for k, v in value.items()}
    if isinstance(value, list):
        return [_without_clock(v) for v in value]
    return value
