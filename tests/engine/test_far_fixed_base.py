"""Fixed-base robots far from the world origin: the same precision as at the origin, on both backends.

A fixed-base root joint more than 1 m from the origin is its subtree's
constant reference point (the loader's ``Chain.reference_points``, see
:mod:`phasescrew.engine._model`), so nothing the engine computes about it
depends on where the robot is. Robots: UR5 and Panda behind a fixed joint
``world -> base`` of origin ``R (1, -0.6, 0.3)`` (turned by ``rpy = (0.3,
-0.2, 0.1)``), a serial arm whose first revolute joint's own origin is ``R``
away, and a tree whose root joints (revolute, planar, continuous) sit ``R``
and ``2 R`` apart, with prismatic, floating and revolute joints inside; ``R``
= 0, 1 km, 100 km, 10,000 km.

References. The quantities that do not depend on where the whole subtree is
(M, g, C, tau, h, aba, E_k, p and Hamilton's functions; E_p up to a
constant) are compared with Pinocchio on the same robot at ``R = 0``:
Pinocchio's own ``computeCoriolisMatrix`` works in world coordinates and
loses digits with the distance. M is also compared with Pinocchio's ``crba``
on the far robot itself. The outputs defined at the world origin (Jacobian,
total momentum, E_p, link twists, inertias and poses) are compared with
Pinocchio's on the far robot, relative to their own magnitude (they are
large there: ``|J| ~ R``, ``E_p ~ m g R``).

Tolerance 1e-13 for every direct quantity (the project's error measure,
:func:`~phasescrew.reference.metrics.relative_errors`; measured at most
3e-15 at every distance, as at the origin; the suite's Pinocchio comparisons
at the origin use 1e-10) and ``max(1e-13, 10 cond(M) eps)`` for those that
solve ``M v = p``. The differences ``E_p(q) - E_p(q_0)`` are exact to the
rounding of the values themselves, ``8 eps max|E_p|`` (a far ``E_p`` is a
large number). Before the reference points, the relative error of M at
1 km, 100 km and 10,000 km was 9e-10, 1.2e-5 and 8e-2.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.engine import BACKENDS
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.model.urdf import parse_urdf
from phasescrew.reference import PinocchioReference
from phasescrew.reference.metrics import draw_states, natural_floor, relative_errors
from phasescrew.reference.quantities import BY_NAME, NAMES
from phasescrew.testing.strategies import ALL_JOINT_TYPES

pin = pytest.importorskip("pinocchio")

TOL = 1e-13
EPS = float(np.finfo(float).eps)
DISTANCES = (0.0, 1e3, 1e5, 1e7)
#: The quantities that depend on where the robot is (Pinocchio's values on the far robot).
AT_ORIGIN = ("space_jacobian", "total_momentum", "potential_energy")
#: The public functions outside the registry that have a kernel (compiled vs numpy).
EXTRAS = {"current_screws": ("q",), "link_twists": ("q", "v"), "momentum_coscrews": ("q", "v"),
          "gravity_coscrews": ("q",)}

_INERTIAL = ('<inertial><origin xyz="0.1 0.02 0.2" rpy="0.1 0.2 0.3"/><mass value="{m}"/><inertia ixx="0.1" '
             'iyy="0.2" izz="0.15" ixy="0.01" ixz="0" iyz="0.02"/></inertial>')
_LIMIT = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'


def _wrapped(name: str, R: float) -> str:
    """The registry robot behind a fixed joint ``far_world -> root link`` at ``R (1, -0.6, 0.3)``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # panda's <mimic> tags, ignored (independent joints)
        return _wrap(ps.load_robot(name).urdf_text, R)


def _wrap(text: str, R: float) -> str:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        root = parse_urdf(text).root
    head = re.search(r"<robot[^>]*>", text).end()
    x = (R, -0.6 * R, 0.3 * R)
    return (text[:head] + f'<link name="far_world"/><joint name="far_fixed" type="fixed"><parent link="far_world"/>'
            f'<child link="{root}"/><origin xyz="{x[0]!r} {x[1]!r} {x[2]!r}" rpy="0.3 -0.2 0.1"/></joint>'
            + text[head:])


