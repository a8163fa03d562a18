"""Where in a spec each obligation lives: the table (and key) a failure should point at."""

from __future__ import annotations

from certify.spec.errors import locate


def _places(obligation: str) -> tuple[tuple[str, str | None], ...]:
    """(table, key) candidates, most specific first, as the obligation's declaration lists them."""
    from certify.obligations.registry import OBLIGATIONS

    declared = OBLIGATIONS.get(obligation)
    return declared.places if declared is not None else ()


def spec_line(text: str, obligation: str) -> int:
    """The 1-based line of the spec key (or table) that `obligation` is about; 1 if none is found.

    A candidate key counts only when it is written in the spec (locate() falls back to the
    table header for an absent key); a bare table candidate counts when its header exists.
    The first header found serves when no candidate matches exactly.
    """
    fallback = None
    for table, key in _places(obligation):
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
