"""The kernel's exact PSD test has a budget: Gram blocks it cannot afford are refused, never refuted."""

from __future__ import annotations

from fractions import Fraction as F

import pytest


def test_gram_blocks_past_the_budget_are_refused_not_refuted():
    from certify.kernel.boxes import CertError
    from certify.kernel.sos import affordable

    affordable([[F(1, 2 ** 255), F(0)], [F(0), F(1)]], "ok")  # within every cap
    distinct = [F(1, p) for p in (2 ** 127 - 1, 2 ** 89 - 1, 2 ** 61 - 1)]  # lcm over 2^256
    with pytest.raises(CertError, match="too large"):
        affordable([distinct, distinct[:1] + [F(0), F(0)], distinct[:1] + [F(0), F(0)]], "row lcm")
    with pytest.raises(CertError, match="too large"):
        affordable([[F(0)] * 201 for _ in range(201)], "dimension")
    with pytest.raises(CertError, match="too large"):
        affordable([[F(3 ** 600) if i == j else F(0) for j in range(120)] for i in range(120)], "work")
