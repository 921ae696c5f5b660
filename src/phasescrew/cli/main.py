"""The ``phasescrew`` command line: ``main(argv) -> int``.

Subcommands live in :mod:`phasescrew.cli` (one module each, exposing
``add_arguments(parser)`` and ``run(args, stdout, stderr) -> int``).

Exit codes (:data:`EXIT_CODES`): 0 agreement (every checked quantity passes); 1 disagreement (a quantity over
its tolerance, or its function raised); 2 usage or input error (bad option, missing file, unloadable URDF,
unimportable implementation: a :class:`~phasescrew.PhasescrewError` or an ``OSError``), with a one-line message
and no traceback, and a bare ``phasescrew`` (its help, on stderr); 3 internal error (an exception that is not a
:class:`~phasescrew.PhasescrewError`: a bug, shown with its traceback and a line saying so); 130 interrupted
(Ctrl-C), 143 terminated (SIGTERM), 129 hung up (SIGHUP), leaving no partial files and no worker processes.

``--quiet`` (``-q``) prints nothing on stdout and only errors on stderr; ``--verbose`` (``-v``, twice for
debug) shows the library's :mod:`logging` messages (logger ``phasescrew``) on stderr.
"""

from __future__ import annotations

import argparse
import importlib
import io
import logging
import sys
import traceback

from .._version import __version__
from ..errors import PhasescrewError

__all__ = ["main", "build_parser", "check_environment", "COMMANDS", "EXIT_CODES"]

#: The exit codes of every subcommand, documented in docs/cli.md and tested in tests/cli/test_exit_codes.py.
EXIT_CODES = {
    0: "agreement: every checked quantity passes",
    1: "disagreement: a quantity exceeds its tolerance or its function raised",
    2: "usage or input error (bad option, unknown robot, unloadable URDF, unimportable implementation)",
    3: "internal error: a bug in phasescrew (the traceback is printed)",
    129: "hung up (SIGHUP)",
    130: "interrupted (SIGINT, Ctrl-C)",
    143: "terminated (SIGTERM)",
}

COMMANDS = {
    "robots": ("phasescrew.cli.robots", "list every robot name load_robot accepts, with its dof"),
    "validate": ("phasescrew.cli.validate", "check an implementation against Pinocchio and write reports"),
    "conformance": ("phasescrew.cli.conformance", "every peer engine (Drake, MuJoCo, ...) and phasescrew's own "
                                                  "against Pinocchio on every robot: the conformance matrix"),
    "diagnose": ("phasescrew.cli.diagnose", "why an implementation disagrees with Pinocchio: localization and "
                 "ranked causes"),
    "reduce": ("phasescrew.cli.reduce", "cut a disagreement down to a minimal reproducer for the peer's maintainers: "
               "reduced.urdf, reproduce.py, REPORT.md"),
    "paper": ("phasescrew.cli.paper", "the paper's verdict: every formula as printed, controllers, bound"),
    "bench": ("phasescrew.cli.bench", "time the engine against Pinocchio, side by side"),
    "warm-up": ("phasescrew.cli.warm_up", "compile every compiled kernel into the disk cache (for images and CI "
                                         "caches)"),
}


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2, no usage dump
        raise _UsageError(f"{self.prog}: error: {message}")


class _UsageError(Exception):
    pass


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="phasescrew", description="Screw-theory robot dynamics, checked against Pinocchio.")
    parser.add_argument("--version", action="version", version=f"phasescrew {__version__}")
    _add_verbosity(parser, None)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        _add_verbosity(p, argparse.SUPPRESS)        # after the command too; SUPPRESS keeps the one given before
        mod = importlib.import_module(module)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _add_verbosity(parser: argparse.ArgumentParser, default) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("-q", "--quiet", action="store_true", default=default if default is not None else False,
                       help="print nothing but errors")
    group.add_argument("-v", "--verbose", action="count", default=default if default is not None else 0,
                       help="show the library's log messages on stderr (twice: debug)")


