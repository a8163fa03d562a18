"""Environment faults at the command line's edge: output paths checked before a run, interrupts, streams.

Bad input and a bad environment get one message and exit 2 before anything runs: an
unwritable `--proofs` or `--junit`, a certificate, report, picture or sweep file whose path is
a folder or lies under a file, a spec outside the folder its certificates name as root.
Ctrl-C exits 130 and says what was finished.  Text that a stream cannot encode (a non-ASCII
path under PYTHONIOENCODING=ascii) is escaped, never a traceback.
"""

from __future__ import annotations

import os
import secrets
import sys
from dataclasses import dataclass, field
from pathlib import Path

EXIT_INTERRUPTED = 130


def escape_unencodable_output() -> None:
    """Let stdout and stderr escape what their encoding cannot represent (backslashreplace)."""
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(errors="backslashreplace")
            except (ValueError, OSError):  # a detached or closed stream: nothing to protect
                pass


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def folder_problem(folder: Path, option: str) -> str | None:
    """Why files cannot be written under `folder`, or None; nothing is left behind.

    The nearest existing folder on the way gets a probe file, created and removed, which also
    catches a read-only or full file system; a missing `folder` is not created here.
    """
    existing = folder
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        return f"{option} {folder}: {existing} is not a folder"
    probe = existing / f".certify-probe-{os.getpid()}-{secrets.token_hex(4)}.tmp"
    try:
        fd = os.open(probe, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
        try:
            os.write(fd, b"probe\n")
            os.fsync(fd)
        finally:
            os.close(fd)
            probe.unlink()
    except OSError as exc:
        return f"{option} {folder}: cannot write in {existing} ({_why(exc)})"
    return None


def file_problem(path: Path, option: str) -> str | None:
    """Why `path` cannot be written later (checked before the work that produces it), or None."""
    if path.is_dir():
        return f"{option} {path}: is a folder"
    if path.exists():
        if not os.access(path, os.W_OK):
            return f"{option} {path}: not writable"
        return None
    parent = path.parent if str(path.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        return f"{option} {path}: {parent} is not a folder"
    return folder_problem(parent, option)  # a missing folder is created when the file is written


def outputs_problem(files, in_place: bool = False) -> str | None:
    """Why one of `files` ((path, option naming it) pairs) cannot be written later, or None; nothing is left behind.

    A path must not be a folder and its folder must take a new file: the nearest existing folder on the way
    gets one probe, however many files go there.  Certificates, reports and sweep variants are replaced
    atomically (a temporary file beside them, then a rename) and only when their bytes change, so an existing
    read-only one is fine; files written in place (`in_place`: pictures, sweep summaries) must be writable.
    """
    probed: dict[Path, str | None] = {}
    for path, option in files:
        path = Path(path)
        if path.is_dir():
            return f"{option} {path}: is a folder"
        if in_place and path.exists() and not os.access(path, os.W_OK):
            return f"{option} {path}: not writable"
        parent = path.parent if str(path.parent) else Path(".")
        if parent not in probed:
            probed[parent] = folder_problem(parent, option)
        if probed[parent]:
            return f"{probed[parent]} (for {path})"
    return None


def root_problem(systems, proofs: Path) -> str | None:
    """Certificates name their spec relative to the folder holding `proofs`; `certify check` accepts
    only specs inside that folder, so a spec outside it is refused before the run (not PROVED, then rejected)."""
    root = proofs.resolve().parent
    for system in systems:
        spec = Path(system.spec_path).resolve()
        if not spec.is_relative_to(root):
            return (f"--proofs {proofs}: the spec {system.spec_path} is outside {root}, the parent of --proofs that "
                    f"certificates name their spec relative to (certify check would reject them); run from the "
                    f"spec's project, or pass --proofs PROJECT/proofs with the spec inside PROJECT")
    return None


@dataclass
class RunLog:
    """What a run has finished, for the message of an interrupted run."""

    finished: list[tuple[str, int]] = field(default_factory=list)
    current: str | None = None
    done: list[str] = field(default_factory=list)
    running: str | None = None

    def reset(self) -> None:
        self.finished, self.current, self.done, self.running = [], None, [], None

    def obligation(self, system: str, oid: str) -> None:
        if self.current != system:
            self.current, self.done, self.running = system, [], None
        if self.running is not None:
            self.done.append(self.running)
        self.running = oid

    def system_done(self, system: str, count: int) -> None:
        self.finished.append((system, count))
        self.current, self.done, self.running = None, [], None

    def summary(self) -> str:
        parts = [f"{name} ({count} obligation{'s' if count != 1 else ''})" for name, count in self.finished]
        text = "finished: " + (", ".join(parts) if parts else "no system")
        if self.current is not None:
            text += f"; interrupted in {self.current}"
            if self.running:
                text += f" during {self.running}"
            if self.done:
                text += f" after {', '.join(self.done)}"
        return text + "; every certificate on disk is complete (writes are atomic)"
