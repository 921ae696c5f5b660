"""Magnitudes (phasescrew.model.checks): refused, doubtful, and fine, per number and composed.

The expected verdicts follow from the bounds the module documents (refused
over 1e50; doubtful over 1e9 kg, 1e17
kg m^2, 1e4 m, 1e6 rad), not from the code under test; the messages must
name the file, the line (counted in the fixture), the URDF element and its
name, and the attribute.
"""

from __future__ import annotations

import dataclasses
import math
import re
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError, URDFValueError, URDFWarning
from phasescrew.model import checks
from phasescrew.model.build import build_chain
from phasescrew.model.urdf import parse_urdf

from urdf_texts import BASE, j2_sub, l1_sub, line_of

L1_ORIGIN = '<origin xyz="0 0 0.1" rpy="0 0 0"/>\n      <mass'
INERTIA = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"'

# (id, text, name, marker of the line, attribute fragment of the message)
REFUSED = [
    ("mass-1e300", l1_sub('<mass value="1.0"/>', '<mass value="1e300"/>'), "l1", "<mass value", "value='1e300'"),
    ("mass-just-over", l1_sub('<mass value="1.0"/>', '<mass value="1.01e50"/>'), "l1", "<mass value", "value="),
    ("ixx-1e51", l1_sub('ixx="0.01"', 'ixx="1e51"'), "l1", "<inertia ixx", "ixx='1e51'"),
    ("iyz-negative-huge", l1_sub('iyz="0"', 'iyz="-1e200"'), "l1", "<inertia ixx", "iyz='-1e200'"),
    ("com-1e154", l1_sub(L1_ORIGIN, L1_ORIGIN.replace('xyz="0 0 0.1"', 'xyz="0 0 1e154"')), "l1", 'xyz="0 0 1e154"',
     "xyz='0 0 1e154'"),
    ("joint-origin-1e60", j2_sub('xyz="0.2 0 0"', 'xyz="1e60 0 0"'), "j2", 'xyz="1e60', "xyz='1e60 0 0'"),
    ("rpy-1e51", j2_sub('rpy="0 0 0"', 'rpy="0 1e51 0"'), "j2", 'rpy="0 1e51 0"', "rpy='0 1e51 0'"),
]


@pytest.mark.parametrize(('case_id', 'text', 'name', 'marker', 'fragment'), REFUSED, ids=[c[0] for c in REFUSED])
def test_magnitude_refused_names_file_line_element_attribute(tmp_path, case_id, text, name, marker, fragment):
    path = tmp_path / "big.urdf"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")                 # no warning of any kind on the way to the error
        with pytest.raises(URDFValueError) as info:
            ps.load_urdf(path)
    msg = str(info.value)
    assert f"{path}:{line_of(text, marker)}:" in msg
    assert f"name={name!r}" in msg
    assert fragment in msg
    assert "\n" not in msg


DOUBTFUL = [
    ("mass-2e9", l1_sub('<mass value="1.0"/>', '<mass value="2e9"/>'), "l1", "<mass value", "over 1e+09 kg"),
    ("ixx-1e18", l1_sub(INERTIA, INERTIA.replace("0.01", "1e18")), "l1", "<inertia ixx", "over 1e+17 kg m^2"),
    ("joint-origin-2e4", j2_sub('xyz="0.2 0 0"', 'xyz="2e4 0 0"'), "j2", 'xyz="2e4', "over 10000 m"),
    ("com-3e4", l1_sub(L1_ORIGIN, L1_ORIGIN.replace('xyz="0 0 0.1"', 'xyz="0 -3e4 0.1"')), "l1",
     'xyz="0 -3e4 0.1"', "over 10000 m"),
    ("rpy-2e6", j2_sub('rpy="0 0 0"', 'rpy="2e6 0 0"'), "j2", 'rpy="2e6', "over 1e+06 rad"),
    ("mass-1e49", l1_sub('<mass value="1.0"/>', '<mass value="1e49"/>'), "l1", "<mass value", "doubtful"),
]


@pytest.mark.parametrize(('case_id', 'text', 'name', 'marker', 'fragment'), DOUBTFUL, ids=[c[0] for c in DOUBTFUL])
def test_doubtful_magnitude_warns_once_and_strict_refuses(tmp_path, case_id, text, name, marker, fragment):
    path = tmp_path / "doubt.urdf"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(path)
    assert [w for w in caught if not issubclass(w.category, URDFWarning)] == []     # no numpy warning
    ours = [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]
    assert len(ours) == 1, ours                      # the per-number doubt, not repeated by the composed one
    assert fragment in ours[0]
    assert f"{path}:{line_of(text, marker)}:" in ours[0]
    assert f"name={name!r}" in ours[0]
    assert chain.diagnostics == tuple(ours)
    with pytest.raises(URDFValueError, match="strict mode") as info:
        ps.load_urdf(path, strict=True)
    assert info.value.line == line_of(text, marker)
    assert info.value.name == name


