"""One obligation, one declaration: what it claims, where the spec states it, how it is falsified and proved.

Each family module (structure, inputs, navigation, contact, plans, brockett) declares its obligations with
`Obligation`; `certify.obligations.registry` only collects them.  The pipeline, the report and the docs read
from the declarations; the kernel keeps its own table keyed by (obligation, method)
(certify.kernel.checkers.CHECKERS), and tests/conformance/test_declarations.py asserts that the two agree.

Searches are untrusted: `search(system, ctx) -> Evidence` proposes a certificate (or a reason); only the
kernel's acceptance of it makes a verdict.  They are named "module:function" and imported when first run, so
that a command that does not run them does not pay for their imports; a name that does not resolve is an
internal error (never UNKNOWN).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass(frozen=True)
class SearchContext:
    """What every search receives: the budget (boxes and time), a progress callback, the seed, the samples, and
    where independent pieces of a search may run (automaton.progress's subtrees)."""

    budget: object | None = None
    progress: Callable | None = None
    seed: int = 0
    samples: int = 20000
    map: Callable | None = None  # map(fn, payloads) -> results in order, anywhere (an executor); None: here


@dataclass(frozen=True)
class Prover:
    """A search whose certificates the kernel checks under `method` ("exact", "interval" or "sos")."""

    method: str
    search: str  # "module:function"


@dataclass(frozen=True)
class Obligation:
    """One of the paper's hypotheses as a checkable claim.

    places: the (table, key) of the spec the claim is about, most specific first (a key of None: the table);
    falsifier: a sampling search for a counterexample ("module:function") or None;
    provers: the searches tried in order, each with the method its certificates are checked under;
    cpu_share: the obligation's CPU-time safety cap is `--seconds` times this (a search whose work is bounded by
    counts and costs more than most can have a generous cap, so a slow machine does not turn it UNKNOWN).
    """

    id: str
    title: str
    claim: str
    domain: str  # "B", "Q", "U", "S", "spec"
    places: tuple[tuple[str, str | None], ...]
    provers: tuple[Prover, ...]
    falsifier: str | None = None
    notes: tuple[str, ...] = field(default=())
    cpu_share: float = 1.0

    @property
    def methods(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(p.method for p in self.provers))


def resolve(dotted: str) -> Callable:
    """The function named "module:function"; ImportError or AttributeError (an internal error) if it is not there."""
    module, _, name = dotted.partition(":")
    target = getattr(importlib.import_module(module), name, None)
    if not callable(target):
        raise AttributeError(f"{dotted}: no such search function (a declaration names something that is not there)")
    return target
