"""Hamilton's equations in the paper's screw form (eqs. 42-48), on states ``(q, p)``.

``p = M(q) v`` (eq. A4); every function solves ``M v = p`` per state, so it
raises :class:`~phasescrew.SingularMassMatrixError` when a joint moves a
massless subtree.

On a floating (or planar) joint ``v`` is the child-frame twist, not a
derivative of ``q``, and ``p`` the dual momentum components; the phase
space is ``(SE(3) x T^n) x R^nv`` (left-trivialised). There ``dH_dq`` is
defined by ``dp/dt = tau - dH_dq`` (eq. 48) and equals ``g - C^T v``, the
value of eq. 47 with ``V_i`` the twist of joint ``i``'s body on every column
of the joint. It is the left-trivialised derivative of ``H`` (along the
joint's child-frame motions ``q (+) eps e_c``, :func:`~phasescrew.engine.integrate`,
at fixed ``p``) *minus* the coadjoint term of the joint's own group,
``(ad*_{v_j} p_j)_c = sum_{b in subtree} P_b^T [V_j - V_parent, s_c]``:

    D_c H = sum_{b in subtree(j)} P_b^T [s_c, V_parent(j)] - G_b^T s_c,
    dH_dq_c = D_c H - (ad*_{v_j} p_j)_c = sum_b P_b^T [s_c, V_j] - G_b^T s_c,

so that ``dp/dt = tau - D H + ad*_v p`` (the Euler-Poincare / Lie-Poisson
form). On 1-DoF joints ``[s_i, s_i] = 0`` makes both the plain partial
derivative ``dH/dq_i`` at fixed ``p``.
"""

from __future__ import annotations

import numpy as np

from ...errors import SingularMassMatrixError
from ...model.record import Chain
from ._batch import _run, _vec_out
from .._coupling import coupling_of
from ._kernels import _body_state, _gravity_core, _mass_core, _potential, _rnea_core, _twists
from ._ops import _add, _apply_inertia, _bracket, _kdot, _sub, _subtree_sum, solve_states

__all__ = ["hamiltonian", "dH_dp", "dH_dq", "momentum_rate", "forward_dynamics"]


def _check_regular(chain: Chain) -> None:
    if chain.singular_joints:
        raise SingularMassMatrixError(chain.singular_joints, chain.name)


#: The internal API the compiled backend shares: the chain-level check before any solve with M.
check_regular = _check_regular


def _velocity_core(k, W, S, hI, pT):
    """``v = M^-1 p`` ``(n, B)`` from the chunk's body state."""
    M = _mass_core(k, S, hI, W, W.first("M", k.n, k.n))
    return solve_states(M, pT.T).T


def _coupled_velocity(chain: Chain, q, p):
    """``(c, v)`` with ``v = M^-1 p`` for a chain with coupled mimic joints (``M = S^T M_u S``)."""
    from .dynamics import mass_matrix
    c = coupling_of(chain)
    M = mass_matrix(chain, q)
    p = np.broadcast_to(np.asarray(p, dtype=float), M.shape[:-1])
    return c, solve_states(M, p)


def hamiltonian(chain: Chain, q, p) -> np.ndarray:
    """``H = 1/2 p^T M^-1 p + E_p`` (eq. 42, the Legendre transform of eq. A1), ``(...)``.

    Raises :class:`~phasescrew.SingularMassMatrixError` when M is singular.
    """
    _check_regular(chain)
    if chain.has_mimic:
        from .dynamics import potential_energy
        _, v = _coupled_velocity(chain, q, p)
        return 0.5 * np.sum(np.asarray(p, dtype=float) * v, axis=-1) + potential_energy(chain, q)

    def core(k, W, out, qT, pT):
        S, hI = _body_state(k, qT, W)
        v = _velocity_core(k, W, S, hI, pT)
        out[...] = 0.5 * np.sum(pT * v, axis=0) + _potential(k, hI, W)
    n = chain.nv
    return _run(chain, core, (q, p), 90 * n + 5 * n * n, ())


def dH_dp(chain: Chain, q, p) -> np.ndarray:
    """``dH/dp = v = M(q)^-1 p`` (eqs. 43, 46), ``(..., nv)``: on a floating joint the child-frame twist."""
    _check_regular(chain)
    if chain.has_mimic:
        return _coupled_velocity(chain, q, p)[1]
    n = chain.nv

    def core(k, W, out, qT, pT):
        S, hI = _body_state(k, qT, W)
        _vec_out(out, _velocity_core(k, W, S, hI, pT))
    return _run(chain, core, (q, p), 90 * n + 5 * n * n, (n,))


