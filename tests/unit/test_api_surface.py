"""The public surface of `import certify`: exactly the issue's names, documented, typed, and light to import."""

from __future__ import annotations

import inspect
import subprocess
import sys
import tomllib
from pathlib import Path

import certify

ROOT = Path(__file__).resolve().parents[2]
DOC = (ROOT / "docs" / "api.md").read_text()
NAMES = {"load_spec", "spec_from_dict", "SpecError", "check_system", "check_certificates", "simulate",
         "Report", "Result"}


def test_the_package_exports_exactly_the_api():
    assert set(certify.__all__) == NAMES
    public = {n for n in dir(certify) if not n.startswith("_") and not inspect.ismodule(getattr(certify, n))}
    assert public == NAMES


def test_the_signatures_are_those_users_call():
    sig = inspect.signature(certify.check_system)
    assert [(p.name, p.default) for p in list(sig.parameters.values())[:5]] == [
        ("system", inspect.Parameter.empty), ("only", None), ("proofs", "proofs"), ("seed", 0), ("samples", None)]
    assert list(inspect.signature(certify.spec_from_dict).parameters) == ["data", "name"]
    assert inspect.signature(certify.spec_from_dict).parameters["name"].default == "<dict>"
    assert list(inspect.signature(certify.simulate).parameters)[:3] == ["system", "runs", "seed"]
    err = certify.SpecError("f.toml", "[navigation] k", "must be an integer >= 1", 0)
    assert (err.key, err.value, err.message) == ("[navigation] k", 0, "must be an integer >= 1")


def test_every_function_and_parameter_is_documented():
    for name in NAMES:
        assert f"`{name}" in DOC or f"certify.{name}" in DOC, name
        obj = getattr(certify, name)
        if inspect.isfunction(obj):
            for param in inspect.signature(obj).parameters:
                assert param in DOC, (name, param)
            assert obj.__doc__, name


def test_the_package_is_typed():
    assert (ROOT / "certify" / "py.typed").is_file()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "py.typed" in data["tool"]["setuptools"]["package-data"]["certify"]
    for name in ("check_system", "spec_from_dict", "load_spec", "check_certificates", "simulate"):
        hints = inspect.signature(getattr(certify, name)).return_annotation
        assert hints is not inspect.Signature.empty, name


def test_importing_the_kernel_loads_no_numerics():
    """The API loads on first use: `import certify.kernel` (and the CLI's start) stay free of numpy and sympy."""
    code = "import sys, certify, certify.kernel; print(sorted({'numpy', 'sympy', 'scipy'} & set(sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "[]"
