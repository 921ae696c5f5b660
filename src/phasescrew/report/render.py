"""Writers for :class:`~phasescrew.report.result.Report`: JSON, Markdown and self-contained HTML.

Every ``write_*`` function takes an output stream (anything with ``.write``)
or a path; a path is written atomically (:mod:`phasescrew._io`: temporary
file, then rename). The ``to_*`` functions return the text.

* JSON: :meth:`Report.to_dict` (schema ``phasescrew.validate/1``), strict
  JSON (non-finite floats are the strings ``"inf"``, ``"-inf"``, ``"nan"``).
* Markdown: fits a CI job summary (``$GITHUB_STEP_SUMMARY``).
* HTML: one page, no external resources; plots are PNG
  (:mod:`.plots`) embedded as ``data:`` URIs.

Per quantity the tables give the status, the largest error and how many
times the tolerance it is, the median and 99th percentile, the number of
states with non-finite output, and a note: for a compared quantity the
entry that deviates most at the worst state, named by its joints
(``M[j2, j3] = ours vs Pinocchio``); for a quantity in error the
implementation's message (an error has no error value: it is never drawn,
never the robot's worst quantity); for a skipped one the reason. A failing
quantity's cause is what :func:`phasescrew.report.shown` shows of its
diagnosis (the first entry that explains, else "unexplained" with the
localization and the closest entries' reasons), written out as a sentence
below the table. "x tolerance" is relative to the tolerance the quantity was
judged with (a finite-difference derivative's band, :func:`tolerance_used`).
"""
from __future__ import annotations

import base64
import html
import json
import math
import re
from pathlib import Path
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .. import schemas
from .._io import atomic_write_text, file_stem, jsonable, write_set
from .._markdown import md_cell, md_code, md_text
from .._text import sci
from ..reference.metrics import DERIVATIVE_MEASURE, ERROR_MEASURE
from ..contract.quantities import ARGUMENTS as _ARGS
from .shown import cause_label, shown
from .plots import PLOT_FLOOR, dof_png, histogram_png
from .result import not_offered

if TYPE_CHECKING:
    from .result import Report, WorstState

__all__ = [
    "to_json", "to_markdown", "to_html", "write_json", "write_markdown", "write_html",
    "index_dict", "index_markdown", "index_html", "write_index_json", "write_index_markdown",
    "write_index_html", "write_index", "histogram_png", "dof_png", "summary_table", "worst_entry", "cause",
    "diagnosis_lines", "PLOT_FLOOR", "HEADER", "report_texts", "write_report", "tolerance_used", "error_lines",
]

INDEX_SCHEMA = schemas.VALIDATE_INDEX


def _emit(text: str, out) -> None:
    if hasattr(out, "write"):
        out.write(text)
    else:
        atomic_write_text(Path(out), text)


# --------------------------------------------------------------------------- JSON

def to_json(report: Report) -> str:
    return json.dumps(report.to_dict(), indent=2, allow_nan=False) + "\n"


def write_json(report: Report, out) -> None:
    _emit(to_json(report), out)


# --------------------------------------------------------------------------- Markdown

def tolerance_used(report: Report, name: str | None) -> float:
    """The tolerance ``name`` was judged with: its own (a derivative's band or reference precision) where it has
    one, else the report's; what the "x tolerance" columns divide by."""
    e = report.quantities.get(name) if name is not None else None
    own = getattr(e, "tolerance", None)
    return float(report.settings["tolerance"] if own is None else own)


def _times_tolerance(err, tol: float) -> str:
    if err is None:
        return "-"
    if tol <= 0:
        return "-" if err > 0 else "0"
    return f"{err / tol:.1e}"


def worst_entry(report: Report, name: str) -> str:
    """``"state 18: M[j2, j3] = 0.0719 vs 0.0797"``: the most deviating entry at the worst state (ours vs Pinocchio)."""
    e = report.quantities[name]
    w = e.worst_state
    if w is None:
        return "-"
    label, ours, ref = w.entry(name, report.robot["joint_names"], report.settings.get("frames", ()))
    return f"state {w.index}: {label} = {ours:.6g} vs {ref:.6g}"


