"""The recursions behind :mod:`.derivatives`: one chunk of states, batch-first ``(B, n, 6)`` screws.

The derivations are in :mod:`.derivatives` (and ``docs/derivatives.md``);
this module holds the arithmetic. Every quantity is a world-frame screw or
co-screw about the column's reference point (the origin, a moving root's
position, or a far fixed root's ``o_r``, see :mod:`._model`): the
derivatives are scalars built from them, so the point does not enter.

Notation (per motion column ``c``, ``J(c)`` its joint, ``B(c)`` the joint's
body column, ``l(c)`` the body column of the parent joint or none): ``s_c``
the screw, ``V_c`` the body twist of ``J(c)``, ``A_c = dV/dt - a_g`` its
acceleration with gravity ``a_g = (0; g)`` moved into it, ``N_c`` the
body's inertia (zero on the massless columns of a multi-DoF joint), and the
composites ``X^c`` summed over the subtree of ``J(c)``.
"""

from __future__ import annotations

import numpy as np

from ._kernels import _body_state

__all__ = []


def _cross(a, b):
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def bracket(a, b):
    """``[a, b] = ad(a) b = (wa x wb; wa x vb + va x wb)``, ``(..., 6)``."""
    return np.concatenate([_cross(a[..., :3], b[..., :3]),
                           _cross(a[..., :3], b[..., 3:]) + _cross(a[..., 3:], b[..., :3])], axis=-1)


def cobracket(a, P):
    """``{a, P} = -ad(a)^T P = (wa x n + va x f; wa x f)``, ``(..., 6)`` (a screw ``a``, a co-screw ``P = (n; f)``)."""
    return np.concatenate([_cross(a[..., :3], P[..., :3]) + _cross(a[..., 3:], P[..., 3:]),
                           _cross(a[..., :3], P[..., 3:])], axis=-1)


def _hat(w):
    """``[w]``, ``(..., 3) -> (..., 3, 3)``."""
    z = np.zeros(w.shape[:-1])
    return np.stack([np.stack([z, -w[..., 2], w[..., 1]], -1), np.stack([w[..., 2], z, -w[..., 0]], -1),
                     np.stack([-w[..., 1], w[..., 0], z], -1)], axis=-2)


def ad_matrix(s):
    """``ad(s) = [[ [w], 0 ], [ [v], [w] ]]``, ``(..., 6) -> (..., 6, 6)``."""
    out = np.zeros(s.shape[:-1] + (6, 6))
    W, Vh = _hat(s[..., :3]), _hat(s[..., 3:])
    out[..., :3, :3] = W
    out[..., 3:, 3:] = W
    out[..., 3:, :3] = Vh
    return out


def cobracket_matrix(P):
    """The matrix ``X(P)`` with ``X(P) z = {z, P}``: ``[[-[n], -[f]], [-[f], 0]]``, ``(..., 6) -> (..., 6, 6)``."""
    out = np.zeros(P.shape[:-1] + (6, 6))
    Fh = _hat(P[..., 3:])
    out[..., :3, :3] = -_hat(P[..., :3])
    out[..., :3, 3:] = -Fh
    out[..., 3:, :3] = -Fh
    return out


def _mv(A, x):
    """``A x`` for stacks ``(..., 6, 6)``, ``(..., 6)``."""
    return np.einsum("...ab,...b->...a", A, x)


def _dots(X, Y):
    """``[..., i, k] = X_i . Y_k``: ``(B, n, 6)``, ``(B, n, 6) -> (B, n, n)`` (no BLAS: per-state results)."""
    return np.einsum("bix,bkx->bik", X, Y)


