"""What urdfdom reads, phasescrew reads: undeclared namespace prefixes and half-written ``<inertial>`` elements.

The oracle is Pinocchio's own loader (``buildModelFromXML``, urdfdom underneath) on the same text: the body
of each joint (mass, centre of mass, rotational inertia) and the mass matrix at a drawn state must be the
same. Each lenient reading is one warning naming the link and the line, and an error in strict mode.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import URDFError, URDFSyntaxError, URDFWarning, URDFXacroError

pin = pytest.importorskip("pinocchio")

INERTIAL = ('    <inertial>\n      <origin xyz="0.03 -0.02 0.1" rpy="0.1 0 0.2"/>\n      <mass value="1.5"/>\n'
            '      <inertia ixx="0.011" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.013"/>\n    </inertial>\n')
ROBOT = (
    '<robot name="r">\n'
    '  <link name="base"/>\n'
    '  <link name="l1">\n' + INERTIAL + '  </link>\n'
    '  <link name="l2">\n' + INERTIAL.replace('<mass value="1.5"/>', '<mass value="0.7"/>') + '  </link>\n'
    '  <joint name="j1" type="revolute">\n    <parent link="base"/>\n    <child link="l1"/>\n'
    '    <origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>\n'
    '    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n  </joint>\n'
    '  <joint name="j2" type="revolute">\n    <parent link="l1"/>\n    <child link="l2"/>\n'
    '    <origin xyz="0.2 0 0" rpy="0 0 0"/>\n    <axis xyz="0 1 0"/>\n'
    '    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n  </joint>\n'
    '</robot>\n'
)


def l1(old: str, new: str) -> str:
    head, tail = ROBOT.split('<link name="l1">')
    assert old in tail, old
    return head + '<link name="l1">' + tail.replace(old, new, 1)


ORIGIN = '<origin xyz="0.03 -0.02 0.1" rpy="0.1 0 0.2"/>'
MASS = '<mass value="1.5"/>'
INERTIA = '<inertia ixx="0.011" ixy="0.001" ixz="0" iyy="0.012" iyz="0" izz="0.013"/>'
# (id, text, the marker of the line the warning names, what urdfdom keeps of link l1: "point mass" or "massless")
GAPS = [
    ("no-inertia", l1(INERTIA, ""), "<inertial>", "point mass"),
    ("no-mass", l1(MASS, ""), "<inertial>", "massless"),
    ("mass-without-value", l1(MASS, "<mass/>"), "<mass/>", "massless"),
    ("mass-junk", l1(MASS, '<mass value="1,5"/>'), '<mass value="1,5"', "massless"),
    ("mass-nan", l1(MASS, '<mass value="nan"/>'), '<mass value="nan"', "massless"),
    ("mass-1e999", l1(MASS, '<mass value="1e999"/>'), '<mass value="1e999"', "massless"),
    ("inertia-missing-ixy", l1(' ixy="0.001"', ""), "<inertia ", "point mass"),
    ("inertia-junk-izz", l1('izz="0.013"', 'izz="abc"'), "<inertia ", "point mass"),
    ("origin-two-numbers", l1(ORIGIN, '<origin xyz="0.03 -0.02" rpy="0.1 0 0.2"/>'), '<origin xyz="0.03 -0.02"',
     "massless"),
    ("origin-junk-rpy", l1(ORIGIN, '<origin xyz="0.03 -0.02 0.1" rpy="0.1 x 0.2"/>'), 'rpy="0.1 x', "massless"),
]


def line_of(text: str, marker: str) -> int:
    return next(i + 1 for i, line in enumerate(text.splitlines()) if marker in line and "l2" not in line
                and i > text.splitlines().index('  <link name="l1">'))


def pinocchio_bodies(text: str):
    """``[(mass, lever, I_c)]`` per joint of Pinocchio's model of ``text`` (its log captured by pytest)."""
    model = pin.buildModelFromXML(text)
    return model, [(float(model.inertias[i].mass), np.array(model.inertias[i].lever),
                    np.array(model.inertias[i].inertia)) for i in range(1, model.njoints)]


def test_the_fixture_has_distinct_numbers_everywhere():
    chain = ps.load_urdf(ROBOT, strict=True)
    _, bodies = pinocchio_bodies(ROBOT)
    assert chain.masses.tolist() == [1.5, 0.7]
    assert [b[0] for b in bodies] == [1.5, 0.7]
    assert all(np.abs(b[1]).min() > 0 for b in bodies)       # a lever read as zero would show


