"""Frame-level and centroidal quantities in validate and its reports: the frame set, the pose metric, the rows.

The reports of a robot keep their rows, in their order, and gain the new ones after them; the frame set is the
root link and the leaf links unless ``--frames`` names others; poses are compared as positions and rotation
angles on SO(3) (an implementation off by a known small rotation is measured by that angle); the JSON conforms
to its schema, whose lists of quantities are the registry's.
"""

from __future__ import annotations

import io
import json
import types
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine, schemas
from phasescrew.cli import main
from phasescrew.reference.quantities import ALL_NAMES, CENTROIDAL_NAMES, DYNAMICS_NAMES, FRAME_NAMES, VALUE_FUNCTIONS

SAMPLES = 6


def _engine(**overrides):
    return types.SimpleNamespace(**{k: overrides.get(k, getattr(engine, k)) for k in VALUE_FUNCTIONS})


def _rotation(axis, angle):
    k = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_the_reports_keep_their_rows_first_and_add_the_frame_and_centroidal_ones():
    r = ps.validate("ur5", samples=SAMPLES)
    rows = list(r.quantities)
    assert rows[:len(DYNAMICS_NAMES)] == list(DYNAMICS_NAMES)
    assert set(FRAME_NAMES + CENTROIDAL_NAMES) <= set(rows)
    assert r.passed
    assert r.settings["frames"] == ["world", "ee_link", "tool0", "base"]     # the root link and the leaf links
    schemas.check(r.to_dict())
    assert r.to_dict()["quantities"]["frame_poses"]["max_rotation_error_rad"] <= 1e-12


def test_named_frames_are_checked_a_joint_stands_for_its_child_link_and_an_unknown_one_is_named():
    r = ps.validate("ur5", samples=SAMPLES, quantities=["frame_jacobian_local"], frames=["tool0", "wrist_3_joint"])
    assert r.settings["frames"] == ["tool0", "wrist_3_link"]
    assert r.passed
    assert r.quantities["frame_jacobian_local"].worst_state.ours.shape == (2, 6, 6)
    with pytest.raises(ps.PhasescrewError, match="no frame 'nose'"):
        ps.validate("ur5", samples=SAMPLES, frames=["tool0", "nose"])


def test_a_small_rotation_error_is_measured_as_its_angle_and_a_position_error_as_a_relative_one():
    chain = ps.load_robot("ur5")
    R = _rotation((1.0, 2.0, -0.5), 3e-7)

    def rotated(c, q, frames=None):
        H = engine.frame_poses(c, q, frames).copy()
        H[..., :3, :3] = H[..., :3, :3] @ R
        return H
    r = ps.validate(chain, samples=SAMPLES, quantities=["frame_poses"], implementation=_engine(frame_poses=rotated))
    res = r.quantities["frame_poses"]
    assert res.status.value == "failed"
    assert res.max_rotation_error == pytest.approx(3e-7, rel=1e-6)
    assert res.max_rel_error == pytest.approx(3e-7, rel=1e-6)        # the rotation part dominates

    def shifted(c, q, frames=None):
        H = engine.frame_poses(c, q, frames).copy()
        H[..., 2, 3] += 1e-6
        return H
    r = ps.validate(chain, samples=SAMPLES, quantities=["frame_poses"], implementation=_engine(frame_poses=shifted))
    res = r.quantities["frame_poses"]
    assert res.status.value == "failed"
    assert res.max_rotation_error <= 1e-15
    assert res.max_rel_error == pytest.approx(1e-6 / max(1.0, res.scale), rel=1e-6)


def test_a_robot_without_mass_skips_the_centroidal_quantities_with_the_reason():
    urdf = """<robot name="massless"><link name="a"/><link name="b"/>
      <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = ps.validate(ps.load_urdf(urdf), samples=SAMPLES, quantities=list(FRAME_NAMES + CENTROIDAL_NAMES[:5]))
    for k in CENTROIDAL_NAMES[:5]:
        assert r.quantities[k].status.value == "skipped"
        assert "without mass" in r.quantities[k].reason
    assert r.quantities["frame_jacobian_world"].status.value == "passed"


def test_the_cli_takes_frames_and_refuses_an_unknown_one_with_exit_2(tmp_path):
    out, err = io.StringIO(), io.StringIO()
    rc = main(["validate", "ur5", "--samples", "4", "--frames", "tool0,base", "--out", str(tmp_path)], stdout=out,
              stderr=err)
    assert rc == 0, err.getvalue()
    doc = json.loads((tmp_path / "ur5.json").read_text())
    assert doc["settings"]["frames"] == ["tool0", "base"]
    assert "Frames: `tool0`, `base`" in (tmp_path / "ur5.md").read_text()
    out, err = io.StringIO(), io.StringIO()
    rc = main(["validate", "ur5", "--samples", "4", "--frames", "nose", "--out", str(tmp_path / "b")], stdout=out,
              stderr=err)
    assert rc == 2
    assert "no frame 'nose'" in err.getvalue()


def test_the_conformance_schema_lists_every_quantity_of_the_registry():
    enum = schemas.schema(schemas.CONFORMANCE)["properties"]["rows"]["items"]["properties"]["quantity"]["enum"]
    assert enum == list(ALL_NAMES)
