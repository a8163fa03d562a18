"""A sweep over the navigation exponent k: for which k is phi a navigation function?

The paper claims construction (12) works "for sufficiently large k"; that is a theorem for
sphere worlds only. On the bead torus a larger k can be worse. `sweep` re-runs
navigation.morse (with the kernel's re-check) on spec variants that differ only in
`[navigation] k` and reports, per k, the verdict with its witness.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

from certify import pipeline
from certify.spec.errors import SpecError, locate
from certify.system import load_system
from certify.verdict import Result

_K_LINE = re.compile(r"^(\s*k\s*=\s*)([^#\n]*)(.*)$")


@dataclass(frozen=True)
class TunePoint:
    k: int
    result: Result


def variant_text(text: str, path: str, k: int) -> str:
    """The spec text with `[navigation] k` set to k (the line is rewritten, nothing else)."""
    line = locate(text, "navigation", "k")
    lines = text.splitlines(keepends=True)
    if line is None or not _K_LINE.match(lines[line - 1]):
        raise SpecError(path, "[navigation] k", "cannot find the k line to vary")
    m = _K_LINE.match(lines[line - 1].rstrip("\n"))
    end = "\n" if lines[line - 1].endswith("\n") else ""
    lines[line - 1] = f"{m.group(1)}{k}{(' ' + m.group(3).strip()) if m.group(3).strip() else ''}{end}"
    return "".join(lines)


def sweep(spec_path: str, ks, options: pipeline.RunOptions, progress=None) -> list[TunePoint]:
    text = Path(spec_path).read_text(encoding="utf-8")
    points = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in ks:
            if progress:
                progress(k)
            path = Path(tmp) / f"k{k}.toml"
            path.write_text(variant_text(text, spec_path, k), encoding="utf-8")
            system = load_system(path)
            opts = pipeline.RunOptions(samples=options.samples, seed=options.seed, proofs=Path(tmp) / "proofs",
                                       seconds=options.seconds, max_boxes=options.max_boxes,
                                       only=("navigation.morse",), write=False)
            (result,) = pipeline.run_system(system, opts)
            points.append(TunePoint(k, result))
    return points
