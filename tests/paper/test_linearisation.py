"""The closed loops linearised at their targets (paper/controllers/linearisation.py) and the flow-Jacobian rows.

Oracles: central differences of the closed-loop vector field (the control law of ``control_torque`` applied
to the engine's Hamilton equations), the closed-form eigenvalues of the 1-DoF Theorem 2 loop, and the
verdict's own rows (J A symmetric; the engine's A against Pinocchio's).
"""

from __future__ import annotations

import copy

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.paper import verdict as V
from phasescrew.paper.controllers import PAPER_GAINS, control_torque
from phasescrew.paper.controllers.linearisation import LINEARISED, closed_loop_jacobian, equilibrium


def _field(chain, controller, theta_d, gains):
    """The closed loop x -> x_dot, x = (theta, p[, I])."""
    n = chain.nv

    def f(x):
        theta, p = x[:n], x[n:2 * n]
        integral = x[2 * n:] if controller == "pid" else 0.0
        tau = control_torque(chain, controller, theta, p, theta_d, integral=integral, gains=gains)
        out = [engine.dH_dp(chain, theta, p), engine.momentum_rate(chain, theta, p, tau)]
        if controller == "pid":
            out.append(theta_d - theta)
        return np.concatenate(out)
    return f


@pytest.mark.parametrize("robot", ["paper_2dof", "ur5"])
@pytest.mark.parametrize("controller", LINEARISED)
def test_closed_loop_jacobian_equals_central_differences_of_the_loop(robot, controller):
    chain = ps.load_robot(robot)
    theta_d = np.linspace(0.3, -0.4, chain.nv)
    gains = copy.deepcopy(PAPER_GAINS)
    gains["theorem1"]["K"] = 0.0            # the sign(S) term is left out of the linearisation
    A = closed_loop_jacobian(chain, controller, theta_d, gains)
    n = chain.nv
    x0 = np.concatenate([equilibrium(chain, controller, theta_d, gains), np.zeros(n)])
    if controller == "pid":
        x0 = np.concatenate([x0, engine.gravity_torque(chain, theta_d) / gains["pid"]["K_I"]])
    f = _field(chain, controller, theta_d, gains)
    np.testing.assert_allclose(f(x0), 0.0, atol=1e-9)          # an equilibrium
    h = 1e-6
    eye = np.eye(x0.size)
    fd = np.stack([(f(x0 + h * eye[c]) - f(x0 - h * eye[c])) / (2 * h) for c in range(x0.size)], axis=-1)
    assert np.abs(A - fd).max() <= 1e-6 * max(1.0, np.abs(A).max())


def test_theorem2_on_one_joint_has_the_closed_form_eigenvalues():
    chain = ps.load_robot("paper_1dof")
    theta_d = np.radians([45.0])
    m = float(engine.mass_matrix(chain, theta_d)[0, 0])
    kp, kv = PAPER_GAINS["theorem2"]["K_p"], PAPER_GAINS["theorem2"]["K_v"]
    lam = np.sort_complex(np.linalg.eigvals(closed_loop_jacobian(chain, "theorem2", theta_d)))
    want = np.sort_complex(np.roots([1.0, kv, kp / m]).astype(complex))     # lambda^2 + K_v lambda + K_p / m
    np.testing.assert_allclose(lam, want, rtol=1e-12)


def test_pd_without_gravity_compensation_rests_off_target():
    chain = ps.load_robot("paper_2dof")
    theta_d = np.radians([175.0, 45.0])
    theta = equilibrium(chain, "pd", theta_d)
    kp = PAPER_GAINS["pd"]["K_p"]
    np.testing.assert_allclose(kp * (theta_d - theta), engine.gravity_torque(chain, theta), atol=1e-10)
    assert np.abs(theta - theta_d).max() > 1e-3


def test_flow_jacobian_rows_hold_on_the_fixed_base_robots():
    rows = V.run_equations(seed=0, samples=4, robots=["paper_2dof", "ur5"])["equations"]
    mine = [r for r in rows if r["eq"] == "46-48 linearised"]
    assert len(mine) == 4
    assert all(r["verdict"] == "holds" for r in mine), mine
