r"""Derivatives of the dynamics: recursions over the screws and co-screws of eqs. 26-41 and 47-48.

Every derivative with respect to ``q`` is taken in the tangent space: column
``c`` is ``d/d eps f(integrate(chain, q, eps e_c))`` at ``eps = 0``, so there
are ``nv`` columns in the order of ``v`` (on a planar or floating joint the
child-frame twist, angular first for a floating joint; Pinocchio's LOCAL
derivatives once its velocity order is mapped). With coupled mimic joints
the derivatives are the uncoupled twin's mapped by the coupling matrix ``S``
(``X -> S^T X S``; :mod:`._coupling`).

The one fact the recursions use (world frame, screws ``(w; v)``): moving
along column ``k`` moves every body of the subtree of ``k``'s joint ``K`` by
``exp(eps s_k)``, so every world screw ``x`` attached to that subtree has
``dx/dq_k = [s_k, x]`` (the derivative of ``Ad`` along a screw is ``ad``,
the Lie bracket), every co-screw ``dX/dq_k = {s_k, X} = -ad(s_k)^T X``
(coadjoint) and every inertia ``dN/dq_k = -ad(s_k)^T N - N ad(s_k)``; the
twists and accelerations of those bodies move the same way except for the
parts inherited from above ``K`` (``V_l``, ``A_l`` of the parent body
``l``), which do not move. A scalar built from quantities that all move
this way (``s_i^T F_i``, ``s_i^T N s_j``) does not change, so each
derivative is the sum of the few terms that do not move covariantly.

Notation: ``K = J(k)`` the joint of column ``k``, ``K <= I`` "``K`` is ``I``
or an ancestor of it", ``V_K`` the twist of ``K``'s body (on every column of
``K``), ``A_K = dV_K/dt - a_g`` its acceleration with gravity ``a_g = (0; g)``
moved into it (so that ``G_j = N_j a_g``), ``V_l, A_l`` those of ``K``'s
parent body (``0`` and ``-a_g`` at a root), ``X^c_K`` a sum over the subtree
of ``K`` (composites), ``{a, P} = -ad(a)^T P``.

Backends: this module is the numpy engine's statement of the recursions (it forms the full 6x6 ``D_j``);
the compiled kernels (:mod:`.compiled.derivative_kernels`, the default backend) compute the same functions
with a structured ``D_j`` and the tree's LTDL solves.
"""

from __future__ import annotations

import numpy as np

from ...model.record import Chain
from ._batch import _flatten, _run
from .._cache import per_chain
from .._coupling import coupling_of
from ._deriv_core import Structure, body_state, gravity_derivative as _dg_core, mass_matrix_derivative as _dM_core, \
    rnea_derivatives
from .._inputs import real_states
from .._model import model_of
from .hamiltonian import check_regular as _check_regular

__all__ = ["inverse_dynamics_derivatives", "gravity_torque_derivative", "mass_matrix_derivative",
           "forward_dynamics_derivatives", "momentum_rate_derivatives", "phase_flow_jacobian"]

#: Scratch bound of one ``_run`` call of :func:`mass_matrix_derivative` (its ``(B, n, n, n)`` arrays).
DM_CHUNK_BYTES = 16 * 2**20


@per_chain
def _structure(chain) -> Structure:
    return Structure(chain, model_of(chain))


def _rnea_run(chain, q, v, a, *, gravity=True):
    """``(dtau_dq, dtau_dv)`` of an uncoupled chain, ``(..., n, n)`` each."""
    st = _structure(chain)
    n = chain.nv

    def core(k, W, out, qT, vT, aT):
        s, N = body_state(k, W, qT)
        dq, dv = rnea_derivatives(st, s, N, vT.T, aT.T, gravity=gravity)
        out[:, 0], out[:, 1] = dq, dv
    res = _run(chain, core, (q, v, a), 300 * n + 12 * n * n, (2, n, n))
    return res[..., 0, :, :], res[..., 1, :, :]


