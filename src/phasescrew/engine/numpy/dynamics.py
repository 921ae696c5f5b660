"""The Lagrangian dynamics (eqs. 34-41): mass matrix, gravity, Coriolis, inverse dynamics, energies, momentum.

Shapes: ``q`` is ``(..., nq)``, ``v, a`` are ``(..., nv)`` (``nv == dof``;
``nq == nv`` for 1-DoF joints); results ``(..., nv, nv)``, ``(..., nv)`` or
``(...)`` float64. For a planar or floating joint ``v`` is the child frame's
twist in the child frame and the rows of forces are the dual wrench (see
:mod:`phasescrew.model.record`); ``a`` is the time derivative of ``v``. With
coupled mimic joints every function is its uncoupled twin's, mapped by the
coupling matrix (:mod:`._coupling`).
"""

from __future__ import annotations

import numpy as np

from ...model.record import Chain
from ._batch import _run, _vec_out
from .._coupling import coupling_of
from ._kernels import _body_state, _coriolis_core, _gravity_core, _mass_core, _potential, _rnea_core, _twists
from ._ops import _apply_inertia, _kdot, _subtree_sum

__all__ = ["mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "bias_force", "kinetic_energy",
           "potential_energy", "momentum"]


def mass_matrix(chain: Chain, q) -> np.ndarray:
    """M(q), ``(..., dof, dof)``, from the kinetic energy of eqs. 34-35.

    With ``V_j = sum_k s_k v_k`` (eq. 27), ``E_k = 1/2 v^T M v`` gives
    ``M_ik = sum_{j common descendant of i, k} s_i^T N_j s_k = s_i^T N^c_k s_k``
    for ``i`` an ancestor of ``k`` (``N^c`` the composite inertia of the
    subtree), zero for unrelated joints. Symmetric; positive definite unless
    a joint moves a massless subtree.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.matrix(mass_matrix(c.uncoupled, c.q(q)))

    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W)
        _mass_core(k, S, hI, W, out)
    n = chain.nv
    return _run(chain, core, (q,), 90 * n + 3 * n * n, (n, n))


def gravity_torque(chain: Chain, q) -> np.ndarray:
    """g(q) in ``tau = M a + C v + g``: ``g_i = -sum_{j >= i} G_j^T s_i`` (eqs. 40-41).

    Equals ``dE_p/dq``; ``(..., dof)``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.force(gravity_torque(c.uncoupled, c.q(q)))

    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        _vec_out(out, _gravity_core(k, S, hI[:3], W, W("o", k.n)))
    return _run(chain, core, (q,), 60 * chain.nv, (chain.nv,), linear=True)


