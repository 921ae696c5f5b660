"""Kinematics in the paper's screw form: current screws, twists, inertias and co-screws (eqs. 25-27, 32-33).

Every function takes a :class:`~phasescrew.Chain` and ``q`` of shape
``(..., nq)`` (and ``v`` of shape ``(..., nv)``) with any leading batch axes;
screws are ``(w; v)`` and co-screws ``(angular; linear)``, both about the
world origin (computed about each subtree's reference point, a moving root's
or a far fixed root's, and moved back, see :mod:`phasescrew.engine._model`). Per-body results have one row
per joint (``chain.n_joints``), per-column results one row per motion column
(``chain.n_columns``); for a chain of 1-DoF joints both are ``dof``.
"""

from __future__ import annotations

import numpy as np

from ...algebra import screw as sc
from ...model.record import QUATERNION_OFFSET, Chain
from ...model.frames import spatial_inertia
from ._batch import _flatten, _run, _screw_out
from .._coupling import coupling_of
from ._kernels import (_body_state, _coscrews_to_origin, _frames, _gravity_k, _origin_offsets, _screws,
                       _screws_to_origin, _twists)
from ._ops import _apply_inertia

__all__ = ["current_screws", "space_jacobian", "link_poses", "link_twists", "link_inertias",
           "momentum_coscrews", "gravity_coscrews", "total_momentum", "neutral_configuration", "integrate"]


def _bodies(k, X):
    """The rows of the joints' bodies (their last columns) of a ``(K, n, B)`` array (all rows for 1-DoF joints)."""
    return X if k.one_dof else X[:, k.joint_last]


def _uncoupled(chain: Chain, q, v=None):
    """``(chain_u, q_u[, v_u])``: the uncoupled twin of a chain with mimic joints (:mod:`._coupling`)."""
    c = coupling_of(chain)
    return (c.uncoupled, c.q(q)) if v is None else (c.uncoupled, c.q(q), c.v(v))


def current_screws(chain: Chain, q) -> np.ndarray:
    """``s_c(q)``, eq. 26: each motion column's home screw moved by the exponentials of its ancestors.

    ``(..., nq) -> (..., n_columns, 6)``, ``(w; v)`` at the world origin. A
    planar or floating joint's columns are the world screws of its child-frame
    unit motions; a coupled mimic joint keeps its own column.
    """
    if chain.has_mimic:
        return current_screws(*_uncoupled(chain, q))

    def core(k, W, out, qT):
        R, p = _frames(k, qT, W)
        _screw_out(out, _screws_to_origin(k, _screws(k, R, p, W), W, np.arange(k.n)))
    return _run(chain, core, (q,), 40 * chain.n_columns, (chain.n_columns, 6), linear=True)


def space_jacobian(chain: Chain, q) -> np.ndarray:
    """Space Jacobian ``(..., 6, nv)``: columns are the current screws (eqs. 25-27).

    ``V_n = J(q) v`` only for a serial chain's last link; in a tree column
    ``c`` is nonzero for every link (select the ancestors with
    ``chain.is_ancestor``). With coupled mimic joints ``J = J_u S``: the
    master's column gains the multiplier times the mimic's.
    """
    if chain.has_mimic:
        return coupling_of(chain).force(space_jacobian(*_uncoupled(chain, q)), axis=-1)
    return np.swapaxes(current_screws(chain, q), -1, -2)


def link_poses(chain: Chain, q) -> tuple[np.ndarray, np.ndarray]:
    """Displacement ``g_j = (R_j, p_j)`` of each body from its home pose.

    ``(..., n_joints, 3, 3)`` and ``(..., n_joints, 3)``, positions in the world.
    """
    if chain.has_mimic:
        return link_poses(*_uncoupled(chain, q))
    nj = chain.n_joints

    def core(k, W, out, qT):
        R, p = _frames(k, qT, W)                  # T_j = g_j H_j, so g_j = T_j H_j^-1
        last = k.joint_last
        O = _origin_offsets(k, W, last)
        Rt = R[:, :, last].transpose(3, 2, 0, 1)  # (B, nj, 3, 3)
        Rg = Rt @ np.swapaxes(k.A[last], 1, 2)
        pw = p[:, last] if O is None else p[:, last] + O
        pg = pw.transpose(2, 1, 0) - (Rg @ k.x_world[last][:, :, None])[..., 0]
        out[..., :9] = Rg.reshape(Rg.shape[:2] + (9,))
        out[..., 9:] = pg
    out = _run(chain, core, (q,), 60 * chain.n_columns, (nj, 12), linear=True)
    return out[..., :9].reshape(out.shape[:-1] + (3, 3)), out[..., 9:]


