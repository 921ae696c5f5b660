"""``phasescrew validate``: check an implementation against Pinocchio and write reports.

``phasescrew validate [ROBOT ...] [--samples N] [--seed S] [--tolerance T] [--out DIR]
[--strict] [--floating-base] [--mimic] [--jobs J] [--implementation MODULE[:ATTR]] [--isolate] [--timeout SECONDS]
[--dask ADDRESS] [--dask-timeout SECONDS] [--derivative-samples N]``

ROBOT is a robot name (``phasescrew robots``) or a URDF path; none means
:data:`phasescrew.harness.DEFAULT_ROBOTS`. Writes ``<robot>.json``, ``.md``,
``.html`` per robot (``/`` in a name becomes ``__``) and ``index.json``,
``index.md``, ``index.html`` into DIR, all of them as one all-or-nothing set
once every robot is done (a failure leaves the previous set as it was); the
previous set's robot reports that this run does not replace are removed, so
DIR holds one consistent set. One run at a time per DIR: a second run on a
DIR being written exits 2 at once (a ``flock`` on DIR). Prints a
summary table. Exit 0 when every checked quantity passes, 1 when one fails,
2 for bad input, 130 on Ctrl-C, 143 on SIGTERM (no partial file either way).
``--implementation`` imports and runs the named code. ``--jobs`` and
``--dask`` give the same reports as one job (the parent writes every file;
with one robot, ``--jobs`` splits its states into chunks over the processes,
:mod:`phasescrew.harness.chunks`);
``--isolate`` runs each robot's implementation in a child process
(:mod:`phasescrew.harness.isolate`).
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from .ci import add_ci_arguments, write_validate_ci
from .options import (add_dask_timeout, add_model_arguments, finite_non_negative, non_negative_int, output_folder,
                      positive_float, positive_int)

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("robots", nargs="*", metavar="ROBOT",
                        help="robot names or URDF paths (default: the paper's arms and the fixed-base arms of "
                             "example-robot-data)")
    parser.add_argument("--samples", type=positive_int, default=1000, metavar="N",
                        help="random states per robot (default 1000)")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S", help="seed of the states (default 0)")
    parser.add_argument("--derivative-samples", type=positive_int, default=None, metavar="N",
                        help="states on which the derivative quantities are compared: the first N of the draw "
                             "(default 8, at most --samples; dM_dq is dof^3 numbers per state)")
    parser.add_argument("--tolerance", type=finite_non_negative, default=1e-9, metavar="T",
                        help="largest relative error that passes (default 1e-9)")
    parser.add_argument("--out", default="reports", metavar="DIR", help="report directory (default reports/)")
    parser.add_argument("--strict", action="store_true", help="treat the loader's warnings as errors")
    add_model_arguments(parser, "the implementation")
    parser.add_argument("--jobs", type=positive_int, default=1, metavar="J",
                        help="parallel processes (default 1): several robots are validated side by side; one "
                             "robot's states are split into chunks over them, Pinocchio and the implementation "
                             "alike (the same reports as --jobs 1)")
    parser.add_argument("--implementation", default=None, metavar="PEER|MODULE[:ATTR]",
                        help="the implementation to check: a peer's short name (rtb, drake, pybullet, ...) or a "
                             "module (default: phasescrew's engine). This IMPORTS AND RUNS "
                             "the named Python code with your rights (the current folder is searched first): "
                             "name only code you trust")
    parser.add_argument("--isolate", action="store_true",
                        help="run each robot's implementation in a child process: a crash (segfault, abort, "
                             "out of memory) or hang becomes the error of the quantity it happened in, and the "
                             "run goes on")
    parser.add_argument("--timeout", type=positive_float, default=None, metavar="SECONDS",
                        help="time limit of the implementation per robot (implies --isolate; default: none)")
    parser.add_argument("--dask", default=None, metavar="ADDRESS",
                        help="send the robots to this Dask distributed scheduler (tcp://host:port) instead of "
                             "local processes; phasescrew (and the implementation) must be installed on its workers")
    add_dask_timeout(parser)
    add_ci_arguments(parser)


def _job(chain, stem: str, settings: dict, implementation: str | None):
    """Validate one robot and render its three reports: ``(report, {"json": .., "md": .., "html": ..})``.

    Runs in a worker (``--jobs``, ``--dask``) or here; the caller writes the files, so that a worker never
    writes (nothing is written after the parent has gone).
    """
    from ..harness import load_implementation, report_texts, validate
    impl = load_implementation(implementation) if implementation is not None else None
    report = validate(chain, implementation=impl, **settings)
    return report, report_texts(report)


def _previous_set(out_dir) -> set:
    """The report files the index in ``out_dir`` lists (the previous run's set), as paths; empty if none."""
    import json
    try:
        index = json.loads((Path(out_dir) / "index.json").read_text())
        return {Path(out_dir) / name for robot in index.get("robots", []) for name in robot["files"].values()
                if isinstance(name, str) and "/" not in name and name != "index.json"}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return set()


def _load_all(specs, args):
    """``(chains, {spec: one-line error})``: every robot that loads, and why the others did not.

    A batch finishes: a robot that does not load is its own error (in the index, the table and the exit
    code, 2); only when no robot loads is the first error raised, before any work (exit 2, one line).
    """
    from ..errors import PhasescrewError
    from ..harness.validate import load_robot_spec
    chains, errors, first = [], {}, None
    for spec in specs:
        try:
            chains.append(load_robot_spec(spec, args.strict, args.floating_base, args.mimic))
        except (PhasescrewError, OSError) as exc:
            first = first or exc
            errors[spec] = " ".join(str(exc).split())
    if not chains and first is not None:
        raise first
    return chains, errors


def _write_report_set(out_dir, files: dict, reports, stems, load_errors=None) -> None:
    """Every robot's reports and the index as one all-or-nothing set (:func:`phasescrew._io.write_set`), then
    the previous set's robot reports this one does not replace removed: the folder holds one consistent set."""
    import json

    from .._io import write_set
    from ..harness import render as rp
    out = Path(out_dir)
    previous = _previous_set(out_dir)
    files = dict(files)
    index = rp.index_dict(reports, stems)
    md, page = rp.index_markdown(reports, stems), rp.index_html(reports, stems)
    if load_errors:                                          # the robots that did not load, in the index too
        index["load_errors"] = [{"robot": spec, "error": msg} for spec, msg in load_errors.items()]
        index["passed"] = False
        md += "\n## Robots that did not load\n\n" + "".join(f"- `{spec}`: {msg}\n" for spec, msg in load_errors.items())
        import html
        items = "".join(f"<li><code>{html.escape(spec)}</code>: {html.escape(msg)}</li>"
                        for spec, msg in load_errors.items())
        block = f"<h2>Robots that did not load</h2><ul>{items}</ul>"
        page = page.replace("</body>", block + "</body>") if "</body>" in page else page + block
    files[out / "index.json"] = json.dumps(index, indent=2, allow_nan=False) + "\n"
    files[out / "index.md"] = md
    files[out / "index.html"] = page
    write_set(files)
    for stale in sorted(previous - set(files)):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(stale)


def run(args, stdout, stderr) -> int:
    from .._io import folder_lock
    from .._workers import run_jobs
    from ..harness import DEFAULT_ROBOTS, load_implementation
    from ..harness import render as rp
    from ..harness.validate import report_stems
    from ._progress import Progress
    specs = list(args.robots) or list(DEFAULT_ROBOTS)
    output_folder(args.out)                                  # unwritable --out: exit 2 before any work
    if args.implementation is not None:
        load_implementation(args.implementation)            # bad module (or an empty name): exit 2 before any work
    chains, load_errors = _load_all(specs, args)        # every robot bad: exit 2 before any work
    specs = [spec for spec in specs if spec not in load_errors]
    stems = report_stems(specs)
    settings = {"samples": args.samples, "seed": args.seed, "tolerance": args.tolerance, "strict": args.strict,
                "isolate": bool(args.isolate or args.timeout), "timeout": args.timeout,
                "derivative_samples": args.derivative_samples}
    out_dir = str(args.out)
    reports: list = [None] * len(specs)
    if len(chains) == 1:                                     # one robot: its chunks of states over the jobs
        settings["jobs"] = args.jobs
    tasks = [(c, s, settings, args.implementation) for c, s in zip(chains, stems)]
    if args.jobs > 1 or args.isolate or args.timeout:
        import matplotlib.figure  # noqa: F401 - imported once here, inherited by forked children
    files: dict = {}
    with folder_lock(out_dir, "phasescrew validate"):
        with Progress(stderr, len(specs) if len(specs) > 1 else 0, "validate") as progress:
            def done(i, result):
                report, texts = result
                files.update({Path(out_dir) / f"{stems[i]}.{ext}": texts[ext] for ext in ("json", "md", "html")})
                reports[i] = report
                progress.advance(stems[i])
            run_jobs(_job, tasks, done, jobs=args.jobs, dask=args.dask, dask_timeout=args.dask_timeout,
                     describe=lambda i: f"robot {specs[i]!r} (--isolate reports such a crash as the error of the "
                                        "quantity it happened in)")
        _write_report_set(out_dir, files, reports, stems, load_errors)
    write_validate_ci(args, reports, stems)                 # --junit-xml, GITHUB_STEP_SUMMARY
    rows = rp.summary_table(reports, stems)                 # robots named as their files are
    rows += [(spec, "-", "ERROR", "-", "-", "-", "-", "did not load", message) for spec, message in load_errors.items()]
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    for r in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip(), file=stdout)
    for stem, r in zip(stems, reports):                     # what the reports say about the files, said here too
        for w in r.diagnostics["loader_warnings"]:
            print(f"{stem}: loader warning: {' '.join(str(w).split())}", file=stdout)
        for n in r.diagnostics["pinocchio_notes"]:
            print(f"{stem}: Pinocchio: {' '.join(str(n).split())}", file=stdout)
    n_fail = sum(not r.passed for r in reports)
    model = ", ".join((["floating base"] if args.floating_base else ["fixed base"]) +
                      (["mimic joints coupled"] if args.mimic else []))
    total = len(reports) + len(load_errors)
    print(f"{len(reports) - n_fail} of {total} robots pass (tolerance {args.tolerance:g}, "
          f"{args.samples} states, seed {args.seed}; validated: {model}); reports in {out_dir}/", file=stdout)
    for spec, message in load_errors.items():
        print(f"phasescrew: error: robot {spec!r} did not load: {message}", file=stderr)
    return 2 if load_errors else 0 if n_fail == 0 else 1
