"""The controllers part of the paper's verdict: every simulation, claim and figure."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

from ...model.registry import load_robot
from ..outcome import Verdict
from ._setup import BAND, PAPER_SETUPS, REAL_ARMS, TAIL
from .claims import (
    claim_row,
    coupling_claims,
    integrator_claims,
    paper_claims,
    paper_dt_claims,
    random_claims,
)
from .experiments import paper_rows, run_tasks, task_table
from .linearisation import linearisation_claims
from .figures import (
    baseline_figure,
    convergence_figure,
    error_figure,
    integrator_figure,
)


def load_paper_model(robot: str):
    """A paper robot, its loader warnings silenced (they are in the verdict's robot list)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_robot(robot)


def run_controllers(out_dir, *, seed: int = 0, quick: bool = False, workers: int | None = None,
                    progress=None) -> dict:
    """The controllers of the paper's verdict: the paper's set-up, the integrator check, random starts, baselines.

    Writes ``fig2.png``, ``fig4.png``, ``fig5.png`` (the paper's Figures 2, 4 and 5:
    error signals of the four controllers, Euler, the paper's steps, gains of
    Tables 2 and 4), ``baselines.png``, ``integrators.png`` and
    ``convergence.png`` into ``out_dir``. Returns ``{"controllers": rows,
    "claims": claims, "figures": names, "setup": description}``. ``quick``: short
    horizons, 8 random starts, paper robots only (for tests). ``workers``:
    processes for the independent simulations (default: 2 when not quick).
    ``progress(text)`` is told ``"controllers: <task>"`` as each simulation ends.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if workers is None:
        workers = 1 if quick else min(2, os.cpu_count() or 1)
    tasks = task_table(quick, seed)
    results = run_tasks(tasks, workers, None if progress is None else (lambda key: progress(f"controllers: {key}")))
    rows: list[dict] = []
    for key, kind in (("paper_1dof/euler", "paper"), ("paper_2dof/euler", "paper"), ("paper_1dof/rk4", "rk4"),
                       ("paper_2dof/rk4", "rk4"), ("paper_2dof/rk4-fine", "rk4-fine")):
        if key in results:
            rows += paper_rows(results[key], kind)
    return {"controllers": rows, "claims": _claims(rows, results, seed, quick),
            "figures": _figures(out_dir, results), "setup": _setup(tasks, results, workers, quick)}


def _claims(rows: list[dict], results: dict, seed: int, quick: bool) -> list[dict]:
    """The paper's claims checked on the simulations (the theorems on random starts, the integrators, the
    paper's steps on the real arms, the coupling and the linearisation)."""
    claims: list[dict] = []
    claims += paper_claims(rows, "paper_1dof", "Figure 2")
    claims += paper_claims(rows, "paper_2dof", "Figures 4-5")
    for robot in ("paper_1dof", "paper_2dof"):
        claims += integrator_claims(rows, robot)
    for key, label in (("paper_1dof/euler", "Euler dt 1 ms, 10 s"), ("paper_2dof/euler", "Euler dt 10 ms, 30 s"),
                       ("double_pendulum/random", "Euler dt 0.1 ms, 1 s"), ("ur5/random", "Euler dt 4 ms, 25 s")):
        robot = key.split("/")[0]
        if key in results:
            claims += random_claims(results[key], robot, label)
        else:
            for c in ("Theorem 1 (eqs. 49-53): S reaches 0 and theta~ -> 0",
                      "Theorem 2 (eqs. 55-57): theta~, p~ -> 0 (global asymptotic stability)"):
                claims.append(claim_row(f"{c}, random starts and targets", robot, Verdict.UNDEFINED,
                                     "not simulated (quick mode)"))
    for robot in REAL_ARMS:
        key = f"{robot}/paper-dt"
        if key in results:
            claims += paper_dt_claims(results[key], robot)
    claims += coupling_claims(("paper_1dof", "paper_2dof") + (() if quick else tuple(REAL_ARMS)),
                               seed, 10 if quick else 100)
    claims += linearisation_claims(rows, tuple(PAPER_SETUPS), load_paper_model)
    return claims


def _figures(out_dir: Path, results: dict) -> list[str]:
    """The paper's Figures 2, 4 and 5 and the baselines', integrators' and convergence figures, written."""
    figures = []
    for robot, paper_setup in PAPER_SETUPS.items():
        res = results[f"{robot}/euler"]
        for j, name in enumerate(paper_setup["figures"]):
            target = ", ".join(f"{x:g}°" for x in paper_setup["target_deg"])
            error_figure(out_dir / name, res, j,
                          f"{name[:-4].replace('fig', 'Figure ')} reproduced: {robot}, joint {j + 1}; Euler dt = "
                          f"{res['dt']:g} s, θ(0) = p(0) = 0, θd = ({target}), gains of Table {2 if robot == 'paper_1dof' else 4}")
            figures.append(name)
    baseline_figure(out_dir / "baselines.png", results)
    figures.append("baselines.png")
    if any(k in results for k in ("paper_1dof/rk4", "paper_2dof/rk4-fine")):
        integrator_figure(out_dir / "integrators.png", results)
        figures.append("integrators.png")
    convergence_figure(out_dir / "convergence.png", results)
    figures.append("convergence.png")
    return figures


def _setup(tasks: dict, results: dict, workers: int, quick: bool) -> dict:
    """What the controllers part simulated and how each column of its table is measured."""
    return {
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
