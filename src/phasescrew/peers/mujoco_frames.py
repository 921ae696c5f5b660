"""MuJoCo's frames and centre of mass for the MuJoCo adapter (:mod:`.mujoco`), as its users get them.

A frame is the MuJoCo body of that URDF link, its body frame (``xpos``, ``xmat``) the URDF link frame.
MuJoCo's URDF compiler fuses links joined by fixed joints into their parent body (``fusestatic``) and puts a
fixed root link into the world body: such a link has no body of its own, so its frame quantities are
skipped (the root link of a fixed base is the world body, at the identity). Per state (``qpos``/``qvel``
set, ``mj_forward``):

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
(:class:`~._floating.FreeBase`: MuJoCo's free joint velocity is ``(v_world; w_body)``).
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, per_state
from ._frames import frame_functions

__all__ = ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian"]


def _body(state, name: str) -> int:
    mj, model, chain = state.mj, state.model, state.chain
    link = chain.frame_names[chain.frame_index(name)]
    b = mj.mj_name2id(model, mj.mjtObj.mjOBJ_BODY, link)
    if b >= 0:
        return int(b)
    if link == chain.frame_names[0] and state.base is None:
        return 0                                # a fixed root link is MuJoCo's world body
    raise PeerUnsupported(f"mujoco's URDF compiler fused link {link!r} into its parent body (fusestatic): it has "
                          "no body, so no frame of its own")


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


_F = frame_functions(lambda s: s.chain.nq, lambda s: s.chain.nv, _pose, _jacobian, _drift, _velocity)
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
