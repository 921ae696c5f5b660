"""Frames and the centroidal momentum: a ladder of oracles, then Pinocchio.

1. identities between algorithms computed on separate paths: ``J v`` is the frame twist (and the world twist
   is :func:`~phasescrew.link_twists`'s); ``Jdot v`` is the rate of ``J`` along the motion, times ``v`` (central
   differences along ``integrate``); the classical acceleration is the spatial one plus ``omega x v``;
   ``A_G v`` is the momentum about the centre of mass (eq. 33's total momentum moved there); the centre of mass
   Jacobian is ``A_G``'s linear rows over the mass; on a free base with no joint torque the centroidal
   momentum's rate is gravity's wrench at ``a = FD(q, v, 0)``; the centroidal derivatives are the differences
   of ``h_G`` and its rate;
2. both backends agree (mimic, free base included) and take their arguments as documented;
3. Pinocchio (the one reference path) on a few robots (fixed, free, mimic) and on random trees with every joint
   type, within 1e-9 relative, rotations within 1e-12 rad. Every example-robot-data robot: ``tools/frames_sweep.py``
   and the ``slow`` test of ``tests/engine/test_frames_sweep.py``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings

import phasescrew as ps
from phasescrew.compare.poses import rotation_angles
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import BY_NAME, CENTROIDAL_NAMES, FRAME_NAMES
from phasescrew.testing.strategies import ALL_JOINT_TYPES, chains

REFS = ("LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED")
TOL = 1e-9


def _load(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        return ps.load_robot(name, **kw)


@pytest.fixture(scope="module", params=[("ur5", {}), ("solo12", {"floating_base": True}), ("panda", {"mimic": True})],
                ids=["ur5", "solo12-free", "panda-mimic"])
def case(request):
    name, kw = request.param
    chain = _load(name, **kw)
    return chain, draw_states(chain, 6, 11)


# --------------------------------------------------------------------------- 1. identities

def test_the_jacobian_times_v_is_the_frame_twist_and_the_world_twist_is_link_twists(case):
    chain, s = case
    q, v = s["q"], s["v"]
    frames = list(chain.default_frames)
    for ref in REFS:
        J = ps.frame_jacobian(chain, q, frames, ref)
        np.testing.assert_allclose(np.einsum("bfij,bj->bfi", J, v), ps.frame_velocity(chain, q, v, frames, ref),
                                   rtol=0, atol=1e-12 * max(1.0, np.abs(J).max()))
    body = [chain.frame_bodies[chain.frame_index(f)] for f in frames]
    twists = ps.link_twists(chain, q, v)
    world = ps.frame_velocity(chain, q, v, frames, "WORLD")
    for i, j in enumerate(body):
        expected = np.zeros_like(world[:, i]) if j < 0 else twists[:, j]
        np.testing.assert_allclose(world[:, i], expected, rtol=0, atol=1e-10 * max(1.0, np.abs(twists).max()))


def test_jdot_v_is_the_rate_of_the_jacobian_along_the_motion_times_v(case):
    chain, s = case
    q, v = s["q"][:3], s["v"][:3]
    frames = list(chain.default_frames)
    h = 1e-5
    for ref in REFS:
        Jp = ps.frame_jacobian(chain, ps.integrate(chain, q, h * v), frames, ref)
        Jm = ps.frame_jacobian(chain, ps.integrate(chain, q, -h * v), frames, ref)
        fd = np.einsum("bfij,bj->bfi", (Jp - Jm) / (2 * h), v)
        ours = ps.frame_jacobian_dot_v(chain, q, v, frames, ref)
        assert np.abs(ours - fd).max() <= 1e-6 * max(1.0, np.abs(ours).max()), ref


def test_the_classical_acceleration_is_the_spatial_one_plus_omega_cross_v_and_jdot_v_is_at_zero_acceleration(case):
    chain, s = case
    q, v, a = s["q"], s["v"], s["a"]
    frames = list(chain.default_frames)
    for ref in REFS:
        spatial = ps.frame_acceleration(chain, q, v, a, frames, ref, "spatial")
        classical = ps.frame_acceleration(chain, q, v, a, frames, ref, "classical")
        V = ps.frame_velocity(chain, q, v, frames, ref)
        np.testing.assert_allclose(classical[..., :3], spatial[..., :3], rtol=0, atol=1e-12)
        np.testing.assert_allclose(classical[..., 3:], spatial[..., 3:] + np.cross(V[..., :3], V[..., 3:]),
                                   rtol=0, atol=1e-10 * max(1.0, np.abs(classical).max()))
        J = ps.frame_jacobian(chain, q, frames, ref)
        natural = classical if ref == "LOCAL_WORLD_ALIGNED" else spatial       # J a + Jdot v (module docstring)
        np.testing.assert_allclose(np.einsum("bfij,bj->bfi", J, a) + ps.frame_jacobian_dot_v(chain, q, v, frames, ref),
                                   natural, rtol=0, atol=1e-10 * max(1.0, np.abs(natural).max()))


def test_the_centroidal_momentum_is_ag_times_v_and_the_total_momentum_moved_to_the_centre_of_mass(case):
    chain, s = case
    q, v = s["q"], s["v"]
    A = ps.centroidal_momentum_matrix(chain, q)
    h = ps.centroidal_momentum(chain, q, v)
    scale = max(1.0, np.abs(h).max())
    np.testing.assert_allclose(np.einsum("bij,bj->bi", A, v), h, rtol=0, atol=1e-12 * scale)
    total, c = ps.total_momentum(chain, q, v), ps.center_of_mass(chain, q)
    about_c = np.concatenate([total[:, :3] - np.cross(c, total[:, 3:]), total[:, 3:]], axis=1)
    np.testing.assert_allclose(h, about_c, rtol=0, atol=1e-10 * max(scale, np.abs(total).max()))
    m = float(np.sum(chain.masses))
    np.testing.assert_allclose(ps.com_jacobian(chain, q), A[:, 3:] / m, rtol=0, atol=1e-14 * max(1.0, np.abs(A).max()))
    hstep = 1e-6                                    # dc/dt = J_com v, by differences along the motion
    dc = (ps.center_of_mass(chain, ps.integrate(chain, q, hstep * v))
          - ps.center_of_mass(chain, ps.integrate(chain, q, -hstep * v))) / (2 * hstep)
    np.testing.assert_allclose(dc, np.einsum("bij,bj->bi", ps.com_jacobian(chain, q), v), rtol=0,
                               atol=1e-7 * max(1.0, np.abs(dc).max()))


def test_without_joint_torques_the_centroidal_momentum_rate_of_a_free_base_is_gravitys_wrench():
    chain = _load("solo12", floating_base=True)
    s = draw_states(chain, 6, 4)
    a = ps.forward_dynamics(chain, s["q"], s["v"], np.zeros_like(s["v"]))
    rate = ps.centroidal_momentum_rate(chain, s["q"], s["v"], a)
    m = float(np.sum(chain.masses))
    expected = np.tile(np.r_[0.0, 0.0, 0.0, m * np.asarray(chain.gravity)], (6, 1))
    np.testing.assert_allclose(rate, expected, rtol=0, atol=1e-11 * m * 9.81 * 10)


def test_the_centroidal_derivatives_are_the_differences_of_the_momentum_and_its_rate(case):
    chain, s = case
    q, v, a = s["q"][:2], s["v"][:2], s["a"][:2]
    dh_dq, dhdot_dq, dhdot_dv, dhdot_da = ps.centroidal_derivatives(chain, q, v, a)
    np.testing.assert_allclose(dhdot_da, ps.centroidal_momentum_matrix(chain, q), rtol=0, atol=1e-12)
    eps, n = 1e-6, chain.nv
    for k in range(n):
        e = np.zeros(n)
        e[k] = eps
        qp, qm = ps.integrate(chain, q, e), ps.integrate(chain, q, -e)
        fd_h = (ps.centroidal_momentum(chain, qp, v) - ps.centroidal_momentum(chain, qm, v)) / (2 * eps)
        fd_r = (ps.centroidal_momentum_rate(chain, qp, v, a) - ps.centroidal_momentum_rate(chain, qm, v, a)) / (2 * eps)
        fd_v = (ps.centroidal_momentum_rate(chain, q, v + e, a) - ps.centroidal_momentum_rate(chain, q, v - e, a)) / (2 * eps)
        for name, ours, fd in (("dh_dq", dh_dq, fd_h), ("dhdot_dq", dhdot_dq, fd_r), ("dhdot_dv", dhdot_dv, fd_v)):
            assert np.abs(ours[..., k] - fd).max() <= 1e-6 * max(1.0, np.abs(ours).max()), (name, k)


# --------------------------------------------------------------------------- 2. backends and arguments

def test_both_backends_agree_and_take_out(case):
    chain, s = case
    q, v, a = s["q"], s["v"], s["a"]
    frames = list(chain.default_frames)
    calls = [("frame_poses", (q,), {"frames": frames})]
    calls += [(fn, args, {"frame": frames, "reference": ref}) for ref in REFS for fn, args in
              (("frame_jacobian", (q,)), ("frame_velocity", (q, v)), ("frame_jacobian_dot_v", (q, v)))]
    calls += [("frame_acceleration", (q, v, a), {"frame": frames, "reference": ref, "kind": kind})
              for ref in REFS for kind in ("spatial", "classical")]
    calls += [(fn, (q, v, a)[:len(BY_NAME[fn].arguments)], {}) for fn in CENTROIDAL_NAMES[:5]]
    for fn, args, kw in calls:
        x = getattr(ps, fn)(chain, *args, backend="compiled", **kw)
        y = getattr(ps, fn)(chain, *args, backend="numpy", **kw)
        assert x.shape == y.shape, fn
        assert np.abs(x - y).max() <= 1e-13 * max(1.0, np.abs(y).max()), fn
        out = np.empty_like(x)
        assert getattr(ps, fn)(chain, *args, out=out, **kw) is out, fn
        assert np.array_equal(out, x), fn
    d = ps.centroidal_derivatives(chain, q, v, a, backend="compiled")
    e = ps.centroidal_derivatives(chain, q, v, a, backend="numpy")
    assert all(np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max()) for x, y in zip(d, e))


def test_a_frame_is_a_link_or_its_joint_and_one_name_has_no_frame_axis():
    chain = _load("ur5")
    q = draw_states(chain, 4, 1)["q"]
    J = ps.frame_jacobian(chain, q, "wrist_3_link", ps.LOCAL)
    assert J.shape == (4, 6, 6)
    np.testing.assert_array_equal(ps.frame_jacobian(chain, q, "wrist_3_joint", "local"), J)
    assert ps.frame_jacobian(chain, q, ["tool0", "base"], ps.WORLD).shape == (4, 2, 6, 6)
    assert ps.frame_poses(chain, q).shape == (4, chain.n_frames, 4, 4)
    assert ps.frame_poses(chain, q[0], "tool0").shape == (4, 4)
    with pytest.raises(ps.PhasescrewError, match="no frame 'nose'"):
        ps.frame_jacobian(chain, q, "nose")
    with pytest.raises(ps.PhasescrewError, match="reference must be one of"):
        ps.frame_jacobian(chain, q, "tool0", "BODY")
    with pytest.raises(ps.PhasescrewError, match="kind must be one of"):
        ps.frame_acceleration(chain, q, q, q, "tool0", kind="angular")


def test_a_non_finite_state_gives_non_finite_frames_for_itself_only():
    chain = _load("ur5")
    s = draw_states(chain, 5, 2)
    q, v = s["q"].copy(), s["v"]
    finite = q[[0, 1, 3, 4]].copy()
    q[2, 1] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        for backend in ("numpy", "compiled"):           # each backend against its own values of the finite states
            alone = ps.frame_jacobian_dot_v(chain, finite, v[[0, 1, 3, 4]], "tool0", "LOCAL", backend=backend)
            out = ps.frame_jacobian_dot_v(chain, q, v, "tool0", "LOCAL", backend=backend)
            assert not np.all(np.isfinite(out[2]))
            np.testing.assert_array_equal(out[[0, 1, 3, 4]], alone)


# --------------------------------------------------------------------------- 3. Pinocchio

def _against_pinocchio(chain, samples=6, seed=3, frames=None):
    """Every frame and centroidal quantity against Pinocchio's: ``{name: relative error}``, and the poses' largest
    rotation error in rad."""
    frames = list(chain.default_frames if frames is None else frames)
    s = draw_states(chain, samples, seed)
    ref = PinocchioReference(chain).evaluate(s["q"], s["v"], s["a"], quantities=FRAME_NAMES + CENTROIDAL_NAMES,
                                             frames=frames)
    scale = float(np.abs(PinocchioReference(chain).mass_matrix(s["q"])).max())
    errors, theta = {}, 0.0
    for name in FRAME_NAMES + CENTROIDAL_NAMES:
        spec = BY_NAME[name]
        args = [s[x] for x in spec.arguments]
        if name == "frame_poses":
            ours = ps.frame_poses(chain, *args, frames)
            theta = float(rotation_angles(ours[..., :3, :3], ref[name][..., :3, :3]).max())
        elif spec.per_frame:
            fn, options = spec.frame_call
            ours = getattr(ps, fn)(chain, *args, frames, **dict(options))
        else:
            ours = getattr(ps, name)(chain, *args)
        errors[name] = float(relative_errors(ours, ref[name], natural_floor(name, scale))[0].max())
    return errors, theta


def test_every_frame_and_centroidal_quantity_agrees_with_pinocchio(case):
    chain, _ = case
    errors, theta = _against_pinocchio(chain)
    assert max(errors.values()) <= TOL, {k: e for k, e in errors.items() if e > TOL}
    assert theta <= 1e-12


@settings(max_examples=8, deadline=None)
@given(chains(max_joints=6, joint_types=ALL_JOINT_TYPES, floating_base=None))
def test_random_trees_with_every_joint_type_agree_with_pinocchio(chain):
    frames = list(chain.frame_names)                # every link, fixed ones included
    if not float(np.sum(chain.masses)) > 0:
        return
    errors, theta = _against_pinocchio(chain, samples=4, frames=frames)
    assert max(errors.values()) <= TOL, ({k: e for k, e in errors.items() if e > TOL}, chain.urdf_text)
    assert theta <= 1e-12
