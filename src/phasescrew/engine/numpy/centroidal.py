r"""The centre of mass and the centroidal momentum: eq. 33's co-screws summed and moved to the centre of mass (numpy).

The robot's momentum about the world origin is the co-screw ``h_O = sum_j
P_j = sum_j N_j V_j`` (eq. 33 summed, :func:`~phasescrew.engine.total_momentum`);
the *centroidal* momentum is the same co-screw about the centre of mass
``c = sum_j h_j / m`` (``h_j = m_j c_j`` the first moments of eq. 32), world
axes, **angular first** (phasescrew's co-screws; Pinocchio's ``hg`` is
``(linear; angular)``)::

    h_G = (k_G; l) = (n_O - c x l; l),        l = m dc/dt

(a co-screw ``(n; f)`` about ``o`` is ``(n + (o - c) x f; f)`` about ``c``).
Column ``k`` of the centroidal momentum matrix ``A_G`` (Orin and Goswami's) is
the composite inertia of the subtree of ``k``'s joint applied to its screw,
``N^c_k s_k``, moved to ``c``: ``h_G = A_G v``. Its linear part is
``m J_com``: the centre of mass Jacobian is ``(N^c_k s_k)_lin / m =
(m^c_k v_k - h^c_k x w_k) / m``. The rate about the moving centre of mass is
the rate about a fixed point moved there (``dc/dt x l = 0``):
``dh_G/dt = A_G a + dA_G/dt v``, the co-screw ``sum_j (N_j A_j + {V_j, N_j
V_j})`` (eq. 41's body forces without gravity, ``A_j`` the spatial
accelerations of eq. 39) moved to ``c``. On a free base with no joint force,
at ``a = FD(q, v, 0)`` it is gravity's wrench ``(0; m g)``.

Derivatives (:func:`centroidal_derivatives`, Pinocchio's
``computeCentroidalDynamicsDerivatives``): in the tangent space like every
``q``-derivative of the engine (:mod:`.derivatives`); about a fixed point,
``d h_O/dq_k = {s_k, P^c_K} - N^c_K [s_k, V_l]`` and ``d(dh_O/dt)/dq_k``,
``d(dh_O/dt)/dv_k`` are the RNEA recursion's ``-wq_k``, ``wv_k`` without
gravity (the derivative of the subtree's composite force); the move to the
centre of mass adds ``(l x J_com,k; 0)`` (and ``(dl/dt x J_com,k; 0)``)
because ``c`` moves with ``q``.

Shapes: ``q`` ``(..., nq)``, ``v, a`` ``(..., nv)``; ``(..., 3)``, ``(..., 3, nv)``, ``(..., 6)``,
``(..., 6, nv)``. A robot without mass has no centre of mass: NaN.
"""

from __future__ import annotations

import numpy as np

from ...model.record import Chain
from ._batch import _run
from .._cache import per_chain
from .._coupling import coupling_of
from ._deriv_core import Structure, ad_matrix, body_state, bracket, cobracket, cobracket_matrix, kinematics
from .._model import model_of

__all__ = ["center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum",
           "centroidal_momentum_rate", "centroidal_derivatives"]


@per_chain
def _structure(chain) -> Structure:
    return Structure(chain, model_of(chain))


def _cross(a, b):
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _mv(A, x):
    return np.einsum("...ab,...b->...a", A, x)


class _Mass:
    """One chunk's inertias about the columns' reference points and the centre of mass (module docstring).

    ``s`` ``(B, n, 6)``, ``N`` ``(B, n, 6, 6)``; ``d`` ``(B, n, 3)`` is each column's reference point minus the
    centre of mass, ``c`` ``(B, 3)`` the centre of mass in the world.
    """

    def __init__(self, k, W, qT) -> None:
        s, N = body_state(k, W, qT)
        self.s, self.N, self.k = s, N, k
        B, n = s.shape[:2]
        h = np.stack([N[..., 2, 4], N[..., 0, 5], N[..., 1, 3]], axis=-1)          # N[:3, 3:] = [h]
        off = np.zeros((B, n, 3))                                                   # o_c - o_pivot
        pivot = np.zeros((B, 3))
        if k.n_refs:
            O = W.O.transpose(2, 1, 0)                                              # (B, n_refs, 3)
            pivot = O[:, 0].copy()
            for r in range(k.n_refs):
                off[:, k.col_ref == r] = (O[:, r] - pivot)[:, None]
            off[:, k.col_ref < 0] = -pivot[:, None]
        self.m = float(np.sum(k.m))
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = (np.sum(h, axis=1) + np.einsum("n,bnx->bx", k.m, off)) / self.m     # c - o_pivot
        self.c = rel + pivot
        self.d = off - rel[:, None]

    def shift(self, X, cols=None):
        """Co-screws ``X`` ``(B, n, 6)`` (or ``(B, 6)`` with one column's point, ``cols``) about the columns'
        reference points, moved to the centre of mass: ``(n + d x f; f)``."""
        d = self.d if cols is None else self.d[:, cols]
        return np.concatenate([X[..., :3] + _cross(d, X[..., 3:]), X[..., 3:]], axis=-1)

    def composite_columns(self, st):
        """``N^c_k s_k`` ``(B, n, 6)``: each column's composite inertia applied to its screw (about its point)."""
        Nc = st.subtree_sum(self.N.copy())
        return Nc, _mv(Nc, self.s)


