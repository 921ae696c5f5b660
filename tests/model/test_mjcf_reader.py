"""phasescrew's MJCF reader: each rule against its closed form, then against MuJoCo's compiler (the owner of MJCF's
semantics: ``compare_reading``, body by body, to 1e-12), then the errors, then a few shipped models.

The MJCF is written in the tests (a mesh is written as binary STL into a temporary folder); the shipped models
are those of the installed gymnasium and dm_control (the ``mjcf`` extra), skipped when absent.
"""

from __future__ import annotations

import importlib.util
import math
import struct
from pathlib import Path

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import MJCFError, MJCFUnsupportedError
from phasescrew.model.mjcf_build import read_compiled

HAVE_MUJOCO = importlib.util.find_spec("mujoco") is not None
needs_mujoco = pytest.mark.skipif(not HAVE_MUJOCO, reason="mujoco not installed (extra peers)")
TIGHT = 1e-12


def _xml(body: str, head: str = "") -> str:
    return f"<mujoco>{head}<worldbody>{body}</worldbody></mujoco>"


def _write(tmp_path: Path, text: str, name: str = "model.xml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _agrees(path: Path) -> float:
    from phasescrew.peers.mjcf_reading import compare_reading
    cmp = compare_reading(path)
    assert cmp.nv_mujoco == cmp.nv_phasescrew
    assert not [b.tree for b in cmp.bodies if b.tree]
    return cmp.worst


def _R(axis, angle):
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def _body_rotation(text: str) -> np.ndarray:
    from phasescrew.model.mjcf_frames import quat_to_matrix
    return quat_to_matrix(read_compiled(text).bodies[1].quat)


# --------------------------------------------------------------------------- frames: closed forms

@pytest.mark.parametrize(("attrs", "head", "expected"), [
    ('euler="30 0 0"', "", _R([1, 0, 0], math.radians(30))),
    ('euler="0.5 0 0"', '<compiler angle="radian"/>', _R([1, 0, 0], 0.5)),
    ('euler="10 20 30"', "", _R([1, 0, 0], math.radians(10)) @ _R([0, 1, 0], math.radians(20))
     @ _R([0, 0, 1], math.radians(30))),                        # "xyz": axes that rotate with the frame
    ('euler="10 20 30"', '<compiler eulerseq="XYZ"/>', _R([0, 0, 1], math.radians(30)) @ _R([0, 1, 0], math.radians(20))
     @ _R([1, 0, 0], math.radians(10))),                        # "XYZ": fixed axes, URDF's rpy
    ('axisangle="1 1 0 90"', "", _R([1, 1, 0], math.pi / 2)),
    ('xyaxes="0 1 0 -1 0 0"', "", _R([0, 0, 1], math.pi / 2)),
    ('zaxis="1 0 0"', "", _R([0, 1, 0], math.pi / 2)),
    ('quat="2 0 0 2"', "", _R([0, 0, 1], math.pi / 2)),         # normalised
])
def test_orientation_alternatives_give_the_rotation_they_name(attrs, head, expected):
    R = _body_rotation(_xml(f'<body {attrs}><joint/><geom size="0.1"/></body>', head))
    np.testing.assert_allclose(R, expected, atol=1e-15)


def test_a_frame_moves_its_bodies_and_geoms_and_turns_the_joints_in_it():
    text = _xml('<frame pos="0 0 1" euler="0 0 90"><body pos="1 0 0"><joint axis="1 0 0"/>'
                '<geom type="box" size="0.1 0.2 0.3" mass="2"/></body></frame>')
    r = read_compiled(text)
    b = r.bodies[1]
    np.testing.assert_allclose(b.pos, [0, 1, 1], atol=1e-15)
    chain = ps.load_mjcf(text)
    np.testing.assert_allclose(chain.home_screws[0][:3], [0, 1, 0], atol=1e-15)     # x turned by 90 degrees


# --------------------------------------------------------------------------- inertia: closed forms, then MuJoCo

def test_solid_and_shell_sphere_and_box_moments_are_their_closed_forms():
    m, r = 2.0, 0.3
    sphere = read_compiled(_xml(f'<body><joint/><geom size="{r}" mass="{m}"/></body>')).bodies[1]
    np.testing.assert_allclose(np.diag(sphere.inertia), [0.4 * m * r * r] * 3, rtol=1e-15)
    shell = read_compiled(_xml(f'<body><joint/><geom size="{r}" mass="{m}" shellinertia="true"/></body>')).bodies[1]
    np.testing.assert_allclose(np.diag(shell.inertia), [2 / 3 * m * r * r] * 3, rtol=1e-15)
    a, b, c = 0.1, 0.2, 0.3                                   # half sizes; density 1000 by default
    box = read_compiled(_xml(f'<body><joint/><geom type="box" size="{a} {b} {c}"/></body>')).bodies[1]
    mass = 8 * a * b * c * 1000
    assert box.mass == pytest.approx(mass, rel=1e-15)
    np.testing.assert_allclose(np.diag(box.inertia), mass / 3 * np.array([b * b + c * c, a * a + c * c, a * a + b * b]),
                               rtol=1e-14)


_SHAPES = ['type="sphere" size="0.1"', 'type="capsule" size="0.05 0.2"', 'type="cylinder" size="0.05 0.2"',
           'type="box" size="0.1 0.05 0.2"', 'type="ellipsoid" size="0.1 0.05 0.2"',
           'type="capsule" size="0.03" fromto="0 0 0 0.3 0.1 -0.2"', 'type="box" size="0.03" fromto="0 0 0 0.1 0 0.2"']


@needs_mujoco
@pytest.mark.parametrize("shape", _SHAPES)
@pytest.mark.parametrize("how", ['density="700"', 'mass="1.5"', 'density="20" shellinertia="true"'])
def test_geom_inertia_of_each_shape_is_mujocos(tmp_path, shape, how):
    placed = "" if "fromto" in shape else 'pos="0.1 0.2 0" euler="5 0 40"'
    text = _xml(f'<body pos="0.1 0 0" euler="10 20 30"><joint/><geom {shape} {how} {placed}/>'
                f'<geom type="sphere" size="0.02" pos="-0.2 0 0"/></body>')
    assert _agrees(_write(tmp_path, text)) <= TIGHT


@needs_mujoco
@pytest.mark.parametrize(("compiler", "body"), [
    ('boundmass="0.5" boundinertia="0.01"', '<body pos="0.3 0.2 0.1"><joint/><geom size="0.1" mass="0"/></body>'),
    ('balanceinertia="true"', '<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 0.1 0.1"/></body>'),
    ('settotalmass="7"', '<body><joint/><geom size="0.1"/><body pos="0 0 1"><joint/><geom size="0.2"/></body></body>'
                         '<body pos="2 0 0"><geom type="box" size="0.1 0.1 0.1"/></body>'),
    ('inertiafromgeom="true"', '<body><joint/><inertial pos="0 0 0" mass="5" diaginertia="1 1 1"/>'
                               '<geom size="0.1"/></body>'),
    ('inertiafromgeom="false"', '<body><joint/><inertial pos="0.1 0 0" mass="5" diaginertia="1 2 2"/>'
                                '<geom size="0.1"/></body>'),
    ('inertiagrouprange="1 2"', '<body><joint/><geom size="0.1" group="0"/><geom size="0.2" group="1" pos="1 0 0"/>'
                                '<geom size="0.05" group="3"/></body>'),
    ('fusestatic="true"', '<body name="a"><joint/><geom size="0.1"/><body name="b" pos="0.5 0 0" euler="0 30 0">'
                          '<geom type="box" size="0.2 0.1 0.05" pos="0.1 0 0"/></body></body>'),
    ('alignfree="true"', '<body pos="1 2 3" euler="10 0 0"><freejoint/><geom type="box" size="0.1 0.2 0.3" '
                         'pos="0.1 0 0" euler="0 30 0"/></body>'),
    ('', '<body><joint/><inertial pos="0 0 0.1" mass="2" fullinertia="0.3 0.25 0.2 0.01 -0.02 0.03"/></body>'),
])
def test_compiler_options_and_inertials_are_read_as_mujoco_compiles_them(tmp_path, compiler, body):
    assert _agrees(_write(tmp_path, _xml(body, f"<compiler {compiler}/>"))) <= TIGHT


@needs_mujoco
def test_defaults_childclass_partial_sizes_and_a_class_orientation_are_mujocos(tmp_path):
    head = ('<default><geom density="500"/><joint axis="0 1 0"/>'
            '<default class="big"><geom type="box" size="0.2 0.1 0.05" euler="0 0 30"/><joint type="slide"/></default>'
            '<default class="heavy"><geom mass="3"/></default></default>')
    body = ('<body childclass="big"><joint/><geom size="0.3"/><geom class="main" size="0.1" quat="1 0 0 0"/>'
            '<body pos="0 0 1"><joint class="heavy"/><geom class="heavy" type="capsule" size="0.05 0.3"/></body></body>'
            '<frame childclass="heavy"><body pos="1 0 0"><joint/><geom type="sphere" size="0.1"/></body></frame>')
    assert _agrees(_write(tmp_path, _xml(body, head))) <= TIGHT


@needs_mujoco
def test_several_joints_in_one_body_with_ref_compose_as_mujocos(tmp_path):
    body = ('<body pos="0.1 0 0.4" euler="0 10 0"><joint type="slide" axis="1 0 0" ref="-0.4" pos="0.1 0 0"/>'
            '<joint type="slide" axis="0 0 1" ref="0.4"/><joint axis="0 1 0" pos="0 0.1 0" ref="30"/>'
            '<geom type="capsule" size="0.05" fromto="0 0 0 0.3 0 0"/><body pos="0.3 0 0"><joint type="ball" '
            'pos="0.05 0 0"/><geom size="0.05"/></body></body>')
    path = _write(tmp_path, _xml(body))
    assert _agrees(path) <= TIGHT
    chain = ps.load_mjcf(path)
    assert chain.joint_types == ("prismatic", "prismatic", "revolute", "spherical")
    assert [n for n in chain.link_names][:2] == ["body1/joint0", "body1/joint1"]


def _stl(path: Path, vertices, triangles) -> Path:
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<i", len(triangles)))
        for t in triangles:
            f.write(struct.pack("<3f", 0, 0, 0))
            for i in t:
                f.write(struct.pack("<3f", *vertices[i]))
            f.write(b"\0\0")
    return path


_CUBE_V = [(x, y, z) for x in (0.0, 0.2) for y in (0.0, 0.1) for z in (0.0, 0.3)]
_CUBE_F = [(0, 3, 2), (0, 1, 3), (4, 7, 5), (4, 6, 7), (0, 5, 1), (0, 4, 5), (2, 7, 6), (2, 3, 7), (0, 6, 4),
           (0, 2, 6), (1, 7, 3), (1, 5, 7)]                  # counter-clockwise seen from outside


def test_a_box_mesh_has_the_mass_centre_and_moments_of_the_box(tmp_path):
    _stl(tmp_path / "box.stl", _CUBE_V, _CUBE_F)
    text = _xml('<body><joint/><geom type="mesh" mesh="box"/></body>', '<asset><mesh file="box.stl"/></asset>')
    b = read_compiled(_write(tmp_path, text)).bodies[1]
    a, bb, c = (float(np.float32(x)) for x in (0.2, 0.1, 0.3))
    mass = a * bb * c * 1000
    assert b.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(b.com, [a / 2, bb / 2, c / 2], rtol=1e-12)
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh(b.inertia)),
                               np.sort(mass / 12 * np.array([bb * bb + c * c, a * a + c * c, a * a + bb * bb])),
                               rtol=1e-9)


