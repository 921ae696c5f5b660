"""The engine's derivatives: identities between algorithms and central differences of its own values.

Seeded random trees from the one generator (:mod:`phasescrew.model.random_urdf`): a free-base tree with
planar and floating joints inside, a fixed-base tree with fixed joints, a tree with coupled mimic joints,
and a fixed-base tree 100 km from the origin (reference points). Every ``q`` column is a derivative along
``integrate(chain, q, eps e_c)`` (the tangent space).

Finite-difference band: central differences with step ``H`` have truncation error ``H^2 f''' / 6`` and
rounding error ``eps |f| / H``; with ``H = 1e-5`` both are below ``1e-9`` of the scale of these robots
(masses 0.2-3 kg, links < 1 m), so ``FD_BAND = 1e-7`` relative to ``max(|value|, scale)`` leaves two decades
of margin and still catches any wrong term (a dropped term is O(1) relative).
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.engine import integrate
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.model.urdf import parse_urdf
from phasescrew.reference.metrics import draw_states

H = 1e-5
FD_BAND = 1e-7
TOL = 1e-11          # identities between two algorithms in floating point (relative)
B = 3


def _far(text: str, R: float) -> str:
    """``text`` behind a fixed joint ``far_world -> root`` at ``R (1, -0.6, 0.3)`` (a rotation too)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        root = parse_urdf(text).root
    head = re.search(r"<robot[^>]*>", text).end()
    return (text[:head] + f'<link name="far_world"/><joint name="far_fixed" type="fixed"><parent link="far_world"/>'
            f'<child link="{root}"/><origin xyz="{R!r} {-0.6 * R!r} {0.3 * R!r}" rpy="0.3 -0.2 0.1"/></joint>'
            + text[head:])


