"""One module per CLI subcommand: ``add_arguments(parser)`` and ``run(args, stdout, stderr) -> int``.

Also the option types the subcommands share (an ``argparse`` error, so exit code 2 with one line).
"""

from __future__ import annotations

import argparse
import errno
import math
import os
from pathlib import Path

from ..errors import InvalidInputError


def _integer(text: str, minimum: int, what: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}") from None
    if n < minimum:
        raise argparse.ArgumentTypeError(f"expected a {what} integer, got {text!r}")
    return n


def positive_int(text: str) -> int:
    """``int >= 1`` (``--samples``, ``--jobs``)."""
    return _integer(text, 1, "positive")


def non_negative_int(text: str) -> int:
    """``int >= 0`` (``--seed``)."""
    return _integer(text, 0, "non-negative")


def finite_non_negative(text: str) -> float:
    """A finite ``float >= 0`` (``--tolerance``)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(x) and x >= 0):
        raise argparse.ArgumentTypeError(f"expected a finite number >= 0, got {text!r}")
    return x


def output_folder(path) -> Path:
    """``--out``, checked before any work: a writable folder, or one that can be made.

    An existing path must be a folder we can write into; a missing one needs
    its nearest existing ancestor to be a writable folder (nothing is created
    here, so bad input leaves no trace). Raises
    :class:`~phasescrew.errors.InvalidInputError` naming the path and the cause
    (exit code 2), so that a run never computes for minutes and then fails to
    write.
    """
    out = Path(path)
    _no_dangling_link(out, "--out")
    if out.exists():
        if not out.is_dir():
            raise InvalidInputError(f"--out {str(path)!r} is not a folder")
        probe_dir = out
    else:
        probe_dir = out.absolute().parent
        while not probe_dir.exists():
            probe_dir = probe_dir.parent
        if not probe_dir.is_dir():
            raise InvalidInputError(f"--out {str(path)!r} cannot be made: {str(probe_dir)!r} is not a folder")
    if not os.access(probe_dir, os.W_OK | os.X_OK):
        raise InvalidInputError(f"--out {str(path)!r} cannot be written: no write permission in {str(probe_dir)!r}")
    return out


def _no_dangling_link(path: Path, what: str) -> None:
    """:class:`InvalidInputError` for a symbolic link that leads nowhere: a loop, or a missing target."""
    if os.path.islink(path) and not path.exists():
        try:
            path.resolve(strict=True)
            reason = "its target does not exist"
        except RuntimeError:
            reason = "a loop of symbolic links"
        except OSError as exc:
            reason = "a loop of symbolic links" if exc.errno == errno.ELOOP else "its target does not exist"
        raise InvalidInputError(f"{what} {str(path)!r} is a symbolic link that leads nowhere ({reason})")


def output_file(path, what: str) -> Path:
    """A file the run will write (``--junit-xml``, ``GITHUB_STEP_SUMMARY``), checked before any work like
    :func:`output_folder`: not a folder, not a link that leads nowhere, writable, or creatable in a writable
    folder. Raises :class:`~phasescrew.errors.InvalidInputError` naming ``what``, the path and the cause."""
    target = Path(path)
    if not str(path).strip():
        raise InvalidInputError(f"{what} is empty: it must name a file")
    _no_dangling_link(target, what)
    if target.is_dir():
        raise InvalidInputError(f"{what} {str(path)!r} is a folder: it must name a file")
    if target.exists():
        if not target.is_file():
            raise InvalidInputError(f"{what} {str(path)!r} is not a regular file")
        if not os.access(target, os.W_OK):
            raise InvalidInputError(f"{what} {str(path)!r} cannot be written: no write permission")
        return target
    probe = target.absolute().parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise InvalidInputError(f"{what} {str(path)!r} cannot be made: {str(probe)!r} is not a folder")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise InvalidInputError(f"{what} {str(path)!r} cannot be written: no write permission in {str(probe)!r}")
    return target


def tracked_files(folder, *, recursive: bool = True, names=None) -> list[str]:
    """The files under ``folder`` (or just the ``names`` in it) that git tracks, when ``folder`` lies in a git
    checkout and git is installed; else none. Relative to ``folder``, at most 5."""
    import shutil
    import subprocess
    folder = Path(folder).absolute()
    probe = folder
    while not probe.is_dir() and probe != probe.parent:
        probe = probe.parent
    if shutil.which("git") is None:
        return []
    specs = [str(folder / n) for n in names] if names is not None else [str(folder)]
    try:
        run = subprocess.run(["git", "-C", str(probe), "ls-files", "-z", "--full-name", "--", *specs],
                             capture_output=True, timeout=30)
        top = subprocess.run(["git", "-C", str(probe), "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, timeout=30)
    except (OSError, subprocess.SubprocessError):
        return []
    if run.returncode != 0 or top.returncode != 0:
        return []                                     # not a checkout
    root = Path(top.stdout.strip())
    found = []
    for rel in run.stdout.decode("utf-8", "replace").split("\0"):
        if not rel:
            continue
        path = root / rel
        if recursive or path.parent == folder:
            found.append(os.path.relpath(path, folder))
    return sorted(found)[:5]


def default_output(args, default: str, command: str, *, recursive: bool = True, names=None) -> Path:
    """``--out`` as given, or ``default`` when it was not given: then it must not overwrite (or remove) files
    that git tracks (the committed reports in this checkout's ``reports/``), an
    :class:`~phasescrew.errors.InvalidInputError` (exit 2) before any work naming them. An ``--out`` given
    explicitly, the default's path included, writes there (``tools/regenerate_reports.py`` regenerates the
    committed reports so)."""
    if args.out is not None:
        return Path(args.out)
    tracked = tracked_files(default, recursive=recursive, names=names)
    if tracked:
        raise InvalidInputError(
            f"phasescrew {command} writes into {default}/ by default, which holds files tracked by git "
            f"({', '.join(tracked)}{', ...' if len(tracked) == 5 else ''}): give --out explicitly: another folder, "
            f"or --out {default} to regenerate the committed reports (tools/regenerate_reports.py)")
    return Path(default)


def positive_float(text: str) -> float:
    """A finite ``float > 0`` (``--timeout``)."""
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(x) and x > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return x


def add_model_arguments(parser, who: str = "each robot") -> None:
    """``--floating-base``, ``--mimic``, ``--armature``, ``--package-path``, ``--xacro-arg``: the loader's options
    (``validate``, ``conformance``, ``diagnose``)."""
    parser.add_argument("--floating-base", action="store_true",
                        help="put a free joint (root_joint) between the world and each robot's root link and "
                             f"compare {who} with Pinocchio's free-flyer model")
    parser.add_argument("--mimic", action="store_true",
                        help="couple <mimic> joints to their masters (Pinocchio's mimic=True) instead of "
                             "treating them as independent joints (MJCF: linear joint equalities)")
    parser.add_argument("--armature", choices=("zero", "model"), default="zero",
                        help="zero (default): no armature, as a URDF; model: the model's joint armature (MJCF) "
                             "in M, in the engine and in the reference (Pinocchio's model.armature)")
    parser.add_argument("--package-path", action="append", default=[], metavar="DIR",
                        help="xacro: a folder holding ROS packages, searched for $(find pkg) and package://pkg "
                             "(repeatable; searched before ROS_PACKAGE_PATH, then the folders above the xacro file)")
    parser.add_argument("--xacro-arg", action="append", default=[], type=xacro_arg, metavar="NAME:=VALUE",
                        help="xacro: the value of $(arg NAME) (repeatable)")


def xacro_arg(text: str) -> tuple[str, str]:
    """``--xacro-arg NAME:=VALUE`` as ``(name, value)`` (argparse type: a bad one is exit 2)."""
    import argparse

    from ..errors import InvalidInputError
    from ..model.options import parse_xacro_arg
    try:
        return parse_xacro_arg(text)
    except InvalidInputError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def load_options(args):
    """The :class:`~phasescrew.model.options.LoadOptions` of the model arguments (and ``--strict``, if any)."""
    from ..model.options import LoadOptions
    return LoadOptions(floating_base=bool(args.floating_base), mimic=bool(args.mimic),
                       strict=bool(getattr(args, "strict", False)), package_paths=tuple(args.package_path),
                       xacro_args=tuple(args.xacro_arg))


def run_settings(args):
    """The :class:`~phasescrew.compare.RunSettings` of a command's arguments (``--samples``, ``--seed``,
    ``--tolerance``, ``--derivative-samples``, ``--isolate``/``--timeout``, ``--frames``, ``--armature``; those a
    command does not have take the defaults). ``--timeout`` implies ``--isolate``."""
    from ..compare.settings import RunSettings
    timeout = getattr(args, "timeout", None)
    return RunSettings(samples=args.samples, seed=args.seed, tolerance=args.tolerance,
                       derivative_samples=getattr(args, "derivative_samples", None),
                       isolate=bool(getattr(args, "isolate", False) or timeout), timeout=timeout,
                       frames=getattr(args, "frames", None), armature=getattr(args, "armature", None))


def add_dask_timeout(parser) -> None:
    """``--dask-timeout SECONDS``: how long ``--dask`` waits to reach the scheduler and to see a worker."""
    from .._proc.jobs import DASK_TIMEOUT
    parser.add_argument("--dask-timeout", type=positive_float, default=DASK_TIMEOUT, metavar="SECONDS",
                        help=f"with --dask: seconds to reach the scheduler and to see one of its workers before "
                             f"giving up with exit 2 (default {DASK_TIMEOUT:g})")


def frame_names(text: str) -> tuple[str, ...]:
    """``--frames NAME,...``: URDF link (or joint) names, comma-separated, each at most once (the frame-level
    quantities' frame set; checked against each robot when it is loaded)."""
    names = tuple(dict.fromkeys(n.strip() for n in str(text).split(",") if n.strip()))
    if not names:
        raise argparse.ArgumentTypeError(f"expected frame names separated by commas, got {text!r}")
    return names


def add_frames_argument(parser, who: str = "each robot") -> None:
    """``--frames NAME,...``: the frames the frame-level quantities are compared on (``validate``, ``conformance``,
    ``diagnose``)."""
    parser.add_argument("--frames", type=frame_names, default=None, metavar="NAME,...",
                        help="the frames (URDF links; a joint names its child link) of the frame-level quantities "
                             f"(frame_poses, frame_jacobian_*, ...) for {who} (default: the root link and every "
                             "leaf link)")
