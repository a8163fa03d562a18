"""GitHub Actions workflow commands: an ::error per REFUTED and a ::warning per UNKNOWN obligation.

Each annotation points at the spec file and the line of the table (or key) the
obligation is about, so the failure shows up on the spec in the pull request.
"""

from __future__ import annotations

import os
from pathlib import Path

from certify.obligations.registry import OBLIGATIONS
from certify.report.junit import witness_text
from certify.report.locations import spec_line
from certify.verdict import Result, Verdict


def escape_data(text: str) -> str:
    """The message part of a workflow command (GitHub's escaping: % CR LF)."""
    return text.replace("%", "%25").replace("\r", "%0D").replace("\n", "%0A")


def escape_property(text: str) -> str:
    """A property value (file, title): additionally ':' and ','."""
    return escape_data(text).replace(":", "%3A").replace(",", "%2C")


def annotation_path(spec_path: str, cwd: Path | None = None) -> str:
    """The spec path as GitHub wants it: relative to the working directory (the checkout) when inside it."""
    p = Path(spec_path)
    if not p.is_absolute():
        return p.as_posix()
    base = (cwd or Path.cwd()).resolve()
    try:
        return p.resolve().relative_to(base).as_posix()
    except ValueError:
        return Path(os.path.relpath(p.resolve(), base)).as_posix() if p.anchor == base.anchor else p.as_posix()


def annotation(system, r: Result, cwd: Path | None = None) -> str | None:
    """One workflow command for a result, or None for PROVED and NOT_APPLICABLE."""
    if r.verdict is Verdict.REFUTED:
        level = "error"
    elif r.verdict is Verdict.UNKNOWN:
        level = "warning"
    else:
        return None
    title = f"{system.name}: {r.id} {r.verdict.value}"
    claim = OBLIGATIONS[r.id].title if r.id in OBLIGATIONS else r.id
    message = f"{claim}: {r.detail}"
    if r.witness is not None:
        message += f" [{witness_text(r)}]"
    message += f" (replay: certify run {system.spec_path} --only {r.id})"
    line = spec_line(system.spec.text, r.id)
    return (f"::{level} file={escape_property(annotation_path(system.spec_path, cwd))},line={line},"
            f"title={escape_property(title)}::{escape_data(message)}")


def annotations(outputs, cwd: Path | None = None) -> list[str]:
    """Workflow-command lines for [(system, results), ...], in input order."""
    lines = []
    for system, results in outputs:
        for r in results:
            line = annotation(system, r, cwd)
            if line is not None:
                lines.append(line)
    return lines
