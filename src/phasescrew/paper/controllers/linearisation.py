"""The closed loops linearised at their targets (issue 19): eigenvalues, local exponential stability, settling.

State ``x = (theta, p)`` (PID: ``(theta, p, I)``, ``I_dot = e = theta_d - theta``). The plant's Jacobian is
the engine's :func:`~phasescrew.engine.phase_flow_jacobian` ``[[dv/dtheta, M^-1], [dpdot/dtheta,
dpdot/dp]]`` (eqs. 46, 48 linearised) at the equilibrium ``(theta*, 0)``, and each law adds
``[0; 1] dtau/dx`` (``dH/dtheta = -momentum_rate(theta, p, 0)``, so its derivatives are
``-dpdot/dtheta``, ``-dpdot/dp``):

* ``theorem1`` (eq. 49): ``dtau/dtheta = -K_S - dv/dtheta - dpdot/dtheta``, ``dtau/dp = -K_S - M^-1 -
  dpdot/dp``; ``K sign(S)`` is not differentiable at ``S = 0`` and is left out: the linearisation is that of
  the loop on its sliding surface's continuous part (``S_dot = -K_S S`` plus the reaching term);
* ``theorem2`` (eq. 55): ``dtau/dtheta = -K_p - dpdot/dtheta``, ``dtau/dp = -K_v - dpdot/dp``;
* ``pd``: ``-K_p - K_v dv/dtheta``, ``-K_v M^-1``, at its equilibrium ``K_p (theta_d - theta*) = g(theta*)``
  (no gravity compensation: not the target);
* ``pid``: as ``pd`` plus ``dtau/dI = K_I``, at the target with ``I* = g(theta_d) / K_I``;
* ``pd_gc``: ``pd`` plus ``dg/dtheta``; ``pd_gc_matched``: ``-K_v M(theta_d)`` in place of ``-K_v``.

The equilibrium is locally exponentially stable iff every eigenvalue has a negative real part; the
slowest rate ``sigma = -max Re(lambda)`` predicts the time the slowest mode takes to enter the settling
band, ``ln(1 / BAND) / sigma`` (:data:`~._setup.BAND` of the initial error), which
:func:`linearisation_claims` sets against the settling times the simulations measure.
"""

from __future__ import annotations

import math

import numpy as np

from ... import engine as dyn
from ...errors import InvalidInputError
from ...model.record import Chain
from ..outcome import Verdict
from ._setup import BAND, PAPER_GAINS, PAPER_SETUPS

__all__ = ["equilibrium", "closed_loop_jacobian", "linearisation_claims", "PREDICTION_FACTOR"]

#: The settling-time prediction holds when the measured time is within this factor of it (either way).
PREDICTION_FACTOR = 2.0
LINEARISED = ("theorem1", "theorem2", "pd", "pid", "pd_gc", "pd_gc_matched")


def _gain(gains: dict, key: str, n: int) -> np.ndarray:
    """A gain as an ``(n, n)`` diagonal (a scalar or one value per joint)."""
    return np.diag(np.broadcast_to(np.asarray(gains[key], dtype=float), (n,)))


def equilibrium(chain: Chain, controller: str, theta_d, gains: dict | None = None) -> np.ndarray:
    """``theta*`` of the closed loop at rest: the target, except PD's ``K_p (theta_d - theta) = g(theta)``."""
    theta_d = np.asarray(theta_d, dtype=float)
    if controller != "pd":
        return theta_d
    Kp = _gain((gains or PAPER_GAINS)["pd"], "K_p", chain.nv)
    theta = theta_d.copy()
    for _ in range(50):                      # Newton on K_p (theta_d - theta) - g(theta) = 0
        r = Kp @ (theta_d - theta) - dyn.gravity_torque(chain, theta)
        step = np.linalg.solve(-Kp - dyn.gravity_torque_derivative(chain, theta), r)
        theta = theta - step
        if np.max(np.abs(step)) < 1e-14:
            break
    return theta