@needs_mujoco
@pytest.mark.parametrize("mode", ["legacy", "exact", "shell"])
def test_a_turned_scaled_mesh_with_another_geom_is_mujocos(tmp_path, mode):
    _stl(tmp_path / "box.stl", _CUBE_V, _CUBE_F)
    text = _xml('<body euler="10 20 30"><joint/><geom type="mesh" mesh="box" pos="0.1 0 0" euler="0 0 20"/>'
                '<geom size="0.05" pos="-0.1 0 0"/></body>',
                f'<asset><mesh file="box.stl" scale="1 2 0.5" inertia="{mode}"/></asset>')
    assert _agrees(_write(tmp_path, text)) <= TIGHT


# --------------------------------------------------------------------------- errors and refusals

@pytest.mark.parametrize(("body", "head", "kind", "words"), [
    ('<body><joint/><inertial pos="0 0 0" mass="1" diaginertia="1 0.1 0.1"/></body>', "", MJCFError,
     "A + B >= C"),
    ('<body><joint/><geom class="nope" size="0.1"/></body>', "", MJCFError, "unknown default class 'nope'"),
    ('<body><body><freejoint/><geom size="0.1"/></body><geom size="0.1"/><joint/></body>', "", MJCFError,
     "free joint can only be used on top level"),
    ('<body><joint type="ball"/><joint/><geom size="0.1"/></body>', "", MJCFError, "ball followed by rotation"),
    ('<body><joint/><geom size="0.1" euler="1 2" /></body>', "", MJCFError, "'euler' must hold 3 numbers"),
    ('<body><joint/><geom size="nan"/></body>', "", MJCFError, "not a finite decimal number"),
    ('<body><joint/><geom type="capsule" size="0.1" pos="1 0 0" fromto="0 0 0 1 0 0"/></body>', "", MJCFError,
     "both pos and fromto"),
    ('<body><joint axis="0 0 0"/><geom size="0.1"/></body>', "", MJCFError, "axis too small"),
    ('<composite type="grid" count="2 2 1"/>', "", MJCFUnsupportedError, "composite"),
    ('<body><joint/><geom type="box" mesh="m"/></body>', '<asset><mesh name="m" vertex="0 0 0 1 0 0 0 1 0 0 0 1"/>'
     '</asset>', MJCFUnsupportedError, "fitted to mesh"),
    ('<body><joint/><geom size="0.1"/></body>', '<compiler coordinate="global"/>', MJCFError, "global coordinates"),
])
def test_a_file_that_cannot_be_read_names_the_file_line_element_and_reason(tmp_path, body, head, kind, words):
    path = _write(tmp_path, _xml(body, head).replace("><", ">\n<"))
    with pytest.raises(kind) as err:
        ps.load_mjcf(path)
    message = str(err.value)
    assert words in message
    assert str(path) in message
    assert err.value.line is not None


