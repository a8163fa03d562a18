"""Where in a spec each obligation lives: the table (and key) a failure should point at."""

from __future__ import annotations

from certify.spec.errors import locate

# (table, key) candidates per obligation id, most specific first: the first one present in
# the spec text is the line an annotation or a report link points at.
PLACES: dict[str, tuple[tuple[str, str | None], ...]] = {
    "structure.decoupled_obstacles": (("body", "obstacles"), ("body.sphere_world", None), ("navigation", "gamma"),
                                      ("body", None)),
    "inputs.decoupled": (("dynamics", "delta"), ("inputs", "u0")),
    "inputs.full_steering_range": (("inputs", "u1"),),
    "inputs.full_driving_range": (("dynamics", "delta"), ("inputs", "u0")),
    "navigation.destination": (("task", "destination"),),
    "navigation.boundary": (("navigation", "gamma"), ("body", "obstacles"), ("body.sphere_world", None),
                            ("navigation", None)),
    "navigation.morse": (("navigation", "k"), ("navigation", None)),
    "contact.complete": (("dynamics", "c"),),
    "contact.smooth_cover": (("contact", "branches"), ("dynamics", "c")),
    "plan.drive.realizes": (("plans.drive", None), ("dynamics", "delta")),
    "plan.drive.decrease": (("plans", "drive_gain"), ("plans", "projection"), ("plans.drive", None), ("plans", None)),
    "plan.steer.decrease": (("plans", "steer_gain"), ("plans", None)),
    "plan.done.decrease": (("plans", "nest_gain"), ("task", "nest")),
    "brockett.obstruction": (("task", "nest"), ("dynamics", "c")),
}


def spec_line(text: str, obligation: str) -> int:
    """The 1-based line of the spec key (or table) that `obligation` is about; 1 if none is found.

    A candidate key counts only when it is written in the spec (locate() falls back to the
    table header for an absent key); a bare table candidate counts when its header exists.
    The first header found serves when no candidate matches exactly.
    """
    fallback = None
    for table, key in PLACES.get(obligation, ()):
        header = locate(text, table, None)
        if header is None:
            continue
        if key is None:
            return header
        line = locate(text, table, key)
        if line is not None and line != header:
            return line
        fallback = fallback or header
    return fallback or 1
