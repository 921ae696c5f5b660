"""The frame and centroidal mix-ups: each planted in an implementation of its own, named first by the diagnosis.

Every implementation below is phasescrew's engine with one mix-up built in, written here from the definitions
(rotations, cross products, the base's velocity maps), not with the diagnosis's transforms; the diagnosis
(run by :func:`phasescrew.validate` on the values it already has) must name that mix-up's catalogue id first,
as an explanation, for every failing quantity.
"""

from __future__ import annotations

import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.reference.quantities import CENTROIDAL_NAMES, FRAME_NAMES, VALUE_FUNCTIONS

SAMPLES = 8
SWAP = np.r_[3:6, 0:3]
MOMENTUM = ("centroidal_momentum_matrix", "centroidal_momentum", "centroidal_momentum_rate")


@pytest.fixture(scope="module")
def ur5():
    return ps.load_robot("ur5")


@pytest.fixture(scope="module")
def solo12():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        return ps.load_robot("solo12", floating_base=True)


def _engine(**overrides):
    return types.SimpleNamespace(**{k: overrides.get(k, getattr(engine, k)) for k in VALUE_FUNCTIONS})


def _base_pose(q):
    x, y, z, w = (q[..., 3 + i] for i in range(4))
    n = np.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                  np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                  np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)
    return R, q[..., :3]


def _top(report, quantities):
    """``{quantity: (hypothesis, explains)}`` of the failing ones among ``quantities``."""
    return {k: (report.quantities[k].diagnosis[0]["hypothesis"], report.quantities[k].diagnosis[0]["explains"])
            for k in quantities if report.quantities[k].status.value == "failed"}


def _check(chain, impl, quantities, expected, must_fail):
    r = ps.validate(chain, implementation=impl, quantities=quantities, samples=SAMPLES, seed=3)
    top = _top(r, quantities)
    assert set(must_fail) <= set(top), (sorted(top), r.failed)
    assert all(v == (expected, True) for v in top.values()), {k: v for k, v in top.items() if v != (expected, True)}
    return r


def test_world_given_for_local_world_aligned_is_named_frame_reference(ur5):
    def jac(chain, q, frame, reference="LOCAL"):
        return engine.frame_jacobian(chain, q, frame, "WORLD" if str(reference).upper() == "LOCAL_WORLD_ALIGNED"
                                     else reference)

    def vel(chain, q, v, frame, reference="LOCAL"):
        return engine.frame_velocity(chain, q, v, frame, "WORLD" if str(reference).upper() == "LOCAL_WORLD_ALIGNED"
                                     else reference)
    names = [n for n in FRAME_NAMES if n.startswith(("frame_jacobian_l", "frame_jacobian_w", "frame_velocity"))]
    _check(ur5, _engine(frame_jacobian=jac, frame_velocity=vel), names, "frame_reference",
           ["frame_jacobian_local_world_aligned", "frame_velocity_local_world_aligned"])


def test_local_given_for_world_is_named_frame_reference(solo12):
    def acc(chain, q, v, a, frame, reference="LOCAL", kind="spatial"):
        return engine.frame_acceleration(chain, q, v, a, frame, "LOCAL" if str(reference).upper() == "WORLD"
                                         else reference, kind)
    names = [n for n in FRAME_NAMES if "acceleration" in n]
    _check(solo12, _engine(frame_acceleration=acc), names, "frame_reference",
           ["frame_acceleration_world", "frame_classical_acceleration_world"])


def test_linear_first_vectors_are_named_spatial_order(ur5):
    def vel(chain, q, v, frame, reference="LOCAL"):
        return engine.frame_velocity(chain, q, v, frame, reference)[..., SWAP]

    def jac(chain, q, frame, reference="LOCAL"):
        return engine.frame_jacobian(chain, q, frame, reference)[..., SWAP, :]
    names = [n for n in FRAME_NAMES if n.startswith(("frame_velocity", "frame_jacobian_l", "frame_jacobian_w"))]
    _check(ur5, _engine(frame_velocity=vel, frame_jacobian=jac), names, "spatial_order", names)


def test_classical_for_spatial_is_named_acceleration_kind(ur5):
    def acc(chain, q, v, a, frame, reference="LOCAL", kind="spatial"):
        return engine.frame_acceleration(chain, q, v, a, frame, reference, "classical")
    names = [n for n in FRAME_NAMES if n.startswith("frame_acceleration")]
    _check(ur5, _engine(frame_acceleration=acc), names, "acceleration_kind", ["frame_acceleration_world"])