def cause(entries) -> str:
    """The cause column: what :func:`~.shown.shown` shows -- the first entry that explains, its id and
    names (``"fixed_bodies [jointGripper]"``, ``"transposed [dtau_dq]"``), ``"unexplained"``, or ``"-"``."""
    return cause_label(entries)


HEADER = ("quantity", "status", "max rel. error", "x tolerance", "median", "p99", "non-finite",
          "note (worst entry: ours vs Pinocchio)", "cause")


def _quantity_rows(report: Report):
    for k in report.quantities:
        e = report.quantities[k]
        st = e.status.value
        if st in ("skipped", "error"):
            yield k, st, "-", "-", "-", "-", "-", e.reason, "-"
        else:
            basis = f"; {e.verdict_basis}" if e.verdict_basis not in (None, "tolerance") else ""   # derivatives
            if e.max_rotation_error is not None:                                                    # frame poses
                basis += f"; largest rotation error {e.max_rotation_error:.1e} rad"
            yield (k, status_word(e), sci(e.max_rel_error, 2),
                   _times_tolerance(e.max_rel_error, tolerance_used(report, k)),
                   sci(e.median_rel_error, 2), sci(e.p99_rel_error, 2),
                   str(e.non_finite_states), worst_entry(report, k) + basis, cause(e.diagnosis))


def diagnosis_lines(report: Report) -> list[str]:
    """One sentence per distinct shown cause (:func:`~.shown.shown`): ``"mass_matrix, gravity_torque:
    agrees with Pinocchio to ..."``; an unexplained quantity's sentence says where it deviates and why the
    closest entries do not explain."""
    groups: dict = {}
    for k in report.quantities:
        e = report.quantities[k]
        if e.status.value == "failed" and (top := shown(e.diagnosis)) is not None:
            key = (top.label, top.explains) if top.explains else (k,)
            groups.setdefault(key, (top, []))[1].append(k)
    return [f"{', '.join(names)}: " + ("" if top.explains else "unexplained: ")
            + (re.sub(r"; the same reconciles [^;]*", "", top.sentence()) if len(names) > 1 else top.sentence())
            for top, names in groups.values()]


def _search_line(report: Report) -> str | None:
    d = report.diagnostics.get("diagnosis")
    if not d:
        return None
    line = (f"diagnosis on {d['states']} states: {d['singles_tried']} of {d['singles_total']} single hypotheses, "
            f"{d['combinations_tried']} combinations, {d['seconds']:.1f} s")
    return line + (f"; {d['stopped']}" if d.get("stopped") else "")


def _md_escape(s: str) -> str:
    """A table cell or list item from text that may quote names: escaped Markdown (:mod:`phasescrew._markdown`)."""
    return md_cell(md_text(s))


def _worst_state(report: Report, name: str) -> WorstState:
    """The worst state of a compared quantity (every passed or failed one has one)."""
    w = report.quantities[name].worst_state
    if w is None:
        raise ValueError(f"{name} of robot {report.name!r} was compared and has no worst state")
    return w


def _model_label(robot: Mapping[str, Any]) -> str:
    """``" (floating base)"``, ``" (3 mimic joints coupled)"``, both, or nothing (a fixed base of independent
    joints)."""
    parts = (["floating base"] if robot.get("base") == "floating" else []) + (
        [f"{len(robot['mimic'])} mimic joint(s) coupled"] if robot.get("mimic") else [])
    return f" ({', '.join(parts)})" if parts else ""


def status_word(e) -> str:
    """``pass``, ``pass at precision`` (a solve quantity within its per-state bound), ``pass (vacuous)`` (zero on
    both sides) or ``FAIL``."""
    if not e.passed:
        return "FAIL"
    return "pass at precision" if e.agrees_at_precision else "pass (vacuous)" if e.vacuous else "pass"


