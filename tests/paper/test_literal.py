"""The paper's printed equations (phasescrew.paper.literal) against Pinocchio and hand derivations."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import phasescrew as ps
from phasescrew.paper import literal as lit
from phasescrew.algebra import screw as sc
from phasescrew.paper import verdict as V
from phasescrew.paper.checks.control import _LAW_FORMS as LAW_FORMS
from phasescrew.reference.metrics import draw_states
from phasescrew.reference import PinocchioReference
from phasescrew.testing.strategies import urdf_trees

TOL = 1e-9


@pytest.fixture(scope="module")
def robots():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return {n: ps.load_robot(n) for n in ("paper_1dof", "paper_2dof", "ur5", "panda")}


@pytest.fixture(scope="module")
def contexts(robots):
    return {n: V.RobotStates.draw(c, 24, 3) for n, c in robots.items()}


def _rel(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


# ---------------------------------------------------------------- the paper's robots are Tables 1 and 3

def test_paper_robots_match_tables(robots):
    c1, c2 = robots["paper_1dof"], robots["paper_2dof"]
    assert c1.masses.tolist() == [lit.PAPER_1DOF["m"]]
    assert np.allclose(c1.first_moments[0], lit.PAPER_1DOF["m"] * lit.PAPER_1DOF["l"] * lit.E1)
    assert c2.masses.tolist() == [lit.PAPER_2DOF["m1"], lit.PAPER_2DOF["m2"]]
    assert np.allclose(c2.first_moments[1], 0.25 * 4.0 * lit.E1)
    for c in (c1, c2):
        assert np.allclose(c.gravity, -lit.PAPER_1DOF["g"] * lit.E2)
        assert np.all(np.linalg.matrix_rank(c.home_inertias) == 3)      # point masses


# ---------------------------------------------------------------- GA and exponentials

def test_ga_screw_of_the_1dof_text():
    # s_1(0) = (e1e2*; e1e2 x 0) = (e3; 0) with e3 = -y in the URDF world (robots/README.md).
    assert np.array_equal(lit.eq58_s1(), np.array([0.0, -1.0, 0.0, 0.0, 0.0, 0.0]))


def test_ga_screw_is_x_cross_w():
    rng = np.random.default_rng(5)
    w = rng.standard_normal((20, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    x = rng.standard_normal((20, 3))
    s = lit.ga_screw(w, x)
    assert np.allclose(s[:, :3], w, atol=1e-15)
    assert np.allclose(s[:, 3:], np.cross(x, w), atol=1e-14)


def test_expm_matches_rodrigues():
    rng = np.random.default_rng(6)
    s = rng.standard_normal((30, 6)) * 2
    th = rng.uniform(-np.pi, np.pi, 30)
    E = lit.expm(th[:, None, None] * sc.ad(s))
    assert _rel(E, sc.exp_ad(s, th)) < 1e-12


def test_joint_frames_against_pinocchio(robots):
    for name in ("ur5", "panda"):
        c = robots[name]
        axes, points = lit.joint_frames(c)
        J0 = PinocchioReference(c).space_jacobian(np.zeros(c.dof))
        rev = np.array([t != "prismatic" for t in c.joint_types])
        assert np.allclose(axes[rev], J0[:3, rev].T, atol=1e-12)
        assert np.allclose(np.cross(points, axes)[rev], J0[3:, rev].T, atol=1e-12)


# ---------------------------------------------------------------- hand-derived closed forms (no engine)

def test_eq61_and_printed_potential_by_hand(robots):
    c1, c2 = robots["paper_1dof"], robots["paper_2dof"]
    st1 = draw_states(1, 30, 8)
    m, l, g = 0.25, 0.5, 9.81
    ref1 = PinocchioReference(c1)
    pdot = st1["tau"][:, 0] - ref1.gravity_torque(st1["q"])[:, 0]        # C = 0 for one joint
    a, b = lit.eq61_momentum_rate(st1["q"], st1["tau"])
    assert _rel(b, st1["tau"][:, 0] - m * g * l * np.cos(st1["q"][:, 0])) < 1e-15
    assert _rel(a, pdot) < TOL
    assert _rel(b, pdot) < TOL
    # eqs. 36-37 as printed: -m g (c . e2) summed, the negative of the potential energy.
    st2 = draw_states(2, 30, 9)
    t1, t2 = st2["q"][:, 0], st2["q"][:, 0] + st2["q"][:, 1]
    height = 0.25 * 2 * np.sin(t1) + 0.25 * (2 * np.sin(t1) + 2 * np.sin(t2))
    printed = lit.eq36_potential_energy(c2, st2["q"])
    assert _rel(printed, -g * height) < 1e-13
    assert _rel(lit.eq36_potential_energy(c2, st2["q"], sign=1.0), PinocchioReference(c2).potential_energy(st2["q"])) < TOL


# ---------------------------------------------------------------- literal forms against Pinocchio

HOLD = [("20", "as printed"), ("23", "as printed"), ("24", "corrected"), ("25", "as printed"),
        ("26", "corrected"), ("27", "as printed"), ("32", "corrected"), ("33", "as printed"),
        ("34", "as printed"), ("35", "as printed"), ("36-37", "corrected"), ("39", "as printed"),
        ("40", "as printed"), ("41", "as printed"), ("A4", "as printed"), ("A9", "as printed"),
        ("42", "corrected"), ("43/46", "as printed"), ("44", "as printed"), ("45", "as printed"),
        ("47", "corrected"), ("48", "corrected"), ("49", "corrected"), ("52", "corrected"),
        ("53", "corrected"), ("54", "corrected"), ("55", "corrected"), ("56", "corrected"), ("57", "as printed")]
FAIL = [("36-37", "as printed"), ("42", "as printed"), ("54", "as printed"), ("56", "as printed"),
        ("26", "as printed (reading: the trailing thetadot kept)"),
        ("32", "as printed (reading: I the inertia tensor about the centre of mass)")]


@pytest.mark.parametrize("name", ["paper_1dof", "paper_2dof", "ur5", "panda"])
def test_literal_forms_hold_or_fail(contexts, name):
    ctx = contexts[name]
    for eq, form in HOLD:
        row = V.evaluate(V.find_check(eq, form), ctx)
        assert row["verdict"] == "holds", (eq, form, name, row["max_rel_error"])
    for eq, form in FAIL:
        row = V.evaluate(V.find_check(eq, form), ctx)
        assert row["verdict"] == "fails", (eq, form, name, row["max_rel_error"])
        assert row["max_rel_error"] > 1e-3


def test_n_inverse_undefined_for_point_masses(contexts):
    for name in ("paper_1dof", "paper_2dof"):
        ctx = contexts[name]
        with pytest.raises(lit.Undefined, match="rank 3"):
            lit.eq47_dH_dtheta(ctx.chain, ctx.q, ctx.p, inverse="inv")
        assert V.evaluate(V.find_check("48", "as printed (N_i^-1 P_i)"), ctx)["verdict"] == "undefined"
    ctx = contexts["ur5"]   # full-rank link inertias: N_i^-1 P_i = V_i
    a = lit.eq48_momentum_rate(ctx.chain, ctx.q, ctx.p, ctx.tau, inverse="inv")
    assert _rel(a, ctx.pdot(ctx.tau)) < TOL


def test_examples_1dof_2dof(contexts):
    one, two = contexts["paper_1dof"], contexts["paper_2dof"]
    for eq, form, want in [("58", "corrected", "holds"), ("59", "as printed", "holds"), ("60", "as printed", "holds"),
                           ("61", "as printed", "holds"), ("62", "as printed", "holds"), ("63", "as printed", "fails"),
                           ("64", "as printed", "fails"), ("64", "corrected", "holds")]:
        assert V.evaluate(V.find_check(eq, form), one)["verdict"] == want, (eq, form)
    for eq, form, want in [("65", "corrected", "holds"), ("66", "corrected", "holds"), ("67", "as printed", "holds"),
                           ("68", "as printed", "holds"), ("70", "as printed", "holds"), ("71", "as printed", "fails"),
                           ("71", "corrected", "holds"), ("65", "as printed (N_i^-1 P_i)", "undefined")]:
        assert V.evaluate(V.find_check(eq, form), two)["verdict"] == want, (eq, form)


def test_sum_grouping_of_the_control_laws(contexts):
    """Eq. 49 read with eq. 47's grouping doubles gravity instead of cancelling it (a real arm)."""
    ctx = contexts["ur5"]
    good = V.evaluate(V.find_check("49", LAW_FORMS[0][2]), ctx)
    bad = V.evaluate(V.find_check("49", LAW_FORMS[1][2]), ctx)
    assert good["verdict"] == "holds"
    assert bad["verdict"] == "fails"
    # The difference of the two torques is exactly twice the gravity torque g(q) (hand algebra).
    t_good = lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, 1.0, 10.0, grouping="separate")
    t_bad = lit.eq49_torque(ctx.chain, ctx.q, ctx.p, ctx.theta_d, ctx.p_d, 1.0, 10.0, grouping="one_sum")
    assert _rel(t_good - t_bad, 2 * ctx.pin["g"]) < TOL


