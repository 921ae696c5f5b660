"""phasescrew: screw-theory / geometric-algebra robot dynamics in phase space, checked against Pinocchio.

The engine implements the formulas of the paper (*Phase-Space Modeling and
Control of Robots in the Screw Theory Framework Using Geometric Algebra*,
MDPI, 2023): screws from GA (eq. 24), current screws (26), twists (27),
world inertias (32), momentum co-screws (33), kinetic/potential energy
(35-36), the dynamics (41) and Hamilton's equations (46-48), batched over
leading axes.

Layers, each importing only those below it: :mod:`.algebra`, :mod:`.model`,
:mod:`.engine`, :mod:`.reference`, then :mod:`.report`, :mod:`.diagnosis` and
:mod:`.compare` beside :mod:`.paper` (which imports none of them), :mod:`.bench`,
:mod:`.testing` and :mod:`.cli` on top (docs/architecture.md has the table).
"""

from __future__ import annotations

from ._version import __version__
from .algebra import ga, screw
from .engine import (BACKENDS, CLASSICAL, LOCAL, LOCAL_WORLD_ALIGNED, SPATIAL, WORLD, AccelerationKind, M_inv,
                     ReferenceFrame, bias_force, center_of_mass, centroidal_derivatives, centroidal_momentum,
                     centroidal_momentum_matrix, centroidal_momentum_rate, com_jacobian, coriolis_matrix, current_screws,
                     dFD_dq, dFD_dv, dg_dq, dh_dq, dH_dp, dH_dq, dhdot_da, dhdot_dq, dhdot_dv, dM_dq, dpdot_dp, dpdot_dq,
                     dtau_dq, dtau_dv, forward_dynamics, forward_dynamics_derivatives, frame_acceleration,
                     frame_jacobian, frame_jacobian_dot_v, frame_poses, frame_velocity, get_backend, gravity_coscrews,
                     gravity_torque, gravity_torque_derivative, hamiltonian, integrate, inverse_dynamics,
                     inverse_dynamics_derivatives, kinetic_energy, link_inertias, link_poses, link_twists, mass_matrix,
                     mass_matrix_derivative, momentum, momentum_coscrews, momentum_rate, momentum_rate_derivatives,
                     neutral_configuration, num_threads, phase_flow_jacobian, potential_energy, prepare_to_fork,
                     set_backend, set_num_threads, space_jacobian, total_momentum, use_backend, warm_up)
from .errors import PhasescrewError, RobotNotFoundError, SingularMassMatrixError, URDFError, URDFWarning
from .model import Chain, LoadOptions, build_chain, load_robot, load_urdf, load_xacro, robot_names, \
    robot_path, with_armature

__all__ = [
    "Chain", "LoadOptions", "load_urdf", "load_xacro", "load_mjcf", "load_robot", "robot_names", "robot_path",
    "build_chain", "with_armature",
    "URDFError", "URDFWarning", "SingularMassMatrixError", "RobotNotFoundError", "PhasescrewError",
    "space_jacobian", "current_screws", "link_poses", "link_twists", "link_inertias",
    "momentum_coscrews", "gravity_coscrews",
    "mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "bias_force", "forward_dynamics",
    "kinetic_energy", "potential_energy", "momentum", "hamiltonian", "dH_dp", "dH_dq", "momentum_rate",
    "total_momentum", "neutral_configuration", "integrate",
    "frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
    "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum", "centroidal_momentum_rate",
    "centroidal_derivatives", "ReferenceFrame", "AccelerationKind", "LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED",
    "SPATIAL", "CLASSICAL",
    # the derivatives: the bundles (several at once) and each quantity under its registry name
    "inverse_dynamics_derivatives", "gravity_torque_derivative", "mass_matrix_derivative",
    "forward_dynamics_derivatives", "momentum_rate_derivatives", "phase_flow_jacobian",
    "dtau_dq", "dtau_dv", "dg_dq", "dM_dq", "dFD_dq", "dFD_dv", "M_inv", "dpdot_dq", "dpdot_dp", "dh_dq", "dhdot_dq",
    "dhdot_dv", "dhdot_da",
    # which backend computes, its threads, the kernels loaded once
    "BACKENDS", "get_backend", "set_backend", "use_backend", "num_threads", "set_num_threads", "warm_up",
    "prepare_to_fork",
    "validate", "Report", "Implementation", "diagnose", "Diagnosis", "RunSettings",
    "ga", "screw", "__version__",
]

#: The comparison's names and the MJCF reader, imported on first use (PEP 562): ``import phasescrew`` for the engine
#: alone stays cheap (the comparison, the reports, the diagnosis and their imports are a third of the package's
#: import time; the MJCF reader an eighth of what remains).
_LAZY = {"load_mjcf": "model", "validate": "compare", "Report": "report", "Implementation": "compare",
         "diagnose": "compare", "Diagnosis": "diagnosis", "RunSettings": "compare"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

