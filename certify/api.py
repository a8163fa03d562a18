"""The Python API behind `import certify`: what `certify run | check | simulate` do, as values.

Each function is the command of the same purpose with its checks and messages:
`check_system` runs the pipeline of `certify run` (PROVED only after the kernel's
re-check) and returns a `Report`; `check_certificates` is `certify check`; `simulate` is
`certify simulate` and refuses a system without accepted, fresh PROVED certificates with
the command's message.  A System built from a dict has no spec file: `check_system`
writes its canonical TOML to proofs/<name>/spec.toml, and its certificates name that
file, so `certify check proofs/` replays them.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any
from weakref import WeakKeyDictionary

from certify import pipeline
from certify import verdict as _verdict
from certify.faults import root_problem
from certify.kernel import KernelVerdict
from certify.obligations import IDS
from certify.spec.dicts import canonical_spec, with_text
from certify.system import System, build_system

SPEC_FILE = "spec.toml"  # proofs/<system>/spec.toml: the canonical text of a System built from a dict
DEFAULT_SAMPLES = 20000  # the `certify run --samples` default

# Systems built from a dict, with the canonical bytes their sha256 is the hash of.
_CANONICAL: WeakKeyDictionary[System, bytes] = WeakKeyDictionary()


@dataclass(frozen=True)
class Result(_verdict.Result):
    """The verdict on one obligation: id, verdict, method(s), detail (the reason), witness, certificate, facts.

    `witness` (REFUTED) holds `point` (values for `coords`), `kind` and `values`: the witness the kernel checked in
    the certificate (certify.refuted);
    `certificate` is the path of the file under proofs/ the kernel accepted.
    """

    _context: Any = field(default=None, repr=False, compare=False)

    def _repr_html_(self) -> str:
        from certify.notebook import result_html

        system, options = self._context if self._context is not None else (None, None)
        return result_html(system, self, options)


@dataclass(frozen=True)
class Report:
    """The Results of one `check_system` run, in the order they ran; `report["navigation.morse"]` picks one."""

    system: System
    results: tuple[Result, ...]
    _options: pipeline.RunOptions = field(repr=False, compare=False)

    def __getitem__(self, oid: str) -> Result:
        for r in self.results:
            if r.id == oid:
                return r
        if oid in IDS:
            raise KeyError(f"{oid!r} was not checked in this run (only={list(self._options.only)})")
        raise KeyError(f"{oid!r} is not an obligation id{_suggest(oid)}; known ids: {', '.join(IDS)}")

    def __iter__(self):
        return iter(self.results)

    def __repr__(self) -> str:
        verdicts = ", ".join(f"{r.id}: {r.verdict.value}" for r in self.results)
        return f"<Report {self.system.name} ({self.system.spec_path}), exit code {self.exit_code}: {verdicts}>"

    def __len__(self) -> int:
        return len(self.results)

    @property
    def exit_code(self) -> int:
        """What `certify run` exits with: 0 all PROVED, 1 something REFUTED, 3 something UNKNOWN and nothing REFUTED."""
        return pipeline.exit_code(list(self.results))

    def to_json(self, reproducible: bool = False) -> dict:
        """The object `certify run --json` prints (with `reproducible`, as `--reproducible`: no wall-clock figures)."""
        return pipeline.to_json(self.system, list(self.results), reproducible)

    def _repr_html_(self) -> str:
        from certify.notebook import report_html

        return report_html(self.system, list(self.results), self._options)


def load_spec(path: str | Path) -> System:
    """Read, validate and build the System of a spec file; raise SpecError with `certify run`'s message."""
    from certify.system import load_system

    return load_system(path)


def spec_from_dict(data: Mapping[str, Any], name: str = "<dict>") -> System:
    """Validate and build the System of a spec given as a dict of tables (what tomllib reads from the file).

    The validation and messages are those of a file, with `name` for the file and the key
    path (`[navigation] k`) for the line.  Floats are taken as written (their shortest
    decimal, as in a file); tuples count as lists.
    """
    canon = canonical_spec(data, name)
    system = build_system(canon.spec)
    system = replace(system, spec=with_text(system.spec, canon.data))
    _CANONICAL[system] = canon.data
    return system


def check_system(system: System, only: str | Iterable[str] | None = None, proofs: str | Path = "proofs",
                 seed: int = 0, samples: int | None = None, *, seconds: float = 60.0,
                 max_boxes: int = 200_000) -> Report:
    """Run `certify run`'s pipeline on `system` (the obligations `only` names, else all) and write proofs/.

    PROVED and REFUTED come only from certificates the kernel accepted, stored under
    `proofs`/<name>/; `samples` (default 20000), `seconds` and `max_boxes` are the budgets
    of the command's options of the same names.
    """
    _require_system(system, "check_system")
    ids = _only(only)
    options = pipeline.RunOptions(samples=_bounded("samples", DEFAULT_SAMPLES if samples is None else samples,
                                                   16, 10_000_000),
                                  seed=_bounded("seed", seed, 0, None), proofs=Path(proofs),
                                  seconds=_number("seconds", seconds, 0.1, open_=False),
                                  max_boxes=_bounded("max_boxes", max_boxes, 1, None), only=ids)
    run = _on_disk(system, Path(proofs), write=True)
    problem = root_problem([run], Path(proofs))
    if problem:  # as `certify run` does: certify check would reject certificates of a spec outside the project
        raise ValueError(problem)
    results = pipeline.run_system(run, options)
    context = (run, options)
    return Report(run, tuple(Result(**{f.name: getattr(r, f.name) for f in fields(r)}, _context=context)
                             for r in results), options)


