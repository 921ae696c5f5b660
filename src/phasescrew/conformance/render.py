"""``conformance.md`` (fits a CI job summary) and a self-contained ``conformance.html``, from ``conformance.json``.

Both are functions of the document of :func:`.run.document` alone, so they
say exactly what the JSON says.

* Markdown: one table, robots × implementations; a cell is ``✓`` and the
  largest error over the quantities the implementation gives when all of
  them pass, ``✗`` with the failing quantities and the largest error when
  some disagree, and the quantities in ``error`` or ``skipped``; each cell
  links to its implementation's ``<peer>/reports.md`` (every robot's report
  where something did not pass) or, when all passed, ``<peer>/index.md``. Then the
  disagreements, each failing quantity with the cause its diagnosis shows
  (:func:`phasescrew.report.shown`), the errors and skips with their
  reasons (whole: a peer's own message is never cut) and the peers' versions and times.
* HTML: the same matrix (each cell linking to its implementation's page, as in the Markdown, and naming on
  hover the quantities that did not pass), then one heatmap per quantity (robots × peers),
  each cell coloured by its largest relative error on a log scale — greens
  up to the tolerance, oranges to reds above it, so the tolerance is where
  the colour jumps — and showing that error; the colour bar marks the tolerance; then the disagreements with
  their causes (as in the Markdown) and the errors and skips with their reasons, once per cell and reason. No scripts, no external resources; the colours are CSS classes
  (:func:`to_html` says what keeps the page small).
"""

from __future__ import annotations

import html
import math

from .._markdown import md_cell, md_code, md_text
from ..report.shown import cause_label
from ..contract.quantities import ALL_NAMES as QUANTITIES     # the values, then the derivatives

__all__ = ["SHORT", "INDEX_PAGE", "REPORTS_PAGE", "report_page", "cell_summary", "to_json", "to_markdown", "to_html",
           "LOG_RANGE"]

#: Short names of the quantities in the tables.
SHORT = {"mass_matrix": "M", "gravity_torque": "g", "coriolis_matrix": "C", "inverse_dynamics": "ID",
         "bias_force": "h", "forward_dynamics": "FD", "kinetic_energy": "Ek", "potential_energy": "Ep",
         "momentum": "p", "momentum_rate": "dp/dt", "dH_dq": "dH/dq", "dH_dp": "dH/dp", "hamiltonian": "H",
         "space_jacobian": "J", "total_momentum": "Ptot", "dtau_dq": "dID/dq", "dtau_dv": "dID/dv", "dg_dq": "dg/dq",
         "dM_dq": "dM/dq", "dFD_dq": "dFD/dq", "dFD_dv": "dFD/dv", "M_inv": "M^-1", "dpdot_dq": "d(dp/dt)/dq",
         "dpdot_dp": "d(dp/dt)/dp", "frame_poses": "Xf", "center_of_mass": "c", "com_jacobian": "Jc",
         "centroidal_momentum_matrix": "AG", "centroidal_momentum": "hG", "centroidal_momentum_rate": "dhG/dt",
         "dh_dq": "dhG/dq", "dhdot_dq": "d(dhG/dt)/dq", "dhdot_dv": "d(dhG/dt)/dv", "dhdot_da": "d(dhG/dt)/da",
         **{f"{stem}_{ref}": f"{short}({tag})" for stem, short in (("frame_velocity", "Vf"), ("frame_jacobian", "Jf"),
                                                                  ("frame_jacobian_dot_v", "dJf.v"),
                                                                  ("frame_acceleration", "Af"),
                                                                  ("frame_classical_acceleration", "af"))
            for ref, tag in (("local", "L"), ("world", "W"), ("local_world_aligned", "LWA"))}}

#: The colour scale's decades: errors below 10**LOG_RANGE[0] (exact zeros included) get its first colour.
LOG_RANGE = (-17, 1)

def _num(x) -> float | None:
    if x is None:
        return None
    if isinstance(x, str):
        return math.inf if x in ("inf", "nan") else -math.inf
    return float(x)


