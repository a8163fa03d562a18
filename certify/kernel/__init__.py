"""The trusted kernel: the only code that turns a certificate into PROVED (or a certified REFUTED).

Standard library and python-flint only; it re-derives every claim from the spec file with its own reader.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import time
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from flint import ctx

from certify.kernel.balls import CPU_DEADLINE, DomainError, OutOfTime
from certify.kernel.boxes import CertError, canonical_bytes, rational
from certify.kernel.checkers import CHECKERS
from certify.kernel.spec import SpecError, read_spec
from certify.kernel.witness import Refuted, Witnessed

ADHOC = ("sos.nonnegative", "sos.lower_bound")  # the claims of `certify sos`, checked without a spec
PRECISION = 128  # bits of the arb balls; enclosures are rigorous at any precision
ENVELOPE = {"format", "certify_version", "system", "spec_path", "spec_sha256", "obligation", "verdict", "method",
            "evidence"}
_NUMBER_LIKE = re.compile(r"[ \t]*[-+]?[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?([ \t]*/[ \t]*[-+]?[0-9]+)?[ \t]*")

__all__ = ["KernelVerdict", "Witnessed", "check_certificate", "check_file", "canonical_bytes", "CHECKERS"]


@dataclass(frozen=True)
class KernelVerdict:
    """ACCEPTED (then `verdict` is the certificate's claim), REJECTED, STALE, or OUT_OF_TIME (only under a caller's
    CPU-time cap), with a "RULE: reason".  An accepted REFUTED certificate carries the witness its checker
    established (certify.kernel.witness); every other verdict carries none."""

    path: str
    system: str
    obligation: str
    status: str
    verdict: str | None
    reason: str
    witness: Witnessed | None = None


def _adhoc(cert: dict) -> bool:
    """An ad hoc sums-of-squares claim: no spec; spec_sha256 is the hash of evidence.claim (sos.py checks it)."""
    return cert.get("system") == "adhoc" and cert.get("method") == "sos" and cert.get("spec_path") is None


def _envelope(cert) -> None:
    """Exactly the nine keys, format 1, strings, a verdict; every number-like evidence string canonical."""
    if not isinstance(cert, dict) or set(cert) != ENVELOPE:
        found = sorted(cert) if isinstance(cert, dict) else type(cert).__name__
        raise CertError("envelope", f"expected the keys {sorted(ENVELOPE)}, found {found}")
    if type(cert["format"]) is not int or cert["format"] != 1:
        raise CertError("envelope", f"format {cert['format']!r:.20} is not 1")
    for key in ENVELOPE - {"format", "evidence"}:
        if not isinstance(cert[key], str) and not (key == "spec_path" and _adhoc(cert)):
            raise CertError("envelope", f"{key} is not a string")
    if cert["verdict"] not in ("PROVED", "REFUTED") or not isinstance(cert["evidence"], dict):
        raise CertError("envelope", f"verdict {cert['verdict']!r:.20} is not PROVED or REFUTED, or no evidence object")
    stack, seen = [cert["evidence"]], set[str]()
    while stack:
        item = stack.pop()
        if isinstance(item, (dict, list)):
            stack.extend(item.values() if isinstance(item, dict) else item)
        elif isinstance(item, str) and item not in seen and _NUMBER_LIKE.fullmatch(item):
            rational(item, "evidence")
            seen.add(item)


def _verdict(cert, path: str, status: str, reason: str, witness: Witnessed | None = None) -> KernelVerdict:
    def get(key: str) -> str:
        value = cert.get(key) if isinstance(cert, dict) else None
        return value if isinstance(value, str) else ""

    return KernelVerdict(path, get("system"), get("obligation"), status, get("verdict") if status == "ACCEPTED" else None,
                         reason, witness)


def _check(cert: dict, spec_bytes: bytes | None) -> tuple[str, Witnessed | None]:
    """The checker's summary, and the witness it established for a REFUTED claim (exactly then, or REJECTED)."""
    spec = None if _adhoc(cert) else read_spec(spec_bytes or b"")
    if spec is not None and cert["system"] != spec.name:
        raise CertError("envelope", f"system {cert['system']!r:.40} is not the spec's {spec.name!r}")
    checker = CHECKERS.get((cert["obligation"], cert["method"]))
    if checker is None:
        raise CertError("envelope", f"no checker for obligation {cert['obligation']!r:.60} with method "
                        f"{cert['method']!r:.20}")
    if spec is None and cert["obligation"] not in ADHOC:
        raise CertError("envelope", f"{cert['obligation']} is re-derived from a spec; none was given")
    out = checker(cert, spec)
    summary, witness = (out.summary, out.witness) if isinstance(out, Refuted) else (out, None)
    if (witness is None) != (cert["verdict"] == "PROVED"):
        raise CertError("kernel", f"the checker of a {cert['verdict']} claim returned {'no ' if witness is None else 'a '}"
                        "witness")
    return summary, witness


