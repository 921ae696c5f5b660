"""The model layer: the URDF parser, the immutable :class:`Chain` and the robot registry.

Imports :mod:`phasescrew.algebra` and :mod:`phasescrew.errors` only.
"""

from .chain import DEFAULT_GRAVITY, Chain, build_chain, load_urdf, load_xacro, rpy_matrix, spatial_inertia
from .options import LoadOptions
from .registry import load_robot, robot_names, robot_path
from .urdf import URDFModel, parse_urdf

__all__ = ["Chain", "LoadOptions", "build_chain", "load_urdf", "load_xacro", "load_robot", "robot_names", "robot_path", "rpy_matrix",
           "spatial_inertia", "DEFAULT_GRAVITY", "URDFModel", "parse_urdf"]
