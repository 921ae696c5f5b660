"""iDynTree (PyPI ``idyntree``, ``idyntree.swig``) as a phasescrew implementation.

Model: ``ModelLoader().loadModelFromString(urdf)`` (the full model: every
non-fixed joint is a degree of freedom), then
``KinDynComputations.loadRobotModel(model)``, once per chain in
:func:`prepare`. iDynTree does not open mesh files, so the URDF text is
passed unchanged. Its loader turns links that carry no mass and hang on a
fixed joint into *additional frames* of their parent link (for example a
massless ``world`` root link becomes a frame of ``base_link``); such a
frame has no inertia either way. Joint damping and static friction, which
the loader reads from ``<dynamics>``, are zeroed on the model
(``joint.setDamping``, ``joint.setStaticFriction``) although
``KinDynComputations`` does not use them; iDynTree has no armature.

KinDynComputations only models a floating base. The base is the link that
carries the URDF root link (the root link itself, or the link of which the
root is an additional frame); ``world_T_base`` is set so that the root link's
frame is the world frame at the identity, and the base twist and base
acceleration are zero. With ``nu = (0, v)`` the joint rows of the free-floating
equations ``M nu' + h(q, nu) = (f_base; tau)`` read ``M_jj a + h_j = tau``,
``M_jj`` being the fixed-base mass matrix and ``h_j`` the fixed-base
``C(q, v) v + g(q)`` (a body attached to a fixed world point has the same
joint-space dynamics; the base rows are the wrench the fixture supplies).
The velocity representation is ``INERTIAL_FIXED_REPRESENTATION``; the joint
block of M and, at zero base velocity, of ``h`` do not depend on it.
Joints are matched by name (``model.getJointIndex``, ``getDOFsOffset``).

Quantities (``setRobotState(world_T_base, s, 0, s_dot, gravity)`` per state):

* ``mass_matrix``: joint block of ``getFreeFloatingMassMatrix``.
* ``gravity_torque``: ``generalizedGravityForces(...).jointTorques()``.
* ``bias_force``: ``generalizedBiasForces(...).jointTorques()``.
* ``inverse_dynamics``: ``inverseDynamics(base_acc=0, s_ddot=a, no external
  wrenches, out).jointTorques()``.
* ``forward_dynamics``: ``solve(M_jj, tau - h_j)`` from iDynTree's own mass
  matrix and bias forces (KinDynComputations has no forward dynamics, and a
  free-floating one would move the base).
* ``coriolis_matrix``: joint block of the first output of
  ``getCoriolisAndMassMatrices`` (iDynTree's C with ``C nu = h - G`` and
  ``M' = C + C^T``, after Echeandia and Wensing); with zero base velocity
  its joint block is built from the Christoffel symbols of ``M_jj`` alone.
* ``space_jacobian``: column ``j`` of ``getFrameFreeFloatingJacobian`` of
  joint ``j``'s child link, in ``INERTIAL_FIXED_REPRESENTATION``: the
  columns are the link's twist ``(v at the world origin; w)`` in the world
  frame; rows swapped to ``(w; v)``, base columns dropped.

No energies (KinDynComputations has none).

**Free base** (a chain loaded with ``floating_base=True``): the same model,
with the velocity representation ``BODY_FIXED_REPRESENTATION``. iDynTree's
documentation of it: the base velocity is the base link frame's twist
``(v; w)`` *in the base frame* (linear first), accelerations are its time
derivative, and the base's generalized force is the wrench ``(f; n)`` on
the base link in the base frame. The base link is the one above (the root
link, or the link of which it is a frame), so iDynTree's base frame ``F`` is
the root link frame moved by ``root_T_base = base_T_root^-1``; ``world_T_base``
is the state's root pose times ``root_T_base``. So ``nu_b = P X v_b``
(components ``v_body, w_body`` of :class:`~phasescrew.peers._floating.FreeBase`
with that offset: ``X`` the constant adjoint, ``P`` the swap), whose rate term
is zero: ``mass_matrix`` ``T^T M_p T`` (``getFreeFloatingMassMatrix``);
``gravity_torque``, ``bias_force`` ``T^T`` of ``generalizedGravityForces``,
``generalizedBiasForces`` (base wrench and joint torques); ``inverse_dynamics``
``T^T inverseDynamics(B a_b, a_joints)``; ``forward_dynamics`` ``solve(M, tau - h)``
from those; ``coriolis_matrix`` ``T^T C_p T`` (``getCoriolisAndMassMatrices``;
with ``T`` constant in time, ``M' = C + C^T`` carries over); ``space_jacobian``:
each frame's ``getFrameFreeFloatingJacobian`` (its body twist), moved to the
world origin with its ``getWorldTransform``, times ``T``. Mimic-coupled chains
and planar or floating joints inside the tree are :class:`PeerUnsupported`
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import numpy as np

from ._common import check_joints, per_state, require, urdf_outline
from ._common import peer_version as _installed
from ._floating import FreeBase, origin_twist, require_floating_support

PEER = "idyntree"
PACKAGE = "idyntree"
batched = True

__all__ = ["PEER", "PACKAGE", "batched", "peer_version", "prepare", "IdyntreeState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "coriolis_matrix", "space_jacobian"]


def peer_version() -> str:
    """The installed ``idyntree`` distribution's version (raises ImportError when it is missing)."""
    return _installed(PACKAGE, "idyntree.swig")