def robot_verdict(report: Report) -> str:
    """The robot's verdict word: ``FAIL``, ``pass (vacuous)``, ``pass at precision`` or ``pass``."""
    if not report.passed:
        return "FAIL"
    if report.diagnostics.get("vacuous"):
        return "pass (vacuous)"
    return "pass at precision" if any(e.agrees_at_precision and e.passed for e in report.quantities.values()) \
        else "pass"


def precision_lines(report: Report) -> list[str]:
    """What the solve quantities' verdicts rest on: each one over the tolerance somewhere (its bound, the states'
    cond(M)), the arbiter's verdict on each one over the tolerance (failing or passing at precision), what makes M
    ill-conditioned, a vacuous pass."""
    out = []
    for k, e in report.quantities.items():
        b = e.solve_bound
        if b is not None and b.states_over_tolerance:
            lo, hi = b.condition_range or (math.nan, math.nan)
            held = ("within its bound at every state" if not b.beyond_bound
                    else f"beyond its bound at {b.beyond_bound} of them")
            out.append(f"{k}: over the tolerance at {b.states_over_tolerance} state(s), {held} ({b.dtype}); nearest "
                       f"its limit state {b.state}: error {sci(b.error, 2)}, bound {sci(b.bound, 2)}, cond(M) "
                       f"{sci(b.condition_number, 2)} (over those states cond(M) {sci(lo, 2)} to {sci(hi, 2)})")
        if e.arbiter is not None:
            out.append(f"{k}: arbiter: {e.arbiter['sentence']}")
    d = report.diagnostics
    conditioning = d.get("conditioning")
    if conditioning:
        out.append(conditioning["sentence"])
    if d.get("vacuous"):
        out.append(f"vacuous pass: {d['vacuous']}")
    return out


def _compact_lines(report: Report) -> list[str]:
    """The quantity table of a compact report (:func:`to_markdown`): the failing quantities in full, the errors
    one line per reason, the passing ones in a table of their errors, the skips one line per reason."""
    rows = {k: row for k, row in zip(report.quantities, _quantity_rows(report))}
    q = report.quantities
    failing = [k for k in q if q[k].status.value == "failed"]
    passing = [k for k in q if q[k].status.value == "passed"]
    lines = []
    if failing:
        lines += ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
        lines += ["| " + " | ".join(_md_escape(c) for c in rows[k]) + " |" for k in failing]
    for status in ("error", "skipped"):
        by: dict = {}
        for k in q:
            if q[k].status.value == status:
                reason = " ".join(str(q[k].reason or "").split())
                by.setdefault("not given by the implementation" if reason == not_offered(k) else reason, []).append(k)
        lines += [""] + [f"- **{status}** ({', '.join(ks)}): {_md_escape(reason)}" for reason, ks in by.items()] \
            if by else []
    if passing:
        lines += ["", "| passed | max rel. error | median |", "|---|---|---|"]
        lines += [f"| {k}{'' if (w := status_word(q[k])) == 'pass' else f' ({w})'} | {rows[k][2]} | {rows[k][4]} |"
                  for k in passing]
    return lines


def _worst_state_blocks(report: Report, bad: list[str], compact: bool) -> list[str]:
    """The ``<details>`` blocks of the failing quantities' worst states: one per quantity with every input and both
    values; ``compact``: one per distinct state and inputs, naming the quantities that have it as worst state,
    with the inputs they take."""
    groups: dict = {}
    for k in bad:
        w = _worst_state(report, k).to_dict()
        keys = tuple(a for a in _ARGS[k] if a in w) if compact else ("q", "v", "a", "tau", "p", "ours", "ref")
        text = json.dumps(jsonable({a: w[a] for a in keys}))
        groups.setdefault((w["index"], text) if compact else (k,), (w["index"], text, []))[2].append(
            f"{k}({', '.join(_ARGS[k])})")
    out = []
    for index, text, calls in groups.values():
        out += [f"<details><summary>{html.escape(', '.join(calls))} at state {index}</summary>", "", "```json", text,
                "```", "", "</details>", ""]
    return out