def test_an_include_is_expanded_and_an_error_in_it_names_the_included_file(tmp_path):
    _write(tmp_path, '<mujoco><body name="b"><joint/>\n<geom size="0.1"/></body></mujoco>', "part.xml")
    main = _write(tmp_path, '<mujoco><worldbody><include file="part.xml"/></worldbody></mujoco>')
    assert ps.load_mjcf(main).joint_names == ("joint0",)
    _write(tmp_path, '<mujoco><body name="b"><joint/>\n<geom size="-1"/></body></mujoco>', "part.xml")
    with pytest.raises(MJCFError) as err:
        ps.load_mjcf(main)
    assert err.value.file.endswith("part.xml")
    assert err.value.line == 2
    with pytest.raises(MJCFError, match="no directory"):
        ps.load_mjcf('<mujoco><include file="part.xml"/></mujoco>')


def test_what_the_dynamics_do_not_need_is_noted_not_read():
    chain = ps.load_mjcf(_xml('<body gravcomp="1"><joint stiffness="3" damping="0.5" armature="0.2"/>'
                              '<geom size="0.1"/><site name="s"/></body>', "<actuator/><tendon/>"))
    notes = " | ".join(chain.notes)
    assert not chain.diagnostics                       # notes, not warnings
    for what in ("gravcomp", "joint springs", "sites", "actuators", "tendons"):
        assert what in notes
    assert chain.damping[0] == 0.5
    assert chain.model_armature[0] == 0.2
    assert chain.armature[0] == 0.0