def inverse_dynamics_derivatives(chain: Chain, q, v, a) -> tuple[np.ndarray, np.ndarray]:
    r"""``(dtau/dq, dtau/dv)`` of eq. 41, ``(..., nv, nv)`` each; ``dtau/da`` is :func:`mass_matrix`.

    Eq. 41 as ``tau_i = s_i^T F_i``, ``F_i = sum_{J >= I} f_J``,
    ``f_J = N_J A_J + {V_J, N_J V_J}``. With ``z_k = [s_k, V_l]``,
    ``y_k = [s_k, A_l] - [z_k, V_l]``, ``e_k = [V_K + V_l, s_k]`` and the
    per-body ``D_J x = N_J [x, V_J] + {x, N_J V_J} + {V_J, N_J x}`` (a 6x6
    matrix, ``D_J = dN_J/dt + X(N_J V_J)``), differentiating the forward
    recursion (``dV_J/dq_k = [s_k, V_J - V_l]``,
    ``dA_J/dq_k = [s_k, A_J - A_l] - [z_k, V_J - V_l]``,
    ``dV_J/dv_k = s_k``, ``dA_J/dv_k = [s_k, V_J] + e_k`` for ``J >= K``)
    and cancelling the covariant terms gives

    * ``K <= I`` (``k`` above ``i`` or in the same joint):
      ``dtau_i/dq_k = -s_i^T (N^c_I y_k + D^c_I z_k)``,
      ``dtau_i/dv_k = s_i^T (N^c_I e_k + D^c_I s_k)``;
    * ``I`` strictly above ``K``:
      ``dtau_i/dq_k = -s_i^T (ad(s_k)^T F_k + N^c_K y_k + D^c_K z_k)``,
      ``dtau_i/dv_k = s_i^T (N^c_K e_k + D^c_K s_k)``;
    * unrelated joints: 0.

    One forward and one backward sweep (O(n) 6x6 work) and O(n^2) dot
    products of 6-vectors, as :func:`mass_matrix`. Satisfies
    ``dtau/dq (q, 0, 0) = dg/dq``; ``dtau/dv (q, v, a) = C(q, v) + dC/dv v``
    (``= dh/dv``); ``dtau/dv`` is linear in ``v`` and does not depend on ``a``.

    Parameters
    ----------
    chain : Chain
    q : array_like, ``(..., nq)``
    v, a : array_like, ``(..., nv)``

    Returns
    -------
    dtau_dq, dtau_dv : ndarray, ``(..., nv, nv)``
        ``[..., i, c] = d tau_i / d q_c`` (tangent space) and ``d tau_i / d v_c``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        dq, dv = _rnea_run(c.uncoupled, c.q(q), c.v(v), c.v(a))
        return c.matrix(dq), c.matrix(dv)
    return _rnea_run(chain, q, v, a)


def gravity_torque_derivative(chain: Chain, q) -> np.ndarray:
    r"""``dg/dq`` of eqs. 40-41 (``g_i = -s_i^T G^c_I``), ``(..., nv, nv)``.

    The static terms of :func:`inverse_dynamics_derivatives` (its value
    at ``v = a = 0``, computed alone): ``V = 0`` makes
    ``z = e = 0`` and ``D = 0``, ``A_J = -a_g`` and ``y_k = -[s_k, a_g]``, so
    ``dg_i/dq_k = s_i^T N^c_I [s_k, a_g]`` for ``K <= I`` and
    ``s_i^T (N^c_K [s_k, a_g] - {s_k, G^c_K})`` for ``I`` strictly above
    ``K``, with ``G^c_K = N^c_K a_g``. A pure translation column
    ``s_k = (0; t)`` has ``[s_k, a_g] = 0``: on a free base the three
    translation columns vanish (gravity is uniform). Symmetric on chains
    of 1-DoF joints (it is the Hessian of ``E_p``).

    Returns
    -------
    dg_dq : ndarray, ``(..., nv, nv)``, ``[..., i, c] = d g_i / d q_c``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        return c.matrix(gravity_torque_derivative(c.uncoupled, c.q(q)))
    st = _structure(chain)
    n = chain.nv

    def core(k, W, out, qT):
        s, N = body_state(k, W, qT)
        out[...] = _dg_core(st, s, N)
    return _run(chain, core, (q,), 150 * n + 6 * n * n, (n, n))


