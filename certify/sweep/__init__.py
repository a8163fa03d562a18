"""`certify sweep`: many specs, or a grid of variants of specs, run on an executor, one summary.

`prepare` loads every spec and every generated variant before anything runs (a bad spec,
grid key or value is one message, exit 2, and nothing is written); `run_sweep` writes the
variants into the project (`sweeps/<name>/<system>-<i>.toml`, next to the summary), sends
one item per spec to the executor, and decides every verdict here: a worker's certificate
counts only after this process's kernel accepts the file (certify.sweep.assemble).
"""

from __future__ import annotations

import re
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from certify.sweep.grid import Axis, GridError, Variant, check_axes, variants

NAME = re.compile(r"^[a-z0-9_-]{1,64}$")


@dataclass
class Entry:
    """One sweep item: its spec file in the project, the grid values it was made with."""

    spec: Path
    params: tuple[tuple[str, object], ...] = ()
    base: str = ""
    variant: Variant | None = None
    system: object = None


@dataclass
class Plan:
    name: str
    proofs: Path
    folder: Path                    # <root>/sweeps/<name>: generated specs, sweep.json, sweep.html
    axes: list[Axis] = field(default_factory=list)
    entries: list[Entry] = field(default_factory=list)

    @property
    def root(self) -> Path:
        return self.proofs.resolve().parent


def prepare(specs: list[str], axes: list[Axis], proofs: Path, name: str | None) -> Plan:
    """Every item of the sweep, loaded and validated; raises GridError or SpecError, writes nothing."""
    from certify.spec.errors import SpecError
    from certify.system import load_system

    name = name or (Path(specs[0]).stem.lower() if len(specs) == 1 else "sweep")
    if not NAME.match(name):
        raise GridError(f"--name {name!r}: must match [a-z0-9_-]+ (at most 64 characters)")
    check_axes(axes)
    plan = Plan(name, proofs, proofs.resolve().parent / "sweeps" / name, axes)
    if not axes:
        for spec in specs:
            plan.entries.append(Entry(Path(spec), base=spec, system=load_system(spec)))
        return plan
    for spec in specs:
        try:
            text = Path(spec).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise GridError(f"{spec}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
        load_system(spec)  # the base spec's own errors first, named by its own file
        for v in variants(spec, text, axes):
            plan.entries.append(Entry(plan.folder / f"{v.name}.toml", v.params, spec, v))
    with tempfile.TemporaryDirectory(prefix="certify-sweep-check-") as tmp:
        for entry in plan.entries:
            assert entry.variant is not None
            trial = Path(tmp) / entry.spec.name
            trial.write_text(entry.variant.text, encoding="utf-8")
            try:
                load_system(trial)
            except SpecError as exc:
                sources = "; ".join(a.source for a in axes)
                values = ", ".join(f"{k} = {v!r}" for k, v in entry.params)
                raise GridError(f"{sources}: the variant of {entry.base} with {values} is not a valid spec: "
                                f"{exc.key}{'=' + repr(exc.value) if exc.value is not None else ''}: "
                                f"{exc.message}") from None
    return plan


def write_variants(plan: Plan) -> None:
    """Write the generated specs into the project and load them from there (their certificates name these files)."""
    from certify.system import load_system

    for entry in plan.entries:
        if entry.variant is not None:
            entry.spec.parent.mkdir(parents=True, exist_ok=True)
            if not entry.spec.is_file() or entry.spec.read_text(encoding="utf-8") != entry.variant.text:
                entry.spec.write_text(entry.variant.text, encoding="utf-8")
            entry.system = load_system(entry.spec)


def run_sweep(plan: Plan, options, executor: str = "local", workers: int = 1, scheduler: str | None = None,
              progress=None) -> dict:
    """Run every item; the summary dict (certify.sweep.summary.to_json's shape) with locally decided verdicts."""
    from certify.obligations import IDS
    from certify.sweep.assemble import assemble
    from certify.sweep.executors import run_items
    from certify.sweep.items import Item

    write_variants(plan)
    ids = tuple(options.only) or IDS
    items = [Item(Path(e.system.spec_path).resolve().relative_to(plan.root).as_posix(),
                  Path(e.system.spec_path).read_bytes(), options.samples, options.seed, options.seconds,
                  options.max_boxes, tuple(options.only)) for e in plan.entries]
    rows: list[dict | None] = [None] * len(items)
    wall, cpu = time.perf_counter(), time.process_time()
    check_cpu = 0.0
    for done, (i, output) in enumerate(run_items(items, executor, workers, scheduler)):
        entry = plan.entries[i]
        start = time.process_time()
        obligations = assemble(entry.system, items[i].spec_rel, output, plan.proofs, ids)
        check_cpu += time.process_time() - start
        rows[i] = {"system": entry.system.name, "spec": items[i].spec_rel, "base": entry.base,
                   "params": {k: v for k, v in entry.params}, "spec_sha256": entry.system.spec_sha256,
                   "worker_cpu_seconds": output.get("cpu_seconds", 0.0), "obligations": obligations}
        if progress:
            progress(done + 1, entry.system.name)
    return {"name": plan.name, "executor": executor, "workers": workers, "scheduler": scheduler,
            "grid": {a.key: list(a.values) for a in plan.axes}, "obligations": list(ids), "items": rows,
            "wall_seconds": time.perf_counter() - wall, "cpu_seconds": time.process_time() - cpu,
            "local_check_cpu_seconds": check_cpu}
