"""pytest plugin: every spec becomes 14 test items, one per obligation.

Each item is one obligation of the spec: PROVED passes, REFUTED fails with its witness,
UNKNOWN fails with its reason (or xfails with `--certify-unknown=xfail`), NOT_APPLICABLE
is skipped with its reason.  A spec under a folder of known-false specs (the ini key
`certify_refuted`, default systems/failing) is expected to be refuted: its REFUTED and
UNKNOWN items xfail (with the witness or the reason), and one more item, `refuted`, fails
unless some obligation was REFUTED with a witness or a certificate the kernel accepted.
The pipeline runs once per spec file, on the obligations selected for the session.  A
spec error fails the file's collection with its one-line message.  `--junitxml` then
gives the JUnit file; see docs/ci.md.

Which *.toml files are specs: those under the folders of the ini key `certify_specs`
(default: systems, relative to the rootdir or the working directory), any *.toml file
named on the command line, and the *.toml files under a folder named on the command line
that holds no Python files (`pytest specs/` collects specs; `pytest tests/` collects only tests).
"""

from __future__ import annotations

from pathlib import Path

import pytest

SPEC_FOLDERS = ["systems"]
REFUTED_FOLDERS = ["systems/failing"]


def pytest_addoption(parser):
    group = parser.getgroup("certify", "certify: one test item per obligation of each spec (*.toml)")
    group.addoption("--certify-unknown", choices=("fail", "xfail"), default=None,
                    help="what an UNKNOWN obligation does: fail (default) or xfail")
    group.addoption("--certify-samples", type=int, default=None, help="sample budget of the falsification pass")
    group.addoption("--certify-seed", type=int, default=None, help="sampling seed")
    group.addoption("--certify-seconds", type=float, default=None, help="time budget per proof engine call")
    group.addoption("--certify-max-boxes", type=int, default=None, help="box budget per branch and bound")
    group.addoption("--certify-proofs", default=None, help="folder of certificates (default: proofs)")
    parser.addini("certify_unknown", "fail or xfail: what an UNKNOWN obligation does", default="fail")
    parser.addini("certify_specs", "folders whose *.toml files are specs (relative to the rootdir or the "
                  "working directory)", type="linelist", default=SPEC_FOLDERS)
    parser.addini("certify_refuted", "folders of specs that must be REFUTED (relative to the rootdir or the "
                  "working directory)", type="linelist", default=REFUTED_FOLDERS)


def _arg_paths(config) -> list[Path]:
    """The paths named on the command line (node ids cut at "::"), resolved; none when pytest chose them."""
    if config.args_source is not pytest.Config.ArgsSource.ARGS:
        return []
    base = Path(config.invocation_params.dir)
    return [(base / str(arg).split("::", 1)[0]).resolve() for arg in config.args]


def _folders(config, key: str) -> list[Path]:
    """The ini key's folders, relative to the rootdir and to the working directory: without an
    ini file pytest's rootdir is the common ancestor of the arguments (systems/ itself)."""
    bases = {config.rootpath.resolve(), Path(config.invocation_params.dir).resolve()}
    return [(base / entry).resolve() for base in sorted(bases) for entry in config.getini(key)]


def _under(path: Path, folders: list[Path]) -> bool:
    return any(f == path or f in path.parents for f in folders)


def _holds_python(folder: Path, cache: dict) -> bool:
    if folder not in cache:
        cache[folder] = next(folder.rglob("*.py"), None) is not None
    return cache[folder]


def wanted(file_path: Path, config) -> bool:
    """A spec to collect: a .toml under a spec folder, or named on the command line, or under a named
    folder that holds no Python files (so that `pytest tests/` never runs the specs among its fixtures)."""
    if file_path.suffix != ".toml":
        return False
    path = file_path.resolve()
    if _under(path, _folders(config, "certify_specs")):
        return True
    cache = config.stash.setdefault(_PYTHON_FOLDERS, {})
    for arg in _arg_paths(config):
        if arg == path:
            return True
        if arg in path.parents and arg.is_dir() and not _holds_python(arg, cache):
            return True
    return False


def expected_refuted(path: Path, config) -> bool:
    """A spec under a folder of known-false specs (the ini key certify_refuted)."""
    return _under(path.resolve(), _folders(config, "certify_refuted"))


_PYTHON_FOLDERS = pytest.StashKey[dict]()


def pytest_collect_file(file_path: Path, parent):
    if wanted(file_path, parent.config):
        return SpecFile.from_parent(parent, path=file_path)
    return None


class SpecCollectionError(Exception):
    """A spec that does not load: its one-line SpecError message is the whole report."""


class CertifyFailure(Exception):
    """An obligation that is not PROVED: the message says the verdict, the reason and the witness."""


def _display_path(path: Path) -> str:
    """The spec path as messages show it: relative to the working directory when inside it."""
    try:
        return path.resolve().relative_to(Path.cwd().resolve()).as_posix()
    except ValueError:
        return path.as_posix()


