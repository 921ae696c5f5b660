"""Bad and doubtful URDFs: one small inline fixture per case.

Errors: the exception class, the element's name in the message, the line
(counted from the fixture text itself) and, for files, the path. Warnings:
the warning, a successful load, the diagnostic kept once in
``Chain.diagnostics``, and the strict-mode error. Also: DTDs refused fast,
the size cap, a 3000-link chain without recursion, and what
:func:`phasescrew.reference.loader_notes.pinocchio_notes` says about such files.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.model import urdf as urdf_mod
from phasescrew.model import xml_safety
from phasescrew.errors import URDFError, URDFWarning
from phasescrew.reference.loader_notes import pinocchio_notes

from urdf_texts import BASE, EXTRA, INERTIAL, j2_sub, l1_sub, line_of, mutate


def test_base_fixture_loads_clean():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        chain = ps.load_urdf(BASE, strict=True)
    assert chain.joint_names == ("j1", "j2")
    assert chain.diagnostics == ()


# (id, text, name in the message, marker of the expected line (or None), fragment of the reason)
ERROR_CASES = [
    ("missing-parent", mutate('<parent link="base"/>', '<parent link="nowhere"/>'),
     "j1", '<joint name="j1"', "'nowhere' does not exist"),
    ("missing-child", j2_sub('<child link="l2"/>', '<child link="ghost"/>'),
     "j2", '<joint name="j2"', "'ghost' does not exist"),
    ("no-parent-element", mutate('    <parent link="base"/>\n', ""), "j1", '<joint name="j1"', "<parent"),
    ("duplicate-link", mutate(EXTRA, '  <link name="l2"/>\n' + EXTRA), "l2", '<link name="l2"/>', "duplicate link"),
    ("duplicate-joint", mutate(EXTRA, '  <link name="l3"/>\n  <joint name="j2" type="fixed"><parent link="l2"/>'
                                      '<child link="l3"/></joint>\n' + EXTRA),
     "j2", '<joint name="j2" type="fixed"', "duplicate joint"),
    ("self-parent", mutate(EXTRA, '  <link name="c"/>\n  <joint name="jc" type="fixed"><parent link="c"/>'
                                  '<child link="c"/></joint>\n' + EXTRA), "jc", '<joint name="jc"', "own parent"),
    ("child-of-two", mutate(EXTRA, '  <joint name="j3" type="fixed"><parent link="base"/><child link="l2"/>'
                                   '</joint>\n' + EXTRA), "j3", '<joint name="j3"', "'j2'"),
    ("unknown-type", mutate('type="revolute"', 'type="banana"'), "j1", '<joint name="j1"', "unknown joint type"),
    ("missing-type", mutate(' type="revolute"', ''), "j1", '<joint name="j1"', "type="),
    ("mimic-self", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="j2"/>'),
     "j2", '<mimic joint="j2"', "itself"),
    ("mimic-no-joint", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic multiplier="1"/>'),
     "j2", "<mimic", "joint="),
    ("axis-zero", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), "j2", '<axis xyz="0 0 0"', "zero joint axis"),
    ("axis-no-xyz", j2_sub('<axis xyz="0 1 0"/>', '<axis/>'), "j2", "<axis/>", "no xyz"),
    ("axis-two-numbers", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1"/>'), "j2", '<axis xyz="0 1"', "3 numbers"),
    ("origin-four-numbers", mutate('<origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis',
                                   '<origin xyz="0 0 0.1 0" rpy="0 0 0"/>\n    <axis'),
     "j1", '<origin xyz="0 0 0.1 0"', "3 numbers"),
    ("rpy-empty", j2_sub('rpy="0 0 0"', 'rpy=""'), "j2", 'rpy=""', "3 numbers"),
    ("negative-mass", l1_sub('<mass value="1.0"/>', '<mass value="-1.0"/>'), "l1", '<mass value="-1.0"', "negative"),
    ("link-no-name", mutate('<link name="base"/>', '<link/>'), None, "<link/>", "without a name"),
    ("joint-no-name", mutate('<joint name="j1" type="revolute">', '<joint type="revolute">'),
     None, '<joint type="revolute">', "without a name"),
    ("no-link", '<robot name="r">\n</robot>\n', "r", "<robot", "no <link>"),
    ("two-roots", mutate(EXTRA, '  <link name="island"/>\n' + EXTRA), "r", "<robot", "'island'"),
    ("cycle", mutate(EXTRA, '  <link name="a"/>\n  <link name="b"/>\n'
                            '  <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
                            '  <joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint>\n' + EXTRA),
     "ja", '<joint name="ja"', "cycle"),
    ("overflow", mutate('<origin xyz="0 0 0.1" rpy="0 0 0"/>\n    <axis', '<origin xyz="1e300 0 0.1" rpy="0 0 0"/>\n    <axis'),
     "j1", '<origin xyz="1e300', "xyz='1e300 0 0.1': 1e+300 m is over 1e+50: numbers too large"),
    ("root-not-robot", '<sdf version="1.6">\n  <model name="m"/>\n</sdf>\n', None, "<sdf", "not <robot>"),
]

JUNK_NUMBERS = ["nan", "NaN", "inf", "-inf", "1,5", "1_0", "abc", "", " ", "0x1", "1e999", "\u0661", "1.2.3", "--1",
                "1e", "e5", "."]
# Junk numbers inside an <inertial> load as urdfdom reads them, with a warning (tests/model/test_urdfdom_leniency.py).
JUNK_SITES = {
    "limit": ('<limit lower="-1"', '<limit lower="{}"', "j1"),
    "joint-origin": ('<origin xyz="0.2 0 0"', '<origin xyz="0.2 {} 0"', "j2"),
}
for site, (old, new, who) in JUNK_SITES.items():
    for junk in JUNK_NUMBERS:
        if site == "joint-origin" and not junk.strip():
            continue          # an empty component is a wrong count, tested above
        text = j2_sub(old, new.format(junk)) if who == "j2" else mutate(old, new.format(junk))
        marker = new.format(junk).split("\n")[0]
        ERROR_CASES.append((f"junk-{site}-{junk!r}", text, who, marker, ""))


@pytest.mark.parametrize(("case_id", "text", "name", "marker", "fragment"), ERROR_CASES, ids=[c[0] for c in ERROR_CASES])
@pytest.mark.parametrize("as_file", [False, True], ids=["text", "file"])
def test_error_names_file_line_element(tmp_path, case_id, text, name, marker, fragment, as_file):
    source = text
    if as_file:
        source = tmp_path / f"{case_id.replace(' ', '_').replace('/', '_')[:40]}.urdf"
        source.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        with pytest.raises(URDFError) as info:
            ps.load_urdf(source)
    err = info.value
    msg = str(err)
    assert isinstance(err, ValueError)
    assert fragment in msg
    if name is not None:
        assert f"name={name!r}" in msg or repr(name) in msg
    if marker is not None:
        assert err.line == line_of(text, marker), msg
        if as_file:
            assert f"{source}:{err.line}:" in msg
        else:
            assert f"line {err.line}" in msg
    if as_file:
        assert str(source) in msg
    assert "\n" not in msg


def test_two_roots_are_listed():
    text = mutate(EXTRA, '  <link name="island"/>\n  <link name="atoll"/>\n' + EXTRA)
    with pytest.raises(URDFError, match="more than one root") as info:
        ps.load_urdf(text)
    for root in ("'base'", "'island'", "'atoll'"):
        assert root in str(info.value)


def test_child_of_two_joints_names_both():
    text = mutate(EXTRA, '  <joint name="j3" type="fixed"><parent link="base"/><child link="l2"/></joint>\n' + EXTRA)
    with pytest.raises(URDFError) as info:
        ps.load_urdf(text)
    assert "'j2'" in str(info.value)
    assert "'j3'" in str(info.value)
    assert "'l2'" in str(info.value)


def test_cycle_names_its_joints():
    text = mutate(EXTRA, '  <link name="a"/>\n  <link name="b"/>\n  <link name="c"/>\n'
                         '  <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
                         '  <joint name="jb" type="fixed"><parent link="b"/><child link="c"/></joint>\n'
                         '  <joint name="jc" type="fixed"><parent link="c"/><child link="a"/></joint>\n' + EXTRA)
    with pytest.raises(URDFError, match="cycle") as info:
        ps.load_urdf(text)
    assert all(f"'{j}'" in str(info.value) for j in ("ja", "jb", "jc"))


def test_everything_in_a_cycle_has_no_root():
    text = ('<robot name="loop">\n  <link name="a"/>\n  <link name="b"/>\n'
            '  <joint name="ja" type="fixed"><parent link="a"/><child link="b"/></joint>\n'
            '  <joint name="jb" type="fixed"><parent link="b"/><child link="a"/></joint>\n</robot>\n')
    with pytest.raises(URDFError, match="no root link") as info:
        ps.load_urdf(text)
    assert "'ja'" in str(info.value)
    assert "'jb'" in str(info.value)


# --------------------------------------------------------------------------- not XML, not URDF

@pytest.mark.parametrize(("text", "fragment"), [
    ("", "empty"),
    ("   \n\t ", "empty"),
    ("<!-- only a comment -->\n", "truncated"),
    ("this is < not XML", "not well-formed"),
    ("<robot name='r'><link name='a'></robot>", "not well-formed"),
    (BASE[: len(BASE) // 2], "truncated"),
    (BASE + "<robot/>", "not well-formed"),
    ("<robot name='r'>\x00</robot>", "not well-formed"),
], ids=["empty", "blank", "comment-only", "non-xml", "mismatched", "truncated", "two-roots-xml", "nul"])
def test_not_xml(text, fragment):
    with pytest.raises(URDFError, match=fragment):
        ps.load_urdf(text)


def test_non_xml_file_and_missing_file(tmp_path):
    path = tmp_path / "junk.urdf"
    path.write_bytes(b"hello world, no markup at all\n")
    with pytest.raises(URDFError, match="not well-formed") as info:
        ps.load_urdf(path)
    assert str(path) in str(info.value)
    with pytest.raises(URDFError, match="no such URDF file"):
        ps.load_urdf(tmp_path / "absent.urdf")
    with pytest.raises(URDFError, match="not a file"):
        ps.load_urdf(tmp_path)
    empty = tmp_path / "empty.urdf"
    empty.write_bytes(b"")
    with pytest.raises(URDFError, match="empty") as info:
        ps.load_urdf(empty)
    assert str(empty) in str(info.value)


def test_bad_encoding_is_an_error(tmp_path):
    path = tmp_path / "latin.urdf"
    path.write_bytes(BASE.replace('name="r"', 'name="r\xe9"').encode("latin-1"))
    with pytest.raises(URDFError, match="not valid utf-8"):
        ps.load_urdf(path)
    path.write_bytes(b'<?xml version="1.0" encoding="latin-1"?>\n'
                     + BASE.replace('name="r"', 'name="r\xe9"').encode("latin-1"))
    assert ps.load_urdf(path).name == "r\xe9"        # the declared encoding is honoured


# --------------------------------------------------------------------------- xacro

XACRO_BODY = '  <xacro:property name="w" value="1"/>\n'


@pytest.mark.parametrize("uri", ["http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro",
                                 "http://wiki.ros.org/xacro"])
def test_xacro_elements_need_xacro(uri):
    text = mutate('<robot name="r">\n', f'<robot name="r" xmlns:xacro="{uri}">\n' + XACRO_BODY)
    with pytest.raises(URDFError, match="run xacro first") as info:
        ps.load_urdf(text)
    assert info.value.line == line_of(text, "<xacro:property")
    assert "'w'" in str(info.value)


@pytest.mark.parametrize(("text", "marker"), [
    (mutate('<robot name="r">\n', '<robot name="r">\n  <xacro:include filename="arm.xacro"/>\n'), "<xacro:include"),
    (mutate('<limit lower="-1"', '<limit lower="${-pi}"'), '${-pi}'),
    (mutate('<link name="base"/>', '<link name="base"><visual><geometry><mesh filename="$(find arm)/b.stl"/>'
                                   '</geometry></visual></link>'), "$(find"),
    (mutate('<robot name="r">\n', '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n')
     .replace('<link name="l2">', '<link name="l2" xacro:if="1">'), 'xacro:if'),
], ids=["undeclared-prefix", "dollar-brace", "dollar-paren", "xacro-attribute"])
def test_xacro_text_needs_xacro(text, marker):
    with pytest.raises(URDFError, match="run xacro first") as info:
        ps.load_urdf(text)
    assert info.value.line == line_of(text, marker)


def test_xacro_declaration_and_comments_do_not_count():
    text = mutate('<robot name="r">\n', '<robot name="r" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
                                        '  <!-- <xacro:macro name="m"> uses ${width} and $(find pkg) -->\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ps.load_urdf(text, strict=True).dof == 2


def test_xacro_macro_wrapper_without_links():
    text = ('<?xml version="1.0"?>\n<!-- autogenerated by xacro -->\n'
            '<robot xmlns:xacro="http://wiki.ros.org/xacro">\n  <!-- Author -->\n</robot>\n')
    with pytest.raises(URDFError, match="run xacro first") as info:
        ps.load_urdf(text)
    assert "no <link>" in str(info.value)
    with pytest.raises(URDFError, match="no <link>") as info:   # no declaration: no xacro hint
        ps.load_urdf('<robot name="r">\n</robot>\n')
    assert "xacro" not in str(info.value)


def test_default_namespace_is_ignored_like_urdfdom():
    text = mutate('<robot name="r">', '<robot name="r" xmlns="http://example.org/urdf">')
    assert ps.load_urdf(text).joint_names == ("j1", "j2")


# --------------------------------------------------------------------------- safety

BILLION_LAUGHS = ('<?xml version="1.0"?>\n<!DOCTYPE lolz [\n <!ENTITY lol "lol">\n'
                  + "".join(f' <!ENTITY lol{i} "{("&lol" + str(i - 1) + ";") * 10 if i > 1 else "&lol;" * 10}">\n'
                            for i in range(1, 10))
                  + ']>\n<robot name="&lol9;"><link name="a"/></robot>\n')


@pytest.mark.parametrize("text", [
    BILLION_LAUGHS,
    '<?xml version="1.0"?>\n<!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]>\n<robot name="&x;"/>\n',
    '<!DOCTYPE robot>\n<robot name="r"><link name="a"/></robot>\n',
    '<!DOCTYPE r SYSTEM "http://example.com/robot.dtd">\n<robot name="r"><link name="a"/></robot>\n',
], ids=["billion-laughs", "external-entity", "bare-doctype", "external-dtd"])
def test_dtds_and_entities_refused_before_any_expansion(text):
    with pytest.raises(URDFError, match="DTDs and entities are refused") as info:
        ps.load_urdf(text)
    assert info.value.line is not None


def test_size_cap(tmp_path):
    big = "<robot>" + " " * urdf_mod.MAX_BYTES + "</robot>"
    with pytest.raises(URDFError, match="cap"):
        ps.load_urdf(big)
    path = tmp_path / "huge.urdf"
    with open(path, "wb") as f:           # sparse: instant
        f.truncate(urdf_mod.MAX_BYTES + 1)
    with pytest.raises(URDFError, match="cap") as info:
        ps.load_urdf(path)
    assert str(path) in str(info.value)
    with pytest.raises(URDFError, match="cap"):
        ps.load_urdf(big.encode())


def test_element_cap(monkeypatch):
    monkeypatch.setattr(xml_safety, "MAX_ELEMENTS", 20)        # the cap the XML parser reads
    with pytest.raises(URDFError, match="more than 20 XML elements"):
        ps.load_urdf(BASE)


def test_wrong_source_type():
    with pytest.raises(TypeError):
        ps.load_urdf(42)


# --------------------------------------------------------------------------- warnings

WARNING_CASES = [
    ("inertia-not-psd", l1_sub('ixx="0.01"', 'ixx="-0.01"'), "l1", "<inertia ixx", "positive semi-definite"),
    ("inertia-triangle", l1_sub('izz="0.01"', 'izz="0.05"'), "l1", "<inertia ixx", "triangle inequality"),
    ("inertia-triangle-just-beyond-tolerance", l1_sub('izz="0.01"', 'izz="0.0201"'), "l1", "<inertia ixx",
     "triangle inequality"),
    ("massless-subtree", mutate(INERTIAL.replace('ixx="0.01"', 'ixx="0.02"'), ""),
     "j2", '<joint name="j2"', "massless subtree"),
    ("axis-not-unit", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>'), "j2", '<axis xyz="0 2 0"', "normalised"),
    ("revolute-without-limit", j2_sub('    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n', ''),
     "j2", '<joint name="j2"', "without <limit>"),
    ("prismatic-without-limit", j2_sub('    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n', '')
     .replace('<joint name="j2" type="revolute">', '<joint name="j2" type="prismatic">'),
     "j2", '<joint name="j2"', "prismatic joint without <limit>"),
    ("mimic-independent", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="j1"/>'),
     "j2", "<mimic", "independent joint"),
    ("mimic-missing-joint", j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="nobody"/>'),
     "j2", "<mimic", "'nobody', which does not exist"),
]


@pytest.mark.parametrize(("case_id", "text", "name", "marker", "fragment"), WARNING_CASES, ids=[c[0] for c in WARNING_CASES])
def test_warning_lenient_and_strict(tmp_path, case_id, text, name, marker, fragment):
    path = tmp_path / "doubt.urdf"
    path.write_text(text, encoding="utf-8")
    line = line_of(text, marker)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(path)
    ours = [w for w in caught if issubclass(w.category, URDFWarning)]
    assert len(ours) == 1, [str(w.message) for w in ours]        # issued once
    msg = str(ours[0].message)
    assert fragment in msg
    assert f"name={name!r}" in msg
    assert f"{path}:{line}:" in msg
    assert chain.diagnostics == (msg,)                            # kept once
    with pytest.raises(URDFError, match="strict mode") as info:
        ps.load_urdf(path, strict=True)
    assert info.value.reason.startswith(msg.split(">: ", 1)[1])   # the same finding
    assert info.value.line == line
    assert info.value.name == name


def test_massless_subtree_fixture_is_what_it_says():
    text = WARNING_CASES[3][1]
    assert text.count("<inertial>") == 1                # only l1 keeps its mass
    with pytest.warns(URDFWarning, match="massless"):
        chain = ps.load_urdf(text)
    assert chain.singular_joints == ("j2",)


def test_non_unit_axis_is_normalised():
    with pytest.warns(URDFWarning):
        chain = ps.load_urdf(j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 2 0"/>'))
    np.testing.assert_allclose(chain.home_screws[1, :3], [0.0, 1.0, 0.0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("inertia", [
    'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.020001"',      # 1e-6 over l1 + l2: within 1e-4 * trace
    'ixx="0" ixy="0" ixz="2.4e-35" iyy="0" iyz="0" izz="0"',              # a point mass with rounding noise
    'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"',           # a thin disc: triangle equality
    'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"',                    # a point mass
], ids=["within-tolerance", "point-mass-noise", "flat-disc", "point-mass"])
def test_inertia_within_tolerance_is_silent(inertia):
    text = l1_sub('ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"', inertia)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ps.load_urdf(text, strict=True)


def test_several_warnings_each_once():
    text = j2_sub('    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n', '')
    text = text.replace('<axis xyz="0 1 0"/>', '<axis xyz="0 3 0"/>\n    <mimic joint="j1"/>')
    text = text.replace('izz="0.01"', 'izz="0.05"', 1)          # link l1's inertia
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chain = ps.load_urdf(text)
    msgs = [str(w.message) for w in caught if issubclass(w.category, URDFWarning)]
    assert len(msgs) == 4
    assert len(set(msgs)) == 4
    assert tuple(msgs) == chain.diagnostics
    kinds = ["triangle inequality", "normalised", "without <limit>", "independent joint"]
    assert all(any(k in m for m in msgs) for k in kinds)
    with pytest.raises(URDFError, match="triangle inequality.*strict mode"):   # the first, in document order
        ps.load_urdf(text, strict=True)


# --------------------------------------------------------------------------- depth

def _long_chain(n: int) -> str:
    parts = ['<robot name="long">', '<link name="l0"/>']
    for i in range(1, n + 1):
        parts.append(f'<link name="l{i}"><inertial><mass value="1"/>'
                     '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')
        parts.append(f'<joint name="j{i}" type="continuous"><parent link="l{i - 1}"/><child link="l{i}"/>'
                     f'<origin xyz="{0.1 if i > 1 else 0} 0 0"/><axis xyz="0 0 1"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


def test_3000_link_chain_without_recursion():
    n = 3000
    assert sys.getrecursionlimit() < n                  # a recursive walk would fail
    chain = ps.load_urdf(_long_chain(n))
    assert chain.dof == n
    assert chain.parents[-1] == n - 2
    M = ps.mass_matrix(chain, np.zeros(n))
    # Analytic, planar at q = 0: every joint and centre of mass on the x axis at x_k = 0.1 (k - 1),
    # M_ij = sum_{k >= max(i, j)} [I_zz + m (x_k - x_i)(x_k - x_j)], m = 1, I_zz = 0.01.
    x = 0.1 * np.arange(n)
    s0 = np.cumsum(np.ones(n)[::-1])[::-1]
    s1 = np.cumsum(x[::-1])[::-1]
    s2 = np.cumsum((x * x)[::-1])[::-1]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    k = np.maximum(i, j)
    expected = 0.01 * s0[k] + s2[k] - (x[i] + x[j]) * s1[k] + x[i] * x[j] * s0[k]
    assert np.max(np.abs(M - expected)) <= 1e-12 * np.max(np.abs(expected))


# --------------------------------------------------------------------------- Pinocchio's view

@pytest.mark.parametrize(("text", "expected"), [
    (l1_sub('<mass value="1.0"/>', '<mass value="1,5"/>'), "loads it as massless"),
    (l1_sub(' ixy="0"', ''), "zero rotational inertia"),
    (mutate(EXTRA, '  <joint name="j3" type="fixed"><parent link="base"/><child link="l2"/></joint>\n' + EXTRA),
     "child of joints j2, j3: Pinocchio accepts it"),
    (j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 0 0"/>'), "zero axis"),
    (j2_sub('<axis xyz="0 1 0"/>', '<axis/>'), "zero axis"),
    (l1_sub('<mass value="1.0"/>', '<mass value="-1.0"/>'), "negative mass -1 as written"),
    (mutate(EXTRA, '  <link name="island"/>\n' + EXTRA), "refuses it too"),
    (j2_sub('type="revolute"', 'type="planar"'), "Pinocchio ignores the axis"),
    (j2_sub('<axis xyz="0 1 0"/>', '<axis xyz="0 1 0"/>\n    <mimic joint="j1"/>'), "independent joints"),
    (l1_sub('izz="0.01"', 'izz="0.05"'), "does not check inertia validity"),
], ids=["malformed-mass", "missing-ixy", "child-of-two", "zero-axis", "axis-no-xyz", "negative-mass",
        "two-roots", "planar-axis", "mimic", "bad-inertia"])
def test_pinocchio_notes(capfd, text, expected):
    notes = pinocchio_notes("<fixture>", text=text)
    assert any(expected in n for n in notes), notes
    assert all(isinstance(n, str) and "\n" not in n for n in notes)
    out, err = capfd.readouterr()
    assert out == ""
    assert err == ""


def test_pinocchio_notes_never_raise(tmp_path):
    assert pinocchio_notes(tmp_path / "absent.urdf")[0].startswith("not given to Pinocchio")
    assert pinocchio_notes("<x>", text="")
    assert pinocchio_notes("<x>", text=BILLION_LAUGHS)
    notes = pinocchio_notes("<x>", text=BASE)
    assert notes[0] == "Pinocchio loads it: 2 joints, nq=2, nv=2"
    assert "no difference" in notes[1]
