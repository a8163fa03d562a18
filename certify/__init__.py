"""certify: certificates for hierarchical (switched) controllers built on navigation functions.

The pipeline (one direction): spec (TOML) -> System -> obligations -> engines ->
certificate -> kernel -> verdict -> report.  Only `certify.kernel` may say PROVED.

The Python API (docs/api.md) is what this package exports; everything else is private:

    system = certify.load_spec("systems/unicycle.toml")    # or certify.spec_from_dict({...})
    report = certify.check_system(system, only=["navigation.morse"])
    report["navigation.morse"].verdict, report.exit_code, report.to_json()
    certify.check_certificates("proofs")                    # certify check
    certify.simulate(system, runs=100, seed=0)              # certify simulate

The names load lazily, so `import certify.kernel` stays free of numpy, scipy and sympy.
"""

import importlib as _importlib
import typing as _typing

__version__ = "0.1.0"

__all__ = ["Report", "Result", "SpecError", "check_certificates", "check_system", "load_spec", "simulate",
           "spec_from_dict"]

_HOMES = {"SpecError": "certify.spec.errors"}

if _typing.TYPE_CHECKING:
    from certify.api import Report, Result, check_certificates, check_system, load_spec, simulate, spec_from_dict
    from certify.spec.errors import SpecError


def __getattr__(name: str):
    if name not in __all__:
        raise AttributeError(f"module 'certify' has no attribute {name!r}")
    value = getattr(_importlib.import_module(_HOMES.get(name, "certify.api")), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