def _ag(M: _Mass, st) -> np.ndarray:
    """``A_G`` ``(B, 6, n)``."""
    _, Y = M.composite_columns(st)
    return np.swapaxes(M.shift(Y), 1, 2)


def _uncoupled(chain, *arrays):
    c = coupling_of(chain)
    return c, c.uncoupled, c.q(arrays[0]), *(c.v(x) for x in arrays[1:])


def center_of_mass(chain: Chain, q) -> np.ndarray:
    """``c = sum_j h_j / m`` in the world, ``(..., 3)`` (Pinocchio's ``centerOfMass``, ``data.com[0]``)."""
    if chain.has_mimic:
        _, u, qu = _uncoupled(chain, q)
        return center_of_mass(u, qu)

    def core(k, W, out, qT):
        out[...] = _Mass(k, W, qT).c
    return _run(chain, core, (q,), 120 * chain.n_columns, (3,), linear=True)


def com_jacobian(chain: Chain, q) -> np.ndarray:
    """``J_com`` ``(..., 3, nv)``, ``dc/dt = J_com v``: column ``k`` is ``(m^c_k v_k - h^c_k x w_k) / m``, the linear
    part of ``A_G``'s column over the mass (Pinocchio's ``jacobianCenterOfMass``)."""
    if chain.has_mimic:
        c, u, qu = _uncoupled(chain, q)
        return c.force(com_jacobian(u, qu), axis=-1)
    st = _structure(chain)

    def core(k, W, out, qT):
        M = _Mass(k, W, qT)
        _, Y = M.composite_columns(st)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[...] = np.swapaxes(Y[..., 3:], 1, 2) / M.m
    return _run(chain, core, (q,), 200 * chain.n_columns + 3 * chain.nv, (3, chain.nv))


def centroidal_momentum_matrix(chain: Chain, q) -> np.ndarray:
    """``A_G`` ``(..., 6, nv)``, rows ``(angular; linear)`` about the centre of mass, world axes: ``h_G = A_G v``
    (Pinocchio's ``ccrba``, ``data.Ag``, rows swapped)."""
    if chain.has_mimic:
        c, u, qu = _uncoupled(chain, q)
        return c.force(centroidal_momentum_matrix(u, qu), axis=-1)
    st = _structure(chain)

    def core(k, W, out, qT):
        out[...] = _ag(_Mass(k, W, qT), st)
    return _run(chain, core, (q,), 200 * chain.n_columns + 6 * chain.nv, (6, chain.nv))


def centroidal_momentum(chain: Chain, q, v) -> np.ndarray:
    """``h_G = (k_G; l)`` ``(..., 6)``: ``sum_j N_j V_j`` (eq. 33) about the centre of mass, ``= A_G v``
    (Pinocchio's ``computeCentroidalMomentum``, ``data.hg``, parts swapped)."""
    if chain.has_mimic:
        _, u, qu, vu = _uncoupled(chain, q, v)
        return centroidal_momentum(u, qu, vu)
    st = _structure(chain)

    def core(k, W, out, qT, vT):
        M = _Mass(k, W, qT)
        V, _, _ = kinematics(st, M.s, vT.T, np.zeros_like(vT.T), False)
        out[...] = np.sum(M.shift(_mv(M.N, V)), axis=1)
    return _run(chain, core, (q, v), 200 * chain.n_columns, (6,))


