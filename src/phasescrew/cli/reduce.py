"""``phasescrew reduce``: a disagreement cut down to a minimal reproducer a peer's maintainer can run.

``phasescrew reduce ROBOT (--peer NAME | --implementation MODULE[:ATTR]) [--quantity Q] [--out DIR]
[--seed S] [--max-seconds T] [--samples N] [--tolerance T]``

Delta debugging over the robot's URDF (:mod:`phasescrew.reduce`): every step is checked with the comparison
itself (the same quantity fails with the same diagnosis). Writes ``REPORT.md``, ``reduced.urdf`` and
``reproduce.py`` into DIR as one set (default ``reports/reduce/<robot>-<peer>``); ``reproduce.py`` uses the
peer's own Python API and numpy only (an implementation's: phasescrew's loader and the implementation). A
progress bar on stderr counts the time used of ``--max-seconds``. Exit 1 when a reproducer is written (the
disagreement is there), 0 when the implementation agrees (nothing to reduce: a message says so), 2 for bad
input.
"""

from __future__ import annotations

import time
from pathlib import Path

from .options import finite_non_negative, non_negative_int, output_folder, positive_float, positive_int

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    from ..peers import LEARNING_PEERS, PEERS
    from ..reduce import MAX_SECONDS, SAMPLES
    from ..reference.quantities import ALL_NAMES
    parser.add_argument("robot", metavar="ROBOT", help="a robot name or a URDF path")
    who = parser.add_mutually_exclusive_group(required=True)
    who.add_argument("--peer", choices=PEERS + LEARNING_PEERS, metavar="NAME",
                     help="the peer engine that disagrees (reproduce.py in its own API: "
                          "pybullet, rtb, urdf2casadi)")
    who.add_argument("--implementation", metavar="MODULE[:ATTR]",
                     help="an implementation that disagrees (reproduce.py calls it); IMPORTS AND RUNS the named code")
    parser.add_argument("--quantity", choices=ALL_NAMES, metavar="Q",
                        help="the disagreement to keep (default: the first failing quantity)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="where the set is written (default reports/reduce/<robot>-<peer>)")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S", help="seed of the states (default 0)")
    parser.add_argument("--max-seconds", type=positive_float, default=MAX_SECONDS, metavar="T",
                        help=f"time bound of the reduction (default {MAX_SECONDS:g} s)")
    parser.add_argument("--samples", type=positive_int, default=SAMPLES, metavar="N",
                        help=f"random states of every check (default {SAMPLES})")
    parser.add_argument("--tolerance", type=finite_non_negative, default=1e-9, metavar="T",
                        help="largest relative error that passes (default 1e-9)")


def run(args, stdout, stderr) -> int:
    import importlib
    from .._io import file_stem, folder_lock
    from ..errors import InvalidInputError
    from ..compare import load_implementation
    from ..reduce import NothingToReduce, reduce_robot, reproducer_files, write_reproducer
    from ..reduce.scripts import PEER_SCRIPTS, supported
    from ._progress import Progress
    if args.peer is not None and args.peer not in PEER_SCRIPTS:
        raise InvalidInputError(f"reproduce.py is written in the peers' own API for {', '.join(PEER_SCRIPTS)}; for "
                                f"{args.peer} use --implementation {args.peer} (a script through phasescrew's adapter)")
    spec = args.peer or args.implementation
    impl = load_implementation(spec)
    among = supported(args.peer) if args.peer else None
    if args.quantity is not None and among is not None and args.quantity not in among:
        raise InvalidInputError(f"reproduce.py for {args.peer} computes {', '.join(among)}; not {args.quantity}")
    who = args.peer or spec.partition(":")[0].rsplit(".", 1)[-1]
    out = Path(args.out) if args.out else Path("reports") / "reduce" / file_stem(
        f"{Path(args.robot).stem if args.robot.endswith(('.urdf', '.xml')) else args.robot}-{who}")
    output_folder(out)
    with Progress(stderr, int(args.max_seconds), "reduce", unit="second") as bar:
        state = {"t": time.perf_counter(), "shown": 0}

        def on_check(pass_name, checks, steps, counts):
            elapsed = int(time.perf_counter() - state["t"])
            bar.advance(f"{pass_name}: {checks} checks, {steps} kept, {counts[2]} moving joints",
                        max(0, min(elapsed, int(args.max_seconds)) - state["shown"]))
            state["shown"] = max(state["shown"], min(elapsed, int(args.max_seconds)))
        try:
            reduction = reduce_robot(args.robot, impl, quantity=args.quantity, samples=args.samples, seed=args.seed,
                                     tolerance=args.tolerance, max_seconds=args.max_seconds, on_check=on_check,
                                     among=among)
        except NothingToReduce as exc:
            bar.close()
            print(str(exc), file=stdout)
            return 0
        bar.stage("writing reproduce.py (checked by running it)")
        adapter = importlib.import_module(f"phasescrew.peers.{args.peer}") if args.peer else None
        made = reproducer_files(reduction, peer=args.peer, spec=None if args.peer else spec, adapter=adapter)
    with folder_lock(out, "phasescrew reduce"):
        write_reproducer(made, out)
    (l0, j0, m0), (l1, j1, m1) = reduction.original_counts, reduction.counts
    sig = reduction.after.signature
    assert sig is not None                                # the reduced file keeps the disagreement
    print(f"{args.peer or reduction.label} on {reduction.robot}: {reduction.quantity} ({sig.phrase()}) reduced from {l0} links, "
          f"{j0} joints ({m0} moving) to {l1} links, {j1} joints ({m1} moving) in {reduction.seconds:.0f} s "
          f"({reduction.checks} checks, {len(reduction.steps)} steps"
          + (f"; stopped early: {reduction.stopped}" if reduction.stopped else "") + ")", file=stdout)
    print(f"reproducer in {out}: REPORT.md, reduced.urdf, reproduce.py (exits 1 while the bug is there)", file=stdout)
    return 1
