"""The HTML assumption report of one system: what was assumed, proved, by which method, and what fails.

One self-contained file per system (inline CSS and SVG, nothing fetched), rendered by
jinja2 with autoescape from the pipeline's Results; the same inputs give the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import shlex
from dataclasses import dataclass
from pathlib import Path

import jinja2

from certify import __version__
from certify.certificates import certificate_path
from certify.obligations.registry import IDS, OBLIGATIONS
from certify.report import facts as F
from certify.report import figures
from certify.report.locations import spec_line
from certify.report.tree import load as load_tree
from certify.system import entry_names
from certify.verdict import Result, Verdict

TEMPLATES = Path(__file__).parent / "templates"
LABELS = {"PROVED": "PROVED", "REFUTED": "REFUTED", "UNKNOWN": "UNKNOWN", "NOT_APPLICABLE": "N/A"}
TREE_OBLIGATIONS = ("navigation.morse", "navigation.boundary")
DEFAULTS = {"seed": 0, "samples": 20000, "proofs": "proofs"}


@dataclass(frozen=True)
class Row:
    """One obligation in the table, in display form."""

    id: str
    title: str
    claim: str
    verdict: str
    label: str
    methods: str
    key_fact: str
    detail: str
    seconds: str
    certificate: str
    certificate_sha256: str
    replay: str
    line: int
    facts: tuple[tuple[str, str], ...]


@dataclass(frozen=True)
class Failure:
    """A REFUTED obligation: its witness in words and where it is drawn."""

    id: str
    detail: str
    kind: str
    point: tuple[tuple[str, str], ...]
    values: tuple[tuple[str, str], ...]
    figure: str
    replay: str


def _environment() -> jinja2.Environment:
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), autoescape=True,
                              undefined=jinja2.StrictUndefined, keep_trailing_newline=True,
                              trim_blocks=True, lstrip_blocks=True)


def replay_command(system, oid: str, options) -> str:
    """The command line that re-runs one obligation with this run's sampling settings."""
    parts = ["certify", "run", system.spec_path, "--only", oid]
    if options.seed != DEFAULTS["seed"]:
        parts += ["--seed", str(options.seed)]
    if options.samples != DEFAULTS["samples"]:
        parts += ["--samples", str(options.samples)]
    if Path(options.proofs).as_posix() != DEFAULTS["proofs"]:
        parts += ["--proofs", Path(options.proofs).as_posix()]
    return " ".join(shlex.quote(p) for p in parts)


def _sha256(path: str | None) -> str:
    if not path:
        return ""
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


def _rows(system, results: dict[str, Result], options, reproducible: bool) -> list[Row]:
    rows = []
    for oid in IDS:
        ob = OBLIGATIONS[oid]
        line = spec_line(system.spec.text, oid)
        r = results.get(oid)
        if r is None:
            rows.append(Row(oid, ob.title, ob.claim, "NOT_RUN", "not run", "", "", "this run did not check it",
                            "", "", "", replay_command(system, oid, options), line, ()))
            continue
        methods = "+".join(r.methods) if r.methods else r.method
        seconds = "" if reproducible else f"{r.seconds:.2f}"  # not a measurement: left out, not shown as 0.00
        rows.append(Row(oid, ob.title, ob.claim, r.verdict.value, LABELS[r.verdict.value], methods, F.key_fact(r),
                        r.detail, seconds, r.certificate or "", _sha256(r.certificate),
                        replay_command(system, oid, options), line,
                        tuple(F.other_facts(r, clock=not reproducible))))
    return rows


def _summary(rows: list[Row]) -> tuple[str, list[tuple[str, str, int]]]:
    counts = {v: 0 for v in ("PROVED", "REFUTED", "UNKNOWN", "NOT_APPLICABLE", "NOT_RUN")}
    for row in rows:
        counts[row.verdict] += 1
    if counts["REFUTED"]:
        status = "REFUTED"
    elif counts["UNKNOWN"] or counts["NOT_RUN"]:
        status = "UNKNOWN"
    else:
        status = "PROVED"
    parts = [(v, LABELS.get(v, "not run"), n) for v, n in counts.items() if n]
    return status, parts


