"""HTML for Jupyter: a Report as the HTML assumption report, a Result as its row of the table and its picture.

Both reuse certify.report: the whole report (table, failures, assumptions, figures) is
rendered by certify.report.html and shown in an iframe, so its stylesheet stays out of
the notebook's page; a single Result shows the report's facts for it and, when its
witness or its critical points lie in a planar B, the report's contour plot of phi.
The pictures are drawn from floats and prove nothing (as in the report).
"""

from __future__ import annotations

import html as _html

from certify.obligations.registry import OBLIGATIONS
from certify.report import facts as F
from certify.report import figures
from certify.report import html as report
from certify.verdict import Verdict

COLOURS = {"PROVED": figures.GREEN, "REFUTED": figures.RED, "UNKNOWN": figures.AMBER, "NOT_APPLICABLE": figures.GREY}
LABELS = report.LABELS


def report_html(system, results, options) -> str:
    """The report of certify.report.html for these Results, in an iframe (its CSS would restyle the notebook)."""
    page = report.render(system, list(results), options)
    return (f'<iframe title="certify report: {_html.escape(system.name)}" srcdoc="{_html.escape(page, quote=True)}" '
            'style="width: 100%; height: 80vh; border: 1px solid #d8d8d8;"></iframe>')


def _picture(system, result) -> str:
    """The report's phi contours with this result's body witness, or with the critical points it lists."""
    if system is None or len(system.body_syms) != 2 or system.body_box is None:
        return ""
    marks = []
    if result.verdict is Verdict.REFUTED and result.witness is not None:
        mark = report._body_mark(system, result)
        if mark is None:
            return ""
        marks.append(mark)
    elif result.id != "navigation.morse":
        return ""
    points, certified = F.critical_points([result])
    picture = figures.phi_contours(system, points, certified, marks, F.candidates([result]))
    return (f'<figure style="margin: 8px 0;">{picture.svg}<figcaption>{_html.escape(picture.caption)}'
            "</figcaption></figure>")


def result_html(system, result, options) -> str:
    """One obligation as the report shows it: claim, verdict, method, key fact, reason, facts, witness, replay.

    Without its system (a Result made by hand) it shows no picture and no replay command.
    """
    e = _html.escape
    ob = OBLIGATIONS.get(result.id)
    verdict = result.verdict.value
    methods = "+".join(result.methods) if result.methods else result.method
    badge = (f'<span style="background: {COLOURS[verdict]}; color: white; padding: 1px 8px; border-radius: 10px; '
             f'font-weight: 600;">{e(LABELS[verdict])}</span>')
    rows = [("claim", e(ob.claim) if ob else ""), ("method", e(methods)), ("key fact", e(F.key_fact(result))),
            ("result", e(result.detail))]
    rows += [(e(k), e(v)) for k, v in F.other_facts(result)]
    if result.witness is not None:
        w = result.witness
        point = ", ".join(f"{c} = {x:.6g}" for c, x in zip(w.coords, w.point))
        values = ", ".join(f"{k} = {F.fmt(v)}" for k, v in sorted(w.values.items()))
        rows.append((f"witness ({e(w.kind)})", f"<code>{e(point)}</code>" + (f"; {e(values)}" if values else "")))
    rows.append(("certificate", f"<code>{e(result.certificate)}</code>" if result.certificate else "none"))
    if system is not None:
        rows.append(("replay", f"<code>{e(report.replay_command(system, result.id, options))}</code>"))
    cells = "".join(f'<tr><th style="text-align: left; vertical-align: top; padding-right: 12px;">{k}</th>'
                    f"<td style=\"text-align: left;\">{v}</td></tr>" for k, v in rows)
    title = f" {e(ob.title)}" if ob else ""
    return (f'<div class="certify-result"><p><code>{e(result.id)}</code>{title} {badge}</p>'
            f"<table>{cells}</table>{_picture(system, result)}</div>")
