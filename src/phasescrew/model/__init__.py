"""The model layer: the URDF and MJCF readers, the immutable :class:`Chain` and the robot registry.

Imports :mod:`phasescrew.algebra` and :mod:`phasescrew.errors` only. The MJCF reader (:func:`load_mjcf`,
:mod:`.mjcf_build`) is imported on first use (PEP 562), as :func:`load_robot` imports it on the first MJCF
file: a process reading only URDF files never pays its import (:mod:`.formats`).
"""

from typing import TYPE_CHECKING

from .record import ARMATURE_SETTINGS, DEFAULT_GRAVITY, Chain, with_armature
from .build import build_chain
from .load import load_urdf, load_xacro
from .frames import rpy_matrix, spatial_inertia
from ._source import read_source
from .options import LoadOptions
from .registry import load_file, load_robot, robot_names, robot_path
from .urdf import URDFModel, parse_urdf

__all__ = ["Chain", "LoadOptions", "build_chain", "load_urdf", "load_xacro", "load_mjcf", "load_file", "with_armature",
           "ARMATURE_SETTINGS", "load_robot", "robot_names", "robot_path", "rpy_matrix", "spatial_inertia",
           "DEFAULT_GRAVITY", "URDFModel", "parse_urdf", "read_source"]

if TYPE_CHECKING:
    from .mjcf_build import load_mjcf


def __getattr__(name: str):
    if name == "load_mjcf":
        from .mjcf_build import load_mjcf
        globals()[name] = load_mjcf
        return load_mjcf
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | {"load_mjcf"})
