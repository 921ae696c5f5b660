"""``phasescrew conformance``: every peer engine and phasescrew's own against Pinocchio, on every robot.

``phasescrew conformance [ROBOT ...] [--peers NAME,...|all] [--samples N] [--seed S] [--tolerance T]
[--floating-base] [--mimic] [--armature zero|model] [--out DIR] [--jobs J] [--timeout S] [--no-isolate]
[--dask ADDRESS] [--fail-on-disagreement] [--corpus] [--mjcf FILE|mujoco]``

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
2 for bad input or when another run (``validate`` or ``conformance``) is writing into DIR (a ``flock``
on DIR, the one ``validate --out`` takes: the second run says so in one line, at once), 130/143 when
interrupted. ``--floating-base`` and ``--mimic`` go to the loader (as for
``validate``): every implementation gets the chain as loaded (a free root ``root_joint``; mimic joints
coupled), is checked against Pinocchio's free-flyer (and coupled) model, and the report's settings and
header say which base model was compared; a peer that cannot represent it is skipped with the reason.

ROBOT may be an MJCF file (read by :func:`phasescrew.load_mjcf`): the peers that read MJCF natively
(``--peers mjcf``: MuJoCo and Pinocchio's own MJCF reader, ``pinocchio-mjcf``) read the file, the URDF-only
peers are skipped with the reason. ``--armature model`` includes the model's joint armature in the reference
and in every implementation (default ``zero``). ``--mjcf FILE`` (one URDF robot): conversion fidelity, the URDF
against its MJCF conversion (``--mjcf mujoco``: MuJoCo's URDF compiler and ``mj_saveLastXML``, kept as
``DIR/converted.xml``), per body, in ``DIR/conversion.json``/``.md``
(:mod:`phasescrew.conformance.conversion`); the converted file is a robot of the matrix too, and a conversion
that changes the dynamics counts as a disagreement.

``--corpus`` runs the importer-bug corpus (:mod:`phasescrew.corpus`) on the peers instead of the robots:
a table entries × implementations (``pass``, ``CAUGHT``: a quantity over the tolerance, ``error``: refused
or raised) and ``DIR/corpus.json``.

This imports and runs the peers' code (and phasescrew's adapters of them).
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from ..errors import InvalidInputError
from .ci import add_ci_arguments, check_ci_outputs, write_conformance_ci
from .options import (add_dask_timeout, add_frames_argument, add_model_arguments, default_output,
                      finite_non_negative, non_negative_int,
                      output_folder, positive_float, positive_int)

__all__ = ["add_arguments", "run"]


#: Who the lock's one line says holds ``--out`` (:func:`phasescrew._io.folder_lock`, the lock ``validate`` takes).
_LOCK_WHAT = "phasescrew run (validate or conformance)"


@contextlib.contextmanager
def _locked(out: Path):
    """``folder_lock(out)``; a folder it had to create is removed again, under the lock, if the run wrote nothing
    into it (bad input found by the matrix leaves no empty folder behind)."""
    from .._io import folder_lock

    existed = out.exists()
    with folder_lock(out, _LOCK_WHAT):
        try:
            yield
        finally:
            if not existed:
                with contextlib.suppress(OSError):
                    out.rmdir()                           # only if empty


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
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="report directory (default reports/conformance/, unless it holds files git tracks)")
    parser.add_argument("--jobs", type=positive_int, default=1, metavar="J",
                        help="cells (one implementation on one robot) run in parallel processes (default 1)")
    parser.add_argument("--timeout", type=positive_float, default=None, metavar="SECONDS",
                        help=f"time limit of one implementation on one robot (default {DEFAULT_TIMEOUT:g})")
    parser.add_argument("--no-isolate", dest="isolate", action="store_false",
                        help="run the implementations in process (a peer's crash then ends the run)")
    parser.add_argument("--dask", default=None, metavar="ADDRESS",
                        help="send the cells to this Dask distributed scheduler (tcp://host:port)")
    add_frames_argument(parser)
    add_dask_timeout(parser)
    parser.add_argument("--fail-on-disagreement", action="store_true",
                        help="exit 1 when some implementation disagrees with Pinocchio")
    parser.add_argument("--mjcf", default=None, metavar="FILE|mujoco",
                        help="conversion fidelity: with one URDF robot, compare it with its MJCF conversion FILE "
                             "(or MuJoCo's own, 'mujoco': its URDF compiler and mj_saveLastXML), run the matrix on "
                             "both, and write DIR/conversion.json and .md (what the conversion changed, per body)")
    parser.add_argument("--corpus", action="store_true",
                        help="run the importer-bug corpus (phasescrew.corpus: minimal URDFs with frozen Pinocchio "
                             "values) on the peers instead of the robots; writes DIR/corpus.json")
    add_ci_arguments(parser)


def _status_word(summary: dict) -> str:
    word = {"agrees": "ok", "disagrees": "FAIL", "precision": "~ok", "error": "error", "skipped": "skip",
            "none": "-"}[summary["kind"]]
    return word + ("+err" if summary["kind"] in ("agrees", "disagrees", "precision") and summary["errors"] else "")


def run(args, stdout, stderr) -> int:
    """Parse (done by the caller), run (:func:`phasescrew.conformance.run_matrix`, or the corpus), render, write,
    print."""
    from .._io import recover
    from ..conformance.matrix import scratch_folder, selected_peers

    peers = selected_peers(args.peers)                        # unknown peer: exit 2 before any work
    args.out = str(default_output(args, "reports/conformance", "conformance"))   # no tracked file overwritten
    out = output_folder(args.out).absolute()                 # unwritable --out: exit 2 before any work
    check_ci_outputs(args)                                   # --junit-xml, GITHUB_STEP_SUMMARY: the same
    if args.corpus:
        if args.robots:
            raise InvalidInputError("--corpus runs the corpus's own URDFs: give no ROBOT")
        if args.timeout is not None and not args.isolate:
            raise InvalidInputError("--timeout needs the implementations isolated (drop --no-isolate)")
        with _locked(out), scratch_folder():
            return _corpus(args, stdout, peers, out)
    with _locked(out):                                       # one writer per --out, as validate (exit 2 at once)
        recover(out, locked=True)                            # what a killed run left: rolled back, removed
        return _matrix(args, stdout, stderr, peers, out)


def _corpus(args, stdout, peers, out) -> int:
    """``--corpus``: every implementation on every corpus entry; a table, and ``corpus.json``."""
    import importlib
    import json

    from .. import corpus, engine
    from .._io import jsonable, write_set
    from ..conformance.cells import DEFAULT_TIMEOUT, ENGINE, Guarded, peer_info
    timeout = (args.timeout or DEFAULT_TIMEOUT) if args.isolate else None
    infos = [peer_info(name) for name in [ENGINE] + peers]
    results = {p.name: corpus.check(engine if p.module is None else Guarded(importlib.import_module(p.module)),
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


def _previous_peer_files(out: Path) -> set:
    """The per-implementation files of the matrix that ``out/conformance.json`` lists (a phasescrew
    conformance document: its ``schema``), as paths: what this run's set replaces or removes."""
    import json

    from ..conformance import render as cr
    from ..conformance.cells import SCHEMA
    try:
        doc = json.loads((out / "conformance.json").read_text(encoding="utf-8"))
        if doc.get("schema") != SCHEMA:
            return set()
        names = {str(p["name"]) for p in doc.get("peers", []) if isinstance(p, dict)}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return set()
    from .._io import file_stem
    return {out / n / f for n in names if n and n == file_stem(n)
            for f in (cr.INDEX_PAGE, cr.REPORTS_PAGE, REPORTS) if (out / n / f).is_file()}


