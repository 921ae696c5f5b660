"""iDynTree's frames, centre of mass and centroidal momentum for the iDynTree adapter (:mod:`.idyntree`).

A frame is iDynTree's frame of that name: a link, or an *additional frame* (a massless link on a fixed joint,
which iDynTree's loader turns into a frame of its parent link). Per state (``setRobotState``, the adapter's
velocity representation: ``INERTIAL_FIXED_REPRESENTATION`` on a fixed base, ``BODY_FIXED_REPRESENTATION`` on a
free one), as its users get them:

* pose: ``getWorldTransform(frame)``;
* Jacobian: ``getFrameFreeFloatingJacobian(frame)``, rows ``(linear; angular)``: in the inertial-fixed
  representation the frame's twist at the world origin in world axes (phasescrew's ``WORLD``), in the body-fixed
  one the frame's own twist in its axes (``LOCAL``); rows swapped, the base's columns dropped (fixed base) or
  mapped ``J_p T`` (free base);
* ``Jdot v``: ``getFrameBiasAcc(frame)``, the same representation's ``Jdot nu`` (``WORLD``: spatial at the
  origin; ``LOCAL``: spatial in the frame);
* twist: ``getFrameVel(frame)`` in that representation;
* centre of mass: ``getCenterOfMassPosition()``, ``getCenterOfMassJacobian`` (every link of iDynTree's model,
  the links fixed to the world with mass included);
* centroidal momentum: ``getCentroidalTotalMomentum()`` and ``getCentroidalTotalMomentumJacobian``: about the
  centre of mass, ``(linear; angular)`` -- parts swapped; iDynTree's centroidal frame takes the orientation of the
  representation's frame: the world's (inertial-fixed), the base frame's (body-fixed, the free base here: rotated
  to world axes by the base's rotation ``getWorldBaseTransform``; measured: without it ``com_convention`` explains the
  difference).

Each is converted to the world-aligned Jacobian and drift of :mod:`._frames` with the pose and from there to
the asked reference (``to_world_aligned``, ``drift_to_world_aligned``: the definitions, no quantity of ours).
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, per_state
from ._frames import drift_to_world_aligned, frame_functions, to_world_aligned

__all__ = ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
           "center_of_mass", "com_jacobian", "centroidal_momentum", "centroidal_momentum_matrix"]

_SWAP = np.r_[3:6, 0:3]


def _native(state) -> str:
    """The reference of the adapter's representation: ``WORLD`` (inertial-fixed) or ``LOCAL`` (body-fixed)."""
    return "WORLD" if state.base is None else "LOCAL"


def _frame(state, name: str) -> int:
    chain = state.chain
    link = chain.frame_names[chain.frame_index(name)]
    index = state.model.getFrameIndex(link)
    if index < 0:
        raise PeerUnsupported(f"idyntree's model has no frame {link!r}")
    return int(index)


def _columns(state, J) -> np.ndarray:
    """iDynTree's ``(rows, 6 + n)`` columns as ours: the joints' (fixed base), or ``J_p T`` (free base)."""
    J = np.asarray(J, dtype=float)
    return J[:, 6 + state.v_index] if state.base is None else state.base.jacobian(J)


def _H(state, f) -> np.ndarray:
    return np.asarray(state.kd.getWorldTransform(f).asHomogeneousTransform().toNumPy())


def _pose(state, qb, name):
    f = _frame(state, name)
    state.set(qb)
    return _H(state, f)


def _jacobian_native(state, f) -> np.ndarray:
    state.kd.getFrameFreeFloatingJacobian(f, state._J)
    return _columns(state, np.asarray(state._J.toNumPy())[_SWAP])


def _jacobian(state, qb, name):
    f = _frame(state, name)
    state.set(qb)
    H = _H(state, f)
    return H, to_world_aligned(_native(state), H, _jacobian_native(state, f))


def _drift(state, qb, vb, name):
    f = _frame(state, name)
    state.set(qb, vb)
    H = _H(state, f)
    J = to_world_aligned(_native(state), H, _jacobian_native(state, f))
    d = np.asarray(state.kd.getFrameBiasAcc(f).toNumPy())[_SWAP]
    return H, J, drift_to_world_aligned(_native(state), H, J @ vb, d)


def _velocity(state, qb, vb, name):
    f = _frame(state, name)
    state.set(qb, vb)
    H = _H(state, f)
    V = np.asarray(state.kd.getFrameVel(f).toNumPy())[_SWAP]
    return H, to_world_aligned(_native(state), H, V)


_F = frame_functions(_pose, _jacobian, _drift, _velocity)
frame_poses = _F["frame_poses"]
frame_jacobian = _F["frame_jacobian"]
frame_velocity = _F["frame_velocity"]
frame_jacobian_dot_v = _F["frame_jacobian_dot_v"]
frame_acceleration = _F["frame_acceleration"]


@per_state
def center_of_mass(state, q) -> np.ndarray:
    """``(B, 3)``: ``getCenterOfMassPosition()``."""
    state.set(q)
    return np.asarray(state.kd.getCenterOfMassPosition().toNumPy())


@per_state
def com_jacobian(state, q) -> np.ndarray:
    """``(B, 3, nv)``: ``getCenterOfMassJacobian``, our columns."""
    J3 = state.idt.MatrixDynSize(3, state._J.cols())
    state.set(q)
    state.kd.getCenterOfMassJacobian(J3)
    return _columns(state, np.asarray(J3.toNumPy()))


def _world_axes(state, X) -> np.ndarray:
    """A centroidal value in the representation's axes as world axes (the base's rotation on a free base)."""
    if state.base is None:
        return X
    R = np.asarray(state.kd.getWorldBaseTransform().asHomogeneousTransform().toNumPy())[:3, :3]
    return np.concatenate([R @ X[:3], R @ X[3:]])


@per_state
def centroidal_momentum(state, q, v) -> np.ndarray:
    """``(B, 6)``: ``getCentroidalTotalMomentum()``, parts swapped to (angular; linear), world axes."""
    state.set(q, v)
    return _world_axes(state, np.asarray(state.kd.getCentroidalTotalMomentum().asVector().toNumPy())[_SWAP])


@per_state
def centroidal_momentum_matrix(state, q) -> np.ndarray:
    """``(B, 6, nv)``: ``getCentroidalTotalMomentumJacobian``, rows swapped, our columns."""
    state.set(q)
    state.kd.getCentroidalTotalMomentumJacobian(state._J)
    return _world_axes(state, _columns(state, np.asarray(state._J.toNumPy())[_SWAP]))