def to_markdown(report: Report, *, compact: bool = False) -> str:
    """The report in Markdown. ``compact`` (the conformance matrix's ``reports.md``, many robots in one file): the
    table holds the failing quantities only, in full; the errors and the skips are one line per reason, the
    passing quantities a table of their errors (max, median; p99 in the JSON report); the error measure is left to
    the file's head; the failing quantities' worst states are one block per distinct state, with the inputs the
    quantities take (``ours`` and Pinocchio's values there are in the JSON report). Every verdict stays: each
    quantity is in exactly one of those places."""
    r, s = report.robot, report.settings
    verdict = "passed" if report.passed else "FAILED"
    lines = [
        f"## phasescrew validate: {md_code(r['name'])} {verdict}",
        "",
        f"{r['dof']} dof{_model_label(r)}, {md_code(r['source'])} (sha256 `{r['sha256'][:16]}`); {s['samples']} "
        f"states, seed {s['seed']}, "
        f"tolerance {s['tolerance']:g}; implementation {md_code(s['implementation'])} against Pinocchio "
        f"{md_text(report.versions['pinocchio'])}." + (f" Frames: {', '.join(md_code(f) for f in s['frames'])}."
                                                       if s.get("frames") else ""),
        "",
    ]
    if compact:
        lines += _compact_lines(report)
    else:
        lines += ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
        lines += ["| " + " | ".join(_md_escape(c) for c in row) + " |" for row in _quantity_rows(report)]
    said = diagnosis_lines(report)
    if said:
        lines += ["", "### Diagnosis", ""] + [f"- {_md_escape(x)}" for x in said]
        if search := _search_line(report):
            lines += ["", f"_{_md_escape(search)}._"]
    if said_precision := precision_lines(report):
        lines += ["", "### Precision", ""] + [f"- {_md_escape(x)}" for x in said_precision]
    lines += [""] if compact else ["", f"**Error measure.** {ERROR_MEASURE}.", ""]
    if "derivative_samples" in report.settings:
        lines += [f"**Derivatives.** {DERIVATIVE_MEASURE} ({report.settings['derivative_samples']} states).", ""]
    d = report.diagnostics
    diag = ([f"loader: {w}" for w in d["loader_warnings"]] + [f"Pinocchio: {n}" for n in d["pinocchio_notes"]]
            + list(d["notes"]))
    if diag:
        lines += ["### Diagnostics", ""] + [f"- {_md_escape(x)}" for x in diag] + [""]
    bad = [k for k in report.failed if report.quantities[k].status.value == "failed"]
    if bad:
        lines += ["### Worst states of the failing quantities", "",
                  "Reproduce with the inputs below (joint order: "
                  + ", ".join(md_code(j) for j in r["joint_names"]) + ")"
                  + ("; the values there, ours and Pinocchio's, are in the JSON report." if compact else "."), ""]
        lines += _worst_state_blocks(report, bad, compact)
    return "\n".join(lines) + "\n"


def write_markdown(report: Report, out) -> None:
    _emit(to_markdown(report), out)


# --------------------------------------------------------------------------- plots (see .plots)

