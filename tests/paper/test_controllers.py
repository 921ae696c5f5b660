"""Controllers of Theorems 1-2 and Tables 2/4 (phasescrew.paper.controllers).

Tolerances: "relative" means relative to the largest magnitude of the
reference quantity over the states drawn (metrics.relative_errors); every
analytic expectation below is derived in its test's docstring, not copied
from an output.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import phasescrew as ps
from phasescrew.paper import controllers as ctl
from phasescrew.reference.metrics import natural_floor, relative_errors
from phasescrew.testing.strategies import chains

P1 = ps.load_robot("paper_1dof")
P2 = ps.load_robot("paper_2dof")
M_1DOF, L_1DOF, G = 0.25, 0.5, 9.81          # Table 1


def _random_state(chain, seed, samples=64):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-np.pi, np.pi, (samples, chain.dof))
    p = ps.momentum(chain, q, rng.standard_normal((samples, chain.dof)))
    q_d = rng.uniform(-np.pi, np.pi, (samples, chain.dof))
    return q, p, q_d


# ------------------------------------------------------------------ the printed tail of eqs. 49 / 55

@settings(deadline=None, max_examples=25)
@given(chains(max_joints=5), st.integers(0, 2**31 - 1))
def test_eq49_tail_with_twists_equals_dH_dq(chain, seed):
    """sum_j (-P_j^T [V_i, s_i] - G_j^T s_i) built from screws/co-screws is dH/dtheta (eq. 47).

    [V, s] = -[s, V], so the sum is sum_j P_j^T [s_i, V_i] - G_j^T s_i, eq. 47
    term by term; the only difference from the engine's dH_dq is summation
    order, so the agreement must be at rounding level (1e-12 relative).
    """
    q, p, _ = _random_state(chain, seed, 16)
    want = ps.dH_dq(chain, q, p)
    got = ctl.eq49_coupling(chain, q, p)
    floor = natural_floor("dH_dq", float(np.max(np.abs(ps.mass_matrix(chain, q)))))
    err, _ = relative_errors(got, want, floor)
    assert err.max() <= 1e-12


def test_eq49_grouped_reading_differs_by_twice_gravity():
    """-sum_j (P_j^T[V_i,s_i] - G_j^T s_i) = dH/dtheta - 2 g: the other reading of the print."""
    for chain in (P1, P2):
        q, p, _ = _random_state(chain, 1)
        got = ctl.eq49_coupling(chain, q, p, reading="grouped")
        want = ps.dH_dq(chain, q, p) - 2 * ps.gravity_torque(chain, q)
        err, _ = relative_errors(got, want, float(np.max(np.abs(ps.mass_matrix(chain, q)))))
        assert err.max() <= 1e-12


def test_eq49_tail_on_real_arm_against_pinocchio():
    """The same identity against Pinocchio's g - C^T v on ur5 (independent reference, 1e-9 relative)."""
    from phasescrew.reference import PinocchioReference
    chain = ps.load_robot("ur5")
    q, p, _ = _random_state(chain, 2, 20)
    ref = PinocchioReference(chain)
    want = ref.dH_dq(q, p)
    err, _ = relative_errors(ctl.eq49_coupling(chain, q, p), want,
                             natural_floor("dH_dq", float(np.max(np.abs(ref.mass_matrix(q))))))
    assert err.max() <= 1e-9


# ------------------------------------------------------------------ closed loops (eqs. 54, 57, 62)

@pytest.mark.parametrize("robot", ["paper_1dof", "paper_2dof", "ur5"])
def test_theorem1_closed_loop(robot):
    """Eq. 49 into eq. 48: p_dot = K sign(S) + K_S S - dH/dp, with S = p~ + theta~ (p_d = 0)."""
    chain = ps.load_robot(robot)
    q, p, q_d = _random_state(chain, 3)
    g = ctl.PAPER_GAINS["theorem1"]
    tau = ctl.control_torque(chain, "theorem1", q, p, q_d)
    pdot = ps.momentum_rate(chain, q, p, tau)
    S = (0 - p) + (q_d - q)
    want = g["K"] * np.sign(S) + g["K_S"] * S - ps.dH_dp(chain, q, p)
    err, _ = relative_errors(pdot, want)
    assert err.max() <= 1e-12
    # and so dS/dt = -K sign(S) - K_S S (eq. 53's V_dot = -K|S| - K_S S^2 <= 0)
    Sdot = -pdot - ps.dH_dp(chain, q, p)
    err, _ = relative_errors(Sdot, -g["K"] * np.sign(S) - g["K_S"] * S)
    assert err.max() <= 1e-12