def _body_mark(system, r: Result) -> figures.Mark | None:
    w = r.witness
    coords = list(w.coords)
    if not all(c in coords for c in system.body_coords):
        return None
    point = tuple(float(w.point[coords.index(c)]) for c in system.body_coords)
    extra = [f"{c} = {w.point[i]:.3g}" for i, c in enumerate(coords) if c not in system.body_coords]
    label = r.id + (f" ({', '.join(extra)})" if extra else "")
    return figures.Mark(label, point)


def _input_mark(r: Result) -> figures.Mark | None:
    coords = tuple(r.witness.coords)
    if coords == ("u0", "u1"):
        return figures.Mark(r.id, tuple(float(x) for x in r.witness.point))
    return None


def _driving_witnesses(system, options) -> dict[str, tuple[float, ...]]:
    path = certificate_path(Path(options.proofs), system.name, "inputs.full_driving_range")
    try:
        ev = json.loads(path.read_text(encoding="ascii"))["evidence"]
        return {name: tuple(F.number(x) for x in ev[key]) for name, key in (("u+", "u_plus"), ("u-", "u_minus"))
                if all(F.number(x) is not None for x in ev.get(key, [None]))}
    except (OSError, ValueError, KeyError, TypeError):
        return {}


def _failures(system, results: list[Result], options, planar: bool) -> tuple[list[Failure], list, list]:
    failures, body_marks, input_marks = [], [], []
    for r in results:
        if r.verdict is not Verdict.REFUTED:
            continue
        figure = ""
        if r.witness is not None:
            mark = _body_mark(system, r) if planar or _sliced(system) or _line(system) else None
            if mark is not None:
                body_marks.append(mark)
                figure = "phi-slices" if _sliced(system) else "phi"
            else:
                mark = _input_mark(r)
                if mark is not None:
                    input_marks.append(mark)
                    figure = "delta"
            w = r.witness
            point = tuple((c, f"{x:.6g}") for c, x in zip(w.coords, w.point))
            values = tuple((str(k), F.fmt(v)) for k, v in sorted(w.values.items()))
            kind = w.kind
        else:
            point, values, kind = (), (), "certificate"
        failures.append(Failure(r.id, r.detail, kind, point, values, figure, replay_command(system, r.id, options)))
    return failures, body_marks, input_marks


def _sliced(system) -> bool:
    """dim B >= 3 with a root box: phi is drawn on slices through d."""
    return len(system.body_syms) >= 3 and system.body_box is not None


def _line(system) -> bool:
    """dim B = 1 with a root box: phi is drawn as a curve."""
    return len(system.body_syms) == 1 and system.body_box is not None


def _figures(system, results: list[Result], options, out_dir: Path, body_marks, input_marks):
    pictures, notes = [], []
    planar = len(system.body_syms) == 2 and system.body_box is not None
    if planar:
        points, certified = F.critical_points(results)
        pictures.append(figures.phi_contours(system, points, certified, body_marks, F.candidates(results)))
        contact = figures.contact_branches(system)
        if contact is not None:
            pictures.append(contact)
        else:
            notes.append("The contact-branch picture needs exactly one steering coordinate; this system has "
                         f"{len(system.steer_syms)}.")
    elif system.body_box is None:
        notes.append("The planar pictures of phi and the contact branches are skipped: B is not known to be "
                     "bounded (declare [body] bounds).")
    else:
        from certify.report import slices

        points, certified = F.critical_points(results)
        if _sliced(system):
            pictures.append(slices.phi_slices(system, points, certified, body_marks))
        elif len(system.body_syms) == 1:
            pictures.append(slices.phi_line(system, points, certified, body_marks))
        if system.body_space == "torus":
            pictures.append(slices.bead_configurations(system, points, certified))
        drawn = "phi is drawn on slices through d; " if _sliced(system) else "phi is drawn as a curve; "
        notes.append(f"The body has dimension {len(system.body_syms)}, not 2: {drawn}the planar pictures of phi, the "
                     "contact branches and the branch-and-bound boxes are not drawn.")
    pictures.append(figures.driving_map(system, input_marks, _driving_witnesses(system, options)))
    for oid in TREE_OBLIGATIONS:
        path = certificate_path(Path(options.proofs), system.name, oid)
        if not path.exists():
            notes.append(f"No box picture for {oid}: there is no certificate {path.as_posix()} (run certify run "
                         "first, or the obligation was not proved).")
            continue
        decoded, why = load_tree(path)
        if decoded is None:
            notes.append(f"No box picture for {oid}: {why}.")
        elif not planar:
            continue
        elif not decoded.leaves:
            notes.append(f"No box picture for {oid}: its certificate has no subdivision tree.")
        else:
            pictures.append(figures.boxes(system, decoded))
    sims = sorted((out_dir / system.name).glob("simulation-*.svg")) if (out_dir / system.name).is_dir() else []
    for i, path in enumerate(sims):
        svg, why = figures.external_svg(path, f"{system.name}-sim{i}")
        if svg is None:
            notes.append(f"Simulation picture not embedded: {why}.")
        else:
            where = (out_dir / system.name / path.name).as_posix()
            pictures.append(figures.Picture(f"simulation-{i}", f"Simulation: {figures.simulation_title(path)}",
                                            f"Written by certify simulate ({where}).", svg))
    if not sims:
        folder = (out_dir / system.name).as_posix()
        notes.append(f"No simulation pictures in {folder}/: `certify simulate {system.spec_path} --out {folder}` "
                     "writes them there (it runs only on certified systems; without --out it writes to "
                     f"reports/{system.name}/).")
    return pictures, notes


