"""Assemble the paper's verdict: ``paper.json`` (schema ``phasescrew.paper/1``) and ``paper.md``.

Three parts, each run independently so that one failing part never hides
the others (its failure is reported, never faked):

* equations -- :func:`phasescrew.paper.verdict.run_equations` (eqs. 20-71, A1-A15);
* controllers -- ``phasescrew.controllers.run_controllers(out_dir, seed=, quick=)``
  (Theorems 1-2, PD, PID; Figures 2, 4, 5; the claims);
* bound -- ``phasescrew.bound.run_bound(out_dir, seed=, quick=)`` (error against
  Pinocchio versus n, the fit ``c n^k eps``).

Every file goes through :mod:`phasescrew._io` (atomic writes).
"""

from __future__ import annotations

import importlib
import json
import platform
import time
import traceback
from pathlib import Path

import numpy as np

from .. import schemas
from .._io import jsonable, report_json, write_set
from .._text import sci
from .._version import __version__
from ..reference.pinocchio import pinocchio_version
from .verdict import TOLERANCE, run_equations

__all__ = ["SCHEMA", "build_report", "write_report", "render_markdown", "DEFAULT_SAMPLES"]

SCHEMA = schemas.PAPER
DEFAULT_SAMPLES = 200


def _versions() -> dict:
    return {"phasescrew": __version__, "pinocchio": pinocchio_version(), "numpy": np.__version__,
            "python": platform.python_version()}


def _run_part(module: str, func: str, out_dir: Path, seed: int, quick: bool,
              **extra) -> tuple[dict | None, str | None, float]:
    """Import ``phasescrew.paper.<module>`` lazily and call ``func``; ``(result, error, seconds)``."""
    t0 = time.perf_counter()
    try:
        mod = importlib.import_module(f"phasescrew.paper.{module}")
        result = getattr(mod, func)(out_dir, seed=seed, quick=quick, **extra)
        if not isinstance(result, dict):
            raise TypeError(f"{module}.{func} returned {type(result).__name__}, not a dict")
        return result, None, time.perf_counter() - t0
    except KeyboardInterrupt:
        raise
    except Exception as exc:  # noqa: BLE001 - reported in the verdict, never hidden
        last = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        where = f" ({Path(last.filename).name}:{last.lineno})" if last else ""
        return None, f"{type(exc).__name__}: {exc}{where}", time.perf_counter() - t0


def build_report(out_dir, *, samples: int = DEFAULT_SAMPLES, seed: int = 0, quick: bool = False,
                 parts=("equations", "controllers", "bound"), progress=None) -> dict:
    """Run the parts and return the ``paper.json`` dictionary (figures are written into ``out_dir``).

    ``progress(text)``, when given, is told each part as it starts (``"equations"``, ``"controllers"``,
    ``"bound"``) and each controller simulation as it ends (``"controllers: <task>"``).
    """
    say = progress if progress is not None else (lambda text: None)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    report: dict = {"schema": SCHEMA, "seed": seed, "samples": samples, "quick": quick, "tolerance": TOLERANCE,
                    "versions": _versions(), "equations": [], "robots": [], "not_evaluated": {},
                    "controllers": [], "claims": [], "figures": [], "bounds": [], "fit": {},
                    "errors": {}, "seconds": {}}
    if "equations" in parts:
        say("equations")
        t0 = time.perf_counter()
        eq = run_equations(seed=seed, samples=samples)
        report["equations"] = eq["equations"]
        report["robots"] = eq["robots"]
        report["not_evaluated"] = eq["not_evaluated"]
        report["gains"] = eq["gains"]
        report["seconds"]["equations"] = time.perf_counter() - t0
    for part, module, func in (("controllers", "controllers", "run_controllers"), ("bound", "bound", "run_bound")):
        if part not in parts:
            report["errors"][part] = "not run (excluded by the caller)"
            continue
        say(part)
        extra = {"progress": say} if part == "controllers" and progress is not None else {}
        result, error, secs = _run_part(module, func, out_dir, seed, quick, **extra)
        report["seconds"][part] = secs
        if error is not None or result is None:      # (result is None only with an error)
            report["errors"][part] = error
            continue
        if part == "controllers":
            report["controllers"] = list(result.get("controllers", []))
            report["claims"] = list(result.get("claims", []))
            if "setup" in result:
                report["controllers_setup"] = result["setup"]
        else:
            report["bounds"] = list(result.get("bounds", []))
            report["fit"] = dict(result.get("fit", {}))
            for key in ("bound", "statement", "setup"):
                if key in result:
                    report[f"bound_{key}"] = result[key]
        for name in result.get("figures", []):
            if name not in report["figures"]:
                report["figures"].append(str(name))
    return jsonable(report)


