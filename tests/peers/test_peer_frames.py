"""The peers' frames, centre of mass and centroidal momentum, as their users get them, against Pinocchio.

First the conversions the adapters share (:mod:`phasescrew.peers._frames`): fed phasescrew's own world-aligned
Jacobian, pose and classical drift, they must give the engine's LOCAL and WORLD values, which the engine computes
on another path. Then each installed peer on ur5 (fixed base) and solo12 (free base), a few states: what agrees,
and what differs with the diagnosis that explains it (the links welded to the world counted in the centre of mass;
PyBullet's single-precision poses).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.compare.protocol import provided
from phasescrew.peers._frames import acceleration_in_reference, drift_in_reference, in_reference
from phasescrew.peers._frames import drift_to_world_aligned, to_world_aligned
from phasescrew.reference.metrics import draw_states
from phasescrew.reference.quantities import CENTROIDAL_NAMES, FRAME_NAMES

from peer_cases import adapter

REFS = ("LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED")
SAMPLES = 2


@pytest.fixture(scope="module")
def solo12():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        return ps.load_robot("solo12", floating_base=True)


def test_the_shared_conversions_give_the_engines_local_and_world_values(solo12):
    s = draw_states(solo12, 3, 5)
    for b in range(3):
        q, v, a = s["q"][b], s["v"][b], s["a"][b]
        for frame in ("FL_FOOT", "base_link"):
            H = engine.frame_poses(solo12, q, frame)
            J = engine.frame_jacobian(solo12, q, frame, "LOCAL_WORLD_ALIGNED")
            d = engine.frame_jacobian_dot_v(solo12, q, v, frame, "LOCAL_WORLD_ALIGNED")
            for ref in REFS:
                Jr = engine.frame_jacobian(solo12, q, frame, ref)
                np.testing.assert_allclose(in_reference(ref, H, J), Jr, atol=1e-12)
                np.testing.assert_allclose(to_world_aligned(ref, H, Jr), J, atol=1e-12)
                dr = engine.frame_jacobian_dot_v(solo12, q, v, frame, ref)
                np.testing.assert_allclose(drift_in_reference(ref, H, J @ v, d), dr, atol=1e-12)
                np.testing.assert_allclose(drift_to_world_aligned(ref, H, J @ v, dr), d, atol=1e-12)
                for kind in ("spatial", "classical"):
                    np.testing.assert_allclose(acceleration_in_reference(ref, kind, H, J, d, v, a),
                                               engine.frame_acceleration(solo12, q, v, a, frame, ref, kind),
                                               atol=1e-12)


def _report(peer: str, robot: str, frames=None, floating_base=False):
    module = adapter(peer)
    names = [k for k in FRAME_NAMES + CENTROIDAL_NAMES if k in provided(module)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.validate(robot, implementation=module, quantities=names, samples=SAMPLES, seed=2, frames=frames,
                           floating_base=floating_base), names


def _status(report, names):
    return {k: report.quantities[k].status.value for k in names}


@pytest.mark.parametrize("peer", ["drake", "idyntree", "adam"])
def test_frames_agree_and_the_welded_links_in_the_centre_of_mass_are_named(peer):
    r, names = _report(peer, "ur5")
    frames = [k for k in names if k in FRAME_NAMES]
    assert frames
    assert all(r.quantities[k].status.value == "passed" for k in frames), _status(r, frames)
    com = [k for k in names if k not in FRAME_NAMES]
    assert "center_of_mass" in com
    for k in com:            # ur5's base_link (4 kg) is welded to the world: the peer counts it, Pinocchio does not
        q = r.quantities[k]
        assert q.status.value == "failed"
        assert q.diagnosis[0]["hypothesis"] == "com_convention"
        assert q.diagnosis[0]["explains"]
        assert q.diagnosis[0]["target"] == "base_link"


def test_pybullets_world_aligned_jacobian_is_exact_and_its_single_precision_poses_are_named():
    r, names = _report("pybullet", "ur5")
    assert r.quantities["frame_jacobian_local_world_aligned"].status.value == "passed"
    poses = r.quantities["frame_poses"]
    assert poses.status.value == "failed"
    assert 1e-9 < poses.max_rel_error < 1e-6
    assert poses.diagnosis[0]["hypothesis"] == "precision"
    assert poses.diagnosis[0]["explains"]


def test_mujoco_skips_the_links_it_fuses_and_agrees_on_its_bodies():
    r, names = _report("mujoco", "panda")
    assert r.quantities["frame_jacobian_local"].status.value == "skipped"
    assert "fused link 'panda_hand_tcp'" in r.quantities["frame_jacobian_local"].reason
    r, names = _report("mujoco", "panda", frames=["panda_link0", "panda_link7", "panda_rightfinger"])
    assert all(v == "passed" for v in _status(r, names).values()), _status(r, names)


@pytest.mark.parametrize("peer", ["drake", "mujoco", "idyntree"])
def test_every_frame_and_centroidal_quantity_agrees_on_a_free_base(peer):
    frames = ["base_link", "FL_LOWER_LEG"] if peer == "mujoco" else None       # MuJoCo fuses the feet
    r, names = _report(peer, "solo12", frames=frames, floating_base=True)
    assert all(v == "passed" for v in _status(r, names).values()), _status(r, names)