def _system_rows(system) -> list[tuple[str, str]]:
    def box(b):
        return " x ".join(f"[{float(lo):g}, {float(hi):g}]" for lo, hi in b) if b else "unbounded"

    return [
        ("steering S", f"{', '.join(system.steer_coords)} ({system.steering_space}, dim {len(system.steer_syms)})"),
        ("body B", f"{', '.join(system.body_coords)} ({system.body_space}, dim {len(system.body_syms)})"),
        ("configuration Q = S x B", f"dim {len(system.steer_syms) + len(system.body_syms)}"),
        ("obstacle entries e_j (B = every e_j >= 0)",
         "; ".join(f"e_{j} ({name}): {text}" for j, (name, text) in enumerate(zip(entry_names(system),
                                                                                  system.obstacle_texts)))),
        ("gamma", str(system.gamma)),
        ("k", str(system.k)),
        ("destination d", ", ".join(f"{float(q):g}" for q in system.destination)),
        ("nest n", ", ".join(f"{float(q):g}" for q in system.nest)),
        ("inputs U = U0 x U1", box((system.U0, system.U1))),
        ("c(s, b)", "; ".join(str(e) for e in system.c)),
        ("delta(u0, u1)", str(system.delta)),
        ("body box", box(system.body_box) + (" (declared [body] bounds)" if system.body_box_declared else "")),
    ]


def render(system, results: list[Result], options, out_dir: Path | str = "reports", reproducible: bool = False) -> str:
    """The report's HTML text for `system` and the Results of one pipeline run with `options`."""
    out_dir = Path(out_dir)
    by_id = {r.id: r for r in results}
    rows = _rows(system, by_id, options, reproducible)
    status, counts = _summary(rows)
    planar = len(system.body_syms) == 2 and system.body_box is not None
    failures, body_marks, input_marks = _failures(system, results, options, planar)
    pictures, notes = _figures(system, results, options, out_dir, body_marks, input_marks)
    points, certified = F.critical_points(results)
    unknown = [(r.id, r.detail) for r in results if r.verdict is Verdict.UNKNOWN]
    html = _environment().get_template("report.html.j2").render(
        system=system, version=__version__, status=status, status_label=LABELS[status], counts=counts, rows=rows,
        system_rows=_system_rows(system), spec_lines=system.spec.text.splitlines(),
        assumptions=F.system_assumptions(system, options) + F.result_assumptions(results),
        failures=failures, unknown=unknown, pictures=pictures, notes=notes, critical_points=points,
        critical_certified=certified, body_coords=system.body_coords, options=options,
        replay_all=" ".join(shlex.quote(p) for p in ["certify", "run", system.spec_path]), reproducible=reproducible,
    )
    return html


def write(system, results: list[Result], options, out_dir: Path | str = "reports", reproducible: bool = False) -> Path:
    """Write reports/<system>.html (only when its bytes change) and return its path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{system.name}.html"
    data = render(system, results, options, out_dir, reproducible).encode("utf-8")
    if not (path.exists() and path.read_bytes() == data):
        tmp = path.with_suffix(".html.tmp")
        tmp.write_bytes(data)
        tmp.replace(path)
    return path