# --------------------------------------------------------------------------- markdown

def _cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _eq_key(eq: str):
    head = eq.split("-")[0].split("/")[0]
    if head.startswith("A"):
        return (1, int(head[1:]), eq)
    return (0, int(head), eq)


def _groups(rows):
    """Rows grouped by (eq, form), in equation order, keeping the check order within an equation."""
    order: dict = {}
    for r in rows:
        order.setdefault((r["eq"], r.get("variant", r["form"])), []).append(r)
    keys = sorted(order, key=lambda k: _eq_key(k[0]))
    return [(k, order[k]) for k in keys]


def _equation_summary(rows) -> list[str]:
    out = ["| eq | form | verdict (robots) | worst error | note |", "|---|---|---|---|---|"]
    for (eq, form), rs in _groups(rows):
        parts = []
        for verdict in ("holds", "fails", "undefined"):
            names = [r["robot"] for r in rs if r["verdict"] == verdict]
            if names:
                parts.append(f"**{verdict}** ({', '.join(names)})" if len(names) < len(rs)
                             else f"**{verdict}** (all {len(rs)})")
        errs = [r["max_rel_error"] for r in rs if isinstance(r["max_rel_error"], (int, float))]
        worst = max(errs) if errs else None
        note = rs[0]["note"]
        und = [r for r in rs if r["verdict"] == "undefined"]
        if und:
            note = und[0]["note"]
        out.append(f"| {eq} | {_cell(form)} | {'; '.join(parts)} | {sci(worst, 1, missing='—')} | {_cell(note)} |")
    return out


def _equation_table(rows) -> list[str]:
    out = ["| eq | form | robot | verdict | worst error | note |", "|---|---|---|---|---|---|"]
    for (eq, form), rs in _groups(rows):
        for k, r in enumerate(rs):
            note = r["note"] if (k == 0 or r["verdict"] == "undefined") else "〃"
            out.append(f"| {eq} | {_cell(form)} | {r['robot']} | {r['verdict']} | {sci(r['max_rel_error'], 1, missing='—')} "
                       f"| {_cell(note)} |")
    return out


def _vec(x, digits=4) -> str:
    if isinstance(x, list):
        return "(" + ", ".join(_vec(v, digits) for v in x) + ")"
    return f"{x:.{digits}g}" if isinstance(x, float) else str(x)


def _counterexamples(rows) -> list[str]:
    out = []
    for (eq, form), rs in _groups(rows):
        fails = [r for r in rs if r["verdict"] == "fails"]
        if not fails:
            continue
        r = min(fails, key=lambda r: len(r["counterexample"]["q"]))   # the smallest robot
        ce = r["counterexample"]
        out.append(f"- **eq. {eq}**, {form}, on `{r['robot']}`: q = {_vec(ce['q'])}, thetadot = {_vec(ce['v'])}, "
                   f"p = {_vec(ce['p'])}, tau = {_vec(ce['tau'])}, theta_d = {_vec(ce['theta_d'])}, "
                   f"p_d = {_vec(ce['p_d'])}; printed form gives {_vec(ce['value'])}, the reference "
                   f"{_vec(ce['reference'])} (relative error {ce['rel_error']:.2g}).")
    return out


def _table(rows, columns) -> list[str]:
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c)
            cells.append(sci(v, 1, missing="—") if isinstance(v, float) and c not in ("dt",) else _cell("—" if v is None else v))
        out.append("| " + " | ".join(cells) + " |")
    return out