@pytest.mark.parametrize(('old', 'new'), [
    ('<mass value="1.0"/>', '<mass value="9.99e8"/>'),        # with l2's 1 kg: the total is within 1e9 kg
    (INERTIA, INERTIA.replace("0.01", "1e17")),
    ('<mass value="1.0"/>', '<mass value="1e-9"/>'),
    ('ixz="0"', 'ixz="2.4e-35"'),                       # rounding noise in real files (iCub)
    ('<origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis', '<origin xyz="2.67e-51 0 0.1" rpy="5.78e-66 0 0"/>\n    <axis'),
    ('<origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis', '<origin xyz="5e-324 0 0.1" rpy="0 0 2.2e-313"/>\n    <axis'),
    ('<mass value="1.0"/>', '<mass value="1e-320"/>'),
    ('<origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis', '<origin xyz="0 0 9.9e3" rpy="0 0 -1e6"/>\n    <axis'),
], ids=["mass-at-bound", "inertia-at-bound", "tiny-link-mass", "inertia-noise", "length-noise", "subnormal-noise",
        "subnormal-mass", "length-at-bound"])
def test_magnitudes_within_the_bounds_load_silently(old, new):
    text = BASE.replace(old, new, 1)
    assert text != BASE
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = ps.load_urdf(text, strict=True)
    assert chain.diagnostics == ()


