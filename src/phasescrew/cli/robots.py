"""``phasescrew robots``: every name :func:`~phasescrew.load_robot` accepts, with its dof."""
from __future__ import annotations

import warnings


def add_arguments(parser) -> None:
    parser.add_argument("--names-only", action="store_true", help="print the names alone")


def run(args, stdout, stderr) -> int:
    from ..errors import URDFError
    from ..model.registry import load_robot, robot_names, robot_path
    rows = []
    for name in robot_names():
        if args.names_only:
            rows.append((name, "", ""))
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                dof = str(load_robot(name).dof)
        except URDFError as exc:
            dof = "-  (" + exc.reason + ")"
        rows.append((name, dof, str(robot_path(name))))
    width = max(len(r[0]) for r in rows)
    for name, dof, _path in rows:
        print(f"{name:<{width}}  {dof}" if dof else name, file=stdout)
    return 0