class SpecFile(pytest.File):
    """One spec file: its System, and the pipeline's Results, computed once."""

    def collect(self):
        from certify.obligations.registry import IDS
        from certify.spec.errors import SpecError
        from certify.system import load_system

        try:
            self.system = load_system(_display_path(self.path))
        except SpecError as exc:
            raise SpecCollectionError(str(exc)) from None
        self._results = None
        self._error = None
        self.expect_refuted = expected_refuted(self.path, self.config)
        for oid in IDS:
            yield ObligationItem.from_parent(self, name=oid, oid=oid)
        if self.expect_refuted:
            yield RefutationItem.from_parent(self, name="refuted")

    def repr_failure(self, excinfo):
        if excinfo.errisinstance(SpecCollectionError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def _options(self, only):
        from certify.pipeline import RunOptions

        opt = self.config.getoption
        kwargs = {"only": only}
        for key, name in (("samples", "--certify-samples"), ("seed", "--certify-seed"),
                          ("seconds", "--certify-seconds"), ("max_boxes", "--certify-max-boxes")):
            if opt(name) is not None:
                kwargs[key] = opt(name)
        if opt("--certify-proofs") is not None:
            kwargs["proofs"] = Path(opt("--certify-proofs"))
        # a known-false spec's certificates are checked by the kernel but not kept: nothing to commit
        return RunOptions(write=not self.expect_refuted, **kwargs)

    def results(self) -> dict:
        """Results by obligation id for the items of this file that the session runs (pipeline run once)."""
        if self._results is None and self._error is None:
            from certify.obligations.registry import IDS
            from certify.pipeline import run_system

            selected = {item.oid for item in self.session.items
                        if item.parent is self and isinstance(item, ObligationItem)}
            only = tuple(oid for oid in IDS if oid in selected)
            try:
                self._results = {r.id: r for r in run_system(self.system, self._options(only))}
            except Exception as exc:  # an engine crash fails every item with the same reason
                self._error = f"internal error while running the pipeline: {type(exc).__name__}: {exc}"
        if self._error is not None:
            raise CertifyFailure(self._error)
        return self._results


class ObligationItem(pytest.Item):
    """One obligation of one spec."""

    def __init__(self, *, oid: str, **kwargs):
        super().__init__(**kwargs)
        self.oid = oid

    def runtest(self):
        from certify.report.junit import witness_text
        from certify.verdict import Verdict

        result = self.parent.results().get(self.oid)
        if result is None:
            raise CertifyFailure(f"{self.oid}: the pipeline returned no result")
        self.user_properties.append(("verdict", result.verdict.value))
        self.user_properties.append(("method", "+".join(result.methods) or result.method))
        if result.certificate:
            self.user_properties.append(("certificate", result.certificate))
        replay = f"replay: certify run {self.parent.system.spec_path} --only {self.oid}"
        if result.verdict is Verdict.PROVED:
            return
        if result.verdict is Verdict.NOT_APPLICABLE:
            pytest.skip(f"{self.oid} NOT_APPLICABLE: {result.detail}")
        if result.verdict is Verdict.UNKNOWN:
            message = f"{self.oid} UNKNOWN: {result.detail}"
            if self._unknown_mode() == "xfail" or self.parent.expect_refuted:
                pytest.xfail(message)
            raise CertifyFailure(f"{message}\n{replay}")
        lines = [f"{self.oid} REFUTED: {result.detail}"]
        if result.witness is not None:
            lines.append(witness_text(result))
        lines.append(replay)
        if self.parent.expect_refuted:  # a known-false spec: this is the failure it is there to show
            pytest.xfail("\n".join(lines))
        raise CertifyFailure("\n".join(lines))

    def _unknown_mode(self) -> str:
        mode = self.config.getoption("--certify-unknown") or self.config.getini("certify_unknown") or "fail"
        if mode not in ("fail", "xfail"):
            raise pytest.UsageError(f"certify_unknown = {mode!r}: use fail or xfail")
        return mode

    def repr_failure(self, excinfo, style=None):
        if excinfo.errisinstance(CertifyFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        from certify.report.locations import spec_line

        line = spec_line(self.parent.system.spec.text, self.oid)
        return self.path, line - 1, f"{self.parent.system.name}::{self.oid}"


class RefutationItem(pytest.Item):
    """A known-false spec: passes when some obligation is REFUTED with a witness or an accepted
    certificate; fails when every obligation run is PROVED, UNKNOWN or NOT_APPLICABLE."""

    def runtest(self):
        from certify.verdict import Verdict

        results = self.parent.results()
        refuted = sorted(oid for oid, r in results.items()
                         if r.verdict is Verdict.REFUTED and (r.witness is not None or r.certificate))
        self.user_properties.append(("refuted", " ".join(refuted)))
        if not refuted:
            verdicts = ", ".join(f"{oid} {r.verdict.value}" for oid, r in results.items())
            raise CertifyFailure(f"{self.parent.system.spec_path} is under a folder of specs that must be "
                                 f"REFUTED (ini key certify_refuted), but nothing was refuted: {verdicts}")

    def repr_failure(self, excinfo, style=None):
        if excinfo.errisinstance(CertifyFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self):
        return self.path, 0, f"{self.parent.system.name}::refuted"
