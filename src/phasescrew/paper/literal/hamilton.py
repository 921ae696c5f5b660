"""Printed forms of Sections 3.5 and 4: Hamilton's equations (eqs. 42-48)."""

from __future__ import annotations

import numpy as np

from ...algebra import screw as sc
from ...errors import UndefinedFormError
from ...model.record import Chain
from ._common import _ein, _sum_mask
from .inertias import eq32_inertias, eqA1_lagrangian, gravity_coscrews
from .lagrange import pair_brackets
from .screws import eq26_current_screws, eq27_twists

# --------------------------------------------------------------------------- Hamilton's equations (42-48)

def mass_matrix_A4(chain: Chain, q) -> np.ndarray:
    """The matrix of the linear map ``thetadot -> p`` of eq. A4, ``(B, dof, dof)``."""
    q = np.asarray(q, dtype=float)
    B, n = q.shape
    S = eq26_current_screws(chain, q)
    N = eq32_inertias(chain, q)
    # V_j for the unit rate of joint k is s_k if k is j or an ancestor of j.
    anc = np.array(chain.ancestor_mask, dtype=float)
    NS = _ein("bjkl,bml->bjmk", N, S)                       # N_j s_m
    t = _ein("bik,bjmk->bijm", S, NS)                      # s_i^T N_j s_m
    desc = _sum_mask(chain, "descendants")
    return _ein("bijm,ij,mj->bim", t, desc, anc)


def eq46_velocity(chain: Chain, q, p) -> np.ndarray:
    """``thetadot = dH/dp`` (eqs. 43, 46): the solution of eq. A4 ``p = M thetadot`` for ``thetadot``."""
    M = mass_matrix_A4(chain, q)
    return np.linalg.solve(M, np.asarray(p)[..., None])[..., 0]


def eq42_hamiltonian(chain: Chain, q, p, *, sign: float = -1.0) -> np.ndarray:
    """Eq. 42: ``H = sum_i p_i thetadot_i - L(theta, thetadot)`` with ``thetadot`` from eq. 46 and L of eq. A1."""
    v = eq46_velocity(chain, q, p)
    return np.sum(np.asarray(p) * v, axis=-1) - eqA1_lagrangian(chain, q, v, sign=sign)


def eq43_dH_dp(chain: Chain, q, p, *, h: float = 1e-30) -> np.ndarray:
    """Eq. 43: ``dH/dp_i`` of eq. 42 by the complex-step derivative ``Im H(p + i h e_i) / h``, ``(B, dof)``."""
    q = np.asarray(q, dtype=float)
    p = np.asarray(p, dtype=float)
    out = np.empty_like(p)
    for i in range(chain.dof):
        dp = np.zeros_like(p, dtype=complex)
        dp[:, i] = 1j * h
        out[:, i] = np.imag(eq42_hamiltonian(chain, q, p + dp)) / h
    return out


def _rank_check(N, chain: Chain) -> None:
    ranks = np.linalg.matrix_rank(N)
    bad = [j for j in range(chain.dof) if np.any(ranks[..., j] < 6)]
    if bad:
        j = bad[0]
        r = int(np.min(ranks[..., j]))
        names = ", ".join(chain.joint_names[k] for k in bad)
        raise UndefinedFormError(f"N_i is singular for the bodies of {names} (N_{j + 1} has rank {r} < 6"
                        f"{': point mass' if r == 3 else ''}), so N_i^-1 does not exist")


def n_inv_p(chain: Chain, N, P, V, inverse: str) -> np.ndarray:
    """The printed ``N_i^{-1} P_i``: ``"inv"`` (as printed), ``"pinv"`` (Moore-Penrose) or ``"twist"`` (``V_i``)."""
    if inverse == "inv":
        _rank_check(N, chain)
        return np.linalg.solve(N, P[..., None])[..., 0]
    if inverse == "pinv":
        return _ein("bjkl,bjl->bjk", np.linalg.pinv(N), P)
    if inverse == "twist":
        return V
    raise ValueError(f"unknown inverse {inverse!r}")


def phase_terms(chain: Chain, q, p):
    v = eq46_velocity(chain, q, p)
    S = eq26_current_screws(chain, q)
    V = eq27_twists(chain, q, v, screws=S)
    N = eq32_inertias(chain, q)
    P = _ein("bjkl,bjl->bjk", N, V)
    G = gravity_coscrews(chain, q, N=N)
    return v, S, V, N, P, G


def hamilton_terms(chain: Chain, q, p, *, inverse: str, bracket_index: str = "i", order: str = "s,X"):
    """``sum_j P_j^T [., .]`` and ``sum_j G_j^T s_i`` pieces of eqs. 47-55, each ``(B, dof, dof)`` per (i, j)."""
    v, S, V, N, P, G = phase_terms(chain, q, p)
    X = n_inv_p(chain, N, P, V, inverse)
    if bracket_index == "i":
        br = sc.bracket(S, X) if order == "s,X" else sc.bracket(X, S)          # (B, i, 6)
        PB = _ein("bjk,bik->bij", P, br)
    elif bracket_index == "j":
        br = pair_brackets(S, X) if order == "s,X" else -pair_brackets(S, X)  # [s_i, X_j]
        PB = _ein("bjk,bijk->bij", P, br)
    else:
        raise ValueError(f"unknown bracket_index {bracket_index!r}")
    GS = _ein("bjk,bik->bij", G, S)
    return v, PB, GS


def eq47_dH_dtheta(chain: Chain, q, p, *, inverse: str = "inv", g_sum: str = "all",
                   bracket_index: str = "i") -> np.ndarray:
    """Eq. 47 (= A17): ``dH/dtheta_i = sum_{j=i}^n P_j^T [s_i, N_i^{-1} P_i] - G_j^T s_i``, ``(B, dof)``.

    ``inverse``: ``"inv"`` as printed (raises :class:`Undefined` for singular N_i),
    ``"pinv"`` the pseudo-inverse reading, ``"twist"`` the correction ``V_i``.
    ``g_sum="all"``: the sum covers the G term; ``"own"``: only ``G_i^T s_i``.
    ``bracket_index="j"`` reads ``N_j^{-1} P_j`` inside the sum.
    """
    _, PB, GS = hamilton_terms(chain, q, p, inverse=inverse, bracket_index=bracket_index)
    desc = _sum_mask(chain, "descendants")
    gterm = np.sum(GS * desc, -1) if g_sum == "all" else np.einsum("bii->bi", GS)
    return np.sum(PB * desc, -1) - gterm


def eq48_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv", g_sum: str = "all",
                       bracket_index: str = "i") -> np.ndarray:
    """Eq. 48 (= A18): ``pdot_i = tau_i + sum_{j=i}^n G_j^T s_i - P_j^T [s_i, N_i^{-1} P_i]``, ``(B, dof)``."""
    _, PB, GS = hamilton_terms(chain, q, p, inverse=inverse, bracket_index=bracket_index)
    desc = _sum_mask(chain, "descendants")
    gterm = np.sum(GS * desc, -1) if g_sum == "all" else np.einsum("bii->bi", GS)
    return np.asarray(tau) + gterm - np.sum(PB * desc, -1)
