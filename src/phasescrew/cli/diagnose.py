"""``phasescrew diagnose``: why an implementation disagrees with Pinocchio on one robot.

``phasescrew diagnose ROBOT [--implementation MODULE[:ATTR]] [--quantity Q ...] [--samples N] [--seed S]
[--tolerance T] [--strict] [--floating-base] [--mimic] [--frames NAME,...] [--json]``

Runs the implementation once on N states (default
:data:`phasescrew.diagnosis.DEFAULT_SAMPLES`), compares every quantity
it gives with Pinocchio and prints, for each failing quantity (or only for
the ``--quantity`` ones, values or derivatives; the ranking still uses them all), where it deviates
and the ranked hypotheses of :func:`phasescrew.diagnose`; ``--json`` prints
the diagnosis as JSON instead. Exit 0 when every failing quantity shown has
an explanation -- an entry that explains, the one every report shows
(:func:`phasescrew.report.shown`) -- or nothing fails; 1 when one is
unexplained; 2 for bad input.
"""

from __future__ import annotations

import json
import warnings

from ..errors import InvalidInputError
from .options import add_frames_argument, add_model_arguments, finite_non_negative, non_negative_int, positive_int

__all__ = ["add_arguments", "run"]


def add_arguments(parser) -> None:
    from ..diagnosis import DEFAULT_SAMPLES
    from ..contract.quantities import ALL_NAMES
    parser.add_argument("robot", metavar="ROBOT", help="a robot name or a URDF path")
    parser.add_argument("--implementation", default=None, metavar="PEER|MODULE[:ATTR]",
                        help="the implementation to diagnose: a peer's short name (rtb, drake, pybullet, ...) or a "
                             "module (default: phasescrew's engine)")
    parser.add_argument("--quantity", action="append", choices=ALL_NAMES, metavar="Q",
                        help="print only this quantity's diagnosis, a value or a derivative (repeatable; default: "
                             "every failing one)")
    parser.add_argument("--samples", type=positive_int, default=DEFAULT_SAMPLES, metavar="N",
                        help=f"random states (default {DEFAULT_SAMPLES})")
    parser.add_argument("--seed", type=non_negative_int, default=0, metavar="S", help="seed of the states (default 0)")
    parser.add_argument("--tolerance", type=finite_non_negative, default=1e-9, metavar="T",
                        help="largest relative error that passes (default 1e-9)")
    parser.add_argument("--strict", action="store_true", help="treat the loader's warnings as errors")
    add_model_arguments(parser, "the implementation")
    add_frames_argument(parser, "the robot")
    parser.add_argument("--json", action="store_true", help="print the diagnosis as JSON")


def run(args, stdout, stderr) -> int:
    from .._io import jsonable
    from ..errors import URDFWarning
    from ..compare.protocol import load_implementation
    from ..compare.diagnose import diagnose
    from ..diagnosis import render_text
    from ..report.shown import shown
    from ..model.registry import resolve_robot
    from .options import load_options, run_settings
    impl = load_implementation(args.implementation) if args.implementation else None
    options = load_options(args)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always", URDFWarning)
        chain = resolve_robot(args.robot, options=options)
    for w in said:
        print(f"phasescrew: warning: {w.message}", file=stderr)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {args.robot!r} has no moving joint: nothing to diagnose")
    d = diagnose(chain, impl, settings=run_settings(args), options=options)
    names = list(args.quantity) if args.quantity else list(d.findings)
    if args.json:
        out = d.to_dict()
        if args.quantity:
            out["findings"] = {k: v for k, v in out["findings"].items() if k in names}
        print(json.dumps(jsonable(out), indent=2, allow_nan=False), file=stdout)
    else:
        print(render_text(d, args.quantity), file=stdout)
    unexplained = [k for k in names if (s := shown(d[k])) is not None and not s.explains]
    return 1 if unexplained else 0
