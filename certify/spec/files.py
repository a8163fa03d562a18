"""Reading an input file without trusting what the path names: only a regular file, and at most `limit` bytes.

A path may name a FIFO (opening it blocks until a writer comes), a device (/dev/zero never ends) or a huge file;
each is refused before its content is read, by the kernel's own reader (certify.kernel.read_regular: a
non-blocking open, fstat, at most limit + 1 bytes), so the loader and the kernel read spec files alike.  Errors
come back as InputFileError with a plain message (the callers turn them into their one-line messages, exit 2).
"""

from __future__ import annotations

from pathlib import Path


class InputFileError(OSError):
    """The file cannot serve as input: not a regular file, too large, or unreadable (strerror says which)."""


def read_input(path: str | Path, limit: int) -> bytes:
    """The bytes of the regular file at `path`; InputFileError when it is not one, holds more than `limit` bytes
    or cannot be read (FileNotFoundError when it does not exist)."""
    from certify.kernel import read_regular

    try:
        return read_regular(path, limit)
    except FileNotFoundError:
        raise
    except ValueError as exc:  # the reader's refusals: not a regular file, larger than the limit
        why = str(exc)
        raise InputFileError(0, f"file is {why}" if why.startswith("larger") else
                             f"{why} (an input file must be a regular file)") from None
    except OSError as exc:
        raise InputFileError(exc.errno, exc.strerror or str(exc)) from None
