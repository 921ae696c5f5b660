"""The claims of Sections 4-5 checked against the simulations."""

from __future__ import annotations

import math
import warnings

import numpy as np

from ...model.registry import load_robot
from ...reference.metrics import draw_states, natural_floor, relative_errors
from ...reference.pinocchio import PinocchioReference
from ..outcome import Verdict
from .laws import eq49_coupling


def _fmt_t(x) -> str:
    return "not settled" if x is None else f"{x:.3g} s"


def claim_row(claim: str, robot: str, verdict: str, evidence: str, **details) -> dict:
    return {"claim": claim, "robot": robot, "verdict": verdict, "evidence": evidence, "details": details}


def coupling_claims(robots, seed: int, samples: int) -> list[dict]:
    """Eqs. 49/55: the printed tail (with ``V_i`` for ``N_i^-1 P_i``) against Pinocchio's dH/dtheta."""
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
            verdict = Verdict.HOLDS if err[worst] <= 1e-9 else Verdict.FAILS
            claims.append(claim_row(
                f"eqs. 49/55: the tail read as {text} (V_i for the undefined N_i^-1 P_i) equals dH/dtheta_i "
                "of eq. 47, so that the closed loops are eqs. 54 and 57",
                robot, verdict,
                f"max relative error {err[worst]:.2e} against Pinocchio's g - C^T v over {samples} random states "
                f"(denominator {denom:.3g})",
                reading=reading, max_rel_error=float(err[worst]),
                counterexample=None if verdict == Verdict.HOLDS else
                {"q": st["q"][worst].tolist(), "p": p[worst].tolist()}))
    return claims


def paper_claims(rows: list[dict], robot: str, fig: str) -> list[dict]:
    by = {r["controller"]: r for r in rows if r["robot"] == robot and r["setup"] == "paper"}
    if not by:
        return []
    inf = math.inf
    ts = {k: (inf if r["settling_time_s"] is None else r["settling_time_s"]) for k, r in by.items()}
    thm = max(ts["theorem1"], ts["theorem2"])
    txt = ", ".join(f"{k} {_fmt_t(by[k]['settling_time_s'])}" for k in by)
    claims = []
    conv = all(by[k]["verdict"] == Verdict.HOLDS for k in ("theorem1", "theorem2"))
    claims.append(claim_row(
        f"{fig}: Theorems 1 and 2 reach the target (paper set-up)", robot, Verdict.HOLDS if conv else Verdict.FAILS,
        f"settling (2 % band) theorem1 {_fmt_t(by['theorem1']['settling_time_s'])}, theorem2 "
        f"{_fmt_t(by['theorem2']['settling_time_s'])}; steady-state error theorem1 "
        f"{by['theorem1']['steady_state_error_deg']:.3g} deg, theorem2 {by['theorem2']['steady_state_error_deg']:.3g} deg",
        horizon_s=by["theorem1"]["horizon_s"]))
    for base, label in (("pd/pid", "PD and PID as printed in Tables 2/4 (no gravity compensation)"),
                        ("pd_gc", "PD with gravity compensation, same gains (the fair baseline)"),
                        ("pd_gc_matched", "PD with gravity compensation, K_v scaled by M(theta_d) "
                                          "(same linearisation as Theorem 2)")):
        other = min(ts["pd"], ts["pid"]) if base == "pd/pid" else ts[base]
        verdict = Verdict.UNDEFINED if thm == inf and other == inf else (Verdict.HOLDS if thm < other else Verdict.FAILS)
        claims.append(claim_row(f"{fig}: the proposed controllers are faster than {label}", robot, verdict,
                             f"settling times: {txt}", settling_times_s={k: by[k]["settling_time_s"] for k in by}))
    pd = by["pd"]
    claims.append(claim_row(
        f"{fig}: PD as printed (no gravity term) reaches the target", robot,
        Verdict.HOLDS if pd["verdict"] == Verdict.HOLDS else Verdict.FAILS,
        f"steady-state error {pd['steady_state_error_deg']:.4g} deg (largest joint); gravity is not "
        "compensated, so the equilibrium is K_p e = g(theta)", steady_state_error_rad=pd["steady_state_error"]))
    return claims


def integrator_claims(rows: list[dict], robot: str) -> list[dict]:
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
        verdict = Verdict.HOLDS if same and order_a[:2] == order_b[:2] else Verdict.FAILS
        claims.append(claim_row(
            f"the paper set-up's results do not depend on Euler: RK4 (zero-order-hold torque) with dt = {dt:g} s",
            robot, verdict,
            f"same converge/not-converge verdict for every controller: {same}; largest settling-time change "
            f"{max(diffs) if diffs else float('nan'):.3g} s; fastest two: Euler {order_a[:2]}, RK4 {order_b[:2]}",
            dt=dt, max_settling_change_s=max(diffs) if diffs else None))
    return claims


def random_claims(res: dict, robot: str, label: str) -> list[dict]:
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
        claims.append(claim_row(f"{claim}, {n} random starts and targets", robot,
                             Verdict.HOLDS if all(ok) else Verdict.FAILS, ev, fraction_converged=sum(ok) / len(ok),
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
            claims.append(claim_row(
                f"{ctrl} is faster than PD with gravity compensation (same gains), {n} random starts and targets",
                robot, Verdict.HOLDS if frac == 1.0 else Verdict.FAILS,
                f"{ctrl} settles first in {frac:.0%} of the runs; median settling time {ctrl} "
                f"{np.median(t_c):.3g} s vs PD+g {np.median(t_b):.3g} s (2 % band of max|theta~|)",
                fraction_faster=frac, median_s=float(np.median(t_c)), median_pd_gc_s=float(np.median(t_b))))
    return claims


def paper_dt_claims(res: dict, robot: str) -> list[dict]:
    claims = []
    for ctrl in ("theorem1", "theorem2"):
        mine = [r for r in res["random"] if r["controller"] == ctrl]
        bad = [r for r in mine if r["diverged"] or not r["ratio"] < 1.0]
        claims.append(claim_row(
            f"{ctrl} still converges when sampled with the paper's 2-DoF step (Euler, dt = {res['dt']:g} s)",
            robot, Verdict.HOLDS if not bad else Verdict.FAILS,
            f"{len(bad)}/{len(mine)} runs diverge or end farther from the target than they started after "
            f"{res['horizon']:g} s; largest max|theta~| reached {max(r['err_max'] for r in mine):.3g} rad",
            fraction_failed=len(bad) / len(mine)))
    return claims
