"""Printed forms of Section 3.4: the Euler-Lagrange terms (eqs. 39-41, A4, A9)."""

from __future__ import annotations

import numpy as np

from ...algebra import screw as sc
from ...model.record import Chain
from ._common import _ein, _sum_mask, _twist_mask
from .inertias import eq32_inertias, gravity_coscrews
from .screws import eq26_current_screws, eq27_twists

# --------------------------------------------------------------------------- eqs. 39-41, A4, A9

def twist_rates(chain: Chain, q, v, a, *, S=None, V=None) -> np.ndarray:
    """``dV_j/dt = sum_k (s_k thetaddot_k + [V_k, s_k] thetadot_k)`` over the ancestors k of j, ``(B, dof, 6)``.

    Uses the paper's ``d/dt s_k = ad(V_k) s_k`` (eqs. A6-A7).
    """
    S = eq26_current_screws(chain, q) if S is None else S
    V = eq27_twists(chain, q, v, screws=S) if V is None else V
    terms = S * np.asarray(a)[..., None] + sc.bracket(V, S) * np.asarray(v)[..., None]
    return _ein("kj,bkc->bjc", _twist_mask(chain, "ancestors"), terms)


def _kin(chain: Chain, q, v, a=None):
    S = eq26_current_screws(chain, q)
    V = eq27_twists(chain, q, v, screws=S)
    N = eq32_inertias(chain, q)
    dV = None if a is None else twist_rates(chain, q, v, a, S=S, V=V)
    return S, V, N, dV


def pair_brackets(X, Y) -> np.ndarray:
    """``[X_i, Y_j]`` for every pair, ``(B, n, n, 6)``."""
    return sc.bracket(X[:, :, None, :], Y[:, None, :, :])


def eq39_dL_dthetadot_rate(chain: Chain, q, v, a, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 39: ``sum_{j=i}^n s_i^T N_j dV_j + V_j^T N_j [s_i, V_j] + V_j^T N_j [V_i, s_i]``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t1 = _ein("bik,bjkl,bjl->bij", S, N, dV)
    t2 = _ein("bjk,bijk->bij", NV, pair_brackets(S, V))
    t3 = _ein("bjk,bik->bij", NV, sc.bracket(V, S))
    return np.sum((t1 + t2 + t3) * _sum_mask(chain, mode), axis=-1)


def eqA9_dL_dthetadot_rate(chain: Chain, q, v, a) -> np.ndarray:
    """Eq. A9: ``sum_{j=i}^n dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] + V_j^T N_j [V_i, s_i]``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t1 = _ein("bjk,bjkl,bil->bij", dV, N, S)
    t2 = _ein("bjk,bijk->bij", NV, pair_brackets(S, V))
    t3 = _ein("bjk,bik->bij", NV, sc.bracket(V, S))
    return np.sum((t1 + t2 + t3) * _sum_mask(chain, "descendants"), axis=-1)


def eq40_dL_dtheta(chain: Chain, q, v, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 40 (= A15): ``sum_{j=i}^n G_j^T s_i - V_j^T N_j [s_i, V_i]``, ``(B, dof)``."""
    S, V, N, _ = _kin(chain, q, v)
    G = gravity_coscrews(chain, q, N=N)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t = _ein("bjk,bik->bij", G, S) - _ein("bjk,bik->bij", NV, sc.bracket(S, V))
    return np.sum(t * _sum_mask(chain, mode), axis=-1)


def eq41_torques(chain: Chain, q, v, a, *, mode: str = "descendants") -> np.ndarray:
    """Eq. 41 (= A16): ``tau_i = sum_{j=i}^n dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i``, ``(B, dof)``."""
    S, V, N, dV = _kin(chain, q, v, a)
    G = gravity_coscrews(chain, q, N=N)
    NV = _ein("bjkl,bjl->bjk", N, V)
    t = (_ein("bjk,bjkl,bil->bij", dV, N, S) + _ein("bjk,bijk->bij", NV, pair_brackets(S, V))
         - _ein("bjk,bik->bij", G, S))
    return np.sum(t * _sum_mask(chain, mode), axis=-1)


def eqA4_momentum(chain: Chain, q, v, *, twists: str = "eq27") -> np.ndarray:
    """Eq. A4: ``dL/dthetadot_i = sum_{j=i}^n s_i^T N_j V_j``, ``(B, dof)``.

    ``twists="eq27"``: ``V_j`` the twist of link j (eq. 27); ``"A3"``: ``V_j = s_j thetadot_j`` as A3 writes.
    """
    S = eq26_current_screws(chain, q)
    N = eq32_inertias(chain, q)
    if twists == "eq27":
        V = eq27_twists(chain, q, v, screws=S)
    elif twists == "A3":
        V = S * np.asarray(v)[..., None]
    else:
        raise ValueError(f"unknown twists {twists!r}")
    t = _ein("bik,bjkl,bjl->bij", S, N, V)
    return np.sum(t * _sum_mask(chain, "descendants"), axis=-1)
