r"""Frames: the pose, twist, Jacobian and accelerations of every URDF link, in three reference frames (numpy).

A *frame* is a URDF link (:attr:`~phasescrew.Chain.frame_names`; a link fixed
to its parent through fixed joints included, a joint's name standing for its
child link's frame): its pose is the link frame's ``F_f = (R_f, p_f)`` in the
world, carried by the body of the moving joint above it. With the body's
column frame ``T_c`` (:mod:`._model`) and the constant placement ``X_f =
T_c(0)^-1 F_f(0)``, ``F_f(q) = T_c(q) X_f``.

Spatial vectors are phasescrew's, **angular first**: a twist ``(omega; v)``, a
Jacobian's rows ``(omega; v)``, an acceleration ``(alpha; a)``. Their
``reference`` (:class:`ReferenceFrame`, Pinocchio's names and meanings):

``WORLD``
    world axes, linear part the velocity of the body point at the world
    origin: the screw of eq. 26/27 itself, ``V_w = sum_{c <= f} s_c v_c``.
``LOCAL_WORLD_ALIGNED``
    world axes, linear part that of the frame's origin ``p_f``:
    ``(omega; v_w + omega x p_f)``.
``LOCAL``
    the frame's own axes, at its origin: ``R_f^T`` times the
    ``LOCAL_WORLD_ALIGNED`` parts, i.e. ``Ad(F_f^-1) V_w``.

Identities (each tested): ``frame_jacobian(q, f, r) v = frame_velocity(q, v,
f, r)``; ``frame_jacobian_dot_v(q, v, f, r) = d/dt J(q(t)) v`` along ``q(t) =
q (+) t v``; the spatial acceleration ``frame_acceleration(q, v, a, f, r) = J a
+ Jdot v`` for ``WORLD`` and ``LOCAL`` (where ``Jdot v`` is the spatial
acceleration at ``a = 0``: ``d/dt Ad(F^-1) J = Ad(F^-1) Jdot_w - ad(V_l)
J_l`` and ``ad(V) V = 0``), while in ``LOCAL_WORLD_ALIGNED`` ``J a + Jdot v``
is the *classical* acceleration (the frame origin's ``d^2 p_f / dt^2``): the
classical acceleration is the spatial one plus ``(0; omega x v)``, ``v`` the
twist's linear part in the same reference. The spatial acceleration is the
twist's rate in a frame fixed in space (eq. 39's ``dV/dt = sum (s_c a_c +
[V_j, s_c] v_c)``), moved like a twist.

Shapes, for ``q`` ``(..., nq)`` (and ``v, a`` ``(..., nv)``): a frame named by
a string gives ``(..., 4, 4)`` poses, ``(..., 6)`` vectors, ``(..., 6, nv)``
Jacobians; a sequence of names adds the frame axis ``(..., n_f, ...)`` after
the batch axes. With coupled mimic joints the uncoupled twin computes (``J =
J_u S``). Positions are taken about each subtree's reference point and moved
to the world origin last (:mod:`._model`), so the ``LOCAL`` and
``LOCAL_WORLD_ALIGNED`` values do not depend on where a free base is.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import Enum
from typing import Any

import numpy as np

from ...errors import InvalidInputError
from ...model.record import Chain
from ._batch import _run
from .._cache import per_chain
from .._coupling import coupling_of
from ._kernels import _frames, _screws, _twists
from .._model import model_of
from ._ops import _bracket, _root_sum

__all__ = ["ReferenceFrame", "AccelerationKind", "LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED", "SPATIAL", "CLASSICAL",
           "frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
           "FrameModel", "frame_model_of", "frame_indices", "reference_of", "kind_of"]


class ReferenceFrame(str, Enum):
    """Where a frame's spatial vectors are expressed (Pinocchio's ``pinocchio.ReferenceFrame``; module docstring)."""

    LOCAL = "LOCAL"
    WORLD = "WORLD"
    LOCAL_WORLD_ALIGNED = "LOCAL_WORLD_ALIGNED"

    def __str__(self) -> str:
        return self.value


class AccelerationKind(str, Enum):
    """A frame acceleration: ``spatial`` (the twist's rate) or ``classical`` (its origin's second derivative)."""

    SPATIAL = "spatial"
    CLASSICAL = "classical"

    def __str__(self) -> str:
        return self.value


LOCAL, WORLD, LOCAL_WORLD_ALIGNED = ReferenceFrame.LOCAL, ReferenceFrame.WORLD, ReferenceFrame.LOCAL_WORLD_ALIGNED
SPATIAL, CLASSICAL = AccelerationKind.SPATIAL, AccelerationKind.CLASSICAL


def reference_of(reference) -> ReferenceFrame:
    """``reference`` as a :class:`ReferenceFrame`: a member or its name in any case (``"local_world_aligned"``)."""
    try:
        return ReferenceFrame(str(getattr(reference, "value", reference)).upper())
    except ValueError:
        raise InvalidInputError(f"reference must be one of {', '.join(r.value for r in ReferenceFrame)}, got "
                                f"{reference!r}") from None


def kind_of(kind) -> AccelerationKind:
    """``kind`` as an :class:`AccelerationKind`: a member or ``"spatial"`` / ``"classical"`` in any case."""
    try:
        return AccelerationKind(str(getattr(kind, "value", kind)).lower())
    except ValueError:
        raise InvalidInputError(f"kind must be one of {', '.join(k.value for k in AccelerationKind)}, got "
                                f"{kind!r}") from None


class FrameModel:
    """The frames of one uncoupled chain, on the engine's columns (module docstring).

    Per frame ``f``: ``column[f]`` the body column carrying it (the last column of its joint; ``-1``: fixed to the
    world), ``ref[f]`` that column's reference point (``-1``: the world origin), ``Rx[f]`` ``(3, 3)`` and
    ``px[f]`` ``(3,)`` the placement ``X_f`` in the column frame (the world pose for a frame fixed to the world),
    ``support[f]`` the columns that move it (the column and its ancestors along the virtual chain).
    """

    def __init__(self, chain: Chain) -> None:
        k = model_of(chain)
        nf = chain.n_frames
        here = chain.frame_placements_ref is not None
        F = np.asarray(chain.frame_placements_ref if here else chain.frame_placements, dtype=float).reshape(nf, 4, 4)
        world = np.asarray(chain.frame_placements, dtype=float).reshape(nf, 4, 4)
        self.column = np.full(nf, -1, dtype=int)
        self.ref = np.full(nf, -1, dtype=int)
        self.Rx = np.empty((nf, 3, 3))
        self.px = np.empty((nf, 3))
        self.support: list[tuple[int, ...]] = []
        for f in range(nf):
            j = chain.frame_bodies[f]
            if j < 0:
                self.Rx[f], self.px[f] = world[f, :3, :3], world[f, :3, 3]
                self.support.append(())
                continue
            c = int(k.joint_last[j])
            self.column[f], self.ref[f] = c, int(k.col_ref[c])
            A, x = k.A[c], k.x[c]
            self.Rx[f] = A.T @ F[f, :3, :3]
            self.px[f] = A.T @ (F[f, :3, 3] - x)
            cols, i = [], c
            while i >= 0:
                cols.append(i)
                i = k.parents[i]
            self.support.append(tuple(sorted(cols)))


@per_chain
def frame_model_of(chain: Chain) -> FrameModel:
    """The cached :class:`FrameModel` of an uncoupled chain."""
    return FrameModel(chain)


def frame_indices(chain: Chain, frame) -> tuple[list[int], bool]:
    """``(indices, single)``: the frames named by ``frame`` (a name, or a sequence of names; ``None``: every frame)
    and whether one name was given (no frame axis); an unknown name is an :class:`InvalidInputError`."""
    if frame is None:
        return list(range(chain.n_frames)), False
    single = isinstance(frame, str)
    names = [frame] if single else list(frame) if isinstance(frame, Sequence) or hasattr(frame, "__iter__") else None
    if names is None:
        raise InvalidInputError(f"robot {chain.name!r}: a frame is a link name (or a sequence of names), got "
                                f"{type(frame).__name__}")
    try:
        return [chain.frame_index(n) for n in names], single
    except KeyError as exc:
        raise InvalidInputError(exc.args[0]) from None


# --------------------------------------------------------------------------- one chunk: batch-first per frame

def _cross(a, b):
    """``a x b`` of ``(..., 3)`` arrays."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _mv(R, x):
    """``R x`` of ``(B, 3, 3)`` and ``(B, 3)`` (no BLAS: per-state results)."""
    return np.einsum("bij,bj->bi", R, x)


