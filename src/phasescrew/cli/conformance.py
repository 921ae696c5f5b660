"""``phasescrew conformance``: every peer engine and phasescrew's own against Pinocchio, on every robot.

``phasescrew conformance [ROBOT ...] [--peers NAME,...|all] [--samples N] [--seed S] [--tolerance T]
[--floating-base] [--mimic] [--out DIR] [--jobs J] [--timeout S] [--no-isolate] [--dask ADDRESS]
[--fail-on-disagreement] [--corpus]``

ROBOT as for ``validate`` (default: :data:`phasescrew.conformance.DEFAULT_ROBOTS`).
Writes into DIR (default ``reports/conformance``): per implementation a
folder ``<peer>/`` with ``index.md`` (a line per robot), ``reports.md`` (the Markdown validate report of
every robot where some quantity failed or raised, one file) and every robot's JSON report in one
xz-compressed file ``reports.json.xz`` (``{robot: report}``): no per-robot files, so the matrix's folder
stays small; and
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

``--corpus`` runs the importer-bug corpus (:mod:`phasescrew.corpus`) on the peers instead of the robots:
a table entries × implementations (``pass``, ``CAUGHT``: a quantity over the tolerance, ``error``: refused
or raised) and ``DIR/corpus.json``.

This imports and runs the peers' code (and phasescrew's adapters of them).
"""

from __future__ import annotations

import contextlib

