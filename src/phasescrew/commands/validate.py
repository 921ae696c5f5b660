"""``phasescrew validate``: not implemented yet."""
from __future__ import annotations


def add_arguments(parser) -> None:
    pass


def run(args, stdout, stderr) -> int:
    print("phasescrew validate: not implemented yet", file=stderr)
    return 2
