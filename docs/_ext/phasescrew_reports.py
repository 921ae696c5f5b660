"""Sphinx extension: the figures the pages quote, generated at build time from the committed reports.

At ``builder-inited`` it reads ``reports/conformance/conformance.json``, ``reports/paper/paper.json``,
``reports/bench/bench.json`` and ``reports/upstream/index.json`` and writes MyST fragments into ``docs/_generated/`` (the pages pull them in with
``{include}``), and copies the committed HTML reports and plots into ``docs/_generated/extra/reports/``
(served beside the pages through ``html_extra_path``). Nothing quoted is typed by hand, so a report
regenerated and committed changes the documentation with it. ``fragments(root)`` is what the tests call.
"""

from __future__ import annotations

import json
import math
import shutil
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = Path(__file__).resolve().parents[1] / "_generated"


def _fmt(x) -> str:
    """As the matrix writes an error: ``1.2e-16``, ``inf/nan`` for one that is not finite, ``-`` for none."""
    if x is None:
        return "-"
    x = float("inf") if isinstance(x, str) else float(x)
    return f"{x:.1e}" if math.isfinite(x) else "inf/nan"


def conformance_fragments(doc: dict) -> dict[str, str]:
    from phasescrew.conformance.render import SHORT, cell_summary
    from phasescrew.report.shown import shown
    s = doc["settings"]
    peers = list(doc["settings"]["peers"])
    cells: dict = {}
    for row in doc["rows"]:
        cells.setdefault((row["peer"], row["robot"]), []).append(row)

    def text(rows) -> str:
        c = cell_summary(rows)
        if c["kind"] == "agrees":
            out = f"✓ {_fmt(c['worst'])}"
        elif c["kind"] == "disagrees":
            out = f"✗ {_fmt(c['worst'])} " + " ".join(SHORT[k] for k in c["failed"])
        else:
            return {"error": "error", "skipped": "skipped", "none": "-"}[c["kind"]]
        return out + (" · error: " + " ".join(SHORT[k] for k in c["errors"]) if c["errors"] else "")

    lines = ["| robot | " + " | ".join(peers) + " |", "|---" * (len(peers) + 1) + "|"]
    for robot in s["robots"]:
        lines.append(f"| `{robot}` | " + " | ".join(text(cells.get((p, robot), [])) for p in peers) + " |")
    statuses = Counter(r["status"] for r in doc["rows"])
    disagreeing = sorted({(r["peer"], r["robot"]) for r in doc["rows"] if r["status"] == "failed"})
    ours = [r for r in doc["rows"] if r["peer"] == "phasescrew" and r["status"] in ("passed", "failed")]
    worst_ours = max(float(r["max_rel_error"]) for r in ours) if ours else None
    summary = (f"{len(peers)} implementations × {len(s['robots'])} robots, {s['samples']} states per robot "
               f"(seed {s['seed']}), tolerance {s['tolerance']:g}, against Pinocchio "
               f"{doc['versions'].get('pinocchio', '?')}: {len(doc['rows'])} quantity cells, "
               f"{statuses['passed']} agree, {statuses['failed']} disagree, {statuses['error']} in error, "
               f"{statuses['skipped']} skipped; {len(disagreeing)} (implementation, robot) pairs disagree. "
               f"phasescrew's own worst error over every robot and quantity: {_fmt(worst_ours)}.")
    sentences = []
    seen = set()
    for r in doc["rows"]:
        # what every renderer shows (the first entry that explains; a derivative's list opens with its localization)
        top = shown(r.get("diagnosis")) if r["status"] == "failed" else None
        if top is not None and top.explains:
            key = (r["peer"], top.hypothesis)
            if key not in seen:
                seen.add(key)
                sentences.append(f"- **{r['peer']}** on `{r['robot']}`, `{r['quantity']}` "
                                 f"(`{top.hypothesis}`): {top.evidence}")
    legend = ", ".join(f"{v} {k}" for k, v in SHORT.items())
    return {"conformance_matrix.md": "\n".join(lines) + "\n\n" + f"Quantities: {legend}.\n",
            "conformance_summary.md": summary + "\n",
            "conformance_diagnoses.md": "\n".join(sentences) + "\n"}