from ..errors import InvalidInputError
from .options import (add_model_arguments, finite_non_negative, non_negative_int, output_folder, positive_float,
                      positive_int)

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    from ..conformance import DEFAULT_SAMPLES, DEFAULT_TIMEOUT
    parser.add_argument("robots", nargs="*", metavar="ROBOT",
                        help="robot names or URDF paths (default: validate's robots plus solo12, talos_reduced, "
                             "baxter)")
    parser.add_argument("--peers", default="all", metavar="NAME,...|all",
                        help="peers to run, comma-separated, or all (default): drake, mujoco, pybullet, idyntree, "
                             "adam, rtb, urdf2casadi, modern_robotics; learning: mjx, mjx64, genesis, newton, "
                             "jaxsim, dart (extra peers-learning); phasescrew's own engine is always a row. "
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
    parser.add_argument("--fail-on-disagreement", action="store_true",
                        help="exit 1 when some implementation disagrees with Pinocchio")
    parser.add_argument("--corpus", action="store_true",
                        help="run the importer-bug corpus (phasescrew.corpus: minimal URDFs with frozen Pinocchio "
                             "values) on the peers instead of the robots; writes DIR/corpus.json")


def selected_peers(text: str) -> list[str]:
    """``all`` or a comma-separated list of peer names (phasescrew's row is added by the caller)."""
    from ..conformance.run import ENGINE, known_peers
    from ..peers import LEARNING_PEERS, PEERS
    names = [n.strip() for n in str(text).split(",") if n.strip()]
    if names == ["all"]:
        return list(PEERS)
    names = [m for n in names for m in (LEARNING_PEERS if n == "learning" else (n,))]
    unknown = [n for n in names if n not in known_peers() and n != ENGINE]
    if unknown or not names:
        raise InvalidInputError(f"--peers {text!r}: unknown peer(s) {', '.join(unknown) or '(none given)'}; "
                                f"known: all, learning, {', '.join(known_peers())}")
    return [n for n in dict.fromkeys(names) if n != ENGINE]


def _status_word(summary: dict) -> str:
    word = {"agrees": "ok", "disagrees": "FAIL", "precision": "~ok", "error": "error", "skipped": "skip",
            "none": "-"}[summary["kind"]]
    return word + ("+err" if summary["kind"] in ("agrees", "disagrees", "precision") and summary["errors"] else "")


def run(args, stdout, stderr) -> int:
    from ..conformance.run import DEFAULT_ROBOTS, DEFAULT_TIMEOUT
    from .validate import _load, _stems

    peers = selected_peers(args.peers)
    if args.timeout is not None and not args.isolate:
        raise InvalidInputError("--timeout needs the implementations isolated (drop --no-isolate)")
    timeout = (args.timeout or DEFAULT_TIMEOUT) if args.isolate else None
    out = output_folder(args.out).absolute()                 # unwritable --out: exit 2 before any work
    if args.corpus:
        if args.robots:
            raise InvalidInputError("--corpus runs the corpus's own URDFs: give no ROBOT")
        with _scratch_folder():
            return _corpus(args, stdout, stderr, peers, timeout, out)
    specs = list(args.robots) or list(DEFAULT_ROBOTS)
    chains = [_load(spec, False, args.floating_base, args.mimic) for spec in specs]   # bad input: exit 2 first
    stems = _stems(specs, chains)
    with _scratch_folder():
        return _matrix(args, stdout, stderr, peers, timeout, out, specs, chains, stems)


@contextlib.contextmanager
def _scratch_folder():
    """Run the peers in a temporary working folder (MuJoCo writes MUJOCO_LOG.TXT there, CasADi jit_tmp*.c)."""
    import os
    import tempfile
    here = os.getcwd()
    with tempfile.TemporaryDirectory(prefix="phasescrew-conformance-") as scratch:
        os.chdir(scratch)
        try:
            yield
        finally:
            os.chdir(here)


def _corpus(args, stdout, stderr, peers, timeout, out) -> int:
    """``--corpus``: every implementation on every corpus entry; a table, and ``corpus.json``."""
    import json

    import importlib

    from .. import corpus, engine
    from .._io import jsonable, write_set
    from ..conformance.run import ENGINE, guarded, peer_info
    infos = [peer_info(name) for name in [ENGINE] + peers]
    results = {p.name: corpus.check(engine if p.module is None else guarded(importlib.import_module(p.module)),
                                    tolerance=args.tolerance, isolate=args.isolate, timeout=timeout)
               for p in infos if p.available}
    doc = {"format": corpus.FORMAT, "tolerance": args.tolerance, "entries": [e.to_dict() for e in corpus.ENTRIES],
           "peers": [p.to_dict() for p in infos],
           "results": {name: [r.to_dict() for r in rs] for name, rs in results.items()}}
    write_set({out / "corpus.json": json.dumps(jsonable(doc), indent=1, allow_nan=False) + "\n"})
    word = {"passed": "pass", "failed": "CAUGHT", "error": "error", "skipped": "skip"}
    table = [["entry"] + [p.name for p in infos]]
    for k, e in enumerate(corpus.ENTRIES):
        table.append([e.name] + [word[results[p.name][k].status] if p.available else "n/a" for p in infos])
    widths = [max(len(r[c]) for r in table) for c in range(len(table[0]))]
    for r in table:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip(), file=stdout)
    caught = {name: sum(r.caught for r in rs) for name, rs in results.items()}
    print(f"{len(corpus.ENTRIES)} corpus entries, tolerance {args.tolerance:g}: entries failed (CAUGHT) or refused "
          f"(error) per implementation: " + ", ".join(f"{n} {c}" for n, c in caught.items())
          + f"; {args.out}/corpus.json", file=stdout)
    return 1 if (args.fail_on_disagreement and any(caught.values())) else 0


#: Per implementation, every robot's JSON validate report in one xz-compressed file (``{stem: report}``).
REPORTS = "reports.json.xz"


def _bundle(texts: dict) -> bytes:
    """``{stem: report JSON text}`` as one xz-compressed JSON object (``lzma.decompress`` reads it; xz: a quarter
    smaller than gzip on these reports; the same run gives the same bytes)."""
    import json
    import lzma
    body = "{" + ",".join(f"{json.dumps(k)}:{v.strip()}" for k, v in texts.items()) + "}\n"
    return lzma.compress(body.encode("utf-8"), preset=9 | lzma.PRESET_EXTREME)