def closed_loop_jacobian(chain: Chain, controller: str, theta_d, gains: dict | None = None) -> np.ndarray:
    """The Jacobian of the closed loop at its equilibrium, ``(2 nv, 2 nv)`` (PID ``(3 nv, 3 nv)``)."""
    if controller not in LINEARISED:
        raise InvalidInputError(f"unknown controller {controller!r}; choose from {', '.join(LINEARISED)}")
    n = chain.nv
    g_all = gains or PAPER_GAINS
    gains = g_all[controller]
    theta = equilibrium(chain, controller, theta_d, g_all)
    p = np.zeros(n)
    A = dyn.phase_flow_jacobian(chain, theta, p, np.zeros(n))
    dv_dq, Minv, dq, dp = A[:n, :n], A[:n, n:], A[n:, :n], A[n:, n:]
    eye = np.eye(n)
    if controller == "theorem1":
        KS = _gain(gains, "K_S", n)
        t_q, t_p = -KS - dv_dq - dq, -KS - Minv - dp
    elif controller == "theorem2":
        t_q, t_p = -_gain(gains, "K_p", n) - dq, -_gain(gains, "K_v", n) - dp
    else:
        Kp, Kv = _gain(gains, "K_p", n), _gain(gains, "K_v", n)
        if controller == "pd_gc_matched":
            Kv = Kv @ dyn.mass_matrix(chain, np.asarray(theta_d, dtype=float))
        t_q, t_p = -Kp - Kv @ dv_dq, -Kv @ Minv
        if controller in ("pd_gc", "pd_gc_matched"):
            t_q = t_q + dyn.gravity_torque_derivative(chain, theta)
    closed = A.copy()
    closed[n:, :n] += t_q
    closed[n:, n:] += t_p
    if controller != "pid":
        return closed
    out = np.zeros((3 * n, 3 * n))
    out[:2 * n, :2 * n] = closed
    out[n:2 * n, 2 * n:] = _gain(gains, "K_I", n)
    out[2 * n:, :n] = -eye
    return out


def _settling(rows, robot: str, controller: str):
    for r in rows:
        if r["robot"] == robot and r["controller"] == controller and r["setup"] == "paper":
            return r["settling_time_s"]
    return None


def linearisation_claims(rows, robots, load) -> list[dict]:
    """Per paper robot and controller: stability of the linearisation, and its settling-time prediction."""
    claims = []
    for robot in robots:
        chain = load(robot)
        theta_d = np.radians(PAPER_SETUPS[robot]["target_deg"])
        for controller in LINEARISED:
            A = closed_loop_jacobian(chain, controller, theta_d)
            lam = np.linalg.eigvals(A)
            sigma = -float(np.max(lam.real))
            stable = sigma > 0
            eig = [[float(x.real), float(x.imag)] for x in sorted(lam, key=lambda z: (z.real, z.imag))]
            where = ("its equilibrium theta* (K_p (theta_d - theta*) = g(theta*), not the target)" if controller == "pd"
                     else "the target")
            claims.append({
                "claim": f"{controller}: the closed loop linearised at {where} is locally exponentially stable "
                         "(every eigenvalue of its Jacobian has a negative real part)",
                "robot": robot, "verdict": Verdict.HOLDS if stable else Verdict.FAILS,
                "evidence": f"slowest eigenvalue real part {-sigma:.4g} 1/s over {len(lam)} eigenvalues"
                            + ("; the sign(S) term of eq. 49 is not differentiable at S = 0 and is left out"
                               if controller == "theorem1" else ""),
                "details": {"controller": controller, "eigenvalues": eig, "slowest_rate_per_s": sigma,
                            "equilibrium_deg": np.degrees(equilibrium(chain, controller, theta_d)).tolist()},
            })
            measured = _settling(rows, robot, controller)
            predicted = math.log(1.0 / BAND) / sigma if stable else None
            if predicted is None or measured is None:
                verdict, ratio = Verdict.UNDEFINED, None
                evidence = ("the linearisation is not stable" if predicted is None else
                            "the simulation does not settle into the band around the target")
            else:
                ratio = measured / predicted
                verdict = Verdict.HOLDS if 1 / PREDICTION_FACTOR <= ratio <= PREDICTION_FACTOR else Verdict.FAILS
                evidence = (f"predicted ln(1/{BAND:g}) / sigma = {predicted:.4g} s, measured {measured:.4g} s "
                            f"(Euler, the paper's set-up): ratio {ratio:.3g}")
            claims.append({
                "claim": f"{controller}: the slowest eigenvalue of the linearised closed loop predicts the settling "
                         f"time of the simulation within a factor {PREDICTION_FACTOR:g}",
                "robot": robot, "verdict": verdict, "evidence": evidence,
                "details": {"controller": controller, "predicted_s": predicted, "measured_s": measured,
                            "ratio": ratio},
            })
    return claims
