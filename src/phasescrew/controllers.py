"""The paper's controllers (Section 4, Theorems 1-2; Section 5, Tables 2 and 4) in phase space.

State ``(theta, p)``, ``(..., dof)`` each; the plant is the engine's Hamilton
equations, ``theta_dot = dH_dp(chain, theta, p)`` (eq. 46) and
``p_dot = momentum_rate(chain, theta, p, tau)`` (eq. 48), simulated for a
whole batch of runs at once.

Control laws (errors ``theta~ = theta_d - theta``, ``p~ = p_d - p``; regulation:
``p_d = 0`` and ``p_dot_d = 0``, the momentum of the robot at rest at the target):

* ``theorem1`` (eq. 49, sliding mode): ``tau = K sign(S) + K_S S - dH/dp + C``
  with the surface ``S = p~ + theta~``;
* ``theorem2`` (eq. 55): ``tau = K_p theta~ + K_v p~ + p_dot_d + C``;
* ``pd`` / ``pid`` (Tables 2 and 4, as printed, *no* gravity compensation):
  ``tau = K_p e + K_v de/dt (+ K_I int e dt)``, ``e = theta~``, ``de/dt = -theta_dot``;
* ``pd_gc``: PD plus gravity compensation ``g(theta)`` (the fair baseline);
* ``pd_gc_matched``: ``tau = K_p e - K_v M(theta_d) theta_dot + g(theta)``, whose
  linearisation at the target equals Theorem 2's (``e'' + K_v e' + K_p M^-1 e = 0``).

``C`` is the tail of eqs. 49 and 55, ``- sum_{j>=i} P_j^T [N_i^-1 P_i, s_i] - G_j^T s_i``.
The paper's robots have point masses, so ``N_i`` is singular (rank 3) and the
printed ``N_i^-1 P_i`` does not exist; we use the twist ``V_i`` it stands for
(``P_i = N_i V_i``). Read as ``sum_j (-P_j^T [V_i, s_i] - G_j^T s_i)`` it is
exactly ``dH/dtheta_i`` of eq. 47 (``[V, s] = -[s, V]``), so the closed loops
are (eq. 48 minus the law)::

    Theorem 1:  p_dot = K sign(S) + K_S S - dH/dp      (eqs. 54, 62)
    Theorem 2:  d/dt p~ = -K_p theta~ - K_v p~         (eq. 57)

:func:`eq49_coupling` evaluates the tail from screws and co-screws (both
readings of the sum); the simulation uses the engine's ``dH/dtheta``
(``-momentum_rate(chain, theta, p, 0)``), which the tests show equal to it.

Sampling: every law is evaluated once per step from the state at the start of
the step and held over the step (a digital controller, zero-order hold). With
Euler (the paper's integrator) that is plain explicit Euler of the closed
loop; with ``"rk4"`` the plant is integrated by RK4 between samples while the
torque (and so ``sign(S)``) stays constant, so RK4 never straddles the
discontinuity of the sliding term. The PID integral is the controller state
``I_{k+1} = I_k + dt e_k``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from . import dynamics as dyn
from . import screw as sc
from ._io import atomic_savefig
from .chain import Chain, load_robot

__all__ = [
    "PAPER_GAINS", "CONTROLLERS", "PAPER_SETUPS", "sliding_surface", "eq49_coupling", "control_torque",
    "simulate", "settling_time", "overshoot", "steady_state_error", "chattering", "run_controllers",
]

#: Tables 2 and 4 (the same numbers for both robots; K, K_S, K_p, K_v, K_I per joint).
PAPER_GAINS = {
    "theorem1": {"K": 1.0, "K_S": 10.0},
    "theorem2": {"K_p": 25.0, "K_v": 25.0},
    "pd": {"K_p": 25.0, "K_v": 25.0},
    "pid": {"K_p": 25.0, "K_v": 25.0, "K_I": 15.0},
    "pd_gc": {"K_p": 25.0, "K_v": 25.0},
    "pd_gc_matched": {"K_p": 25.0, "K_v": 25.0},
}
CONTROLLERS = tuple(PAPER_GAINS)
PAPER_CONTROLLERS = ("theorem1", "theorem2", "pd", "pid")

#: Section 5: Euler, dt, theta(0) = p(0) = 0, targets; the horizon is ours (the paper gives none).
PAPER_SETUPS = {
    "paper_1dof": {"dt": 1e-3, "horizon": 10.0, "target_deg": (45.0,), "figures": ("fig2.png",)},
    "paper_2dof": {"dt": 1e-2, "horizon": 30.0, "target_deg": (175.0, 45.0), "figures": ("fig4.png", "fig5.png")},
}

BAND = 0.02            # settling band: 2 % of each joint's initial error
TAIL = 0.10            # steady-state error: mean |e| over the last 10 % of the horizon
_NEEDS_G = ("pd_gc", "pd_gc_matched")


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
    raise ValueError(f"reading must be 'separate' or 'grouped', got {reading!r}")


def _gain(gains: dict, key: str):
    return np.asarray(gains[key], dtype=float)


def _laws(name, gains, e, ptil, theta_dot, dHdq, g, integral, pdot_d, Md):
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
    raise ValueError(f"unknown controller {name!r}; choose from {', '.join(CONTROLLERS)}")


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
    return _laws(controller, gains, e, ptil, theta_dot, dHdq, g,
                 np.broadcast_to(np.asarray(integral, float), theta.shape), np.asarray(pdot_d, float), Md)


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
        raise ValueError(f"integrator must be 'euler' or 'rk4', got {integrator!r}")
    gains = gains or PAPER_GAINS
    theta = np.array(theta0, dtype=float)
    p = np.array(p0, dtype=float)
    theta_d = np.asarray(theta_d, dtype=float)
    B, n = theta.shape
    names = np.asarray(list(controllers))
    if names.shape != (B,):
        raise ValueError(f"need {B} controller names, got {names.shape}")
    masks = [(name, np.flatnonzero(names == name)) for name in dict.fromkeys(names.tolist())]
    needs_g = any(name in _NEEDS_G for name, _ in masks)
    Md = dyn.mass_matrix(chain, theta_d) if "pd_gc_matched" in names else None
    rec = np.arange(B) if record is None else np.flatnonzero(np.asarray(record, dtype=bool))
    steps = int(round(horizon / dt))
    K = steps + 1
    out = {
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
            tau[idx] = _laws(name, gains[name], e[idx], ptil[idx], theta_dot[idx], -f0[idx],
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


# --------------------------------------------------------------------------- metrics

def settling_time(t, e, band: float = BAND):
    """Per joint, the time after which ``|e_i| <= band |e_i(0)|`` for good; ``None`` if never.

    ``t (K,)``, ``e (K, dof)`` -> list of ``dof`` floats or ``None`` (not settled at the horizon).
    """
    e = np.asarray(e, dtype=float)
    out = []
    for i in range(e.shape[1]):
        tol = band * abs(e[0, i])
        outside = np.flatnonzero(~(np.abs(e[:, i]) <= tol))
        if outside.size == 0:
            out.append(0.0)
        elif outside[-1] == e.shape[0] - 1:
            out.append(None)
        else:
            out.append(float(t[outside[-1] + 1]))
    return out


def overshoot(e) -> list[float]:
    """Per joint, ``max(0, max_t(-sign(e_i(0)) e_i(t))) / |e_i(0)|`` (fraction of the initial error)."""
    e = np.asarray(e, dtype=float)
    out = []
    for i in range(e.shape[1]):
        e0 = e[0, i]
        out.append(float(max(0.0, np.max(-np.sign(e0) * e[:, i])) / abs(e0)) if e0 != 0 else 0.0)
    return out


def steady_state_error(e, tail: float = TAIL) -> list[float]:
    """Per joint, the mean ``|e_i|`` over the last ``tail`` fraction of the samples."""
    e = np.asarray(e, dtype=float)
    m = max(1, int(round(tail * e.shape[0])))
    return [float(x) for x in np.mean(np.abs(e[-m:]), axis=0)]


def chattering(t, S, tau):
    """Sliding-mode chattering after the surface is reached.

    Per joint, the reaching time ``t_r`` is the first sample at which ``S_i``
    has changed sign (or is 0). Returns ``(reaching_times, sign_changes_per_s,
    torque_variation_per_s)``: the number of sign changes of ``S_i`` per second
    over ``[t_r, T]`` and the total variation ``sum |tau_i(k+1) - tau_i(k)|`` per
    second over the same interval (N m / s). ``None`` where never reached.
    """
    t = np.asarray(t)
    reach, rate, tv = [], [], []
    for i in range(S.shape[1]):
        s = np.sign(S[:, i])
        changed = np.flatnonzero((s != s[0]) | (s == 0))
        if changed.size == 0 or changed[0] >= len(t) - 1:
            reach.append(None), rate.append(None), tv.append(None)
            continue
        k0 = changed[0]
        span = t[-1] - t[k0]
        flips = np.count_nonzero(s[k0 + 1:] != s[k0:-1])
        reach.append(float(t[k0]))
        rate.append(float(flips / span))
        tv.append(float(np.sum(np.abs(np.diff(tau[k0:, i]))) / span))
    return reach, rate, tv


def _max_or_none(xs):
    return None if any(x is None for x in xs) else float(max(xs))


def _settle_norm(t, err_inf, band: float = BAND):
    """Settling time of ``max_i |theta~_i|`` (``(K, B)``) per run: ``(B,)`` floats, ``nan`` if never."""
    inside = err_inf <= band * err_inf[:1]
    # last sample outside the band, per run
    outside_any = ~inside
    last = np.where(outside_any.any(axis=0),
                    err_inf.shape[0] - 1 - np.argmax(outside_any[::-1], axis=0), -1)
    ts = np.where(last < 0, 0.0, t[np.minimum(last + 1, len(t) - 1)])
    return np.where(last == err_inf.shape[0] - 1, np.nan, ts)


# --------------------------------------------------------------------------- experiments

REAL_ARMS = {
    # robot: (dt, horizon). dt <= lambda_min(M)/4 keeps the sampled closed loops stable
    # (Theorem 2 under Euler needs dt < lambda_min K_v/K_p, Theorem 1 on its surface
    # dt < 2 lambda_min); the horizon covers reaching (< 0.5 s) plus 1.25 ln(50)
    # lambda_max(M), the time the slowest mode exp(-t/lambda_max) needs to enter the 2 % band.
    "double_pendulum": (1e-4, 1.0),
    "ur5": (4e-3, 25.0),
}
PAPER_DT_CHECK = (1e-2, 2.0)     # the paper's 2-DoF step, applied to the real arms, for 2 s
RANDOM_CONTROLLERS = ("theorem1", "theorem2", "pd_gc")


def _rng(seed: int, robot: str):
    import zlib
    return np.random.default_rng([int(seed), zlib.crc32(robot.encode())])


def _random_starts(chain: Chain, count: int, seed: int):
    """``count`` seeded starts and targets: ``theta0, theta_d ~ U[-pi, pi]``, ``p0 = M(theta0) v0``, ``v0 ~ N(0, 1)``."""
    rng = _rng(seed, chain.name)
    theta0 = rng.uniform(-np.pi, np.pi, (count, chain.dof))
    theta_d = rng.uniform(-np.pi, np.pi, (count, chain.dof))
    v0 = rng.standard_normal((count, chain.dof))
    return theta0, dyn.momentum(chain, theta0, v0), theta_d


def _summaries(out, names, random_rows, K1: float, dt: float) -> list[dict]:
    """Per random run: convergence of ``max |theta~|`` and, for Theorem 1, the surface."""
    t, err, Sinf = out["t"], out["err_inf"], out["S_inf"]
    ts = _settle_norm(t, err)
    band_S = 2.0 * K1 * dt
    rows = []
    for b in random_rows:
        e0, eT = float(err[0, b]), float(err[-1, b])
        row = {"controller": str(names[b]), "err0": e0, "errT": eT, "ratio": eT / e0 if e0 > 0 else 0.0,
               "err_max": float(np.max(err[:, b])), "diverged": bool(out["diverged"][b]),
               "settling_time_s": None if np.isnan(ts[b]) else float(ts[b]), "index": int(b)}
        row["converged"] = bool(not row["diverged"] and np.isfinite(eT) and eT <= BAND * e0)
        if names[b] == "theorem1":
            s = Sinf[:, b]
            before = s[:-1] > band_S
            inc = np.diff(s)[before]
            row["S_T"] = float(s[-1])
            row["reached"] = bool(s[-1] <= band_S)
            row["S_max_increase"] = float(inc.max()) if inc.size else 0.0
        rows.append(row)
    return rows


def _task(robot: str, integrator: str, dt: float, horizon: float, paper: bool, n_random: int,
          seed: int) -> dict:
    """One batched simulation: the paper set-up's controllers and/or random starts (a pool task)."""
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = load_robot(robot)
    names, th0, p0, thd, rec = [], [], [], [], []
    n = chain.dof
    if paper:
        target = np.radians(PAPER_SETUPS[robot]["target_deg"])
        for name in CONTROLLERS:
            names.append(name), th0.append(np.zeros(n)), p0.append(np.zeros(n)), thd.append(target)
            rec.append(True)
    starts = None
    if n_random:
        a, b, c = _random_starts(chain, n_random, seed)
        starts = {"theta0": a, "p0": b, "theta_d": c}
        ctrls = RANDOM_CONTROLLERS if robot in PAPER_SETUPS else RANDOM_CONTROLLERS[:2]
        for name in ctrls:
            for r in range(n_random):
                names.append(name), th0.append(a[r]), p0.append(b[r]), thd.append(c[r]), rec.append(False)
    names = np.array(names)
    import time
    t0 = time.perf_counter()
    out = simulate(chain, names, np.array(th0), np.array(p0), np.array(thd), dt=dt, horizon=horizon,
                   integrator=integrator, record=np.array(rec))
    result = {"robot": robot, "integrator": integrator, "dt": dt, "horizon": horizon,
              "seconds": time.perf_counter() - t0, "steps": len(out["t"]) - 1}
    if paper:
        k = len(CONTROLLERS)
        result["paper"] = {"controllers": list(CONTROLLERS), "t": out["t"], "theta": out["theta"][:, :k],
                           "p": out["p"][:, :k], "tau": out["tau"][:, :k], "S": out["S"][:, :k],
                           "theta_d": np.array(thd[:k]), "diverged": out["diverged"][:k]}
    if n_random:
        first = len(CONTROLLERS) if paper else 0
        result["random"] = _summaries(out, names, range(first, len(names)),
                                      PAPER_GAINS["theorem1"]["K"], dt)
        result["starts"] = starts
    return result


