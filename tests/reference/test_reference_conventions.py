"""The reference layer's conventions (``phasescrew.reference.conventions``): the identities of the conversions.

Oracles: Pinocchio's own ``neutral`` configuration, the algebra of the coupling matrix ``S`` (``pin_v = S v``)
and of permutations, the unit circle. Two seeded random robots: a tree of revolute, continuous, prismatic,
planar and floating joints, and one with coupled mimic joints.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import PinocchioError
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference import PinocchioReference
from phasescrew.reference.conventions import SWAP, Conventions
from phasescrew.reference.metrics import draw_states

MIXED = random_urdf(NumpyDraw(np.random.default_rng(4)), 8, joint_types=("revolute", "continuous", "prismatic",
                    "planar", "floating"), massive_root=True)
MIMIC = random_urdf(NumpyDraw(np.random.default_rng(7)), 6, serial=False, mimic=0.5,
                    joint_types=("revolute", "continuous", "prismatic"))


@pytest.fixture(scope="module")
def mixed() -> PinocchioReference:
    ref = PinocchioReference(ps.load_urdf(MIXED, floating_base=True))
    assert {"continuous", "planar", "floating"} <= set(ref.chain.joint_types)
    assert not ref.coupled
    return ref


@pytest.fixture(scope="module")
def mimic() -> PinocchioReference:
    ref = PinocchioReference(ps.load_urdf(MIMIC, mimic=True))
    assert ref.coupled
    assert ref.model.nv > ref.chain.nv
    return ref


def _coupling(ref: PinocchioReference) -> np.ndarray:
    """``S`` ``(model.nv, nv)`` as the columns ``to_pin_v(e_c)``."""
    return ref.to_pin_v(np.eye(ref.chain.nv)).T


def test_neutral_is_pinocchios_neutral_configuration(mixed):
    assert np.array_equal(mixed.to_pin_q(mixed.neutral()), mixed.pin.neutral(mixed.model))


def test_continuous_and_planar_angles_become_unit_cos_sin_pairs_and_quaternions_are_normalised(mixed):
    c, conv = mixed.chain, mixed.conventions
    q = draw_states(c, 5, 11)["q"]
    for j, t in enumerate(c.joint_types):
        if t == "floating":
            q[:, c.q_index[j] + 3:c.q_index[j] + 7] *= 3.0          # not unit
    qp = conv.to_pin_q(q)
    for j, t in enumerate(c.joint_types):
        iq, qi = conv.pin_q[j], c.q_index[j]
        if t in ("continuous", "planar"):
            k, angle = (iq, qi) if t == "continuous" else (iq + 2, qi + 2)
            np.testing.assert_allclose(np.hypot(qp[:, k], qp[:, k + 1]), 1.0, rtol=0, atol=1e-15)
            np.testing.assert_allclose(np.arctan2(qp[:, k + 1], qp[:, k]), q[:, angle], rtol=0, atol=4e-15)
        elif t == "floating":
            np.testing.assert_allclose(np.linalg.norm(qp[:, iq + 3:iq + 7], axis=1), 1.0, rtol=0, atol=1e-15)


def test_without_mimic_joints_the_conversions_are_a_permutation_and_round_trip_exactly(mixed):
    conv = mixed.conventions
    n = mixed.chain.nv
    P = _coupling(mixed)
    assert conv.S is None
    assert P.shape == (n, n)
    assert np.array_equal(P.T @ P, np.eye(n))
    assert np.array_equal(np.sort(conv.perm), np.arange(n))
    rng = np.random.default_rng(3)
    v, Y, J = rng.standard_normal((4, n)), rng.standard_normal((4, n, n)), rng.standard_normal((4, 6, n))
    assert np.array_equal(conv.from_pin_vec(conv.to_pin_v(v)), v)
    assert np.array_equal(conv.from_pin_mat(P @ Y @ P.T), Y)               # S^T (S Y S^T) S = Y
    assert np.array_equal(conv.from_pin_jacobian((J @ P.T)[:, SWAP]), J)    # rows swapped back, columns S^T


def test_a_floating_joints_velocity_is_reordered_from_linear_first_to_angular_first(mixed):
    c, conv = mixed.chain, mixed.conventions
    for j in (j for j, t in enumerate(c.joint_types) if t == "floating"):
        vi, pv = c.v_index[j], conv.pin_v[j]
        assert list(conv.perm[vi:vi + 6]) == [pv + 3, pv + 4, pv + 5, pv, pv + 1, pv + 2]


def test_coupling_matrix_has_one_entry_per_row_the_multiplier_on_mimic_rows(mimic):
    c, conv = mimic.chain, mimic.conventions
    S = conv.S
    assert S is not None
    assert np.array_equal(S, _coupling(mimic))
    assert np.array_equal(np.count_nonzero(S, axis=1), np.ones(mimic.model.nv, dtype=int))
    expected = np.ones(c.nv)                                                # S^T S: 1 + the mimics' multipliers^2
    for j, m in enumerate(c.mimic_master):
        if m >= 0:
            assert S[conv.pin_v[j], c.v_index[m]] == c.mimic_multiplier[j]
            expected[c.v_index[m]] += c.mimic_multiplier[j] ** 2
    np.testing.assert_allclose(S.T @ S, np.diag(expected), rtol=1e-15, atol=0)


def test_coupled_matrix_and_jacobian_conversions_are_the_pullbacks_by_to_pin_v(mimic):
    conv, n, N = mimic.conventions, mimic.chain.nv, mimic.model.nv
    rng = np.random.default_rng(5)
    v, w = rng.standard_normal((2, 4, n))
    X, J = rng.standard_normal((4, N, N)), rng.standard_normal((4, 6, N))
    lhs = np.einsum("bi,bij,bj->b", v, conv.from_pin_mat(X), w)
    rhs = np.einsum("bi,bij,bj->b", conv.to_pin_v(v), X, conv.to_pin_v(w))
    np.testing.assert_allclose(lhs, rhs, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(np.einsum("bij,bj->bi", conv.from_pin_jacobian(J), v),
                               np.einsum("bij,bj->bi", J, conv.to_pin_v(v))[:, SWAP], rtol=1e-13, atol=1e-13)


def test_coupled_mimic_positions_are_multiplier_times_master_plus_offset(mimic):
    c, conv = mimic.chain, mimic.conventions
    q = draw_states(c, 3, 2)["q"]
    qp = conv.to_pin_q(q)
    for j, m in enumerate(c.mimic_master):
        if m >= 0 and c.joint_types[j] != "continuous":
            assert np.array_equal(qp[:, conv.pin_q[j]], c.mimic_multiplier[j] * q[:, c.q_index[m]] + c.mimic_offset[j])


def test_a_model_with_other_joint_names_is_refused_naming_both_sets(mixed):
    other = ps.load_urdf(MIXED.replace('name="joint3"', 'name="renamed3"'), floating_base=True)
    with pytest.raises(PinocchioError, match="renamed3"):
        Conventions.from_model(other, mixed.model)


def test_conventions_are_frozen_and_their_index_arrays_read_only(mixed):
    conv = mixed.conventions
    with pytest.raises(dataclasses.FrozenInstanceError):
        conv.perm = np.arange(3)  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        conv.perm[0] = 0
    assert mixed.perm is conv.perm
    assert mixed.joint_id is conv.joint_id


def test_from_pin_q_inverts_to_pin_q_on_pinocchios_random_configurations(mixed):
    """Pinocchio's own random configurations (unit pairs, unit quaternions) come back through ours unchanged."""
    pin, model = mixed.pin, mixed.model
    np.random.seed(11)                                      # pin.randomConfiguration draws from numpy's global state
    lower, upper = -np.ones(model.nq), np.ones(model.nq)
    qp = np.stack([pin.randomConfiguration(model, lower, upper) for _ in range(5)])
    back = mixed.conventions.from_pin_q(qp)
    assert back.shape == (5, mixed.chain.nq)
    assert np.allclose(mixed.to_pin_q(back), qp, rtol=0, atol=1e-15)
