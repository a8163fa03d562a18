"""The dispatch table: one checker per (obligation, method), `check(cert, spec) -> summary`, raising CertError.

A REFUTED claim's checker returns `Refuted(summary, witness)` instead (certify.kernel.witness): the witness it checked.

The registry of certify.obligations declares the same (obligation, method) pairs; a conformance test ties the
two (tests/conformance/test_declarations.py).  A certificate whose pair is not here is REJECTED.
"""

from __future__ import annotations

from collections.abc import Callable

from certify.kernel import brockett, complete, contact, exact, navigation, plans, progress, sos
from certify.kernel.witness import Refuted

Checker = Callable[[dict, object], str | Refuted]

CHECKERS: dict[tuple[str, str], Checker] = {
    ("structure.decoupled_obstacles", "exact"): exact.check_decoupled_obstacles,
    ("inputs.decoupled", "exact"): exact.check_inputs_decoupled,
    ("inputs.full_steering_range", "exact"): exact.check_steering_range,
    ("inputs.full_driving_range", "exact"): exact.check_driving_range,
    ("navigation.destination", "exact"): exact.check_destination,
    ("navigation.boundary", "interval"): navigation.check_boundary,
    ("navigation.morse", "interval"): navigation.check_morse,
    ("contact.complete", "interval"): complete.check_complete,
    ("contact.smooth_cover", "interval"): contact.check_smooth_cover,
    ("plan.drive.realizes", "exact"): plans.check_drive_realizes,
    ("plan.drive.decrease", "exact"): plans.check_drive_decrease,
    ("plan.steer.decrease", "exact"): plans.check_steer_decrease,
    ("plan.steer.decrease", "sos"): sos.check_plan,
    ("plan.done.decrease", "exact"): plans.check_done_decrease,
    ("plan.done.decrease", "sos"): sos.check_plan,
    ("brockett.obstruction", "interval"): brockett.check_obstruction,
    ("automaton.progress", "interval"): progress.check_progress,
    ("sos.nonnegative", "sos"): sos.check_adhoc,  # ad hoc claims of `certify sos`: no spec
    ("sos.lower_bound", "sos"): sos.check_adhoc,
}
