"""The reduction's edits on random trees, against Pinocchio: merging a fixed body changes no dynamics, freezing a
joint at 0 is the original with that coordinate held at 0, round trips of the written numbers and frames."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import URDFWarning
from phasescrew.model.frames import rpy_matrix
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reduce.document import Document, matrix_rpy, number_text
from phasescrew.reduce.edits import Edit, apply, candidates, ladder, rungs
from phasescrew.reference import PinocchioReference

SEEDS = (1, 3, 7)          # draws with fixed joints among their six


def _chain(text: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        return ps.load_urdf(text)


def _tree(seed: int) -> str:
    return random_urdf(NumpyDraw(np.random.default_rng(seed)), 6, serial=False)


def _dynamics(text: str, q: np.ndarray, names) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's M and g with the coordinates in the order ``names``."""
    chain = _chain(text)
    perm = [chain.joint_names.index(n) for n in names]
    qq = np.zeros((q.shape[0], chain.dof))
    qq[:, perm] = q
    ref = PinocchioReference(chain)
    M, g = ref.mass_matrix(qq), ref.gravity_torque(qq)
    return M[:, perm][:, :, perm], g[:, perm]


@pytest.mark.parametrize("seed", SEEDS)
def test_merging_a_fixed_body_leaves_the_dynamics_unchanged(seed):
    text = Document(_tree(seed)).text()
    doc = Document(text)
    fixed = doc.fixed_joints()
    if not fixed:
        pytest.skip("this draw has no fixed joint")
    names = list(_chain(text).joint_names)
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (4, len(names)))
    M0, g0 = _dynamics(text, q, names)
    for joint in candidates(doc, "merge"):
        apply(doc, [joint])
    assert not doc.fixed_joints()
    assert doc.counts()[0] == Document(text).counts()[0] - len(fixed)
    M1, g1 = _dynamics(doc.text(), q, names)
    assert np.max(np.abs(M1 - M0)) <= 1e-12 * np.max(np.abs(M0))
    assert np.max(np.abs(g1 - g0)) <= 1e-12 * max(1.0, np.max(np.abs(g0)))


@pytest.mark.parametrize("seed", SEEDS)
def test_freezing_a_joint_is_the_original_with_that_coordinate_at_zero(seed):
    text = Document(_tree(seed)).text()
    names = list(_chain(text).joint_names)
    if len(names) < 2:
        pytest.skip("one moving joint")
    frozen = names[len(names) // 2]
    doc = Document(text)
    apply(doc, [Edit("freeze", frozen)])
    rest = [n for n in names if n != frozen]
    q = np.random.default_rng(seed).uniform(-np.pi, np.pi, (4, len(rest)))
    full = np.zeros((4, len(names)))
    full[:, [names.index(n) for n in rest]] = q
    M0, g0 = _dynamics(text, full, names)
    keep = [names.index(n) for n in rest]
    M1, g1 = _dynamics(doc.text(), q, rest)
    assert np.max(np.abs(M1 - M0[:, keep][:, :, keep])) <= 1e-12 * np.max(np.abs(M0))
    assert np.max(np.abs(g1 - g0[:, keep])) <= 1e-12 * max(1.0, np.max(np.abs(g0)))


def test_dropping_elements_and_limits_leaves_pinocchios_dynamics_unchanged():
    text = _tree(5).replace("</robot>", '<material name="red"><color rgba="1 0 0 1"/></material>'
                                        '<gazebo reference="link1"/></robot>')
    doc = Document(text)
    apply(doc, candidates(doc, "drop"))
    out = doc.text()
    assert "<material" not in out
    assert "<gazebo" not in out
    names = list(_chain(text).joint_names)
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (3, len(names)))
    (M0, g0), (M1, g1) = _dynamics(text, q, names), _dynamics(out, q, names)
    assert np.array_equal(M0, M1)
    assert np.array_equal(g0, g1)


def test_rpy_of_a_rotation_matrix_reads_back_as_the_same_rotation():
    rng = np.random.default_rng(0)
    for rpy in list(rng.uniform(-math.pi, math.pi, (50, 3))) + [np.array([0.3, math.pi / 2, -1.0]),
                                                                np.array([0.2, -math.pi / 2, 0.7])]:
        R = rpy_matrix(rpy)
        assert np.max(np.abs(rpy_matrix(matrix_rpy(R)) - R)) <= 1e-12


def test_numbers_are_written_in_their_shortest_form_and_read_back_the_same():
    rng = np.random.default_rng(1)
    for x in list(rng.normal(size=50) * 10.0 ** rng.integers(-8, 8, 50)) + [0.0, -0.0, 1.0, -3.0, 0.1]:
        assert float(number_text(x)) == x
    assert number_text(1.0) == "1"
    assert number_text(-0.0) == "0"
    assert number_text(0.25) == "0.25"


def test_the_ladders_offer_round_values_simplest_first():
    assert ladder(0.0347, "length") == [0.0, 0.03, 0.035]
    assert ladder(1.571, "angle")[:2] == [0.0, math.pi / 2]
    assert ladder(2.7, "mass") == [1.0, 3.0]
    assert ladder(0.0123, "moment") == [0.01, 0.012]
    assert ladder(0.0, "product") == []


def _rank(x: float, kind: str) -> int:
    steps = rungs(x, kind)
    return next((i for i, v in enumerate(steps) if v == x), len(steps))


@pytest.mark.parametrize("kind", ["length", "angle", "mass", "moment", "product"])
def test_a_round_value_is_offered_only_simpler_ones_so_the_passes_cannot_cycle(kind):
    rng = np.random.default_rng(2)
    for x in rng.uniform(-4, 4, 40) * 10.0 ** rng.integers(-4, 2, 40):
        x = abs(x) if kind in ("mass", "moment") else x
        offered = ladder(x, kind)
        for v in offered:                      # its own rank (first rung equal to it) is below x's: no cycle
            assert _rank(v, kind) < _rank(x, kind), (x, v)
    assert ladder(math.pi / 2, "angle") == [0.0]
