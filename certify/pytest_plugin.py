"""pytest plugin: `pytest systems/` turns every spec under the systems folder into 14 test items.

Each item is one obligation of the spec: PROVED passes, REFUTED fails with its witness,
UNKNOWN fails with its reason (or xfails with `--certify-unknown=xfail`), NOT_APPLICABLE
is skipped with its reason.  The pipeline runs once per spec file, on the obligations
selected for the session.  A spec error fails the file's collection with its one-line
message.  `--junitxml` then gives the JUnit file; see docs/ci.md.  Specs are collected
from the rootdir's systems/ folder, and from a deeper folder named systems only when the
command line names it.
"""

from __future__ import annotations

from pathlib import Path

import pytest

SYSTEMS_FOLDER = "systems"


def pytest_addoption(parser):
    group = parser.getgroup("certify", "certify: one test item per obligation of each systems/**/*.toml spec")
    group.addoption("--certify-unknown", choices=("fail", "xfail"), default=None,
                    help="what an UNKNOWN obligation does: fail (default) or xfail")
    group.addoption("--certify-samples", type=int, default=None, help="sample budget of the falsification pass")
    group.addoption("--certify-seed", type=int, default=None, help="sampling seed")
    group.addoption("--certify-seconds", type=float, default=None, help="time budget per proof engine call")
    group.addoption("--certify-max-boxes", type=int, default=None, help="box budget per branch and bound")
    group.addoption("--certify-proofs", default=None, help="folder of certificates (default: proofs)")
    parser.addini("certify_unknown", "fail or xfail: what an UNKNOWN obligation does", default="fail")


def _arg_paths(config) -> list[Path]:
    """The paths named on the command line (node ids cut at "::"), resolved."""
    base = Path(config.invocation_params.dir)
    return [(base / str(arg).split("::", 1)[0]).resolve() for arg in config.args]


def wanted(file_path: Path, config) -> bool:
    """A spec to collect: a .toml under a folder named systems that is top-level in the rootdir or was asked for.

    A systems folder deeper in the tree (test fixtures, say) is collected only when the
    command line names it or something inside it, so `pytest tests/` never runs specs.
    """
    if file_path.suffix != ".toml":
        return False
    path = file_path.resolve()
    folders = [p for p in path.parents if p.name == SYSTEMS_FOLDER]
    if not folders:
        return False
    root = config.rootpath.resolve()
    if any(f.parent == root for f in folders):
        return True
    for arg in _arg_paths(config):
        inside_systems = any(arg == f or f in arg.parents for f in folders)
        if inside_systems and (arg == path or arg in path.parents):
            return True
    return False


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
        for oid in IDS:
            yield ObligationItem.from_parent(self, name=oid, oid=oid)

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
        return RunOptions(**kwargs)

    def results(self) -> dict:
        """Results by obligation id for the items of this file that the session runs (pipeline run once)."""
        if self._results is None and self._error is None:
            from certify.obligations.registry import IDS
            from certify.pipeline import run_system

            selected = {item.oid for item in self.session.items if item.parent is self}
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
            if self._unknown_mode() == "xfail":
                pytest.xfail(message)
            raise CertifyFailure(f"{message}\n{replay}")
        lines = [f"{self.oid} REFUTED: {result.detail}"]
        if result.witness is not None:
            lines.append(witness_text(result))
        lines.append(replay)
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
