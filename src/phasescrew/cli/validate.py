"""``phasescrew validate``: check an implementation against Pinocchio and write reports.

``phasescrew validate [ROBOT ...] [--samples N] [--seed S] [--tolerance T] [--out DIR]
[--strict] [--floating-base] [--mimic] [--jobs J] [--implementation MODULE[:ATTR]] [--isolate] [--timeout SECONDS]
[--dask ADDRESS] [--dask-timeout SECONDS] [--derivative-samples N]``

ROBOT is a robot name (``phasescrew robots``), a URDF path, a xacro path (expanded with xacro:
``--package-path DIR``, ``--xacro-arg NAME:=VALUE``) or a folder (every URDF and robot xacro file inside
it); none means :data:`phasescrew.compare.DEFAULT_ROBOTS`. A robot given by a path is named by its
``<robot name>``, with its folder where two robots of the run share a name (``iCub (iCubGenova03)``,
files ``iCub-iCubGenova03.*``). Writes ``<robot>.json``, ``.md``,
``.html`` per robot (``/`` in a name becomes ``__``; ``<robot>.urdf``, the expanded URDF, for a xacro
file) and ``index.json``,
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
:mod:`phasescrew.compare.chunks`);
``--isolate`` runs each robot's implementation in a child process
(:mod:`phasescrew.compare.isolate`).
"""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InvalidInputError
from .ci import add_ci_arguments, check_ci_outputs, write_validate_ci
from .options import (add_dask_timeout, add_frames_argument, add_model_arguments, default_output,
                      finite_non_negative, non_negative_int,
                      output_folder, positive_float, positive_int)

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    parser.add_argument("robots", nargs="*", metavar="ROBOT",
                        help="robot names, URDF or xacro paths, or folders of them (default: the paper's arms and "
                             "the fixed-base arms of example-robot-data)")
    parser.add_argument("--samples", type=positive_int, default=1000, metavar="N",
                        help="random states per robot (default 1000)")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S", help="seed of the states (default 0)")
    parser.add_argument("--derivative-samples", type=positive_int, default=None, metavar="N",
                        help="states on which the derivative quantities are compared: the first N of the draw "
                             "(default 8, or --samples if fewer; at most --samples; dM_dq is dof^3 numbers per "
                             "state)")
    parser.add_argument("--tolerance", type=finite_non_negative, default=1e-9, metavar="T",
                        help="largest relative error that passes (default 1e-9)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="report directory (default reports/, unless files git tracks are in it; with --hook, "
                             "a temporary folder)")
    parser.add_argument("--hook", action="store_true",
                        help="pre-commit's calling convention: ROBOT arguments are the files a commit changes; only "
                             ".urdf and robot .xacro files are validated, none is a pass (the phasescrew-validate "
                             "hook of .pre-commit-hooks.yaml)")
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
    add_frames_argument(parser)
    add_dask_timeout(parser)
    add_ci_arguments(parser)


def _job(chain, stem: str, settings, options, implementation: str | None):
    """Validate one robot with ``settings`` (a :class:`~phasescrew.compare.RunSettings`) and ``options`` (its
    :class:`~phasescrew.model.LoadOptions`) and render its three reports: ``(report, {"json": .., "md": ..,
    "html": ..})``.

    Runs in a worker (``--jobs``, ``--dask``) or here; the caller writes the files, so that a worker never
    writes (nothing is written after the parent has gone).
    """
    from ..compare.protocol import load_implementation
    from ..report.render import report_texts
    from ..compare.validate import validate
    impl = load_implementation(implementation) if implementation is not None else None
    report = validate(chain, impl, settings=settings, options=options)
    return report, report_texts(report)


def _previous_set(out_dir) -> set:
    """The report files the previous run's index in ``out_dir`` lists, as paths; empty if none.

    Only an index phasescrew wrote counts (its ``schema``), and of it only the names of a robot's report set
    (``<stem>.json``, ``.md``, ``.html``, with the stem the index gives): a foreign ``index.json`` never gets
    the files it lists removed.
    """
    import json

    from .._io import file_stem
    from ..report.render import INDEX_SCHEMA
    try:
        index = json.loads((Path(out_dir) / "index.json").read_text(encoding="utf-8"))
        if index.get("schema") != INDEX_SCHEMA:
            return set()
        out = set()
        for robot in index.get("robots", []):
            files = robot["files"]
            stem = str(files.get("json", ""))[:-len(".json")]
            names = {f"{stem}.{ext}" for ext in ("json", "md", "html")}
            if (stem and stem == file_stem(stem) and stem != "index"
                    and {files.get(ext) for ext in ("json", "md", "html")} == names):
                out |= {Path(out_dir) / name for name in names}
        return out
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return set()


def _load_all(specs, args, implementation=None):
    """``(chains, {spec: one-line error})``: every robot that loads and fits in memory, and why the others did not.

    A batch finishes: a robot that does not load, or whose validation would not fit in memory
    (:func:`phasescrew.compare.comparison.check_fits`, with these settings), is its own error (in the index, the
    table and the exit code, 2); only when no robot is left is the first error raised, before any work (exit 2,
    one line).
    """
    from .. import engine
    from ..errors import PhasescrewError
    from ..compare.comparison import check_fits
    from ..compare.validate import load_robot_spec
    from .options import load_options
    options = load_options(args)
    chains, errors, first = [], {}, None
    from ..compare.frame_set import checked_frames
    for spec in specs:
        try:
            chain = load_robot_spec(spec, options=options, armature=args.armature)
            if getattr(args, "frames", None):
                checked_frames(chain, args.frames)          # an unknown frame: this robot's error
            check_fits(chain, engine if implementation is None else implementation, samples=args.samples,
                       derivative_samples=args.derivative_samples, frames=getattr(args, "frames", None))
            chains.append(chain)
        except (PhasescrewError, OSError) as exc:
            first = first or exc
            errors[spec] = " ".join(str(exc).split())
    if not chains and first is not None:
        raise first
    return chains, errors


def _write_report_set(out_dir, files: dict, reports, stems, load_errors=None) -> None:
    """Every robot's reports and the index as one all-or-nothing set (:func:`phasescrew._io.write_set`), the
    previous set's robot reports this one does not replace removed in the same commit: the folder holds one
    consistent set, whatever interrupts it."""
    import json

    from .._io import write_set
    from .._markdown import md_code, md_text
    from ..report import render as rp
    out = Path(out_dir)
    previous = _previous_set(out_dir)
    files = dict(files)
    index = rp.index_dict(reports, stems)
    md, page = rp.index_markdown(reports, stems), rp.index_html(reports, stems)
    if load_errors:                                          # the robots that did not load, in the index too
        index["load_errors"] = [{"robot": spec, "error": msg} for spec, msg in load_errors.items()]
        index["passed"] = False
        md += "\n## Robots that did not load\n\n" + "".join(f"- {md_code(spec)}: {md_text(msg)}\n"
                                                           for spec, msg in load_errors.items())
        import html
        items = "".join(f"<li><code>{html.escape(spec)}</code>: {html.escape(msg)}</li>"
                        for spec, msg in load_errors.items())
        block = f"<h2>Robots that did not load</h2><ul>{items}</ul>"
        page = page.replace("</body>", block + "</body>") if "</body>" in page else page + block
    for robot, stem in zip(index["robots"], stems):         # an expanded xacro's URDF is part of the set
        if out / f"{stem}.urdf" in files:
            robot["files"]["urdf"] = f"{stem}.urdf"
    files[out / "index.json"] = json.dumps(index, indent=2, allow_nan=False) + "\n"
    files[out / "index.md"] = md
    files[out / "index.html"] = page
    write_set(files, remove=sorted(previous - set(files)))


def _expand_folders(specs, stdout) -> list[str]:
    """Each folder among ``specs`` replaced by the URDF and robot xacro files inside it (sorted); the xacro
    files of macros it holds are named as skipped. A folder without any is an error (exit 2)."""
    from ..errors import InvalidInputError
    from ..model.descriptions import description_files
    out: list[str] = []
    for spec in specs:
        if not os.path.isdir(spec):
            out.append(spec)
            continue
        found, skipped = description_files(spec)
        for path, why in skipped:
            print(f"{path}: skipped: {why}", file=stdout)
        if not found:
            raise InvalidInputError(f"folder {spec!r} holds no URDF (.urdf) or robot xacro (.xacro) file")
        out.extend(str(p) for p in found)
    return list(dict.fromkeys(out))


def _named(specs, chains, report_stems):
    """``(chains, labels, stems)``: each robot named by :func:`~phasescrew.model.descriptions.robot_labels`
    (a chain renamed where its label adds a folder), and the file stem of each."""
    import dataclasses

    from ..model.descriptions import label_stem, robot_labels
    from ..model.registry import robot_names
    labels = robot_labels(specs, chains, robot_names())
    chains = [c if c.name == label or spec == label else dataclasses.replace(c, name=label)
              for c, label, spec in zip(chains, labels, specs)]
    stems = report_stems([spec if spec == label else label_stem(label) for spec, label in zip(specs, labels)])
    return chains, labels, stems


def run(args, stdout, stderr) -> int:
    if args.hook:
        return _run_hook(args, stdout, stderr)
    return _run(args, stdout, stderr)


def _run_hook(args, stdout, stderr) -> int:
    """``--hook``: ROBOT arguments are the files a commit changes (pre-commit's calling convention).

    Only ``.urdf`` and ``.xacro`` files count (anything else is ignored), xacro files of macros are skipped
    (said so), and no file left is a pass (exit 0). Without ``--out`` the reports go to a temporary folder,
    removed afterwards: a hook writes nothing into the repository.
    """
    import tempfile

    from ..model.descriptions import DESCRIPTION_SUFFIXES, is_robot_xacro
    from ..model.xacro import is_xacro_path
    kept = []
    for spec in args.robots:
        if os.path.isdir(spec) or not spec.lower().endswith(DESCRIPTION_SUFFIXES):
            continue
        if is_xacro_path(spec) and os.path.isfile(spec) and not is_robot_xacro(spec):
            print(f"{spec}: skipped: a xacro file of macros (no robot of its own)", file=stdout)
            continue
        kept.append(spec)
    if not kept:
        print("phasescrew: no robot description (.urdf, robot .xacro) among the files: nothing to validate",
              file=stdout)
        return 0
    args.robots = kept
    if args.out is not None:
        return _run(args, stdout, stderr)
    with tempfile.TemporaryDirectory(prefix="phasescrew-hook-") as tmp:
        args.out = tmp
        return _run(args, stdout, stderr)


def _checked(args, stdout) -> tuple[list[str], object]:
    """``(robots, implementation)``: the robots named (folders expanded) and the implementation loaded, with every
    check of the arguments that can fail before any work (exit 2): ``--out``, the CI outputs, the samples."""
    from ..compare.protocol import load_implementation
    from ..compare.validate import DEFAULT_ROBOTS
    specs = _expand_folders(list(args.robots) or list(DEFAULT_ROBOTS), stdout)
    args.out = str(default_output(args, "reports", "validate", recursive=False))   # no tracked file overwritten
    output_folder(args.out)                                  # unwritable --out: exit 2 before any work
    check_ci_outputs(args)                                   # --junit-xml, GITHUB_STEP_SUMMARY: the same
    if args.derivative_samples is not None and args.derivative_samples > args.samples:
        raise InvalidInputError(f"--derivative-samples {args.derivative_samples} is more than --samples "
                                f"{args.samples}: the derivatives are compared on the first N of the states drawn")
    impl = None
    if args.implementation is not None:
        impl = load_implementation(args.implementation)     # bad module (or an empty name): exit 2 before any work
    return specs, impl


def _run(args, stdout, stderr) -> int:
    from .._io import folder_lock, recover
    from .._markdown import visible
    from .._proc.jobs import run_jobs
    from ..report import render as rp
    from ..compare.validate import report_stems
    from ._progress import Progress
    from .options import load_options, run_settings
    specs, impl = _checked(args, stdout)
    chains, load_errors = _load_all(specs, args, impl)  # every robot bad: exit 2 before any work
    specs = [spec for spec in specs if spec not in load_errors]
    chains, labels, stems = _named(specs, chains, report_stems)
    settings, options = run_settings(args), load_options(args)
    out_dir = str(args.out)
    reports: list = [None] * len(specs)
    if len(chains) == 1:                                     # one robot: its chunks of states over the jobs
        settings = settings.replaced(jobs=args.jobs)
    tasks = [(c, s, settings, options, args.implementation) for c, s in zip(chains, stems)]
    if (args.jobs > 1 and len(tasks) > 1) or args.isolate or args.timeout:
        import matplotlib.figure  # noqa: F401 - imported once here, inherited by forked children
    # One robot at --jobs J: its chunk workers never draw, and this process imports what its figures need in a
    # thread while they run (:func:`phasescrew.compare.chunks.outcomes`' ``meanwhile``), not before the fork.
    if args.jobs > 1 and not args.dask and len(tasks) > 1:
        from ..engine import prepare_to_fork
        prepare_to_fork()                                    # the kernels, loaded once here for every worker
    files: dict = {}
    with folder_lock(out_dir, "phasescrew validate"):
        recover(out_dir, locked=True)                       # what a killed run left: rolled back, removed
        with Progress(stderr, len(specs) if len(specs) > 1 else 0, "validate") as progress:
            def done(i, result):
                report, texts = result
                files.update({Path(out_dir) / f"{stems[i]}.{ext}": texts[ext] for ext in ("json", "md", "html")})
                if chains[i].xacro_files:                    # the URDF xacro wrote, kept with its reports
                    files[Path(out_dir) / f"{stems[i]}.urdf"] = chains[i].urdf_text
                reports[i] = report
                progress.advance(stems[i])
            run_jobs(_job, tasks, done, jobs=args.jobs, dask=args.dask, dask_timeout=args.dask_timeout,
                     describe=lambda i: f"robot {specs[i]!r} (--isolate reports such a crash as the error of the "
                                        "quantity it happened in)")
        _write_report_set(out_dir, files, reports, stems, load_errors)
    write_validate_ci(args, reports, stems)                 # --junit-xml, GITHUB_STEP_SUMMARY
    rows = rp.summary_table(reports, labels)                # robots named by their <robot name> (and folder)
    rows += [(spec, "-", "ERROR", "-", "-", "-", "-", "did not load", message) for spec, message in load_errors.items()]
    rows = [tuple(visible(cell) for cell in r) for r in rows]   # a newline in a name never splits a row
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    for r in rows:
        print("  ".join(cell.ljust(w) for cell, w in zip(r, widths)).rstrip(), file=stdout)
    for stem, r in zip(stems, reports):                     # what the reports say about the files, said here too
        for line in rp.error_lines(r):                      # each error's exception, as the reports give it
            print(f"{stem}: {line}", file=stdout)
        for w in r.diagnostics["loader_warnings"]:
            print(f"{stem}: loader warning: {' '.join(str(w).split())}", file=stdout)
        for n in r.diagnostics["pinocchio_notes"]:
            print(f"{stem}: Pinocchio: {' '.join(str(n).split())}", file=stdout)
    n_fail = sum(not r.passed for r in reports)
    model = ", ".join((["floating base"] if args.floating_base else ["fixed base"]) +
                      (["mimic joints coupled"] if args.mimic else []) +
                      (["the model's armature"] if args.armature == "model" else []))
    total = len(reports) + len(load_errors)
    vacuous = sum(bool(r.passed and r.diagnostics.get("vacuous")) for r in reports)
    at_precision = sum(rp.robot_verdict(r) == "pass at precision" for r in reports)
    how = ", ".join(([f"{at_precision} at precision"] if at_precision else [])
                    + ([f"{vacuous} vacuously: nothing to compare"] if vacuous else []))
    for stem, r in zip(stems, reports):
        if r.diagnostics.get("floating_base_hint"):
            print(f"{stem}: note: {r.diagnostics['floating_base_hint']}", file=stdout)
        if r.passed and r.diagnostics.get("vacuous"):
            print(f"{stem}: vacuous pass: {r.diagnostics['vacuous']}", file=stdout)
    print(f"{len(reports) - n_fail} of {total} robots pass{f' ({how})' if how else ''} (tolerance {args.tolerance:g}, "
          f"{args.samples} states, seed {args.seed}; validated: {model}); reports in {out_dir}/", file=stdout)
    for spec, message in load_errors.items():
        print(f"phasescrew: error: robot {spec!r} did not load: {message}", file=stderr)
    return 2 if load_errors else 0 if n_fail == 0 else 1
