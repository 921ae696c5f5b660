"""The model layer: the URDF and MJCF readers, the immutable :class:`Chain` and the robot registry.

Imports :mod:`phasescrew.algebra` and :mod:`phasescrew.errors` only.
"""

from .record import ARMATURE_SETTINGS, DEFAULT_GRAVITY, Chain, with_armature
from .build import build_chain
from .load import load_urdf, load_xacro
from .mjcf_build import load_mjcf
from .frames import rpy_matrix, spatial_inertia
from ._source import read_source
from .options import LoadOptions
from .registry import load_file, load_robot, robot_names, robot_path
from .urdf import URDFModel, parse_urdf

__all__ = ["Chain", "LoadOptions", "build_chain", "load_urdf", "load_xacro", "load_mjcf", "load_file", "with_armature",
           "ARMATURE_SETTINGS", "load_robot", "robot_names", "robot_path", "rpy_matrix", "spatial_inertia",
           "DEFAULT_GRAVITY", "URDFModel", "parse_urdf", "read_source"]