@pytest.mark.parametrize("robot", ["paper_1dof", "paper_2dof", "ur5"])
def test_theorem2_closed_loop_eq57(robot):
    """Eq. 55 into eq. 48 gives eq. 57, d/dt p~ = -K_p theta~ - K_v p~, also with a nonzero p_d, p_dot_d."""
    chain = ps.load_robot(robot)
    q, p, q_d = _random_state(chain, 4)
    rng = np.random.default_rng(5)
    p_d = rng.standard_normal(p.shape)
    pdot_d = rng.standard_normal(p.shape)
    g = ctl.PAPER_GAINS["theorem2"]
    tau = ctl.control_torque(chain, "theorem2", q, p, q_d, p_d=p_d, pdot_d=pdot_d)
    ptil_dot = pdot_d - ps.momentum_rate(chain, q, p, tau)
    want = -g["K_p"] * (q_d - q) - g["K_v"] * (p_d - p)
    err, _ = relative_errors(ptil_dot, want)
    assert err.max() <= 1e-12


def test_simulated_euler_step_is_momentum_rate():
    """One Euler step of simulate() equals theta + dt dH/dp, p + dt momentum_rate(tau) (bit for bit)."""
    q, p, q_d = _random_state(P2, 6, 6)
    names = list(ctl.CONTROLLERS)
    out = ctl.simulate(P2, names, q, p, q_d, dt=0.01, horizon=0.01)
    tau = out["tau"][0]
    assert np.array_equal(out["theta"][1], q + 0.01 * ps.dH_dp(P2, q, p))
    assert np.array_equal(out["p"][1], p + 0.01 * ps.momentum_rate(P2, q, p, tau))
    for r, name in enumerate(names):
        if name != "pid":   # the PID integral starts at 0, control_torque's default
            assert np.allclose(tau[r], ctl.control_torque(P2, name, q[r], p[r], q_d[r]), rtol=0, atol=1e-12)


# ------------------------------------------------------------------ simulations against analytic results

def test_theorem2_paper_1dof_converges_to_45_degrees():
    """Paper set-up (Euler, 1 ms, theta(0) = p(0) = 0, 45 deg). With M = m l^2 = 1/16 constant,
    eq. 57 and theta~' = p~/M give e'' + K_v e' + (K_p/M) e = 0: w_n = 20 rad/s, zeta = 0.625, so
    |e(t)| <= e0/sqrt(1-zeta^2) exp(-12.5 t) ~ 1e-11 rad at t = 2 s. Euler's per-step factor
    |1 + dt s| = 0.9876 (s = -12.5 +- 15.6i) gives ~1e-11 too; 1e-8 rad leaves room for rounding
    of the compensation (~1e-16 relative per step)."""
    target = math.radians(45.0)
    out = ctl.simulate(P1, ["theorem2"], np.zeros((1, 1)), np.zeros((1, 1)), np.full((1, 1), target),
                       dt=1e-3, horizon=2.0)
    assert abs(out["theta"][-1, 0, 0] - target) <= 1e-8
    assert abs(out["p"][-1, 0, 0]) <= 1e-8


def test_pd_without_gravity_compensation_steady_state_error():
    """Table 2's PD (no gravity term) on the 1-DoF arm: at rest p = 0, theta_dot = 0, and eq. 61
    p_dot = tau - m g l cos(theta) = 0 gives K_p e = m g l cos(theta_d - e). Its root e* is found
    here by bisection; the first-order value a cos(45 deg), a = m g l / K_p, is within a^2 of e*
    (|cos(theta_d - e) - cos(theta_d)| <= |e| <= a). Euler's fixed point is exactly the continuous
    equilibrium for any dt, so dt = 4 ms is used (fast pole -K_v/(m l^2) = -400/s: |1 - 400 dt| = 0.6);
    the slow pole ~ -(K_p - m g l sin(theta*))/K_v ~ -0.98/s leaves < 0.8 exp(-14.7) ~ 3e-7 rad after 15 s,
    so 1e-5 rad (3e-4 of e*) is the tolerance."""
    K_p = ctl.PAPER_GAINS["pd"]["K_p"]
    theta_d = math.radians(45.0)
    a = M_1DOF * G * L_1DOF / K_p
    lo, hi = 0.0, 2 * a
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if K_p * mid - M_1DOF * G * L_1DOF * math.cos(theta_d - mid) < 0:
            lo = mid
        else:
            hi = mid
    e_star = 0.5 * (lo + hi)
    assert abs(e_star - a * math.cos(theta_d)) <= a * a
    out = ctl.simulate(P1, ["pd"], np.zeros((1, 1)), np.zeros((1, 1)), np.full((1, 1), theta_d),
                       dt=4e-3, horizon=15.0)
    e_final = theta_d - out["theta"][-1, 0, 0]
    assert abs(e_final - e_star) <= 1e-5
    assert abs(e_final - a * math.cos(theta_d)) <= a * a