def paper_fragments(doc: dict) -> dict[str, str]:
    rows = doc["equations"]
    verdicts = Counter(r["verdict"] for r in rows)
    by_eq: dict = {}
    for r in rows:
        by_eq.setdefault((r["eq"], r["variant"]), Counter())[r["verdict"]] += 1
    table = ["| eq | form | holds | fails | undefined |", "|---|---|---:|---:|---:|"]
    for (eq, variant), c in by_eq.items():
        if variant == "as printed" and c["fails"]:
            table.append(f"| {eq} | {variant} | {c['holds']} | {c['fails']} | {c['undefined']} |")
    summary = (f"{len(rows)} rows (equation × form × robot; seed {doc['seed']}, {doc['samples']} states per robot, "
               f"tolerance {doc['tolerance']:g}): {verdicts['holds']} hold, {verdicts['fails']} fail, "
               f"{verdicts['undefined']} undefined.")
    return {"paper_summary.md": summary + "\n",
            "paper_failing_as_printed.md": "\n".join(table) + "\n"}


def bench_fragments(doc: dict) -> dict[str, str]:
    table = ["| robot (dof) | batch | quantity | against | threads | ours µs | Pinocchio µs | ratio |",
             "|---|---:|---|---|---:|---:|---:|---:|"]
    for r in doc["rows"]:
        if r["backend"] == "compiled" and not r.get("per_state_loop"):
            table.append(f"| {r['robot']} ({r['dof']}) | {r['batch']} | {r['quantity']} | {r['peer']} | "
                         f"{r['threads']} | {r['ours_best_us']:.3f} | {r['peer_best_us']:.3f} | "
                         f"{r['ratio_best']:.2f} |")
    machine = doc.get("machine", {})
    head = (f"Machine: {machine.get('cpu', '?')}, {machine.get('cores', '?')} cores; µs per state, best of the "
            f"runs; ratio = ours / Pinocchio (< 1: ours faster).") if isinstance(machine, dict) else ""
    deriv = ["| robot (dof) | quantity | outputs | ours µs | Pinocchio µs | ratio | ratio (medians) |",
             "|---|---|---|---:|---:|---:|---:|"]
    for r in doc["rows"]:
        if r["backend"] == "compiled" and r["threads"] == 1 and r["quantity"] in (
                "inverse_dynamics_derivatives", "forward_dynamics_derivatives"):
            deriv.append(f"| {r['robot']} ({r['dof']}) | {r['quantity']} vs {r['peer']} | "
                         f"{'out= reused' if r['out_reused'] else 'fresh'} | {r['ours_best_us']:.2f} | "
                         f"{r['peer_best_us']:.2f} | {r['ratio_best']:.2f} | {r['ratio_median']:.2f} |")
    growth = [g for g in doc.get("growth", []) if g["backend"] == "compiled" and g["quantity"] in (
        "inverse_dynamics_derivatives", "forward_dynamics_derivatives")]
    tail = "".join(f"\nGrowth in dof, {g['quantity']}: dof^{g['ours']:.2f} (Pinocchio's dof^{g['peer_exponent']:.2f})."
                   for g in growth)
    return {"bench_compiled.md": head + "\n\n" + "\n".join(table) + "\n",
            "bench_derivatives.md": "\n".join(deriv) + "\n" + tail + "\n",
            "bench_startup.md": _startup(doc)}