def link_twists(chain: Chain, q, v) -> np.ndarray:
    """``V_j = sum_{k ancestor of j} s_k v_k`` (eq. 27), ``(..., n_joints, 6)``: each body's twist at the origin."""
    if chain.has_mimic:
        return link_twists(*_uncoupled(chain, q, v))

    def core(k, W, out, qT, vT):
        R, p = _frames(k, qT, W)
        V = _bodies(k, _twists(k, _screws(k, R, p, W), vT, W))
        _screw_out(out, _screws_to_origin(k, V if k.one_dof else V.copy(), W, k.joint_last))
    return _run(chain, core, (q, v), 50 * chain.n_columns, (chain.n_joints, 6), linear=True)


def link_inertias(chain: Chain, q) -> np.ndarray:
    """``N_j(q)`` of eq. 32 in the world frame about the origin, ``(..., n_joints, 6, 6)``."""
    if chain.has_mimic:
        return link_inertias(*_uncoupled(chain, q))

    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W)
        hI = _bodies(k, hI)
        h = hI[:3].transpose(2, 1, 0)
        I = hI[3:].transpose(2, 1, 0)[..., [[0, 3, 4], [3, 1, 5], [4, 5, 2]]]
        m = np.broadcast_to(k.m[k.joint_last], h.shape[:-1])
        O = _origin_offsets(k, W, k.joint_last)
        if O is not None:                         # the inertia about o moved to the origin (a translation by o)
            o = O.transpose(2, 1, 0)
            u = h + 0.5 * m[..., None] * o
            I = I + 2.0 * np.sum(u * o, axis=-1)[..., None, None] * np.eye(3) - o[..., :, None] * u[..., None, :] \
                - u[..., :, None] * o[..., None, :]
            h = h + m[..., None] * o
        out[...] = spatial_inertia(m, h, I)
    return _run(chain, core, (q,), 120 * chain.n_columns, (chain.n_joints, 6, 6), linear=True)


def momentum_coscrews(chain: Chain, q, v) -> np.ndarray:
    """``P_j = N_j V_j`` (eq. 33), ``(..., n_joints, 6)`` (angular; linear) about the world origin."""
    if chain.has_mimic:
        return momentum_coscrews(*_uncoupled(chain, q, v))

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        P = _bodies(k, _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), W("t", k.n)))
        _screw_out(out, _coscrews_to_origin(k, P if k.one_dof else P.copy(), W, k.joint_last))
    return _run(chain, core, (q, v), 80 * chain.n_columns, (chain.n_joints, 6), linear=True)


def total_momentum(chain: Chain, q, v) -> np.ndarray:
    """The robot's momentum co-screw ``sum_j P_j`` (eq. 33 summed) at the world origin, ``(..., 6)`` (angular; linear).

    Pinocchio's centroidal momentum ``h_G`` moved from the centre of mass
    ``c`` to the origin: ``(k_G + c x l; l)``.
    """
    if chain.has_mimic:
        return total_momentum(*_uncoupled(chain, q, v))

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), W("t", k.n))
        out[...] = np.sum(_coscrews_to_origin(k, P, W, np.arange(k.n)), axis=1).T
    return _run(chain, core, (q, v), 80 * chain.n_columns, (6,), linear=True)


def gravity_coscrews(chain: Chain, q) -> np.ndarray:
    """``G_j = (c_j x m_j g; m_j g)``, the gravity wrench on body j about the origin, ``(..., n_joints, 6)``."""
    if chain.has_mimic:
        return gravity_coscrews(*_uncoupled(chain, q))

    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        G = _bodies(k, _gravity_k(k, hI[:3], W, W("G", 6, k.n)))
        _screw_out(out, _coscrews_to_origin(k, G if k.one_dof else G.copy(), W, k.joint_last))
    return _run(chain, core, (q,), 60 * chain.n_columns, (chain.n_joints, 6), linear=True)


