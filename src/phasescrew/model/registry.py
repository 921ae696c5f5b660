"""The robot registry: names that :func:`load_robot` accepts, and the URDF file behind each.

Two sources, both read-only package data:

* the paper's robots, shipped inside phasescrew as the package
  ``phasescrew.robots`` (the repository's top-level ``robots/`` folder,
  mapped by ``pyproject.toml``) and read through :mod:`importlib.resources`;
  the environment variable ``PHASESCREW_ROBOTS`` names another folder
  instead;
* every URDF that the installed ``example-robot-data`` package ships.

A name is a file stem; a stem shipped twice (``anymal``) is qualified by its
package folder (``anymal_b_simple_description/anymal``); ``ur3``, ``ur5``,
``ur10`` are short for ``ur3_robot`` etc.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib.resources
import sys
import os
from pathlib import Path

from ..errors import InvalidInputError, InvalidTypeError, RobotNotFoundError
from .record import Chain
from .load import load_urdf, load_xacro
from .formats import is_mjcf, is_xacro_path
from .options import LoadOptions

__all__ = ["robot_names", "robot_path", "load_robot", "resolve_robot", "closest_names", "portable_name", "bundled_robots_dir",
           "erd_robots_dir"]

_SHORT_NAMES = {"ur3": "ur3_robot", "ur5": "ur5_robot", "ur10": "ur10_robot"}


def bundled_robots_dir() -> Path:
    """The folder of the paper's robots: ``$PHASESCREW_ROBOTS``, else the package data ``phasescrew.robots``."""
    env = os.environ.get("PHASESCREW_ROBOTS")
    if env:
        return Path(env)
    return Path(str(importlib.resources.files("phasescrew.robots")))


def erd_robots_dir() -> Path | None:
    """example-robot-data's ``share/example-robot-data/robots`` folder, or ``None`` when it is not installed.

    The wheel puts it at ``cmeel.prefix/share/example-robot-data/robots`` beside its distribution's metadata in a
    ``sys.path`` folder (site-packages); that folder is looked for first (a few ``stat`` calls), then the
    distribution's own record (:mod:`importlib.metadata`, which costs a tenth of a fresh process's start-up).
    """
    rel = Path("cmeel.prefix", "share", "example-robot-data", "robots")
    for entry in sys.path:
        if entry and (Path(entry) / rel).is_dir() and any(Path(entry).glob("example_robot_data-*.dist-info")):
            return Path(entry) / rel
    import importlib.metadata
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    path = Path(str(dist.locate_file(str(rel))))
    return path if path.is_dir() else None


@functools.lru_cache(maxsize=None)
def _registry() -> dict[str, Path]:
    """Name -> URDF path. Stems that two packages share are qualified ``<package>/<stem>``."""
    found: dict[str, list[Path]] = {}
    repo = bundled_robots_dir()
    if repo.is_dir():
        for path in sorted(repo.glob("*.urdf")):
            found.setdefault(path.stem, []).append(path)
    erd = erd_robots_dir()
    if erd is not None:
        for path in sorted(erd.rglob("*.urdf")):
            found.setdefault(path.stem, []).append(path)
    out: dict[str, Path] = {}

    def qualified(path: Path) -> str:
        package = path.relative_to(erd).parts[0] if erd and erd in path.parents else "robots"
        return f"{package}/{path.stem}"

    for stem, paths in found.items():
        if len(paths) == 1 and stem not in _SHORT_NAMES:
            out[stem] = paths[0]
        else:
            for path in paths:
                out[qualified(path)] = path
    # The short names win over a file of the same stem (example-robot-data's ur3.urdf is
    # a xacro wrapper, reachable as ur_description/ur3).
    for short, full in _SHORT_NAMES.items():
        if full in out:
            out[short] = out[full]
    return out


def robot_names() -> list[str]:
    """Every name :func:`load_robot` accepts, sorted."""
    return sorted(_registry())


def robot_path(name: str) -> Path:
    """The URDF file behind a robot name; an unknown name's error suggests the closest names."""
    reg = _registry()
    if name in reg:
        return reg[name]
    qualified = [n for n in reg if n.endswith("/" + name)]
    if qualified:
        raise RobotNotFoundError(f"robot name {name!r} is ambiguous: use one of {', '.join(qualified)}")
    close = closest_names(name, list(reg))
    hint = f"; did you mean {', '.join(repr(n) for n in close)}?" if close else ""
    raise RobotNotFoundError(f"unknown robot {name!r}{hint} (see `phasescrew robots` for the list; a URDF or "
                             "xacro file, or a folder of them, is named by its path)")


def closest_names(name: str, names: list[str], n: int = 3) -> list[str]:
    """Up to ``n`` of ``names`` closest to ``name`` (difflib's ratio, case-insensitive; stems of qualified names
    count too), best first."""
    import difflib
    lowered = {full.lower(): full for full in sorted(names)}
    for full in sorted(names):                  # a qualified name's stem, where no name is that stem
        lowered.setdefault(full.rsplit("/", 1)[-1].lower(), full)
    hits = difflib.get_close_matches(name.lower(), list(lowered), n=n * 2, cutoff=0.6)
    return list(dict.fromkeys(lowered[h] for h in hits))[:n]


