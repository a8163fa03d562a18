"""`certify sos`: certify polynomial claims with exact sum-of-squares certificates.

    certify sos nonnegative EXPR --vars x y [--where "g >= 0" ...] [--degree D] [--json] [--out PATH]
    certify sos lower-bound EXPR --vars x y [--where ...] [--degree D] [--json] [--out PATH]

PROVED or REFUTED only as certify.kernel.sos decides on the certificate's bytes (the verdict, the claim and the
lower bound all read from the checked certificate, which must state this command's claim; written only then); a
REFUTED point is re-evaluated exactly (or with arb balls); otherwise UNKNOWN with the reason.
Exit codes: 0 PROVED, 1 REFUTED, 2 usage error, 3 UNKNOWN, 4 internal error.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

EXIT = {"PROVED": 0, "REFUTED": 1, "UNKNOWN": 3}


def _variables(values, extra) -> list[str]:
    out = []
    for v in list(values) + list(extra):
        out += [p for p in v.replace(",", " ").split() if p]
    return out


def _usage(message: str):
    click.echo(f"certify sos: {message}", err=True)
    sys.exit(2)


def _write(env: dict, out: str | None) -> str:
    """Store the certificate: atomically for a file path; streamed for a device or FIFO (--out /dev/null)."""
    from certify import certificates

    path = Path(out) if out else Path("proofs") / "adhoc" / f"{env['obligation']}-{env['spec_sha256'][:16]}.json"
    try:
        if path.exists() and not path.is_file():
            if path.is_dir():
                _usage(f"--out {str(path)!r} is a folder")
            with open(path, "wb") as stream:  # never rename over a device
                stream.write(certificates.canonical_bytes(env))
        else:
            certificates.write(path, env)
    except (OSError, certificates.WriteError) as exc:
        _usage(f"cannot write the certificate to {str(path)!r}: {getattr(exc, 'strerror', None) or exc}")
    return path.as_posix()


def _recheck(env: dict, obligation: str, claim: dict) -> tuple[bool, str, dict]:
    """Let the kernel decide on the bytes that will be written (re-read as JSON, not taken from memory): (accepted,
    the kernel's words, the re-read certificate).  Accepted only for this command's obligation and the claim the user
    stated (expression, variables, constraints; a lower bound is the certificate's, which the kernel checked)."""
    from certify import certificates
    from certify.kernel.sos import check

    read = json.loads(certificates.canonical_bytes(env))
    stated = read.get("evidence", {}).get("claim") if isinstance(read.get("evidence"), dict) else None
    if read.get("obligation") != obligation or not isinstance(stated, dict) or \
            {k: v for k, v in stated.items() if k != "lower_bound"} != claim:
        return False, "the certificate is not of the claim stated here", read
    ok, msg = check(read, None)
    return ok, msg, read


def _guarded(run):
    """Run the engine; a program beyond the size caps is a usage error, any other failure exit 4, never a verdict."""
    from certify.engines.sos.program import TooLarge

    try:
        return run()
    except SystemExit:
        raise
    except TooLarge as exc:
        _usage(f"refused before building the SDP: {exc}")
    except Exception as exc:  # the engine is untrusted search: report, do not conclude
        click.echo(f"certify sos: internal error ({type(exc).__name__}: {exc})", err=True)
        sys.exit(4)


def _report(result: dict, as_json: bool):
    if as_json:
        click.echo(json.dumps(result, sort_keys=True))
    else:
        line = f"{result['verdict']}: {result['detail']}"
        if result.get("lower_bound") is not None:
            line += f"\nlower bound: {result['lower_bound']}"
        if result.get("witness"):
            w = result["witness"]
            line += "\nwitness: " + ", ".join(f"{k} = {v}" for k, v in w["point"].items())
        if result.get("certificate"):
            line += f"\ncertificate: {result['certificate']}"
        click.echo(line)
    sys.exit(EXIT[result["verdict"]])


def _claim(expr: str, variables, extra, where):
    from certify.engines.sos.polys import ClaimError, read_claim

    try:
        return read_claim(expr, _variables(variables, extra), tuple(where))
    except ClaimError as exc:
        _usage(str(exc))


def _degree(degree):
    if degree is not None and not 0 <= degree <= 40:
        _usage(f"--degree {degree}: expected an integer in [0, 40]")
    return degree


@click.group("sos")
def sos():
    """Exact sum-of-squares certificates for polynomial claims."""


_common = [
    click.argument("expr"),
    click.argument("more_vars", nargs=-1, metavar="[VARS]..."),
    click.option("--vars", "variables", multiple=True, required=True,
                 help="the variables: --vars x y (or x,y)"),
    click.option("--where", multiple=True, help='a constraint "lhs >= rhs", "lhs <= rhs" or "lhs == rhs"'),
    click.option("--degree", type=int, default=None, help="degree of the certificate (default: the least even one)"),
    click.option("--json", "as_json", is_flag=True, help="print one JSON object"),
    click.option("--out", type=str, default=None, help="certificate path (default proofs/adhoc/...)"),
]


def _options(f):
    for deco in reversed(_common):
        f = deco(f)
    return f


@sos.command("nonnegative")
@_options
def nonnegative(expr, more_vars, variables, where, degree, as_json, out):
    """Prove EXPR >= 0 on the set given by --where, or refute it with a point."""
    from certify.engines.sos.claims import prove_nonnegative

    claim = _claim(expr, variables, more_vars, where)
    ev = _guarded(lambda: prove_nonnegative(claim, _degree(degree)))
    result = {"verdict": "UNKNOWN", "detail": ev.reason, "certificate": None, "witness": None,
              "claim": claim.text()}
    if ev.certificate is not None:
        ok, msg, read = _recheck(ev.certificate, "sos.nonnegative", claim.text())
        if ok and read.get("verdict") in ("PROVED", "REFUTED"):  # the verdict of the checked certificate
            result.update(verdict=read["verdict"], detail=msg, certificate=_write(ev.certificate, out))
            if read["verdict"] == "REFUTED":
                result["witness"] = {"point": read["evidence"]["point"], "coords": list(claim.variables)}
        else:
            result["detail"] = f"the kernel rejected the certificate: {msg}"
    _report(result, as_json)


@sos.command("lower-bound")
@_options
def lower_bound(expr, more_vars, variables, where, degree, as_json, out):
    """Certify a rational lower bound of EXPR on the set given by --where."""
    from certify.engines.sos.claims import certify_lower_bound

    claim = _claim(expr, variables, more_vars, where)
    ev, bound = _guarded(lambda: certify_lower_bound(claim, _degree(degree)))
    result = {"verdict": "UNKNOWN", "detail": ev.reason, "certificate": None, "lower_bound": None,
              "claim": claim.text()}
    if ev.certificate is not None:
        ok, msg, read = _recheck(ev.certificate, "sos.lower_bound", claim.text())
        checked = read.get("evidence", {}).get("claim", {}).get("lower_bound") if ok else None
        if ok and read.get("verdict") == "PROVED" and isinstance(checked, str):
            result.update(verdict="PROVED", detail=msg, certificate=_write(ev.certificate, out), lower_bound=checked)
        else:
            result["detail"] = f"the kernel rejected the certificate: {msg}"
    _report(result, as_json)
