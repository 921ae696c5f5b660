"""Printed forms of Section 4: the control laws of Theorems 1 and 2 (eqs. 49-57)."""

from __future__ import annotations

import numpy as np

from ...model.record import Chain
from ._common import _sum_mask
from .hamilton import hamilton_terms

# --------------------------------------------------------------------------- Theorems 1 and 2 (49-57)

def sliding_surface(q, p, theta_d, p_d) -> np.ndarray:
    """``S_i = p~_i + theta~_i`` with ``p~ = p_d - p``, ``theta~ = theta_d - theta`` (text under eq. 49)."""
    return (np.asarray(p_d) - np.asarray(p)) + (np.asarray(theta_d) - np.asarray(q))


def _law_tail(chain: Chain, q, p, *, inverse: str, grouping: str):
    """The printed tail ``- sum_{j=i}^n P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i`` of eqs. 49, 52, 55.

    ``grouping="separate"``: ``- sum_j P_j^T[.] - sum_j G_j^T s_i`` (each term
    subtracted); ``"one_sum"``: ``- sum_j (P_j^T[.] - G_j^T s_i)``, the
    grouping of eq. 47. Returns ``(thetadot, tail)``.
    """
    v, PB, GS = hamilton_terms(chain, q, p, inverse=inverse, order="X,s")
    desc = _sum_mask(chain, "descendants")
    pb, gs = np.sum(PB * desc, -1), np.sum(GS * desc, -1)
    if grouping == "separate":
        return v, -pb - gs
    if grouping == "one_sum":
        return v, -(pb - gs)
    raise ValueError(f"unknown grouping {grouping!r}")


def eq49_torque(chain: Chain, q, p, theta_d, p_d, K, KS, *, inverse: str = "inv",
                grouping: str = "separate") -> np.ndarray:
    """Eq. 49 (Theorem 1): ``tau_i = K_i sign(S_i) + K_Si S_i - dH/dp_i - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i``."""
    S = sliding_surface(q, p, theta_d, p_d)
    v, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    return np.asarray(K) * np.sign(S) + np.asarray(KS) * S - v + tail


def eq52_sdot(chain: Chain, q, p, tau, *, inverse: str = "inv", grouping: str = "separate") -> np.ndarray:
    """Eq. 52: ``dS_i/dt = -tau_i - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i - dH/dp_i`` (constant targets)."""
    v, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    return -np.asarray(tau) + tail - v


def eq55_torque(chain: Chain, q, p, theta_d, p_d, pdot_d, Kp, Kv, *, inverse: str = "inv",
                grouping: str = "separate") -> np.ndarray:
    """Eq. 55 (Theorem 2): ``tau_i = K_pi theta~_i + K_vi p~_i + pdot_di - sum_j P_j^T [N_i^{-1} P_i, s_i] - G_j^T s_i``."""
    _, tail = _law_tail(chain, q, p, inverse=inverse, grouping=grouping)
    th = np.asarray(theta_d) - np.asarray(q)
    pt = np.asarray(p_d) - np.asarray(p)
    return np.asarray(Kp) * th + np.asarray(Kv) * pt + np.asarray(pdot_d) + tail