def _fmt(x) -> str:
    x = _num(x)
    if x is None:
        return "-"
    return "inf/nan" if not math.isfinite(x) else f"{x:.1e}"


def _whole(text: str | None) -> str:
    """A reason on one line, whole (a peer's own message is never cut)."""
    return " ".join(str(text or "").split())


def _index(doc: dict) -> dict:
    cells: dict = {}
    for row in doc["rows"]:
        cells.setdefault((row["peer"], row["robot"]), []).append(row)
    return cells


def _robots(doc: dict) -> list[str]:
    return list(doc["settings"]["robots"])


def _columns(doc: dict) -> list[dict]:
    return list(doc["peers"])


def cell_summary(rows) -> dict:
    """``{"kind", "worst", "failed", "errors", "skipped"}`` of one peer on one robot.

    ``kind``: ``agrees`` (every compared quantity passes), ``disagrees``
    (some fail), ``precision`` (none fails but some exceed the tolerance
    within the band of the dtype the peer computes in: ``agrees_at_precision``,
    a pass for the quantities that solve with ``M``,
    the mark ``≈``), ``error`` (nothing compared, some error), ``skipped``
    (nothing compared, nothing in error), ``none`` (no rows).
    """
    failed = [r["quantity"] for r in rows if r["status"] == "failed" and not r.get("agrees_at_precision")]
    at_precision = [r["quantity"] for r in rows if r["status"] in ("passed", "failed") and r.get("agrees_at_precision")]
    errors = [r["quantity"] for r in rows if r["status"] == "error"]
    skipped = [r["quantity"] for r in rows if r["status"] == "skipped"]
    compared = [r for r in rows if r["status"] in ("passed", "failed")]
    worst = max((x for r in compared if (x := _num(r["max_rel_error"])) is not None), default=None)
    if failed:
        kind = "disagrees"
    elif at_precision:
        kind = "precision"
    elif compared:
        kind = "agrees"
    elif errors:
        kind = "error"
    elif rows:
        kind = "skipped"
    else:
        kind = "none"
    dtypes = sorted({r["dtype"] for r in compared if r.get("dtype")})
    return {"kind": kind, "worst": worst, "failed": failed, "errors": errors, "skipped": skipped,
            "at_precision": at_precision, "dtypes": dtypes}


#: Per implementation: ``index.md`` (one line per robot) and ``reports.md`` (the full validate report of every
#: robot where some quantity failed or raised); every robot's JSON report is in ``reports.json.xz``.
INDEX_PAGE, REPORTS_PAGE = "index.md", "reports.md"


def to_json(doc: dict) -> str:
    """``conformance.json``'s text: the settings and peers indented, then one row per line without spaces (a sixth
    smaller than indenting every row, and 6 % smaller again than ``", "``/``": "``; a diff of two runs shows which
    rows changed)."""
    import json
    head = json.dumps({k: v for k, v in doc.items() if k != "rows"}, indent=1, allow_nan=False)
    rows = ",\n".join("  " + json.dumps(r, separators=(",", ":"), allow_nan=False) for r in doc.get("rows", []))
    return head[:-2] + ',\n "rows": [\n' + rows + "\n ]\n}\n"


def report_page(summary: dict) -> str:
    """The page a cell links to, in its implementation's folder: the full reports when a quantity failed or
    raised, the index when every compared quantity passed (skips are the peer's, said in the index)."""
    return INDEX_PAGE if summary["kind"] == "agrees" and not summary["errors"] else REPORTS_PAGE


def _names(quantities) -> str:
    return " ".join(SHORT[k] for k in quantities)


def _cell_text(s: dict) -> str:
    parts = []
    if s["kind"] == "agrees":
        parts.append(f"✓ {_fmt(s['worst'])}")
    elif s["kind"] == "disagrees":
        parts.append(f"✗ {_fmt(s['worst'])} {_names(s['failed'])}")
    elif s["kind"] == "precision":
        parts.append(f"≈ {_fmt(s['worst'])} at {'/'.join(s['dtypes'])}")
    elif s["kind"] == "skipped":
        return "skipped"
    elif s["kind"] == "error":
        return "error"
    if s["errors"]:
        parts.append(f"error: {_names(s['errors'])}")
    return " · ".join(parts)


