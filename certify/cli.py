"""The command line: certify run | check | simulate | report | sos.

Exit codes (SPEC_FORMAT.md): 0 everything PROVED (or the simulation met its bar),
1 something REFUTED, 2 usage or spec error (one message, no traceback), 3 something
UNKNOWN and nothing REFUTED, 4 internal error.
"""

from __future__ import annotations

import contextlib
import difflib
import importlib
import json
import sys
import traceback
from pathlib import Path

import click

from certify import __version__
from certify.faults import RunLog


class FiniteFloat(click.FloatRange):
    """A float option in a range that also refuses nan and inf (click's FloatRange lets nan through: every comparison
    with it is false)."""

    def convert(self, value, param, ctx):
        import math

        number = super().convert(value, param, ctx)
        if not math.isfinite(number):
            self.fail(f"{value!r} is not a finite number.", param, ctx)
        return number


EXIT_OK, EXIT_REFUTED, EXIT_USAGE, EXIT_UNKNOWN, EXIT_INTERNAL = 0, 1, 2, 3, 4
RUN_LOG = RunLog()  # what `certify run` finished, for the message of an interrupt


class UsageFailure(click.ClickException):
    exit_code = EXIT_USAGE

    def show(self, file=None):
        click.echo(f"certify: {self.message}", err=True)


def _load_all(specs):
    """Load every spec before anything runs: bad input executes and writes nothing."""
    from certify.spec.errors import SpecError
    from certify.system import load_system

    systems, errors = [], []
    for path in specs:  # every file's error at once (a file stops at its first: later keys may depend on it)
        try:
            systems.append(load_system(path))
        except SpecError as exc:
            errors.append(str(exc))
    if errors:
        raise UsageFailure("\ncertify: ".join(errors))
    names = [s.name for s in systems]
    for name in set(names):
        if names.count(name) > 1:
            raise UsageFailure(f"two specs share the system name {name!r}; proofs/ and reports/ need distinct names")
    return systems


def _check_ids(only) -> tuple[str, ...]:
    """The --only ids, each once in the order given; an unknown id is a usage error."""
    from certify.obligations import IDS

    for oid in only:
        if oid not in IDS:
            close = difflib.get_close_matches(oid, IDS, n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise UsageFailure(f"--only {oid}: unknown obligation id{hint}; known ids: {', '.join(IDS)}")
    return tuple(dict.fromkeys(only))


class _Group(click.Group):
    def main(self, args=None, prog_name=None, **extra):
        """click's main, with a usage error as one line on stderr (exit 2) instead of a usage block; with
        standalone_mode=False the caller gets click's exceptions and return value, as from click."""
        if not extra.pop("standalone_mode", True):
            return super().main(args, prog_name, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, standalone_mode=False, **extra)
        except click.UsageError as exc:
            if type(exc).__name__ == "NoArgsIsHelpError":  # no arguments at all: the help is the message
                click.echo(exc.format_message(), err=True)
                sys.exit(exc.exit_code)
            where = getattr(exc, "certify_command", None) or (exc.ctx.command_path if exc.ctx else "certify")
            click.echo(f"{where}: {exc.format_message()} (see {where} --help)", err=True)
            sys.exit(exc.exit_code)
        except click.ClickException as exc:
            click.echo(f"certify: {exc.format_message()}", err=True)
            sys.exit(exc.exit_code)
        except click.Abort:
            click.echo("certify: aborted", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)

    def invoke(self, ctx):
        from certify.faults import EXIT_INTERRUPTED, escape_unencodable_output

        escape_unencodable_output()
        try:
            return super().invoke(ctx)
        except click.UsageError as exc:
            if ctx.invoked_subcommand and (exc.ctx is None or exc.ctx is ctx):  # raised parsing the subcommand
                exc.certify_command = f"{ctx.command_path} {ctx.invoked_subcommand}"
            raise
        except KeyboardInterrupt:
            done = f"; {RUN_LOG.summary()}" if ctx.invoked_subcommand == "run" else ""
            click.echo(f"certify: interrupted (Ctrl-C){done}", err=True)
            sys.exit(EXIT_INTERRUPTED)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="certify")
