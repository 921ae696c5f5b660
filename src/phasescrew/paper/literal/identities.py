"""Printed forms behind the main line.

The rotor identity (eqs. 21-22), linearity of co-screws (eq. 28) and the Euler-Lagrange equation (eq. 38).
"""

from __future__ import annotations

import numpy as np

from ...algebra import ga
from ...model.record import Chain
from .inertias import eqA1_lagrangian
from .lagrange import eq39_dL_dthetadot_rate
from .screws import rotation_generator as _L

# --------------------------------------------------------------------------- eqs. 21-22, 28, 38

def rotor_rates(axes, theta, thetadot) -> tuple[np.ndarray, np.ndarray]:
    """The paper's rotor derivatives (before eq. 18): ``dR/dt = -thetadot/2 L R``, ``dR~/dt = thetadot/2 L R~``.

    ``axes (dof, 3)``, ``theta, thetadot (B, dof)`` -> two ``(B, dof, 8)`` multivectors.
    """
    L = _L(axes)[None]                                        # (1, dof, 8)
    R = ga.rotor(L, theta)                                    # (B, dof, 8)
    td = np.asarray(thetadot)[..., None]
    return -0.5 * td * ga.geometric(L, R), 0.5 * td * ga.geometric(L, ga.reverse(R))


def eq21_sum(axes, theta, thetadot) -> np.ndarray:
    """Eq. 21: ``d/dt(R) R~ + R d/dt(R~)`` with the paper's rotor derivatives, ``(B, dof, 8)`` (claimed 0)."""
    L = _L(axes)[None]
    R = ga.rotor(L, theta)
    dR, dRt = rotor_rates(axes, theta, thetadot)
    return ga.geometric(dR, ga.reverse(R)) + ga.geometric(R, dRt)


def eq22_terms(axes, thetadot, *, printed: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 22 at the identity: the two terms of eq. 21. ``printed``: ``L thetadot`` and ``-L thetadot``."""
    L = _L(axes)[None]
    td = np.asarray(thetadot)[..., None]
    if printed:
        return L * td, -L * td
    return -0.5 * L * td, 0.5 * L * td


def eq28_evaluation(P, s1, s2, a, b) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 28 with the evaluation map of eq. 30: ``F(a s1 + b s2)`` and ``a F(s1) + b F(s2)``, ``F(s) = P^T s``."""
    a = np.asarray(a)[..., None]
    b = np.asarray(b)[..., None]
    lhs = np.einsum("...k,...k->...", P, a * s1 + b * s2)
    rhs = a[..., 0] * np.einsum("...k,...k->...", P, s1) + b[..., 0] * np.einsum("...k,...k->...", P, s2)
    return lhs, rhs


def dL_dtheta_numeric(chain: Chain, q, v, *, sign: float = -1.0, h: float = 1e-3) -> np.ndarray:
    """``dL/dtheta`` of eq. A1's Lagrangian (``sign`` as in :func:`eq36_potential_energy`) at fixed thetadot.

    Fourth-order central differences (steps ``h``, ``2h``: truncation ``O(h^4)``, rounding ``~eps |L| / h``),
    independent of the closed form of eq. 40. ``(B, dof)``.
    """
    q = np.asarray(q, dtype=float)
    out = np.empty_like(q)
    for i in range(chain.dof):
        e = np.zeros(chain.dof)
        e[i] = h
        f = [eqA1_lagrangian(chain, q + k * e, v, sign=sign) for k in (2, 1, -1, -2)]
        out[:, i] = (-f[0] + 8 * f[1] - 8 * f[2] + f[3]) / (12 * h)
    return out


def eq38_torques(chain: Chain, q, v, a, *, sign: float = -1.0) -> np.ndarray:
    """Eq. 38, the Euler-Lagrange equation, with eq. A1's Lagrangian: ``tau = d/dt(dL/dthetadot) - dL/dtheta``.

    ``d/dt(dL/dthetadot)`` from eq. 39 (it does not involve ``E_p``), ``dL/dtheta`` by
    :func:`dL_dtheta_numeric` of the Lagrangian with the printed (``sign=-1``) or corrected
    (``sign=+1``) potential energy. ``(B, dof)``.
    """
    return eq39_dL_dthetadot_rate(chain, q, v, a) - dL_dtheta_numeric(chain, q, v, sign=sign)