def test_robot_at_the_bounds_has_finite_psd_mass_matrix_and_gravity():
    """1e9 kg in all, inertias of 1e17 kg m^2, links 9e3 m out, a prismatic joint driven to +-1e4 m: silent, sound."""
    inertial = '<inertial><origin xyz="{c} 0 0"/><mass value="5e8"/><inertia ixx="1e17" ixy="0" ixz="0" ' \
               'iyy="1e17" iyz="0" izz="1e17"/></inertial>'
    text = ('<robot name="big"><link name="base"/>'
            f'<link name="a">{inertial.format(c="5e3")}</link><link name="b">{inertial.format(c="-5e3")}</link>'
            '<joint name="slide" type="prismatic"><parent link="base"/><child link="a"/>'
            '<axis xyz="1 0 0"/><limit lower="-1e4" upper="1e4" effort="1" velocity="1"/></joint>'
            '<joint name="turn" type="continuous"><parent link="a"/><child link="b"/><origin xyz="0 4e3 0"/>'
            '<axis xyz="0 0 1"/></joint></robot>')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = ps.load_urdf(text, strict=True)
    q = np.array([[0.0, 0.0], [1e4, 1e6], [-1e4, -3.0], [1e4, 1e4]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        M = ps.mass_matrix(chain, q)
        g = ps.gravity_torque(chain, q)
    assert np.all(np.isfinite(M))
    assert np.all(np.isfinite(g))
    np.testing.assert_array_equal(M, np.swapaxes(M, -1, -2))
    # A prismatic joint moves every link along x: M_00 is the total mass, 1e9 kg.
    np.testing.assert_allclose(M[:, 0, 0], 1e9, rtol=1e-12)
    # The continuous joint turns b (point of the axis 4e3 m up, centre of mass 5e3 m from it) about z:
    # M_11 = izz + m r^2 = 1e17 + 5e8 * 2.5e7, whatever q.
    np.testing.assert_allclose(M[:, 1, 1], 1e17 + 5e8 * 2.5e7, rtol=1e-9)
    lam = np.linalg.eigvalsh(M)
    assert np.all(lam[:, 0] >= -1e-9 * lam[:, -1])


def test_axis_is_normalised_without_overflow_or_underflow():
    for xyz in ("0 1e200 0", "0 1e-200 0", "0 3e-310 0"):
        with pytest.warns(URDFWarning, match="not a unit vector"):
            chain = ps.load_urdf(j2_sub('<axis xyz="0 1 0"/>', f'<axis xyz="{xyz}"/>'))
        np.testing.assert_array_equal(chain.home_screws[1, :3], [0.0, 1.0, 0.0])


@pytest.mark.parametrize(('inertia', 'warned'), [
    ('ixx="1e49" ixy="0" ixz="0" iyy="1e49" iyz="0" izz="3e49"', "triangle inequality"),
    ('ixx="-1e49" ixy="0" ixz="0" iyy="1e49" iyz="0" izz="1e49"', "positive semi-definite"),
    ('ixx="1e-300" ixy="0" ixz="0" iyy="1e-300" iyz="0" izz="3e-300"', "triangle inequality"),
    ('ixx="1e-300" ixy="0" ixz="0" iyy="1e-300" iyz="0" izz="1.5e-300"', None),
], ids=["huge-triangle", "huge-not-psd", "tiny-triangle", "tiny-fine"])
def test_inertia_check_cannot_overflow_or_underflow(inertia, warned):
    """Entries near 1e49 (their squares overflow) or 1e-300 (theirs underflow) are judged like 1-sized ones."""
    text = l1_sub(INERTIA, inertia).replace('<mass value="1.0"/>', '<mass value="0"/>', 1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ps.load_urdf(text)
    assert [w for w in caught if not issubclass(w.category, URDFWarning)] == []
    ours = [str(w.message) for w in caught if issubclass(w.category, URDFWarning) and "principal moments" in str(w.message)]
    assert (len(ours) == 1 and warned in ours[0]) if warned else ours == []


def test_composed_doubts_total_mass_and_reach():
    """Each link within its bound, the robot beyond: one warning naming the robot, strict refuses."""
    many = BASE.replace('<mass value="1.0"/>', '<mass value="6e8"/>')          # two links of 6e8 kg: 1.2e9 kg
    far = BASE.replace('xyz="0.2 0 0"', 'xyz="9000 0 0"').replace(
        '<origin xyz="0 0 0.1" rpy="0 0 0"/>\n      <mass', '<origin xyz="9000 0 0.1" rpy="0 0 0"/>\n      <mass')
    for text, fragment in ((many, "total mass 1.2e+09 kg"), (far, "reach 18000")):
        with pytest.warns(URDFWarning, match=re.escape(fragment)) as caught:
            chain = ps.load_urdf(text)
        assert len(caught) == 1
        assert "<robot name='r'>" in str(caught[0].message)
        assert chain.diagnostics == (str(caught[0].message),)
        with pytest.raises(URDFValueError, match="strict mode"):
            ps.load_urdf(text, strict=True)


def _with_link(model, name, **changes):
    links = dict(model.links)
    links[name] = dataclasses.replace(links[name], **changes)
    return dataclasses.replace(model, links=links)


def test_composed_bound_refuses_models_built_without_the_parser():
    """build_chain checks the products itself: a hand-built model with mass 1e251 kg (finite arrays) is refused."""
    model = _with_link(parse_urdf(BASE), "l2", mass=1e251)
    with pytest.raises(URDFValueError, match="numbers too large together") as info:
        build_chain(model)
    assert info.value.name == "l2"
    assert info.value.element == "link"
    with pytest.raises(InvalidInputError, match="gravity of magnitude"):
        build_chain(parse_urdf(BASE), gravity=(0.0, 0.0, -1e250))


def test_bounds_are_the_documented_ones():
    assert (checks.MAX_MASS, checks.MAX_LENGTH, checks.MAX_ANGLE) == (1e9, 1e4, 1e6)
    assert checks.MAX_INERTIA == checks.MAX_MASS * checks.MAX_LENGTH ** 2
    # the sixth power of the refusal bound is a double, the seventh is not
    assert int(math.log10(np.finfo(float).max) // math.log10(checks.REFUSE_ABOVE)) == 6


def test_free_base_translated_to_the_length_bound_keeps_finite_dynamics():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = ps.load_urdf(BASE.replace('<link name="base"/>', '<link name="base"><inertial><mass value="1"/>'
                                                                 f'<inertia {INERTIA}/></inertial></link>'),
                             floating_base=True, strict=True)
    q = np.zeros((3, chain.nq))
    q[:, 6] = 1.0                                         # (x, y, z, qx, qy, qz, qw): no rotation
    q[0, :3], q[1, :3] = checks.MAX_LENGTH, -checks.MAX_LENGTH
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        M = ps.mass_matrix(chain, q)
        g = ps.gravity_torque(chain, q)
    assert np.all(np.isfinite(M))
    assert np.all(np.isfinite(g))
    np.testing.assert_allclose(M, np.swapaxes(M, -1, -2), rtol=0, atol=1e-12 * np.abs(M).max())
    np.testing.assert_allclose(M[:, 3, 3], 3.0, rtol=1e-12)      # the free base's linear block: the total mass
