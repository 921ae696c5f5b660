"""Peers on MJCF: MuJoCo reads the file itself, Pinocchio's own MJCF reader is its own row, and a URDF's MJCF
conversion is checked body by body.

Every MJCF is written in the test. MuJoCo's row must agree with the reference (Pinocchio's algorithms on MuJoCo's
reading) to the tolerance on ball, free and composed joints, with and without the model's armature;
``pinocchio-mjcf`` must disagree where Pinocchio reads the file otherwise, and the report must name how.
"""

from __future__ import annotations

import importlib
import importlib.util
import io
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.reference.quantities import CENTROIDAL_NAMES, DYNAMICS_NAMES, FRAME_NAMES
from phasescrew.conformance.cells import Guarded

pytestmark = pytest.mark.skipif(importlib.util.find_spec("mujoco") is None, reason="mujoco not installed")

ROBOT = """<mujoco model="mixed">
  <compiler angle="radian"/>
  <default><joint damping="0.5" armature="0.05"/><geom density="800"/></default>
  <worldbody>
    <geom type="plane" size="5 5 0.1"/>
    <body name="base" pos="0 0 0.5">
      <geom type="box" size="0.1 0.1 0.05"/>
      <body name="arm" pos="0 0 0.1" euler="0.3 0 0">
        <joint name="slide" type="slide" axis="0 0 1" ref="0.1" pos="0.05 0 0"/>
        <joint name="hinge" axis="1 1 0" pos="0 0.05 0" ref="0.3"/>
        <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.04"/>
        <body name="wrist" pos="0.4 0 0"><joint name="ball" type="ball" pos="0.02 0 0"/>
          <geom type="ellipsoid" size="0.05 0.08 0.03" pos="0.05 0 0"/></body>
      </body>
    </body>
    <body name="box" pos="1 0 0.2" euler="0.1 0.2 0.3"><freejoint name="free"/><geom type="box" size="0.1 0.2 0.05"/>
      <body name="lid" pos="0 0 0.06"><joint name="lid" axis="0 1 0"/><geom type="box" size="0.1 0.2 0.01"/></body>
    </body>
  </worldbody>
</mujoco>
"""


@pytest.fixture(scope="module")
def robot_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("mjcf") / "mixed.xml"
    path.write_text(ROBOT, encoding="utf-8")
    return path


#: MuJoCo's frames are its bodies' frames (``xpos``, ``xmat``); phasescrew's MJCF reader puts a body's link frame
#: at its joint's anchor (``joint pos``), so the frame-level and centre-of-mass rows of an MJCF robot whose joints
#: sit off their body's origin disagree with MuJoCo: a known bug of the reader, pinned by the strict xfail below.
FRAME_LEVEL = set(FRAME_NAMES + CENTROIDAL_NAMES)