# --------------------------------------------------------------------------- the chain: files, names, armature

def test_load_robot_reads_an_mjcf_file_by_its_root_element_and_refuses_a_floating_base(tmp_path):
    path = _write(tmp_path, _xml('<body><joint name="j"/><geom size="0.1"/></body>'), "robot.urdf")
    chain = ps.model.registry.resolve_robot(str(path))
    assert chain.source_format == "mjcf"
    assert chain.urdf_text == ""
    assert chain.joint_names == ("j",)
    with pytest.raises(ps.errors.InvalidInputError, match="declares its free joints"):
        ps.model.registry.resolve_robot(str(path), floating_base=True)


def test_armature_model_adds_each_joints_armature_to_the_diagonal_of_M():
    text = _xml('<body><joint armature="0.3"/><geom size="0.1" pos="0.2 0 0"/><body pos="0.4 0 0">'
                '<joint type="ball" armature="0.1"/><geom size="0.1"/></body></body>')
    bare, with_arm = ps.load_mjcf(text), ps.load_mjcf(text, armature="model")
    q = ps.neutral_configuration(bare)
    np.testing.assert_allclose(ps.mass_matrix(with_arm, q) - ps.mass_matrix(bare, q), np.diag([0.3, 0.1, 0.1, 0.1]),
                               atol=1e-15)
    assert ps.with_armature(with_arm, "zero").armature.tolist() == [0.0, 0.0]