def _paper_rows(res: dict, setup: str) -> list[dict]:
    """Controller-table rows of one paper-set-up simulation."""
    P = res["paper"]
    t = P["t"]
    rows = []
    for r, name in enumerate(P["controllers"]):
        e = P["theta_d"][r] - P["theta"][:, r]
        ts = settling_time(t, e)
        os_ = overshoot(e)
        sse = steady_state_error(e)
        row = {
            "robot": res["robot"], "controller": name, "setup": setup,
            "integrator": "euler" if res["integrator"] == "euler" else "rk4-zoh",
            "dt": res["dt"], "horizon_s": res["horizon"],
            "target_deg": [float(x) for x in np.degrees(P["theta_d"][r])],
            "settling_time_s": _max_or_none(ts), "settling_time_per_joint_s": ts,
            "overshoot": float(max(os_)), "overshoot_per_joint": os_,
            "steady_state_error": float(max(sse)), "steady_state_error_per_joint": sse,
            "steady_state_error_deg": float(np.degrees(max(sse))),
            "peak_torque": float(np.max(np.abs(P["tau"][:, r]))),
            "peak_error_ratio": float(max(np.max(np.abs(e[:, i])) / abs(e[0, i]) if e[0, i] else 0.0
                                          for i in range(e.shape[1]))),
            "diverged": bool(P["diverged"][r]),
            "chattering": None, "torque_variation_per_s": None, "reaching_time_s": None,
        }
        if name == "theorem1":
            reach, rate, tv = chattering(t, P["S"][:, r], P["tau"][:, r])
            row["reaching_time_s"] = _max_or_none(reach)
            row["chattering"] = _max_or_none(rate)
            row["torque_variation_per_s"] = _max_or_none(tv)
        row["verdict"] = "holds" if row["settling_time_s"] is not None and not row["diverged"] else "fails"
        rows.append(row)
    return rows