class _Chunk:
    """One chunk's kinematics, batch-first: column frames, reference points and, on request, screws, twists and
    accelerations (eqs. 26-27, 39) about each column's reference point."""

    def __init__(self, k, fm: FrameModel, W, qT, vT=None, aT=None, *, screws: bool = False) -> None:
        R, p = _frames(k, qT, W)
        self.R = R.transpose(3, 2, 0, 1)                  # (B, n, 3, 3)
        self.p = p.transpose(2, 1, 0)                     # (B, n, 3)
        self.O = W.O.transpose(2, 1, 0).copy() if k.n_refs else None   # (B, n_refs, 3)
        self.fm, self.B = fm, qT.shape[1]
        # (B, n, 6) each, on request: the screws, the body twists and the accelerations (None when not asked for)
        self.s: Any = None
        self.V: Any = None
        self.A: Any = None
        if screws or vT is not None:
            S = _screws(k, R, p, W)
            self.s = S.transpose(2, 1, 0).copy()          # (B, n, 6)
            if vT is not None:
                V = _twists(k, S, vT, W)
                A = W("A", 6, k.n)
                _bracket(V, S, A, W("t", k.n))
                np.multiply(A, vT, out=A)
                if aT is not None:
                    A += S * aT
                _root_sum(k, A)
                self.V = V.transpose(2, 1, 0).copy()      # body twist of each column's joint
                self.A = A.transpose(2, 1, 0).copy()      # acceleration up to the column (the body's at its last)

    def offset(self, f: int) -> np.ndarray:
        """The world position of frame ``f``'s reference point ``(B, 3)`` (zeros: the world origin)."""
        r = self.fm.ref[f]
        return np.zeros((self.B, 3)) if r < 0 or self.O is None else self.O[:, r]

    def pose(self, f: int) -> tuple[np.ndarray, np.ndarray]:
        """``(R_f, p_f)``, ``(B, 3, 3)`` and ``(B, 3)``, ``p_f`` about the reference point."""
        c, Rx, px = self.fm.column[f], self.fm.Rx[f], self.fm.px[f]
        if c < 0:
            return np.broadcast_to(Rx, (self.B, 3, 3)), np.broadcast_to(px, (self.B, 3))
        Rc = self.R[:, c]
        return np.einsum("bij,jk->bik", Rc, Rx), self.p[:, c] + np.einsum("bij,j->bi", Rc, px)

    def express(self, f: int, x: np.ndarray, reference: ReferenceFrame, Rf, pf) -> np.ndarray:
        """A screw ``x = (w; v)`` about frame ``f``'s reference point, ``(B, 6)`` or ``(B, 6, m)`` columns, in
        ``reference`` (module docstring)."""
        cols = x.ndim == 3
        w, v = (x[:, :3], x[:, 3:]) if not cols else (np.swapaxes(x[:, :3], 1, 2), np.swapaxes(x[:, 3:], 1, 2))
        if reference is WORLD:
            o = self.offset(f)
            out_v = v + _cross(o[:, None] if cols else o, w)
            out_w = w
        else:
            out_w, out_v = w, v + _cross(w, pf[:, None] if cols else pf)
            if reference is LOCAL:
                Rt = np.swapaxes(Rf, 1, 2)
                if cols:
                    out_w, out_v = np.einsum("bij,bmj->bmi", Rt, out_w), np.einsum("bij,bmj->bmi", Rt, out_v)
                else:
                    out_w, out_v = _mv(Rt, out_w), _mv(Rt, out_v)
        out = np.concatenate([out_w, out_v], axis=-1)
        return np.swapaxes(out, 1, 2) if cols else out


