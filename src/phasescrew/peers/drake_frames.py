"""Drake's frames and centre of mass for the Drake adapter (:mod:`.drake`), as its users get them.

A frame is the body of that URDF link (Drake keeps links joined by fixed joints as welded bodies; a root link
named ``world`` is Drake's world body), its frame ``B`` the URDF link frame. Per state (``DrakeState.set``):

* pose: ``plant.CalcRelativeTransform(context, world_frame, B).GetAsMatrix4()``;
* Jacobian: ``plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV, B, [0, 0, 0], world_frame,
  world_frame)``, rows ``(angular; translational)`` of ``B``'s origin in world axes -- phasescrew's
  ``LOCAL_WORLD_ALIGNED`` Jacobian; ``LOCAL`` and ``WORLD`` converted with the pose (:mod:`._frames`);
* ``Jdot v``: ``plant.CalcBiasSpatialAcceleration(context, kV, B, [0, 0, 0], world_frame, world_frame)``: Drake's
  spatial acceleration of a point is the classical one (the point's translational acceleration), so this is the
  classical drift of ``B``'s origin (``LOCAL_WORLD_ALIGNED``'s ``Jdot v``); accelerations ``J a + Jdot v``;
* twist: ``plant.EvalBodySpatialVelocityInWorld(context, body)`` (angular; ``B``'s origin), world axes;
* centre of mass: ``plant.CalcCenterOfMassPositionInWorld(context)`` and
  ``plant.CalcJacobianCenterOfMassTranslationalVelocity(context, kV, world_frame, world_frame)``: Drake counts
  every body but the world body, the bodies welded to the world included (Pinocchio leaves those out);
* centroidal momentum: ``plant.CalcSpatialMomentumInWorldAboutPoint(context, p_WScm)`` at Drake's own centre
  of mass, ``(rotational; translational)``.

On a free base the Jacobians' columns are mapped to phasescrew's velocity (``J_p T``) and the drift gets
``J_p T' v`` (:class:`~._floating.FreeBase`; Drake's base velocity is in world axes).
"""

from __future__ import annotations

import numpy as np

from ._common import per_state
from ._frames import frame_functions

__all__ = ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian", "centroidal_momentum"]


def _body_frame(state, name: str):
    chain = state.chain
    link = chain.frame_names[chain.frame_index(name)]
    plant = state.plant
    if link == "world" or not plant.HasBodyNamed(link):
        return plant.world_frame() if link == "world" else plant.GetFrameByName(link)
    return plant.GetBodyByName(link).body_frame()


def _columns(state, J) -> np.ndarray:
    return J[:, state.v_index] if state.base is None else state.base.jacobian(J)


def _pose(state, qb, name):
    state.set(qb)
    return state.plant.CalcRelativeTransform(state.context, state.world, _body_frame(state, name)).GetAsMatrix4()


def _jacobian_peer(state, name):
    return state.plant.CalcJacobianSpatialVelocity(state.context, state._kV, _body_frame(state, name), np.zeros(3),
                                                   state.world, state.world)


def _jacobian(state, qb, name):
    H = _pose(state, qb, name)
    return H, _columns(state, _jacobian_peer(state, name))


def _drift(state, qb, vb, name):
    state.set(qb, vb)
    F = _body_frame(state, name)
    H = state.plant.CalcRelativeTransform(state.context, state.world, F).GetAsMatrix4()
    Jp = _jacobian_peer(state, name)
    d = state.plant.CalcBiasSpatialAcceleration(state.context, state._kV, F, np.zeros(3), state.world,
                                                state.world).get_coeffs()
    if state.base is not None:
        d = d + Jp @ state.base.rate(vb)
    return H, _columns(state, Jp), d


def _velocity(state, qb, vb, name):
    state.set(qb, vb)
    F = _body_frame(state, name)
    H = state.plant.CalcRelativeTransform(state.context, state.world, F).GetAsMatrix4()
    V = state.plant.EvalBodySpatialVelocityInWorld(state.context, F.body()).get_coeffs()
    return H, V


_F = frame_functions(_pose, _jacobian, _drift, _velocity)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
frame_velocity = _F["frame_velocity"]
frame_jacobian_dot_v = _F["frame_jacobian_dot_v"]
frame_acceleration = _F["frame_acceleration"]


@per_state
def center_of_mass(state, q) -> np.ndarray:
    """``(B, 3)``: ``CalcCenterOfMassPositionInWorld`` (every body but the world, welded ones included)."""
    state.set(q)
    return state.plant.CalcCenterOfMassPositionInWorld(state.context)


@per_state
def com_jacobian(state, q) -> np.ndarray:
    """``(B, 3, nv)``: ``CalcJacobianCenterOfMassTranslationalVelocity(kV, world, world)``, our columns."""
    state.set(q)
    J = state.plant.CalcJacobianCenterOfMassTranslationalVelocity(state.context, state._kV, state.world,
                                                                       state.world)
    return _columns(state, J)


@per_state
def centroidal_momentum(state, q, v) -> np.ndarray:
    """``(B, 6)``: ``CalcSpatialMomentumInWorldAboutPoint`` at Drake's centre of mass, (angular; linear)."""
    state.set(q, v)
    c = state.plant.CalcCenterOfMassPositionInWorld(state.context)
    return state.plant.CalcSpatialMomentumInWorldAboutPoint(state.context, c).get_coeffs()