def _header(doc: dict) -> str:
    s, v = doc["settings"], doc["versions"]
    iso = f"each implementation in a child process, {s['timeout']:g} s per robot" if s.get("isolate") else \
        "implementations run in process"
    model = ""
    if "floating_base" in s:
        model = ("; floating base: a free joint (root_joint) at each robot's root, against Pinocchio's free-flyer model"
                 if s["floating_base"] else "; fixed base") + ("; mimic joints coupled" if s.get("mimic") else "")
    return (f"{s['samples']} states per robot (seed {s['seed']}), tolerance {s['tolerance']:g}, against Pinocchio "
            f"{v['pinocchio']} (phasescrew {v['phasescrew']}, numpy {v['numpy']}, Python {v['python']}); {iso}{model}.")


# --------------------------------------------------------------------------- Markdown

def _md(text: str) -> str:
    """Text that may quote names, for a cell or a list item: escaped Markdown (:mod:`phasescrew._markdown`)."""
    return md_cell(md_text(text))


def to_markdown(doc: dict) -> str:
    cells = _index(doc)
    peers = _columns(doc)
    robots = _robots(doc)
    reports = doc.get("reports", {})
    n_dis = sum(cell_summary(rows)["kind"] == "disagrees" for rows in cells.values())
    lines = [f"## phasescrew conformance: {len(peers)} implementations × {len(robots)} robots against Pinocchio", "",
             _header(doc), "",
             "Cell: ✓ every quantity the implementation gives is within the tolerance (largest relative error "
             "shown); ≈ over the tolerance but within the band of the precision the implementation computes in (float32: "
             "10 dof eps, times the componentwise error bound of each state's solve for the quantities that solve "
             "M x = b; see `phasescrew.reference.precision`; `agrees_at_precision` in the JSON); ✗ the largest "
             "error and the quantities over the tolerance; `error`: refused, raised or "
             "crashed (reason below); `skipped`: cannot represent this robot. "
             + ", ".join(f"{v} {k}" for k, v in SHORT.items()) + ".", ""]
    head = ["robot"] + [p["name"] + ("" if p["available"] else " (n/a)") for p in peers]
    lines.append("| " + " | ".join(head) + " |")
    lines.append("|" + "---|" * len(head))
    for robot in robots:
        row = [md_cell(md_code(robot))]
        for p in peers:
            if not p["available"]:
                row.append("n/a")
                continue
            s = cell_summary(cells.get((p["name"], robot), []))
            text = _cell_text(s) if s["kind"] != "none" else "-"
            stem = reports.get(p["name"], {}).get(robot)
            row.append(f"[{_md(text)}]({p['name']}/{report_page(s)})" if stem else _md(text))
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", f"**{n_dis} disagreement(s).** Error measure: {doc['error_measure']}.", ""]
    dis = _disagreements(cells, _md)
    if dis:
        lines += ["### Disagreements", ""]
        lines += [f"- {md_code(peer)} on {md_code(robot)}: {worst}" + (f"; {_md(cause)}" if cause else "")
                  for peer, robot, worst, cause in dis]
        lines.append("")
    notes = [f"- {md_code(peer)} on {md_code(robot)}, {status} ({qs}): {_md(reason)}"
             for peer, robot, status, qs, reason in _notes(cells)]
    if notes:
        lines += ["<details><summary>Errors and skips, with their reasons</summary>", ""] + notes + ["", "</details>",
                                                                                                    ""]
    lines += ["### Implementations", "", "| name | version | available | time (s) | note |", "|---|---|---|---|---|"]
    for p in peers:
        t = sum(doc.get("timings_s", {}).get(p["name"], {}).values())
        lines.append(f"| {_md(p['name'])} | {_md(p['version'] or '-')} | {'yes' if p['available'] else 'no'} | "
                     f"{t:.1f} | {_md(_whole(p['reason'])) if p['reason'] else ''} |")
    lines += ["", "Time: the implementation's seconds over all robots (its process start, model build and every "
                  "quantity), not a benchmark.", ""]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- HTML