def _serial(R: float) -> str:
    """Four revolute joints, the first one's own origin ``R`` from the world origin."""
    links, joints, prev = ['<link name="base"/>'], [], "base"
    for i, axis in enumerate(("0 0 1", "0 1 0", "1 0 0", "0 1 0")):
        links.append(f'<link name="l{i}">{_INERTIAL.format(m=1 + i)}</link>')
        xyz = f"{R!r} 0 0" if i == 0 else "0 0.1 0.4"
        joints.append(f'<joint name="j{i}" type="revolute"><parent link="{prev}"/><child link="l{i}"/><origin '
                      f'xyz="{xyz}" rpy="0.1 0 0"/><axis xyz="{axis}"/>{_LIMIT}</joint>')
        prev = f"l{i}"
    return '<robot name="far_serial">' + "".join(links + joints) + "</robot>"


def _tree(R: float) -> str:
    """Three root joints: revolute at ``R (1, 0.2, 0)`` (a prismatic and a floating joint below), planar at
    ``R (-1, 2, 0.5)`` (a revolute joint below), continuous near the origin (a fixed link, a revolute joint)."""
    spec = [  # name, type, parent link, child link, xyz, rpy, axis
        ("a0", "revolute", "world", "a0", f"{R!r} {0.2 * R!r} 0.3", "0.2 0.1 0", "0 0 1"),
        ("a1", "prismatic", "a0", "a1", "0.1 0 0.3", "0 0.4 0", "1 0 0"),
        ("a2", "floating", "a1", "a2", "0 0.2 0.1", "0.3 0 0.2", None),
        ("b0", "planar", "world", "b0", f"{-R!r} {2 * R!r} {0.5 * R!r}", "0 0 0.7", "0 0 1"),
        ("b1", "revolute", "b0", "b1", "0.3 0 0.1", "0 0.2 0", "0 1 0"),
        ("c0", "continuous", "world", "c0", "0.2 0.1 0", "0 0 0", "1 0 0"),
        ("cf", "fixed", "c0", "cf", "0 0 0.2", "0.1 0 0", None),
        ("c1", "revolute", "cf", "c1", "0 0.1 0.3", "0 0 0.3", "0 1 0"),
    ]
    links = ['<link name="world"/>'] + [f'<link name="{s[3]}">{_INERTIAL.format(m=1 + i % 3)}</link>'
                                        for i, s in enumerate(spec)]
    joints = []
    for name, jtype, parent, child, xyz, rpy, axis in spec:
        extra = (f'<axis xyz="{axis}"/>' if axis else "") + (_LIMIT if jtype in ("revolute", "prismatic") else "")
        joints.append(f'<joint name="{name}" type="{jtype}"><parent link="{parent}"/><child link="{child}"/>'
                      f'<origin xyz="{xyz}" rpy="{rpy}"/>{extra}</joint>')
    return '<robot name="far_tree">' + "".join(links + joints) + "</robot>"


ROBOTS = {"ur5": lambda R: _wrapped("ur5", R), "panda": lambda R: _wrapped("panda", R), "serial": _serial,
          "tree": _tree}


