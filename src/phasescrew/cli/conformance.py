"""``phasescrew conformance``: every peer engine and phasescrew's own against Pinocchio, on every robot.

``phasescrew conformance [ROBOT ...] [--peers NAME,...|all] [--samples N] [--seed S] [--tolerance T]
[--floating-base] [--mimic] [--out DIR] [--jobs J] [--timeout S] [--no-isolate] [--dask ADDRESS]
[--fail-on-disagreement]``

ROBOT as for ``validate`` (default: :data:`phasescrew.conformance.DEFAULT_ROBOTS`).
Writes into DIR (default ``reports/conformance``): per implementation a
folder ``<peer>/`` with each robot's validate report set and an index, and
``conformance.json`` (schema ``phasescrew.conformance/1``),
``conformance.md`` and ``conformance.html`` (one set, written all or
nothing). A peer that is not installed is listed as not available and the
run goes on. Each implementation runs in a child process per robot
(``--no-isolate`` to run in process), at most ``--timeout`` seconds per
robot. Exit 0 when the run completed, 1 with ``--fail-on-disagreement``
when some implementation disagrees with Pinocchio (a quantity ``failed``),
2 for bad input, 130/143 when interrupted. ``--floating-base`` and ``--mimic`` go to the loader (as for
``validate``): every implementation gets the chain as loaded (a free root ``root_joint``; mimic joints
coupled), is checked against Pinocchio's free-flyer (and coupled) model, and the report's settings and
header say which base model was compared; a peer that cannot represent it is skipped with the reason.

This imports and runs the peers' code (and phasescrew's adapters of them).
"""

from __future__ import annotations


from .ci import add_ci_arguments, write_conformance_ci
from .options import (add_dask_timeout, add_model_arguments, finite_non_negative, non_negative_int, output_folder,
                      positive_float, positive_int)

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    from ..conformance import DEFAULT_SAMPLES, DEFAULT_TIMEOUT
    parser.add_argument("robots", nargs="*", metavar="ROBOT",
                        help="robot names or URDF paths (default: validate's robots plus solo12, talos_reduced, "
                             "baxter)")
    parser.add_argument("--peers", default="all", metavar="NAME,...|all",
                        help="peers to run, comma-separated, or all (default): drake, mujoco, pybullet, idyntree, "
                             "adam, rtb, urdf2casadi, modern_robotics; phasescrew's own engine is always a row. "
                             "This imports and runs the peers' code")
    parser.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES, metavar="N",
                        help=f"random states per robot (default {DEFAULT_SAMPLES}; some peers take ms per state)")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S", help="seed of the states (default 0)")
    parser.add_argument("--tolerance", type=finite_non_negative, default=1e-9, metavar="T",
                        help="largest relative error that agrees (default 1e-9)")
    add_model_arguments(parser, "every implementation (a peer that cannot represent it is skipped)")
    parser.add_argument("--out", default="reports/conformance", metavar="DIR",
                        help="report directory (default reports/conformance/)")
    parser.add_argument("--jobs", type=positive_int, default=1, metavar="J",
                        help="cells (one implementation on one robot) run in parallel processes (default 1)")
    parser.add_argument("--timeout", type=positive_float, default=None, metavar="SECONDS",
                        help=f"time limit of one implementation on one robot (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--no-isolate", dest="isolate", action="store_false",
                        help="run the implementations in process (a peer's crash then ends the run)")
    parser.add_argument("--dask", default=None, metavar="ADDRESS",
                        help="send the cells to this Dask distributed scheduler (tcp://host:port)")
    add_dask_timeout(parser)
    parser.add_argument("--fail-on-disagreement", action="store_true",
                        help="exit 1 when some implementation disagrees with Pinocchio")
    add_ci_arguments(parser)


def _status_word(summary: dict) -> str:
    word = {"agrees": "ok", "disagrees": "FAIL", "error": "error", "skipped": "skip", "none": "-"}[summary["kind"]]
    return word + ("+err" if summary["kind"] in ("agrees", "disagrees") and summary["errors"] else "")


def run(args, stdout, stderr) -> int:
    """Parse (done by the caller), run (:func:`phasescrew.conformance.run_matrix`), render, write, print."""
    import json

    from .._io import write_set
    from ..conformance import render as cr
    from ..conformance.cells import base_model
    from ..conformance.matrix import run_matrix, selected_peers
    from ..harness import render as rp
    from ._progress import Progress

    peers = selected_peers(args.peers)                        # unknown peer: exit 2 before any work
    out = output_folder(args.out).absolute()                 # unwritable --out: exit 2 before any work
    with Progress(stderr, len(peers) + 1, "importing peers", unit="peer") as progress:
        def on_cell(c):
            if c.outcome["texts"] is not None:
                write_set({out / c.peer / f"{c.stem}.{ext}": c.outcome["texts"][ext] for ext in ("json", "md", "html")})
            progress.advance(f"{c.peer} on {c.stem}")
        matrix = run_matrix(args.robots, peers=peers, samples=args.samples, seed=args.seed, tolerance=args.tolerance,
                            isolate=args.isolate, timeout=args.timeout, floating_base=args.floating_base,
                            mimic=args.mimic, jobs=args.jobs, dask=args.dask, dask_timeout=args.dask_timeout,
                            on_peer=lambda info: progress.advance(info.name),
                            on_cells=lambda n: progress.stage("conformance", total=n), on_cell=on_cell)
    doc = matrix.document
    for info in matrix.peers:
        done_here = matrix.reports(info.name)
        if done_here:
            rp.write_index([r for r, _ in done_here], out / info.name, [s for _, s in done_here])
    write_set({out / "conformance.json": json.dumps(doc, indent=1, allow_nan=False) + "\n",
               out / "conformance.md": cr.to_markdown(doc), out / "conformance.html": cr.to_html(doc)})
    write_conformance_ci(args, doc, cr.to_markdown(doc))   # --junit-xml, GITHUB_STEP_SUMMARY

    stems = doc["settings"]["robots"]
    cells = {}
    for row in doc["rows"]:
        cells.setdefault((row["peer"], row["robot"]), []).append(row)
    names = [p.name for p in matrix.peers]
    table = [["robot"] + names]
    for stem in stems:
        table.append([stem] + [_status_word(cr.cell_summary(cells.get((n, stem), []))) if p.available else "n/a"
                               for n, p in zip(names, matrix.peers)])
    widths = [max(len(r[c]) for r in table) for c in range(len(table[0]))]
    for r in table:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip(), file=stdout)
    disagreements = sorted({(r["peer"], r["robot"]) for r in doc["rows"] if r["status"] == "failed"})
    missing = [p.name for p in matrix.peers if not p.available]
    print(f"{len(matrix.peers)} implementations x {len(stems)} robots, {args.samples} states, seed {args.seed}, "
          f"tolerance {args.tolerance:g}, {base_model(doc['settings'])}: {len(disagreements)} disagreement(s)"
          + (f"; not available: {', '.join(missing)}" if missing else "") + f"; reports in {args.out}/", file=stdout)
    return 1 if (args.fail_on_disagreement and disagreements) else 0
