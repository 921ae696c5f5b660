"""The simulations of the verdict: the paper's set-up, integrators, random starts, the real arms."""

from __future__ import annotations

import time
import warnings
import zlib

import numpy as np

from ... import engine as dyn
from ...model.record import Chain
from ...model.registry import load_robot
from ..outcome import Verdict
from ._setup import (
    BAND,
    CONTROLLERS,
    PAPER_DT_CHECK,
    PAPER_GAINS,
    PAPER_SETUPS,
    RANDOM_CONTROLLERS,
    REAL_ARMS,
)
from .metrics import (
    max_or_none,
    settle_norm,
    chattering,
    overshoot,
    settling_time,
    steady_state_error,
)
from .simulate import simulate


def _rng(seed: int, robot: str):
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
    ts = settle_norm(t, err)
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
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = load_robot(robot)
    names: list[str] = []
    th0: list[np.ndarray] = []
    p0: list[np.ndarray] = []
    thd: list[np.ndarray] = []
    rec: list[bool] = []

    def run(name: str, theta0, p_0, theta_d, record: bool) -> None:
        names.append(name)
        th0.append(theta0)
        p0.append(p_0)
        thd.append(theta_d)
        rec.append(record)
    n = chain.dof
    if paper:
        target = np.radians(PAPER_SETUPS[robot]["target_deg"])
        for name in CONTROLLERS:
            run(name, np.zeros(n), np.zeros(n), target, True)
    starts = None
    if n_random:
        a, b, c = _random_starts(chain, n_random, seed)
        starts = {"theta0": a, "p0": b, "theta_d": c}
        ctrls = RANDOM_CONTROLLERS if robot in PAPER_SETUPS else RANDOM_CONTROLLERS[:2]
        for name in ctrls:
            for r in range(n_random):
                run(name, a[r], b[r], c[r], False)
    t0 = time.perf_counter()
    out = simulate(chain, np.array(names), np.array(th0), np.array(p0), np.array(thd), dt=dt, horizon=horizon,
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


def paper_rows(res: dict, setup: str) -> list[dict]:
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
            "settling_time_s": max_or_none(ts), "settling_time_per_joint_s": ts,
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
            row["reaching_time_s"] = max_or_none(reach)
            row["chattering"] = max_or_none(rate)
            row["torque_variation_per_s"] = max_or_none(tv)
        row["verdict"] = Verdict.HOLDS if row["settling_time_s"] is not None and not row["diverged"] else Verdict.FAILS
        rows.append(row)
    return rows


def task_table(quick: bool, seed: int) -> dict:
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


def run_tasks(tasks: dict, workers: int, on_done=None) -> dict:
    """Run the tasks, in ``workers`` forked processes when the platform forks (each task is
    deterministic, so the results do not depend on ``workers``).

    The processes are :mod:`phasescrew._proc` children: at most ``workers``
    run at once and none is queued ahead, so Ctrl-C (or SIGTERM) ends the run
    within moments (the running ones are killed), and they die with this
    process whatever ends it. ``on_done(key)`` is called as each task ends.
    """
    from ..._proc.child import can_fork
    from ..._proc.jobs import run_jobs
    from ...engine import prepare_to_fork
    keys = list(tasks)
    results: dict = {}

    def done(i, result):
        results[keys[i]] = result
        if on_done is not None:
            on_done(keys[i])
    if workers > 1 and can_fork() and len(keys) > 1:
        prepare_to_fork()                  # the kernels, loaded once here for every child
    # fork, not spawn: spawn re-imports the caller's __main__, which breaks unguarded scripts
    run_jobs(_task, [tasks[k] for k in keys], done, jobs=workers if can_fork() else 1,
             describe=lambda i: f"controller simulation {keys[i]!r}")
    return {k: results[k] for k in keys}
