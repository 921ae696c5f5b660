"""How a robot description is loaded: :class:`LoadOptions`, checked once, at construction.

:func:`~phasescrew.load_urdf`, :func:`~phasescrew.load_xacro` and :func:`~phasescrew.load_robot` take
``options=LoadOptions(...)``; their keyword arguments (``floating_base=True``, ...) are a thin front that
builds or amends one (:meth:`LoadOptions.of`).
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInputError, InvalidTypeError
from .record import DEFAULT_GRAVITY

__all__ = ["LoadOptions", "parse_xacro_arg"]


def parse_xacro_arg(text: str) -> tuple[str, str]:
    """``"name:=value"`` (the xacro command line's spelling) as ``(name, value)``."""
    if not isinstance(text, str) or ":=" not in text:
        raise InvalidInputError(f"a xacro argument is written name:=value, got {text!r}")
    name, _, value = text.partition(":=")
    return _arg_name(name.strip()), value


def _arg_name(name: str) -> str:
    if not name or not all(c.isalnum() or c in "_-." for c in name):
        raise InvalidInputError(f"xacro argument name {name!r} is not a name (letters, digits, '_', '-', '.')")
    return name


@dataclass(frozen=True)
class LoadOptions:
    """The options of a load, each checked here (an :class:`~phasescrew.errors.InvalidInputError` otherwise).

    ``floating_base``: a free joint ``root_joint`` between the world and the root link (Pinocchio's
    ``JointModelFreeFlyer``). ``mimic``: ``<mimic>`` joints coupled to their masters (Pinocchio's
    ``mimic=True``; default: independent joints, with a warning). ``strict``: the loader's warnings are
    errors. ``gravity``: three finite numbers, m/s^2, world frame. ``package_paths``: folders searched for
    ROS packages (``$(find pkg)``, ``package://pkg/...`` in xacro), before ``ROS_PACKAGE_PATH``.
    ``xacro_args``: the values of ``$(arg name)``, as ``(name, value)`` pairs (a mapping, or
    ``"name:=value"`` strings, are accepted and converted).
    """

    floating_base: bool = False
    mimic: bool = False
    strict: bool = False
    gravity: tuple[float, float, float] = DEFAULT_GRAVITY
    package_paths: tuple[str, ...] = ()
    xacro_args: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        for name in ("floating_base", "mimic", "strict"):
            if not isinstance(getattr(self, name), (bool, int)) or getattr(self, name) not in (0, 1):
                raise InvalidTypeError(f"LoadOptions.{name} must be True or False, got {getattr(self, name)!r}")
            object.__setattr__(self, name, bool(getattr(self, name)))
        object.__setattr__(self, "gravity", _gravity(self.gravity))
        object.__setattr__(self, "package_paths", _paths(self.package_paths))
        object.__setattr__(self, "xacro_args", _xacro_args(self.xacro_args))

    @classmethod
    def of(cls, options: LoadOptions | None = None, **keywords) -> LoadOptions:
        """``options`` (default ``LoadOptions()``) with the keywords given (not ``None``) replaced."""
        if options is not None and not isinstance(options, LoadOptions):
            raise InvalidTypeError(f"options must be a LoadOptions, got {type(options).__name__}")
        unknown = set(keywords) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise InvalidTypeError(f"unknown load option(s) {', '.join(sorted(unknown))}")
        given = {k: v for k, v in keywords.items() if v is not None}
        base = options if options is not None else cls()
        return dataclasses.replace(base, **given) if given else base

    @property
    def xacro_mappings(self) -> dict[str, str]:
        """``{name: value}`` of :attr:`xacro_args` (the later of two equal names wins, as on xacro's command line)."""
        return dict(self.xacro_args)


def _gravity(value) -> tuple[float, float, float]:
    try:
        g = np.asarray(value, dtype=float).reshape(3)
    except (TypeError, ValueError):
        raise InvalidInputError(f"gravity must be 3 finite numbers, got {value!r}") from None
    if not np.all(np.isfinite(g)):
        raise InvalidInputError(f"gravity must be 3 finite numbers, got {value!r}")
    return (float(g[0]), float(g[1]), float(g[2]))


def _paths(value) -> tuple[str, ...]:
    if isinstance(value, (str, os.PathLike)):
        value = (value,)
    try:
        paths = tuple(os.fspath(p) for p in value)
    except TypeError:
        raise InvalidTypeError(f"package_paths must be folders (paths), got {value!r}") from None
    if any(not p for p in paths):
        raise InvalidInputError("package_paths holds an empty path")
    return paths


def _xacro_args(value) -> tuple[tuple[str, str], ...]:
    if isinstance(value, Mapping):
        pairs: Iterable = value.items()
    elif isinstance(value, str):
        pairs = (value,)
    else:
        pairs = value
    out = []
    try:
        for item in pairs:
            if isinstance(item, str):
                out.append(parse_xacro_arg(item))
            else:
                name, text = item
                if not isinstance(text, str):
                    raise InvalidTypeError(f"xacro argument {name!r}: its value must be text, got {text!r}")
                out.append((_arg_name(str(name)), text))
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InvalidInputError):
            raise
        raise InvalidTypeError(f"xacro_args must be a mapping or name:=value texts, got {value!r}") from None
    return tuple(out)
