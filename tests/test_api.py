"""Shapes, batching, immutability, loaders and the paper robots' closed forms."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import phasescrew as ps

FUNCS_Q = [ps.mass_matrix, ps.gravity_torque, ps.potential_energy, ps.space_jacobian,
           ps.current_screws, ps.link_inertias, ps.gravity_coscrews]
FUNCS_QV = [ps.coriolis_matrix, ps.kinetic_energy, ps.momentum, ps.link_twists, ps.momentum_coscrews]
FUNCS_QP = [ps.hamiltonian, ps.dH_dp, ps.dH_dq]


@pytest.fixture(scope="module")
def arm():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        return ps.load_robot("panda")


def _states(chain, shape, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-np.pi, np.pi, shape + (chain.dof,))] + [rng.standard_normal(shape + (chain.dof,))
                                                                 for _ in range(3)]


@pytest.mark.parametrize("fn", FUNCS_Q + FUNCS_QV + FUNCS_QP + [ps.inverse_dynamics, ps.momentum_rate],
                         ids=lambda f: f.__name__)
def test_batched_equals_one_at_a_time_and_shapes_broadcast(arm, fn):
    q, v, a, t = _states(arm, (3, 4))
    args = {ps.inverse_dynamics: (q, v, a), ps.momentum_rate: (q, v, t)}.get(fn)
    if args is None:
        args = (q,) if fn in FUNCS_Q else (q, v)
    batched = fn(arm, *args)
    single = fn(arm, *(x[1, 2] for x in args))
    assert batched.shape[:2] == (3, 4)
    assert batched.shape[2:] == single.shape
    np.testing.assert_allclose(batched[1, 2], single, rtol=1e-13, atol=1e-13 * max(1, np.abs(single).max()))
    # broadcasting: one q against many v
    if len(args) > 1:
        out = fn(arm, args[0][0, 0], *(x[0] for x in args[1:]))
        assert out.shape[0] == 4


def test_large_batch_is_chunked_identically(arm, monkeypatch):
    from phasescrew import engine as dynamics
    q, v, a, _ = _states(arm, (300,))
    whole = ps.inverse_dynamics(arm, q, v, a)
    M_whole = ps.mass_matrix(arm, q)
    monkeypatch.setattr(dynamics, "CHUNK_BYTES", 8 * 1024)     # force many chunks
    np.testing.assert_array_equal(ps.inverse_dynamics(arm, q, v, a), whole)
    np.testing.assert_array_equal(ps.mass_matrix(arm, q), M_whole)


def test_wrong_state_length_is_a_clear_error(arm):
    with pytest.raises(ValueError, match=r"has 9 joints"):
        ps.mass_matrix(arm, np.zeros(6))


def test_chain_is_immutable(arm):
    with pytest.raises(dataclasses.FrozenInstanceError):
        arm.dof = 3
    with pytest.raises(ValueError, match="read-only"):
        arm.home_screws[0, 0] = 1.0
    assert isinstance(arm.joint_names, tuple)
    assert len(arm.joint_names) == arm.dof
    assert all(p < j for j, p in enumerate(arm.parents))


def test_load_from_text_equals_load_from_path():
    path = ps.robot_path("paper_2dof")
    a = ps.load_urdf(path)
    b = ps.load_urdf(path.read_text())
    assert a.joint_names == b.joint_names
    assert a.urdf_sha256 == b.urdf_sha256
    np.testing.assert_array_equal(a.home_inertias, b.home_inertias)
    assert a.source == str(path)
    assert b.source == "<string>"


def test_robot_names():
    names = ps.robot_names()
    for expected in ("paper_1dof", "paper_2dof", "ur3", "ur5", "ur10", "panda", "xarm7", "ur5_robot"):
        assert expected in names
    assert ps.robot_path("ur5") == ps.robot_path("ur5_robot")
    with pytest.raises(ps.RobotNotFoundError, match="ambiguous"):
        ps.robot_path("anymal")
    with pytest.raises(ps.RobotNotFoundError, match="unknown robot"):
        ps.load_robot("no_such_robot")


def test_paper_1dof_closed_forms(paper_1dof):
    """Table 1: m = 0.25 kg, l = 0.5 m: M = m l^2, g(theta) = m g l cos(theta) (eq. 61)."""
    m, l, g = 0.25, 0.5, 9.81
    th = np.linspace(-np.pi, np.pi, 9)[:, None]
    np.testing.assert_allclose(ps.mass_matrix(paper_1dof, th)[:, 0, 0], m * l**2, rtol=1e-14)
    np.testing.assert_allclose(ps.gravity_torque(paper_1dof, th)[:, 0], m * g * l * np.cos(th[:, 0]),
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose(ps.potential_energy(paper_1dof, th), m * g * l * np.sin(th[:, 0]), atol=1e-14)
    # positive theta lifts the arm: the mass moves up
    assert ps.potential_energy(paper_1dof, [0.3]) > 0


def test_paper_2dof_closed_forms(paper_2dof):
    """Table 3 two-link arm with point masses at the link ends (the textbook closed form)."""
    m1 = m2 = 0.25
    l1 = l2 = 2.0
    g = 9.81
    rng = np.random.default_rng(3)
    q = rng.uniform(-np.pi, np.pi, (5, 2))
    v = rng.standard_normal((5, 2))
    c1, c2, c12 = np.cos(q[:, 0]), np.cos(q[:, 1]), np.cos(q[:, 0] + q[:, 1])
    s2 = np.sin(q[:, 1])
    M11 = m1 * l1**2 + m2 * (l1**2 + l2**2 + 2 * l1 * l2 * c2)
    M12 = m2 * (l2**2 + l1 * l2 * c2)
    M22 = m2 * l2**2 * np.ones(5)
    M = ps.mass_matrix(paper_2dof, q)
    np.testing.assert_allclose(M[:, 0, 0], M11, rtol=1e-13)
    np.testing.assert_allclose(M[:, 0, 1], M12, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(M[:, 1, 1], M22, rtol=1e-13)
    grav = np.stack([(m1 + m2) * g * l1 * c1 + m2 * g * l2 * c12, m2 * g * l2 * c12], axis=1)
    np.testing.assert_allclose(ps.gravity_torque(paper_2dof, q), grav, rtol=0, atol=1e-12)
    h = m2 * l1 * l2 * s2
    Cv = np.stack([-h * (2 * v[:, 0] * v[:, 1] + v[:, 1] ** 2), h * v[:, 0] ** 2], axis=1)
    Cm = ps.coriolis_matrix(paper_2dof, q, v)
    np.testing.assert_allclose((Cm @ v[..., None])[..., 0], Cv, rtol=0, atol=1e-12)


def test_massless_subtree_warns_and_hamiltonian_refuses():
    text = """<robot name="r"><link name="base"/>
      <joint name="j1" type="revolute"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="a"><inertial><mass value="1"/><origin xyz="1 0 0"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>
      <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
      <link name="b"/></robot>"""
    with pytest.warns(ps.URDFWarning, match="j2"):
        chain = ps.load_urdf(text)
    assert chain.singular_joints == ("j2",)
    assert ps.mass_matrix(chain, [0.1, 0.2]).shape == (2, 2)      # the other functions still work
    with pytest.raises(ps.SingularMassMatrixError, match="j2"):
        ps.momentum_rate(chain, [0.1, 0.2], [1.0, 0.0], [0.0, 0.0])
    with pytest.raises(ps.URDFError, match="j2"):
        ps.load_urdf(text, strict=True)


def test_1e5_states_of_a_7_joint_arm_fit_in_1_gib():
    """10^5 states of xarm7 within 1 GiB of peak memory (traced numpy allocations, inputs included)."""
    import tracemalloc
    chain = ps.load_robot("xarm7")
    tracemalloc.start()
    try:
        rng = np.random.default_rng(0)
        q = rng.uniform(-np.pi, np.pi, (100_000, chain.dof))
        v = rng.standard_normal((100_000, chain.dof))
        for fn, args in ((ps.mass_matrix, (q,)), (ps.coriolis_matrix, (q, v)), (ps.momentum_rate, (q, v, v))):
            out = fn(chain, *args)
            assert np.all(np.isfinite(out))
            del out
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert peak < 2**30, f"peak {peak / 2**20:.0f} MiB"


def test_engine_never_imports_pinocchio():
    """Pinocchio is the reference, never a part: loading a robot and running the engine leaves it unimported."""
    import subprocess
    import sys
    code = ("import sys, numpy as np, phasescrew as ps\n"
            "c = ps.load_robot('paper_2dof')\n"
            "q = np.zeros((3, c.dof))\n"
            "ps.mass_matrix(c, q); ps.coriolis_matrix(c, q, q); ps.inverse_dynamics(c, q, q, q)\n"
            "ps.momentum_rate(c, q, q, q); ps.space_jacobian(c, q)\n"
            "print('pinocchio' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
