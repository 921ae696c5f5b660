"""The importer bugs people make, each named with its joint or link, and nothing else named.

Every implementation below is phasescrew's engine on a URDF edited here with ElementTree (the rpy of one
joint origin dropped, a link's mass in grams, ``ixx`` and ``izz`` exchanged, ...) or its outputs changed
here (a Coriolis matrix factorized otherwise, doubled; the coordinates of a joint whose axis is not unit);
the expected answer is the bug's catalogue id and its target, for *every* failing quantity.
"""

from __future__ import annotations

import math
import types
import warnings
from xml.etree import ElementTree as ET

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.diagnosis import REGISTRY
from phasescrew.report.shown import shown
from phasescrew.model.random_urdf import NumpyDraw, random_urdf

ns = types.SimpleNamespace
VALUES = ("mass_matrix", "gravity_torque", "inverse_dynamics")


def _engine_on(chain, names=VALUES):
    """phasescrew's engine on ``chain`` (the edited URDF), whatever chain it is called with."""
    def bound(name):
        return lambda c, *a: getattr(E, name)(chain, *a)
    return ns(**{k: bound(k) for k in names})


def _edited(robot: ps.Chain, fn) -> ps.Chain:
    root = ET.fromstring(robot.urdf_text)
    fn(root)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_urdf(ET.tostring(root, encoding="unicode"))


def _el(root, tag, name):
    return next(e for e in root if e.tag == tag and e.get("name") == name)


