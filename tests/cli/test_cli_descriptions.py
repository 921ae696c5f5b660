"""``phasescrew validate`` on robot descriptions as they live in a repository: folders, xacro, names.

A folder validates every URDF and robot xacro file in it (macro files skipped, said so); a row is named by
its ``<robot name>``, with its folder where two robots share one; a xacro file's expanded URDF is kept in
the report set and listed by the index; an unknown registry name suggests the closest ones.
"""

from __future__ import annotations

import io
import json

import pytest

from phasescrew.cli import main

ROBOT = ('<robot name="{name}">\n  <link name="base"/>\n'
         '  <link name="l1"><inertial><mass value="{mass}"/>'
         '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>\n'
         '  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>'
         '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>\n'
         '</robot>\n')
MACROS = ('<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
          '  <xacro:macro name="body" params="name mass">\n'
          '    <link name="${name}"><inertial><mass value="${mass}"/>'
          '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>\n'
          '  </xacro:macro>\n</robot>\n')
TOP = ('<robot name="pendulum" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
       '  <xacro:include filename="macros.xacro"/>\n  <link name="base"/>\n'
       '  <xacro:body name="bob" mass="$(arg mass)"/>\n'
       '  <joint name="swing" type="continuous"><parent link="base"/><child link="bob"/>'
       '<origin xyz="0 0 -0.5"/><axis xyz="0 1 0"/></joint>\n</robot>\n')


def _run(*argv):
    out, err = io.StringIO(), io.StringIO()
    rc = main([str(a) for a in argv], stdout=out, stderr=err)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def descriptions(tmp_path):
    """``left/urdf/arm.urdf`` and ``right/urdf/arm.urdf`` (both ``<robot name="arm">``), a xacro robot with
    its macro file."""
    for side, mass in (("left", 1.0), ("right", 2.0)):
        (tmp_path / "d" / side / "urdf").mkdir(parents=True)
        (tmp_path / "d" / side / "urdf" / "arm.urdf").write_text(ROBOT.format(name="arm", mass=mass))
    (tmp_path / "d" / "xacro").mkdir()
    (tmp_path / "d" / "xacro" / "macros.xacro").write_text(MACROS)
    (tmp_path / "d" / "xacro" / "pendulum.urdf.xacro").write_text(TOP)
    return tmp_path / "d"


def test_a_folder_validates_each_robot_named_by_robot_name_and_folder(descriptions, tmp_path):
    out = tmp_path / "r"
    rc, stdout, err = _run("validate", descriptions, "--samples", "3", "--derivative-samples", "1",
                           "--xacro-arg", "mass:=0.5", "--out", out)
    assert rc == 0, err + stdout
    assert "macros.xacro: skipped: a xacro file of macros" in stdout
    lines = stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("robot "))
    rows = [line.split("  ")[0] for line in lines[start + 1:start + 4]]
    assert rows == ["arm (left/urdf)", "arm (right/urdf)", "pendulum"], stdout
    index = json.loads((out / "index.json").read_text())
    assert [r["name"] for r in index["robots"]] == ["arm (left/urdf)", "arm (right/urdf)", "pendulum"]
    files = index["robots"][2]["files"]
    assert files["urdf"] == "pendulum.urdf"
    assert (out / "pendulum.urdf").read_text().count('<mass value="0.5"/>') == 1
    assert (out / "arm-left__urdf.json").is_file()
    assert not any("model-" in p.name for p in out.iterdir())
    report = json.loads((out / "arm-right__urdf.json").read_text())
    assert report["robot"]["name"] == "arm (right/urdf)"


def test_one_folder_level_is_enough_when_it_tells_them_apart(tmp_path):
    for pkg in ("alpha", "beta"):
        (tmp_path / pkg).mkdir()
        (tmp_path / pkg / "model.urdf").write_text(ROBOT.format(name="iCub", mass=1.0))
    from phasescrew.model.descriptions import robot_labels
    import phasescrew as ps
    paths = [str(tmp_path / p / "model.urdf") for p in ("alpha", "beta")]
    chains = [ps.load_urdf(p) for p in paths]
    assert robot_labels(paths, chains) == ["iCub (alpha)", "iCub (beta)"]
    assert robot_labels(paths[:1] + ["ur5"], [chains[0], ps.load_robot("ur5")], ["ur5"]) == ["iCub", "ur5"]


def test_a_missing_xacro_argument_is_a_clear_error(descriptions, tmp_path):
    rc, _, err = _run("validate", descriptions / "xacro" / "pendulum.urdf.xacro", "--samples", "3",
                      "--out", tmp_path / "r")
    assert rc == 2
    assert "xacro argument 'mass' is not given" in err
    assert "--xacro-arg mass:=VALUE" in err


def test_a_bad_xacro_arg_is_a_usage_error(descriptions, tmp_path):
    rc, _, err = _run("validate", descriptions, "--xacro-arg", "mass=0.5", "--out", tmp_path / "r")
    assert rc == 2
    assert "name:=value" in err
    assert not (tmp_path / "r").exists()


def test_an_unknown_robot_name_suggests_the_closest(tmp_path):
    rc, _, err = _run("validate", "ur6", "--samples", "3", "--out", tmp_path / "r")
    assert rc == 2
    assert "unknown robot 'ur6'; did you mean 'ur5'" in err


def test_an_empty_folder_is_an_error(tmp_path):
    (tmp_path / "empty").mkdir()
    rc, _, err = _run("validate", tmp_path / "empty", "--out", tmp_path / "r")
    assert rc == 2
    assert "holds no URDF" in err
