"""Verdict messages that say what they mean: phi near 1 is not printed as 1, no method is named as such."""

from __future__ import annotations


def test_phi_near_one_is_not_shown_as_one():
    from certify.obligations.navigation import _phi_text

    assert _phi_text(0.999999998) == "1 - 2e-09" and _phi_text(0.5) == "0.5" and _phi_text(1.0) == "1"


def test_a_one_heading_body_of_three_without_branches_says_no_method_applies():
    from types import SimpleNamespace

    from certify.obligations.contact import search_separated

    ev = search_separated(SimpleNamespace(branches=None, body_syms=("x", "y", "z")), None, None, None)
    assert ev.claim is None and "dim B = 3" in ev.reason and "no method applies" in ev.reason