def check_certificate(cert: dict, spec_bytes: bytes | None, path: str = "", cpu_seconds: float | None = None
                      ) -> KernelVerdict:
    """Check one certificate against the bytes of its spec file (None for an ad hoc claim).

    cpu_seconds: a CPU-time cap for this re-check (the pipeline's budget of the whole obligation); past it the
    status is OUT_OF_TIME, never ACCEPTED.  None (what `certify check` uses): no cap."""
    token = CPU_DEADLINE.set(None if cpu_seconds is None else time.process_time() + max(cpu_seconds, 0.0))
    try:
        _envelope(cert)
        actual = None if _adhoc(cert) else hashlib.sha256(spec_bytes or b"").hexdigest()
        if actual is not None and cert["spec_sha256"] != actual:
            return _verdict(cert, path, "STALE", f"stale: spec_sha256 {cert['spec_sha256'][:16]:.16}... is not the"
                                                 f" spec's {actual[:16]}...: re-run `certify run {cert['spec_path']}`")
        with ctx.workprec(PRECISION):
            summary, witness = _check(cert, spec_bytes)
        return _verdict(cert, path, "ACCEPTED", f"{cert['obligation']}: {summary}", witness)
    except CertError as err:
        return _verdict(cert, path, "REJECTED", str(err))
    except (SpecError, DomainError) as err:
        return _verdict(cert, path, "REJECTED", f"{'spec' if isinstance(err, SpecError) else 'domain'}: {err}")
    except (ValueError, ArithmeticError) as err:  # exact arithmetic refused the evidence (a zero divisor, ...)
        return _verdict(cert, path, "REJECTED", f"evidence: {type(err).__name__}: {err}")
    except (KeyError, TypeError, AttributeError, IndexError) as err:
        return _verdict(cert, path, "REJECTED", f"format: malformed evidence ({type(err).__name__}: {err})")
    except OutOfTime as err:
        return _verdict(cert, path, "OUT_OF_TIME", str(err))
    except RecursionError:
        return _verdict(cert, path, "REJECTED", "kernel: an expression is too deeply nested for the checker")
    except Exception as err:  # a kernel fault must never turn into an acceptance
        return _verdict(cert, path, "REJECTED", f"kernel: internal error {type(err).__name__}: {err}")
    finally:
        CPU_DEADLINE.reset(token)


def _no_duplicates(pairs):
    out = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _no_constant(name):
    raise ValueError(f"{name} is not a JSON number")


MAX_CERTIFICATE_BYTES = 256 << 20
MAX_SPEC_BYTES = 1_000_000  # the loader's cap: no certificate exists for a larger spec


def read_regular(path, cap: int) -> bytes:
    """The bytes of a regular file of at most `cap` bytes; never blocks on a FIFO, never reads a device."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError("not a regular file")
        if info.st_size > cap:
            raise ValueError(f"larger than {cap} bytes")
        data = os.read(fd, cap + 1)
        while len(data) <= cap and (more := os.read(fd, cap + 1 - len(data))):
            data += more
        if len(data) > cap:
            raise ValueError(f"larger than {cap} bytes")
        return data
    finally:
        os.close(fd)


def check_file(path, root=None) -> KernelVerdict:
    """Check proofs/<system>/<obligation>.json; spec_path is resolved against `root` (default: the folder of proofs/).

    The file must be canonical JSON in its own place; a missing spec or an unreadable certificate is REJECTED.
    Only regular files are read (with a size cap), and the default root is found from the path as given,
    not through symlinks: a certificate linked in from another project is checked against this project's spec.
    """
    path = Path(path)
    shown = str(path)
    try:
        data = read_regular(path, MAX_CERTIFICATE_BYTES)
        cert = json.loads(data.decode("ascii"), object_pairs_hook=_no_duplicates, parse_constant=_no_constant)
        canonical = isinstance(cert, dict) and canonical_bytes(cert) == data
    except (OSError, ValueError, RecursionError) as err:  # deep nesting: the decoder's recursion limit
        return KernelVerdict(shown, "", "", "REJECTED", None, f"format: cannot read the certificate: {err}"[:200])
    reject = lambda reason: _verdict(cert, shown, "REJECTED", reason)  # noqa: E731
    if not isinstance(cert, dict):
        return reject("format: the certificate is not a JSON object")
    if not canonical:
        return reject("format: the file is not in canonical JSON form")
    if root is None:
        proofs = next((p for p in Path(os.path.abspath(path)).parents if p.name == "proofs"), None)
        if proofs is None:
            return reject("envelope: the file is not inside a proofs/ folder (certify check --root ROOT names "
                          "the folder its spec path is relative to)")
        root = proofs.parent
    system, obligation, spec_path = (cert.get(k) for k in ("system", "obligation", "spec_path"))
    if _adhoc(cert):
        expected = f"{obligation}-{str(cert.get('spec_sha256'))[:16]}.json"
        if path.name != expected or path.parent.name != "adhoc":
            return reject(f"envelope: an ad hoc certificate stored as {path.name}, not adhoc/{expected}")
        return check_certificate(cert, None, shown)
    if path.name != f"{obligation}.json" or path.parent.name != system:
        return reject(f"envelope: a certificate for {system}/{obligation} stored as {path.parent.name}/{path.name}")
    if (not isinstance(spec_path, str) or "\\" in spec_path or "\0" in spec_path or not spec_path
            or PurePosixPath(spec_path).is_absolute()):
        return reject(f"envelope: spec_path {spec_path!r:.60} is not a relative POSIX path")
    try:
        target = (Path(root) / PurePosixPath(spec_path)).resolve()
    except (OSError, RuntimeError) as err:  # a symlink loop
        return reject(f"envelope: cannot resolve the spec path {spec_path!r:.60}: {err}"[:200])
    if not target.is_relative_to(Path(root).resolve()):
        return reject(f"envelope: spec_path {spec_path!r:.60} leaves the project folder")
    try:
        spec_bytes = read_regular(target, MAX_SPEC_BYTES)
    except OSError as err:
        return reject(f"envelope: cannot read the spec {spec_path}: {err.strerror}")
    except ValueError as err:
        return reject(f"envelope: cannot read the spec {spec_path}: {err}")
    return check_certificate(cert, spec_bytes, shown)
