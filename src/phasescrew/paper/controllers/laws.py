"""The control laws: Theorem 1 (eq. 49), Theorem 2 (eq. 55), PD, PID and PD with gravity compensation."""

from __future__ import annotations

import numpy as np

from ... import engine as dyn
from ...algebra import screw as sc
from ...errors import InvalidInputError
from ...model.record import Chain
from ._setup import _NEEDS_G, CONTROLLERS, PAPER_GAINS

# --------------------------------------------------------------------------- control laws

def sliding_surface(theta, p, theta_d, p_d=0.0) -> np.ndarray:
    """``S = p~ + theta~ = (p_d - p) + (theta_d - theta)`` (Theorem 1), ``(..., dof)``."""
    return (np.asarray(p_d, float) - p) + (np.asarray(theta_d, float) - theta)


def eq49_coupling(chain: Chain, theta, p, *, reading: str = "separate") -> np.ndarray:
    """The tail of eqs. 49 and 55 from screws and co-screws, ``(..., dof)``.

    ``reading="separate"``: ``sum_{j>=i} (-P_j^T [V_i, s_i] - G_j^T s_i)``
    (the leading minus belongs to the bracket term), which equals ``dH/dtheta_i``
    (eq. 47). ``reading="grouped"``: ``-sum_{j>=i} (P_j^T [V_i, s_i] - G_j^T s_i)``,
    which equals ``dH/dtheta_i - 2 g_i``. ``V_i`` (the twist of link i, from
    ``v = dH/dp``) stands for the printed ``N_i^-1 P_i``; ``P_j = N_j V_j``,
    ``G_j`` the gravity wrench of body j, ``s_i`` the current screw (eq. 26).
    ``j >= i`` means the subtree of joint i (``chain.ancestor_mask``).
    """
    theta = np.asarray(theta, dtype=float)
    v = dyn.dH_dp(chain, theta, p)
    S = dyn.current_screws(chain, theta)                       # (..., n, 6)
    V = dyn.link_twists(chain, theta, v)
    P = dyn.momentum_coscrews(chain, theta, v)
    G = dyn.gravity_coscrews(chain, theta)
    sub = chain.ancestor_mask.astype(float)                    # [i, j]: j in the subtree of i
    Psum = np.einsum("ij,...jk->...ik", sub, P)
    Gsum = np.einsum("ij,...jk->...ik", sub, G)
    bracket_term = np.einsum("...ik,...ik->...i", Psum, sc.bracket(V, S))   # sum_j P_j^T [V_i, s_i]
    gravity_term = np.einsum("...ik,...ik->...i", Gsum, S)                  # sum_j G_j^T s_i
    if reading == "separate":
        return -bracket_term - gravity_term
    if reading == "grouped":
        return -(bracket_term - gravity_term)
    raise InvalidInputError(f"reading must be 'separate' or 'grouped', got {reading!r}")


def _gain(gains: dict, key: str):
    return np.asarray(gains[key], dtype=float)


def law_torque(name, gains, e, ptil, theta_dot, dHdq, g, integral, pdot_d, Md):
    """Torque of controller ``name`` from precomputed terms (all ``(B, dof)``)."""
    if name == "theorem1":
        S = ptil + e
        return _gain(gains, "K") * np.sign(S) + _gain(gains, "K_S") * S - theta_dot + dHdq
    if name == "theorem2":
        return _gain(gains, "K_p") * e + _gain(gains, "K_v") * ptil + pdot_d + dHdq
    if name == "pd":
        return _gain(gains, "K_p") * e - _gain(gains, "K_v") * theta_dot
    if name == "pid":
        return _gain(gains, "K_p") * e - _gain(gains, "K_v") * theta_dot + _gain(gains, "K_I") * integral
    if name == "pd_gc":
        return _gain(gains, "K_p") * e - _gain(gains, "K_v") * theta_dot + g
    if name == "pd_gc_matched":
        return _gain(gains, "K_p") * e - _gain(gains, "K_v") * (Md @ theta_dot[..., None])[..., 0] + g
    raise InvalidInputError(f"unknown controller {name!r}; choose from {', '.join(CONTROLLERS)}")


def control_torque(chain: Chain, controller: str, theta, p, theta_d, *, p_d=0.0, pdot_d=0.0,
                   integral=0.0, gains: dict | None = None) -> np.ndarray:
    """``tau`` of one controller at states ``(theta, p)`` ``(..., dof)`` (see the module docstring).

    The engine supplies ``dH/dp`` (eq. 46), ``dH/dtheta = -momentum_rate(., ., 0)``
    (eq. 47, the tail of eqs. 49/55) and ``g(theta)``; ``gains`` default to
    :data:`PAPER_GAINS`.
    """
    theta = np.asarray(theta, dtype=float)
    p = np.asarray(p, dtype=float)
    gains = (gains or PAPER_GAINS)[controller]
    theta_dot = dyn.dH_dp(chain, theta, p)
    dHdq = -dyn.momentum_rate(chain, theta, p, np.zeros_like(theta))
    g = dyn.gravity_torque(chain, theta) if controller in _NEEDS_G else None
    Md = dyn.mass_matrix(chain, theta_d) if controller == "pd_gc_matched" else None
    e = np.asarray(theta_d, float) - theta
    ptil = np.asarray(p_d, float) - p
    return law_torque(controller, gains, e, ptil, theta_dot, dHdq, g,
                 np.broadcast_to(np.asarray(integral, float), theta.shape), np.asarray(pdot_d, float), Md)