def _tasks(quick: bool, seed: int) -> dict:
    """The simulations of :func:`run_controllers`, ``key -> (robot, integrator, dt, horizon, paper, n_random, seed)``."""
    if quick:
        return {
            "paper_1dof/euler": ("paper_1dof", "euler", 1e-3, 1.0, True, 8, seed),
            "paper_2dof/euler": ("paper_2dof", "euler", 1e-2, 3.0, True, 8, seed),
            "paper_2dof/rk4": ("paper_2dof", "rk4", 1e-2, 3.0, True, 0, seed),
        }
    tasks = {  # longest first (they are spread over the worker processes in this order)
        "paper_2dof/rk4-fine": ("paper_2dof", "rk4", 2.5e-3, 30.0, True, 0, seed),
        "ur5/random": ("ur5", "euler", *REAL_ARMS["ur5"], False, 100, seed),
        "paper_1dof/rk4": ("paper_1dof", "rk4", 1e-3, 10.0, True, 0, seed),
        "double_pendulum/random": ("double_pendulum", "euler", *REAL_ARMS["double_pendulum"], False, 100, seed),
        "paper_1dof/euler": ("paper_1dof", "euler", 1e-3, 10.0, True, 100, seed),
        "paper_2dof/rk4": ("paper_2dof", "rk4", 1e-2, 30.0, True, 0, seed),
        "paper_2dof/euler": ("paper_2dof", "euler", 1e-2, 30.0, True, 100, seed),
        "ur5/paper-dt": ("ur5", "euler", *PAPER_DT_CHECK, False, 100, seed),
        "double_pendulum/paper-dt": ("double_pendulum", "euler", *PAPER_DT_CHECK, False, 100, seed),
    }
    return tasks


