"""xacro files expanded by the real xacro (PyPI ``xacro``): packages, arguments, where errors are, the same robot.

The oracles: a URDF written by hand for the multi-file package built here (the mass matrix of the expansion
must match it), and the URDF that the PyPI package ``cookie-description`` ships beside its xacro sources.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import URDFError, URDFValueError, URDFWarning, XacroError
from phasescrew.model.xacro import expand_xacro, find_package

pytest.importorskip("xacro")

ARM = '''<?xml version="1.0"?>
<robot name="arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="reach" default="0.3"/>
  <xacro:property name="reach" value="$(arg reach)"/>
  <xacro:include filename="$(find arm_description)/urdf/segment.xacro"/>
  <xacro:include filename="package://shared_macros/inertial.xacro"/>
  <link name="$(arg prefix)base"/>
  <xacro:segment name="upper" parent="$(arg prefix)base" mass="2.0" length="${reach}" axis="0 0 1"/>
  <xacro:segment name="fore" parent="upper" mass="1.0" length="${reach / 2}" axis="0 1 0"/>
</robot>
'''
SEGMENT = '''<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="segment" params="name parent mass length axis">
    <link name="${name}">
      <xacro:rod_inertial mass="${mass}" length="${length}"/>
    </link>
    <joint name="${name}_joint" type="revolute">
      <parent link="${parent}"/>
      <child link="${name}"/>
      <origin xyz="${length} 0 0.05" rpy="0 0 0"/>
      <axis xyz="${axis}"/>
      <limit lower="-2" upper="2" effort="10" velocity="1"/>
    </joint>
  </xacro:macro>
</robot>
'''
INERTIAL = '''<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="rod_inertial" params="mass length">
    <inertial>
      <origin xyz="${length / 2} 0 0" rpy="0 0 0"/>
      <mass value="${mass}"/>
      <inertia ixx="${mass * 1e-3}" ixy="0" ixz="0" iyy="${mass * length ** 2 / 12}" iyz="0"
               izz="${mass * length ** 2 / 12}"/>
    </inertial>
  </xacro:macro>
</robot>
'''


def hand_written(prefix: str, reach: float) -> str:
    """The URDF the package above describes, written out by hand."""
    def segment(name, parent, mass, length, axis):
        return (f'<link name="{name}"><inertial><origin xyz="{length / 2!r} 0 0"/><mass value="{mass!r}"/>'
                f'<inertia ixx="{mass * 1e-3!r}" ixy="0" ixz="0" iyy="{mass * length ** 2 / 12!r}" iyz="0" '
                f'izz="{mass * length ** 2 / 12!r}"/></inertial></link>'
                f'<joint name="{name}_joint" type="revolute"><parent link="{parent}"/><child link="{name}"/>'
                f'<origin xyz="{length!r} 0 0.05"/><axis xyz="{axis}"/>'
                '<limit lower="-2" upper="2" effort="10" velocity="1"/></joint>')
    return (f'<robot name="arm"><link name="{prefix}base"/>' + segment("upper", f"{prefix}base", 2.0, reach, "0 0 1")
            + segment("fore", "upper", 1.0, reach / 2, "0 1 0") + "</robot>")


@pytest.fixture
def packages(tmp_path) -> Path:
    """``pkgs/arm_description`` (a ROS package: package.xml) and ``pkgs/shared_macros`` (a pip-style folder)."""
    root = tmp_path / "pkgs"
    arm = root / "arm_description"
    (arm / "urdf").mkdir(parents=True)
    (arm / "package.xml").write_text("<package format='3'><name>arm_description</name></package>\n")
    (arm / "urdf" / "arm.urdf.xacro").write_text(ARM)
    (arm / "urdf" / "segment.xacro").write_text(SEGMENT)
    (root / "shared_macros").mkdir()
    (root / "shared_macros" / "inertial.xacro").write_text(INERTIAL)
    return root


def xacro_file(packages: Path) -> Path:
    return packages / "arm_description" / "urdf" / "arm.urdf.xacro"


def same_robot(a, b, tol=1e-12):
    assert a.joint_names == b.joint_names
    assert a.link_names == b.link_names
    for q in np.random.default_rng(3).uniform(-1.5, 1.5, (4, a.dof)):
        Ma, Mb = ps.mass_matrix(a, q), ps.mass_matrix(b, q)
        assert np.max(np.abs(Ma - Mb)) <= tol * np.max(np.abs(Mb))


def test_a_multi_file_package_expands_to_the_robot_it_describes(packages):
    chain = ps.load_xacro(xacro_file(packages), package_paths=[packages], xacro_args={"prefix": "arm_"})
    same_robot(chain, ps.load_urdf(hand_written("arm_", 0.3)))
    assert chain.link_names == ("upper", "fore")
    assert chain.xacro_files[0] == str(xacro_file(packages))
    assert {Path(f).name for f in chain.xacro_files} == {"arm.urdf.xacro", "segment.xacro", "inertial.xacro"}
    assert "<xacro:" not in chain.urdf_text
    assert "phasescrew" not in chain.urdf_text
    longer = ps.load_xacro(xacro_file(packages), options=ps.LoadOptions(
        package_paths=(str(packages),), xacro_args=(("prefix", ""), ("reach", "0.5"))))
    same_robot(longer, ps.load_urdf(hand_written("", 0.5)))


def test_packages_resolve_from_ros_package_path_and_above_the_file(packages, monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(packages))
    assert find_package("shared_macros") == packages / "shared_macros"
    assert find_package("arm_description") == packages / "arm_description"
    monkeypatch.delenv("ROS_PACKAGE_PATH")
    # its own package is found above the file; the other one is not
    assert find_package("arm_description", near=xacro_file(packages)) == packages / "arm_description"
    with pytest.raises(XacroError, match="package 'shared_macros' not found.*--package-path") as info:
        ps.load_xacro(xacro_file(packages), xacro_args=["prefix:=a_"])
    assert "$(find shared_macros)" in str(info.value) or "shared_macros" in str(info.value)


def test_a_missing_argument_is_named(packages):
    with pytest.raises(XacroError, match=r"\$\(arg prefix\).*--xacro-arg prefix:=VALUE") as info:
        ps.load_xacro(xacro_file(packages), package_paths=[packages])
    assert info.value.file is not None
    assert info.value.file.endswith("arm.urdf.xacro")


def test_an_error_in_the_expansion_names_both_lines(packages):
    seg = packages / "arm_description" / "urdf" / "segment.xacro"
    seg.write_text(SEGMENT.replace('<axis xyz="${axis}"/>', '<axis xyz="0 0 0"/>'))
    with pytest.raises(URDFValueError, match="zero joint axis") as info:
        ps.load_xacro(xacro_file(packages), package_paths=[packages], xacro_args={"prefix": ""})
    err = info.value
    expanded = expand_xacro(xacro_file(packages), package_paths=[packages], args={"prefix": ""}).text
    assert expanded.splitlines()[err.line - 1].strip() == '<axis xyz="0 0 0"/>'     # its line in the expansion
    axis_line = SEGMENT.splitlines().index('      <axis xyz="${axis}"/>') + 1
    assert err.file.endswith("arm.urdf.xacro (expanded)")
    assert "[xacro: ../../shared_macros" not in str(err)
    assert f"segment.xacro:{axis_line}]" in str(err)


def test_warnings_of_the_expansion_name_the_xacro_line(packages):
    seg = packages / "arm_description" / "urdf" / "segment.xacro"
    seg.write_text(SEGMENT.replace('      <limit lower="-2" upper="2" effort="10" velocity="1"/>\n', ""))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_xacro(xacro_file(packages), package_paths=[packages], xacro_args={"prefix": ""})
    ours = [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]
    joint_line = SEGMENT.splitlines().index('    <joint name="${name}_joint" type="revolute">') + 1
    assert len(ours) == 2, ours
    assert all(f"segment.xacro:{joint_line}]" in m for m in ours), ours
    assert chain.diagnostics == tuple(ours)


def test_unsafe_and_unreadable_xacro_are_refused(packages, tmp_path):
    bad = tmp_path / "laughs.xacro"
    bad.write_text('<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY a "aaaa">]>\n<robot name="&a;"/>\n')
    with pytest.raises(XacroError, match="(?i)dtd|entit"):
        ps.load_xacro(bad)
    with pytest.raises(URDFError, match="no such xacro file"):
        ps.load_xacro(tmp_path / "absent.urdf.xacro")


def test_resolve_robot_expands_xacro_paths(packages):
    from phasescrew.model.registry import resolve_robot
    chain = resolve_robot(str(xacro_file(packages)), options=ps.LoadOptions(package_paths=(str(packages),),
                                                                             xacro_args=(("prefix", ""),)))
    assert chain.name == "arm"
    assert chain.source == str(xacro_file(packages))


def test_a_shipped_xacro_gives_the_shipped_urdf():
    """cookie-description (PyPI) ships xacro/cookie.xacro and the URDF expanded from it, urdf/cookie.urdf."""
    cookie = pytest.importorskip("cookie_description")
    root = Path(cookie.__file__).parent
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        expanded = ps.load_xacro(root / "xacro" / "cookie.xacro")
        shipped = ps.load_urdf(root / "urdf" / "cookie.urdf")
    assert expanded.dof == shipped.dof == 6
    same_robot(expanded, shipped)