def _startup(doc: dict) -> str:
    """The compile, first-call and ``--jobs`` figures of ``bench.json``, as a list."""
    lat, out = doc.get("latency") or {}, []
    if lat:
        out.append(f"- Cold compile of every kernel: {lat['cold_compile_all_kernels_s']:.0f} s in one process, "
                   f"{lat.get('cold_compile_all_kernels_parallel_s', float('nan')):.0f} s in "
                   f"{lat.get('compile_jobs', '?')} worker processes; loading them all from the cache "
                   f"{lat['warm_load_all_kernels_s']:.2f} s; the compile line on stderr "
                   f"{lat.get('compile_message_s', float('nan')):.2f} s after the process started.")
        if "ratio_auto_to_numpy_pinocchio" in lat:
            lo, hi = lat["ratio_auto_to_numpy_pinocchio_range"]
            out.append(f"- First call in a fresh process (`import phasescrew`, `load_robot({lat['warm_robot']!r})`, "
                       f"`inverse_dynamics`) under `auto`, served by the numpy engine: "
                       f"{lat['ratio_auto_to_numpy_pinocchio']:.2f} × `import numpy, pinocchio` (trials "
                       f"{lo:.2f}–{hi:.2f}; numba imported: {'yes' if lat['auto_imported_numba'] else 'no'}); with "
                       f"the compiled backend forced and its kernel in the cache: "
                       f"{lat['ratio_warm_to_numpy_pinocchio']:.2f} ×.")
    for r in doc.get("validate_cold") or []:
        out.append(f"- A plain `phasescrew validate` on an empty kernel cache, `PHASESCREW_BACKEND={r['backend']}`: "
                   f"{r['seconds']:.0f} s, {len(r['kernels_compiled'])} kernels compiled.")
    jobs = doc.get("jobs")
    if jobs:
        runs = ", ".join(f"`--jobs {r['jobs']}` {r['states_per_s']:.0f} states/s ({r['speedup']:.2f} ×; the "
                         f"comparison alone {r.get('comparison_states_per_s', float('nan')):.0f} states/s, "
                         f"{r.get('comparison_speedup', float('nan')):.2f} ×)" for r in jobs["runs"])
        load = jobs.get("load_average") or [None]
        first = load[0]
        out.append(f"- `validate {jobs['robot']} --samples {jobs['samples']}`: {runs}"
                   + (f" (load average {first[0]:.1f} at the start)" if first else "") + ".")
    return "\n".join(out) + "\n"


def upstream_fragments(index: dict) -> dict[str, str]:
    """The committed upstream reproducers (``reports/upstream/index.json``): one row per finding."""
    rows = ["| peer | finding | diagnosis shown | moving joints (from) | bytes | reduction | expected value | cells |",
            "|---|---|---|---|---:|---|---|---|"]
    for e in index["findings"]:
        link = f'<a href="reports/upstream/{e["path"]}/REPORT.md">{e["finding"]}</a>'
        cells = ", ".join(f"`{c['robot']}`" for c in e["cells"])
        rows.append(f"| {e['peer']} {e['peer_version']} | {link} | {e['hypothesis']} ({e['quantity']}) | "
                    f"{e['moving_joints']} ({e['original']['moving_joints']}) | {e['bytes']} | "
                    f"{e['reduction_seconds']:.0f} s, {e['checks']} checks | "
                    f"{'by hand and Pinocchio' if e['expected'] == 'formula' else 'Pinocchio'} | {cells} |")
    missed = [f"- {f['peer']} on `{f['robot']}` ({f['hypothesis']}): not reduced: {f['reason']}"
              for f in index.get("not_reduced", [])]
    return {"upstream_findings.md": "\n".join(rows) + "\n" + ("\n" + "\n".join(missed) + "\n" if missed else "")}


def fragments(root: Path = ROOT) -> dict[str, str]:
    """``{file name: MyST text}`` of every generated fragment, from the reports under ``root / "reports"``."""
    reports = root / "reports"

    def load(rel: str) -> dict:
        return json.loads((reports / rel).read_text(encoding="utf-8"))
    out: dict[str, str] = {}
    out.update(conformance_fragments(load("conformance/conformance.json")))
    out.update(paper_fragments(load("paper/paper.json")))
    out.update(bench_fragments(load("bench/bench.json")))
    out.update(upstream_fragments(load("upstream/index.json")))
    return out


def _generate(app) -> None:
    OUT.mkdir(exist_ok=True)
    for name, text in fragments().items():
        path = OUT / name
        if not path.is_file() or path.read_text(encoding="utf-8") != text:    # unchanged: no rebuild
            path.write_text(text, encoding="utf-8")
    extra = OUT / "extra" / "reports"
    if extra.exists():
        shutil.rmtree(extra)
    shutil.copytree(ROOT / "reports", extra, ignore=shutil.ignore_patterns("*.json"))


def setup(app):
    app.connect("builder-inited", _generate)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