def _run_tasks(tasks: dict, workers: int) -> dict:
    """Run the tasks, in ``workers`` forked processes when the platform forks (each task is
    deterministic, so the results do not depend on ``workers``)."""
    import multiprocessing
    if workers <= 1 or "fork" not in multiprocessing.get_all_start_methods():
        return {key: _task(*args) for key, args in tasks.items()}
    from concurrent.futures import ProcessPoolExecutor
    # fork, not spawn: spawn re-imports the caller's __main__, which breaks unguarded scripts
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("fork")) as pool:
        futures = {key: pool.submit(_task, *args) for key, args in tasks.items()}
        return {key: fut.result() for key, fut in futures.items()}


def _fmt_t(x) -> str:
    return "not settled" if x is None else f"{x:.3g} s"


def _claim(claim: str, robot: str, verdict: str, evidence: str, **details) -> dict:
    return {"claim": claim, "robot": robot, "verdict": verdict, "evidence": evidence, "details": details}


def _coupling_claims(robots, seed: int, samples: int) -> list[dict]:
    """Eqs. 49/55: the printed tail (with ``V_i`` for ``N_i^-1 P_i``) against Pinocchio's dH/dtheta."""
    import warnings

    from .metrics import draw_states, natural_floor, relative_errors
    from .reference import PinocchioReference
    claims = []
    for robot in robots:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            chain = load_robot(robot)
        st = draw_states(chain.dof, samples, seed)
        ref = PinocchioReference(chain)
        p = ref.momentum(st["q"], st["v"])
        want = ref.dH_dq(st["q"], p)
        floor = natural_floor("dH_dq", float(np.max(np.abs(ref.mass_matrix(st["q"])))))
        for reading, text in (("separate", "sum_j(-P_j^T[V_i,s_i] - G_j^T s_i)"),
                              ("grouped", "-sum_j(P_j^T[V_i,s_i] - G_j^T s_i)")):
            err, denom = relative_errors(eq49_coupling(chain, st["q"], p, reading=reading), want, floor)
            worst = int(np.argmax(err))
            verdict = "holds" if err[worst] <= 1e-9 else "fails"
            claims.append(_claim(
                f"eqs. 49/55: the tail read as {text} (V_i for the undefined N_i^-1 P_i) equals dH/dtheta_i "
                "of eq. 47, so that the closed loops are eqs. 54 and 57",
                robot, verdict,
                f"max relative error {err[worst]:.2e} against Pinocchio's g - C^T v over {samples} random states "
                f"(denominator {denom:.3g})",
                reading=reading, max_rel_error=float(err[worst]),
                counterexample=None if verdict == "holds" else
                {"q": st["q"][worst].tolist(), "p": p[worst].tolist()}))
    return claims