def centroidal_momentum_rate(chain: Chain, q, v, a) -> np.ndarray:
    """``dh_G/dt = A_G a + dA_G/dt v`` ``(..., 6)``: ``sum_j (N_j A_j + {V_j, N_j V_j})`` about the centre of mass
    (module docstring; Pinocchio's ``computeCentroidalMomentumTimeVariation``, ``data.dhg``, parts swapped)."""
    if chain.has_mimic:
        _, u, qu, vu, au = _uncoupled(chain, q, v, a)
        return centroidal_momentum_rate(u, qu, vu, au)
    st = _structure(chain)

    def core(k, W, out, qT, vT, aT):
        M = _Mass(k, W, qT)
        V, A, _ = kinematics(st, M.s, vT.T, aT.T, False)
        P = _mv(M.N, V)
        out[...] = np.sum(M.shift(_mv(M.N, A) + cobracket(V, P)), axis=1)
    return _run(chain, core, (q, v, a), 220 * chain.n_columns, (6,))


def centroidal_derivatives(chain: Chain, q, v, a) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""``(dh_dq, dhdot_dq, dhdot_dv, dhdot_da)``, each ``(..., 6, nv)`` (rows ``(angular; linear)``): the
    derivatives of :func:`centroidal_momentum` and :func:`centroidal_momentum_rate` (``q`` in the tangent space;
    ``dhdot_da = A_G``), what Pinocchio's ``computeCentroidalDynamicsDerivatives`` returns, rows swapped.

    Per column ``k`` (joint ``K``, parent body ``l``; module docstring): with ``z_k = [s_k, V_l]``,
    ``y_k = [s_k, A_l] - [z_k, V_l]``, ``e_k = [V_K + V_l, s_k]``, the composites over ``K``'s subtree of
    ``N``, ``P = N V``, ``f = N A + {V, P}`` and ``D_J = -N_J ad(V_J) - ad(V_J)^T N_J + X(P_J)``:
    ``dh_O/dq_k = {s_k, P^c} - N^c z_k``, ``d(dh_O/dt)/dq_k = {s_k, F^c} - N^c y_k - D^c z_k``,
    ``d(dh_O/dt)/dv_k = N^c e_k + D^c s_k``, each moved to ``c``, plus ``(l x J_com,k; 0)`` and
    ``(dl/dt x J_com,k; 0)`` for the moving centre of mass.
    """
    if chain.has_mimic:
        c, u, qu, vu, au = _uncoupled(chain, q, v, a)
        return tuple(c.force(x, axis=-1) for x in centroidal_derivatives(u, qu, vu, au))
    st = _structure(chain)
    nv = chain.nv

    def core(k, W, out, qT, vT, aT):
        M = _Mass(k, W, qT)
        s, N = M.s, M.N
        V, A, ag = kinematics(st, s, vT.T, aT.T, False)
        P = _mv(N, V)
        f = _mv(N, A) + cobracket(V, P)
        adV = ad_matrix(V)
        D = -N @ adV - np.swapaxes(adV, -1, -2) @ N + cobracket_matrix(P)
        Nc, Dc, F, Pc = st.subtree_sum(N.copy()), st.subtree_sum(D), st.subtree_sum(f.copy()), st.subtree_sum(P.copy())
        Vl, Al = st.at_parent(V, 0.0), st.at_parent(A, -ag)
        z = bracket(s, Vl)
        y = bracket(s, Al) - bracket(z, Vl)
        e = bracket(V + Vl, s)
        Y = _mv(Nc, s)
        with np.errstate(invalid="ignore", divide="ignore"):
            Jc = Y[..., 3:] / M.m                                          # (B, n, 3) the CoM Jacobian's columns
        lin = np.sum(P[..., 3:], axis=1)[:, None]                          # l, dl/dt (B, 1, 3)
        rate = np.sum(f[..., 3:], axis=1)[:, None]
        zero = np.zeros_like(Jc)
        dh = M.shift(cobracket(s, Pc) - _mv(Nc, z)) + np.concatenate([_cross(lin, Jc), zero], axis=-1)
        dq = M.shift(cobracket(s, F) - _mv(Nc, y) - _mv(Dc, z)) + np.concatenate([_cross(rate, Jc), zero], axis=-1)
        dv = M.shift(_mv(Nc, e) + _mv(Dc, s))
        for i, X in enumerate((dh, dq, dv, M.shift(Y))):
            out[:, i] = np.swapaxes(X, 1, 2)
    res = _run(chain, core, (q, v, a), 300 * chain.n_columns + 24 * nv, (4, 6, nv))
    return res[..., 0, :, :], res[..., 1, :, :], res[..., 2, :, :], res[..., 3, :, :]
