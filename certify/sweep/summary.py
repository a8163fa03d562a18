"""The summary of a sweep: one row per item, as a terminal table, JSON and one self-contained HTML file.

An item's exit code is the one of `certify run` on its spec (0 all PROVED, 1 something
REFUTED, 3 something UNKNOWN); the sweep's is the worst of them in that order.
"""

from __future__ import annotations

import html
import json

from certify.pipeline import _without_clock

ORDER = ("PROVED", "REFUTED", "UNKNOWN", "NOT_APPLICABLE")


def item_exit_code(row: dict) -> int:
    verdicts = {o["verdict"] for o in row["obligations"]}
    return 1 if "REFUTED" in verdicts else 3 if verdicts - {"PROVED", "NOT_APPLICABLE"} else 0


def exit_code(summary: dict) -> int:
    codes = {item_exit_code(r) for r in summary["items"]}
    return 1 if 1 in codes else 3 if 3 in codes else 0


def counts(row: dict) -> str:
    tally = {v: sum(o["verdict"] == v for o in row["obligations"]) for v in ORDER}
    return ", ".join(f"{n} {v}" for v, n in tally.items() if n)


def not_proved(row: dict) -> str:
    return ", ".join(f"{o['id']} {o['verdict']}" for o in row["obligations"] if o["verdict"] != "PROVED")


def to_json(summary: dict, reproducible: bool = False) -> dict:
    out = dict(summary)
    out["items"] = [dict(r, exit_code=item_exit_code(r)) for r in summary["items"]]
    out["exit_code"] = exit_code(summary)
    return _without_clock(out) if reproducible else out


def print_summary(summary: dict, console=None) -> None:
    from rich.console import Console
    from rich.markup import escape
    from rich.table import Table

    from certify.ui import COLORS

    keys = list(summary["grid"])
    table = Table(title=escape(f"certify sweep {summary['name']}: {len(summary['items'])} items, "
                               f"{summary['executor']} executor"), show_lines=False)
    table.add_column("system")
    for key in keys:
        table.add_column(key, justify="right")
    table.add_column("verdicts")
    table.add_column("not proved")
    table.add_column("worker CPU s", justify="right")
    for row in summary["items"]:
        code = item_exit_code(row)
        colour = COLORS["PROVED" if code == 0 else "REFUTED" if code == 1 else "UNKNOWN"]
        table.add_row(escape(row["system"]), *(escape(repr(row["params"].get(k))) for k in keys),
                      f"[{colour}]{counts(row)}[/]", escape(not_proved(row)), f"{row['worker_cpu_seconds']:.2f}")
    (console or Console()).print(table)


_STYLE = """body{font:14px system-ui,sans-serif;margin:2em}table{border-collapse:collapse}
td,th{border:1px solid #ccc;padding:4px 8px;text-align:left}th{background:#f4f4f4}
.PROVED{color:#17703a}.REFUTED{color:#b00020}.UNKNOWN{color:#a86b00}code{font-size:12px}"""


def to_html(summary: dict) -> str:
    """One self-contained page: the grid, one row per item, every obligation's verdict with its reason on hover."""
    e = html.escape
    keys = list(summary["grid"])
    ids = summary["obligations"]
    head = "".join(f"<th>{e(k)}</th>" for k in ["system", *keys]) + "".join(
        f"<th><code>{e(i)}</code></th>" for i in ids) + "<th>worker CPU s</th>"
    body = []
    for row in summary["items"]:
        cells = [f"<td><code>{e(row['system'])}</code><br><small>{e(row['spec'])}</small></td>"]
        cells += [f"<td>{e(repr(row['params'].get(k)))}</td>" for k in keys]
        by_id = {o["id"]: o for o in row["obligations"]}
        for oid in ids:
            o = by_id.get(oid, {"verdict": "UNKNOWN", "detail": "not run"})
            cells.append(f"<td class=\"{e(o['verdict'])}\" title=\"{e(o.get('detail') or '')}\">{e(o['verdict'])}</td>")
        cells.append(f"<td>{row['worker_cpu_seconds']:.2f}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    grid = ", ".join(f"{k} in {v}" for k, v in summary["grid"].items()) or "the specs as given"
    code = exit_code(summary)
    return (f"<!doctype html><html><head><meta charset=\"utf-8\"><title>certify sweep {e(summary['name'])}</title>"
            f"<style>{_STYLE}</style></head><body><h1>certify sweep {e(summary['name'])}</h1>"
            f"<p>{len(summary['items'])} items over {e(grid)}; executor {e(summary['executor'])}; exit code {code}. "
            "Every PROVED and REFUTED below is a certificate under proofs/ that the kernel of the process that "
            "assembled this page accepted; <code>certify check proofs/</code> replays them.</p>"
            f"<table><tr>{head}</tr>{''.join(body)}</table></body></html>\n")


def dumps(summary: dict, reproducible: bool = False) -> str:
    return json.dumps(to_json(summary, reproducible), indent=2, default=str)
