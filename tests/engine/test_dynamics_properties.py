"""Identities between the engine's algorithms, independent of Pinocchio.

The oracles: algebra (M symmetric positive definite), identities between
algorithms (tau(q, v, 0) - g = C v, dH/dp(q, M v) = v), finite differences
(dM/dt = C + C^T, g = dE_p/dq, p = dE_k/dv, dH/dq at fixed p) and the order
of convergence of an RK4 simulation's energy drift. Random robots come from
``phasescrew.testing.chains`` so failures shrink to small trees.
"""

from __future__ import annotations


import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import phasescrew as ps
from phasescrew.testing.strategies import chains, states

SET = settings(max_examples=30, deadline=None)
robots = chains(max_joints=6)


@st.composite
def robot_and_state(draw):
    chain = draw(robots)
    return chain, draw(states(chain))


@SET
@given(robot_and_state())
def test_mass_matrix_symmetric_positive_definite(rs):
    chain, s = rs
    M = ps.mass_matrix(chain, s["q"])
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0


@SET
@given(robot_and_state())
def test_kinetic_energy_is_half_vMv(rs):
    chain, s = rs
    M = ps.mass_matrix(chain, s["q"])
    scale = np.abs(M).max() * max(1.0, np.abs(s["v"]).max()) ** 2      # absolute, in units of |M| |v|^2
    assert abs(ps.kinetic_energy(chain, s["q"], s["v"]) - 0.5 * s["v"] @ M @ s["v"]) <= 1e-12 * scale
    assert np.abs(ps.momentum(chain, s["q"], s["v"]) - M @ s["v"]).max() <= 1e-12 * scale


@SET
@given(robot_and_state())
def test_Mdot_equals_C_plus_CT_by_central_differences(rs):
    chain, s = rs
    q, v = s["q"], s["v"]
    h = 1e-6
    Mdot = (ps.mass_matrix(chain, q + h * v) - ps.mass_matrix(chain, q - h * v)) / (2 * h)
    C = ps.coriolis_matrix(chain, q, v)
    scale = max(np.abs(ps.mass_matrix(chain, q)).max() * max(1.0, np.abs(v).max()), 1e-12)
    # central differences: truncation O(h^2 |d3M| |v|^3), rounding O(eps |M| / h) ~ 1e-10 |M|
    assert np.abs(Mdot - (C + C.T)).max() <= 1e-7 * scale * max(1.0, np.abs(v).max()) ** 2


@SET
@given(robot_and_state())
def test_inverse_dynamics_minus_gravity_is_C_v(rs):
    chain, s = rs
    q, v = s["q"], s["v"]
    lhs = ps.inverse_dynamics(chain, q, v, np.zeros_like(v)) - ps.gravity_torque(chain, q)
    rhs = ps.coriolis_matrix(chain, q, v) @ v
    scale = np.abs(ps.mass_matrix(chain, q)).max() * max(1.0, np.abs(v).max()) ** 2
    assert np.abs(lhs - rhs).max() <= 1e-12 * scale


@SET
@given(robot_and_state())
def test_inverse_dynamics_is_M_a_plus_C_v_plus_g(rs):
    chain, s = rs
    q, v, a = s["q"], s["v"], s["a"]
    tau = ps.inverse_dynamics(chain, q, v, a)
    M = ps.mass_matrix(chain, q)
    g = ps.gravity_torque(chain, q)
    rhs = M @ a + ps.coriolis_matrix(chain, q, v) @ v + g
    # absolute, relative to the size of the terms: |M| (|a| + |v|^2) + |g|
    scale = np.abs(M).max() * (np.abs(a).max() + np.abs(v).max() ** 2) + np.abs(g).max()
    assert np.abs(tau - rhs).max() <= 1e-12 * scale


@SET
@given(robot_and_state())
def test_gravity_is_gradient_of_potential_energy(rs):
    chain, s = rs
    q = s["q"]
    h = 1e-6
    eye = np.eye(chain.dof)
    fd = (ps.potential_energy(chain, q + h * eye) - ps.potential_energy(chain, q - h * eye)) / (2 * h)
    g = ps.gravity_torque(chain, q)
    scale = max(np.abs(g).max(), np.abs(ps.mass_matrix(chain, q)).max())
    assert np.abs(fd - g).max() <= 1e-7 * scale


@SET
@given(robot_and_state())
def test_dH_dp_inverts_momentum(rs):
    """dH/dp (q, momentum(q, v)) = v (eqs. 43, 46)."""
    chain, s = rs
    q, v = s["q"], s["v"]
    p = ps.momentum(chain, q, v)
    cond = np.linalg.cond(ps.mass_matrix(chain, q))
    assert np.abs(ps.dH_dp(chain, q, p) - v).max() <= 10 * cond * np.finfo(float).eps * max(1, np.abs(v).max())


