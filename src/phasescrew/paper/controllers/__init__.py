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

from ._setup import CONTROLLERS, PAPER_CONTROLLERS, PAPER_GAINS, PAPER_SETUPS  # noqa: F401
from .experiments import run_tasks  # noqa: F401 - the tests drive the task runner directly
from .laws import control_torque, eq49_coupling, sliding_surface
from .metrics import chattering, overshoot, settling_time, steady_state_error
from .run import run_controllers
from .simulate import simulate

__all__ = [
    "PAPER_GAINS", "CONTROLLERS", "PAPER_SETUPS", "sliding_surface", "eq49_coupling", "control_torque",
    "simulate", "settling_time", "overshoot", "steady_state_error", "chattering", "run_controllers",
]