def _paper_claims(rows: list[dict], robot: str, fig: str) -> list[dict]:
    by = {r["controller"]: r for r in rows if r["robot"] == robot and r["setup"] == "paper"}
    if not by:
        return []
    inf = math.inf
    ts = {k: (inf if r["settling_time_s"] is None else r["settling_time_s"]) for k, r in by.items()}
    thm = max(ts["theorem1"], ts["theorem2"])
    txt = ", ".join(f"{k} {_fmt_t(by[k]['settling_time_s'])}" for k in by)
    claims = []
    conv = all(by[k]["verdict"] == "holds" for k in ("theorem1", "theorem2"))
    claims.append(_claim(
        f"{fig}: Theorems 1 and 2 reach the target (paper set-up)", robot, "holds" if conv else "fails",
        f"settling (2 % band) theorem1 {_fmt_t(by['theorem1']['settling_time_s'])}, theorem2 "
        f"{_fmt_t(by['theorem2']['settling_time_s'])}; steady-state error theorem1 "
        f"{by['theorem1']['steady_state_error_deg']:.3g} deg, theorem2 {by['theorem2']['steady_state_error_deg']:.3g} deg",
        horizon_s=by["theorem1"]["horizon_s"]))
    for base, label in (("pd/pid", "PD and PID as printed in Tables 2/4 (no gravity compensation)"),
                        ("pd_gc", "PD with gravity compensation, same gains (the fair baseline)"),
                        ("pd_gc_matched", "PD with gravity compensation, K_v scaled by M(theta_d) "
                                          "(same linearisation as Theorem 2)")):
        other = min(ts["pd"], ts["pid"]) if base == "pd/pid" else ts[base]
        verdict = "undefined" if thm == inf and other == inf else ("holds" if thm < other else "fails")
        claims.append(_claim(f"{fig}: the proposed controllers are faster than {label}", robot, verdict,
                             f"settling times: {txt}", settling_times_s={k: by[k]["settling_time_s"] for k in by}))
    pd = by["pd"]
    claims.append(_claim(
        f"{fig}: PD as printed (no gravity term) reaches the target", robot,
        "holds" if pd["verdict"] == "holds" else "fails",
        f"steady-state error {pd['steady_state_error_deg']:.4g} deg (largest joint); gravity is not "
        "compensated, so the equilibrium is K_p e = g(theta)", steady_state_error_rad=pd["steady_state_error"]))
    return claims


def _integrator_claims(rows: list[dict], robot: str) -> list[dict]:
    base = {r["controller"]: r for r in rows if r["robot"] == robot and r["setup"] == "paper"}
    claims = []
    for setup in ("rk4", "rk4-fine"):
        alt = {r["controller"]: r for r in rows if r["robot"] == robot and r["setup"] == setup}
        if not alt:
            continue
        same = all(alt[k]["verdict"] == base[k]["verdict"] for k in base)
        diffs = []
        for k in base:
            a, b = base[k]["settling_time_s"], alt[k]["settling_time_s"]
            if a is not None and b is not None:
                diffs.append(abs(a - b))
        order_a = sorted(base, key=lambda k: (base[k]["settling_time_s"] is None, base[k]["settling_time_s"] or 0))
        order_b = sorted(alt, key=lambda k: (alt[k]["settling_time_s"] is None, alt[k]["settling_time_s"] or 0))
        dt = next(iter(alt.values()))["dt"]
        verdict = "holds" if same and order_a[:2] == order_b[:2] else "fails"
        claims.append(_claim(
            f"the paper set-up's results do not depend on Euler: RK4 (zero-order-hold torque) with dt = {dt:g} s",
            robot, verdict,
            f"same converge/not-converge verdict for every controller: {same}; largest settling-time change "
            f"{max(diffs) if diffs else float('nan'):.3g} s; fastest two: Euler {order_a[:2]}, RK4 {order_b[:2]}",
            dt=dt, max_settling_change_s=max(diffs) if diffs else None))
    return claims


