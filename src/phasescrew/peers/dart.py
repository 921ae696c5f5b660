"""DART (PyPI ``dartpy``) as a phasescrew implementation, in float64 (DART computes in double).

Model: ``dartpy.utils.DartLoader().parseSkeletonString(urdf, "")`` -- DART's
own URDF loader -- once per chain, of the URDF without its mesh geometry.
DART's loader gives the root link a *floating* joint by default
(``DartLoaderOptions.mDefaultRootJointType = FLOATING``: a 6-DoF arm becomes
a 12-DoF skeleton); for a fixed-base chain the adapter sets the option a
DART user sets for an arm, ``FIXED`` (the root link welded to the world at
the identity), and for a chain loaded with ``floating_base=True`` it keeps
DART's default -- which this adapter does not convert, so free bases are
:class:`PeerUnsupported`. Gravity: ``skeleton.setGravity(chain.gravity)``.
Zeroed per degree of freedom: ``setDampingCoefficient``,
``setSpringStiffness``, ``setCoulombFriction`` (DART reads
``<dynamics damping friction>``). Joints are matched by name
(``skeleton.getDof(i).getName()``; each URDF revolute, continuous or
prismatic joint is one DART degree of freedom).

Quantities, one skeleton reused, per state ``setPositions(q)`` /
``setVelocities(v)`` and:

* ``mass_matrix``: ``getMassMatrix()``.
* ``gravity_torque``: ``getGravityForces()``.
* ``bias_force``: ``getCoriolisAndGravityForces()`` (``C(q, v) v + g``).
* ``inverse_dynamics``: ``setAccelerations(a)``, ``computeInverseDynamics()``
  (without external, damping and spring forces), ``getForces()``.
* ``forward_dynamics``: ``setForces(tau)``, ``computeForwardDynamics()``,
  ``getAccelerations()``.
* ``kinetic_energy``: ``computeKineticEnergy()``.
* ``potential_energy``: ``computePotentialEnergy()`` minus the bodies fixed
  to the root (``-m g . c`` of each, from ``getMass()`` and ``getCOM()``):
  DART counts every body, Pinocchio's zero leaves out the ones that never
  move (a convention, converted exactly).
* ``space_jacobian``: column ``j`` of ``getWorldJacobian(offset)`` of the
  child body of joint ``j``, ``offset`` = the world origin in that body's
  frame (``R^T (0 - p)``): the body's twist at the world origin in world
  coordinates, angular rows first as phasescrew's (DART's body Jacobians
  have one column per degree of freedom the body depends on, in
  ``getDependentGenCoordIndex(k)`` order).

No ``coriolis_matrix`` (DART gives ``C(q, v) v`` only). Mimic couplings and
planar/floating joints inside the tree are :class:`PeerUnsupported`.
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, check_joints, per_state, require, strip_mesh_geometry, urdf_outline
from ._common import peer_version as _installed

PEER = "dart"
PACKAGE = "dartpy"
batched = True
#: DART computes in double precision.
DTYPE = "float64"

__all__ = ["PEER", "PACKAGE", "batched", "DTYPE", "peer_version", "prepare", "DartState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "potential_energy",
           "space_jacobian"]


def peer_version() -> str:
    """The installed ``dartpy`` version (raises ImportError naming ``dartpy`` when it is missing)."""
    return _installed(PACKAGE, "dartpy")


class DartState:
    """One chain's DART skeleton and the index of each of the chain's joints among its degrees of freedom."""

    def __init__(self, chain) -> None:
        if chain.floating_base or chain.has_multi_dof_joints or any(m >= 0 for m in chain.mimic_master):
            raise PeerUnsupported("dart: this adapter converts fixed-base chains of 1-DoF joints only (no free "
                                  "base, mimic coupling or planar/floating joint)")
        dart = require("dartpy", "dartpy")
        self.chain = chain
        loader = dart.utils.DartLoader()
        options = dart.utils.DartLoaderOptions()
        options.mDefaultRootJointType = dart.utils.DartLoaderRootJointType.FIXED
        loader.setOptions(options)
        sk = loader.parseSkeletonString(strip_mesh_geometry(chain.urdf_text), "")
        if sk is None:
            raise ValueError(f"dart on robot {chain.name!r}: DartLoader.parseSkeletonString returned no skeleton")
        sk.setGravity(np.asarray(chain.gravity, dtype=float))
        names = [sk.getDof(i).getName() for i in range(sk.getNumDofs())]
        check_joints(chain, names, PEER)
        for i in range(sk.getNumDofs()):
            d = sk.getDof(i)
            d.setDampingCoefficient(0.0)
            d.setSpringStiffness(0.0)
            d.setCoulombFriction(0.0)
        self.sk = sk
        self.index = np.array([names.index(n) for n in chain.joint_names], dtype=int)
        outline = urdf_outline(chain.urdf_text)
        self.bodies = [sk.getBodyNode(outline.child_link(j)) for j in chain.joint_names]
        self.fixed = [sk.getBodyNode(link) for link in outline.fixed_to_root if sk.getBodyNode(link) is not None]
        self.n = sk.getNumDofs()

    def set(self, q, v=None) -> None:
        x = np.zeros(self.n)
        x[self.index] = q
        self.sk.setPositions(x)
        x = np.zeros(self.n)
        if v is not None:
            x[self.index] = v
        self.sk.setVelocities(x)

    def full(self, x) -> np.ndarray:
        out = np.zeros(self.n)
        out[self.index] = x
        return out


def prepare(chain) -> DartState:
    """Load the chain's URDF with DART's loader (root welded to the world) once."""
    return DartState(chain)


@per_state
def mass_matrix(state: DartState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``getMassMatrix()``."""
    state.set(q)
    return np.asarray(state.sk.getMassMatrix())[np.ix_(state.index, state.index)]