def _describe(title: str, value) -> list[str]:
    """A string as a paragraph, a dict as a bullet list (one level of nesting as JSON)."""
    if isinstance(value, str):
        return [f"{title}: {_cell(value)}", ""]
    if isinstance(value, dict):
        out = [f"{title}:", ""]
        for k, v in value.items():
            out.append(f"- {k}: {_cell(v if isinstance(v, str) else json.dumps(jsonable(v)))}")
        return out + [""]
    return [f"{title}: `{json.dumps(jsonable(value))}`", ""]


def render_markdown(report: dict) -> str:
    """``paper.md``: the readable verdict (equations, controllers, claims, figures, bound), section by section."""
    errors = report.get("errors", {})
    L = _md_header(report) + _md_equations(report) + _md_controllers(report, errors) + _md_figures(report)
    L += _md_bound(report, errors)
    if errors:
        L += ["", "## Parts that did not run", ""] + [f"- {k}: {_cell(v)}" for k, v in errors.items()]
    secs = report.get("seconds", {})
    if secs:
        L += ["", "Run time: " + ", ".join(f"{k} {v:.1f} s" for k, v in secs.items()) + "."]
    return "\n".join(L) + "\n"


def _md_header(report: dict) -> list[str]:
    """The title, how to read the verdict, and the robots."""
    tol = report.get("tolerance", TOLERANCE)
    L = [
        "# The paper's verdict",
        "",
        "*Phase-Space Modeling and Control of Robots in the Screw Theory Framework Using Geometric Algebra* "
        "(equation numbers are the paper's), checked by `phasescrew paper` "
        f"(seed {report.get('seed')}, {report.get('samples')} random states per robot"
        f"{', quick mode' if report.get('quick') else ''}; "
        + ", ".join(f"{k} {v}" for k, v in report.get("versions", {}).items()) + ").",
        "",
        "## How to read this",
        "",
        "Each printed equation is evaluated literally (`phasescrew.literal`: GA screws, generic matrix "
        "exponentials, the printed sums and inverses) on random states and compared with Pinocchio, or with "
        "the engine where Pinocchio has no counterpart. *Worst error* is the largest, over the states, of "
        "max_k |printed_k - reference_k| / D with D the largest |reference| over all states (at least the "
        "quantity's natural scale, max|M| for torques, momenta and energies): relative to the reference's "
        f"scale, not per component. **holds**: worst error <= {tol:g}; **fails**: larger (the worst state is "
        "a counterexample, stored in `paper.json` and re-run by the tests); **undefined**: the printed form "
        "cannot be evaluated (reason given). Where the print is ambiguous each reasonable reading is a "
        "separate form; *corrected* is the smallest change that makes the equation hold, stated in the note. "
        "States: joint angles uniform in [-pi, pi], rates, accelerations and torques standard normal, "
        "momenta p = M(q) thetadot, targets theta_d uniform, p_d and pdot_d standard normal; gains of "
        "Tables 2 and 4.",
        "",
        "Robots:",
        "",
        "| robot | dof | serial | joint types | point masses (singular N_i) | source |",
        "|---|---|---|---|---|---|",
    ]
    for r in report.get("robots", []):
        L.append(f"| {r['name']} | {r['dof']} | {'yes' if r['serial'] else 'no (tree)'} | "
                 f"{', '.join(r['joint_types'])} | {'yes' if r['point_masses'] else 'no'} | "
                 f"{_cell(Path(r['source']).name if '/' in r['source'] else r['source'])} |")
    return L


