"""Printed forms of Section 5: the 1-DoF (eqs. 58-64) and 2-DoF (eqs. 65-71) examples."""

from __future__ import annotations

import numpy as np

from ...algebra import ga
from ...algebra import screw as sc
from ...model.record import Chain
from .hamilton import n_inv_p, phase_terms, eq46_velocity

# --------------------------------------------------------------------------- the examples (58-71)

#: Table 1 (Section 5.1) and Table 3 (Section 5.2).
PAPER_1DOF = {"m": 0.25, "l": 0.5, "g": 9.81}
PAPER_2DOF = {"m1": 0.25, "m2": 0.25, "l1": 2.0, "l2": 2.0, "g": 9.81}
#: The paper's basis in the URDF world of ``robots/paper_*.urdf`` (robots/README.md).
E1 = np.array([1.0, 0.0, 0.0])
E2 = np.array([0.0, 0.0, 1.0])
E3 = np.array([0.0, -1.0, 0.0])


def _paper_vector(x) -> np.ndarray:
    """Components on the paper's (e1, e2, e3) -> URDF world components."""
    x = np.asarray(x, dtype=float)
    return x[..., 0, None] * E1 + x[..., 1, None] * E2 + x[..., 2, None] * E3


def eq58_s1() -> np.ndarray:
    """Text under eq. 58: ``s_1(0) = (L*; L x x) = (e1e2*; e1e2 x 0) = (e3; 0)`` in GA, as URDF-world ``(6,)``.

    Returns the GA evaluation of the middle expression (``L = e1 e2`` of the
    paper's plane, ``x = 0``) mapped to the world; the caller compares it with
    the printed result ``(e3; 0)`` and with Pinocchio.
    """
    L = ga.bivector([0.0, 0.0, 1.0])                  # e1 e2 in the paper's own (e1, e2, e3)
    w = ga.vector_part(ga.dual(L))
    v = ga.vector_part(ga.commutator(L, ga.vector([0.0, 0.0, 0.0])))
    return np.concatenate([_paper_vector(w), _paper_vector(v)])


def eq58_G1(c0) -> np.ndarray:
    """Text under eq. 58: ``G_1 = (-m g c(0) x e2; -m g e2)`` (Table 1), ``c0`` ``(..., 3)`` world -> ``(..., 6)``."""
    m, g = PAPER_1DOF["m"], PAPER_1DOF["g"]
    c0 = np.asarray(c0, dtype=float)
    return np.concatenate([-m * g * np.cross(c0, E2), np.broadcast_to(-m * g * E2, c0.shape)], axis=-1)


def eq58_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv") -> tuple[np.ndarray, np.ndarray]:
    """Eq. 58 on the 1-DoF robot: the middle ``tau_1 + G_1^T s_1 - P_1^T[s_1, N_1^{-1} P_1]`` and the right ``tau_1 + G_1^T s_1``."""
    v, S, V, N, P, G = phase_terms(chain, q, p)
    X = n_inv_p(chain, N, P, V, inverse)
    tau = np.asarray(tau)
    gs = np.sum(G[:, 0] * S[:, 0], -1)
    middle = tau[:, 0] + gs - np.sum(P[:, 0] * sc.bracket(S[:, 0], X[:, 0]), -1)
    return middle, tau[:, 0] + gs


def eq59_momentum_rate(tau) -> np.ndarray:
    """Eq. 59 (at the home position): ``pdot_1 = tau_1 + G_1^T (e3; 0)`` with ``c(0) = l e1``, ``(B,)``."""
    G1 = eq58_G1(PAPER_1DOF["l"] * E1)
    s1 = np.concatenate([E3, np.zeros(3)])
    return np.asarray(tau)[:, 0] + G1 @ s1


def eq60_momentum_rate(tau) -> np.ndarray:
    """Eq. 60 (at the home position): ``pdot_1 = tau_1 - m g e1 . c(0)``, ``(B,)``."""
    m, g, l = PAPER_1DOF["m"], PAPER_1DOF["g"], PAPER_1DOF["l"]
    return np.asarray(tau)[:, 0] - m * g * (E1 @ (l * E1))