def _bundle(reports: dict) -> bytes:
    """``{stem: report}`` (each as :func:`~phasescrew.conformance.cells.bundled_report` keeps it) as one
    xz-compressed JSON object, one report per line (``lzma.decompress`` reads it; xz: a quarter smaller than gzip on
    these reports; the same run gives the same bytes)."""
    import json
    import lzma

    from ..conformance.cells import bundled_report
    body = "{\n" + ",\n".join(f"{json.dumps(k)}:{json.dumps(bundled_report(r), separators=(',', ':'), allow_nan=False)}"
                              for k, r in reports.items()) + "\n}\n"
    from .._io import encode_text
    return lzma.compress(encode_text(body), preset=9 | lzma.PRESET_EXTREME)


def _reports_page(peer: str, shown: list[str]) -> str:
    """``<peer>/reports.md``: the compact Markdown report (:func:`phasescrew.report.render.to_markdown`,
    ``compact=True``) of every robot where some quantity failed or raised, the error measure said once at the top.
    A failing quantity is in full; a passing one is a line of a table of errors; what the compact reports leave
    out (the values at the worst states, every diagnosis entry) is in :data:`REPORTS` (a 1.55 MB page on the
    default matrix, 0.4 MB compact)."""
    from ..reference.metrics import ERROR_MEASURE
    head = (f"# {peer}: the robots where some quantity failed or raised\n\n"
            f"Each robot: its failing quantities in full, its errors and skips one line per reason, its passing "
            f"quantities in a table of their errors; the values at the worst states and every diagnosis entry are "
            f"in `{REPORTS}` (`{{robot: report}}`). **Error measure.** {ERROR_MEASURE}.\n\n")
    return head + ("\n\n---\n\n".join(shown) if shown else "(none)\n")


