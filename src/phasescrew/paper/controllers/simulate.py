"""Closed-loop simulation in phase space (theta, p): Euler or RK4, the torque held over each step."""

from __future__ import annotations

import numpy as np

from ... import engine as dyn
from ...errors import InvalidInputError
from ...model.record import Chain
from ._setup import _NEEDS_G, PAPER_GAINS
from .laws import law_torque

# --------------------------------------------------------------------------- simulation

def simulate(chain: Chain, controllers, theta0, p0, theta_d, *, dt: float, horizon: float,
             integrator: str = "euler", gains: dict | None = None, record=None) -> dict:
    """Simulate ``B`` closed-loop runs at once, each with its own controller, start and target.

    ``controllers``: ``B`` names; ``theta0, p0, theta_d``: ``(B, dof)``; ``record``:
    boolean ``(B,)`` of the runs whose full trajectories are kept (default all).
    Returns ``t (K,)``, ``theta, p, tau, S (K, R, dof)`` for the recorded runs,
    ``err_inf, S_inf (K, B)`` (``max_i |theta~_i|``, ``max_i |S_i|``) and
    ``diverged (B,)`` for every run, with ``K = round(horizon/dt) + 1``; ``tau[k]`` is the
    torque held over ``[t_k, t_k + dt)``. A run whose state stops being finite
    (or exceeds 1e6) is frozen and flagged ``diverged``.
    """
    if integrator not in ("euler", "rk4"):
        raise InvalidInputError(f"integrator must be 'euler' or 'rk4', got {integrator!r}")
    gains = gains or PAPER_GAINS
    theta = np.array(theta0, dtype=float)
    p = np.array(p0, dtype=float)
    theta_d = np.asarray(theta_d, dtype=float)
    B, n = theta.shape
    names = np.asarray(list(controllers))
    if names.shape != (B,):
        raise InvalidInputError(f"need {B} controller names, got {names.shape}")
    masks = [(name, np.flatnonzero(names == name)) for name in dict.fromkeys(names.tolist())]
    needs_g = any(name in _NEEDS_G for name, _ in masks)
    Md = dyn.mass_matrix(chain, theta_d) if "pd_gc_matched" in names else None
    rec = np.arange(B) if record is None else np.flatnonzero(np.asarray(record, dtype=bool))
    steps = int(round(horizon / dt))
    K = steps + 1
    out: dict = {
        "t": dt * np.arange(K),
        "theta": np.empty((K, rec.size, n)), "p": np.empty((K, rec.size, n)),
        "tau": np.empty((K, rec.size, n)), "S": np.empty((K, rec.size, n)),
        "err_inf": np.empty((K, B)), "S_inf": np.empty((K, B)),
    }
    integral = np.zeros((B, n))
    diverged = np.zeros(B, dtype=bool)
    zeros = np.zeros((B, n))
    for k in range(K):
        theta_dot = dyn.dH_dp(chain, theta, p)
        f0 = dyn.momentum_rate(chain, theta, p, zeros)           # = -dH/dtheta (eq. 47)
        g = dyn.gravity_torque(chain, theta) if needs_g else None
        e = theta_d - theta
        ptil = -p
        S = ptil + e
        tau = np.zeros((B, n))
        for name, idx in masks:
            tau[idx] = law_torque(name, gains[name], e[idx], ptil[idx], theta_dot[idx], -f0[idx],
                             None if g is None else g[idx], integral[idx], 0.0,
                             None if Md is None else Md[idx])
        out["theta"][k], out["p"][k], out["tau"][k], out["S"][k] = theta[rec], p[rec], tau[rec], S[rec]
        out["err_inf"][k] = np.max(np.abs(e), axis=1)
        out["S_inf"][k] = np.max(np.abs(S), axis=1)
        if k == steps:
            break
        pdot = tau + f0                                          # == momentum_rate(chain, theta, p, tau)
        if integrator == "euler":
            theta_new = theta + dt * theta_dot
            p_new = p + dt * pdot
        else:
            k1t, k1p = theta_dot, pdot
            th, pp = theta + 0.5 * dt * k1t, p + 0.5 * dt * k1p
            k2t, k2p = dyn.dH_dp(chain, th, pp), dyn.momentum_rate(chain, th, pp, tau)
            th, pp = theta + 0.5 * dt * k2t, p + 0.5 * dt * k2p
            k3t, k3p = dyn.dH_dp(chain, th, pp), dyn.momentum_rate(chain, th, pp, tau)
            th, pp = theta + dt * k3t, p + dt * k3p
            k4t, k4p = dyn.dH_dp(chain, th, pp), dyn.momentum_rate(chain, th, pp, tau)
            theta_new = theta + dt / 6 * (k1t + 2 * k2t + 2 * k3t + k4t)
            p_new = p + dt / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
        integral = integral + dt * e
        bad = ~(np.all(np.isfinite(theta_new), axis=1) & np.all(np.isfinite(p_new), axis=1)
                & (np.max(np.abs(theta_new), axis=1) < 1e6) & (np.max(np.abs(p_new), axis=1) < 1e6))
        bad |= diverged
        if bad.any():
            diverged |= bad
            theta_new[bad], p_new[bad] = theta[bad], p[bad]
        theta, p = theta_new, p_new
    out["diverged"] = diverged
    out["recorded"] = rec
    return out
