"""``bench.md``: the benchmark's tables, from the ``bench.json`` document (:func:`render_markdown`)."""

from __future__ import annotations

__all__ = ["render_markdown"]

_DERIVATIVES = ("inverse_dynamics_derivatives", "forward_dynamics_derivatives", "gravity_torque_derivative")


def _f(x, nd=2) -> str:
    return "-" if x is None else f"{x:.{nd}f}"


def _load(x) -> str:
    return "?" if not x else " / ".join(f"{v:.2f}" for v in x)


def _pairs_table(rows) -> list[str]:
    lines = ["| robot (dof) | batch | backend | quantity | vs | threads | ours µs | Pinocchio µs | ratio | ratio (medians) |",
             "|---|---:|---|---|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        name = r["quantity"] + (" (out= reused)" if r["out_reused"] else "")
        peer = r["peer"] + (" per state" if r["per_state_loop"] else f", {r['peer_threads']} thr.")
        lines.append(f"| {r['robot']} ({r['dof']}) | {r['batch']} | {r['backend']} | {name} | {peer} | {r['threads']} | "
                     f"{_f(r['ours_best_us'], 3)} | {_f(r['peer_best_us'], 3)} | {_f(r['ratio_best'])} | "
                     f"{_f(r['ratio_median'])} |")
    return lines


def render_markdown(result: dict) -> str:
    """The bench's Markdown: the header, then each section the result holds, in order."""
    lines: list[str] = []
    for section in (_header, _backend_tables, _growth, _memory, _latency, _validate_cold, _jobs, _notes):
        lines += section(result)
    return "\n".join(lines)


def _header(result: dict) -> list[str]:
    """The title, the method and the machine."""
    m = result["machine"]
    s = result["settings"]
    lines = ["# phasescrew bench", "",
             f"phasescrew against Pinocchio {m['pinocchio']}, side by side in one process; best of {s['repeat']} "
             "alternating runs. µs per state; ratio = ours / Pinocchio (< 1: ours faster).", "",
             f"Machine: {m['cpu']}, {m['cores']} cores, Python {m['python']}, numpy {m['numpy']}, numba {m['numba']}; "
             f"load average (1, 5, 15 min) at start {_load(result.get('load_average_start'))}, at end "
             f"{_load(result.get('load_average_end'))}.", ""]
    return lines


def _backend_tables(result: dict) -> list[str]:
    """Per backend: ours against Pinocchio's batched calls, per state, and the derivatives."""
    lines: list[str] = []
    rows = result["rows"]
    for backend in result["settings"]["backends"]:
        sel = [r for r in rows if r["backend"] == backend]
        if not sel:
            continue
        lines += [f"## {backend} backend: against Pinocchio's batched C++", ""]
        lines += _pairs_table([r for r in sel if not r["per_state_loop"]]) + [""]
        deriv = [r for r in sel if r["quantity"] in _DERIVATIVES]
        lines += [f"## {backend} backend: against Pinocchio per state", ""]
        lines += _pairs_table([r for r in sel if r["per_state_loop"] and r not in deriv]) + [""]
        if deriv:
            lines += [f"## {backend} backend: derivatives, against Pinocchio's derivative algorithms per state", ""]
            lines += _pairs_table(deriv) + [""]
    return lines


def _growth(result: dict) -> list[str]:
    """The exponents of the time's growth in dof."""
    lines: list[str] = []
    if result.get("growth"):
        lines += ["## Growth in dof (1 thread, fresh outputs)", "",
                  "Exponent k of t ∝ dof^k, least squares in log-log over the robots.", "",
                  "| backend | quantity | vs | robots | ours | Pinocchio | target |", "|---|---|---|---:|---:|---:|---:|"]
        for g in result["growth"]:
            target = "-" if g["target"] is None else f"≤ {g['target']:g}"
            lines.append(f"| {g['backend']} | {g['quantity']} | {g['peer']} | {g['robots']} | {_f(g['ours'])} | "
                         f"{_f(g['peer_exponent'])} | {target} |")
        lines.append("")
    return lines


def _memory(result: dict) -> list[str]:
    """The peak memory of fresh processes."""
    lines: list[str] = []
    if result.get("memory"):
        lines += ["## Peak memory (fresh process per call; peak resident size VmHWM, MiB)", "",
                  "| robot | states | backend | quantity | peak | before the call | inputs | output | within 1 GiB |",
                  "|---|---:|---|---|---:|---:|---:|---:|---|"]
        for r in result["memory"]:
            if "error" in r:
                lines.append(f"| {r['robot']} | {r['batch']} | {r['backend']} | {r['quantity']} | error: {r['error']} "
                             "| | | | |")
                continue
            lines.append(f"| {r['robot']} | {r['batch']} | {r['backend']} | {r['quantity']} | {r['peak_rss_MiB']:.0f} | "
                         f"{r['rss_before_MiB']:.0f} | {r['inputs_MiB']:.0f} | {r['output_MiB']:.0f} | "
                         f"{'yes' if r['within_1GiB'] else 'NO'} |")
        lines.append("")
    return lines


def _latency(result: dict) -> list[str]:
    """The compile and start-up latencies."""
    lines: list[str] = []
    lat = result.get("latency")
    if lat:
        lines += ["## Compile and start-up latency (fresh processes)", "",
                  f"- Cold compile of every kernel (empty kernel cache): {lat['cold_compile_all_kernels_s']:.1f} s "
                  f"in one process, {lat.get('cold_compile_all_kernels_parallel_s', float('nan')):.1f} s in "
                  f"{lat.get('compile_jobs', '?')} worker processes side by side; loading them all from the cache: "
                  f"{lat['warm_load_all_kernels_s']:.2f} s.",
                  f"- A first call that compiles: the line announcing it on stderr "
                  f"{lat.get('compile_message_s', float('nan')):.2f} s after the process started."]
        if "auto_import_and_first_call_s" in lat:
            lo, hi = lat["ratio_auto_to_numpy_pinocchio_range"]
            lines.append(
                f"- First call in a fresh process, `import phasescrew` + `load_robot({lat['warm_robot']!r})` + "
                f"`inverse_dynamics` under `backend=\"auto\"` (the numpy engine; numba imported: "
                f"{'yes' if lat['auto_imported_numba'] else 'no'}): {lat['auto_import_and_first_call_s']:.3f} s; "
                f"`import numpy, pinocchio`: {lat['import_numpy_pinocchio_s']:.3f} s; ratio "
                f"{lat['ratio_auto_to_numpy_pinocchio']:.2f} (medians of {lat['trials']}; per trial "
                f"{lat['ratio_auto_to_numpy_pinocchio_per_trial']:.2f}, range {lo:.2f}-{hi:.2f}"
                + ("; every module byte-compiled beforehand, as an installation leaves it" if lat.get("bytecode_cached")
                   else "") + ").")
        lines.append(
            f"- The same first call with the compiled backend forced, its kernel in the cache: "
            f"{lat['warm_import_and_first_call_s']:.3f} s; ratio {lat['ratio_warm_to_numpy_pinocchio']:.2f}"
            + (f" (per trial {lat['ratio_warm_to_numpy_pinocchio_per_trial']:.2f})"
               if "ratio_warm_to_numpy_pinocchio_per_trial" in lat else "") + ".")
        lines.append(
            f"- Of that, `import numba` alone: {lat['import_numba_s']:.3f} s; "
            + (f"`import numpy, phasescrew` alone: {lat['import_numpy_phasescrew_s']:.3f} s; "
               if "import_numpy_phasescrew_s" in lat else "") + "scipy installed: "
            + (f"yes (numba imports scipy.linalg on its first dispatch unless phasescrew defers it); the same "
               f"compiled first call with scipy hidden takes {lat['warm_without_scipy_s']:.3f} s."
               if lat["scipy_installed"] else "no."))
        lines.append("")
    return lines


def _validate_cold(result: dict) -> list[str]:
    """A plain validate on an empty kernel cache."""
    lines: list[str] = []
    if result.get("validate_cold"):
        lines += ["## A plain `phasescrew validate` on an empty kernel cache (fresh process)", "",
                  "| backend setting | states per robot | seconds | kernels compiled | compile line after | exit |",
                  "|---|---:|---:|---:|---:|---:|"]
        for r in result["validate_cold"]:
            line_s = "-" if r["compile_line_s"] is None else f"{r['compile_line_s']:.2f} s"
            lines.append(f"| {r['backend']} | {r['samples']} | {r['seconds']:.1f} | {len(r['kernels_compiled'])} | "
                         f"{line_s} | {r['exit_code']} |")
        lines.append("")
    return lines


def _jobs(result: dict) -> list[str]:
    """validate --jobs J."""
    lines: list[str] = []
    if result.get("jobs"):
        j = result["jobs"]
        lines += [f"## `phasescrew validate {j['robot']} --samples {j['samples']} --jobs J` (fresh processes, "
                  f"in turn, {j['trials']} each)", "",
                  f"Load average (1, 5, 15 min) before {_load(j['load_average'][0])}, after "
                  f"{_load(j['load_average'][1])}.", "",
                  "| jobs | command: seconds (each run) | states / s | speed-up | comparison alone: seconds | "
                  "states / s | speed-up |", "|---:|---|---:|---:|---|---:|---:|"]
        for r in j["runs"]:
            alone = ", ".join(f"{x:.1f}" for x in r.get("comparison_seconds", []))
            lines.append(f"| {r['jobs']} | {', '.join(f'{x:.1f}' for x in r['seconds'])} | {r['states_per_s']:.0f} | "
                         f"{r['speedup']:.2f} | {alone} | {r.get('comparison_states_per_s', float('nan')):.0f} | "
                         f"{r.get('comparison_speedup', float('nan')):.2f} |")
        lines.append("")
    return lines


def _notes(result: dict) -> list[str]:
    """The notes."""
    lines: list[str] = []
    if result.get("notes"):
        lines += ["## Notes", ""] + [f"- {n}" for n in result["notes"]] + [""]
    return lines