# ---------------------------------------------------------------- random trees (hypothesis)

@settings(deadline=None, max_examples=12)
@given(text=urdf_trees(max_joints=5), seed=st.integers(0, 2**16))
def test_literal_dynamics_on_random_trees(text, seed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ps.load_urdf(text)
    st_ = draw_states(chain.dof, 4, seed)
    ref = PinocchioReference(chain)
    q, v, a = st_["q"], st_["v"], st_["a"]
    scale = max(float(np.max(np.abs(ref.mass_matrix(q)))), 1e-300)
    J = ref.space_jacobian(q)
    assert np.max(np.abs(lit.eq26_current_screws(chain, q) - np.swapaxes(J, -1, -2))) < TOL
    tau = ref.inverse_dynamics(q, v, a)
    assert np.max(np.abs(lit.eq41_torques(chain, q, v, a) - tau)) / max(np.max(np.abs(tau)), scale) < TOL
    assert np.max(np.abs(lit.eq35_kinetic_energy(chain, q, v) - ref.kinetic_energy(q, v))) / scale < TOL
    singular = np.any(np.linalg.matrix_rank(chain.home_inertias) < 6)
    if chain.singular_joints:
        return
    p = ref.momentum(q, v)
    pdot = ref.momentum_rate(q, p, st_["tau"])
    assert np.max(np.abs(lit.eq48_momentum_rate(chain, q, p, st_["tau"], inverse="twist") - pdot)) / scale < 1e-8
    if singular:
        with pytest.raises(lit.Undefined):
            lit.eq48_momentum_rate(chain, q, p, st_["tau"], inverse="inv")


def test_random_tree_generator_is_reproducible():
    assert V.random_tree_urdf(1, 0) == V.random_tree_urdf(1, 0)
    assert V.random_tree_urdf(1, 0) != V.random_tree_urdf(1, 1)
    c = V.load_paper_robot("random_tree_2", 0)
    assert c.dof == 7
    assert not c.is_serial
    assert math.isfinite(float(c.masses.sum()))


def test_eq38_euler_lagrange_of_the_printed_and_corrected_lagrangian(robots):
    """Eq. 38 with the printed L gives M a + C v - g (gravity flipped); with g~ = (+g e2; 0) it is RNEA."""
    chain = robots["paper_2dof"]
    st = draw_states(chain.dof, 5, 11)
    q, v, a = st["q"], st["v"], st["a"]
    M, C, g = ps.mass_matrix(chain, q), ps.coriolis_matrix(chain, q, v), ps.gravity_torque(chain, q)
    base = (M @ a[..., None])[..., 0] + (C @ v[..., None])[..., 0]
    scale = np.abs(base).max() + np.abs(g).max()
    np.testing.assert_allclose(lit.eq38_torques(chain, q, v, a, sign=1.0), base + g, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(lit.eq38_torques(chain, q, v, a), base - g, rtol=0, atol=1e-9 * scale)


def test_eq21_22_rotor_identity():
    """d/dt(R) R~ + R d/dt(R~) = 0 for any angle (eq. 21); at R = 1 the terms are -/+ thetadot/2 L (eq. 22)."""
    rng = np.random.default_rng(5)
    axes = rng.standard_normal((3, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    th, td = rng.uniform(-np.pi, np.pi, (4, 3)), rng.standard_normal((4, 3))
    np.testing.assert_allclose(lit.eq21_sum(axes, th, td), 0.0, atol=1e-15)
    d1, d2 = lit.rotor_rates(axes, np.zeros_like(th), td)
    t1, t2 = lit.eq22_terms(axes, td, printed=False)
    np.testing.assert_allclose(d1, t1, atol=1e-15)
    np.testing.assert_allclose(d2, t2, atol=1e-15)
    p1, _ = lit.eq22_terms(axes, td)
    assert np.abs(p1 - d1).max() > 0.5 * np.abs(td).max()      # the printed term is not d/dt(R) R~
