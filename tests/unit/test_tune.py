"""certify tune: the k sweep finds that a larger k can be worse on the bead torus."""

from __future__ import annotations

from pathlib import Path

import pytest

from certify import pipeline
from certify.spec.errors import SpecError
from certify.tune import sweep, variant_text
from certify.verdict import Verdict

ROOT = Path(__file__).resolve().parents[2]
SPURIOUS = ROOT / "systems" / "failing" / "beads_spurious_minimum.toml"


def test_variant_changes_only_the_k_line():
    text = SPURIOUS.read_text()
    out = variant_text(text, str(SPURIOUS), 7)
    diff = [(a, b) for a, b in zip(text.splitlines(), out.splitlines()) if a != b]
    assert len(diff) == 1 and diff[0][1].strip().startswith("k = 7")
    assert len(text.splitlines()) == len(out.splitlines())


def test_variant_without_k_line_is_a_spec_error():
    with pytest.raises(SpecError):
        variant_text("[system]\nname = 'x'\n", "x.toml", 3)


def _inline(text: str) -> str:
    """The [navigation] table of text written as one inline table at the top (the same values)."""
    import re

    block = re.search(r"\n\[navigation\]\n((?:[^\[\n][^\n]*\n|\n)*)", text)
    assert block is not None
    pairs = [line.split("#")[0].strip() for line in block.group(1).splitlines() if line.split("#")[0].strip()]
    return "navigation = { " + ", ".join(pairs) + " }\n" + text.replace(block.group(0), "\n", 1)


@pytest.mark.parametrize("change", [
    lambda t: t.replace("\nk = ", '\n"k" = ', 1),                              # a quoted key
    _inline,                                                                   # an inline table
    lambda t: t.replace("[system]\n", '[system]\nnote = """\n[navigation]\nk = 1\n"""\n', 1),  # a look-alike line
])
def test_variant_sets_k_and_nothing_else_however_the_spec_writes_it(change):
    import tomllib

    text = change(SPURIOUS.read_text())
    expected = tomllib.loads(text)
    expected["navigation"]["k"] = 7
    assert tomllib.loads(variant_text(text, str(SPURIOUS), 7)) == expected


def test_small_k_proved_and_larger_k_refuted_with_witness():
    points = sweep(str(SPURIOUS), [2, 4], pipeline.RunOptions(samples=512, seconds=3600.0))
    by_k = {p.k: p.result for p in points}
    assert by_k[2].verdict is Verdict.PROVED
    assert by_k[4].verdict is Verdict.REFUTED
    assert by_k[4].witness is not None and by_k[4].witness.kind == "minimum"