def _load(text, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(text, **options)


def _chains():
    free = _load(random_urdf(NumpyDraw(np.random.default_rng(0)), 7, serial=False, massive_root=True,
                             joint_types=("revolute", "prismatic", "continuous", "planar", "floating")),
                 floating_base=True)
    assert {"planar", "floating"} <= set(free.joint_types[1:])
    fixed = _load(random_urdf(NumpyDraw(np.random.default_rng(1)), 7, serial=False,
                              joint_types=("revolute", "prismatic", "continuous", "fixed")))
    mimic = _load(random_urdf(NumpyDraw(np.random.default_rng(2)), 7, serial=False, mimic=0.5,
                              joint_types=("revolute", "prismatic", "continuous")), mimic=True)
    assert mimic.has_mimic
    assert not fixed.nq != fixed.nv
    return {"free_tree": free, "fixed_tree": fixed, "mimic_tree": mimic}


CHAINS = _chains()
FIXED_BASE = ("fixed_tree", "mimic_tree")


@pytest.fixture(scope="module", params=sorted(CHAINS))
def case(request):
    chain = CHAINS[request.param]
    s = draw_states(chain, B, seed=7)
    s["p"] = E.momentum(chain, s["q"], s["v"], backend="numpy")
    s["scale"] = float(np.abs(E.mass_matrix(chain, s["q"], backend="numpy")).max())
    return request.param, chain, s


def _tangent_fd(chain, f, q):
    """Central differences of ``f`` along ``integrate(chain, q, +-H e_c)``, columns last."""
    cols = []
    for c in range(chain.nv):
        e = np.zeros(chain.nv)
        e[c] = H
        cols.append((f(integrate(chain, q, e)) - f(integrate(chain, q, -e))) / (2 * H))
    return np.stack(cols, axis=-1)


def _vector_fd(f, x):
    cols = []
    for c in range(x.shape[-1]):
        e = np.zeros(x.shape[-1])
        e[c] = H
        cols.append((f(x + e) - f(x - e)) / (2 * H))
    return np.stack(cols, axis=-1)


def _close(ours, expected, scale, tol):
    err = np.abs(ours - expected).max() / max(np.abs(expected).max(), scale)
    assert err <= tol, f"{err:.2e} > {tol:.0e}"


# --------------------------------------------------------------------------- central differences

def test_dtau_dq_and_dtau_dv_are_the_central_differences_of_inverse_dynamics(case):
    name, chain, s = case
    dq, dv = E.inverse_dynamics_derivatives(chain, s["q"], s["v"], s["a"])
    tau = E.inverse_dynamics.numpy
    _close(dq, _tangent_fd(chain, lambda x: tau(chain, x, s["v"], s["a"]), s["q"]), s["scale"], FD_BAND)
    _close(dv, _vector_fd(lambda x: tau(chain, s["q"], x, s["a"]), s["v"]), s["scale"], FD_BAND)


def test_dM_dq_and_dg_dq_are_the_central_differences_of_M_and_g(case):
    name, chain, s = case
    dM = E.mass_matrix_derivative(chain, s["q"])
    dg = E.gravity_torque_derivative(chain, s["q"])
    _close(dM, _tangent_fd(chain, lambda x: E.mass_matrix.numpy(chain, x), s["q"]), s["scale"], FD_BAND)
    _close(dg, _tangent_fd(chain, lambda x: E.gravity_torque.numpy(chain, x), s["q"]), s["scale"], FD_BAND)


def test_forward_dynamics_derivatives_are_the_central_differences_of_forward_dynamics(case):
    name, chain, s = case
    dq, dv, Minv = E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"])
    fd = E.forward_dynamics.numpy
    _close(dq, _tangent_fd(chain, lambda x: fd(chain, x, s["v"], s["tau"]), s["q"]), 1.0, FD_BAND)
    _close(dv, _vector_fd(lambda x: fd(chain, s["q"], x, s["tau"]), s["v"]), 1.0, FD_BAND)
    _close(Minv, _vector_fd(lambda x: fd(chain, s["q"], s["v"], x), s["tau"]), 1.0 / s["scale"], FD_BAND)


def test_momentum_rate_derivatives_are_the_central_differences_of_momentum_rate(case):
    """``dpdot_dq`` at fixed ``p`` along ``integrate``, ``dpdot_dp`` at fixed ``q`` (eq. 48)."""
    name, chain, s = case
    dq, dp = E.momentum_rate_derivatives(chain, s["q"], s["p"], s["tau"])
    rate = E.momentum_rate.numpy
    _close(dq, _tangent_fd(chain, lambda x: rate(chain, x, s["p"], s["tau"]), s["q"]), s["scale"], FD_BAND)
    _close(dp, _vector_fd(lambda x: rate(chain, s["q"], x, s["tau"]), s["p"]), 1.0, FD_BAND)


# --------------------------------------------------------------------------- identities between algorithms

def test_dtau_dq_at_rest_is_dM_dq_times_a_plus_dg_dq(case):
    """``tau(q, 0, a) = M(q) a + g(q)``: the RNEA recursion at ``v = 0`` against the ``dM/dq`` and ``dg/dq`` ones."""
    name, chain, s = case
    zero = np.zeros_like(s["v"])
    dq, dv = E.inverse_dynamics_derivatives(chain, s["q"], zero, s["a"])
    dM = E.mass_matrix_derivative(chain, s["q"])
    dg = E.gravity_torque_derivative(chain, s["q"])
    _close(dq, np.einsum("bijk,bj->bik", dM, s["a"]) + dg, s["scale"], TOL)
    assert np.abs(dv).max() <= TOL * s["scale"]         # tau is quadratic in v: no slope at v = 0


def test_dg_dq_is_dtau_dq_at_zero_velocity_and_acceleration(case):
    name, chain, s = case
    zero = np.zeros_like(s["v"])
    _close(E.gravity_torque_derivative(chain, s["q"]),
           E.inverse_dynamics_derivatives(chain, s["q"], zero, zero)[0], s["scale"], TOL)


def test_dtau_dv_is_the_slope_of_the_bias_and_independent_of_a(case):
    """``dtau/dv (q, v, a) = dh/dv (q, v)``: equal at two accelerations; ``dtau/dv v = 2 C v`` (quadratic in v)."""
    name, chain, s = case
    _, dv1 = E.inverse_dynamics_derivatives(chain, s["q"], s["v"], s["a"])
    _, dv2 = E.inverse_dynamics_derivatives(chain, s["q"], s["v"], 3.0 * s["a"] + 1.0)
    _close(dv1, dv2, s["scale"], TOL)
    Cv = np.einsum("bij,bj->bi", E.coriolis_matrix(chain, s["q"], s["v"]), s["v"])
    _close(np.einsum("bij,bj->bi", dv1, s["v"]), 2.0 * Cv, s["scale"], TOL)


def test_forward_dynamics_derivatives_are_minus_Minv_times_the_inverse_dynamics_ones(case):
    """``dFD/dq = -M^-1 dtau/dq`` at ``a = FD`` (same for v), ``M_inv`` the inverse of :func:`mass_matrix`."""
    name, chain, s = case
    dq, dv, Minv = E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"])
    M = E.mass_matrix(chain, s["q"])
    a = E.forward_dynamics(chain, s["q"], s["v"], s["tau"])
    tq, tv = E.inverse_dynamics_derivatives(chain, s["q"], s["v"], a)
    _close(M @ dq, -tq, s["scale"], 1e-10)
    _close(M @ dv, -tv, s["scale"], 1e-10)
    _close(Minv @ M, np.broadcast_to(np.eye(chain.nv), M.shape), 1.0, 1e-10)


def test_dM_dq_is_symmetric_and_its_contraction_with_v_is_C_plus_C_transposed(case):
    """``dM_ij/dq_k = dM_ji/dq_k``; ``sum_k dM/dq_k v_k = dM/dt = C + C^T`` (the Coriolis factorisation)."""
    name, chain, s = case
    dM = E.mass_matrix_derivative(chain, s["q"])
    assert np.abs(dM - np.swapaxes(dM, 1, 2)).max() <= TOL * s["scale"]
    C = E.coriolis_matrix(chain, s["q"], s["v"])
    _close(np.einsum("bijk,bk->bij", dM, s["v"]), C + np.swapaxes(C, 1, 2), s["scale"], TOL)


def test_free_base_translation_columns_of_dg_dq_vanish():
    """Uniform gravity: translating the whole robot changes no joint torque (columns 3-5: the base's linear part)."""
    chain = CHAINS["free_tree"]
    assert chain.joint_types[0] == "floating"
    s = draw_states(chain, B, seed=8)
    dg = E.gravity_torque_derivative(chain, s["q"])
    scale = float(np.abs(dg).max())
    assert scale > 1.0
    assert np.abs(dg[..., 3:6]).max() <= 1e-13 * scale


@pytest.mark.parametrize("name", FIXED_BASE)
def test_fixed_base_phase_flow_jacobian_is_a_hamiltonian_matrix(name):
    """``A = [[H_pq, H_pp], [-H_qq, -H_qp]]`` (tau fixed): ``J A`` symmetric, ``J = [[0, 1], [-1, 0]]``."""
    chain = CHAINS[name]
    s = draw_states(chain, B, seed=9)
    p = E.momentum(chain, s["q"], s["v"])
    A = E.phase_flow_jacobian(chain, s["q"], p, s["tau"])
    n = chain.nv
    J = np.block([[np.zeros((n, n)), np.eye(n)], [-np.eye(n), np.zeros((n, n))]])
    JA = J @ A
    assert A.shape == (B, 2 * n, 2 * n)
    assert np.abs(JA - np.swapaxes(JA, 1, 2)).max() <= 1e-10 * np.abs(JA).max()
    dq, dp = E.momentum_rate_derivatives(chain, s["q"], p, s["tau"])
    np.testing.assert_array_equal(A[:, n:, :n], dq)
    np.testing.assert_array_equal(A[:, n:, n:], dp)
    np.testing.assert_allclose(A[:, :n, n:], np.linalg.inv(E.mass_matrix(chain, s["q"])), rtol=1e-12, atol=0)


def test_derivatives_of_a_robot_100_km_away_equal_those_at_the_origin():
    """A fixed base far from the origin (reference points): the same derivatives, no precision lost."""
    text = random_urdf(NumpyDraw(np.random.default_rng(3)), 6, serial=False,
                       joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
    near, far = _load(_far(text, 0.0)), _load(_far(text, 1e5))
    assert far.reference_points is not None
    assert near.nv == far.nv
    s = draw_states(near, B, seed=10)
    scale = float(np.abs(E.mass_matrix(near, s["q"])).max())
    for f, args in ((E.inverse_dynamics_derivatives, ("q", "v", "a")), (E.mass_matrix_derivative, ("q",)),
                    (E.gravity_torque_derivative, ("q",)), (E.forward_dynamics_derivatives, ("q", "v", "tau"))):
        ours, ref = f(far, *(s[a] for a in args)), f(near, *(s[a] for a in args))
        for x, r in zip(ours if isinstance(ours, tuple) else (ours,), ref if isinstance(ref, tuple) else (ref,)):
            assert np.abs(x - r).max() <= 1e-9 * max(scale, np.abs(r).max()), f.__name__


def test_leading_axes_broadcast_and_out_takes_a_tuple():
    chain = CHAINS["free_tree"]
    s = draw_states(chain, 6, seed=11)
    q = s["q"].reshape(2, 3, chain.nq)
    v = s["v"].reshape(2, 3, chain.nv)
    dq, dv = E.inverse_dynamics_derivatives(chain, q, v, s["a"][0])
    assert dq.shape == dv.shape == (2, 3, chain.nv, chain.nv)
    one = E.inverse_dynamics_derivatives(chain, q[1, 2], v[1, 2], s["a"][0])
    np.testing.assert_allclose(dq[1, 2], one[0], rtol=0, atol=1e-13 * np.abs(one[0]).max())
    assert E.mass_matrix_derivative(chain, q).shape == (2, 3) + (chain.nv,) * 3
    assert E.phase_flow_jacobian(chain, q, v, v).shape == (2, 3, 2 * chain.nv, 2 * chain.nv)
    outs = (np.empty_like(dq), np.empty_like(dv))
    got = E.inverse_dynamics_derivatives(chain, q, v, s["a"][0], out=outs)
    assert got[0] is outs[0]
    assert got[1] is outs[1]
    np.testing.assert_array_equal(outs[0], dq)
    with pytest.raises(ps.PhasescrewError, match="tuple of 2"):
        E.inverse_dynamics_derivatives(chain, q, v, s["a"][0], out=outs[0])


def test_each_derivative_quantity_is_the_engine_function_of_its_registry_name_bit_for_bit():
    """One spelling: ``ps.dtau_dq`` (the registry's name) is ``inverse_dynamics_derivatives(...)[0]``, on both
    backends, for every derivative quantity of the registry."""
    from phasescrew.contract.quantities import ARGUMENTS, DERIVATIVE_NAMES
    from phasescrew.engine import DERIVATIVE_BUNDLES
    from phasescrew.reference.metrics import draw_states
    chain = ps.load_robot("paper_2dof")
    st = draw_states(chain, 3, 5)
    st["p"] = st["v"]
    assert set(DERIVATIVE_BUNDLES) == set(DERIVATIVE_NAMES)
    for name in DERIVATIVE_NAMES:
        bundle, index, zeros = DERIVATIVE_BUNDLES[name]
        args = [st[a] for a in ARGUMENTS[name]] + [np.zeros_like(st["v"])] * zeros
        for backend in ("compiled", "numpy"):
            whole = getattr(ps, bundle)(chain, *args, backend=backend)
            want = whole if index < 0 else whole[index]
            np.testing.assert_array_equal(getattr(ps, name)(chain, *[st[a] for a in ARGUMENTS[name]],
                                                            backend=backend), want, err_msg=name)
