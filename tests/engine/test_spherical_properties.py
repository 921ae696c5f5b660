"""Spherical joints (MJCF ball joints) and joints composed in one body: identities, then Pinocchio.

The same ladder as the free base's (``test_floating_properties``): ``M`` symmetric positive semi-definite;
``tau = M a + C v + g``; ``dM/dt = C + C^T`` along the group motion ``q (+) t v`` (the exponential of SO(3) on a
spherical joint, central differences); ``g`` the left-trivialised gradient of ``E_p``; ``dH_dq`` the
left-trivialised derivative of ``H`` minus the coadjoint term of each multi-DoF joint (``so(3)`` on a
spherical one); the compiled kernels equal the numpy engine; and Pinocchio (``JointModelSpherical`` in the
model built from the chain) agrees on every quantity. Robots: :func:`phasescrew.testing.strategies.mjcf_chains`.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import phasescrew as ps
from phasescrew.algebra import screw as sc
from phasescrew.testing.strategies import mjcf_chains, states

SET = settings(max_examples=12, deadline=None)
_COLUMNS = {"planar": np.array([[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0]], float),
            "floating": np.eye(6), "spherical": np.eye(6)[:3]}


@st.composite
def robot_and_state(draw):
    chain = draw(mjcf_chains(max_bodies=4))
    return chain, draw(states(chain))


def _unit(chain, c):
    e = np.zeros(chain.nv)
    e[c] = 1.0
    return e


def test_the_generator_draws_spherical_free_and_composed_joints():
    from phasescrew.model.random_mjcf import random_mjcf
    from phasescrew.model.random_urdf import NumpyDraw
    seen, composed = set(), False
    for seed in range(12):
        chain = ps.load_mjcf(random_mjcf(NumpyDraw(np.random.default_rng(seed)), 4, free=True))
        seen |= set(chain.joint_types)
        composed |= any(name.count("/") for name in chain.link_names)
    assert {"spherical", "floating", "revolute", "prismatic"} <= seen
    assert composed


@SET
@given(robot_and_state())
def test_mass_matrix_is_symmetric_positive_semidefinite_and_inverse_dynamics_is_its_sum(rs):
    chain, s = rs
    q, v, a = s["q"], s["v"], s["a"]
    M, g = ps.mass_matrix(chain, q), ps.gravity_torque(chain, q)
    np.testing.assert_array_equal(M, M.T)
    assert np.linalg.eigvalsh(M).min() >= -1e-12 * np.abs(M).max()
    scale = np.abs(M).max() * (np.abs(a).max() + np.abs(v).max() ** 2) + np.abs(g).max()
    rhs = M @ a + ps.coriolis_matrix(chain, q, v) @ v + g
    assert np.abs(ps.inverse_dynamics(chain, q, v, a) - rhs).max() <= 1e-12 * scale


@SET
@given(robot_and_state())
def test_Mdot_equals_C_plus_CT_along_the_exponential_of_so3(rs):
    chain, s = rs
    q, v = s["q"], s["v"]
    h = 1e-6
    Mdot = (ps.mass_matrix(chain, ps.integrate(chain, q, h * v))
            - ps.mass_matrix(chain, ps.integrate(chain, q, -h * v))) / (2 * h)
    C = ps.coriolis_matrix(chain, q, v)
    scale = np.abs(ps.mass_matrix(chain, q)).max() * max(1.0, np.abs(v).max()) ** 3
    assert np.abs(Mdot - (C + C.T)).max() <= 1e-7 * scale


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


def _coadjoint(chain, v, p):
    out = np.zeros(chain.nv)
    for j, t in enumerate(chain.joint_types):
        if t not in _COLUMNS:
            continue
        X, vi, k = _COLUMNS[t], chain.v_index[j], chain.joint_nv[j]
        twist = v[vi:vi + k] @ X
        for c in range(k):
            bracket = sc.bracket(twist, X[c])
            comps = np.linalg.lstsq(X.T, bracket, rcond=None)[0]
            assert np.allclose(X.T @ comps, bracket, atol=1e-12)   # so(3), se(2), se(3): closed under brackets
            out[vi + c] = p[vi:vi + k] @ comps
    return out


@SET
@given(robot_and_state())
def test_dH_dq_is_the_left_trivialised_derivative_minus_the_coadjoint_term(rs):
    chain, s = rs
    q, p = s["q"], ps.momentum(chain, s["q"], s["v"])
    M = ps.mass_matrix(chain, q)
    cond = np.linalg.cond(M)
    if not cond < 1e8:
        return
    h = 1e-6
    DH = np.array([(ps.hamiltonian(chain, ps.integrate(chain, q, h * _unit(chain, c)), p)
                    - ps.hamiltonian(chain, ps.integrate(chain, q, -h * _unit(chain, c)), p)) / (2 * h)
                   for c in range(chain.nv)])
    v, ours = ps.dH_dp(chain, q, p), ps.dH_dq(chain, q, p)
    scale = max(np.abs(ours).max(), np.abs(M).max(), 1.0) * max(1.0, np.abs(v).max()) ** 2
    assert np.abs(DH - (ours + _coadjoint(chain, v, p))).max() <= 1e-7 * scale * cond ** 0.5


@pytest.mark.parametrize("seed", [3, 6])
def test_compiled_kernels_equal_the_numpy_engine_on_spherical_joints(seed):
    from phasescrew.model.random_mjcf import random_mjcf
    from phasescrew.model.random_urdf import NumpyDraw
    from phasescrew.reference import draw_states
    chain = ps.load_mjcf(random_mjcf(NumpyDraw(np.random.default_rng(seed)), 4, free=True))
    assert "spherical" in chain.joint_types
    s = draw_states(chain, 6, seed)
    for name, args in (("mass_matrix", "q"), ("inverse_dynamics", "q v a"), ("forward_dynamics", "q v tau"),
                       ("space_jacobian", "q"), ("inverse_dynamics_derivatives", "q v a")):
        fn = getattr(ps.engine, name)
        x = [s[k] for k in args.split()]
        got, want = fn(chain, *x, backend="compiled"), fn(chain, *x, backend="numpy")
        for a, b in zip(got if isinstance(got, tuple) else (got,), want if isinstance(want, tuple) else (want,)):
            assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max()), name


@pytest.mark.parametrize("seed", [6, 19])
def test_spherical_and_composed_joints_match_pinocchio_on_every_quantity(seed):
    """Pinocchio's algorithms on its model of the chain (``JointModelSpherical``, ``FreeFlyer``, revolute and
    prismatic joints added from the chain's data): every quantity, derivatives included, to 1e-9."""
    from phasescrew.model.random_mjcf import random_mjcf
    from phasescrew.model.random_urdf import NumpyDraw
    chain = ps.load_mjcf(random_mjcf(NumpyDraw(np.random.default_rng(seed)), 4, free=True))
    assert "spherical" in chain.joint_types
    report = ps.validate(chain, samples=12, derivative_samples=4, diagnose=False)
    assert report.passed, report.failed