def main():
    """Certify hierarchical switched controllers built on navigation functions."""


def engine_options(command):
    """The options every command that runs the pipeline shares (run, report)."""
    for option in reversed([
        click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Sampling seed."),
        click.option("--samples", type=click.IntRange(min=16, max=10_000_000), default=20000, show_default=True,
                     help="Sample budget of the falsification pass."),
        click.option("--proofs", type=click.Path(file_okay=False), default="proofs", show_default=True,
                     help="Folder of certificates (its parent is the root for spec paths)."),
        click.option("--seconds", type=FiniteFloat(min=0.1), default=60.0, show_default=True,
                     help="Time budget per proof engine call (running out gives UNKNOWN and no certificate; "
                          "a certificate that is written does not depend on it)."),
        click.option("--max-boxes", type=click.IntRange(min=1), default=200_000, show_default=True,
                     help="Box budget per branch and bound."),
    ]):
        command = option(command)
    return command


def _remember_quiet(ctx, param, value):
    if value:
        from certify.ui import QUIET_KEY

        ctx.meta[QUIET_KEY] = True


def terminal_options(command):
    """--quiet and --debug, which every command takes (neither changes any result)."""
    command = click.option("--debug", is_flag=True, expose_value=False,
                           help="On an internal error (exit 4) also print the traceback "
                                "(as CERTIFY_DEBUG=1 does).")(command)
    return click.option("-q", "--quiet", is_flag=True, expose_value=False, callback=_remember_quiet,
                        help="No progress on stderr (there is none either when stderr is not a terminal).")(command)


def check_scheduler(executor: str, scheduler: str | None) -> None:
    """--scheduler only with --executor dask (a usage error, before anything is read or run)."""
    if scheduler and executor != "dask":
        raise UsageFailure(f"--scheduler {scheduler}: needs --executor dask")


def entered_executor(executor: str, workers: int, scheduler: str | None):
    """The entered Executor of --executor/--workers/--scheduler; a usage error (exit 2, nothing run) when the
    cluster cannot be reached."""
    from certify.sweep.executors import Executor, ExecutorError

    try:
        return Executor(executor, workers, scheduler).__enter__()
    except ExecutorError as exc:
        raise UsageFailure(str(exc)) from None


RUN_EXIT_CODES = """\b
Exit codes: 0 every obligation PROVED; 1 something REFUTED; 2 usage or spec
error (nothing runs, nothing is written); 3 something UNKNOWN and nothing
REFUTED; 4 internal error."""


