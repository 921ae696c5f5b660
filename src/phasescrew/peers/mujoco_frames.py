"""MuJoCo's frames and centre of mass for the MuJoCo adapter (:mod:`.mujoco`), as its users get them.

A frame is a MuJoCo body, its body frame (``xpos``, ``xmat``), found by the adapter's state
(``state.frame_body(name)``). On a URDF, the body of that URDF link, whose body frame is the URDF link frame:
MuJoCo's URDF compiler fuses links joined by fixed joints into their parent body (``fusestatic``) and puts a
fixed root link into the world body: such a link has no body of its own, so its frame quantities are
skipped (the root link of a fixed base is the world body, at the identity). On an MJCF file
(:class:`~.mujoco_mjcf.MjcfState`), the body of that name (MuJoCo's own bodies, the unnamed named as
phasescrew's reader names them); a joint's frame ``body/joint`` of phasescrew's reading has no MuJoCo body
(MuJoCo gives a joint its anchor and axis only), so it is skipped. Per state (``qpos``/``qvel`` set,
``mj_forward``):

* pose: ``data.xpos[b]``, ``data.xmat[b]``;
* Jacobian: ``mj_jac(model, data, jacp, jacr, xpos[b], b)``: the body origin's Jacobian in world axes (rows
  ``jacr; jacp``), phasescrew's ``LOCAL_WORLD_ALIGNED`` Jacobian; ``LOCAL`` and ``WORLD`` converted with the
  pose (:mod:`._frames`);
* ``Jdot v``: ``mj_jacDot(model, data, jacp, jacr, xpos[b], b)`` times ``qvel``: the rate of that point's
  Jacobian, its classical drift; accelerations ``J a + Jdot v``;
* twist: ``mj_objectVelocity(model, data, mjOBJ_XBODY, b, res, 0)``: ``(rot; lin)`` at the body frame's origin
  in world axes (``mjOBJ_BODY`` would be the inertial frame's);
* centre of mass: ``data.subtree_com[0]`` (the world body's subtree: every body) and
  ``mj_jacSubtreeCom(model, data, jacp, 0)``.

On a free base the columns are mapped to phasescrew's velocity (``J_p T``) and the drift gets ``J_p T' v``
(:class:`~._floating.FreeBase`: MuJoCo's free joint velocity is ``(v_world; w_body)``); on MJCF, every free
joint's and ball joint's columns likewise (:class:`~.mujoco_mjcf.MjcfCoordinates`: ``T`` and ``T' v``).

The centre of mass is MuJoCo's as its users get it, ``subtree_com[0]``: it counts the bodies welded to the
world (an MJCF body without joints under ``<worldbody>``), which Pinocchio's (and phasescrew's) centre of mass,
of the moving bodies, leaves out; the diagnosis names that reading (``com_convention``).
"""

from __future__ import annotations

import numpy as np

from ._common import per_state
from ._frames import frame_functions

__all__ = ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian"]


def _body(state, name: str) -> int:
    return state.frame_body(name)


def _columns(state, J) -> np.ndarray:
    return J[:, state.v_index] if state.base is None else state.base.jacobian(J)


def _forward(state, qb, vb=None) -> None:
    state.set(qb, vb)
    state.mj.mj_forward(state.model, state.data)


def _H(state, b) -> np.ndarray:
    H = np.eye(4)
    H[:3, :3], H[:3, 3] = np.asarray(state.data.xmat[b]).reshape(3, 3), state.data.xpos[b]
    return H


def _peer_jacobian(state, b) -> np.ndarray:
    jacp, jacr = np.zeros((3, state.model.nv)), np.zeros((3, state.model.nv))
    state.mj.mj_jac(state.model, state.data, jacp, jacr, np.array(state.data.xpos[b]), b)
    return np.vstack([jacr, jacp])


def _pose(state, qb, name):
    b = _body(state, name)
    _forward(state, qb)
    return _H(state, b)


def _jacobian(state, qb, name):
    b = _body(state, name)
    _forward(state, qb)
    return _H(state, b), _columns(state, _peer_jacobian(state, b))


def _drift(state, qb, vb, name):
    b = _body(state, name)
    _forward(state, qb, vb)
    Jp = _peer_jacobian(state, b)
    jacp, jacr = np.zeros((3, state.model.nv)), np.zeros((3, state.model.nv))
    state.mj.mj_jacDot(state.model, state.data, jacp, jacr, np.array(state.data.xpos[b]), b)
    d = np.vstack([jacr, jacp]) @ np.array(state.data.qvel)
    if state.base is not None:
        d = d + Jp @ state.base.rate(vb)
    return _H(state, b), _columns(state, Jp), d


def _velocity(state, qb, vb, name):
    b = _body(state, name)
    _forward(state, qb, vb)
    res = np.zeros(6)
    state.mj.mj_objectVelocity(state.model, state.data, state.mj.mjtObj.mjOBJ_XBODY, b, res, 0)
    return _H(state, b), res


_F = frame_functions(_pose, _jacobian, _drift, _velocity)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
frame_velocity = _F["frame_velocity"]
frame_jacobian_dot_v = _F["frame_jacobian_dot_v"]
frame_acceleration = _F["frame_acceleration"]


@per_state
def center_of_mass(state, q) -> np.ndarray:
    """``(B, 3)``: ``data.subtree_com[0]`` after ``mj_forward``."""
    _forward(state, q)
    return np.array(state.data.subtree_com[0])


@per_state
def com_jacobian(state, q) -> np.ndarray:
    """``(B, 3, nv)``: ``mj_jacSubtreeCom(model, data, jacp, 0)``, our columns."""
    _forward(state, q)
    jacp = np.zeros((3, state.model.nv))
    state.mj.mj_jacSubtreeCom(state.model, state.data, jacp, 0)
    return _columns(state, jacp)