@SET
@given(robot_and_state())
def test_dH_dq_is_the_gradient_at_fixed_p(rs):
    """dH/dq at fixed p by central differences of H (eq. 47), and = g - C^T v."""
    chain, s = rs
    q, p = s["q"], ps.momentum(chain, s["q"], s["v"])
    h = 1e-6
    eye = np.eye(chain.dof)
    fd = (ps.hamiltonian(chain, q + h * eye, p) - ps.hamiltonian(chain, q - h * eye, p)) / (2 * h)
    ours = ps.dH_dq(chain, q, p)
    v = ps.dH_dp(chain, q, p)
    scale = max(np.abs(ours).max(), np.abs(ps.mass_matrix(chain, q)).max(), 1.0)
    cond = np.linalg.cond(ps.mass_matrix(chain, q))
    assert np.abs(fd - ours).max() <= 1e-7 * scale * cond ** 0.5 * max(1.0, np.abs(v).max()) ** 2
    alt = ps.gravity_torque(chain, q) - ps.coriolis_matrix(chain, q, v).T @ v
    assert np.abs(alt - ours).max() <= 1e-10 * scale * max(1.0, np.abs(v).max()) ** 2
    np.testing.assert_allclose(ps.momentum_rate(chain, q, p, s["tau"]), s["tau"] - ours, rtol=0, atol=1e-12 * scale)


@SET
@given(robot_and_state())
def test_hamiltonian_is_total_energy(rs):
    chain, s = rs
    q, v = s["q"], s["v"]
    p = ps.momentum(chain, q, v)
    E = ps.kinetic_energy(chain, q, v) + ps.potential_energy(chain, q)
    assert abs(ps.hamiltonian(chain, q, p) - E) <= 1e-9 * max(1.0, abs(E))


@SET
@given(robot_and_state())
def test_link_quantities_are_consistent(rs):
    """P_j = N_j V_j (eq. 33), E_k = sum 1/2 V_j^T N_j V_j (eq. 35), G_j from m_j c_j."""
    chain, s = rs
    q, v = s["q"], s["v"]
    N = ps.link_inertias(chain, q)
    V = ps.link_twists(chain, q, v)
    P = ps.momentum_coscrews(chain, q, v)
    np.testing.assert_allclose(P, (N @ V[..., None])[..., 0], rtol=0, atol=1e-11 * max(1, np.abs(P).max()))
    Ek = 0.5 * np.einsum("ji,ji->", V, P)
    assert abs(Ek - ps.kinetic_energy(chain, q, v)) <= 1e-11 * max(1, Ek)
    G = ps.gravity_coscrews(chain, q)
    np.testing.assert_allclose(G[:, 3:], np.outer(chain.masses, chain.gravity), atol=1e-12)
    # the twist of a serial chain's last link is J(q) v (eq. 27)
    if chain.is_serial:
        np.testing.assert_allclose(V[-1], ps.space_jacobian(chain, q) @ v, atol=1e-11 * max(1, np.abs(V).max()))


def _rk4_drift(chain, q0, p0, dt, steps):
    """Max |H(t) - H(0)| of an unforced RK4 run in phase space (eqs. 46, 48), batched over states."""
    def f(q, p):
        return ps.dH_dp(chain, q, p), ps.momentum_rate(chain, q, p, np.zeros_like(q))
    q, p = q0.copy(), p0.copy()
    H0 = ps.hamiltonian(chain, q, p)
    drift = np.zeros_like(H0)
    for _ in range(steps):
        k1 = f(q, p)
        k2 = f(q + dt / 2 * k1[0], p + dt / 2 * k1[1])
        k3 = f(q + dt / 2 * k2[0], p + dt / 2 * k2[1])
        k4 = f(q + dt * k3[0], p + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        p = p + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        drift = np.maximum(drift, np.abs(ps.hamiltonian(chain, q, p) - H0))
    return drift.max()


def test_energy_drift_shrinks_with_rk4_order():
    """Halving the step of RK4 divides the energy drift by about 2^4 (the paper's unforced 2-DoF arm).

    Steps 0.02, 0.01, 0.005 s over 2 s: the first halving (0.04 -> 0.02) is still pre-asymptotic,
    so it is not used. Expected order 4; accepted 3.5..4.5.
    """
    chain = ps.load_robot("paper_2dof")
    rng = np.random.default_rng(7)
    q0 = rng.uniform(-1, 1, (8, chain.dof))
    p0 = ps.momentum(chain, q0, 0.5 * rng.standard_normal((8, chain.dof)))
    T = 2.0
    drifts = [_rk4_drift(chain, q0, p0, T / n, n) for n in (100, 200, 400)]
    orders = np.log2(np.array(drifts[:-1]) / np.array(drifts[1:]))
    assert np.all(orders > 3.5), (drifts, orders)
    assert np.all(orders < 4.5), (drifts, orders)