@per_state
def gravity_torque(state: DartState, q) -> np.ndarray:
    """``(B, dof)``: ``getGravityForces()``."""
    state.set(q)
    return np.asarray(state.sk.getGravityForces())[state.index]


@per_state
def bias_force(state: DartState, q, v) -> np.ndarray:
    """``(B, dof)``: ``getCoriolisAndGravityForces()``."""
    state.set(q, v)
    return np.asarray(state.sk.getCoriolisAndGravityForces())[state.index]


@per_state
def inverse_dynamics(state: DartState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``getForces()`` after ``computeInverseDynamics()`` at ``setAccelerations(a)``."""
    state.set(q, v)
    state.sk.setAccelerations(state.full(a))
    state.sk.computeInverseDynamics(False, False, False)
    return np.asarray(state.sk.getForces())[state.index]


@per_state
def forward_dynamics(state: DartState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``getAccelerations()`` after ``computeForwardDynamics()`` at ``setForces(tau)``."""
    state.set(q, v)
    state.sk.setForces(state.full(tau))
    state.sk.computeForwardDynamics()
    out = np.asarray(state.sk.getAccelerations())[state.index]
    state.sk.setForces(np.zeros(state.n))
    return out


@per_state
def kinetic_energy(state: DartState, q, v) -> np.ndarray:
    """``(B,)``: ``computeKineticEnergy()``."""
    state.set(q, v)
    return state.sk.computeKineticEnergy()


@per_state
def potential_energy(state: DartState, q) -> np.ndarray:
    """``(B,)``: ``computePotentialEnergy()`` less the bodies fixed to the root (Pinocchio's zero)."""
    g = np.asarray(state.chain.gravity, dtype=float)
    state.set(q)
    fixed = sum(-b.getMass() * float(g @ np.asarray(b.getCOM())) for b in state.fixed)
    return state.sk.computePotentialEnergy() - fixed


@per_state
def space_jacobian(state: DartState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, ``getWorldJacobian`` of its child body at the world origin."""
    state.set(q)
    J = np.empty((6, state.chain.dof))
    for j, body in enumerate(state.bodies):
        T = body.getWorldTransform()
        offset = np.asarray(T.rotation()).T @ (-np.asarray(T.translation()))
        dependent = [body.getDependentGenCoordIndex(k) for k in range(body.getNumDependentGenCoords())]
        J[:, j] = np.asarray(body.getWorldJacobian(offset))[:, dependent.index(state.index[j])]
    return J