def _pose_core(fm, idx):
    def core(k, W, out, qT):
        ch = _Chunk(k, fm, W, qT)
        out[...] = 0.0
        for i, f in enumerate(idx):
            Rf, pf = ch.pose(f)
            out[:, i, :3, :3] = Rf
            out[:, i, :3, 3] = pf + ch.offset(f)
            out[:, i, 3, 3] = 1.0
    return core


def _jacobian_core(fm, idx, reference):
    def core(k, W, out, qT):
        ch = _Chunk(k, fm, W, qT, screws=True)
        out[...] = 0.0
        for i, f in enumerate(idx):
            cols = list(fm.support[f])
            if not cols:
                continue
            Rf, pf = ch.pose(f)
            out[:, i][..., cols] = ch.express(f, np.swapaxes(ch.s[:, cols], 1, 2), reference, Rf, pf)
    return core


def _motion_core(fm, idx, reference, what, kind=SPATIAL):
    """Twists (``what`` "twist"), ``Jdot v`` ("jdot_v": ``a = 0``) or accelerations ("acceleration")."""
    def core(k, W, out, qT, vT, aT=None):
        ch = _Chunk(k, fm, W, qT, vT, aT)
        out[...] = 0.0
        for i, f in enumerate(idx):
            c = fm.column[f]
            if c < 0:
                continue
            Rf, pf = ch.pose(f)
            V = ch.express(f, ch.V[:, c], reference, Rf, pf)
            if what == "twist":
                out[:, i] = V
                continue
            A = ch.express(f, ch.A[:, c], reference, Rf, pf)
            classical = kind is CLASSICAL or (what == "jdot_v" and reference is LOCAL_WORLD_ALIGNED)
            if classical:                                 # the origin's acceleration: + (0; omega x v)
                A[:, 3:] += _cross(V[:, :3], V[:, 3:])
            out[:, i] = A
    return core