def eq61_momentum_rate(q, tau) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 61: ``tau_1 - m g e1 . l(cos th e1 + sin th e2)`` and ``tau_1 - m g l cos th``, each ``(B,)``."""
    m, g, l = PAPER_1DOF["m"], PAPER_1DOF["g"], PAPER_1DOF["l"]
    th = np.asarray(q)[:, 0]
    c = l * (np.cos(th)[:, None] * E1 + np.sin(th)[:, None] * E2)
    tau1 = np.asarray(tau)[:, 0]
    return tau1 - m * g * (c @ E1), tau1 - m * g * l * np.cos(th)


def eq62_rhs(chain: Chain, q, p, S, K, KS) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 62: ``K_1 sign(S_1) + K_S1 S_1 - dH/dp_1`` and ``... - p/(m l^2)`` (Table 1), each ``(B,)``."""
    m, l = PAPER_1DOF["m"], PAPER_1DOF["l"]
    S1 = np.asarray(S)[:, 0]
    base = K * np.sign(S1) + KS * S1
    return base - eq46_velocity(chain, q, p)[:, 0], base - np.asarray(p)[:, 0] / (m * l**2)


def eq63_surface(q, p, theta_d, p_d) -> np.ndarray:
    """Eq. 63 as printed: ``S_1 = theta_1 + p~_1``, ``(B,)``."""
    return np.asarray(q)[:, 0] + (np.asarray(p_d) - np.asarray(p))[:, 0]


def eq64_rhs(q, v, p, theta_d, p_d, pdot_d, Kp, Kv, *, printed: bool = True) -> np.ndarray:
    """Eq. 64: ``K_p1 thetadot_1 + K_v1 p~_1 + pdot_d1`` (printed) or with ``theta~_1`` (``printed=False``), ``(B,)``."""
    first = np.asarray(v)[:, 0] if printed else (np.asarray(theta_d) - np.asarray(q))[:, 0]
    return Kp * first + Kv * (np.asarray(p_d) - np.asarray(p))[:, 0] + np.asarray(pdot_d)[:, 0]


def eq65_66_momentum_rate(chain: Chain, q, p, tau, *, inverse: str = "inv") -> np.ndarray:
    """Eqs. 65-66 on the 2-DoF robot, term by term as printed, ``(B, 2)``.

    ``pdot_1 = tau_1 + G_1^T s_1 + G_2^T s_1 - P_1^T[s_1, N_1^{-1}P_1] - P_2^T[s_1, N_1^{-1}P_1]``,
    ``pdot_2 = tau_2 + G_2^T s_2 - P_2^T[s_2, N_2^{-1}P_2]``.
    """
    v, S, V, N, P, G = phase_terms(chain, q, p)
    X = n_inv_p(chain, N, P, V, inverse)
    tau = np.asarray(tau)
    dot = lambda a, b: np.sum(a * b, -1)  # noqa: E731
    b1 = sc.bracket(S[:, 0], X[:, 0])
    b2 = sc.bracket(S[:, 1], X[:, 1])
    p1 = tau[:, 0] + dot(G[:, 0], S[:, 0]) + dot(G[:, 1], S[:, 0]) - dot(P[:, 0], b1) - dot(P[:, 1], b1)
    p2 = tau[:, 1] + dot(G[:, 1], S[:, 1]) - dot(P[:, 1], b2)
    return np.stack([p1, p2], axis=-1)


def eq69_surfaces(q, p, theta_d, p_d) -> np.ndarray:
    """Eq. 69 as printed: ``S_1 = theta_1 + p~_1``, ``S_2 = theta~_2 + p~_2``, ``(B, 2)``."""
    q, p, theta_d, p_d = (np.asarray(x) for x in (q, p, theta_d, p_d))
    return np.stack([q[:, 0] + (p_d - p)[:, 0], (theta_d - q)[:, 1] + (p_d - p)[:, 1]], axis=-1)


def eq70_71_rhs(q, v, p, theta_d, p_d, pdot_d, Kp, Kv, *, printed: bool = True) -> np.ndarray:
    """Eqs. 70-71: ``K_p1 theta~_1 + K_v1 p~_1 + pdot_d1`` and ``K_p2 thetadot_2 + K_v2 p~_2 + pdot_d2`` (printed), ``(B, 2)``.

    ``printed=False`` puts ``theta~_2`` in eq. 71.
    """
    q, v, p, theta_d, p_d, pdot_d = (np.asarray(x) for x in (q, v, p, theta_d, p_d, pdot_d))
    r1 = Kp * (theta_d - q)[:, 0] + Kv * (p_d - p)[:, 0] + pdot_d[:, 0]
    first = v[:, 1] if printed else (theta_d - q)[:, 1]
    r2 = Kp * first + Kv * (p_d - p)[:, 1] + pdot_d[:, 1]
    return np.stack([r1, r2], axis=-1)
