"""The obligations of OBLIGATIONS.md, collected from their family modules: the paper's fourteen hypotheses in its
order, then the closed loop (automaton.progress).

Each family module declares its obligations (`DECLARATIONS`, see certify.obligations.declaration); nothing
about an obligation is written here.  The kernel's table (certify.kernel.checkers.CHECKERS) holds the same
(obligation, method) pairs; tests/conformance/test_declarations.py ties the two.
"""

from __future__ import annotations

from certify.obligations import brockett, contact, inputs, navigation, plans, progress, structure
from certify.obligations.declaration import Obligation

FAMILIES = (structure, inputs, navigation, contact, plans, brockett, progress)

OBLIGATIONS: dict[str, Obligation] = {o.id: o for family in FAMILIES for o in family.DECLARATIONS}

IDS: tuple[str, ...] = tuple(OBLIGATIONS)