def _data_uri(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


# --------------------------------------------------------------------------- HTML

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,sans-serif;margin:2em auto;max-width:1100px;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;padding:3px 8px;text-align:left;font-size:14px}
th{background:#f3f3f3}td.num{text-align:right;font-family:ui-monospace,monospace;white-space:nowrap}
.pass{color:#17692d;font-weight:600}.fail{color:#b00020;font-weight:600}.skip{color:#777}
code,pre{font-family:ui-monospace,monospace;font-size:12px}pre{background:#f7f7f7;padding:8px;overflow-x:auto}
img{max-width:100%;border:1px solid #eee}.measure{background:#f7f7f7;padding:8px;font-size:13px}
"""


def _page(title: str, body: str) -> str:
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head><body>\n{body}\n</body></html>\n")


def _status_cell(status: str) -> str:
    cls = {"passed": "pass", "failed": "fail", "error": "fail", "skipped": "skip"}[status]
    return f'<td class="{cls}">{html.escape(status)}</td>'


def to_html(report: Report) -> str:
    r, s, d = report.robot, report.settings, report.diagnostics
    esc = html.escape
    verdict = '<span class="pass">passed</span>' if report.passed else '<span class="fail">FAILED</span>'
    parts = [
        f"<h1>phasescrew validate: {esc(r['name'])} {verdict}</h1>",
        f"<p>{r['dof']} dof{esc(_model_label(r))}; source <code>{esc(r['source'])}</code>; "
        f"sha256 <code>{esc(r['sha256'])}</code><br>"
        f"{s['samples']} states, seed {s['seed']}, tolerance {s['tolerance']:g}; implementation "
        f"<code>{esc(s['implementation'])}</code> against Pinocchio {esc(report.versions['pinocchio'])} "
        f"(phasescrew {esc(report.versions['phasescrew'])}, numpy {esc(report.versions['numpy'])}, "
        f"Python {esc(report.versions['python'])})"
        + (f"<br>frames: {esc(', '.join(s['frames']))}" if s.get("frames") else "") + "</p>",
        "<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in HEADER) + "</tr>",
    ]
    for row, k in zip(_quantity_rows(report), report.quantities):
        status = report.quantities[k].status.value
        cells = "".join(f'<td class="num">{esc(c)}</td>' for c in row[2:7])
        parts.append(f"<tr><td>{k}</td>{_status_cell(status)}{cells}<td>{esc(row[7])}</td><td>{esc(row[8])}</td></tr>")
    parts.append("</table>")
    said = diagnosis_lines(report)
    if said:
        parts.append("<h2>Diagnosis</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in said) + "</ul>")
        if search := _search_line(report):
            parts.append(f"<p><i>{esc(search)}.</i></p>")
    if said_precision := precision_lines(report):
        parts.append("<h2>Precision</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in said_precision) + "</ul>")
    parts.append(f'<p class="measure"><b>Error measure.</b> {esc(ERROR_MEASURE)}.</p>')
    if "derivative_samples" in report.settings:
        parts.append(f'<p class="measure"><b>Derivatives.</b> {esc(DERIVATIVE_MEASURE)} '
                     f'({report.settings["derivative_samples"]} states).</p>')
    parts.append(f'<img alt="per-state error histograms of {esc(r["name"])}" '
                 f'src="{_data_uri(histogram_png(report))}">')
    diag = ([f"loader: {w}" for w in d["loader_warnings"]] + [f"Pinocchio: {n}" for n in d["pinocchio_notes"]]
            + list(d["notes"]))
    if diag:
        parts.append("<h2>Diagnostics</h2><ul>" + "".join(f"<li>{esc(x)}</li>" for x in diag) + "</ul>")
    shown = [k for k in report.quantities if report.quantities[k].status.value in ("passed", "failed")]
    if shown:
        parts.append("<h2>Worst states</h2><p>Inputs and both values at the worst state of each quantity; "
                     "joint order: " + ", ".join(f"<code>{esc(j)}</code>" for j in r["joint_names"]) + ".</p>")
        for k in shown:
            w = _worst_state(report, k).to_dict()
            body = json.dumps(jsonable({a: w[a] for a in ("q", "v", "a", "tau", "p", "ours", "ref")}), indent=1)
            opened = " open" if report.quantities[k].status.value == "failed" else ""
            parts.append(f"<details{opened}><summary>{k}({', '.join(_ARGS[k])}) at state {w['index']}</summary>"
                         f"<pre>{esc(body)}</pre></details>")
    return _page(f"phasescrew validate: {r['name']}", "\n".join(parts))


def write_html(report: Report, out) -> None:
    _emit(to_html(report), out)


# --------------------------------------------------------------------------- index over robots

def _errors(report: Report) -> list[str]:
    return [k for k in report.quantities if report.quantities[k].status.value == "error"]


def error_lines(report: Report) -> list[str]:
    """``"error in mass_matrix, gravity_torque: ValueError: ..."``: the quantities in error, one line per distinct
    exception (the terminal's view of the error rows); the exception's own text, whole (its last line when it
    has several: ``Type: message``)."""
    groups: dict = {}
    for k in _errors(report):
        reason = str(report.quantities[k].reason or "")
        last = [line for line in reason.splitlines() if line.strip()]
        groups.setdefault(" ".join((last[-1] if last else reason).split()), []).append(k)
    return [f"error in {', '.join(names)}: {reason}" for reason, names in groups.items()]


def _causes(report: Report) -> list[dict]:
    """The distinct shown causes of the failing quantities (:func:`~.shown.shown`), worst quantity first."""
    out, seen = [], set()
    order = sorted((k for k in report.quantities if report.quantities[k].diagnosis),
                   key=lambda k: -(report.quantities[k].max_rel_error or 0.0))
    for k in order:
        top = shown(report.quantities[k].diagnosis)
        if top is None or top.label in seen:
            continue
        seen.add(top.label)
        out.append({"hypothesis": top.hypothesis, "target": top.target or None, "explains": top.explains,
                    "label": top.label})
    return out


def _summary(report: Report, stem: str | None = None) -> dict:
    k, err = report.worst()
    return {"name": report.name, "dof": report.robot["dof"], "passed": report.passed,
            "failed": report.failed, "skipped": report.skipped, "errors": _errors(report),
            "causes": _causes(report), "worst_quantity": k, "worst_rel_error": err,
            "max_condition_number": report.diagnostics["max_condition_number"],
            "files": {ext: f"{stem or file_stem(report.name)}.{ext}" for ext in ("json", "md", "html")}}


def index_dict(reports, stems=None) -> dict:
    reports = list(reports)
    stems = list(stems) if stems is not None else [None] * len(reports)
    s = reports[0].settings if reports else {}
    return jsonable({
        "schema": INDEX_SCHEMA,
        "report_schema": schemas.VALIDATE,
        "settings": s,
        "versions": reports[0].versions if reports else {},
        "error_measure": ERROR_MEASURE,
        "robots": [_summary(r, st) for r, st in zip(reports, stems)],
        "passed": all(r.passed for r in reports),
    })


def write_index_json(reports, out, stems=None) -> None:
    _emit(json.dumps(index_dict(reports, stems), indent=2, allow_nan=False) + "\n", out)


def summary_table(reports, stems=None) -> list[tuple[str, ...]]:
    """Rows ``(robot, dof, verdict, worst quantity, its max error, x tolerance, failed, error, cause)``, a header first.

    ``robot`` is the stem the robot's files are named by (``stems``; default
    the file stem of its name). The worst quantity is the compared one with
    the largest error (a quantity in error has none; ``error`` lists them);
    ``failed`` lists the quantities over the tolerance; ``cause`` the distinct
    top causes of the diagnosis, worst quantity first.
    """
    reports = list(reports)
    stems = list(stems) if stems is not None else [file_stem(r.name) for r in reports]
    rows: list[tuple[str, ...]] = [("robot", "dof", "verdict", "worst quantity", "max rel. error", "x tolerance", "failed", "error", "cause")]
    for r, stem in zip(reports, stems):
        k, err = r.worst()
        failed = [q for q in r.failed if r.quantities[q].status.value == "failed"]
        causes = "; ".join(c["label"] for c in _causes(r))
        rows.append((stem, str(r.robot["dof"]) + _model_label(r.robot), robot_verdict(r), k or "-",
                     sci(err, 2) if err is not None else "-", _times_tolerance(err, tolerance_used(r, k)),
                     ", ".join(failed) or "-", ", ".join(_errors(r)) or "-", causes or "-"))
    return rows


def index_markdown(reports, stems=None) -> str:
    reports = list(reports)
    stems = list(stems) if stems is not None else [file_stem(r.name) for r in reports]
    n_fail = sum(not r.passed for r in reports)
    s = reports[0].settings if reports else {}
    lines = [f"## phasescrew validate: {len(reports) - n_fail} of {len(reports)} robots pass", ""]
    if s:
        lines += [f"{s['samples']} states per robot, seed {s['seed']}, tolerance {s['tolerance']:g}; "
                  f"implementation {md_code(s['implementation'])} against Pinocchio.", ""]
    rows = summary_table(reports, stems)
    lines.append("| " + " | ".join(rows[0]) + " | report |")
    lines.append("|" + "---|" * (len(rows[0]) + 1))
    for row, stem in zip(rows[1:], stems):
        lines.append("| " + " | ".join(_md_escape(c) for c in row) + f" | [{md_text(stem)}.md]({stem}.md) |")
    lines += ["", f"**Error measure.** {ERROR_MEASURE}.", ""]
    return "\n".join(lines) + "\n"


def write_index_markdown(reports, out, stems=None) -> None:
    _emit(index_markdown(reports, stems), out)


def index_html(reports, stems=None) -> str:
    reports = list(reports)
    stems = list(stems) if stems is not None else [file_stem(r.name) for r in reports]
    esc = html.escape
    n_fail = sum(not r.passed for r in reports)
    parts = [f"<h1>phasescrew validate: {len(reports) - n_fail} of {len(reports)} robots pass</h1>"]
    if reports:
        s = reports[0].settings
        parts.append(f"<p>{s['samples']} states per robot, seed {s['seed']}, tolerance {s['tolerance']:g}; "
                     f"implementation <code>{esc(s['implementation'])}</code> against Pinocchio "
                     f"{esc(reports[0].versions['pinocchio'])}.</p>")
    rows = summary_table(reports, stems)
    parts.append("<table><tr>" + "".join(f"<th>{esc(c)}</th>" for c in rows[0]) + "</tr>")
    for r, row, stem in zip(reports, rows[1:], stems):
        cls = "pass" if r.passed else "fail"
        parts.append(f'<tr><td><a href="{esc(stem)}.html">{esc(row[0])}</a></td><td class="num">{row[1]}</td>'
                     f'<td class="{cls}">{row[2]}</td><td>{esc(row[3])}</td><td class="num">{row[4]}</td>'
                     f'<td class="num">{row[5]}</td>' + "".join(f"<td>{esc(c)}</td>" for c in row[6:]) + "</tr>")
    parts.append("</table>")
    if reports:
        parts.append(f'<img alt="worst error of each robot, in order of degrees of freedom" '
                     f'src="{_data_uri(dof_png(reports, stems))}">')
    parts.append(f'<p class="measure"><b>Error measure.</b> {esc(ERROR_MEASURE)}.</p>')
    return _page("phasescrew validate: index", "\n".join(parts))


def write_index_html(reports, out, stems=None) -> None:
    _emit(index_html(reports, stems), out)


def write_index(reports, out_dir, stems=None) -> dict[str, Path]:
    """Write ``index.json``, ``index.md`` and ``index.html`` into ``out_dir`` as one set (all or nothing)."""
    reports = list(reports)
    out = Path(out_dir)
    texts = {out / "index.json": json.dumps(index_dict(reports, stems), indent=2, allow_nan=False) + "\n",
             out / "index.md": index_markdown(reports, stems), out / "index.html": index_html(reports, stems)}
    write_set(texts)
    return {p.suffix.lstrip("."): p for p in texts}


def report_texts(report: Report) -> dict[str, str]:
    """``{"json": text, "md": text, "html": text}``: the three reports of one robot, rendered in memory."""
    return {"json": to_json(report), "md": to_markdown(report), "html": to_html(report)}


def write_report(report: Report, out_dir, stem: str | None = None) -> dict[str, Path]:
    """Write ``<stem>.json``, ``.md`` and ``.html`` into ``out_dir`` as one set; return the paths.

    ``stem`` defaults to the robot name with ``/`` replaced by ``__``. All
    three are rendered first, then written to temporary files and renamed
    together (:func:`~phasescrew._io.write_set`): the set is written whole
    or not at all.
    """
    stem = stem or file_stem(report.name)
    texts = report_texts(report)
    paths = {key: Path(out_dir) / f"{stem}.{key}" for key in ("json", "md", "html")}
    write_set({paths[key]: texts[key] for key in paths})
    return paths
