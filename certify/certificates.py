"""Certificate files: the envelope of docs/certificates.md and canonical JSON bytes."""

from __future__ import annotations

import contextlib
import os
import secrets
from pathlib import Path

from certify import __version__
from certify.kernel.boxes import canonical_bytes  # the one canonical writer

FORMAT = 1


def envelope(system, obligation: str, claim: str, method: str, evidence: dict, root: Path) -> dict:
    return {
        "format": FORMAT,
        "certify_version": __version__,
        "system": system.name,
        "spec_path": spec_path_for(system.spec_path, root),
        "spec_sha256": system.spec_sha256,
        "obligation": obligation,
        "verdict": claim,
        "method": method,
        "evidence": evidence,
    }


def spec_path_for(spec_path: str, root: Path) -> str:
    """The spec's path relative to `root` (the folder holding proofs/), POSIX, or absolute."""
    spec = Path(spec_path).resolve()
    try:
        return spec.relative_to(root.resolve()).as_posix()
    except ValueError:
        rel = os.path.relpath(spec, root.resolve())
        return Path(rel).as_posix()


def certificate_path(proofs: Path, system_name: str, obligation: str) -> Path:
    return proofs / system_name / f"{obligation}.json"


class WriteError(Exception):
    """A certificate that could not be written (read-only or full file system, a file size limit...)."""


def write(path: Path, cert: dict) -> None:
    """Write atomically: a temp file with a unique name in the same folder, fsync, then rename.

    Concurrent writers never share a temp file; a reader sees the old bytes or the new ones; on
    any failure (or an interrupt) the temp file is removed and the old certificate is untouched.
    """
    data = canonical_bytes(cert)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        if path.is_file() and not path.is_symlink() and path.stat().st_size == len(data) and path.read_bytes() == data:
            return
        tmp = path.parent / f".{path.name}.{os.getpid()}.{secrets.token_hex(6)}.tmp"
        fd = os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
    except OSError as exc:
        raise WriteError(f"cannot write the certificate {path}: {exc.strerror or exc}") from None
    try:
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(fd, view):]
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, path)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):
            raise WriteError(f"cannot write the certificate {path}: {exc.strerror or exc}") from None
        raise
    with contextlib.suppress(OSError):  # make the rename itself durable
        dirfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dirfd)
        finally:
            os.close(dirfd)