def _transform_to_numpy(T) -> np.ndarray:
    return np.asarray(T.asHomogeneousTransform().toNumPy())


class IdyntreeState:
    """A ``KinDynComputations`` loaded with one chain's model, buffers and index maps."""

    def __init__(self, chain) -> None:
        idt = require("idyntree.swig", "idyntree")
        self.idt = idt
        self.chain = chain
        free = require_floating_support(chain, PEER, floating="BODY_FIXED_REPRESENTATION")
        loader = idt.ModelLoader()
        if not loader.loadModelFromString(chain.urdf_text):
            raise ValueError(f"idyntree on robot {chain.name!r}: ModelLoader.loadModelFromString failed "
                             "(iDynTree printed its reason on stderr)")
        model = loader.model().copy()
        moving = []
        for i in range(model.getNrOfJoints()):
            joint = model.getJoint(i)
            for k in range(joint.getNrOfDOFs()):
                joint.setDamping(k, 0.0)
                joint.setStaticFriction(k, 0.0)
            if joint.getNrOfDOFs() > 0:
                moving.append(model.getJointName(i))
        check_joints(chain, moving, PEER, free_root=free)
        names = chain.joint_names[1:] if free else chain.joint_names
        n = chain.dof - 6 * free                               # iDynTree's joint DOFs
        if model.getNrOfDOFs() != n:
            raise ValueError(f"idyntree on robot {chain.name!r}: {model.getNrOfDOFs()} DOFs for {n} joints")
        self.model = model
        kd = idt.KinDynComputations()
        if not kd.loadRobotModel(model):
            raise ValueError(f"idyntree on robot {chain.name!r}: KinDynComputations.loadRobotModel failed")
        kd.setFrameVelocityRepresentation(idt.BODY_FIXED_REPRESENTATION if free else
                                          idt.INERTIAL_FIXED_REPRESENTATION)
        self.kd = kd
        self.v_index = np.array([model.getJoint(model.getJointIndex(j)).getDOFsOffset() for j in names], dtype=int)

        # the floating base: the link that is, or carries, the URDF root link's frame
        root = urdf_outline(chain.urdf_text).root
        if model.isLinkNameUsed(root):
            link = model.getLinkIndex(root)
            base_T_root = np.eye(4)
        else:
            frame = model.getFrameIndex(root) if model.isFrameNameUsed(root) else -1
            if frame < 0:
                raise ValueError(f"idyntree on robot {chain.name!r}: root link {root!r} is neither a link "
                                 "nor a frame of iDynTree's model")
            link = model.getFrameLink(frame)
            base_T_root = _transform_to_numpy(model.getFrameTransform(frame))
        if not kd.setFloatingBase(model.getLinkName(link)):
            raise ValueError(f"idyntree on robot {chain.name!r}: cannot use {model.getLinkName(link)!r} as base")
        world_T_base = np.linalg.inv(base_T_root)          # world = root frame
        self.world_T_base = idt.Transform(idt.Rotation(world_T_base[:3, :3]), idt.Position(world_T_base[:3, 3]))
        self.gravity = idt.Vector3(np.asarray(chain.gravity, dtype=float))
        self.zero_twist = idt.Twist()
        self.zero_twist.zero()
        self.zero_acc = idt.Vector6()
        self.zero_acc.zero()
        outline = urdf_outline(chain.urdf_text)
        self.frames = [model.getFrameIndex(outline.child_link(j)) for j in names]
        self.base = None
        if free:
            self.base = FreeBase(chain, ("v_body", "w_body"), range(6), 6 + self.v_index, 6 + n,
                                 offset=np.linalg.inv(base_T_root))
            self.root_frame = model.getFrameIndex(root)
        self._s = idt.VectorDynSize(n)
        self._sd = idt.VectorDynSize(n)
        self._sdd = idt.VectorDynSize(n)
        self._M = idt.MatrixDynSize(6 + n, 6 + n)
        self._C = idt.MatrixDynSize(6 + n, 6 + n)
        self._Md = idt.MatrixDynSize(6 + n, 6 + n)
        self._J = idt.MatrixDynSize(6, 6 + n)
        self._tau = idt.FreeFloatingGeneralizedTorques(model)
        self._wrenches = idt.LinkWrenches(model)
        self._wrenches.zero()

    @property
    def free_base(self) -> FreeBase:
        """The chain's free base (``floating_base=True``): asked for only where the chain has one."""
        if self.base is None:
            raise ValueError(f"{PEER}: robot {self.chain.name!r} has no free base")
        return self.base

    def set(self, q, v=None) -> None:
        if self.base is not None:
            return self._set_free(q, v)
        n = self.chain.dof
        s = np.zeros(n)
        s[self.v_index] = q
        sd = np.zeros(n)
        if v is not None:
            sd[self.v_index] = v
        _fill(self._sd, sd)
        _fill(self._s, s)
        self.kd.setRobotState(self.world_T_base, self._s, self.zero_twist, self._sd, self.gravity)

    def _set_free(self, q, v) -> None:
        idt, base = self.idt, self.free_base.at(q)
        H = base.pose_F()                                     # world_T_base
        nu = base.velocity(np.zeros(self.chain.nv) if v is None else v)
        _fill(self._s, _joint_vector(self, base.joints_q(q)))
        _fill(self._sd, nu[6:])
        twist = idt.Twist(idt.GeomVector3(nu[:3]), idt.GeomVector3(nu[3:6]))
        world_T_base = idt.Transform(idt.Rotation(H[:3, :3]), idt.Position(H[:3, 3]))
        self.kd.setRobotState(world_T_base, self._s, twist, self._sd, self.gravity)

    def generalized(self) -> np.ndarray:
        """The free base's ``T^T (base wrench; joint torques)`` of ``self._tau``."""
        return self.free_base.force(np.r_[np.asarray(self._tau.baseWrench().toNumPy()),
                                     np.asarray(self._tau.jointTorques().toNumPy())])

    def joint_torques(self) -> np.ndarray:
        return np.asarray(self._tau.jointTorques().toNumPy())[self.v_index]

    def joint_block(self, X) -> np.ndarray:
        A = np.asarray(X.toNumPy())[6:, 6:]
        return A[np.ix_(self.v_index, self.v_index)]


