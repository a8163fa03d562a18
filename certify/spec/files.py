"""Reading an input file without trusting what the path names: only a regular file, and at most `limit` bytes.

A path may name a FIFO (opening it blocks until a writer comes), a device (/dev/zero never ends) or a huge
file; each is refused before its content is read: the file is opened without blocking, checked to be a regular
file by fstat, and read up to limit + 1 bytes.  Errors come back as OSError with a plain message (the callers
turn them into their one-line messages, exit code 2).
"""

from __future__ import annotations

import os
import stat
from pathlib import Path


class InputFileError(OSError):
    """The file cannot serve as input: not a regular file, too large, or unreadable (strerror says which)."""


def read_input(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file at `path`; InputFileError when it is not one, holds more than `limit` bytes
    or cannot be read (FileNotFoundError when it does not exist)."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise
    except OSError as exc:
        raise InputFileError(exc.errno, exc.strerror or str(exc)) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise InputFileError(0, f"{kind} (an input file must be a regular file)")
        if info.st_size > limit:
            raise InputFileError(0, f"file is larger than {limit} bytes")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise InputFileError(0, f"file is larger than {limit} bytes")
        return b"".join(chunks)
    except InputFileError:
        raise
    except OSError as exc:
        raise InputFileError(exc.errno, exc.strerror or str(exc)) from None
    finally:
        os.close(fd)
