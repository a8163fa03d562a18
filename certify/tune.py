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
    """The spec text with `[navigation] k` set to k: the k line rewritten (comments and layout kept) when that
    gives exactly the spec's values with k changed, else the values with k changed written out as TOML (a k that is
    quoted, dotted or in an inline table, or a line that only looks like the k line, inside a multi-line string)."""
    import copy
    import tomllib

    from certify.spec.schema import ExactFloat
    from certify.spec.writer import TomlValueError, to_toml

    data = tomllib.loads(text, parse_float=ExactFloat)  # floats keep their text, so a rewrite keeps their exact values
    if not isinstance(data.get("navigation"), dict):
        raise SpecError(path, "[navigation] k", "there is no [navigation] table to vary k in")
    expected = copy.deepcopy(data)
    expected["navigation"]["k"] = k
    line = locate(text, "navigation", "k")
    lines = text.splitlines(keepends=True)
    if line is not None and _K_LINE.match(lines[line - 1]):
        m = _K_LINE.match(lines[line - 1].rstrip("\n"))
        assert m is not None
        end = "\n" if lines[line - 1].endswith("\n") else ""
        lines[line - 1] = f"{m.group(1)}{k}{(' ' + m.group(3).strip()) if m.group(3).strip() else ''}{end}"
        candidate = "".join(lines)
        try:
            if _same(tomllib.loads(candidate, parse_float=ExactFloat), expected):
                return candidate
        except tomllib.TOMLDecodeError:
            pass
    try:
        return to_toml(expected)
    except TomlValueError as exc:
        raise SpecError(path, "[navigation] k", f"cannot write the variant with k = {k} ({exc})") from None


def _same(a, b) -> bool:
    """Equal TOML values, floats compared by their text (their exact decimal), not as doubles."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return type(a) is type(b) and getattr(a, "text", None) == getattr(b, "text", None)
    return type(a) is type(b) and a == b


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