def _random_claims(res: dict, robot: str, label: str) -> list[dict]:
    claims = []
    rows = res["random"]
    starts = res["starts"]
    n = len(starts["theta0"])
    for ctrl, claim in (("theorem1", "Theorem 1 (eqs. 49-53): S reaches 0 and theta~ -> 0"),
                        ("theorem2", "Theorem 2 (eqs. 55-57): theta~, p~ -> 0 (global asymptotic stability)")):
        mine = [r for r in rows if r["controller"] == ctrl]
        ok = [r["converged"] and r.get("reached", True) for r in mine]
        worst = max(mine, key=lambda r: (not r["converged"], r["ratio"] if np.isfinite(r["ratio"]) else math.inf))
        i = worst["index"] % n
        ev = (f"{sum(ok)}/{len(ok)} runs end in the 2 % band of their initial max|theta~| "
              f"({label}); worst run (largest final/initial ratio): final max|theta~| {worst['errT']:.3g} rad, "
              f"ratio {worst['ratio']:.3g}; largest final max|theta~| of all runs "
              f"{max(r['errT'] for r in mine):.3g} rad; diverged {sum(r['diverged'] for r in mine)}")
        extra = {}
        if ctrl == "theorem1":
            reached = sum(r["reached"] for r in mine)
            inc = max(r["S_max_increase"] for r in mine)
            ev += (f"; |S| <= 2 K dt at the end in {reached}/{len(mine)}; before that max|S| "
                   f"{'never increases' if inc <= 0 else 'increases'} from one step to the next "
                   f"(largest change {inc:.2g}; eq. 53)")
            extra["S_max_increase"] = inc
        claims.append(_claim(f"{claim}, {n} random starts and targets", robot,
                             "holds" if all(ok) else "fails", ev, fraction_converged=sum(ok) / len(ok),
                             worst_final_error_rad=worst["errT"], worst_ratio=worst["ratio"],
                             counterexample=None if all(ok) else {
                                 "theta0": starts["theta0"][i].tolist(), "p0": starts["p0"][i].tolist(),
                                 "theta_d": starts["theta_d"][i].tolist()},
                             dt=res["dt"], horizon_s=res["horizon"], integrator=res["integrator"], **extra))
    base = [r for r in rows if r["controller"] == "pd_gc"]
    if base:
        t_b = np.array([np.inf if r["settling_time_s"] is None else r["settling_time_s"] for r in base])
        for ctrl in ("theorem1", "theorem2"):
            t_c = np.array([np.inf if r["settling_time_s"] is None else r["settling_time_s"]
                            for r in rows if r["controller"] == ctrl])
            frac = float(np.mean(t_c < t_b))
            claims.append(_claim(
                f"{ctrl} is faster than PD with gravity compensation (same gains), {n} random starts and targets",
                robot, "holds" if frac == 1.0 else "fails",
                f"{ctrl} settles first in {frac:.0%} of the runs; median settling time {ctrl} "
                f"{np.median(t_c):.3g} s vs PD+g {np.median(t_b):.3g} s (2 % band of max|theta~|)",
                fraction_faster=frac, median_s=float(np.median(t_c)), median_pd_gc_s=float(np.median(t_b))))
    return claims


def _paper_dt_claims(res: dict, robot: str) -> list[dict]:
    claims = []
    for ctrl in ("theorem1", "theorem2"):
        mine = [r for r in res["random"] if r["controller"] == ctrl]
        bad = [r for r in mine if r["diverged"] or not r["ratio"] < 1.0]
        claims.append(_claim(
            f"{ctrl} still converges when sampled with the paper's 2-DoF step (Euler, dt = {res['dt']:g} s)",
            robot, "holds" if not bad else "fails",
            f"{len(bad)}/{len(mine)} runs diverge or end farther from the target than they started after "
            f"{res['horizon']:g} s; largest max|theta~| reached {max(r['err_max'] for r in mine):.3g} rad",
            fraction_failed=len(bad) / len(mine)))
    return claims


# --------------------------------------------------------------------------- figures

_STYLE = {"theorem1": ("C0", "-"), "theorem2": ("C1", "-"), "pd": ("C2", "--"), "pid": ("C3", "-."),
          "pd_gc": ("C4", ":"), "pd_gc_matched": ("C5", (0, (5, 1, 1, 1)))}
_LABEL = {"theorem1": "Theorem 1 (eq. 49)", "theorem2": "Theorem 2 (eq. 55)", "pd": "PD (Table 2/4)",
          "pid": "PID (Table 2/4)", "pd_gc": "PD + gravity comp.", "pd_gc_matched": "PD + g, K_v M(θ_d)"}


def _error_figure(path, res, joint: int, title: str, controllers=PAPER_CONTROLLERS) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    P = res["paper"]
    t = P["t"]
    fig, (ax, axl) = plt.subplots(1, 2, figsize=(12, 4.6))
    for name in controllers:
        r = P["controllers"].index(name)
        e = np.degrees(P["theta_d"][r, joint] - P["theta"][:, r, joint])
        color, ls = _STYLE[name]
        ax.plot(t, e, color=color, ls=ls, lw=1.6, label=_LABEL[name])
        axl.semilogy(t, np.maximum(np.abs(e), 1e-12), color=color, ls=ls, lw=1.3, label=_LABEL[name])
    e0 = abs(np.degrees(P["theta_d"][0, joint]))
    axl.axhline(BAND * e0, color="k", lw=0.8, ls=":", label="2 % band")
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(f"θ̃{joint + 1} = θd{joint + 1} − θ{joint + 1} [deg]")
    axl.set_xlabel("t [s]")
    axl.set_ylabel(f"|θ̃{joint + 1}| [deg] (log)")
    axl.set_ylim(1e-6, 10 * e0)
    ax.set_title("error signals (linear)")
    axl.set_title("same, |error| on a log scale")
    ax.legend(loc="best", fontsize=9)
    axl.legend(loc="lower left", fontsize=8)
    for a in (ax, axl):
        a.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=110)
    plt.close(fig)


