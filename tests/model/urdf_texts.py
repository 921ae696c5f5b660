"""The small two-link URDF the parser's tests edit, and the helpers that edit it (shared by the test modules of
this folder: test modules import this, never each other)."""

from __future__ import annotations

INERTIAL = ('    <inertial>\n      <origin xyz="0 0 0.1" rpy="0 0 0"/>\n      <mass value="1.0"/>\n'
            '      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>\n    </inertial>\n')
BASE = (
    '<robot name="r">\n'
    '  <link name="base"/>\n'
    '  <link name="l1">\n' + INERTIAL + '  </link>\n'
    '  <link name="l2">\n' + INERTIAL.replace('ixx="0.01"', 'ixx="0.02"') + '  </link>\n'
    '  <joint name="j1" type="revolute">\n'
    '    <parent link="base"/>\n'
    '    <child link="l1"/>\n'
    '    <origin xyz="0 0 0.1" rpy="0 0 0"/>\n'
    '    <axis xyz="0 0 1"/>\n'
    '    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n'
    '  </joint>\n'
    '  <joint name="j2" type="revolute">\n'
    '    <parent link="l1"/>\n'
    '    <child link="l2"/>\n'
    '    <origin xyz="0.2 0 0" rpy="0 0 0"/>\n'
    '    <axis xyz="0 1 0"/>\n'
    '    <limit lower="-1" upper="1" effort="1" velocity="1"/>\n'
    '  </joint>\n'
    '</robot>\n'
)
EXTRA = "</robot>\n"


def mutate(old: str, new: str, count: int = 1, text: str = BASE) -> str:
    assert old in text, old
    return text.replace(old, new, count)


def j2_sub(old: str, new: str) -> str:
    """Replace ``old`` inside joint j2 only."""
    head, tail = BASE.split('<joint name="j2"')
    assert old in tail, old
    return head + '<joint name="j2"' + tail.replace(old, new, 1)


def l1_sub(old: str, new: str) -> str:
    """Replace ``old`` inside link l1 only."""
    head, tail = BASE.split('<link name="l1">')
    assert old in tail, old
    return head + '<link name="l1">' + tail.replace(old, new, 1)


def line_of(text: str, marker: str, nth: int = 1) -> int:
    """1-based line of the ``nth`` line holding ``marker`` (from the fixture, not the parser)."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if marker in line]
    assert len(hits) >= nth, marker
    return hits[nth - 1]
