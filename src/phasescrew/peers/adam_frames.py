"""adam's frames, centre of mass and centroidal momentum matrix for the adam adapter (:mod:`.adam`).

A frame is adam's link of that name (adam keeps every URDF link, those on fixed joints included). Per state
(``H_b`` and the joint positions as in :mod:`.adam`; the adapter's velocity representation, adam's default
``MIXED_REPRESENTATION`` on a fixed base, ``BODY_FIXED_REPRESENTATION`` on a free one), as its users get them:

* pose: ``kd.forward_kinematics(link, H_b, s)``;
* Jacobian: ``kd.jacobian(link, H_b, s)``, rows ``(linear; angular)``: in the mixed representation the frame
  origin's velocity and the angular velocity in world axes (phasescrew's ``LOCAL_WORLD_ALIGNED``), in the
  body-fixed one the frame's own twist in its axes (``LOCAL``); rows swapped, the base's columns dropped
  (fixed base) or mapped ``J_p T`` (free base);
* ``Jdot v``: ``kd.jacobian_dot(link, H_b, s, base velocity, joint velocities)`` times ``nu``: the mixed
  Jacobian's rate is the classical drift, the body-fixed one's the spatial drift in the frame;
* centre of mass: ``kd.CoM_position(H_b, s)``, ``kd.CoM_jacobian(H_b, s)`` (world axes in both representations);
* ``A_G``: ``kd.centroidal_momentum_matrix(H_b, s)``, rows ``(linear; angular)`` swapped (adam's axes are those
  of its representation: world axes in the mixed one; in the body-fixed one, the base's, rotated here by the
  base pose ``H_b``).

No frame twist call (``J v`` would be phasescrew's product, not adam's) and no centroidal momentum vector.
"""

from __future__ import annotations

import numpy as np

from ._common import per_state
from ._frames import drift_to_world_aligned, frame_functions, to_world_aligned

__all__ = ["frame_poses", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration", "center_of_mass",
           "com_jacobian", "centroidal_momentum_matrix"]

_SWAP = np.r_[3:6, 0:3]


def _native(state) -> str:
    return "LOCAL_WORLD_ALIGNED" if state.base is None else "LOCAL"


def _link(state, name: str) -> str:
    chain = state.chain
    return chain.frame_names[chain.frame_index(name)]


def _args(state, qb, vb=None):
    """``(H_b, s, base velocity, joint velocities)`` in adam's coordinates."""
    if state.base is not None:
        return state.free(qb, vb)
    return state.H, qb, state.zero_base, (np.zeros(state.chain.nv) if vb is None else vb)


def _columns(state, J) -> np.ndarray:
    J = np.asarray(J, dtype=float)
    return J[:, 6:] if state.base is None else state.base.jacobian(J)


def _pose(state, qb, name):
    H, s, _, _ = _args(state, qb)
    return np.asarray(state.kd.forward_kinematics(_link(state, name), H, s), dtype=float)


def _jacobian(state, qb, name):
    H, s, _, _ = _args(state, qb)
    link = _link(state, name)
    F = np.asarray(state.kd.forward_kinematics(link, H, s), dtype=float)
    J = _columns(state, np.asarray(state.kd.jacobian(link, H, s))[_SWAP])
    return F, to_world_aligned(_native(state), F, J)


def _drift(state, qb, vb, name):
    H, s, nub, sd = _args(state, qb, vb)
    link = _link(state, name)
    F = np.asarray(state.kd.forward_kinematics(link, H, s), dtype=float)
    J = to_world_aligned(_native(state), F, _columns(state, np.asarray(state.kd.jacobian(link, H, s))[_SWAP]))
    Jd = np.asarray(state.kd.jacobian_dot(link, H, s, nub, sd))[_SWAP]
    d = Jd @ np.concatenate([np.asarray(nub, dtype=float), np.asarray(sd, dtype=float)])
    return F, J, drift_to_world_aligned(_native(state), F, J @ vb, d)


_F = frame_functions(_pose, _jacobian, _drift)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
frame_jacobian_dot_v = _F["frame_jacobian_dot_v"]
frame_acceleration = _F["frame_acceleration"]


@per_state
def center_of_mass(state, q) -> np.ndarray:
    """``(B, 3)``: ``kd.CoM_position(H_b, s)``."""
    H, s, _, _ = _args(state, q)
    return np.asarray(state.kd.CoM_position(H, s), dtype=float).reshape(3)


@per_state
def com_jacobian(state, q) -> np.ndarray:
    """``(B, 3, nv)``: ``kd.CoM_jacobian(H_b, s)``, our columns (the centre of mass's velocity in world axes in
    either representation; measured on a free base: no rotation by ``H_b``)."""
    H, s, _, _ = _args(state, q)
    return _columns(state, np.asarray(state.kd.CoM_jacobian(H, s), dtype=float))


@per_state
def centroidal_momentum_matrix(state, q) -> np.ndarray:
    """``(B, 6, nv)``: ``kd.centroidal_momentum_matrix(H_b, s)``, rows swapped to (angular; linear), our columns."""
    H, s, _, _ = _args(state, q)
    A = _columns(state, np.asarray(state.kd.centroidal_momentum_matrix(H, s), dtype=float)[_SWAP])
    if state.base is not None:
        R = np.asarray(H)[:3, :3]
        A = np.concatenate([R @ A[:3], R @ A[3:]])
    return A