def inverse_dynamics(chain: Chain, q, v, a) -> np.ndarray:
    """tau, eq. 41: ``tau_i = sum_{j >= i} dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i``.

    Evaluated as ``tau_i = s_i^T sum_j (N_j dV_j + {V_j, N_j V_j} - G_j)`` with
    the co-bracket ``{V, P} = -ad(V)^T P``, which is the same sum term by term
    (``V^T N [s, V] = {V, N V}^T s``). ``(..., dof)``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.force(inverse_dynamics(c.uncoupled, c.q(q), c.v(v), c.v(a)))

    def core(k, W, out, qT, vT, aT):
        S, hI = _body_state(k, qT, W)
        _vec_out(out, _rnea_core(k, S, hI, vT, aT, W, W("o", k.n)))
    return _run(chain, core, (q, v, a), 110 * chain.nv, (chain.nv,), linear=True)


def bias_force(chain: Chain, q, v) -> np.ndarray:
    """``h(q, v) = C(q, v) v + g(q)``: eq. 41 at zero joint accelerations, ``(..., dof)``.

    The torque that holds the robot at ``(q, v)`` without accelerating it
    (Pinocchio's ``nonLinearEffects``): ``inverse_dynamics(chain, q, v, 0)``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.force(bias_force(c.uncoupled, c.q(q), c.v(v)))

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        zero = W("zero", k.n)
        zero[...] = 0.0
        _vec_out(out, _rnea_core(k, S, hI, vT, zero, W, W("o", k.n)))
    return _run(chain, core, (q, v), 110 * chain.nv, (chain.nv,), linear=True)


def coriolis_matrix(chain: Chain, q, v) -> np.ndarray:
    """C(q, v) with ``dM/dt = C + C^T`` and ``C v`` the velocity terms of eq. 41.

    The Christoffel-consistent factorisation (the one Pinocchio's
    ``computeCoriolisMatrix`` returns): ``C = sum_j J_j^T (N_j dJ_j/dt + B_j J_j)``
    with ``B_j = 1/2 ({V_j, .}N_j - N_j [V_j, .] + {., N_j V_j})``, so that
    ``B_j + B_j^T = dN_j/dt = -ad^T(V_j) N_j - N_j ad(V_j)``; columns of
    ``dJ/dt`` are ``[V_k, s_k]`` (the bracket terms of eq. 39). Accumulated
    over subtrees: ``C_ik = s_i^T (N^c_k ds_k + B^c_k s_k)`` for ``i`` an
    ancestor of ``k``, ``(N^c_i s_i)^T ds_k + (B^c_i^T s_i)^T s_k`` for ``k`` an
    ancestor of ``i``. ``(..., dof, dof)``.

    With ``N = [[I, [h]], [-[h], m 1]]`` and ``V = (w; v)`` the 6x6 ``B_j``
    has two nonzero blocks only, ``B_j = [[S_j - 1/2 [I w + h x v], 0], [-[w x h + m v], 0]]``
    with the symmetric ``S_j = 1/2 ([w] I - I [w] - h v^T - v h^T) + (h.v) 1``,
    so the engine accumulates 12 numbers per body instead of 36.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.matrix(coriolis_matrix(c.uncoupled, c.q(q), c.v(v)))
    n = chain.nv

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        _coriolis_core(k, S, hI, vT, W, out)
    return _run(chain, core, (q, v), 200 * n + 5 * n * n, (n, n))


def kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """``E_k = sum_j 1/2 V_j^T N_j V_j`` (eq. 35), plus ``1/2 sum_c a_c v_c^2`` with an armature, ``(...)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return kinetic_energy(c.uncoupled, c.q(q), c.v(v))

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        t = W("t", k.n)
        P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), t)
        e = _kdot(V, P, W("o", k.n), t)
        if k.armature is not None:                 # + armature v^2 (the rotors' energy)
            e += k.armature * vT * vT
        out[...] = 0.5 * np.sum(e, axis=0)
    return _run(chain, core, (q, v), 80 * chain.nv, (), linear=True)




def potential_energy(chain: Chain, q) -> np.ndarray:
    """``E_p = -sum_j m_j g . c_j`` (eq. 36 with the sign fixed; Pinocchio's zero), ``(...)``.

    With ``g = (0, 0, -9.81)`` this is ``sum_j m_j 9.81 z_j``. (The paper's
    printed ``g~^T c~`` of eq. 37 has the opposite sign; see :mod:`phasescrew.paper.literal`.)
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return potential_energy(c.uncoupled, c.q(q))

    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        out[...] = _potential(k, hI, W)
    return _run(chain, core, (q,), 60 * chain.nv, (), linear=True)


def momentum(chain: Chain, q, v) -> np.ndarray:
    """Generalised momentum ``p_i = dL/dv_i = sum_{j >= i} s_i^T N_j V_j`` (eq. A4, eq. 33), ``= M v`` (plus
    ``a_i v_i`` with an armature)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.force(momentum(c.uncoupled, c.q(q), c.v(v)))

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        t = W("t", k.n)
        P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), t)
        _subtree_sum(k, P)
        p = _kdot(S, P, W("o", k.n), t)
        if k.armature is not None:                 # + armature v
            p += k.armature * vT
        _vec_out(out, p)
    return _run(chain, core, (q, v), 80 * chain.nv, (chain.nv,), linear=True)