def _joint_vector(state, values) -> np.ndarray:
    out = np.zeros(len(state.v_index))
    out[state.v_index] = values
    return out


def _fill(vec, values) -> None:
    for i, x in enumerate(values):
        vec.setVal(i, float(x))


def prepare(chain) -> IdyntreeState:
    """Load the chain's URDF into iDynTree's KinDynComputations once."""
    return IdyntreeState(chain)


def _matrix(state: IdyntreeState, X) -> np.ndarray:
    return state.joint_block(X) if state.base is None else state.base.mass(np.asarray(X.toNumPy()))


@per_state
def mass_matrix(state: IdyntreeState, q) -> np.ndarray:
    """``(B, dof, dof)``: joint block of ``getFreeFloatingMassMatrix`` (free base: ``T^T M_p T``)."""
    state.set(q)
    state.kd.getFreeFloatingMassMatrix(state._M)
    return _matrix(state, state._M)


def _torques(state: IdyntreeState) -> np.ndarray:
    return state.joint_torques() if state.base is None else state.generalized()


@per_state
def gravity_torque(state: IdyntreeState, q) -> np.ndarray:
    """``(B, dof)``: joint part of ``generalizedGravityForces``."""
    state.set(q)
    state.kd.generalizedGravityForces(state._tau)
    return _torques(state)