def _validate(chain, peer, **options):
    from phasescrew.peers import module_name
    module = importlib.import_module(f"phasescrew.peers.{module_name(peer)}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.validate(chain, samples=10, implementation=Guarded(module), derivative_samples=3, **options)


@pytest.mark.parametrize("armature", ["zero", "model"])
def test_mujoco_reading_the_file_agrees_on_ball_free_and_composed_joints(robot_file, armature):
    chain = ps.load_mjcf(robot_file, armature=armature)
    assert set(chain.joint_types) == {"prismatic", "revolute", "spherical", "floating"}
    report = _validate(chain, "mujoco", diagnose=False, quantities=DYNAMICS_NAMES)
    compared = [k for k, r in report.quantities.items() if r.status.value != "skipped"]
    assert {"mass_matrix", "inverse_dynamics", "forward_dynamics", "potential_energy", "space_jacobian"} <= set(compared)
    assert report.passed, {k: r.max_rel_error for k, r in report.quantities.items() if r.status.value == "failed"}


@pytest.mark.xfail(strict=True, reason="the MJCF reader's link frames sit at the joint anchor, not at MuJoCo's body "
                                       "frame (FRAME_LEVEL above)")
def test_mujoco_reading_the_file_agrees_on_the_frames_and_the_centre_of_mass(robot_file):
    report = _validate(ps.load_mjcf(robot_file), "mujoco", diagnose=False, quantities=sorted(FRAME_LEVEL))
    assert report.passed, {k: r.max_rel_error for k, r in report.quantities.items() if r.status.value == "failed"}


def test_the_urdf_only_peers_skip_an_mjcf_robot_with_the_reason(robot_file):
    chain = ps.load_mjcf(robot_file)
    report = _validate(chain, "modern_robotics", diagnose=False)
    reasons = {r.reason for r in report.quantities.values()}
    assert all(r.status.value == "skipped" for r in report.quantities.values())
    assert any("reads URDF files" in (x or "") and "MJCF" in (x or "") for x in reasons)


@pytest.fixture(scope="module")
def pinocchio_cases(tmp_path_factory):
    pytest.importorskip("pinocchio")
    folder = tmp_path_factory.mktemp("pinmjcf")
    cases = {
        "default_mass": '<default><geom mass="1"/></default><worldbody><body name="arm"><joint name="j" '
                        'axis="0 1 0"/><geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.05"/></body></worldbody>',
        "second_body": '<worldbody><body name="one"><joint name="a"/><geom size="0.1" pos="0.2 0 0"/></body>'
                       '<body name="two" pos="1 0 0"><joint name="b"/><geom size="0.1" pos="0.2 0 0"/></body>'
                       '</worldbody>',
        "agrees": '<worldbody><body euler="10 20 30"><joint axis="1 0 0"/><geom type="box" size="0.1 0.2 0.3" '
                  'pos="0.1 0 0"/></body></worldbody>',
    }
    out = {}
    for name, body in cases.items():
        out[name] = folder / f"{name}.xml"
        out[name].write_text(f"<mujoco>{body}</mujoco>", encoding="utf-8")
    return out


def test_pinocchio_mjcf_agrees_where_it_reads_the_file_as_mujoco(pinocchio_cases):
    assert _validate(ps.load_mjcf(pinocchio_cases["agrees"]), "pinocchio-mjcf").passed


def test_pinocchio_mjcf_losing_a_default_class_mass_is_named_and_explains_the_row(pinocchio_cases):
    report = _validate(ps.load_mjcf(pinocchio_cases["default_mass"]), "pinocchio-mjcf")
    entry = report.quantities["mass_matrix"].diagnosis[0]
    assert report.quantities["mass_matrix"].status.value == "failed"
    assert entry["explains"]
    assert entry["target"] == ["class_geom_mass"]
    assert "default class is lost" in entry["evidence"]
    assert "(MuJoCo 1)" in entry["evidence"]


def test_pinocchio_mjcf_dropping_a_second_top_level_body_is_its_refusal_naming_the_body(pinocchio_cases):
    report = _validate(ps.load_mjcf(pinocchio_cases["second_body"]), "pinocchio-mjcf")
    reason = report.quantities["mass_matrix"].reason
    assert report.quantities["mass_matrix"].status.value == "error"
    assert "drops body 'two'" in reason
    assert "first body of <worldbody> ('one')" in reason


def test_mujocos_urdf_conversion_is_checked_body_by_body_and_its_rounding_named(tmp_path):
    from phasescrew.conformance.conversion import check_conversion, mujoco_conversion
    chain = ps.load_robot("ur5")
    report = check_conversion(chain, mujoco_conversion(chain, tmp_path / "ur5.xml"), samples=8)
    assert not report.keeps_dynamics
    assert 1e-8 < report.dynamics["mass_matrix"] < 1e-5
    assert any("numbers rounded" in c for c in report.changes)
    assert any("fused fixed bodies" in c and "tool0" in c for c in report.changes)
    assert all(b.changes in ((), ("rounding of the written numbers",)) for b in report.bodies)


def test_a_conversion_that_drops_the_products_of_inertia_is_named_per_body(tmp_path):
    from phasescrew.conformance.conversion import check_conversion
    urdf = ("<robot name='r'><link name='base'/><joint name='j' type='revolute'><parent link='base'/>"
            "<child link='l'/><axis xyz='0 0.6 0.8'/><limit lower='-1' upper='1' effort='1' velocity='1'/></joint>"
            "<link name='l'><inertial><origin xyz='0.1 0 0'/><mass value='2'/><inertia ixx='0.3' iyy='0.2' izz='0.25'"
            " ixy='0.02' ixz='-0.01' iyz='0.03'/></inertial></link></robot>")
    mjcf = tmp_path / "r.xml"
    mjcf.write_text('<mujoco><compiler angle="radian"/><worldbody><body name="l"><joint name="j" axis="0 0.6 0.8" armature="0.1"/>'
                    '<inertial pos="0.1 0 0" mass="2" diaginertia="0.3 0.2 0.25"/></body></worldbody></mujoco>')
    report = check_conversion(urdf, mjcf, samples=5)
    assert report.bodies[0].changes == ("off-diagonal inertia dropped",)
    assert any("armature added: j 0.1" in c for c in report.changes)
    assert not report.keeps_dynamics


def test_conformance_on_an_mjcf_file_and_a_conversion_writes_the_matrix_and_the_conversion(tmp_path, robot_file):
    from phasescrew.cli import main
    out, err = io.StringIO(), io.StringIO()
    rc = main(["conformance", str(robot_file), "--peers", "mujoco", "--samples", "4", "--no-isolate",
               "--out", str(tmp_path / "a")], stdout=out, stderr=err)
    doc = json.loads((tmp_path / "a" / "conformance.json").read_text())
    assert rc == 0
    assert {r["status"] for r in doc["rows"] if r["peer"] == "mujoco" and r["quantity"] not in FRAME_LEVEL} <= {
        "passed", "skipped"}
    rc = main(["conformance", "ur5", "--mjcf", "mujoco", "--peers", "mujoco", "--samples", "4", "--no-isolate",
               "--out", str(tmp_path / "b")], stdout=out, stderr=err)
    conversion = json.loads((tmp_path / "b" / "conversion.json").read_text())
    assert rc == 0
    assert conversion["keeps_dynamics"] is False
    assert (tmp_path / "b" / "converted.xml").is_file()
    assert "conversion changes the dynamics" in out.getvalue()
    np.testing.assert_array_less(0, [conversion["dynamics"]["mass_matrix"]])
