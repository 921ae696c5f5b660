"""The set-up of Section 5: the gains of Tables 2 and 4, the controllers, the robots' steps and targets."""

from __future__ import annotations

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
PAPER_SETUPS: dict[str, dict] = {
    "paper_1dof": {"dt": 1e-3, "horizon": 10.0, "target_deg": (45.0,), "figures": ("fig2.png",)},
    "paper_2dof": {"dt": 1e-2, "horizon": 30.0, "target_deg": (175.0, 45.0), "figures": ("fig4.png", "fig5.png")},
}

BAND = 0.02            # settling band: 2 % of each joint's initial error
TAIL = 0.10            # steady-state error: mean |e| over the last 10 % of the horizon
_NEEDS_G = ("pd_gc", "pd_gc_matched")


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