def _at_velocity(k, W, S, hI, v):
    """``sum_{j >= i} P_j^T [s_i, V_i] - G_j^T s_i`` ``(n, B)`` at the velocity ``v``.

    Eq. 47 with ``V_i`` for ``N_i^-1 P_i`` (``-dL/dq`` at fixed ``v``).
    """
    n = k.n
    V = _twists(k, S, v, W)
    t = W("t", n)
    P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, n), t)
    _subtree_sum(k, P)
    sV = _bracket(S, V, W("Sdot", 6, n), t)
    out = _kdot(sV, P, W("o", n), t)             # sum_{j >= i} P_j^T [s_i, V_i]
    g = _gravity_core(k, S, hI[:3], W, W("g", n))  # = -sum_{j >= i} G_j^T s_i
    return _add(out, g, out=out)


def _dH_dq_core(k, W, qT, pT):
    """``dH/dq`` ``(n, B)``: eq. 47 with ``N_i^-1 P_i = V_i``."""
    S, hI = _body_state(k, qT, W)
    v = W("v", k.n)
    np.copyto(v, _velocity_core(k, W, S, hI, pT))
    return _at_velocity(k, W, S, hI, v)


def _coupled_dH_dq(chain: Chain, q, p):
    """``S^T (g_u - C_u^T v_u)`` at ``v_u = S M^-1 p``: eq. 47 on the uncoupled twin."""
    c, v = _coupled_velocity(chain, q, p)
    chain_u = c.uncoupled

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        _vec_out(out, _at_velocity(k, W, S, hI, vT))
    n = chain_u.nv
    return c.force(_run(chain_u, core, (c.q(q), c.v(v)), 110 * n, (n,), linear=True))


def dH_dq(chain: Chain, q, p) -> np.ndarray:
    """``dH/dq`` at fixed p, eq. 47: ``sum_{j >= i} P_j^T [s_i, V_i] - G_j^T s_i``.

    ``V_i = M^-1``-determined twist of link i (the paper's ``N_i^-1 P_i``).
    Equals ``g - C^T v``, so that ``dp/dt = tau - dH/dq`` (eq. 48). On the
    columns of a floating or planar joint it is the left-trivialised
    derivative minus the coadjoint term (module docstring). ``(..., nv)``.
    """
    _check_regular(chain)
    if chain.has_mimic:
        return _coupled_dH_dq(chain, q, p)
    n = chain.nv

    def core(k, W, out, qT, pT):
        _vec_out(out, _dH_dq_core(k, W, qT, pT))
    return _run(chain, core, (q, p), 110 * n + 5 * n * n, (n,))


def momentum_rate(chain: Chain, q, p, tau) -> np.ndarray:
    """``dp/dt = tau - dH/dq`` (eq. 48): ``tau_i + sum_{j >= i} G_j^T s_i - P_j^T [s_i, V_i]``."""
    _check_regular(chain)
    if chain.has_mimic:
        return np.asarray(tau, dtype=float) - _coupled_dH_dq(chain, q, p)
    n = chain.nv

    def core(k, W, out, qT, pT, tauT):
        d = _dH_dq_core(k, W, qT, pT)
        _vec_out(out, _sub(tauT, d, out=d))
    return _run(chain, core, (q, p, tau), 110 * n + 5 * n * n, (n,))


def forward_dynamics(chain: Chain, q, v, tau) -> np.ndarray:
    """Joint accelerations ``a = M^-1 (tau - C v - g)`` from the phase-space equations, ``(..., nv)``.

    With ``p = M v`` (eq. A4), ``dp/dt = tau - dH/dq`` (eq. 48) with
    ``dH/dq = g - C^T v`` (eq. 47), and ``v = M^-1 p`` (eq. 46),
    ``a = M^-1 (dp/dt - (dM/dt) v) = M^-1 (tau - g + C^T v - (C + C^T) v) = M^-1 (tau - h)``
    with the bias ``h = C v + g`` of eq. 41 at zero acceleration, which is
    what is computed (one recursive pass for ``h``, a solve with ``M``).
    Pinocchio's ``aba``. Raises :class:`~phasescrew.SingularMassMatrixError`
    when M is singular.
    """
    _check_regular(chain)
    if chain.has_mimic:
        from .dynamics import bias_force, mass_matrix
        M = mass_matrix(chain, q)
        rhs = np.asarray(tau, dtype=float) - bias_force(chain, q, v)
        return solve_states(M, rhs)
    n = chain.nv

    def core(k, W, out, qT, vT, tauT):
        S, hI = _body_state(k, qT, W)
        M = _mass_core(k, S, hI, W, W.first("M", k.n, k.n))
        zero = W("zero", k.n)
        zero[...] = 0.0
        h = _rnea_core(k, S, hI, vT, zero, W, W("o", k.n))
        _vec_out(out, solve_states(M, _sub(tauT, h, out=h).T).T)
    return _run(chain, core, (q, v, tau), 110 * n + 5 * n * n, (n,))
