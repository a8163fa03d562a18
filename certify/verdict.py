"""Verdicts: the four outcomes of an obligation, each with its method, reason and evidence.

PROVED is set only from a kernel acceptance (see certify.kernel); engines return
`Evidence` (a certificate to be checked, or a witness), never a PROVED verdict.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any


class Verdict(StrEnum):
    PROVED = "PROVED"
    REFUTED = "REFUTED"
    UNKNOWN = "UNKNOWN"
    NOT_APPLICABLE = "NOT_APPLICABLE"


@dataclass(frozen=True)
class Witness:
    """A point (values for `coords`) at which a claim fails, re-evaluated rigorously."""

    point: tuple[float, ...]
    coords: tuple[str, ...]
    kind: str
    values: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict:
        out = {"point": [float(p) for p in self.point], "coords": list(self.coords), "kind": self.kind}
        if self.values:
            out["values"] = self.values
        return out


@dataclass(frozen=True)
class Evidence:
    """What an engine hands on: a certificate for the kernel, a witness, or a reason.

    claim: "PROVED" or "REFUTED" (what the certificate would establish), or None when the
    engine found neither (then `reason` says why and the verdict is UNKNOWN).
    certificate: the certificate's `evidence` body (see docs/certificates.md) or None.
    detail: facts for the report (critical points, margins, excluded radii, budgets).
    """

    method: str
    claim: str | None
    reason: str
    certificate: dict | None = None
    witness: Witness | None = None
    detail: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Result:
    """The final word on one obligation, as the CLI, JSON and report show it."""

    id: str
    verdict: Verdict
    method: str
    detail: str
    seconds: float
    witness: Witness | None = None
    certificate: str | None = None
    methods: tuple[str, ...] = ()
    facts: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return finite({
            "id": self.id,
            "verdict": self.verdict.value,
            "method": self.method,
            "methods": list(self.methods or ((self.method,) if self.verdict is Verdict.PROVED else ())),
            "seconds": round(self.seconds, 3),
            "detail": self.detail,
            "witness": self.witness.to_json() if self.witness else None,
            "certificate": self.certificate,
            "facts": self.facts,
        })


def finite(value):
    """value with every float that is not finite (nan, inf) replaced by None: JSON has no such numbers, and the
    --json output, the sweep summary and the report must stay valid JSON (a curvature of 0/0 is not a number)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value
