"""Implementations with one planted bug, for the reducer's tests (importable by a reproduce.py run from here).

``OneKilogram``: phasescrew's engine on the URDF read as some importers read it: every link without
``<inertial>`` is given 1 kg and unit inertia at its origin (PyBullet's behaviour, planted in code of our own).
"""

from __future__ import annotations

from xml.etree import ElementTree as ET

import phasescrew as ps

UNIT = '<inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1"/>' \
       '<inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>'


def one_kilogram(text: str) -> str:
    root = ET.fromstring(text)
    for link in root.findall("link"):
        if link.find("inertial") is None:
            link.insert(0, ET.fromstring(UNIT))
    return ET.tostring(root, encoding="unicode")


class OneKilogram:
    """A class constructed with the chain, as the protocol allows; the bug is in how it reads the URDF."""

    def __init__(self, chain) -> None:
        self.model = ps.load_urdf(one_kilogram(chain.urdf_text))

    def mass_matrix(self, chain, q):
        return ps.mass_matrix(self.model, q)

    def gravity_torque(self, chain, q):
        return ps.gravity_torque(self.model, q)

    def inverse_dynamics(self, chain, q, v, a):
        return ps.inverse_dynamics(self.model, q, v, a)

    def space_jacobian(self, chain, q):
        return ps.space_jacobian(self.model, q)