_LOW = ((0x1a, 0x98, 0x50), (0xd9, 0xef, 0x8b))       # dark green (tiny errors) -> light green (the tolerance)
_HIGH = ((0xfd, 0xae, 0x61), (0xa5, 0x00, 0x26))      # orange (just over) -> dark red (order one)


def _mix(a, b, f: float) -> str:
    f = min(max(f, 0.0), 1.0)
    return "#" + "".join(f"{round(x + (y - x) * f):02x}" for x, y in zip(a, b))


def colour(err, tolerance: float) -> str:
    """The cell colour of an error on the log scale: green shades up to ``tolerance``, oranges to reds above."""
    lo, hi = LOG_RANGE
    e = _num(err)
    x = hi if e is None or not math.isfinite(e) else (lo if e <= 0 else min(max(math.log10(e), lo), hi))
    t = min(max(math.log10(tolerance), lo), hi) if tolerance > 0 else lo
    if e is not None and e <= tolerance:
        return _mix(*_LOW, (x - lo) / (t - lo) if t > lo else 1.0)
    return _mix(*_HIGH, (x - t) / (hi - t) if hi > t else 1.0)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,sans-serif;margin:2em auto;max-width:1300px;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:0.6em 0 1.4em}th,td{border:1px solid #ccc;padding:3px 7px;font-size:13px}
th{background:#f3f3f3;text-align:left}td.c,.h td{text-align:center;font-family:ui-monospace,monospace;font-size:12px}
td.c a{color:inherit;text-decoration:none;display:block}td.over{outline:2px solid #000;outline-offset:-2px;font-weight:700}
td.prec{outline:2px dashed #1a5fb4;outline-offset:-3px}td.err{background:#555;color:#fff}td.skip{background:#eee;color:#777}td.na{background:repeating-linear-gradient(45deg,#f4f4f4,#f4f4f4 4px,#e2e2e2 4px,#e2e2e2 8px);color:#777}
.legend td{width:3.2em;height:1.2em;font-size:11px;text-align:center;padding:1px}.legend td.tol{outline:3px solid #000}
.m{background:#f7f7f7;padding:8px;font-size:13px}code{font-family:ui-monospace,monospace;font-size:12px}
"""


def _legend(tolerance: float) -> str:
    lo, hi = LOG_RANGE
    cells, labels = [], []
    t = round(math.log10(tolerance)) if tolerance > 0 else None
    for d in range(lo, hi + 1):
        cls = ' class="tol"' if d == t else ""
        cells.append(f'<td{cls} style="background:{colour(10.0 ** d, tolerance)}"></td>')
        labels.append(f"<td{cls}>1e{d}</td>")
    return ('<table class="legend"><tr>' + "".join(cells) + "</tr><tr>" + "".join(labels) + "</tr></table>"
            f"<p class=\"m\">Colour: the largest relative error over the states, log scale; the outlined decade is "
            f"the tolerance {tolerance:g} (greens pass, oranges and reds fail; an outlined cell fails). Grey: "
            f"error; light: skipped; hatched: peer not installed; dashed outline (≈): over the tolerance but "
            f"within the band of the dtype the peer computes in (agrees at its precision). Each cell of the first "
            f"matrix links to its implementation's reports and, on hover, names the quantities that did not pass; "
            f"the reasons of errors and skips are listed once, below the heatmaps.</p>")


class _Palette:
    """The heatmap colours as CSS classes (``k0``, ``k1``, ...), one per colour used: a cell says ``class="c k3"``
    instead of repeating its ``style="background:#..."`` (the colours are exactly :func:`colour`'s)."""

    def __init__(self) -> None:
        self.classes: dict[str, str] = {}

    def __call__(self, err, tolerance: float) -> str:
        c = colour(err, tolerance)
        return self.classes.setdefault(c, f"k{len(self.classes)}")

    def css(self) -> str:
        return "".join(f"td.{k}{{background:{c}}}" for c, k in self.classes.items())


def _not_passed(rows) -> str:
    """The hover text of a matrix cell: its quantities that did not pass, by status (short names; the reasons are
    in the list of errors and skips)."""
    by: dict = {}
    for r in rows:
        if r["status"] != "passed":
            word = "≈ at precision" if r.get("agrees_at_precision") else r["status"]
            by.setdefault(word, []).append(SHORT[r["quantity"]])
    return "; ".join(f"{w}: {' '.join(qs)}" for w, qs in by.items())


def _td(peer: dict, robot: str, rows, reports: dict, tolerance: float, text_of, paint, linked: bool) -> str:
    """One cell: the matrix's (``linked``: its report page and the hover text) or a heatmap's (the error only)."""
    esc = html.escape
    if not peer["available"]:
        return '<td class="c na">n/a</td>'
    s = cell_summary(rows)
    text = esc(text_of(s))
    if linked:
        title = _not_passed(rows)
        hover = f' title="{esc(title)}"' if title else ""
        if reports.get(peer["name"], {}).get(robot):
            text = f'<a href="{esc(peer["name"])}/{report_page(s)}">{text}</a>'
    else:
        hover = ""
    c = "c " if linked else ""                  # a heatmap's table centres its cells itself (class h)
    if s["kind"] in ("agrees", "disagrees", "precision"):
        cls = {"disagrees": "over ", "precision": "prec "}.get(s["kind"], "")
        return f'<td class="{c}{cls}{paint(s["worst"], tolerance)}"{hover}>{text}</td>'
    cls = {"error": "err", "skipped": "skip"}.get(s["kind"], "skip")
    return f'<td class="{c}{cls}"{hover}>{text}</td>'


def _matrix(doc: dict, rows_of, text_of, paint, linked: bool = False, peers=None) -> str:
    """A table robots × ``peers`` (default: every implementation): the matrix (``linked``) or a heatmap."""
    esc = html.escape
    reports = doc.get("reports", {})
    tol = float(doc["settings"]["tolerance"])
    peers = _columns(doc) if peers is None else peers
    out = [("<table>" if linked else '<table class="h">') + "<tr><th>robot</th>"
           + "".join(f"<th>{esc(p['name'])}</th>" for p in peers) + "</tr>"]
    for robot in _robots(doc):
        out.append(f"<tr><th><code>{esc(robot)}</code></th>"
                   + "".join(_td(p, robot, rows_of(p["name"], robot), reports, tol, text_of, paint, linked)
                             for p in peers) + "</tr>")
    out.append("</table>")
    return "".join(out)


def _disagreements(cells: dict, escape) -> list[tuple[str, str, str, str | None]]:
    """``(peer, robot, the failing quantities with their errors and causes, the explaining cause's evidence)`` of
    every cell that disagrees: the same list in the Markdown and the HTML (``escape``: of the cause labels)."""
    out = []
    for (peer, robot), rows in cells.items():
        if cell_summary(rows)["kind"] != "disagrees":
            continue
        worst = ", ".join(f"{SHORT[r['quantity']]} {_fmt(r['max_rel_error'])}"
                          + (f" ({escape(label)})" if (label := cause_label(r.get("diagnosis"))) != "-" else "")
                          for r in rows if r["status"] == "failed")
        cause = next((r["diagnosis"][0]["evidence"] for r in rows if r["status"] == "failed" and r.get("diagnosis")
                      and r["diagnosis"][0].get("explains")), None)
        out.append((peer, robot, worst, cause))
    return out


def _notes(cells: dict) -> list[tuple[str, str, str, str, str]]:
    """``(peer, robot, status, quantities, reason)``: every error and skip, one per cell and distinct reason (whole)."""
    notes = []
    for (peer, robot), rows in cells.items():
        for status in ("error", "skipped"):
            reasons: dict = {}
            for r in rows:
                if r["status"] == status:
                    reasons.setdefault(_whole(r["reason"]), []).append(SHORT[r["quantity"]])
            notes += [(peer, robot, status, " ".join(qs), reason) for reason, qs in reasons.items()]
    return notes


def to_html(doc: dict) -> str:
    """The page (module docstring). What makes it small, each said here once: the heatmap colours are CSS classes
    (:class:`_Palette`), the per-quantity heatmaps' cells carry their error only (the first matrix links every
    cell and names on hover the quantities that did not pass), a heatmap has columns only for the implementations
    with a row of its quantity (the first matrix has every implementation), and the reasons of errors and skips
    are listed once per cell and reason instead of in every heatmap's hover text (on the 17 × 9 matrix with its
    3,264 rows: 0.95 MB before, 0.22 MB after)."""
    esc = html.escape
    cells = _index(doc)
    tol = float(doc["settings"]["tolerance"])
    peers = _columns(doc)
    paint = _Palette()
    parts = [f"<h1>phasescrew conformance: {len(peers)} implementations × {len(_robots(doc))} robots "
             f"against Pinocchio</h1>", f"<p>{esc(_header(doc))}</p>", _legend(tol),
             "<h2>Every quantity each implementation gives</h2>",
             "<p>✓ all within the tolerance (largest error shown), ≈ over it but within the band of the peer's "
             "precision (float32: 10 dof eps), ✗ the largest error and the quantities over it. "
             + esc(", ".join(f"{v} {k}" for k, v in SHORT.items())) + ".</p>",
             _matrix(doc, lambda p, r: cells.get((p, r), []), lambda s: _cell_text(s) if s["kind"] != "none" else "-",
                     paint, linked=True)]
    for k in QUANTITIES:
        offering = {row["peer"] for row in doc["rows"] if row["quantity"] == k}
        if not offering:
            continue
        parts.append(f"<h2>{esc(k)} ({esc(SHORT[k])})</h2>")
        parts.append(_matrix(doc, lambda p, r, k=k: [x for x in cells.get((p, r), []) if x["quantity"] == k],
                             lambda s: (("≈ " if s["kind"] == "precision" else "") + _fmt(s["worst"])
                                        if s["kind"] in ("agrees", "disagrees", "precision")
                                        else {"none": "–"}.get(s["kind"], s["kind"])), paint,
                             peers=[p for p in peers if p["name"] in offering]))
    dis = _disagreements(cells, str)
    if dis:
        parts.append("<h2>Disagreements</h2><ul>" + "".join(
            f"<li><code>{esc(peer)}</code> on <code>{esc(robot)}</code>: {esc(worst)}"
            + (f"; {esc(cause)}" if cause else "") + "</li>" for peer, robot, worst, cause in dis) + "</ul>")
    notes = _notes(cells)
    if notes:
        parts.append("<h2>Errors and skips, with their reasons</h2><ul>" + "".join(
            f"<li><code>{esc(peer)}</code> on <code>{esc(robot)}</code>, {status} ({esc(qs)}): {esc(reason)}</li>"
            for peer, robot, status, qs, reason in notes) + "</ul>")
    parts.append("<h2>Implementations</h2><table><tr><th>name</th><th>version</th><th>available</th>"
                 "<th>time (s)</th><th>note</th></tr>")
    for p in peers:
        t = sum(doc.get("timings_s", {}).get(p["name"], {}).values())
        parts.append(f"<tr><td>{esc(p['name'])}</td><td>{esc(p['version'] or '-')}</td>"
                     f"<td>{'yes' if p['available'] else 'no'}</td><td>{t:.1f}</td>"
                     f"<td>{esc(p['reason'] or '')}</td></tr>")
    parts.append("</table>")
    parts.append(f'<p class="m"><b>Error measure.</b> {esc(doc["error_measure"])}. Time: the implementation\'s '
                 "seconds over all robots (process start, model build, every quantity), not a benchmark.</p>")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>phasescrew conformance</title>"
            f"<style>{_CSS}{paint.css()}</style></head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
