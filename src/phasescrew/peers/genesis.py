"""Genesis (PyPI ``genesis-world``) as a phasescrew implementation, in its float32 default on the CPU.

Precision: **float32** (:data:`DTYPE`): ``gs.init(backend=gs.cpu)`` with
Genesis's default ``precision="32"``, what its users run on a CPU (its
arrays come back as ``torch.float32`` tensors). Genesis compiles its
kernels (Quadrants, a Taichi fork) when a scene is built: 1.5 to 4 minutes
on a loaded 2-core machine, per process.

Model: ``gs.init(backend=gs.cpu)`` once per process, then
``gs.Scene(show_viewer=False, sim_options=gs.options.SimOptions(gravity=chain.gravity))``,
``scene.add_entity(gs.morphs.URDF(file=path, fixed=True))`` of the URDF
without its mesh geometry (written to a temporary file: Genesis reads
files) and ``scene.build()``. ``fixed=True`` welds the root to the world,
as an arm's user sets it (Genesis floats the root by default). Genesis
gives every degree of freedom an armature of **0.1** by default
(``entity.get_dofs_armature()``), which the adapter zeroes
(``entity.set_dofs_armature(0)``, and ``set_dofs_damping(0)``), as it zeroes
every peer's armature. Joints are matched by name
(``entity.get_joint(name).dofs_idx_local``).

Quantities, per state ``entity.set_dofs_position(q)`` and
``set_dofs_velocity(v)``:

* ``mass_matrix``: ``entity.get_mass_mat()``. Measured with genesis-world
  1.4.5: after ``set_dofs_position`` it returns the same matrix at every
  state (the one of the last simulation step; ``set_dofs_position``
  updates the kinematics, not the mass matrix), so it fails against
  Pinocchio's ``M(q)``. That is what a user who asks for ``M`` at a state
  gets; the adapter does not step the simulation to refresh it.
* ``kinetic_energy``: ``entity.get_kinetic_energy()``.
* ``potential_energy``: ``entity.get_potential_energy()``.

Genesis has no public gravity torque, bias force, inverse or forward
dynamics of a given state (its solver computes them inside ``scene.step()``,
which also integrates), so those are not offered. Free bases, mimic
couplings and planar/floating joints inside the tree are
:class:`PeerUnsupported`.

Importing this module does not import Genesis (nor torch);
:func:`peer_version` reads the installed version without importing it.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from ._common import PeerUnsupported, per_state, strip_mesh_geometry
from ._common import peer_version as _installed

PEER = "genesis"
PACKAGE = "genesis-world"
batched = True
#: Genesis's default precision.
DTYPE = "float32"

__all__ = ["PEER", "PACKAGE", "batched", "DTYPE", "peer_version", "prepare", "GenesisState", "mass_matrix",
           "kinetic_energy", "potential_energy"]


def peer_version() -> str:
    """``genesis-world``'s installed version (raises ImportError naming the package when it is missing; it is
    not imported: its import takes seconds)."""
    return _installed(PACKAGE, "genesis", find_only=True, hint=" (with torch; see docs/peers-learning.md)")


def _init(gs) -> None:
    if not getattr(gs, "_initialized", False):
        gs.init(backend=gs.cpu, logging_level="warning")


class GenesisState:
    """One chain's Genesis scene (built) with the robot entity and the chain's joints' DoF indices."""

    def __init__(self, chain) -> None:
        if chain.floating_base or chain.has_multi_dof_joints or any(m >= 0 for m in chain.mimic_master):
            raise PeerUnsupported("genesis: this adapter converts fixed-base chains of 1-DoF joints only (no free "
                                  "base, mimic coupling or planar/floating joint)")
        import genesis as gs
        _init(gs)
        self.chain = chain
        self._folder = tempfile.TemporaryDirectory(prefix="phasescrew-genesis-")
        path = os.path.join(self._folder.name, f"{chain.name or 'robot'}.urdf")
        with open(path, "w", encoding="utf-8") as f:
            f.write(strip_mesh_geometry(chain.urdf_text))
        self.scene = gs.Scene(show_viewer=False,
                              sim_options=gs.options.SimOptions(gravity=tuple(float(x) for x in chain.gravity)))
        self.entity = self.scene.add_entity(gs.morphs.URDF(file=path, fixed=True))
        self.scene.build()
        ent = self.entity
        names = [j.name for j in ent.joints if j.n_dofs > 0]
        missing = [n for n in chain.joint_names if n not in names]
        if missing or len(names) != chain.dof:
            raise ValueError(f"genesis on robot {chain.name!r}: its moving joints {names} are not phasescrew's "
                             f"{list(chain.joint_names)}")
        self.index = [int(ent.get_joint(n).dofs_idx_local[0]) for n in chain.joint_names]
        self.n = int(ent.n_dofs)
        ent.set_dofs_armature(np.zeros(self.n))
        ent.set_dofs_damping(np.zeros(self.n))

    def set(self, q, v=None) -> None:
        self.entity.set_dofs_position(np.asarray(q, dtype=float), self.index)
        self.entity.set_dofs_velocity(np.zeros(len(self.index)) if v is None else np.asarray(v, dtype=float),
                                      self.index)


def _numpy(x) -> np.ndarray:
    return np.asarray(x.cpu().numpy() if hasattr(x, "cpu") else x, dtype=float)


def prepare(chain) -> GenesisState:
    """Build a Genesis scene with the chain's URDF (root fixed) on the CPU."""
    return GenesisState(chain)


@per_state
def mass_matrix(state: GenesisState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``entity.get_mass_mat()`` after ``set_dofs_position(q)``."""
    state.set(q)
    return _numpy(state.entity.get_mass_mat())[np.ix_(state.index, state.index)]


@per_state
def kinetic_energy(state: GenesisState, q, v) -> np.ndarray:
    """``(B,)``: ``entity.get_kinetic_energy()``."""
    state.set(q, v)
    return _numpy(state.entity.get_kinetic_energy()).reshape(-1)[0]


@per_state
def potential_energy(state: GenesisState, q) -> np.ndarray:
    """``(B,)``: ``entity.get_potential_energy()``."""
    state.set(q)
    return _numpy(state.entity.get_potential_energy()).reshape(-1)[0]