def _load(text: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # 1e7 m is a doubtful length (a warning), and planar axes
        return ps.load_urdf(text)


_CASES: dict = {}


def _case(robot: str, R: float):
    """``(chain, inputs, Pinocchio at R = 0, Pinocchio on the far robot, cond(M))``, cached."""
    key = (robot, R)
    if key not in _CASES:
        near, far = _load(ROBOTS[robot](0.0)), _load(ROBOTS[robot](R))
        assert far.joint_names == near.joint_names
        s = draw_states(near, 6, seed=7)
        s["p"] = np.random.default_rng(3).normal(size=s["v"].shape)
        args = dict(v=s["v"], a=s["a"], tau=s["tau"], p=s["p"])
        ref0 = PinocchioReference(near).evaluate(s["q"], **args)
        reff = PinocchioReference(far).evaluate(s["q"], **args, quantities=("mass_matrix",) + AT_ORIGIN,
                                                extras=("link_twists", "link_inertias"))
        cond = float(np.max(np.linalg.cond(ref0["mass_matrix"])))
        _CASES[key] = (far, s, ref0, reff, cond)
    return _CASES[key]


def _error(ours, ref, floor=0.0) -> float:
    return float(relative_errors(ours, ref, floor)[0].max())


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("R", DISTANCES)
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_far_fixed_base_matches_pinocchio_as_at_the_origin(robot, R, backend):
    chain, s, ref0, reff, cond = _case(robot, R)
    if R:
        assert chain.reference_points is not None
        assert np.abs(chain.reference_points).max() >= R
    scale = float(np.max(np.abs(ref0["mass_matrix"])))
    for name in NAMES:
        q = BY_NAME[name]
        ours = getattr(ps, name)(chain, *[s[a] for a in q.arguments], backend=backend)
        tol = max(TOL, 10 * cond * EPS) if q.needs_regular_mass else TOL
        if name in AT_ORIGIN:
            err = _error(ours, reff[name])                          # relative to its own (large) magnitude
        else:
            ref = ref0[name]
            if name == "hamiltonian":                               # E_p differs by a constant: H(q) - H(q_0)
                ours, ref = ours - ours[0], ref - ref[0]
                tol = max(tol, 8 * EPS * float(np.max(np.abs(reff["potential_energy"]))) / scale)
            err = _error(ours, ref, natural_floor(name, scale))
        assert err <= tol, f"{robot} at {R:g} m ({backend}): {name} {err:.2e} > {tol:.1e}"
    assert _error(ps.mass_matrix(chain, s["q"], backend=backend), reff["mass_matrix"]) <= TOL   # crba far away
    ep, ep0 = ps.potential_energy(chain, s["q"], backend=backend), ref0["potential_energy"]
    bound = 8 * EPS * float(np.max(np.abs(ep))) + TOL * scale
    assert np.abs((ep - ep[0]) - (ep0 - ep0[0])).max() <= bound, f"{robot} at {R:g} m: E_p differences"


@pytest.mark.parametrize("R", DISTANCES)
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_far_fixed_base_world_origin_outputs_match_pinocchio(robot, R):
    chain, s, ref0, reff, cond = _case(robot, R)
    q, v = s["q"], s["v"]
    assert _error(ps.link_twists(chain, q, v), reff["link_twists"]) <= TOL
    assert _error(ps.link_inertias(chain, q), reff["link_inertias"]) <= TOL
    # link_poses: g_j = T_j(q) H_j^-1, Pinocchio's oMi(q) oMi(q_home)^-1
    pr = PinocchioReference(chain)
    m, d = pr.model, pr.data
    R_ours, p_ours = ps.link_poses(chain, q)
    home = pr.to_pin_q(ps.neutral_configuration(chain)[None])[0]
    pin.forwardKinematics(m, d, home)
    H = [d.oMi[int(jid)].copy() for jid in pr.joint_id]
    for b, qp in enumerate(pr.to_pin_q(q)):
        pin.forwardKinematics(m, d, qp)
        for j, jid in enumerate(pr.joint_id):
            g = d.oMi[int(jid)] * H[j].inverse()
            assert np.abs(R_ours[b, j] - g.rotation).max() <= TOL
            assert np.abs(p_ours[b, j] - g.translation).max() <= TOL * max(1.0, np.abs(g.translation).max(), R)


@pytest.mark.parametrize("R", DISTANCES[1:])
@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_far_fixed_base_compiled_matches_numpy(robot, R):
    chain, s, ref0, reff, cond = _case(robot, R)
    scale = float(np.max(np.abs(ref0["mass_matrix"])))
    for name in (*NAMES, *EXTRAS):
        arguments = EXTRAS[name] if name in EXTRAS else BY_NAME[name].arguments
        args = [s[a] for a in arguments]
        ref = getattr(ps, name)(chain, *args, backend="numpy")
        ours = getattr(ps, name)(chain, *args, backend="compiled")
        solves = name in BY_NAME and BY_NAME[name].needs_regular_mass
        tol = max(TOL, 10 * cond * EPS) if solves else TOL
        floor = scale if name in ("momentum_coscrews", "gravity_coscrews") else (
            natural_floor(name, scale) if name in BY_NAME else 1.0)
        assert _error(ours, ref, floor) <= tol, f"{robot} at {R:g} m: {name} compiled vs numpy"


def test_reference_points_are_whole_and_the_data_about_them_exact():
    """The reference point is the root's home position rounded to 2 m; the data about it is the near robot's."""
    near, far, odd = _load(_serial(0.0)), _load(_serial(1e5)), _load(_serial(1e5 + 0.7))
    assert near.reference_points is None
    assert near.home_screws_ref is None
    np.testing.assert_array_equal(odd.reference_points, np.tile([1e5, 0.0, 0.0], (4, 1)))
    for ours, theirs in ((far.home_screws_ref, near.home_screws), (far.first_moments_ref, near.first_moments),
                         (far.rotational_inertias_ref, near.rotational_inertias),
                         (far.joint_frames_ref, near.joint_frames)):
        np.testing.assert_array_equal(ours, theirs)         # not a digit lost to the 100 km
    o = far.reference_points
    w, v = far.home_screws_ref[:, :3], far.home_screws_ref[:, 3:]
    np.testing.assert_allclose(far.home_screws, np.concatenate([w, v + np.cross(o, w)], axis=1), rtol=0, atol=1e-10)
    np.testing.assert_allclose(far.first_moments, far.first_moments_ref + far.masses[:, None] * o, rtol=1e-15)


@pytest.mark.parametrize("seed", range(4))
def test_far_random_trees_with_multi_dof_joints_match_pinocchio_at_the_origin(seed):
    """Seeded random trees (planar and floating joints inside, fixed joints) 100 km away."""
    draw = NumpyDraw(np.random.default_rng(100 + seed))
    text = random_urdf(draw, 7, serial=False, joint_types=ALL_JOINT_TYPES)
    near, far = _load(_wrap(text, 0.0)), _load(_wrap(text, 1e5))
    assert far.reference_points is not None
    s = draw_states(near, 4, seed=seed)
    ref = PinocchioReference(near).evaluate(s["q"], s["v"], s["a"], quantities=NAMES[:5])
    scale = float(np.max(np.abs(ref["mass_matrix"])))
    for backend in BACKENDS:
        for name in NAMES[:5]:                   # M, g, C, tau, h
            ours = getattr(ps, name)(far, *[s[a] for a in BY_NAME[name].arguments], backend=backend)
            assert _error(ours, ref[name], scale) <= TOL, f"seed {seed} ({backend}): {name}"


@pytest.mark.parametrize("backend", BACKENDS)
def test_far_coupled_mimic_robot_is_the_robot_at_the_origin(backend):
    """``mimic=True`` computes on the uncoupled twin, which keeps the reference points."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        near, far = (ps.load_urdf(_wrapped("panda", R), mimic=True) for R in (0.0, 1e5))
    assert far.has_mimic
    assert far.reference_points is not None
    s = draw_states(near, 4, seed=11)
    for name in ("mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "momentum"):
        args = [s[a] for a in BY_NAME[name].arguments]
        ref = getattr(ps, name)(near, *args, backend=backend)
        scale = float(np.max(np.abs(ps.mass_matrix(near, s["q"], backend=backend))))
        assert _error(getattr(ps, name)(far, *args, backend=backend), ref, scale) <= TOL, name
