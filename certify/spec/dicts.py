"""Specs built in code: a dict of tables is written as canonical TOML and validated as a spec file is.

`spec_from_dict` runs the loader's own validation (certify.spec.loader) on what tomllib
reads back from the canonical text, so a dict is accepted, normalised and refused exactly
as the same tables in a file; the message names the key (`[navigation] k`) where a file's
names the line.  The returned Spec's sha256 is the hash of the canonical bytes, which is
what certificates about it record and what the kernel re-reads (see `CanonicalSpec`).
"""

from __future__ import annotations

import hashlib
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, replace

from certify.spec.errors import SpecError
from certify.spec.loader import MAX_SPEC_BYTES, Spec, _validate
from certify.spec.writer import TomlValueError, key_path, to_toml

HEADER = ("# A certify spec built from a Python dict (certify.spec_from_dict), in canonical TOML.\n"
          "# Certificates next to this file were made for these exact bytes.\n\n")


@dataclass(frozen=True)
class CanonicalSpec:
    """The validated Spec (path = the name given) and the bytes its sha256 is the hash of."""

    spec: Spec
    data: bytes


def canonical_spec(data: Mapping, name: str = "<dict>") -> CanonicalSpec:
    """Validate `data` as a spec; raise SpecError (file = `name`, no line) on anything off-contract."""
    if not isinstance(data, Mapping):
        raise SpecError(name, "", f"expected a dict of tables, got {type(data).__name__}")
    try:
        text = HEADER + to_toml(data)
        encoded = text.encode("utf-8")
        if len(encoded) > MAX_SPEC_BYTES:
            raise SpecError(name, "", f"the spec's TOML text is larger than {MAX_SPEC_BYTES} bytes")
        raw = tomllib.loads(text)
    except TomlValueError as exc:
        raise SpecError(name, key_path(exc.path), exc.message, exc.value) from None
    except RecursionError:  # a list inside itself, or nesting past tomllib's limit (as the loader says)
        raise SpecError(name, "", "not valid TOML for a spec: values nest too deeply") from None
    # no text for the loader to locate keys in: its messages then name the key, not a line
    spec = _validate(name, "", hashlib.sha256(encoded).hexdigest(), raw)
    return CanonicalSpec(spec, encoded)


def with_text(spec: Spec, data: bytes, path: str | None = None) -> Spec:
    """The same Spec carrying its canonical text (for the report's spec listing) and, once written, its file."""
    return replace(spec, text=data.decode("utf-8"), path=spec.path if path is None else path)