class Structure:
    """The column structure the recursions need, at the joint level (cached on the model)."""

    def __init__(self, chain, k) -> None:
        n = k.n
        self.n = n
        self.parents = k.parents                       # virtual chain of the columns
        self.col_joint = np.asarray(k.col_joint)
        nj = chain.n_joints
        self.body = np.array([int(k.joint_last[j]) for j in self.col_joint], dtype=int)
        first = np.array(chain.column_index, dtype=int)
        self.lam = np.array([k.parents[first[j]] for j in self.col_joint], dtype=int)
        janc = np.zeros((nj, nj), dtype=bool)             # [a, b]: joint a is b or an ancestor of b
        for b in range(nj):
            a = b
            while a >= 0:
                janc[a, b] = True
                a = chain.parents[a]
        J = self.col_joint
        self.rel = janc[J[None, :], J[:, None]]           # [i, k]: J(k) is J(i) or an ancestor of it
        self.strict = janc[J[:, None], J[None, :]] & (J[:, None] != J[None, :])   # [i, k]: J(i) strictly above J(k)
        self.g = np.array(chain.gravity, dtype=float)

    def root_sum(self, X):
        """In place along axis 1: ``X_c <- sum over the column's ancestors (virtual chain) and itself``."""
        for c in range(self.n):
            par = self.parents[c]
            if par >= 0:
                X[:, c] += X[:, par]
        return X

    def subtree_sum(self, X):
        """In place along axis 1: ``X_c <- sum over the column's descendants (virtual chain) and itself``."""
        for c in range(self.n - 1, -1, -1):
            par = self.parents[c]
            if par >= 0:
                X[:, par] += X[:, c]
        return X

    def at_parent(self, X, fill):
        """``X`` at ``l(c)`` for each column (``fill`` where the joint is a root), ``(B, n, ...)``."""
        out = X[:, np.maximum(self.lam, 0)].copy()
        out[:, self.lam < 0] = fill
        return out

    def combine(self, lower_rel, upper_strict):
        """``lower_rel`` where ``J(k)`` is ``J(i)`` or above it, ``upper_strict`` where ``J(i)`` is strictly above."""
        return np.where(self.rel, lower_rel, np.where(self.strict, upper_strict, 0.0))


def body_state(k, W, qT):
    """Screws ``s`` ``(B, n, 6)`` and inertias ``N`` ``(B, n, 6, 6)`` (eq. 32) of a chunk, about the reference points."""
    S, hI = _body_state(k, qT, W)
    s = np.ascontiguousarray(S.transpose(2, 1, 0))
    h = hI[:3].transpose(2, 1, 0)
    Ip = hI[3:9].transpose(2, 1, 0)
    B, n = s.shape[:2]
    N = np.zeros((B, n, 6, 6))
    idx = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
    for i, (a, b) in enumerate(idx):
        N[..., a, b] = Ip[..., i]
        N[..., b, a] = Ip[..., i]
    H = _hat(h)
    N[..., :3, 3:] = H
    N[..., 3:, :3] = -H
    N[..., 3:, 3:] = k.m[None, :, None, None] * np.eye(3)
    return s, N


def kinematics(st, s, v, a, gravity):
    """Body twists ``V`` and accelerations ``A = dV/dt - a_g`` per column (of the column's joint body)."""
    Vc = s * v[..., None]
    st.root_sum(Vc)
    V = Vc[:, st.body]
    Ac = s * a[..., None] + bracket(V, s) * v[..., None]
    st.root_sum(Ac)
    ag = np.zeros(6)
    if gravity:
        ag[3:] = st.g
    A = Ac[:, st.body] - ag
    return V, A, ag