def _matrix(args, stdout, stderr, peers, out) -> int:
    """The matrix on the robots: per implementation ``index.md``, ``reports.md`` (the full Markdown report of
    each robot where some quantity failed or raised) and :data:`REPORTS`; then the matrix's three files."""

    from .._io import write_set
    from ..conformance import render as cr
    from ..conformance.cells import base_model
    from ..conformance.matrix import run_matrix
    from ..report import render as rp
    from ._progress import Progress
    from .options import load_options

    robots, conversion = list(args.robots), None
    if args.mjcf is not None:
        conversion = _conversion(args, robots)
        robots.append(conversion.mjcf)
    with Progress(stderr, len(peers) + 1, "importing peers", unit="peer") as progress:
        matrix = run_matrix(robots, peers=peers, options=load_options(args), jobs=args.jobs, dask=args.dask,
                            dask_timeout=args.dask_timeout, samples=args.samples, seed=args.seed,
                            tolerance=args.tolerance, isolate=args.isolate, timeout=args.timeout,
                            armature=args.armature, frames=args.frames,
                            on_peer=lambda info: progress.advance(info.name),
                            on_cells=lambda n: progress.stage("conformance", total=n),
                            on_cell=lambda c: progress.advance(f"{c.peer} on {c.stem}"))
    doc = matrix.document
    files: dict = {}
    for info in matrix.peers:
        done_here = [c for c in matrix.cells if c.peer == info.name and c.outcome["report"] is not None]
        if done_here:
            reps, names = [c.outcome["report"] for c in done_here], [c.stem for c in done_here]
            shown = [rp.to_markdown(c.outcome["report"], compact=True) for c in done_here
                     if not c.outcome["report"].passed]
            files.update({out / info.name / cr.INDEX_PAGE: rp.index_markdown(reps, names),
                          out / info.name / cr.REPORTS_PAGE: _reports_page(info.name, shown),
                          out / info.name / REPORTS: _bundle(dict(zip(names, reps)))})
    files.update({out / "conformance.json": cr.to_json(doc),
                  out / "conformance.md": cr.to_markdown(doc), out / "conformance.html": cr.to_html(doc)})
    if conversion is not None:
        import json

        from .._io import jsonable
        from ..conformance.conversion import conversion_markdown
        files.update({out / "conversion.json": json.dumps(jsonable(conversion.to_dict()), indent=1) + "\n",
                      out / "conversion.md": conversion_markdown(conversion)})
        if args.mjcf == "mujoco":
            files[out / "converted.xml"] = Path(conversion.mjcf).read_text(encoding="utf-8")
    stale = sorted(_previous_peer_files(out) - set(files))
    write_set(files, remove=stale)                             # one set, all or nothing, the previous one's rest gone
    for folder in sorted({p.parent for p in stale}):
        with contextlib.suppress(OSError):
            folder.rmdir()                                     # a peer folder this run has nothing in (if empty)
    write_conformance_ci(args, doc, cr.to_markdown(doc))       # --junit-xml, GITHUB_STEP_SUMMARY

    stems = doc["settings"]["robots"]
    cells: dict = {}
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
    precise = sorted({(r["peer"], r["robot"]) for r in doc["rows"] if r.get("agrees_at_precision")})
    missing = [p.name for p in matrix.peers if not p.available]
    print(f"{len(matrix.peers)} implementations x {len(stems)} robots, {args.samples} states, seed {args.seed}, "
          f"tolerance {args.tolerance:g}, {base_model(doc['settings'])}: {len(disagreements)} disagreement(s)"
          + (f" ({len(precise)} within their precision's band, ~ok)" if precise else "")
          + (f"; not available: {', '.join(missing)}" if missing else "") + f"; reports in {args.out}/", file=stdout)
    if conversion is not None:
        dyn = ", ".join(f"{k} {v:.1e}" for k, v in conversion.dynamics.items()) or "not compared"
        print(f"conversion {'keeps' if conversion.keeps_dynamics else 'changes'} the dynamics ({dyn}); changed: "
              + ("; ".join(conversion.changes) or "nothing named") + f"; {args.out}/conversion.md", file=stdout)
        if not conversion.keeps_dynamics:
            disagreements.append(("conversion", conversion.mjcf))
    return 1 if (args.fail_on_disagreement and disagreements) else 0


def _conversion(args, robots: list):
    """``--mjcf``: the conversion report of the one URDF robot (MuJoCo's conversion in a temporary file)."""
    import tempfile

    from ..conformance.conversion import check_conversion, mujoco_conversion
    from ..compare.validate import load_robot_spec
    if len(robots) != 1:
        raise InvalidInputError("--mjcf compares one URDF robot with its conversion: give exactly one ROBOT")
    from .options import load_options
    chain = load_robot_spec(robots[0], options=load_options(args))
    if chain.source_format != "urdf":
        raise InvalidInputError(f"--mjcf: robot {robots[0]!r} is not a URDF")
    if args.mjcf == "mujoco":
        path = mujoco_conversion(chain, Path(tempfile.mkdtemp(prefix="phasescrew-conversion-")) / "converted.xml")
    else:
        path = Path(args.mjcf).resolve()
        if not path.is_file():
            raise InvalidInputError(f"--mjcf: no such file {args.mjcf!r}")
    return check_conversion(chain, path, samples=args.samples, seed=args.seed, tolerance=args.tolerance)