def _drop(single: bool, x: np.ndarray, tail: int) -> np.ndarray:
    """``x`` ``(..., n_f) + tail``, the frame axis dropped when one frame was named."""
    return np.take(x, 0, axis=x.ndim - tail - 1) if single else x


# --------------------------------------------------------------------------- the public functions

def frame_poses(chain: Chain, q, frames=None) -> np.ndarray:
    """The frames' poses ``F_f = T_c(q) X_f`` in the world, homogeneous ``[[R_f, p_f], [0, 1]]``.

    ``(..., nq) -> (..., n_f, 4, 4)``, every frame of :attr:`~phasescrew.Chain.frame_names` in that order
    (``frames``: a name or a sequence of names instead; one name gives ``(..., 4, 4)``). Pinocchio's
    ``framesForwardKinematics`` then ``data.oMf``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return frame_poses(c.uncoupled, c.q(q), frames)
    idx, single = frame_indices(chain, frames)
    fm = frame_model_of(chain)
    out = _run(chain, _pose_core(fm, idx), (q,), 40 * chain.n_columns + 32 * len(idx), (len(idx), 4, 4),
               linear=True)
    return _drop(single, out, 2)


def frame_velocity(chain: Chain, q, v, frame, reference=LOCAL) -> np.ndarray:
    """The frame's twist ``(omega; v)`` in ``reference``, ``(..., 6)`` (``(..., n_f, 6)`` for several frames).

    ``= frame_jacobian(q, frame, reference) v``; WORLD: ``sum_{c <= f} s_c v_c`` (eq. 27). Pinocchio's
    ``getFrameVelocity``.
    """
    reference = reference_of(reference)
    if chain.has_mimic:
        c = coupling_of(chain)
        return frame_velocity(c.uncoupled, c.q(q), c.v(v), frame, reference)
    idx, single = frame_indices(chain, frame)
    fm = frame_model_of(chain)
    out = _run(chain, _motion_core(fm, idx, reference, "twist"), (q, v), 60 * chain.n_columns + 24 * len(idx),
               (len(idx), 6), linear=True)
    return _drop(single, out, 1)


def frame_jacobian(chain: Chain, q, frame, reference=LOCAL) -> np.ndarray:
    """The frame Jacobian ``J_f`` in ``reference``, rows ``(omega; v)``: ``(..., 6, nv)`` (``(..., n_f, 6, nv)``).

    Column ``c`` is the current screw ``s_c`` (eq. 26) of every column that moves the frame (its body's joint
    and the joints above), zero for the others, expressed in ``reference`` (module docstring):
    ``J_f v = frame_velocity(q, v, frame, reference)``. With coupled mimic joints ``J = J_u S``. Pinocchio's
    ``computeJointJacobians`` then ``getFrameJacobian``.
    """
    reference = reference_of(reference)
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.force(frame_jacobian(c.uncoupled, c.q(q), frame, reference), axis=-1)
    idx, single = frame_indices(chain, frame)
    fm = frame_model_of(chain)
    nv = chain.nv
    out = _run(chain, _jacobian_core(fm, idx, reference), (q,), 40 * chain.n_columns + 12 * nv * len(idx),
               (len(idx), 6, nv), linear=True)
    return _drop(single, out, 2)


def frame_jacobian_dot_v(chain: Chain, q, v, frame, reference=LOCAL) -> np.ndarray:
    """``Jdot_f v``, the rate of the frame Jacobian along the motion times ``v``, ``(..., 6)`` (``(..., n_f, 6)``).

    ``= d/dt (J_f(q(t)) v)`` at fixed ``v`` along ``q(t) = q (+) t v``: the frame's acceleration at ``a = 0``,
    spatial in ``WORLD`` and ``LOCAL`` (``sum_c [V_j, s_c] v_c``, eq. 39, expressed there), *classical* in
    ``LOCAL_WORLD_ALIGNED`` (the spatial one plus ``(0; omega x v)``: the rate of ``(omega; dp_f/dt)``).
    Pinocchio's ``getFrameJacobianTimeVariation`` times ``v``.
    """
    reference = reference_of(reference)
    if chain.has_mimic:
        c = coupling_of(chain)
        return frame_jacobian_dot_v(c.uncoupled, c.q(q), c.v(v), frame, reference)
    idx, single = frame_indices(chain, frame)
    fm = frame_model_of(chain)
    out = _run(chain, _motion_core(fm, idx, reference, "jdot_v"), (q, v), 80 * chain.n_columns + 24 * len(idx),
               (len(idx), 6), linear=True)
    return _drop(single, out, 1)


def frame_acceleration(chain: Chain, q, v, a, frame, reference=LOCAL, kind=SPATIAL) -> np.ndarray:
    """The frame's acceleration in ``reference``, ``(..., 6)`` (``(..., n_f, 6)``), ``(alpha; a)``.

    ``kind="spatial"``: the twist's rate ``sum_c (s_c a_c + [V_j, s_c] v_c)`` (eq. 39) expressed in
    ``reference`` (Pinocchio's ``getFrameAcceleration``); ``"classical"``: that plus ``(0; omega x v)``, ``v``
    the twist's linear part in ``reference`` (``getFrameClassicalAcceleration``; in ``LOCAL_WORLD_ALIGNED`` the
    frame origin's ``d^2 p_f / dt^2``). ``= J_f a + Jdot_f v`` for the spatial kind in ``WORLD`` and
    ``LOCAL``, for the classical kind in ``LOCAL_WORLD_ALIGNED``.
    """
    reference, kind = reference_of(reference), kind_of(kind)
    if chain.has_mimic:
        c = coupling_of(chain)
        return frame_acceleration(c.uncoupled, c.q(q), c.v(v), c.v(a), frame, reference, kind)
    idx, single = frame_indices(chain, frame)
    fm = frame_model_of(chain)
    out = _run(chain, _motion_core(fm, idx, reference, "acceleration", kind), (q, v, a),
               90 * chain.n_columns + 24 * len(idx), (len(idx), 6), linear=True)
    return _drop(single, out, 1)