@main.command(epilog=RUN_EXIT_CODES)
@click.argument("specs", nargs=-1, required=True, type=click.Path(dir_okay=False))
@click.option("--only", multiple=True, metavar="ID", help="Check only these obligation ids (repeatable).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
@engine_options
@click.option("--reproducible", is_flag=True, help="Report 0.0 seconds so the JSON bytes depend on spec and seed only.")
@click.option("--junit", type=click.Path(dir_okay=False), default=None, help="Also write a JUnit XML file.")
@click.option("--github", is_flag=True, help="Print GitHub workflow-command annotations for failures.")
@click.option("--executor", type=click.Choice(["local", "dask"]), default="local", show_default=True,
              help="Where automaton.progress's subtrees are grown: local (this process, or --workers processes) "
                   "or a dask.distributed cluster; the certificate and verdict are the same, checked here.")
@click.option("--scheduler", default=None, metavar="ADDRESS",
              help="Dask scheduler address (tcp://host:8786); without it --executor dask starts a LocalCluster.")
@click.option("--workers", type=click.IntRange(min=1, max=1024), default=1, show_default=True,
              help="Worker processes of the local pool or LocalCluster (1 with local: in this process).")
@terminal_options
def run(specs, only, as_json, seed, samples, proofs, seconds, max_boxes, reproducible, junit, github, executor,
        scheduler, workers):
    """Check every obligation of each SPEC; PROVED only after the kernel's re-check."""
    only = _check_ids(only)
    check_scheduler(executor, scheduler)
    if junit is not None and not junit.strip():
        raise UsageFailure("--junit '': an empty path; name the JUnit XML file to write")
    systems = _load_all(specs)
    _check_outputs(systems, Path(proofs), junit, only)
    # where a search's pieces grow (automaton.progress's subtrees); None: in this process, one after the other
    pieces = None if executor == "local" and workers == 1 else entered_executor(executor, workers, scheduler)
    RUN_LOG.reset()
    from certify import pipeline
    from certify.obligations import IDS
    from certify.ui import Progress, print_table

    outputs, codes = [], []
    with contextlib.ExitStack() as stack, Progress(enabled=not as_json, total=len(systems) * len(only or IDS)) as bar:
        if pieces is not None:
            stack.callback(pieces.__exit__)
        for system in systems:
            options = pipeline.RunOptions(samples=samples, seed=seed, proofs=Path(proofs), seconds=seconds,
                                          max_boxes=max_boxes, only=tuple(only), progress=_logged(bar.obligation),
                                          box_progress=bar.boxes, map=None if pieces is None else pieces.map_ordered)
            results = _guard(lambda system=system, options=options: pipeline.run_system(system, options))
            RUN_LOG.system_done(system.name, len(results))
            codes.append(pipeline.exit_code(results))
            outputs.append((system, results))
    if as_json:
        # one shape for one spec or many: "systems" (one object per spec) and the combined "exit_code"; with one
        # spec the contract's keys (system, spec_sha256, obligations) stand at the top level too
        systems_json = [pipeline.to_json(s, r, reproducible) for s, r in outputs]
        obj = dict(systems_json[0]) if len(systems_json) == 1 else {}
        obj.update({"systems": systems_json, "exit_code": _combine(codes)})
        click.echo(json.dumps(obj, indent=2, sort_keys=False))
    else:
        for system, results in outputs:
            print_table(system, results)
    if junit:
        from certify.report.junit import write_junit

        try:
            write_junit(Path(junit), outputs, reproducible=reproducible)
        except OSError as exc:
            raise UsageFailure(f"--junit {junit}: cannot write ({exc.strerror or exc})") from None
    if github:
        from certify.report.github import annotations

        for line in annotations(outputs):
            click.echo(line)
    _note_root(Path(proofs), [r.certificate for _, results in outputs for r in results if r.certificate])
    sys.exit(_combine(codes))


def _note_root(proofs: Path, written: list[str]) -> None:
    """Certificates outside a folder named proofs check only when `certify check` is told their root: say how.
    A certificate is inside one when a folder on its absolute path (as given, not through symlinks: the
    kernel's rule) is named proofs."""
    import os
    import shlex

    if not any(all(p.name != "proofs" for p in Path(os.path.abspath(c)).parents) for c in written):
        return
    root = Path(os.path.abspath(proofs)).parent.as_posix()
    click.echo(f"certify: note: the certificates are in {proofs.as_posix()}, not in a folder named proofs; check "
               f"them with `certify check {shlex.quote(proofs.as_posix())} --root {shlex.quote(root)}`", err=True)


def _combine(codes) -> int:
    if EXIT_REFUTED in codes:
        return EXIT_REFUTED
    if EXIT_UNKNOWN in codes:
        return EXIT_UNKNOWN
    return EXIT_OK


def _check_outputs(systems, proofs: Path, junit, only=(), files=(), in_place=(), root: bool = True,
                   names=()) -> None:
    """Exit 2 before anything runs when the outputs cannot be written or could not be checked: the spec
    inside the project (`root`), --proofs, the certificate of each system (and of each of `names`: systems not
    loaded yet, a sweep's variants) and obligation to run (`only`, else every one), --junit, `files` ((path,
    option) pairs replaced atomically: reports, sweep variants) and `in_place` (pairs written in place: sweep
    summaries)."""
    from certify.certificates import certificate_path
    from certify.faults import file_problem, folder_problem, outputs_problem, root_problem
    from certify.obligations import IDS

    certificates = [(certificate_path(proofs, name, oid), "--proofs") for name in [*(s.name for s in systems), *names]
                    for oid in (only or IDS)]
    problem = ((root and root_problem(systems, proofs)) or (junit and file_problem(Path(junit), "--junit"))
               or folder_problem(proofs, "--proofs") or outputs_problem([*certificates, *files])
               or outputs_problem(in_place, in_place=True))
    if problem:
        raise UsageFailure(problem)


def _logged(progress):
    def both(system: str, oid: str) -> None:
        RUN_LOG.obligation(system, oid)
        progress(system, oid)
    return both


def _guard(thunk):
    from certify.certificates import WriteError

    try:
        return thunk()
    except KeyboardInterrupt:
        raise
    except WriteError as exc:  # the environment, not the program: a full or read-only file system
        raise UsageFailure(str(exc)) from None
    except Exception as exc:
        click.echo(f"certify: internal error: {type(exc).__name__}: {exc}", err=True)
        if "--debug" in sys.argv or __import__("os").environ.get("CERTIFY_DEBUG"):
            traceback.print_exc()
        sys.exit(EXIT_INTERNAL)


@main.command(epilog="""\b
Exit codes: 0 every certificate ACCEPTED; 1 a certificate REJECTED or STALE
(STALE: its spec changed since; re-run `certify run <spec>`); 2 usage error
(no such file, no certificate found); 4 internal error.""")
@click.argument("paths", nargs=-1, required=True, type=click.Path())
@click.option("--root", type=click.Path(file_okay=False), default=None,
              help="Folder that spec paths are relative to (default: the parent of proofs/).")
@click.option("--json", "as_json", is_flag=True,
              help='Print one JSON object on stdout: {"checked", "rejected", "certificates": [...]}.')
@terminal_options
def check(paths, root, as_json):
    """Re-check certificates (files or folders) with the kernel; exit 0 only if all check."""
    try:
        from certify.kernel import check_file
    except ImportError:
        raise UsageFailure("the kernel is not installed") from None
    if root is not None and not Path(root).is_dir():
        raise UsageFailure(f"--root {root}: {'not a folder' if Path(root).exists() else 'no such folder'}")
    files = []
    for p in paths:
        path = Path(p)
        if path.is_dir():
            files.extend(sorted(path.rglob("*.json")))
        elif path.is_file():
            files.append(path)
        else:
            raise UsageFailure(f"{p}: {'not a regular file or folder' if path.exists() else 'no such file or folder'}")
    if not files:
        raise UsageFailure("no certificate files found in " + ", ".join(paths))
    from certify.ui import Progress

    verdicts = []
    with Progress(enabled=not as_json, total=len(files), unit="certificates") as bar:
        for i, f in enumerate(files):
            bar.step(f"checking {f.as_posix()}", i)
            verdicts.append(_guard(lambda f=f: check_file(f, Path(root) if root else None)))
    bad = [v for v in verdicts if v.status != "ACCEPTED"]
    if as_json:
        click.echo(json.dumps({"checked": len(verdicts), "rejected": len(bad),
                               "certificates": [{k: x for k, x in v.__dict__.items() if k != "witness"}
                                                for v in verdicts]}, indent=2))
    else:
        for v in verdicts:
            mark = {"ACCEPTED": "ok", "STALE": "STALE", "REJECTED": "REJECTED"}.get(v.status, v.status)
            claim = f" {v.verdict}" if v.verdict else ""
            click.echo(f"{mark:8} {v.path}  {v.system} {v.obligation}{claim}  {v.reason}")
        click.echo(f"{len(verdicts) - len(bad)} accepted, {len(bad)} rejected or stale")
    sys.exit(EXIT_OK if not bad else EXIT_REFUTED)


@main.command(epilog="""\b
Exit codes: 0 every k PROVED; 1 some k REFUTED; 2 usage or spec error;
3 some k UNKNOWN and none REFUTED; 4 internal error.""")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--k-min", type=click.IntRange(min=1, max=200), default=1, show_default=True,
              help="Smallest k of the sweep.")