def portable_name(path: Path) -> str:
    """How a registry file is named in reports: no machine path.

    ``example-robot-data:<path inside its share folder>`` for example-robot-data's
    files, ``robots/<file>`` for the paper's robots, the path itself otherwise.
    """
    path = Path(path)
    erd = erd_robots_dir()
    if erd is not None and erd in path.parents:
        return f"example-robot-data:{path.relative_to(erd.parent).as_posix()}"
    if path.parent == bundled_robots_dir():
        return f"robots/{path.name}"
    return str(path)


def load_robot(name: str, *, options: LoadOptions | None = None, floating_base: bool | None = None,
               mimic: bool | None = None, strict: bool | None = None, gravity=None) -> Chain:
    """Load a robot by name: a URDF of ``robots/`` or of example-robot-data, by file stem.

    ``ur3``, ``ur5`` and ``ur10`` are short for ``ur3_robot`` etc. A stem
    shipped twice (``anymal``) must be qualified by its package folder,
    e.g. ``anymal_b_simple_description/anymal``. ``options`` and the keywords
    are :func:`~phasescrew.load_urdf`'s: a free joint ``root_joint`` at the
    root, mimic joints coupled to their masters.
    """
    opts = LoadOptions.of(options, floating_base=floating_base, mimic=mimic, strict=strict, gravity=gravity)
    path = robot_path(name)
    chain = load_urdf(path, options=opts, source_name=portable_name(path))
    return chain if chain.name == name else _renamed(chain, name)


def _renamed(chain: Chain, name: str) -> Chain:
    return dataclasses.replace(chain, name=name)


def resolve_robot(robot, *, options: LoadOptions | None = None, strict: bool | None = None,
                  floating_base: bool | None = None, mimic: bool | None = None) -> Chain:
    """A :class:`Chain` from a Chain, a robot name, a URDF or xacro path or URDF text.

    A string starting with ``<`` is URDF text; a path ending in ``.xacro`` is
    expanded with xacro (:func:`~phasescrew.model.load.load_xacro`); an
    existing file, or a string ending in ``.urdf``/``.xml`` that is not a robot
    name, is a path (a missing file raises :class:`~phasescrew.errors.URDFError`);
    anything else is a name for :func:`~phasescrew.load_robot`. ``options``
    and the keywords are passed to the loader; a Chain keeps the options it
    was loaded with (``floating_base=True`` for a Chain loaded without it is
    an :class:`~phasescrew.errors.InvalidInputError`).
    """
    opts = LoadOptions.of(options, strict=strict, floating_base=floating_base, mimic=mimic)
    if isinstance(robot, Chain):
        if opts.floating_base and not robot.floating_base:
            raise InvalidInputError(f"robot {robot.name!r} was loaded with a fixed base: load it with "
                                    "floating_base=True instead of passing floating_base=True with the Chain")
        return robot
    if isinstance(robot, os.PathLike):
        return load_xacro(robot, options=opts) if is_xacro_path(robot) else load_file(Path(robot), options=opts)
    if not isinstance(robot, str):
        raise InvalidTypeError(f"robot must be a Chain, a robot name, a URDF or MJCF path or text, got "
                               f"{type(robot).__name__}")
    text = robot.strip()
    if text.startswith("<"):
        return load_file(robot, options=opts)
    if text in robot_names():
        return load_robot(text, options=opts)
    if is_xacro_path(text):
        return load_xacro(text, options=opts)
    if os.path.isfile(text) or text.lower().endswith((".urdf", ".xml")):
        return load_file(Path(text), options=opts)
    return load_robot(text, options=opts)


def load_file(source, *, options: LoadOptions | None = None) -> Chain:
    """A URDF or an MJCF file (a path) or text, told apart by the root element (``<mujoco>``: MJCF, read by
    :func:`~phasescrew.model.load_mjcf`; anything else goes to :func:`~phasescrew.load_urdf`, which says
    what is wrong). An MJCF file declares its own free joints: ``floating_base=True`` is an
    :class:`~phasescrew.errors.InvalidInputError` for one; its ``<option gravity>`` is the chain's."""
    opts = LoadOptions.of(options)
    if not _looks_like_mjcf(source):
        return load_urdf(source, options=opts)
    if opts.floating_base:
        raise InvalidInputError(f"{source}: an MJCF file declares its free joints (<freejoint>): floating_base "
                                "does not apply to it")
    from .mjcf_build import load_mjcf        # the MJCF reader, imported by the first MJCF file (formats.py)
    return load_mjcf(source, strict=opts.strict, mimic=opts.mimic)


def _looks_like_mjcf(source) -> bool:
    if isinstance(source, str) and source.lstrip().startswith("<"):
        return is_mjcf(source)
    try:
        with open(source, "rb") as f:
            head = f.read(65536)
    except OSError:
        return False                          # load_urdf reports the file that cannot be read
    return is_mjcf(head.decode("utf-8", "replace"))
