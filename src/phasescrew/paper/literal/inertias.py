"""Printed forms of Sections 3.3-3.4.

Inertias and co-screws (eqs. 32-35), gravity and potential energy (eqs. 36-37, A1).
"""

from __future__ import annotations

import numpy as np

from ...algebra import screw as sc
from ...errors import UndefinedFormError
from ...model.record import Chain
from ._common import _ein, _strict_ancestors
from .screws import exp_factors, eq27_twists

# --------------------------------------------------------------------------- eq. 32: inertias

def _com_and_inertia_about_com(chain: Chain):
    """Centre of mass ``c(0)`` ``(dof, 3)`` and rotational inertia about it ``(dof, 3, 3)`` of each body."""
    m = chain.masses
    h = chain.first_moments
    c = np.where(m[:, None] > 0, h / np.where(m > 0, m, 1.0)[:, None], 0.0)
    Cx = sc.hat(c)
    Ic = chain.rotational_inertias - m[:, None, None] * (np.swapaxes(Cx, -1, -2) @ Cx)
    return c, Ic


def eq32_home_inertias(chain: Chain, *, reading: str = "origin") -> np.ndarray:
    """Eq. 32: ``N(0) = [[I, m C], [m C^T, m I_3]]`` with ``C = [c]`` (so ``C^T = -[c]``), ``(dof, 6, 6)``.

    ``reading="origin"``: ``I`` is the rotational inertia about the world origin
    at home; ``"com"``: ``I`` is the inertia tensor about the centre of mass.
    """
    m = chain.masses
    c, Ic = _com_and_inertia_about_com(chain)
    if reading == "origin":
        Irot = np.array(chain.rotational_inertias)
    elif reading == "com":
        Irot = Ic
    else:
        raise ValueError(f"unknown reading {reading!r}")
    C = sc.hat(c)
    out = np.zeros((chain.dof, 6, 6))
    out[:, :3, :3] = Irot
    out[:, :3, 3:] = m[:, None, None] * C
    out[:, 3:, :3] = m[:, None, None] * np.swapaxes(C, -1, -2)
    out[:, 3:, 3:] = m[:, None, None] * np.eye(3)
    return out


def eq32_inertias(chain: Chain, q, *, home: str = "origin", factors: str = "product") -> np.ndarray:
    """Eq. 32: ``N = e^{-theta_i ad^T(s_i)} N(0) e^{-theta_i ad(s_i)}``, ``(B, dof, 6, 6)``.

    ``factors="product"``: over every ancestor i of j and j itself,
    ``N_j = E^T N_j(0) E`` with ``E = e^{-theta_j ad(s_j(0))} ... e^{-theta_1 ad(s_1(0))}``
    (the left factors ``e^{-theta ad^T}`` then run proximal first);
    ``"own"``: the single factor of joint j. ``home``: the reading of ``N(0)``.
    """
    q = np.asarray(q, dtype=float)
    N0 = eq32_home_inertias(chain, reading=home)
    F = exp_factors(chain, q, sign=-1.0)          # e^{-theta_i ad(s_i(0))}
    B, n = q.shape
    out = np.empty((B, n, 6, 6))
    for j in range(n):
        chain_ij = _strict_ancestors(chain, j) + [j] if factors == "product" else [j]
        if factors not in ("product", "own"):
            raise ValueError(f"unknown factors {factors!r}")
        E = np.broadcast_to(np.eye(6), (B, 6, 6))
        for i in chain_ij:                          # E = F_j ... F_1: left-multiply, proximal first
            E = F[:, i] @ E
        out[:, j] = np.swapaxes(E, -1, -2) @ N0[j] @ E
    return out


def eq33_momenta(chain: Chain, q, v, *, N=None, V=None) -> np.ndarray:
    """Eq. 33: ``P_j = N_j V_j``, ``(B, dof, 6)``."""
    N = eq32_inertias(chain, q) if N is None else N
    V = eq27_twists(chain, q, v) if V is None else V
    return _ein("bjkl,bjl->bjk", N, V)


def eq34_kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """Eq. 34: ``E_k = sum_j 1/2 (j_j . w_j + p_j . v_j)`` with ``P_j = (j_j; p_j)``, ``(B,)``."""
    V = eq27_twists(chain, q, v)
    P = eq33_momenta(chain, q, v, V=V)
    return 0.5 * np.sum(np.sum(P[..., :3] * V[..., :3], -1) + np.sum(P[..., 3:] * V[..., 3:], -1), -1)


def eq35_kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """Eq. 35: ``E_k = sum_j 1/2 V_j^T N_j V_j``, ``(B,)``."""
    V = eq27_twists(chain, q, v)
    N = eq32_inertias(chain, q)
    return 0.5 * _ein("bjk,bjkl,bjl->b", V, N, V)


# --------------------------------------------------------------------------- gravity and potential energy

def _up_and_g(chain: Chain):
    """The paper's ``e2`` (up, against gravity) and ``g = |gravity|``."""
    gvec = np.asarray(chain.gravity, dtype=float)
    g = float(np.linalg.norm(gvec))
    if g == 0.0:
        raise UndefinedFormError("gravity is zero: the paper's e2 (up) is undefined")
    return -gvec / g, g


def _first_moments_from_N(N) -> tuple[np.ndarray, np.ndarray]:
    """``m`` and ``m c`` read off ``N = [[., m C], [., m 1]]`` (eq. 32), ``(B, dof)`` and ``(B, dof, 3)``."""
    mC = N[..., :3, 3:]
    mc = np.stack([mC[..., 2, 1], mC[..., 0, 2], mC[..., 1, 0]], axis=-1)
    return N[..., 3, 3], mc


def gravity_coscrews(chain: Chain, q, *, N=None) -> np.ndarray:
    """``G_j = (-m g c_j x e2; -m g e2)``, the gravity co-screw as written after eq. 58, ``(B, dof, 6)``.

    ``c_j`` is the current centre of mass (``m c`` read off ``N_j`` of eq. 32).
    """
    N = eq32_inertias(chain, q) if N is None else N
    e2, g = _up_and_g(chain)
    m, mc = _first_moments_from_N(N)
    return np.concatenate([-g * np.cross(mc, e2), -g * m[..., None] * e2], axis=-1)


def eq36_potential_energy(chain: Chain, q, *, sign: float = -1.0) -> np.ndarray:
    """Eqs. 36-37: ``E_p = sum_j g~^T c~_j`` with ``g~ = (sign g e2; 0)``, ``c~_j = (m_j c_j; m_j)``, ``(B,)``.

    ``sign=-1`` is the print (``g~ = (-g e2; 0)``); ``sign=+1`` the correction.
    """
    N = eq32_inertias(chain, q)
    e2, g = _up_and_g(chain)
    m, mc = _first_moments_from_N(N)
    g_t = np.concatenate([sign * g * e2, [0.0]])
    c_t = np.concatenate([mc, m[..., None]], axis=-1)
    return np.sum(c_t @ g_t, axis=-1)


def eqA1_lagrangian(chain: Chain, q, v, *, sign: float = -1.0) -> np.ndarray:
    """Eq. A1: ``L = sum_j 1/2 V_j^T N_j V_j - g~^T c~_j`` (``sign`` as in :func:`eq36_potential_energy`)."""
    return eq35_kinetic_energy(chain, q, v) - eq36_potential_energy(chain, q, sign=sign)