@pytest.mark.parametrize(("case_id", "text", "marker", "kept"), GAPS, ids=[g[0] for g in GAPS])
def test_inertial_gap_reads_as_urdfdom_with_one_warning(case_id, text, marker, kept):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(text)
    ours = [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]
    assert len(ours) == 1, ours
    assert chain.diagnostics == tuple(ours), ours
    assert "name='l1'" in ours[0], ours[0]
    assert f"line {line_of(text, marker)}:" in ours[0], ours[0]
    assert "read as urdfdom reads it" in ours[0]
    assert (("point mass" in ours[0]) == (kept == "point mass"))

    model, bodies = pinocchio_bodies(text)
    m1, lever1, inertia1 = bodies[0]
    assert (m1 == 0.0) == (kept == "massless")
    assert (m1 == 1.5) == (kept == "point mass")
    assert chain.masses[0] == pytest.approx(m1, abs=0.0)
    # The body in the world at home (joint j1's frame is a translation by 0.1 along z): first moment, inertia.
    c_world = lever1 + np.array([0.0, 0.0, 0.1])
    np.testing.assert_allclose(chain.first_moments[0], m1 * c_world, rtol=0, atol=1e-15)
    I_o = inertia1 + m1 * (c_world @ c_world * np.eye(3) - np.outer(c_world, c_world))
    np.testing.assert_allclose(chain.rotational_inertias[0], I_o, rtol=0, atol=1e-15)
    q = np.random.default_rng(7).uniform(-1, 1, 2)
    M_pin = pin.crba(model, model.createData(), q)
    M_pin = np.triu(M_pin) + np.triu(M_pin, 1).T
    np.testing.assert_allclose(ps.mass_matrix(chain, q), M_pin, rtol=0, atol=1e-14)


@pytest.mark.parametrize(("case_id", "text", "marker", "kept"), GAPS, ids=[g[0] for g in GAPS])
def test_inertial_gap_is_an_error_in_strict_mode(case_id, text, marker, kept):
    with pytest.raises(URDFError, match="strict mode") as info:
        ps.load_urdf(text, strict=True)
    assert info.value.name == "l1"
    assert info.value.line == line_of(text, marker)


def test_negative_mass_is_still_refused_and_says_why():
    with pytest.raises(URDFError, match="Pinocchio loads it as written") as info:
        ps.load_urdf(l1(MASS, '<mass value="-1.5"/>'))
    assert "negative mass" in info.value.reason


# --------------------------------------------------------------------------- namespace prefixes

DRAKE = ROBOT.replace('<limit lower="-1"', '<limit drake:acceleration="2.5" lower="-1"', 1).replace(
    "</robot>", '  <drake:collision_filter_group name="g">\n    <drake:member link="l1"/>\n'
                '  </drake:collision_filter_group>\n</robot>')


def test_undeclared_prefixes_read_as_plain_names_with_one_warning(tmp_path):
    path = tmp_path / "drake_flavoured.urdf"
    path.write_text(DRAKE, encoding="utf-8")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(path)
    ours = [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]
    line = next(i + 1 for i, s in enumerate(DRAKE.splitlines()) if "drake:acceleration" in s)
    assert len(ours) == 1, ours
    assert f"{path}:{line}:" in ours[0], ours
    assert "'drake'" in ours[0], ours
    model = ps.model.parse_urdf(path)
    assert model.joints["j1"].lower == -1.0               # the <limit> is still read, its other attributes too
    plain = ps.load_urdf(ROBOT)
    for field in ("masses", "first_moments", "rotational_inertias", "home_screws", "lower", "upper"):
        assert np.array_equal(getattr(chain, field), getattr(plain, field))
    assert pin.buildModelFromXML(DRAKE).nv == chain.dof == 2
    with pytest.raises(URDFError, match="strict mode"):
        ps.load_urdf(path, strict=True)


def test_prefixed_link_is_not_a_link_as_in_urdfdom():
    text = ROBOT.replace("</robot>", '  <ns:link name="ghost"/>\n</robot>')
    with pytest.warns(URDFWarning, match="undeclared namespace prefix"):
        chain = ps.load_urdf(text)
    assert "ghost" not in chain.link_names
    assert pin.buildModelFromXML(text).nv == 2


def test_root_declarations_are_kept_and_lines_unchanged():
    text = ROBOT.replace('<robot name="r">', '<robot name="r" xmlns:gz="http://gazebosim.org">', 1).replace(
        '<limit lower="-1"', '<limit gz:x="1" sdf:y="2" lower="-1"', 1).replace(
        '<mass value="0.7"/>', '<mass value="-0.7"/>')
    with pytest.warns(URDFWarning, match="'sdf'"), pytest.raises(URDFError, match="negative mass") as info:
        ps.load_urdf(text)
    assert info.value.line == next(i + 1 for i, s in enumerate(text.splitlines()) if "-0.7" in s)


@pytest.mark.parametrize("text", [
    ROBOT.replace('<link name="l2">', '<link name="l2" xacro:if="1">'),
    ROBOT.replace("</robot>", '<xacro:include filename="x.xacro"/>\n</robot>'),
], ids=["attribute", "element"])
def test_an_undeclared_xacro_prefix_is_still_xacro(text):
    with pytest.raises(URDFXacroError, match="run xacro"):
        ps.load_urdf(text)


def test_not_well_formed_stays_an_error():
    with pytest.raises(URDFSyntaxError, match="not well-formed"):
        ps.load_urdf(DRAKE.replace("</drake:collision_filter_group>", "</drake:other>"))