@click.option("--k-max", type=click.IntRange(min=1, max=200), default=12, show_default=True,
              help="Largest k of the sweep (every integer from --k-min to --k-max is tried).")
@click.option("--json", "as_json", is_flag=True,
              help='Print one JSON object on stdout: {"spec", "obligation", "sweep": [{"k", "verdict", ...}]}.')
@click.option("--seed", type=click.IntRange(min=0), default=0, show_default=True, help="Sampling seed.")
@click.option("--samples", type=click.IntRange(min=16, max=10_000_000), default=4096, show_default=True,
              help="Sample budget of the falsification pass, per k.")
@click.option("--seconds", type=FiniteFloat(min=0.1), default=30.0, show_default=True,
              help="Time budget per proof engine call, per k.")
@terminal_options
def tune(spec, k_min, k_max, as_json, seed, samples, seconds):
    """Sweep [navigation] k and say, per k, whether phi is a navigation function (kernel-checked)."""
    if k_min > k_max:
        raise UsageFailure(f"--k-min {k_min} > --k-max {k_max}")
    _load_all([spec])
    from certify import pipeline
    from certify.tune import sweep
    from certify.ui import Progress

    opts = pipeline.RunOptions(samples=samples, seed=seed, seconds=seconds)
    with Progress(enabled=not as_json, total=k_max - k_min + 1, unit="values of k") as bar:
        points = _guard(lambda: sweep(spec, range(k_min, k_max + 1), opts,
                                      progress=lambda k: bar.obligation(spec, f"k = {k}")))
    rows = [{"k": p.k, "verdict": p.result.verdict.value, "detail": p.result.detail,
             "witness": p.result.witness.to_json() if p.result.witness else None} for p in points]
    if as_json:
        click.echo(json.dumps({"spec": spec, "obligation": "navigation.morse", "sweep": rows}, indent=2))
    else:
        for row in rows:
            w = row["witness"]
            where = f"  witness {w['kind']} at ({', '.join(f'{x:.4f}' for x in w['point'])})" if w else ""
            click.echo(f"k = {row['k']:3d}  {row['verdict']:8}{where}")
    verdicts = {r["verdict"] for r in rows}
    sys.exit(EXIT_REFUTED if "REFUTED" in verdicts else EXIT_UNKNOWN if "UNKNOWN" in verdicts else EXIT_OK)


def _broken_command(name: str, module: str, exc: BaseException) -> click.Command:
    """A command whose module does not load: running it is an internal error (exit 4) naming the cause."""

    def fail(args):
        click.echo(f"certify: internal error: `certify {name}` cannot load ({module}: {type(exc).__name__}: {exc})",
                   err=True)
        sys.exit(4)

    return click.Command(name, callback=fail, help=f"(unavailable: {module} failed to import)",
                         params=[click.Argument(["args"], nargs=-1)],
                         context_settings={"ignore_unknown_options": True, "allow_extra_args": True})


def _attach_commands():
    """The commands kept in their own modules; one that fails to import says so when run, never vanishes."""
    for module, name in (("certify.sos_cli", "sos"), ("certify.simulate_cli", "simulate"),
                         ("certify.report.cli", "report"), ("certify.sweep_cli", "sweep")):
        try:
            cmd = getattr(importlib.import_module(module), name)
        except Exception as exc:  # noqa: BLE001 - a broken module is reported by its command (exit 4)
            cmd = _broken_command(name, module, exc)
        main.add_command(cmd, name)


_attach_commands()

if __name__ == "__main__":
    main()