def test_pd_gravity_compensated_matched_equals_theorem2_on_1dof():
    """With constant M = m l^2, PD + g with K_v M(theta_d) has exactly Theorem 2's closed loop
    (both give M e'' = -K_p e - K_v M e'), so the Euler trajectories agree to rounding."""
    target = np.full((2, 1), math.radians(45.0))
    out = ctl.simulate(P1, ["theorem2", "pd_gc_matched"], np.zeros((2, 1)), np.zeros((2, 1)), target,
                       dt=1e-3, horizon=1.0)
    assert np.max(np.abs(out["theta"][:, 0] - out["theta"][:, 1])) <= 1e-12


# ------------------------------------------------------------------ metrics

def test_settling_overshoot_steady_state_on_known_signals():
    """An exponential exp(-t) settles in the 2 % band at t = ln 50; a signal crossing zero overshoots."""
    t = np.linspace(0, 10, 100001)
    e = np.exp(-t)[:, None]
    (ts,) = ctl.settling_time(t, e)
    assert abs(ts - math.log(50)) <= 1e-4
    assert ctl.overshoot(e) == [0.0]
    e2 = (np.exp(-t) * np.cos(3 * t))[:, None]
    assert ctl.overshoot(e2)[0] > 0.3
    assert ctl.settling_time(t, np.ones((t.size, 1)))[0] is None
    assert abs(ctl.steady_state_error(np.full((100, 1), -2.0))[0] - 2.0) == 0.0


def test_chattering_counts_sign_changes():
    """S = (1 - t) until 1 s then alternating +-1e-3 each 1 ms: reaching at ~1 s, 1000 changes per second."""
    t = np.arange(0, 2.0005, 1e-3)
    S = np.where(t < 1.0, 1 - t, 1e-3 * (-1.0) ** np.arange(t.size))[:, None]
    tau = np.sign(S)
    reach, rate, tv = ctl.chattering(t, S, tau)
    assert abs(reach[0] - 1.0) <= 2e-3
    assert abs(rate[0] - 1000) <= 2
    assert abs(tv[0] - 2000) <= 5


# ------------------------------------------------------------------ the quick experiment

def test_quick_run_writes_figures_and_finite_metrics(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = ctl.run_controllers(tmp_path, seed=0, quick=True)
    for name in ("fig2.png", "fig4.png", "fig5.png"):
        assert name in res["figures"]
    for name in res["figures"]:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10000
    keys = {"robot", "controller", "integrator", "dt", "settling_time_s", "overshoot", "steady_state_error",
            "peak_torque", "verdict", "chattering", "target_deg"}
    assert {(r["robot"], r["controller"]) for r in res["controllers"]} >= {
        (rb, c) for rb in ("paper_1dof", "paper_2dof") for c in ctl.PAPER_CONTROLLERS}
    for row in res["controllers"]:
        assert keys <= set(row)
        for k in ("overshoot", "steady_state_error", "peak_torque"):
            assert np.isfinite(row[k])
        assert row["verdict"] in ("holds", "fails", "undefined")
        if row["controller"] == "theorem1":
            assert row["chattering"] is not None
            assert row["chattering"] > 0
    for c in res["claims"]:
        assert c["verdict"] in ("holds", "fails", "undefined")
        assert c["evidence"]
    # the paper's 1-DoF set-up settles within the quick 1 s horizon for both theorems
    by = {(r["robot"], r["controller"], r["setup"]): r for r in res["controllers"]}
    assert by[("paper_1dof", "theorem1", "paper")]["verdict"] == "holds"
    assert by[("paper_1dof", "theorem2", "paper")]["verdict"] == "holds"


def test_worker_processes_give_the_same_results():
    """The independent simulations are deterministic: forked workers reproduce the in-process run."""
    tasks = {"a": ("paper_1dof", "euler", 1e-3, 0.2, True, 3, 7), "b": ("paper_2dof", "rk4", 1e-2, 0.3, False, 3, 7)}
    one = ctl.run_tasks(tasks, 1)
    two = ctl.run_tasks(tasks, 2)
    assert np.array_equal(one["a"]["paper"]["theta"], two["a"]["paper"]["theta"])
    assert [r["errT"] for r in one["b"]["random"]] == [r["errT"] for r in two["b"]["random"]]
    assert np.array_equal(one["b"]["starts"]["theta0"], two["b"]["starts"]["theta0"])
