"""The dispatch table: one checker `check(cert, spec) -> summary` (raising CertError) per obligation id."""

from __future__ import annotations

from certify.kernel import brockett, contact, exact, navigation, plans


def uses(method: str, checker):
    """Mark the method the checker's certificates must state."""
    checker.method = method
    return checker


CHECKERS = {
    "navigation.morse": uses("interval", navigation.check_morse),
    "navigation.boundary": uses("interval", navigation.check_boundary),
    "structure.decoupled_obstacles": uses("exact", exact.check_decoupled_obstacles),
    "inputs.decoupled": uses("exact", exact.check_inputs_decoupled),
    "inputs.full_steering_range": uses("exact", exact.check_steering_range),
    "inputs.full_driving_range": uses("exact", exact.check_driving_range),
    "navigation.destination": uses("exact", exact.check_destination),
    "contact.complete": uses("interval", contact.check_complete),
    "contact.smooth_cover": uses("interval", contact.check_smooth_cover),
    "plan.drive.realizes": uses("exact", plans.check_drive_realizes),
    "plan.drive.decrease": uses("exact", plans.check_drive_decrease),
    "plan.steer.decrease": uses("exact", plans.check_steer_decrease),  # method "sos" goes to certify.kernel.sos
    "plan.done.decrease": uses("exact", plans.check_done_decrease),
    "brockett.obstruction": uses("interval", brockett.check_obstruction),
}