def test_the_spatial_drift_for_jdot_v_is_named_jdot_v(ur5):
    def jdv(chain, q, v, frame, reference="LOCAL"):
        return engine.frame_acceleration(chain, q, v, np.zeros_like(v), frame, reference, "spatial")
    names = [n for n in FRAME_NAMES if n.startswith("frame_jacobian_dot_v")]
    _check(ur5, _engine(frame_jacobian_dot_v=jdv), names, "jdot_v", ["frame_jacobian_dot_v_local_world_aligned"])


def test_the_centre_of_mass_in_the_base_frame_is_named_com_convention(solo12):
    def com(chain, q):
        R, p = _base_pose(q)
        return np.einsum("...ji,...j->...i", R, engine.center_of_mass(chain, q) - p)
    _check(solo12, _engine(center_of_mass=com), ["center_of_mass"], "com_convention", ["center_of_mass"])


def test_the_links_fixed_to_the_world_counted_in_the_centre_of_mass_is_named_com_convention(ur5):
    # ur5's base_link (4 kg) is fixed to the world: Pinocchio's centre of mass leaves it out
    m = float(np.sum(ur5.masses))
    f = ur5.frame_names.index("base_link")
    c_base = ur5.frame_placements[f][:3, 3] + ur5.frame_placements[f][:3, :3] @ np.zeros(3)

    def com(chain, q):
        return (m * engine.center_of_mass(chain, q) + 4.0 * c_base) / (m + 4.0)

    def jcom(chain, q):
        return m / (m + 4.0) * engine.com_jacobian(chain, q)
    _check(ur5, _engine(center_of_mass=com, com_jacobian=jcom), ["center_of_mass", "com_jacobian"], "com_convention",
           ["center_of_mass", "com_jacobian"])


def test_the_momentum_about_the_world_origin_is_named_momentum_point(ur5):
    def about_origin(function):
        def wrapped(chain, q, *rest):
            x = np.array(function(chain, q, *rest))
            c = engine.center_of_mass(chain, q)
            x[..., :3] += np.cross(c, x[..., 3:])
            return x
        return wrapped
    _check(ur5, _engine(centroidal_momentum=about_origin(engine.centroidal_momentum),
                        centroidal_momentum_rate=about_origin(engine.centroidal_momentum_rate)),
           list(MOMENTUM), "momentum_point", ["centroidal_momentum", "centroidal_momentum_rate"])


def test_mixed_base_velocities_are_named_velocity_representation(solo12):
    def T(q):          # body twist = T nu for nu = (w_world; dp/dt), both in world axes
        R, _ = _base_pose(q)
        out = np.zeros(q.shape[:-1] + (solo12.nv, solo12.nv))
        out[..., range(6, solo12.nv), range(6, solo12.nv)] = 1.0
        Rt = np.swapaxes(R, -1, -2)
        out[..., :3, :3] = Rt
        out[..., 3:6, 3:6] = Rt
        return out

    def jac(chain, q, frame, reference="LOCAL"):
        return engine.frame_jacobian(chain, q, frame, reference) @ T(q)

    def jcom(chain, q):
        return engine.com_jacobian(chain, q) @ T(q)

    def ag(chain, q):
        return engine.centroidal_momentum_matrix(chain, q) @ T(q)
    names = ["frame_jacobian_local", "frame_jacobian_world", "frame_jacobian_local_world_aligned", "com_jacobian",
             "centroidal_momentum_matrix"]
    _check(solo12, _engine(frame_jacobian=jac, com_jacobian=jcom, centroidal_momentum_matrix=ag), names,
           "velocity_representation", names)


def test_the_engine_itself_passes_every_frame_and_centroidal_quantity_on_a_free_base(solo12):
    r = ps.validate(solo12, quantities=FRAME_NAMES + CENTROIDAL_NAMES, samples=SAMPLES, seed=3)
    assert r.passed, r.failed
    assert r.settings["frames"] == list(solo12.default_frames)
    assert r.quantities["frame_poses"].max_rotation_error <= 1e-12


def test_a_frame_jacobian_off_by_one_percent_is_not_explained_by_a_frame_reading(ur5):
    def jac(chain, q, frame, reference="LOCAL"):
        return 1.01 * engine.frame_jacobian(chain, q, frame, reference)
    names = ["frame_jacobian_local", "frame_jacobian_world", "frame_jacobian_local_world_aligned"]
    r = ps.validate(ur5, implementation=_engine(frame_jacobian=jac), quantities=names, samples=SAMPLES, seed=3)
    for k in names:
        top = r.quantities[k].diagnosis[0]
        assert r.quantities[k].status.value == "failed", (k, top)
        assert not top["explains"], (k, top)
