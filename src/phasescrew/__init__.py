"""phasescrew: screw-theory / geometric-algebra robot dynamics in phase space, checked against Pinocchio.

The engine implements the formulas of the paper (``shared/paper.txt``):
screws from GA (eq. 24), current screws (26), twists (27), world inertias
(32), momentum co-screws (33), kinetic/potential energy (35-36), the
dynamics (41) and Hamilton's equations (46-48), batched over leading axes.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version as _version

from . import ga, screw
from .chain import Chain, RobotNotFoundError, build_chain, load_robot, load_urdf, robot_names, robot_path
from .dynamics import (
    coriolis_matrix, current_screws, dH_dp, dH_dq, gravity_coscrews, gravity_torque, hamiltonian,
    inverse_dynamics, kinetic_energy, link_inertias, link_poses, link_twists, mass_matrix, momentum,
    momentum_coscrews, momentum_rate, potential_energy, space_jacobian,
)
from .compare import Report, validate
from .errors import PhasescrewError, SingularMassMatrixError, URDFError, URDFWarning

try:
    __version__ = _version("phasescrew")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = [
    "Chain", "load_urdf", "load_robot", "robot_names", "robot_path", "build_chain",
    "URDFError", "URDFWarning", "SingularMassMatrixError", "RobotNotFoundError", "PhasescrewError",
    "space_jacobian", "current_screws", "link_poses", "link_twists", "link_inertias",
    "momentum_coscrews", "gravity_coscrews",
    "mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "kinetic_energy",
    "potential_energy", "momentum", "hamiltonian", "dH_dp", "dH_dq", "momentum_rate",
    "validate", "Report",
    "ga", "screw", "__version__",
]