def _baseline_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = [("paper_1dof/euler", 0), ("paper_2dof/euler", 0), ("paper_2dof/euler", 1)]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.4))
    for ax, (key, j) in zip(axes, panels):
        P = results[key]["paper"]
        for name in ("theorem1", "theorem2", "pid", "pd_gc", "pd_gc_matched"):
            r = P["controllers"].index(name)
            e = np.degrees(np.abs(P["theta_d"][r, j] - P["theta"][:, r, j]))
            color, ls = _STYLE[name]
            ax.semilogy(P["t"], np.maximum(e, 1e-12), color=color, ls=ls, lw=1.4, label=_LABEL[name])
        e0 = abs(np.degrees(P["theta_d"][0, j]))
        ax.axhline(BAND * e0, color="k", lw=0.8, ls=":", label="2 % band")
        ax.set_ylim(1e-6, 10 * e0)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"|θ̃{j + 1}| [deg]")
        ax.set_title(f"{results[key]['robot']}, joint {j + 1}")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Fair baselines: PD with gravity compensation (same gains; and K_v scaled by M(θd)) "
                 "against Theorems 1-2, paper set-up (Euler)", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


def _integrator_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    pairs = [("paper_1dof/euler", "paper_1dof/rk4", 0), ("paper_2dof/euler", "paper_2dof/rk4-fine", 0),
             ("paper_2dof/euler", "paper_2dof/rk4-fine", 1)]
    pairs = [pp for pp in pairs if pp[0] in results and pp[1] in results]
    if not pairs:
        return
    fig, axes = plt.subplots(1, len(pairs), figsize=(5 * len(pairs), 4.4), squeeze=False)
    for ax, (ka, kb, j) in zip(axes[0], pairs):
        A, Bp = results[ka]["paper"], results[kb]["paper"]
        stride = int(round(results[ka]["dt"] / results[kb]["dt"]))
        for name in PAPER_CONTROLLERS:
            r = A["controllers"].index(name)
            ea = A["theta_d"][r, j] - A["theta"][:, r, j]
            eb = Bp["theta_d"][r, j] - Bp["theta"][::stride, r, j]
            m = min(len(ea), len(eb))
            color, ls = _STYLE[name]
            ax.semilogy(A["t"][:m], np.maximum(np.degrees(np.abs(ea[:m] - eb[:m])), 1e-12), color=color,
                        ls=ls, lw=1.2, label=_LABEL[name])
        ax.set_ylim(1e-8, None)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(f"|θ̃{j + 1} Euler − θ̃{j + 1} RK4| [deg]")
        ax.set_title(f"{results[ka]['robot']} joint {j + 1}: Euler dt={results[ka]['dt']:g} "
                     f"vs RK4 dt={results[kb]['dt']:g}", fontsize=10)
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Integrator dependence of the paper set-up (torque held over each step)", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


def _convergence_figure(path, results) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [k for k in ("paper_1dof/euler", "paper_2dof/euler", "double_pendulum/random", "ur5/random")
            if k in results and "random" in results[k]]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 4.2), squeeze=False)
    for ax, key in zip(axes[0], keys):
        rows = results[key]["random"]
        present = [c for c in RANDOM_CONTROLLERS if any(r["controller"] == c for r in rows)]
        for x, ctrl in enumerate(present):
            ratios = np.array([r["ratio"] for r in rows if r["controller"] == ctrl])
            jitter = np.linspace(-0.25, 0.25, ratios.size)
            ax.semilogy(x + jitter, np.maximum(ratios, 1e-16), "o", ms=3, color=_STYLE[ctrl][0], alpha=0.7)
        ax.axhline(BAND, color="k", ls=":", lw=0.9, label="2 % band")
        ax.set_xticks(range(len(present)), [{"theorem1": "Thm 1", "theorem2": "Thm 2", "pd_gc": "PD+g"}[c]
                                             for c in present])
        ax.set_xlim(-0.6, len(present) - 0.4)
        res = results[key]
        ax.set_title(f"{res['robot']} (Euler dt={res['dt']:g}, T={res['horizon']:g} s)", fontsize=9)
        ax.set_ylabel("max|θ̃(T)| / max|θ̃(0)|")
        ax.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle("Random starts and targets (100 per robot): final error relative to the initial error", fontsize=11)
    fig.tight_layout()
    atomic_savefig(fig, path, dpi=100)
    plt.close(fig)


# --------------------------------------------------------------------------- entry point