def rnea_derivatives(st, s, N, v, a, gravity=True, momentum=False):
    """``(dtau_dq, dtau_dv)`` ``(B, n, n)``; with ``momentum``, also ``(dpsi_dq, dpsi_dv)`` of ``psi = g - C^T v``.

    See :func:`phasescrew.engine.numpy.derivatives.inverse_dynamics_derivatives`
    and :func:`~phasescrew.engine.numpy.derivatives.momentum_rate_derivatives` for
    the formulas.
    """
    V, A, ag = kinematics(st, s, v, a, gravity)
    P = _mv(N, V)
    f = _mv(N, A) + cobracket(V, P)
    adV = ad_matrix(V)
    D = -N @ adV - np.swapaxes(adV, -1, -2) @ N + cobracket_matrix(P)
    Nc, Dc, F = st.subtree_sum(N.copy()), st.subtree_sum(D), st.subtree_sum(f)
    Vl = st.at_parent(V, 0.0)
    Al = st.at_parent(A, -ag)
    z = bracket(s, Vl)
    y = bracket(s, Al) - bracket(z, Vl)
    e = bracket(V + Vl, s)
    r = _mv(Nc, s)                                           # N^c_i s_i
    t = np.einsum("bnyx,bny->bnx", Dc, s)                    # D^c_i^T s_i
    wq = -cobracket(s, F) + _mv(Nc, y) + _mv(Dc, z)
    wv = _mv(Nc, e) + _mv(Dc, s)
    dq = st.combine(-(_dots(r, y) + _dots(t, z)), -_dots(s, wq))
    dv = st.combine(_dots(r, e) + _dots(t, s), _dots(s, wv))
    if not momentum:
        return dq, dv
    Pc = st.subtree_sum(P.copy())
    Gc = _mv(Nc, np.broadcast_to(ag, s.shape))
    sigma = bracket(s, V)
    rho = cobracket(s, Pc)
    Ns = _mv(Nc, sigma)
    sg = bracket(s, np.broadcast_to(ag, s.shape))
    dpsi_dv = st.combine(_dots(Ns - rho, s), _dots(sigma, r))
    dpsi_dq = st.combine(_dots(rho - Ns, z) + _dots(r, sg),
                         _dots(sigma, cobracket(s, Pc) - _mv(Nc, z)) - _dots(s, cobracket(s, Gc) - _mv(Nc, sg)))
    return dq, dv, dpsi_dq, dpsi_dv


def gravity_derivative(st, s, N):
    """``dg/dq`` ``(B, n, n)``: the static terms of :func:`rnea_derivatives` only (no twist, no ``D``)."""
    ag = np.zeros(6)
    ag[3:] = st.g
    Nc = st.subtree_sum(N.copy())
    r = _mv(Nc, s)
    sg = bracket(s, np.broadcast_to(ag, s.shape))           # [s_k, a_g]
    Gc = _mv(Nc, np.broadcast_to(ag, s.shape))
    return st.combine(_dots(r, sg), _dots(s, _mv(Nc, sg) - cobracket(s, Gc)))


def mass_matrix_derivative(st, s, N):
    """``dM[b, i, j, k] = dM_ij/dq_k`` ``(B, n, n, n)`` (formulas in :func:`.derivatives.mass_matrix_derivative`)."""
    Nc = st.subtree_sum(N.copy())
    r = _mv(Nc, s)                                           # N^c_i s_i
    T = bracket(s[:, :, None, :], s[:, None, :, :])          # [s_j, s_k]   (B, n, n, 6)
    Y = np.einsum("bkxy,biy->bkix", Nc, s)                   # N^c_k s_i    (B, n, n, 6)
    rel, strict = st.rel, st.strict
    mask_b = strict[None, :, :] & rel[:, None, :]          # [i, j, k]: J(j) strictly above J(k), J(k) <= J(i)
    mask_c = np.broadcast_to(strict[:, None, :], mask_b.shape)   # J(i) strictly above J(k)
    X = np.einsum("bjkx,bix->bijk", T, r) * mask_b
    X += (np.einsum("bjkx,bkix->bijk", T, Y) + np.einsum("bikx,bkjx->bijk", T, Y)) * mask_c
    out = np.where(rel[None, :, :, None], X, np.swapaxes(X, 1, 2))
    related = rel | rel.T
    out *= related[None, :, :, None]
    return out
