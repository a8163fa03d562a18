"""Loading and validating system specs (the TOML contract of SPEC_FORMAT.md)."""

from certify.spec.errors import SpecError
from certify.spec.loader import Spec, load_spec

__all__ = ["Spec", "SpecError", "load_spec"]