def test_engine_and_reference_agree_with_the_models_armature():
    text = _xml('<body><joint armature="0.3"/><geom size="0.1" pos="0.2 0 0"/><body pos="0.4 0 0">'
                '<joint type="ball" armature="0.1"/><geom type="box" size="0.1 0.05 0.02"/></body></body>')
    report = ps.validate(ps.load_mjcf(text, armature="model"), samples=10, derivative_samples=3, diagnose=False)
    assert report.passed, report.failed
    assert report.robot["armature"] == "model"


def test_a_linear_joint_equality_is_a_mimic_coupling_with_mimic_true_and_two_joints_without():
    """``joint1 - ref1 = a0 + a1 (joint2 - ref2)``: with ``q = qpos``, ``q1 = a1 q2 + a0 + ref1 - a1 ref2``."""
    text = _xml('<body><joint name="a" ref="10"/><geom size="0.1" pos="0.3 0 0"/><body pos="0.5 0 0">'
                '<joint name="b" axis="0 1 0" ref="20"/><geom size="0.1" pos="0.2 0 0"/></body></body>',
                "") .replace("</mujoco>", '<equality><joint joint1="b" joint2="a" polycoef="0.1 -2 0 0 0"/>'
                                         '</equality></mujoco>')
    free, coupled = ps.load_mjcf(text), ps.load_mjcf(text, mimic=True)
    assert free.nv == 2
    assert coupled.nv == 1
    assert coupled.mimic_master == (-1, 0)
    a1, a0, ref1, ref2 = -2.0, 0.1, math.radians(20), math.radians(10)
    assert coupled.mimic_multiplier[1] == a1
    assert coupled.mimic_offset[1] == pytest.approx(a0 + ref1 - a1 * ref2, rel=1e-15)
    report = ps.validate(coupled, samples=10, derivative_samples=3, diagnose=False)
    assert report.passed, report.failed


# --------------------------------------------------------------------------- shipped models

def _shipped(package: str, rel: str) -> Path:
    spec = importlib.util.find_spec(package)
    if spec is None or spec.origin is None:
        pytest.skip(f"{package} not installed (extra mjcf)")
    return Path(spec.origin).parent / rel


@needs_mujoco
@pytest.mark.parametrize(("package", "rel"), [
    ("dm_control", "suite/acrobot.xml"), ("dm_control", "suite/cheetah.xml"), ("dm_control", "suite/manipulator.xml"),
    ("dm_control", "suite/humanoid.xml"), ("dm_control", "third_party/kinova/jaco_arm.xml"),
    ("gymnasium", "envs/mujoco/assets/swimmer.xml"), ("gymnasium", "envs/mujoco/assets/hopper.xml"),
])
def test_shipped_models_are_read_as_mujoco_compiles_them(package, rel):
    """To the issue's 1e-9: primitives agree to rounding, meshes to about 1e-10 (MuJoCo's principal axes of a
    mesh come from a Jacobi iteration that stops early, which the reader reproduces up to rounding)."""
    assert _agrees(_shipped(package, rel)) <= 1e-9
