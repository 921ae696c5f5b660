"""Pinocchio's frames and centre of mass on its own MJCF reading, for the ``pinocchio-mjcf`` adapter
(:mod:`.pinocchio_mjcf`).

As its users get them: Pinocchio's MJCF reader (``buildModelFromMJCF``) gives every body it reads a ``BODY`` frame
named after the body, where its reading places MuJoCo's body frame, and every joint a ``JOINT`` frame named after
the joint. A frame of the chain is the Pinocchio frame of its name: a body's frame is the ``BODY`` frame of that
body (an unnamed body, which Pinocchio names itself: the one ``BODY`` frame on its joint, the joint matched as the
adapter matches joints); a joint's frame of phasescrew's reading (``body/joint``, at the joint's anchor) is the ``JOINT`` frame of
that joint when the body has that one joint (Pinocchio composes the joints of one body into one
``JointModelComposite``, whose one frame is no frame of each joint: skipped, as is a body Pinocchio's model does
not have). Per state (the adapter's ``q`` and ``v`` maps):

* pose: ``framesForwardKinematics``, ``data.oMf[f]``;
* Jacobian: ``computeJointJacobians`` then ``getFrameJacobian(..., LOCAL_WORLD_ALIGNED)`` (rows
  ``(linear; angular)`` swapped to ``(angular; linear)``, columns in our order): phasescrew's
  ``LOCAL_WORLD_ALIGNED`` Jacobian, ``LOCAL`` and ``WORLD`` converted with the pose (:mod:`._frames`);
* ``Jdot v``: ``forwardKinematics(q, v, 0)`` then ``getFrameClassicalAcceleration(..., LOCAL_WORLD_ALIGNED)``,
  the frame origin's classical acceleration at ``a = 0`` (the classical drift);
* twist: ``getFrameVelocity(..., LOCAL_WORLD_ALIGNED)``;
* centre of mass: ``centerOfMass(q)`` and ``jacobianCenterOfMass(q)`` (of the moving bodies, as phasescrew's).

The coordinates are Pinocchio's own (a free joint's velocity in its local frame, as ours: the maps are a
permutation), so the drift needs no ``T' v`` term.
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, per_state
from ._frames import frame_functions

__all__ = ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian"]

_SWAP = np.r_[3:6, 0:3]


def frame_id(state, name: str) -> int:
    """Pinocchio's frame of the chain's frame ``name`` (module docstring); a :class:`~._common.PeerUnsupported`
    naming why it has none."""
    pin, model, chain = state.pin, state.model, state.chain
    f = chain.frame_index(name)
    own = chain.frame_names[f]
    if model.existFrame(own, pin.FrameType.BODY):
        return int(model.getFrameId(own, pin.FrameType.BODY))
    if own == chain.frame_names[0]:
        return 0                                            # the world: Pinocchio's universe frame
    body = next((b for b in state.reading.bodies if b.name == own), None)
    if body is not None and body.given_name is None and body.joints:      # unnamed: Pinocchio names it itself
        jid = state.joint_of(body)
        found = [i for i, fr in enumerate(model.frames) if fr.type == pin.FrameType.BODY and fr.parentJoint == jid]
        if len(found) == 1:
            return found[0]
    joint = chain.frame_joints[f]
    body = next((b for b in state.reading.bodies if any(j.name == joint for j in b.joints)), None)
    if body is not None and own == f"{body.name}/{joint}" and len(body.joints) == 1 \
            and model.existFrame(joint, pin.FrameType.JOINT):
        return int(model.getFrameId(joint, pin.FrameType.JOINT))
    if body is not None and own != body.name:
        raise PeerUnsupported(f"frame {own!r} is joint {joint!r}'s frame in phasescrew's reading: Pinocchio composes "
                              f"the joints of body {body.name!r} into one joint, which has no frame of each joint")
    raise PeerUnsupported(f"Pinocchio's MJCF reading has no frame {own!r}")


def _pose(state, qb, name):
    f = frame_id(state, name)
    state.pin.framesForwardKinematics(state.model, state.data, state.q(qb))
    return np.array(state.data.oMf[f].homogeneous)


def _world_aligned(state, f) -> np.ndarray:
    pin = state.pin
    J = np.array(pin.getFrameJacobian(state.model, state.data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
    return J.reshape(6, -1)[_SWAP][:, state.perm]                     # nv = 1: Pinocchio gives a vector


def _jacobian(state, qb, name):
    f = frame_id(state, name)
    pin = state.pin
    pin.computeJointJacobians(state.model, state.data, state.q(qb))
    pin.updateFramePlacements(state.model, state.data)
    return np.array(state.data.oMf[f].homogeneous), _world_aligned(state, f)


def _drift(state, qb, vb, name):
    f = frame_id(state, name)
    pin, model, data = state.pin, state.model, state.data
    qp, vp = state.q(qb), state.v(vb)
    pin.computeJointJacobians(model, data, qp)
    pin.forwardKinematics(model, data, qp, vp, np.zeros(model.nv))
    pin.updateFramePlacements(model, data)
    acc = pin.getFrameClassicalAcceleration(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    d = np.concatenate([np.array(acc.angular), np.array(acc.linear)])
    return np.array(data.oMf[f].homogeneous), _world_aligned(state, f), d


def _velocity(state, qb, vb, name):
    f = frame_id(state, name)
    pin, model, data = state.pin, state.model, state.data
    pin.forwardKinematics(model, data, state.q(qb), state.v(vb))
    pin.updateFramePlacements(model, data)
    V = pin.getFrameVelocity(model, data, f, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return np.array(data.oMf[f].homogeneous), np.concatenate([np.array(V.angular), np.array(V.linear)])


_F = frame_functions(_pose, _jacobian, _drift, _velocity)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
frame_velocity = _F["frame_velocity"]
frame_jacobian_dot_v = _F["frame_jacobian_dot_v"]
frame_acceleration = _F["frame_acceleration"]


@per_state
def center_of_mass(state, q) -> np.ndarray:
    """``(B, 3)``: ``centerOfMass(model, data, q)``."""
    return np.array(state.pin.centerOfMass(state.model, state.data, state.q(q)))


@per_state
def com_jacobian(state, q) -> np.ndarray:
    """``(B, 3, nv)``: ``jacobianCenterOfMass(model, data, q)``, our columns."""
    return np.array(state.pin.jacobianCenterOfMass(state.model, state.data, state.q(q))).reshape(3, -1)[:, state.perm]