def _named(robot, impl, expected: str, samples: int = 4):
    """Every failing quantity shows ``expected`` (id and target) as what explains it; returns the report."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ps.validate(robot, implementation=impl, samples=samples)
    failing = [k for k, e in r.quantities.items() if e.status.value == "failed"]
    assert failing
    for k in failing:
        s = shown(r.quantities[k].diagnosis)
        assert s.explains, (k, s.label, s.sentence()[:300])
        assert s.label == expected, (k, s.label, s.sentence()[:300])
    return r


@pytest.fixture(scope="module")
def robots():
    return {n: ps.load_robot(n) for n in ("ur5", "xarm7")}


def test_the_new_ids_are_in_the_registry():
    assert {"joint_rpy_ignored", "axis_unnormalised", "mass_unit", "inertia_permuted", "com_frame", "joint_frozen",
            "joint_type", "axis_cardinal", "coriolis_factorization", "coriolis_scale"} <= set(REGISTRY)


def test_a_joint_origins_rpy_ignored(robots):
    def drop(root):
        _el(root, "joint", "joint3").find("origin").set("rpy", "0 0 0")
    _named(robots["xarm7"], _engine_on(_edited(robots["xarm7"], drop)), "joint_rpy_ignored [joint3]")


def test_masses_in_grams_on_every_link(robots):
    def grams(root):
        for m in root.iter("mass"):
            m.set("value", repr(float(m.get("value")) * 1e-3))
    links = [n for n in ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link",
                         "wrist_3_link")]
    _named(robots["ur5"], _engine_on(_edited(robots["ur5"], grams)), f"mass_unit [{', '.join(links)}]")


def test_one_link_written_in_grams_its_inertia_with_it(robots):
    def grams(root):
        inertial = _el(root, "link", "link5").find("inertial")
        inertial.find("mass").set("value", repr(float(inertial.find("mass").get("value")) * 1e3))
        for k, v in list(inertial.find("inertia").attrib.items()):
            inertial.find("inertia").set(k, repr(float(v) * 1e3))
    _named(robots["xarm7"], _engine_on(_edited(robots["xarm7"], grams)), "mass_unit [link5]")


def test_ixx_and_izz_exchanged(robots):
    def swap(root):
        i = _el(root, "link", "link3").find("inertial/inertia")
        a, b = i.get("ixx"), i.get("izz")
        i.set("ixx", b)
        i.set("izz", a)
    _named(robots["xarm7"], _engine_on(_edited(robots["xarm7"], swap)), "inertia_permuted [link3]")


def test_the_centre_of_mass_offset_not_rotated_by_the_joint_origin(robots):
    def unrotated(root):
        r, p, y = (float(x) for x in _el(root, "joint", "joint4").find("origin").get("rpy").split())
        cx, sx, cy, sy, cz, sz = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
        R = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]) \
            @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
        o = _el(root, "link", "link4").find("inertial/origin")
        c = np.array([float(x) for x in o.get("xyz").split()])
        o.set("xyz", " ".join(repr(float(x)) for x in R.T @ c))
    _named(robots["xarm7"], _engine_on(_edited(robots["xarm7"], unrotated)), "com_frame [link4]")


def test_a_continuous_joint_frozen_has_zero_rows(robots):
    ur5 = robots["ur5"]
    frozen = _edited(ur5, lambda root: _el(root, "joint", "wrist_2_joint").set("type", "fixed"))
    keep = [ur5.joint_names.index(n) for n in frozen.joint_names]

    def embedded(x, axes):
        for ax in axes:
            shape = list(x.shape)
            shape[ax] = ur5.nv
            full = np.zeros(shape)
            at = [slice(None)] * len(shape)
            at[ax] = keep
            full[tuple(at)] = x
            x = full
        return x
    impl = ns(mass_matrix=lambda c, q: embedded(E.mass_matrix(frozen, q[:, keep]), (1, 2)),
              gravity_torque=lambda c, q: embedded(E.gravity_torque(frozen, q[:, keep]), (1,)))
    _named(ur5, impl, "joint_frozen [wrist_2_joint]")


def test_a_revolute_joint_read_as_prismatic(robots):
    prismatic = _edited(robots["ur5"], lambda root: _el(root, "joint", "elbow_joint").set("type", "prismatic"))
    _named(robots["ur5"], _engine_on(prismatic), "joint_type [elbow_joint]")


def test_an_axis_that_is_not_unit_used_as_written(robots):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        long_axis = _edited(robots["ur5"], lambda root: _el(root, "joint", "shoulder_lift_joint").find("axis").set(
            "xyz", "0 2 0"))
    k = np.ones(6)
    k[1] = 2.0                                # the joint turns twice its coordinate: q' = 2 q, M' = K M K, g' = K g
    impl = ns(mass_matrix=lambda c, q: k[:, None] * E.mass_matrix(c, q * k) * k,
              gravity_torque=lambda c, q: k * E.gravity_torque(c, q * k))
    assert any("not a unit vector" in w for w in long_axis.diagnostics)
    _named(long_axis, impl, "axis_unnormalised [shoulder_lift_joint]")


def _rotation(u, angle):
    K = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def test_every_non_cardinal_axis_turned_into_z_by_an_angle_axis_of_the_axis_itself():
    text = random_urdf(NumpyDraw(np.random.default_rng(3)), 3, serial=True, joint_types=("revolute",), name="na")
    robot = ps.load_urdf(text)
    root = ET.fromstring(text)
    for j in root.iter("joint"):
        if j.get("type") == "fixed":
            continue
        a = np.array([float(x) for x in j.find("axis").get("xyz").split()])
        r, p, y = (float(x) for x in j.find("origin").get("rpy").split())
        R = _rotation([0, 0, 1], y) @ _rotation([0, 1, 0], p) @ _rotation([1, 0, 0], r) @ _rotation(a, 1.0)
        rpy = (math.atan2(R[2, 1], R[2, 2]), -math.asin(R[2, 0]), math.atan2(R[1, 0], R[0, 0]))
        j.find("origin").set("rpy", " ".join(repr(x) for x in rpy))
        j.find("axis").set("xyz", "0 0 1")
    misread = ps.load_urdf(ET.tostring(root, encoding="unicode"))
    _named(robot, _engine_on(misread), "axis_cardinal [joint1, joint2, joint3]")


def test_a_coriolis_matrix_of_another_factorization_is_said_to_agree_in_c_v(robots):
    def other(c, q, v):                       # C_ij = sum_k (dM_ij/dq_k - 1/2 dM_jk/dq_i) v_k: C v right, not skew
        dM = E.mass_matrix_derivative(c, q)
        return np.einsum("bijk,bk->bij", dM, v) - 0.5 * np.einsum("bjki,bk->bij", dM, v)
    r = _named(robots["ur5"], ns(coriolis_matrix=other), "coriolis_factorization")
    said = shown(r.quantities["coriolis_matrix"].diagnosis).sentence()
    assert "C v agrees" in said
    assert "not skew-symmetric" in said


def test_a_coriolis_matrix_twice_pinocchios_is_scaled_by_2(robots):
    _named(robots["ur5"], ns(coriolis_matrix=lambda c, q, v: 2.0 * E.coriolis_matrix(c, q, v)), "coriolis_scale")