def check_certificates(path: str | Path, root: str | Path | None = None) -> list[KernelVerdict]:
    """`certify check PATH`: the kernel's verdict on each certificate file (a file, or every *.json in a folder).

    Each verdict has path, system, obligation, status (ACCEPTED, REJECTED or STALE), the
    accepted claim, and the kernel's "RULE: reason".  Spec paths are resolved against
    `root` (default: the folder holding proofs/), as `--root` does.
    """
    from certify.kernel import check_file

    p = Path(path)
    if p.is_dir():
        files = sorted(p.rglob("*.json"))
    elif p.is_file():
        files = [p]
    else:
        raise FileNotFoundError(f"{path}: no such file or folder")
    if not files:
        raise FileNotFoundError(f"no certificate files found in {path}")
    return [check_file(f, Path(root) if root is not None else None) for f in files]


def simulate(system: System, runs: int | None = None, seed: int | None = None, *, horizon: float | None = None,
             proofs: str | Path = "proofs", force: bool = False, figures: str | Path | None = None) -> dict:
    """`certify simulate`: Monte Carlo runs of the DONE/STEER/DRIVE automaton, only on a certified system.

    Without an accepted, fresh PROVED certificate under `proofs` for each obligation it
    raises RuntimeError with the command's refusal; `force=True` simulates anyway and
    labels the summary UNCERTIFIED.  Returns the object `certify simulate --json` prints
    (success rate, times, switches, failures, exit_code); pictures are written only to
    the folder `figures` names.  Defaults come from the spec's [simulation] table.
    """
    import click

    from certify import simulate_cli
    from certify.automaton import gate

    _require_system(system, "simulate")
    run = _on_disk(system, Path(proofs), write=False)
    statuses = gate.certificate_statuses(run, Path(proofs))
    message = gate.refusal(run, statuses)
    if message is not None and not force:
        raise RuntimeError(message)
    runs = _bounded("runs", runs if runs is not None else run.simulation.runs, 1, 10_000_000)
    seed = _bounded("seed", seed if seed is not None else run.simulation.seed, 0, None)
    horizon = float(_number("horizon", horizon if horizon is not None else run.simulation.horizon, 0, open_=True))
    try:
        starts, plans = simulate_cli._prepare(run, runs, seed)
    except click.ClickException as exc:
        raise ValueError(exc.message) from None
    summary, paths = simulate_cli._simulate(run, starts, plans, seed, horizon, message is None, statuses,
                                            figures, figures is not None, proofs=proofs)
    summary["figures"] = [p.as_posix() for p in paths]
    return summary


def _on_disk(system: System, proofs: Path, write: bool) -> System:
    """A System whose spec_path names a file holding its spec bytes: a dict's goes to proofs/<name>/spec.toml."""
    data = _CANONICAL.get(system)
    if data is None:
        return system
    path = proofs / system.name / SPEC_FILE
    if write and not (path.is_file() and path.read_bytes() == data):
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".toml.tmp")
        tmp.write_bytes(data)
        tmp.replace(path)
    run = replace(system, spec=with_text(system.spec, data, path.as_posix()))
    _CANONICAL[run] = data  # checking it again (with other proofs) writes its spec there too
    return run


def _require_system(system, caller: str) -> None:
    if not isinstance(system, System):
        raise TypeError(f"{caller} needs a System (from certify.load_spec or certify.spec_from_dict), "
                        f"got {type(system).__name__}")


def _suggest(oid: str) -> str:
    close = difflib.get_close_matches(oid, IDS, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _only(only) -> tuple[str, ...]:
    if only is None:
        return ()
    ids = (only,) if isinstance(only, str) else tuple(only)
    for oid in ids:
        if oid not in IDS:
            raise ValueError(f"only={oid!r}: unknown obligation id{_suggest(str(oid))}; known ids: {', '.join(IDS)}")
    return ids


def _bounded(name: str, value, lo: int, hi: int | None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"{name}={value!r}: expected an integer, got {type(value).__name__}")
    if value < lo or (hi is not None and value > hi):
        span = f">= {lo}" if hi is None else f"between {lo} and {hi}"
        raise ValueError(f"{name}={value}: must be an integer {span}")
    return value


def _number(name: str, value, lo: float, open_: bool):
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name}={value!r}: expected a number, got {type(value).__name__}")
    if not math.isfinite(value) or value < lo or (open_ and value == lo):
        raise ValueError(f"{name}={value}: must be a finite number {'>' if open_ else '>='} {lo}")
    return value
