"""PyBullet's frames for the PyBullet adapter (:mod:`.pybullet`), as its users get them (fixed base only).

A frame is the PyBullet link of that URDF link (PyBullet keeps links joined by fixed joints as links of their
own: a joint's child link), or the base for the root link. Per state (joint positions by ``resetJointState``):

* pose: ``getLinkState(body, link, computeForwardKinematics=True)`` items 4 and 5, the URDF link frame's
  position and quaternion (PyBullet returns them in single precision); the root link's frame is the base's:
  ``getBasePositionAndOrientation`` (the base's inertial frame) times the inverse of its local inertial frame
  ``getDynamicsInfo(body, -1)[3:5]``, with PyBullet's ``multiplyTransforms`` and ``invertTransform``;
* Jacobian: ``calculateJacobian(body, link, [0, 0, 0], q, 0, 0)``: the link origin's linear and angular
  Jacobians in world axes (``localPosition`` is an offset from the link origin), phasescrew's
  ``LOCAL_WORLD_ALIGNED`` Jacobian (rows stacked angular first); ``LOCAL`` and ``WORLD`` converted with the
  pose (:mod:`._frames`). The root of a fixed base does not move (a zero Jacobian).

PyBullet has no Jacobian rate, centre of mass or centroidal momentum.
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported
from ._frames import frame_functions
from ._floating import quaternion_matrix

__all__ = ["frame_poses", "frame_jacobian"]


def _link(state, name: str) -> int:
    """PyBullet's link index of frame ``name`` (-1: the base)."""
    if state.base is not None:
        raise PeerUnsupported("pybullet: the frames are adapted for fixed-base chains only")
    chain = state.chain
    link = chain.frame_names[chain.frame_index(name)]
    pb, cid = state.pb, state.client
    cache = state.frame_links
    if cache is None:
        cache = {pb.getBodyInfo(state.body, physicsClientId=cid)[0].decode(): -1}
        for i in range(pb.getNumJoints(state.body, physicsClientId=cid)):
            cache[pb.getJointInfo(state.body, i, physicsClientId=cid)[12].decode()] = i
        state.frame_links = cache
    if link not in cache:
        raise PeerUnsupported(f"pybullet has no link {link!r}")
    return cache[link]


def _set(state, qb) -> None:
    for index, value in zip(state.joint_index, qb):
        state.pb.resetJointState(state.body, index, float(value), 0.0, physicsClientId=state.client)


def _matrix(pos, orn) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = quaternion_matrix(orn), pos
    return H


def _pose(state, qb, name):
    link = _link(state, name)
    pb, cid = state.pb, state.client
    _set(state, qb)
    if link >= 0:
        ls = pb.getLinkState(state.body, link, computeForwardKinematics=True, physicsClientId=cid)
        return _matrix(ls[4], ls[5])
    pos, orn = pb.getBasePositionAndOrientation(state.body, physicsClientId=cid)
    info = pb.getDynamicsInfo(state.body, -1, physicsClientId=cid)
    inv_pos, inv_orn = pb.invertTransform(info[3], info[4])
    return _matrix(*pb.multiplyTransforms(pos, orn, inv_pos, inv_orn))


def _jacobian(state, qb, name):
    H = _pose(state, qb, name)
    link = _link(state, name)
    n = state.chain.nv
    if link < 0:
        return H, np.zeros((6, n))
    zero = state.to_peer(np.zeros(n))
    lin, ang = state.pb.calculateJacobian(state.body, link, [0.0, 0.0, 0.0], state.to_peer(qb), zero, zero,
                                          physicsClientId=state.client)
    return H, np.vstack([np.asarray(ang), np.asarray(lin)])[:, state.v_index]


_F = frame_functions(_pose, _jacobian)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