def _bias(state, q, v):
    state.set(q, v)
    state.kd.generalizedBiasForces(state._tau)
    return _torques(state)


@per_state
def bias_force(state: IdyntreeState, q, v) -> np.ndarray:
    """``(B, dof)``: joint part of ``generalizedBiasForces`` (zero base velocity)."""
    return _bias(state, q, v)


@per_state
def inverse_dynamics(state: IdyntreeState, q, v, a) -> np.ndarray:
    """``(B, dof)``: joint part of ``inverseDynamics`` with zero base acceleration."""
    state.set(q, v)
    if state.base is None:
        sdd = np.zeros(state.chain.dof)
        sdd[state.v_index] = a
        _fill(state._sdd, sdd)
        state.kd.inverseDynamics(state.zero_acc, state._sdd, state._wrenches, state._tau)
        return state.joint_torques()
    nu_dot = state.base.acceleration(v, a)
    base_acc = state.idt.Vector6()
    _fill(base_acc, nu_dot[:6])
    _fill(state._sdd, nu_dot[6:])
    state.kd.inverseDynamics(base_acc, state._sdd, state._wrenches, state._tau)
    return state.generalized()


@per_state
def forward_dynamics(state: IdyntreeState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``solve(M_jj, tau - h_j)`` from iDynTree's mass matrix and bias forces."""
    h = _bias(state, q, v)
    state.kd.getFreeFloatingMassMatrix(state._M)
    return np.linalg.solve(_matrix(state, state._M), tau - h)


@per_state
def coriolis_matrix(state: IdyntreeState, q, v) -> np.ndarray:
    """``(B, dof, dof)``: joint block of ``getCoriolisAndMassMatrices`` (zero base velocity)."""
    state.set(q, v)
    state.kd.getCoriolisAndMassMatrices(state._C, state._M, state._Md)
    return _matrix(state, state._C)


@per_state
def space_jacobian(state: IdyntreeState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, its child link's inertial-fixed Jacobian column, rows as ``(w; v)``."""
    swap = np.r_[3:6, 0:3]

    def frame_jacobian(frame):
        """Free base: the frame's body-fixed Jacobian moved to the world origin, rows ``(w; v)``, our columns."""
        state.kd.getFrameFreeFloatingJacobian(frame, state._J)
        H = np.asarray(state.kd.getWorldTransform(frame).asHomogeneousTransform().toNumPy())
        return state.free_base.jacobian(origin_twist(H) @ np.asarray(state._J.toNumPy())[swap])

    state.set(q)
    J = np.empty((6, state.chain.dof))
    for j, frame in enumerate(state.frames):
        if state.base is not None:
            J[:, state.base.v_joints[j]] = frame_jacobian(frame)[:, state.base.v_joints[j]]
            continue
        state.kd.getFrameFreeFloatingJacobian(frame, state._J)
        col = np.asarray(state._J.toNumPy())[:, 6 + state.v_index[j]]
        J[:3, j] = col[3:]
        J[3:, j] = col[:3]
    if state.base is not None:
        J[:, :6] = frame_jacobian(state.root_frame)[:, :6]
    return J


# --------------------------------------------------------------------------- frames, centre of mass, centroidal momentum

from .idyntree_frames import (center_of_mass, centroidal_momentum, centroidal_momentum_matrix,  # noqa: E402
                              com_jacobian, frame_acceleration, frame_jacobian, frame_jacobian_dot_v, frame_poses,
                              frame_velocity)

__all__ += ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
            "center_of_mass", "com_jacobian", "centroidal_momentum", "centroidal_momentum_matrix"]