# --------------------------------------------------------------------------- the configuration space

def neutral_configuration(chain: Chain) -> np.ndarray:
    """``q`` of the home pose, ``(nq,)``: zeros, and the unit quaternion ``(0, 0, 0, 1)`` of each floating and
    spherical joint."""
    q = np.zeros(chain.nq)
    for j, t in enumerate(chain.joint_types):
        if t in QUATERNION_OFFSET and chain.joint_nq[j]:
            q[chain.q_index[j] + QUATERNION_OFFSET[t] + 3] = 1.0
    return q


def integrate(chain: Chain, q, v) -> np.ndarray:
    """``q (+) v``: the configuration reached from ``q`` by the velocity ``v`` held for unit time, ``(..., nq)``.

    1-DoF joints add (``q + v``); a floating joint moves its child frame by
    the exponential of the child-frame twist ``(omega; v)``,
    ``T(q (+) v) = T(q) exp(v)`` (SE(3)), a spherical one by
    ``R(q (+) v) = R(q) exp([omega])`` (SO(3)), a planar one by the exponential of
    SE(2); quaternions come back normalised. Pinocchio's ``integrate``, in
    phasescrew's coordinates. The curve ``t -> q (+) t v`` is the group
    motion along which ``dM/dt = C(q, v) + C(q, v)^T``.
    """
    lead, (q, v) = _flatten(chain, q, v)
    out = np.array(q, dtype=float)
    for j, t in enumerate(chain.joint_types):
        qi, vi, nq = chain.q_index[j], chain.v_index[j], chain.joint_nq[j]
        if nq == 0:
            continue
        if t == "floating":
            quat = q[:, qi + 3:qi + 7]
            quat = quat / np.linalg.norm(quat, axis=1, keepdims=True)
            R0 = _rotation(quat)
            _, dp = sc.exp(v[:, vi:vi + 6])
            out[:, qi:qi + 3] = q[:, qi:qi + 3] + (R0 @ dp[:, :, None])[:, :, 0]
            new = _quaternion_product(quat, _exp_quaternion(v[:, vi:vi + 3]))
            out[:, qi + 3:qi + 7] = new / np.linalg.norm(new, axis=1, keepdims=True)
        elif t == "spherical":
            quat = q[:, qi:qi + 4]
            new = _quaternion_product(quat / np.linalg.norm(quat, axis=1, keepdims=True),
                                      _exp_quaternion(v[:, vi:vi + 3]))
            out[:, qi:qi + 4] = new / np.linalg.norm(new, axis=1, keepdims=True)
        elif t == "planar":
            twist = np.zeros((q.shape[0], 6))
            twist[:, 3:5] = v[:, vi:vi + 2]
            twist[:, 2] = v[:, vi + 2]
            _, dp = sc.exp(twist)
            c, s = np.cos(q[:, qi + 2]), np.sin(q[:, qi + 2])
            out[:, qi] = q[:, qi] + c * dp[:, 0] - s * dp[:, 1]
            out[:, qi + 1] = q[:, qi + 1] + s * dp[:, 0] + c * dp[:, 1]
            out[:, qi + 2] = q[:, qi + 2] + v[:, vi + 2]
        else:
            out[:, qi] = q[:, qi] + v[:, vi]
    return out.reshape(lead + (chain.nq,))


def _rotation(quat) -> np.ndarray:
    x, y, z, w = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=-1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=-1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=-2)


def _quaternion_product(a, b) -> np.ndarray:
    """Hamilton product ``a b`` of quaternions ``(x, y, z, w)``, ``(B, 4)``."""
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], axis=1)


def _exp_quaternion(w) -> np.ndarray:
    """The unit quaternion of the rotation ``exp([w])``, ``(B, 3) -> (B, 4)`` (series below 1e-6 rad)."""
    a = np.linalg.norm(w, axis=1)
    small = a < 1e-6
    half = np.where(small, 0.5 - a * a / 48.0, np.sin(0.5 * a) / np.where(small, 1.0, a))
    return np.concatenate([w * half[:, None], np.cos(0.5 * a)[:, None]], axis=1)
