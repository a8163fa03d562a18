"""Obligation families, one module each, every one declaring its obligations (`DECLARATIONS`).

`registry.OBLIGATIONS` collects the declarations (the paper's fourteen hypotheses in its order, then the closed
loop); `registry.IDS` their ids.
"""

from certify.obligations.declaration import Obligation, Prover, SearchContext
from certify.obligations.registry import IDS, OBLIGATIONS

__all__ = ["IDS", "OBLIGATIONS", "Obligation", "Prover", "SearchContext"]
