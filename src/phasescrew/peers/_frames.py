r"""Frames in the peer adapters: one peer's world-aligned frame data in phasescrew's three reference frames.

Every peer gives a frame's Jacobian at the frame's origin in world axes -- Drake's
``CalcJacobianSpatialVelocity(..., p=0, world, world)``, MuJoCo's ``mj_jac`` at the body's origin, PyBullet's
``calculateJacobian`` at ``localPosition = 0``, iDynTree's and adam's Jacobians in the MIXED representation --
that is phasescrew's ``LOCAL_WORLD_ALIGNED`` Jacobian ``J_a`` (rows ``(omega; v_p)``), and some give its rate
times ``v`` (Drake's ``CalcBiasSpatialAcceleration``, MuJoCo's ``mj_jacDot``, iDynTree's ``getFrameBiasAcc``,
adam's ``jacobian_dot``): the classical drift ``d_a = (alpha_b; a_b)``, the frame origin's acceleration at
``a = 0``. With the frame's pose ``(R, p)`` (the peer's too) the other references follow exactly, by the
definitions of :mod:`phasescrew.engine.numpy.frames` differentiated (no approximation, no quantity of ours):

* ``WORLD``: ``J_w = [[1, 0], [[p], 1]] J_a`` (the velocity of the body point at the world origin
  ``v_O = v_p + p x omega``); ``Jdot_w v = (alpha; a + p x alpha + v_p x omega)``;
* ``LOCAL``: ``J_l = diag(R^T, R^T) J_a``; ``Jdot_l v = (R^T alpha; R^T (a - omega x v_p))``;

and the accelerations are ``J a + Jdot v``: spatial in ``LOCAL`` and ``WORLD``, classical in
``LOCAL_WORLD_ALIGNED``, each kind the other plus or minus ``(0; omega x v)`` in its reference. The functions
below build the protocol's frame functions (``frame_poses``, ``frame_jacobian``, ``frame_jacobian_dot_v``,
``frame_acceleration``, and ``frame_velocity`` from a peer's own velocity call when it has one) from a
peer's per-state primitives; each adapter names what its primitives are. On a free base the adapter maps its
Jacobian's columns to ours (``J_p T``, :class:`~._floating.FreeBase`) and its drift (``d_p + J_p T' v``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ._common import as_states, stack_states

__all__ = ["in_reference", "drift_in_reference", "acceleration_in_reference", "frame_functions", "reference_name",
           "to_world_aligned", "drift_to_world_aligned"]

_REFS = ("LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED")


def reference_name(reference) -> str:
    """``reference`` (a string in any case, or phasescrew's enum) as ``"LOCAL"``, ``"WORLD"`` or ``"LOCAL_WORLD_ALIGNED"``."""
    name = str(getattr(reference, "value", reference)).upper()
    if name not in _REFS:
        raise ValueError(f"reference must be one of {', '.join(_REFS)}, got {reference!r}")
    return name


def _skew(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def in_reference(reference: str, H, X) -> np.ndarray:
    """A world-aligned twist or Jacobian ``X`` (``(6,)`` or ``(6, n)``, rows ``(omega; v_p)`` at the origin of the
    frame at pose ``H``) in ``reference``."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    X = np.asarray(X, dtype=float)
    if reference == "LOCAL_WORLD_ALIGNED":
        return X.copy()
    if reference == "WORLD":
        out = X.copy()
        out[3:] = X[3:] + _skew(p) @ X[:3]
        return out
    return np.concatenate([R.T @ X[:3], R.T @ X[3:]])


def to_world_aligned(reference: str, H, X) -> np.ndarray:
    """The inverse of :func:`in_reference`: a twist or Jacobian given in ``reference`` as ``LOCAL_WORLD_ALIGNED``."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    X = np.asarray(X, dtype=float)
    if reference == "LOCAL_WORLD_ALIGNED":
        return X.copy()
    if reference == "WORLD":
        out = X.copy()
        out[3:] = X[3:] - _skew(p) @ X[:3]
        return out
    return np.concatenate([R @ X[:3], R @ X[3:]])


def drift_to_world_aligned(reference: str, H, V_a, d) -> np.ndarray:
    """The inverse of :func:`drift_in_reference`: ``Jdot v`` given in ``reference`` as the classical drift."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    w, vp = V_a[:3], V_a[3:]
    d = np.asarray(d, dtype=float)
    if reference == "LOCAL_WORLD_ALIGNED":
        return d.copy()
    if reference == "WORLD":
        alpha = d[:3]
        return np.concatenate([alpha, d[3:] - np.cross(p, alpha) - np.cross(vp, w)])
    return np.concatenate([R @ d[:3], R @ d[3:] + np.cross(w, vp)])


def drift_in_reference(reference: str, H, V_a, d_a) -> np.ndarray:
    """``Jdot v`` in ``reference`` from the world-aligned twist ``V_a = (omega; v_p)`` and the classical drift
    ``d_a = (alpha; a)`` (module docstring)."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    w, vp = V_a[:3], V_a[3:]
    alpha, acc = d_a[:3], d_a[3:]
    if reference == "LOCAL_WORLD_ALIGNED":
        return np.array(d_a, dtype=float)
    if reference == "WORLD":
        return np.concatenate([alpha, acc + np.cross(p, alpha) + np.cross(vp, w)])
    return np.concatenate([R.T @ alpha, R.T @ (acc - np.cross(w, vp))])


def acceleration_in_reference(reference: str, kind: str, H, J_a, d_a, v, a) -> np.ndarray:
    """The frame's acceleration ``J a + Jdot v`` in ``reference``, of ``kind`` ``"spatial"`` or ``"classical"``."""
    V = in_reference(reference, H, J_a @ v)
    A = in_reference(reference, H, J_a @ a) + drift_in_reference(reference, H, J_a @ v, d_a)
    natural = "classical" if reference == "LOCAL_WORLD_ALIGNED" else "spatial"
    if kind != natural:
        sign = 1.0 if kind == "classical" else -1.0
        A[3:] += sign * np.cross(V[:3], V[3:])
    return A


def frame_functions(pose: Callable, jacobian: Callable, drift: Callable | None = None,
                    velocity: Callable | None = None) -> dict:
    """The protocol's frame functions from a peer's per-state primitives (``state`` is the adapter's):

    ``pose(state, q, frame) -> H (4, 4)``; ``jacobian(state, q, frame) -> (H, J_a)`` (``(6, nv)``, our columns);
    ``drift(state, q, v, frame) -> (H, J_a, d_a)``; ``velocity(state, q, v, frame) -> (H, V_a)``, the peer's own
    twist call. Our ``q`` and ``v`` are checked against the sizes of the state's chain (``state.chain.nq``, ``nv``).
    """
    def frame_poses(state, q, frames=None):
        q = as_states(q, state.chain.nq)
        names = list(frames) if frames is not None else list(state.chain.frame_names)
        return stack_states(lambda qb: np.stack([pose(state, qb, f) for f in names]), q, shape=(len(names), 4, 4))

    def frame_jacobian(state, q, frame, reference="LOCAL"):
        ref, q = reference_name(reference), as_states(q, state.chain.nq)
        return stack_states(lambda qb: in_reference(ref, *jacobian(state, qb, frame)), q, shape=(6, state.chain.nv))

    out = {"frame_poses": frame_poses, "frame_jacobian": frame_jacobian}
    if velocity is not None:
        def frame_velocity(state, q, v, frame, reference="LOCAL"):
            ref, q, v = reference_name(reference), as_states(q, state.chain.nq), as_states(v, state.chain.nv, "v")
            return stack_states(lambda qb, vb: in_reference(ref, *velocity(state, qb, vb, frame)), q, v, shape=(6,))
        out["frame_velocity"] = frame_velocity
    if drift is not None:
        def frame_jacobian_dot_v(state, q, v, frame, reference="LOCAL"):
            ref, q, v = reference_name(reference), as_states(q, state.chain.nq), as_states(v, state.chain.nv, "v")

            def one(qb, vb):
                H, J, d = drift(state, qb, vb, frame)
                return drift_in_reference(ref, H, J @ vb, d)
            return stack_states(one, q, v, shape=(6,))

        def frame_acceleration(state, q, v, a, frame, reference="LOCAL", kind="spatial"):
            ref, q, v, a = (reference_name(reference), as_states(q, state.chain.nq), as_states(v, state.chain.nv, "v"),
                            as_states(a, state.chain.nv, "a"))
            kind = str(getattr(kind, "value", kind)).lower()

            def one(qb, vb, ab):
                H, J, d = drift(state, qb, vb, frame)
                return acceleration_in_reference(ref, kind, H, J, d, vb, ab)
            return stack_states(one, q, v, a, shape=(6,))
        out.update(frame_jacobian_dot_v=frame_jacobian_dot_v, frame_acceleration=frame_acceleration)
    return out