def run_controllers(out_dir, *, seed: int = 0, quick: bool = False, workers: int | None = None) -> dict:
    """Item 3 of the paper's verdict: the paper's set-up, the integrator check, random starts, baselines.

    Writes ``fig2.png``, ``fig4.png``, ``fig5.png`` (the paper's Figures 2, 4 and 5:
    error signals of the four controllers, Euler, the paper's steps, gains of
    Tables 2 and 4), ``baselines.png``, ``integrators.png`` and
    ``convergence.png`` into ``out_dir``. Returns ``{"controllers": rows,
    "claims": claims, "figures": names, "setup": description}``. ``quick``: short
    horizons, 8 random starts, paper robots only (for tests). ``workers``:
    processes for the independent simulations (default: 2 when not quick).
    """
    import os
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if workers is None:
        workers = 1 if quick else min(2, os.cpu_count() or 1)
    tasks = _tasks(quick, seed)
    results = _run_tasks(tasks, workers)

    rows: list[dict] = []
    for key, setup in (("paper_1dof/euler", "paper"), ("paper_2dof/euler", "paper"), ("paper_1dof/rk4", "rk4"),
                       ("paper_2dof/rk4", "rk4"), ("paper_2dof/rk4-fine", "rk4-fine")):
        if key in results:
            rows += _paper_rows(results[key], setup)

    claims: list[dict] = []
    claims += _paper_claims(rows, "paper_1dof", "Figure 2")
    claims += _paper_claims(rows, "paper_2dof", "Figures 4-5")
    for robot in ("paper_1dof", "paper_2dof"):
        claims += _integrator_claims(rows, robot)
    for key, label in (("paper_1dof/euler", "Euler dt 1 ms, 10 s"), ("paper_2dof/euler", "Euler dt 10 ms, 30 s"),
                       ("double_pendulum/random", "Euler dt 0.1 ms, 1 s"), ("ur5/random", "Euler dt 4 ms, 25 s")):
        robot = key.split("/")[0]
        if key in results:
            claims += _random_claims(results[key], robot, label)
        else:
            for c in ("Theorem 1 (eqs. 49-53): S reaches 0 and theta~ -> 0",
                      "Theorem 2 (eqs. 55-57): theta~, p~ -> 0 (global asymptotic stability)"):
                claims.append(_claim(f"{c}, random starts and targets", robot, "undefined",
                                     "not simulated (quick mode)"))
    for robot in REAL_ARMS:
        key = f"{robot}/paper-dt"
        if key in results:
            claims += _paper_dt_claims(results[key], robot)
    claims += _coupling_claims(("paper_1dof", "paper_2dof") + (() if quick else tuple(REAL_ARMS)),
                               seed, 10 if quick else 100)

    figures = []
    for robot, setup in PAPER_SETUPS.items():
        res = results[f"{robot}/euler"]
        for j, name in enumerate(setup["figures"]):
            target = ", ".join(f"{x:g}°" for x in setup["target_deg"])
            _error_figure(out_dir / name, res, j,
                          f"{name[:-4].replace('fig', 'Figure ')} reproduced: {robot}, joint {j + 1}; Euler dt = "
                          f"{res['dt']:g} s, θ(0) = p(0) = 0, θd = ({target}), gains of Table {2 if robot == 'paper_1dof' else 4}")
            figures.append(name)
    _baseline_figure(out_dir / "baselines.png", results)
    figures.append("baselines.png")
    if any(k in results for k in ("paper_1dof/rk4", "paper_2dof/rk4-fine")):
        _integrator_figure(out_dir / "integrators.png", results)
        figures.append("integrators.png")
    _convergence_figure(out_dir / "convergence.png", results)
    figures.append("convergence.png")

    setup = {
        "state": "phase space (theta, p); theta_dot = dH_dp, p_dot = momentum_rate (the engine)",
        "regulation": "p_d = 0 and p_dot_d = 0 (the robot at rest at the target)",
        "sampling": "torque computed from the state at the start of each step and held over the step "
                    "(zero-order hold); RK4 integrates the plant between samples, so sign(S) never "
                    "changes inside an RK4 step",
        "bracket_term": "N_i^-1 P_i of eqs. 49/55 replaced by the twist V_i (the paper robots' point-mass N_i "
                        "are singular); the tail then equals dH/dtheta (claims 'eqs. 49/55')",
        "horizons_s": {k: v["horizon"] for k, v in PAPER_SETUPS.items()} if not quick else
                      {k: tasks[f"{k}/euler"][3] for k in PAPER_SETUPS},
        "settling_time": f"last time |e_i| leaves the {BAND:.0%} band of |e_i(0)|, max over joints; null = not settled",
        "overshoot": "max over t of -sign(e_i(0)) e_i(t) / |e_i(0)| (fraction), max over joints",
        "steady_state_error": f"mean |e_i| over the last {TAIL:.0%} of the horizon, rad, max over joints",
        "peak_torque": "max |tau_i| over time and joints, N m",
        "peak_error_ratio": "max over t and joints of |e_i(t)| / |e_i(0)| (> 1: the error first grows)",
        "chattering": "Theorem 1: sign changes of S_i per second after its first sign change (reaching), "
                      "max over joints; torque_variation_per_s = total variation of tau_i per second after reaching",
        "row_verdict": "holds = the error settles in the 2 % band within the horizon; fails otherwise",
        "random_starts": "theta0, theta_d ~ U[-pi, pi], p0 = M(theta0) v0 with v0 ~ N(0, 1), from "
                         "default_rng([seed, crc32(robot)]); converged = max|theta~(T)| <= 2 % of max|theta~(0)|",
        "real_arms": {k: {"dt": v[0], "horizon_s": v[1]} for k, v in REAL_ARMS.items()},
        "seconds": {k: round(v["seconds"], 2) for k, v in results.items()},
        "workers": workers,
        "quick": quick,
    }
    return {"controllers": rows, "claims": claims, "figures": figures, "setup": setup}