def _matrix(args, stdout, stderr, peers, timeout, out, specs, chains, stems) -> int:
    import json

    from .._io import write_set
    from .._workers import run_jobs
    from ..conformance import render as cr
    from ..conformance.run import ENGINE, base_model, cell, document, model_settings, peer_info, rows_of
    from ..harness import render as rp
    from ._progress import Progress

    with Progress(stderr, len(peers) + 1, "importing peers", unit="peer") as progress:
        infos = []
        for name in [ENGINE] + peers:
            infos.append(peer_info(name))
            progress.advance(name)
    settings = {"samples": args.samples, "seed": args.seed, "tolerance": args.tolerance, "isolate": bool(args.isolate),
                "timeout": timeout, **model_settings(args.floating_base, args.mimic)}
    tasks = [(p.name, p.module, chain, stem, settings) for p in infos if p.available
             for chain, stem in zip(chains, stems)]
    outcomes: list = [None] * len(tasks)
    import matplotlib.figure  # noqa: F401 - imported once here, inherited by forked children

    with Progress(stderr, len(tasks), "conformance", unit="cell") as progress:
        def done(i, outcome):
            peer, _, _, stem, _ = tasks[i]
            outcomes[i] = outcome                      # the reports are bundled per implementation below
            progress.advance(f"{peer} on {stem}")
        run_jobs(cell, tasks, done, jobs=args.jobs, dask=args.dask,
                 describe=lambda i: f"{tasks[i][0]} on robot {tasks[i][3]!r}")

    rows, timings, reports = [], {}, {}
    for (peer, _, _, stem, _), outcome in zip(tasks, outcomes):
        rows += rows_of(peer, stem, outcome)
        if outcome["report"] is not None:
            timings.setdefault(peer, {})[stem] = float(outcome["report"].timings["implementation"])
            reports.setdefault(peer, {})[stem] = stem
    for info in infos:
        done_here = [(o, t[3]) for t, o in zip(tasks, outcomes) if t[0] == info.name and o["report"]]
        if done_here:
            reps, names = [o["report"] for o, _ in done_here], [s for _, s in done_here]
            shown = [o["texts"]["md"] for o, _ in done_here if not o["report"].passed]
            write_set({out / info.name / cr.INDEX_PAGE: rp.index_markdown(reps, names),
                       out / info.name / cr.REPORTS_PAGE: f"# {info.name}: the robots where some quantity failed "
                       f"or raised\n\n" + ("\n\n---\n\n".join(shown) if shown else "(none)\n"),
                       out / info.name / REPORTS: _bundle({s: o["texts"]["json"] for o, s in done_here})})
    doc = document(dict(settings, robots=stems, sources=specs, peers=[ENGINE] + peers), infos, rows, timings,
                   reports)
    write_set({out / "conformance.json": json.dumps(doc, indent=1, allow_nan=False) + "\n",
               out / "conformance.md": cr.to_markdown(doc), out / "conformance.html": cr.to_html(doc)})

    cells = {}
    for row in doc["rows"]:
        cells.setdefault((row["peer"], row["robot"]), []).append(row)
    names = [p.name for p in infos]
    table = [["robot"] + names]
    for stem in stems:
        table.append([stem] + [_status_word(cr.cell_summary(cells.get((n, stem), []))) if p.available else "n/a"
                               for n, p in zip(names, infos)])
    widths = [max(len(r[c]) for r in table) for c in range(len(table[0]))]
    for r in table:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip(), file=stdout)
    disagreements = sorted({(r["peer"], r["robot"]) for r in doc["rows"] if r["status"] == "failed"})
    precise = sorted({(r["peer"], r["robot"]) for r in doc["rows"] if r.get("agrees_at_precision")})
    missing = [p.name for p in infos if not p.available]
    print(f"{len(infos)} implementations x {len(stems)} robots, {args.samples} states, seed {args.seed}, tolerance "
          f"{args.tolerance:g}, {base_model(settings)}: {len(disagreements)} disagreement(s)"
          + (f" ({len(precise)} within their precision's band, ~ok)" if precise else "")
          + (f"; not available: {', '.join(missing)}" if missing else "") + f"; reports in {args.out}/", file=stdout)
    return 1 if (args.fail_on_disagreement and disagreements) else 0
