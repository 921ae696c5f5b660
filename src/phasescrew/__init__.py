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
from .engine import (bias_force, coriolis_matrix, current_screws, dH_dp, dH_dq, forward_dynamics, gravity_coscrews,
                     gravity_torque, hamiltonian, integrate, inverse_dynamics, kinetic_energy, link_inertias, link_poses,
                     link_twists, mass_matrix, momentum, momentum_coscrews, momentum_rate, neutral_configuration,
                     potential_energy, space_jacobian, total_momentum)
from .errors import PhasescrewError, RobotNotFoundError, SingularMassMatrixError, URDFError, URDFWarning
from .model import Chain, LoadOptions, build_chain, load_mjcf, load_robot, load_urdf, load_xacro, robot_names, \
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
    "validate", "Report", "Implementation", "diagnose", "Diagnosis",
    "ga", "screw", "__version__",
]

#: The comparison's names, imported on first use (PEP 562): ``import phasescrew`` for the engine alone stays cheap
#: (the comparison, the reports, the diagnosis and their imports are a third of the package's import time).
_LAZY = {"validate": "compare", "Report": "report", "Implementation": "compare",
         "diagnose": "compare", "Diagnosis": "diagnosis"}


def __getattr__(name: str):
    if name in _LAZY:
        import importlib
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

