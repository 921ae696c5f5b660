"""Free bases, planar and floating joints, coupled mimic joints: identities, independent of Pinocchio.

The configuration space is a group (SE(3) per floating joint, SE(2) per planar
one); differences are taken along its motions ``t -> q (+) t v``
(:func:`phasescrew.integrate`, the exponential of the child-frame twist):

* ``dM/dt = C + C^T`` (central differences through the exponential);
* ``g`` is the derivative of ``E_p`` along each column's motion (left-trivialised gradient);
* the left-trivialised derivative of ``H`` at fixed ``p`` is ``dH_dq`` plus the coadjoint
  term of each floating or planar joint, ``sum_c' p_c' [v_j, X_c]_c'`` (computed here
  with generic 6x6 brackets), so that ``dp/dt = tau - dH_dq``;
* RK4 on the group (Munthe-Kaas, ``q (+)`` the exponential) keeps ``H`` to order 4;
* the invariant quantities do not depend on where the free base is, bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import phasescrew as ps
from phasescrew.algebra import screw as sc
from phasescrew.testing.strategies import ALL_JOINT_TYPES, chains, states

from floating_cases import COLUMNS as _COLUMNS, coadjoint as _coadjoint

SET = settings(max_examples=25, deadline=None)
robots = chains(max_joints=6, joint_types=ALL_JOINT_TYPES, floating_base=None)
mimic_robots = chains(max_joints=6, joint_types=ALL_JOINT_TYPES, floating_base=None, mimic=True)

@st.composite
def robot_and_state(draw, strategy=robots):
    chain = draw(strategy)
    return chain, draw(states(chain))


def _scale(chain, q, v):
    return max(np.abs(ps.mass_matrix(chain, q)).max(), 1e-12) * max(1.0, np.abs(v).max()) ** 2


def _unit(chain, c):
    e = np.zeros(chain.nv)
    e[c] = 1.0
    return e


@SET
@given(robot_and_state())
def test_mass_matrix_symmetric_positive_semidefinite(rs):
    chain, s = rs
    M = ps.mass_matrix(chain, s["q"])
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() >= -1e-12 * np.abs(M).max()


@SET
@given(robot_and_state(mimic_robots))
def test_inverse_dynamics_is_M_a_plus_C_v_plus_g_with_mimic_joints(rs):
    chain, s = rs
    q, v, a = s["q"], s["v"], s["a"]
    M, g = ps.mass_matrix(chain, q), ps.gravity_torque(chain, q)
    rhs = M @ a + ps.coriolis_matrix(chain, q, v) @ v + g
    scale = np.abs(M).max() * (np.abs(a).max() + np.abs(v).max() ** 2) + np.abs(g).max()
    assert np.abs(ps.inverse_dynamics(chain, q, v, a) - rhs).max() <= 1e-12 * scale
    assert abs(ps.kinetic_energy(chain, q, v) - 0.5 * v @ M @ v) <= 1e-12 * scale


@SET
@given(robot_and_state(st.one_of(robots, mimic_robots)))
def test_Mdot_equals_C_plus_CT_along_the_group_motion(rs):
    chain, s = rs
    q, v = s["q"], s["v"]
    h = 1e-6
    Mdot = (ps.mass_matrix(chain, ps.integrate(chain, q, h * v))
            - ps.mass_matrix(chain, ps.integrate(chain, q, -h * v))) / (2 * h)
    C = ps.coriolis_matrix(chain, q, v)
    # central differences: truncation O(h^2 |d3M| |v|^3), rounding O(eps |M| / h) ~ 1e-10 |M|
    assert np.abs(Mdot - (C + C.T)).max() <= 1e-7 * _scale(chain, q, v) * max(1.0, np.abs(v).max())


@SET
@given(robot_and_state())
def test_gravity_is_the_left_trivialised_gradient_of_potential_energy(rs):
    chain, s = rs
    q = s["q"]
    h = 1e-6
    fd = np.array([(ps.potential_energy(chain, ps.integrate(chain, q, h * _unit(chain, c)))
                    - ps.potential_energy(chain, ps.integrate(chain, q, -h * _unit(chain, c)))) / (2 * h)
                   for c in range(chain.nv)])
    g = ps.gravity_torque(chain, q)
    assert np.abs(fd - g).max() <= 1e-7 * max(np.abs(g).max(), np.abs(ps.mass_matrix(chain, q)).max())


@SET
@given(robot_and_state(st.one_of(robots, mimic_robots)))
def test_dH_dq_is_the_left_trivialised_derivative_minus_the_coadjoint_term(rs):
    """dH_dq = D H - ad*_v p: D H by central differences of H through the exponential, at fixed p."""
    chain, s = rs
    q, p = s["q"], ps.momentum(chain, s["q"], s["v"])
    M = ps.mass_matrix(chain, q)
    cond = np.linalg.cond(M)
    if not cond < 1e8:                                   # shrunk examples can line axes up: M singular
        return
    h = 1e-6
    DH = np.array([(ps.hamiltonian(chain, ps.integrate(chain, q, h * _unit(chain, c)), p)
                    - ps.hamiltonian(chain, ps.integrate(chain, q, -h * _unit(chain, c)), p)) / (2 * h)
                   for c in range(chain.nv)])
    v = ps.dH_dp(chain, q, p)
    ours = ps.dH_dq(chain, q, p)
    scale = max(np.abs(ours).max(), np.abs(M).max(), 1.0) * max(1.0, np.abs(v).max()) ** 2
    assert np.abs(DH - (ours + _coadjoint(chain, v, p))).max() <= 1e-7 * scale * cond ** 0.5
    alt = ps.gravity_torque(chain, q) - ps.coriolis_matrix(chain, q, v).T @ v      # = tau - dp/dt
    assert np.abs(alt - ours).max() <= 1e-10 * scale


def test_coadjoint_term_is_what_makes_the_free_body_derivative_vanish():
    """A single free body: H does not depend on where it is (D H = 0), yet dp/dt = ad*_v p != 0 (Euler)."""
    text = ('<robot name="body"><link name="b"><inertial><origin xyz="0.1 -0.2 0.05" rpy="0.3 0.2 0.1"/>'
            '<mass value="2"/><inertia ixx="0.3" iyy="0.5" izz="0.7" ixy="0" ixz="0" iyz="0"/></inertial></link>'
            '</robot>')
    chain = ps.load_urdf(text, floating_base=True, gravity=(0.0, 0.0, 0.0))
    rng = np.random.default_rng(3)
    q = ps.integrate(chain, ps.neutral_configuration(chain), rng.standard_normal(6))
    v = rng.standard_normal(6)
    p = ps.momentum(chain, q, v)
    ours = ps.dH_dq(chain, q, p)
    assert np.abs(ours).max() > 0.1 * np.abs(p).max() * np.abs(v).max()   # not zero...
    np.testing.assert_allclose(ours + _coadjoint(chain, v, p), 0.0, atol=1e-12 * np.abs(p).max())


# --------------------------------------------------------------------------- RK4 on the group

def _dexpinv(chain, xi, x):
    """``dexp^-1_{-xi}(x) = x + [xi, x]/2 + [xi, [xi, x]]/12`` on each floating/planar joint (body velocities)."""
    out = np.array(x, dtype=float)
    for j, t in enumerate(chain.joint_types):
        if t not in _COLUMNS:
            continue
        X = _COLUMNS[t]
        vi, k = chain.v_index[j], chain.joint_nv[j]
        a, b = xi[..., vi:vi + k] @ X, x[..., vi:vi + k] @ X
        ab = sc.bracket(a, b)
        full = b + ab / 2 + sc.bracket(a, ab) / 12
        out[..., vi:vi + k] = np.linalg.lstsq(X.T, full.reshape(-1, 6).T, rcond=None)[0].T.reshape(b.shape[:-1] + (k,))
    return out


def _rk4_group_drift(chain, q0, p0, dt, steps):
    """Max |H(t) - H(0)| of unforced RKMK4 (Munthe-Kaas: q = q_n (+) xi, classical RK4 on xi and p)."""
    tau = np.zeros_like(p0)

    def f(q, p):
        return ps.dH_dp(chain, q, p), ps.momentum_rate(chain, q, p, tau)
    q, p = q0.copy(), p0.copy()
    H0 = ps.hamiltonian(chain, q, p)
    drift = np.zeros_like(H0)
    for _ in range(steps):
        v1, f1 = f(q, p)
        k1 = v1
        xi = dt / 2 * k1
        v2, f2 = f(ps.integrate(chain, q, xi), p + dt / 2 * f1)
        k2 = _dexpinv(chain, xi, v2)
        xi = dt / 2 * k2
        v3, f3 = f(ps.integrate(chain, q, xi), p + dt / 2 * f2)
        k3 = _dexpinv(chain, xi, v3)
        xi = dt * k3
        v4, f4 = f(ps.integrate(chain, q, xi), p + dt * f3)
        k4 = _dexpinv(chain, xi, v4)
        q = ps.integrate(chain, q, dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))
        p = p + dt / 6 * (f1 + 2 * f2 + 2 * f3 + f4)
        drift = np.maximum(drift, np.abs(ps.hamiltonian(chain, q, p) - H0))
    return drift.max()


def test_rk4_on_the_group_keeps_the_energy_to_fourth_order():
    """A free-floating robot with a planar and a floating joint inside: halving the step of RKMK4 divides
    the energy drift by about 2^4 (steps 0.01, 0.005, 0.0025 s over 0.25 s; accepted order 3.5..4.5; without
    the dexp^-1 correction, or with its bracket's sign flipped, the order is 2)."""
    from phasescrew.model.random_urdf import NumpyDraw, random_urdf
    text = random_urdf(NumpyDraw(np.random.default_rng(11)), 5, joint_types=("revolute", "prismatic", "planar",
                       "floating"), massive_root=True)
    chain = ps.load_urdf(text, floating_base=True)
    assert {"planar", "floating"} <= set(chain.joint_types[1:])
    rng = np.random.default_rng(7)
    q0 = ps.integrate(chain, np.tile(ps.neutral_configuration(chain), (4, 1)), 0.5 * rng.standard_normal((4, chain.nv)))
    p0 = ps.momentum(chain, q0, 0.5 * rng.standard_normal((4, chain.nv)))
    drifts = [_rk4_group_drift(chain, q0, p0, 0.25 / n, n) for n in (25, 50, 100)]
    orders = np.log2(np.array(drifts[:-1]) / np.array(drifts[1:]))
    assert np.all(orders > 3.5), (drifts, orders)
    assert np.all(orders < 4.5), (drifts, orders)


# --------------------------------------------------------------------------- where the robot is

@pytest.fixture(scope="module")
def solo():
    return ps.load_robot("solo12", floating_base=True)


def test_invariant_quantities_do_not_depend_on_where_the_base_is_bit_for_bit(solo):
    rng = np.random.default_rng(5)
    q = ps.integrate(solo, np.tile(ps.neutral_configuration(solo), (3, 1)), rng.standard_normal((3, solo.nv)))
    v, a = rng.standard_normal((2, 3, solo.nv))
    far = q.copy()
    far[:, :3] += np.array([6e4, -8e4, 3e2])                      # 100 km away
    for f, args in ((ps.mass_matrix, ()), (ps.gravity_torque, ()), (ps.coriolis_matrix, (v,)),
                    (ps.inverse_dynamics, (v, a)), (ps.bias_force, (v,)), (ps.kinetic_energy, (v,)),
                    (ps.momentum, (v,))):
        np.testing.assert_array_equal(f(solo, far, *args), f(solo, q, *args), err_msg=f.__name__)
    p = ps.momentum(solo, q, v)
    for f in (ps.dH_dp, ps.dH_dq):
        np.testing.assert_array_equal(f(solo, far, p), f(solo, q, p), err_msg=f.__name__)
    shift = far[:, :3] - q[:, :3]
    m = float(np.sum(solo.masses))
    np.testing.assert_allclose(ps.potential_energy(solo, far) - ps.potential_energy(solo, q),
                               -m * shift @ solo.gravity, rtol=1e-12)


def test_world_origin_outputs_move_with_the_base(solo):
    """Twists and the Jacobian at the origin gain o x w, co-screws o x f; a far base changes nothing else."""
    rng = np.random.default_rng(6)
    q = ps.integrate(solo, np.tile(ps.neutral_configuration(solo), (2, 1)), rng.standard_normal((2, solo.nv)))
    v = rng.standard_normal((2, solo.nv))
    o = np.array([1e3, 2e3, -5e2])
    far = q.copy()
    far[:, :3] += o
    V, Vf = ps.link_twists(solo, q, v), ps.link_twists(solo, far, v)
    np.testing.assert_allclose(Vf[..., 3:], V[..., 3:] + np.cross(o, V[..., :3]), rtol=0, atol=1e-9)
    P, Pf = ps.total_momentum(solo, q, v), ps.total_momentum(solo, far, v)
    np.testing.assert_allclose(Pf[..., :3], P[..., :3] + np.cross(o, P[..., 3:]), rtol=0, atol=1e-9)
    np.testing.assert_allclose(Pf, ps.momentum_coscrews(solo, far, v).sum(axis=-2), rtol=1e-13)
    J = ps.space_jacobian(solo, far)
    np.testing.assert_allclose(Vf[:, 0], (J[:, :, :6] @ v[:, :6, None])[..., 0], rtol=1e-13)


def test_quaternions_are_normalised_and_a_zero_quaternion_is_refused(solo):
    rng = np.random.default_rng(8)
    q = ps.integrate(solo, ps.neutral_configuration(solo), rng.standard_normal(solo.nv))
    scaled = q.copy()
    scaled[3:7] *= 2.5
    M = ps.mass_matrix(solo, q)                         # a rotation from 2 / |quat|^2: a few eps apart
    np.testing.assert_allclose(ps.mass_matrix(solo, scaled), M, rtol=0, atol=10 * np.finfo(float).eps * np.abs(M).max())
    g = ps.gravity_torque(solo, q)
    np.testing.assert_allclose(ps.gravity_torque(solo, scaled), g, rtol=0,
                               atol=10 * np.finfo(float).eps * np.abs(g).max())
    zero = q.copy()
    zero[3:7] = 0.0
    with pytest.raises(ps.PhasescrewError, match=r"quaternion q\[3:7\] of floating joint 'root_joint' is zero"):
        ps.mass_matrix(solo, np.stack([q, zero]))
    with pytest.raises(ps.PhasescrewError, match=r"nq = 19 .* nv = 18"):
        ps.gravity_torque(solo, np.zeros(solo.nv))
