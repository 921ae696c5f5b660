"""Step-response metrics: settling time, overshoot, steady-state error, chattering."""

from __future__ import annotations

import numpy as np

from ._setup import BAND, TAIL

# --------------------------------------------------------------------------- metrics

def settling_time(t, e, band: float = BAND):
    """Per joint, the time after which ``|e_i| <= band |e_i(0)|`` for good; ``None`` if never.

    ``t (K,)``, ``e (K, dof)`` -> list of ``dof`` floats or ``None`` (not settled at the horizon).
    """
    e = np.asarray(e, dtype=float)
    out: list[float | None] = []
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
    reach: list[float | None] = []
    rate: list[float | None] = []
    tv: list[float | None] = []
    for i in range(S.shape[1]):
        s = np.sign(S[:, i])
        changed = np.flatnonzero((s != s[0]) | (s == 0))
        if changed.size == 0 or changed[0] >= len(t) - 1:
            reach.append(None)
            rate.append(None)
            tv.append(None)
            continue
        k0 = changed[0]
        span = t[-1] - t[k0]
        flips = np.count_nonzero(s[k0 + 1:] != s[k0:-1])
        reach.append(float(t[k0]))
        rate.append(float(flips / span))
        tv.append(float(np.sum(np.abs(np.diff(tau[k0:, i]))) / span))
    return reach, rate, tv


def max_or_none(xs):
    return None if any(x is None for x in xs) else float(max(xs))


def settle_norm(t, err_inf, band: float = BAND):
    """Settling time of ``max_i |theta~_i|`` (``(K, B)``) per run: ``(B,)`` floats, ``nan`` if never."""
    inside = err_inf <= band * err_inf[:1]
    # last sample outside the band, per run
    outside_any = ~inside
    last = np.where(outside_any.any(axis=0),
                    err_inf.shape[0] - 1 - np.argmax(outside_any[::-1], axis=0), -1)
    ts = np.where(last < 0, 0.0, t[np.minimum(last + 1, len(t) - 1)])
    return np.where(last == err_inf.shape[0] - 1, np.nan, ts)
