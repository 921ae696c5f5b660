"""Command-line interface (stub: ``--version`` and ``robots``)."""
from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    from . import __version__, load_robot, robot_names
    parser = argparse.ArgumentParser(prog="phasescrew")
    parser.add_argument("--version", action="version", version=f"phasescrew {__version__}")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("robots", help="list the robot names load_robot accepts, with their dof")
    args = parser.parse_args(argv)
    if args.command == "robots":
        for name in robot_names():
            try:
                import warnings
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    dof = str(load_robot(name).dof)
            except Exception as exc:  # noqa: BLE001
                dof = f"(cannot load: {exc})"
            print(f"{name}\t{dof}")
        return 0
    parser.print_help()
    return 0


def entry() -> None:
    sys.exit(main())