def mass_matrix_derivative(chain: Chain, q) -> np.ndarray:
    r"""``dM/dq`` with ``dM_dq[..., i, j, k] = dM_ij / dq_k``, ``(..., nv, nv, nv)``.

    ``M_ij = s_i^T N^c_I s_j`` for ``J <= I`` (eq. 34-35). Moving along
    column ``k``: nothing changes if ``K <= J`` (all three move together);
    for ``J`` strictly above ``K <= I`` only ``s_j`` stays,
    ``dM_ij/dq_k = [s_j, s_k]^T N^c_I s_i``; for ``I`` strictly above ``K``
    only part of the composite moves,
    ``dM_ij/dq_k = [s_j, s_k]^T N^c_K s_i + [s_i, s_k]^T N^c_K s_j``; zero
    otherwise. Symmetric in ``(i, j)``; ``sum_k dM_dq[..., k] v_k = dM/dt =
    C + C^T`` (:func:`coriolis_matrix`). O(n^3) by its size.

    Returns
    -------
    dM_dq : ndarray, ``(..., nv, nv, nv)``.
    """
    if chain.has_mimic:
        c = coupling_of(chain)
        X = mass_matrix_derivative(c.uncoupled, c.q(q))
        for axis in (-1, -2, -3):
            X = c.force(X, axis=axis)
        return X
    st = _structure(chain)
    n = chain.nv
    lead, (qf,) = _flatten(chain, q)
    out = np.empty((qf.shape[0], n, n, n))

    def core(k, W, o, qT):
        s, N = body_state(k, W, qT)
        o[...] = _dM_core(st, s, N)
    step = max(1, DM_CHUNK_BYTES // (8 * 6 * max(1, n) ** 3))
    for start in range(0, qf.shape[0], step):
        out[start:start + step] = _run(chain, core, (qf[start:start + step],), 6 * n ** 3, (n, n, n))
    return out.reshape(lead + (n, n, n))


def _inverse(M):
    return np.linalg.inv(M)


def forward_dynamics_derivatives(chain: Chain, q, v, tau) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""``(dFD/dq, dFD/dv, M^-1)`` of ``a = FD(q, v, tau) = M^-1 (tau - h)``, ``(..., nv, nv)`` each.

    Differentiating ``tau = ID(q, v, FD(q, v, tau))`` (eq. 41) at fixed
    ``tau``: ``dFD/dq = -M^-1 dID/dq``, ``dFD/dv = -M^-1 dID/dv``, both at
    ``a = FD``; ``dFD/dtau = M^-1`` (Pinocchio's ``computeABADerivatives``).
    Raises :class:`~phasescrew.SingularMassMatrixError` when M is singular.

    Returns
    -------
    dFD_dq, dFD_dv, M_inv : ndarray, ``(..., nv, nv)``.
    """
    from .dynamics import mass_matrix
    from .hamiltonian import forward_dynamics
    _check_regular(chain)
    a = forward_dynamics(chain, q, v, tau)
    dq, dv = inverse_dynamics_derivatives(chain, q, v, a)
    Minv = _inverse(np.broadcast_to(mass_matrix(chain, q), dq.shape))
    return -(Minv @ dq), -(Minv @ dv), Minv


def _psi_run(chain, q, v):
    """``(dpsi/dq, dpsi/dv, d(M v)/dq)`` of an uncoupled chain at fixed ``v``."""
    st = _structure(chain)
    n = chain.nv

    def core(k, W, out, qT, vT):
        s, N = body_state(k, W, qT)
        v = vT.T
        _, _, out[:, 0], out[:, 1] = rnea_derivatives(st, s, N, v, np.zeros_like(v), momentum=True)
        out[:, 2] = rnea_derivatives(st, s, N, np.zeros_like(v), v, gravity=False)[0]
    res = _run(chain, core, (q, v), 400 * n + 20 * n * n, (3, n, n))
    return res[..., 0, :, :], res[..., 1, :, :], res[..., 2, :, :]


def _momentum_parts(chain, q, p, tau):
    from .dynamics import mass_matrix
    _check_regular(chain)
    M = mass_matrix(chain, q)
    p = real_states(p, "p")
    tau = real_states(tau, "tau")
    lead = np.broadcast_shapes(M.shape[:-2], p.shape[:-1], tau.shape[:-1])
    M = np.broadcast_to(M, lead + M.shape[-2:])
    p = np.broadcast_to(p, lead + p.shape[-1:])
    v = np.linalg.solve(M, p[..., None])[..., 0]
    q = np.broadcast_to(real_states(q, "q"), lead + (chain.nq,))
    if chain.has_mimic:
        c = coupling_of(chain)
        parts = _psi_run(c.uncoupled, c.q(q), c.v(v))
        dpsi_dq, dpsi_dv, dMv_dq = (c.matrix(x) for x in parts)
    else:
        dpsi_dq, dpsi_dv, dMv_dq = _psi_run(chain, q, v)
    Minv = _inverse(M)
    dv_dq = -(Minv @ dMv_dq)
    return Minv, dv_dq, -(dpsi_dq + dpsi_dv @ dv_dq), -(dpsi_dv @ Minv)


def momentum_rate_derivatives(chain: Chain, q, p, tau) -> tuple[np.ndarray, np.ndarray]:
    r"""``(d pdot/dq at fixed p, d pdot/dp at fixed q)`` of eq. 48, ``(..., nv, nv)`` each.

    ``pdot = tau - psi(q, v)`` with ``v = M(q)^-1 p`` (eq. 46) and
    ``psi_i = s_i^T ({V_I, P^c_I} - G^c_I) = (g - C^T v)_i`` (eq. 47,
    :func:`dH_dq`). Its partial derivatives at fixed ``v``, with
    ``sigma_i = [s_i, V_I]``, ``rho_i = {s_i, P^c_I}``, ``z_k = [s_k, V_l]``:

    * ``K <= I``: ``dpsi_i/dq_k = (rho_i - N^c_I sigma_i)^T z_k + (N^c_I s_i)^T [s_k, a_g]``,
      ``dpsi_i/dv_k = (N^c_I sigma_i - rho_i)^T s_k``;
    * ``I`` strictly above ``K``: ``dpsi_i/dq_k = sigma_i^T ({s_k, P^c_K} - N^c_K z_k)
      - s_i^T ({s_k, G^c_K} - N^c_K [s_k, a_g])``, ``dpsi_i/dv_k = sigma_i^T N^c_K s_k``;

    and ``dv/dq|_p = -M^-1 d(M v)/dq|_v`` (the RNEA derivative at zero
    velocity and gravity, acceleration ``v``), so
    ``d pdot/dq = -(dpsi/dq + dpsi/dv dv/dq)``, ``d pdot/dp = -dpsi/dv M^-1``.
    On fixed bases of 1-DoF joints ``d pdot/dq = -d^2H/dq^2`` is symmetric
    and ``d pdot/dp = -(dv/dq)^T`` (Hamilton's equations). Independent of
    ``tau`` (taken for the shapes). Raises
    :class:`~phasescrew.SingularMassMatrixError` when M is singular.

    Returns
    -------
    dpdot_dq, dpdot_dp : ndarray, ``(..., nv, nv)``.
    """
    _, _, dq, dp = _momentum_parts(chain, q, p, tau)
    return dq, dp


def phase_flow_jacobian(chain: Chain, q, p, tau) -> np.ndarray:
    r"""The linearisation of Hamilton's equations (eqs. 46, 48) in the tangent space, ``(..., 2 nv, 2 nv)``.

    ``[[dv/dq, M^-1], [d pdot/dq, d pdot/dp]]`` of the flow ``(q, p) -> (v, pdot)``
    with ``v = M^-1 p`` (``q`` columns along ``integrate``, at fixed ``p``;
    ``p`` columns at fixed ``q``). On a fixed base of 1-DoF joints it is a
    Hamiltonian matrix: ``J A`` symmetric with ``J = [[0, 1], [-1, 0]]``.
    (On a planar or floating joint the variation of the tangent displacement
    along the flow gains ``-ad(v_j)`` in that joint's block; not included.)

    Returns
    -------
    A : ndarray, ``(..., 2 nv, 2 nv)``.
    """
    Minv, dv_dq, dq, dp = _momentum_parts(chain, q, p, tau)
    top = np.concatenate([dv_dq, Minv], axis=-1)
    return np.concatenate([top, np.concatenate([dq, dp], axis=-1)], axis=-2)