def _md_equations(report: dict) -> list[str]:
    """1. The equations: the summary by form, the counterexamples, the equations without a row, every row."""
    rows = report.get("equations", [])
    counts = {v: sum(r["verdict"] == v for r in rows) for v in ("holds", "fails", "undefined")}
    L = ["", f"## 1. Equations ({len(rows)} rows: {counts['holds']} holds, {counts['fails']} fails, "
         f"{counts['undefined']} undefined)", ""]
    if not rows:
        L.append("The equations part was not run.")
        return L
    L += ["### Summary by equation and form", ""] + _equation_summary(rows)
    L += ["", "### Counterexamples (one per failing form, on the smallest robot where it fails)", ""]
    L += _counterexamples(rows)
    ne = report.get("not_evaluated", {})
    if ne:
        L += ["", "### Numbered equations without a verdict row", ""]
        L += [f"- eq. {k}: {v}" for k, v in ne.items()]
    return L + ["", "### Every row", ""] + _equation_table(rows)


def _md_controllers(report: dict, errors: dict) -> list[str]:
    """2. The controllers: the set-up, the table and the claims."""
    L = ["", "## 2. Controllers", ""]
    if "controllers" in errors:
        L.append(f"**The controllers part did not produce results**: {errors['controllers']}. "
                 "No controller numbers are shown.")
        return L
    if report.get("controllers_setup"):
        L += _describe("Set-up", report["controllers_setup"])
    cols = ["robot", "controller", "integrator", "dt", "settling_time_s", "overshoot", "steady_state_error",
            "peak_torque", "verdict"]
    extra = sorted({k for r in report.get("controllers", []) for k in r} - set(cols))
    ctl = report.get("controllers", [])
    L += _table(ctl, cols + [c for c in extra if all(not isinstance(r.get(c), (list, dict)) for r in ctl)])
    L += ["", "### Claims", ""]
    claims = report.get("claims", [])
    if not claims:
        L.append("No claims were returned.")
    for c in claims:
        ev = c.get("evidence")
        ev = ev if isinstance(ev, str) else json.dumps(jsonable(ev))
        L.append(f"- **{c.get('verdict')}** — {_cell(c.get('claim'))} ({c.get('robot')}): {_cell(ev)}")
    return L


def _md_figures(report: dict) -> list[str]:
    """3. The figures."""
    L = ["", "## 3. Figures", ""]
    figs = report.get("figures", [])
    if not figs:
        L.append("No figures were written.")
    for f in figs:
        L.append(f"![{f}]({f})")
        L.append("")
    return L


def _md_bound(report: dict, errors: dict) -> list[str]:
    """4. The numerical bound: the fit, its statements, the errors by size."""
    L = ["## 4. Numerical bound", ""]
    if "bound" in errors:
        L.append(f"**The bound part did not produce results**: {errors['bound']}. No bound is shown.")
        return L
    fit = report.get("fit", {})
    if fit:
        L += ["Fitted worst relative error against Pinocchio, error <= c · n^k · eps "
              "(eps = 2.2e-16):", "", "| quantity | c | k | statement |", "|---|---|---|---|"]
        for q, f in fit.items():
            c, k = f.get("c"), f.get("k")
            num = (f"{c:.3g} | {k:.3g}" if isinstance(c, (int, float)) and isinstance(k, (int, float))
                   else f"{c} | {k}")
            L.append(f"| {q} | {num} | {_cell(f.get('statement', ''))} |")
        L.append("")
    for key in ("bound_statement", "bound_bound", "bound_setup"):
        if report.get(key):
            L += _describe(key.split("_", 1)[1].capitalize(), report[key])
    bounds = report.get("bounds", [])
    if bounds:
        qs = sorted({b["quantity"] for b in bounds})
        ns = sorted({b["n"] for b in bounds})
        by = {(b["n"], b["quantity"]): b["max_rel_error"] for b in bounds}
        L += ["| n | " + " | ".join(qs) + " |", "|---|" + "---|" * len(qs)]
        for n in ns:
            L.append(f"| {n} | " + " | ".join(sci(by.get((n, q)), 1, missing="—") for q in qs) + " |")
    return L


def write_report(out_dir, **kwargs) -> dict:
    """:func:`build_report`, then write ``paper.json`` and ``paper.md`` into ``out_dir`` (as one set)."""
    out_dir = Path(out_dir)
    report = build_report(out_dir, **kwargs)
    write_set({out_dir / "paper.json": report_json(report, allow_nan=False),
               out_dir / "paper.md": render_markdown(report)})
    return report