class _Verbosity:
    """Route the ``phasescrew`` logger to stderr at the level ``--quiet``/``--verbose`` ask for, while a run lasts."""

    def __init__(self, stderr, quiet: bool, verbose: int):
        if quiet:
            self.level = logging.ERROR
        else:
            self.level = (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
        self.handler = logging.StreamHandler(stderr)
        self.handler.setFormatter(logging.Formatter("phasescrew: %(levelname)s: %(message)s"))
        self.logger = logging.getLogger("phasescrew")

    def __enter__(self):
        self.old = self.logger.level, self.logger.propagate
        self.handler.setLevel(self.level)
        self.logger.addHandler(self.handler)
        self.logger.setLevel(self.level)
        self.logger.propagate = False
        return self

    def __exit__(self, *exc):
        self.logger.removeHandler(self.handler)
        self.logger.setLevel(self.old[0])
        self.logger.propagate = self.old[1]
        return False


def check_environment(environ=None) -> None:
    """Every ``PHASESCREW_*`` environment variable checked before any work (:class:`PhasescrewError`, one line
    naming the variable and what it may be): a typo or a bad value is exit 2, not a run of failed quantities."""
    import os
    from pathlib import Path
    env = os.environ if environ is None else environ
    allowed = {
        "PHASESCREW_BACKEND": "'auto', 'compiled' or 'numpy'",
        "PHASESCREW_NUM_THREADS": "a positive integer (threads per compiled call)",
        "PHASESCREW_CACHE_DIR": "a folder for the compiled kernels' cache (created if missing: not below a file, "
                                "not a link that leads nowhere)",
        "PHASESCREW_ROBOTS": "an existing folder of robot URDFs",
    }
    for name in sorted(k for k in env if k.startswith("PHASESCREW_")):
        raw = env[name].strip()
        if name not in allowed:
            raise PhasescrewError(f"unknown environment variable {name}; phasescrew reads "
                                  f"{', '.join(sorted(allowed))}")
        if not raw:
            continue                                    # empty: the default, as the library reads it
        if name == "PHASESCREW_BACKEND":
            ok = raw in ("auto", "compiled", "numpy")
        elif name == "PHASESCREW_NUM_THREADS":
            ok = raw.isdigit() and int(raw) >= 1
        elif name == "PHASESCREW_CACHE_DIR":
            path = Path(raw).expanduser()
            probe = path
            while not os.path.lexists(probe) and probe != probe.parent:
                probe = probe.parent                   # the nearest part that exists must be a folder
            ok = probe.is_dir() and not (os.path.islink(path) and not path.exists())   # no link to nothing
        else:
            ok = Path(raw).expanduser().is_dir()
        if not ok:
            raise PhasescrewError(f"environment variable {name}={env[name]!r} is not valid: it must be "
                                  f"{allowed[name]}")


def _main(argv=None, *, stdout=None, stderr=None) -> int:
    stdout = stdout if stdout is not None else sys.stdout
    stderr = stderr if stderr is not None else sys.stderr
    try:
        check_environment()
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:          # --help, --version
            return int(exc.code or 0)
        if not getattr(args, "_run", None):       # a bare `phasescrew`: a usage error
            parser.print_help(stderr)
            return 2
        quiet, verbose = bool(getattr(args, "quiet", False)), int(getattr(args, "verbose", 0) or 0)
        with _Verbosity(stderr, quiet, verbose):
            return int(args._run(args, io.StringIO() if quiet else stdout, stderr))
    except KeyboardInterrupt as exc:
        from .._proc.signals import interrupt_exit_code, signal_name
        code = interrupt_exit_code(exc)
        print(f"phasescrew: interrupted ({signal_name(code - 128)})", file=stderr)
        return code
    except BrokenPipeError:             # `phasescrew robots | head`: the reader left; not an error of ours
        try:
            import os
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return 0
    except _UsageError as exc:
        print(str(exc), file=stderr)
        return 2
    except (PhasescrewError, OSError) as exc:
        msg = " ".join(str(exc).split())
        print(f"phasescrew: error: {msg}", file=stderr)
        return 2
    except Exception:  # noqa: BLE001 - not bad input: a defect of phasescrew, shown in full
        traceback.print_exc(file=stderr)
        print("phasescrew: internal error (the traceback above is a bug in phasescrew, not a problem with "
              "your input; please report it)", file=stderr)
        return 3


def main(argv=None, *, stdout=None, stderr=None) -> int:
    """Run the CLI; return the exit code (never raises for bad input).

    SIGTERM and SIGHUP are handled like Ctrl-C while it runs (exit ``128 +
    signal``: 130 for SIGINT, 143 for SIGTERM), so an interrupted run leaves
    no partial file and no worker process.
    """
    from .._proc.signals import termination_as_interrupt
    with termination_as_interrupt():
        return _main(argv, stdout=stdout, stderr=stderr)


def entry() -> None:  # console script
    from .._io import TEXT_ERRORS
    for stream in (sys.stdout, sys.stderr):         # a lone surrogate in a message is printed as its escape
        try:
            stream.reconfigure(errors=TEXT_ERRORS)  # type: ignore[union-attr]
        except (AttributeError, ValueError, OSError):
            pass
    code = main()
    # The run is over (its files written, its workers gone): a signal from now on, while the interpreter shuts
    # down (a tenth of a second with numba loaded), must not turn it into a death by that signal.
    import signal
    for s in (signal.SIGINT, getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)):
        if s is not None:
            signal.signal(s, signal.SIG_IGN)
    # Nor need the shutdown walk every object the run left (numba's, matplotlib's, Pinocchio's bindings, about
    # 2e5 of them) in the cyclic collector's passes over the module teardown: measured 0.2 s after a small run,
    # 0.5 s after ``validate xarm7 --samples 100000 --jobs 2`` (0.1 s with them frozen), serial time at the end
    # of every command. Frozen objects are still freed when their references go; only the cycles among them are
    # left to the process's exit. The atexit handlers (the temporary folders' finalizers among them) still run.
    import gc
    gc.disable()
    gc.freeze()
    sys.exit(code)
