"""A URDF as an editable tree: the links and joints, their frames and inertias, written back as plain text.

The reduction (:mod:`.edits`) changes a URDF by small steps; every step works on a :class:`Document`, a
parsed copy of the text (defused XML, as the loader reads it). The frames follow the URDF: a joint's
``<origin>`` places its child link's frame in its parent link's frame, ``T = (R(rpy), xyz)`` with
``R(rpy) = Rz(yaw) Ry(pitch) Rx(roll)`` (:func:`~phasescrew.model.frames.rpy_matrix`); a link's
``<inertial>`` gives its mass ``m``, its centre of mass ``c`` and its rotational inertia ``I_c`` about ``c``
in the frame ``R(rpy_inertial)``. Numbers are written back in their shortest form that reads back as the
same float (``repr``), integers without ``.0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.etree import ElementTree as ET

import numpy as np
from defusedxml.ElementTree import fromstring

from ..model.frames import rpy_matrix

__all__ = ["Document", "Inertial", "number_text", "vector_text", "matrix_rpy", "lump", "MOVING_TYPES"]

#: Joint types with a degree of freedom the reduction may freeze.
MOVING_TYPES = ("revolute", "continuous", "prismatic")
_PRODUCTS = ("ixy", "ixz", "iyz")


def number_text(x: float) -> str:
    """The shortest text that reads back as ``x`` (``1`` not ``1.0``, ``0`` not ``-0.0``)."""
    x = float(x)
    if x == 0:
        return "0"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def vector_text(v) -> str:
    return " ".join(number_text(x) for x in v)


def matrix_rpy(R: np.ndarray) -> np.ndarray:
    """The URDF roll-pitch-yaw of a rotation matrix (the inverse of ``rpy_matrix``; pitch in [-pi/2, pi/2])."""
    R = np.asarray(R, dtype=float)
    sp = -R[2, 0]
    if abs(sp) >= 1.0 - 1e-12:                      # gimbal lock: roll folded into yaw
        p = math.copysign(math.pi / 2, sp)
        r = 0.0
        y = math.atan2(-R[0, 1], R[1, 1])
    else:
        p = math.asin(sp)
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    return np.array([r, p, y])


def _floats(text: str | None, n: int, default: float = 0.0) -> np.ndarray:
    if text is None:
        return np.full(n, default)
    parts = text.split()
    return np.array([float(x) for x in parts[:n]] + [default] * (n - len(parts)))


@dataclass(frozen=True)
class Inertial:
    """A link's inertial: ``mass``, ``com`` (3,) and ``inertia`` (3, 3) about the centre of mass, all in the link frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def lump(parts) -> Inertial | None:
    """The inertial of rigidly joined bodies ``[Inertial, ...]`` (each in one common frame).

    ``m = sum m_i``, ``c = sum m_i c_i / m`` and ``I_c = sum (I_i + m_i (|d_i|^2 1 - d_i d_i^T))`` with
    ``d_i = c_i - c`` (the parallel-axis theorem); bodies without mass contribute their rotational inertia
    only. ``None`` when there is nothing to lump.
    """
    parts = [p for p in parts if p is not None]
    if not parts:
        return None
    m = sum(p.mass for p in parts)
    c = sum(p.mass * p.com for p in parts) / m if m > 0 else parts[0].com
    inertia = np.zeros((3, 3))
    for p in parts:
        d = p.com - c
        inertia += p.inertia + p.mass * (float(d @ d) * np.eye(3) - np.outer(d, d))
    return Inertial(float(m), np.asarray(c, dtype=float), 0.5 * (inertia + inertia.T))


class Document:
    """An editable URDF: ``Document(text)``; :meth:`text` writes it back. Edits change it in place."""

    def __init__(self, text: str) -> None:
        self.root = fromstring(text.encode("utf-8"))
        if self.root.tag != "robot":
            raise ValueError(f"not a URDF: the root element is <{self.root.tag}>, not <robot>")

    def copy(self) -> Document:
        new = Document.__new__(Document)
        new.root = _deepcopy(self.root)
        return new

    def text(self) -> str:
        """The URDF, indented two spaces, one element per line."""
        root = _deepcopy(self.root)
        for el in root.iter():
            if el.text is not None and not el.text.strip():
                el.text = None
            el.tail = None
            _normalise_numbers(el)
        ET.indent(root, space="  ")
        return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"

    # ------------------------------------------------------------------ the tree
    def links(self) -> dict[str, ET.Element]:
        return {el.get("name", ""): el for el in self.root.findall("link")}

    def joints(self) -> dict[str, ET.Element]:
        return {el.get("name", ""): el for el in self.root.findall("joint")}

    @staticmethod
    def parent_of(joint: ET.Element) -> str:
        el = joint.find("parent")
        return "" if el is None else el.get("link", "")

    @staticmethod
    def child_of(joint: ET.Element) -> str:
        el = joint.find("child")
        return "" if el is None else el.get("link", "")

    @staticmethod
    def kind(joint: ET.Element) -> str:
        return joint.get("type", "")

    def root_link(self) -> str:
        children = {self.child_of(j) for j in self.joints().values()}
        roots = [name for name in self.links() if name not in children]
        if len(roots) != 1:
            raise ValueError(f"expected one root link, found {roots}")
        return roots[0]

    def parent_joint(self, link: str) -> ET.Element | None:
        return next((j for j in self.joints().values() if self.child_of(j) == link), None)

    def child_joints(self, link: str) -> list[ET.Element]:
        return [j for j in self.root.findall("joint") if self.parent_of(j) == link]

    def subtree(self, link: str) -> list[str]:
        """``link`` and every link below it, depth first in document order."""
        out, todo = [], [link]
        while todo:
            name = todo.pop()
            out.append(name)
            todo.extend(reversed([self.child_of(j) for j in self.child_joints(name)]))
        return out

    def depth(self, link: str) -> int:
        d, j = 0, self.parent_joint(link)
        while j is not None:
            d += 1
            j = self.parent_joint(self.parent_of(j))
        return d

    def moving_joints(self) -> list[str]:
        return [n for n, j in self.joints().items() if self.kind(j) in MOVING_TYPES]

    def fixed_joints(self) -> list[str]:
        return [n for n, j in self.joints().items() if self.kind(j) == "fixed"]

    # ------------------------------------------------------------------ frames and inertias
    @staticmethod
    def origin(el: ET.Element | None) -> tuple[np.ndarray, np.ndarray]:
        """``(xyz, rpy)`` of the ``<origin>`` child of ``el`` (zeros when absent)."""
        o = None if el is None else el.find("origin")
        return (_floats(None if o is None else o.get("xyz"), 3), _floats(None if o is None else o.get("rpy"), 3))

    @staticmethod
    def set_origin(el: ET.Element, xyz, rpy) -> None:
        o = el.find("origin")
        if o is None:
            o = ET.Element("origin")
            el.insert(0, o)
        o.set("xyz", vector_text(xyz))
        o.set("rpy", vector_text(rpy))

    @staticmethod
    def transform(el: ET.Element | None) -> np.ndarray:
        """The 4x4 transform of ``el``'s ``<origin>``."""
        xyz, rpy = Document.origin(el)
        T = np.eye(4)
        T[:3, :3] = rpy_matrix(rpy)
        T[:3, 3] = xyz
        return T

    @staticmethod
    def set_transform(el: ET.Element, T: np.ndarray) -> None:
        Document.set_origin(el, T[:3, 3], matrix_rpy(T[:3, :3]))

    def inertial(self, link: str) -> Inertial | None:
        """The link's inertial in its own frame (``None`` without an ``<inertial>``)."""
        el = self.links()[link].find("inertial")
        if el is None:
            return None
        m_el, i_el = el.find("mass"), el.find("inertia")
        mass = float(m_el.get("value", "0")) if m_el is not None else 0.0
        xyz, rpy = self.origin(el)
        I = np.zeros((3, 3))
        if i_el is not None:
            g = {k: float(i_el.get(k, "0")) for k in ("ixx", "iyy", "izz", *_PRODUCTS)}
            I = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]],
                          [g["ixz"], g["iyz"], g["izz"]]])
        R = rpy_matrix(rpy)
        return Inertial(mass, xyz, R @ I @ R.T)

    def set_inertial(self, link: str, inertial: Inertial | None) -> None:
        """Write ``inertial`` (in the link frame) as the link's ``<inertial>``, its frame unrotated."""
        el = self.links()[link]
        for old in el.findall("inertial"):
            el.remove(old)
        if inertial is None:
            return
        new = ET.Element("inertial")
        ET.SubElement(new, "origin", xyz=vector_text(inertial.com), rpy="0 0 0")
        ET.SubElement(new, "mass", value=number_text(inertial.mass))
        I = inertial.inertia
        ET.SubElement(new, "inertia", ixx=number_text(I[0, 0]), ixy=number_text(I[0, 1]), ixz=number_text(I[0, 2]),
                      iyy=number_text(I[1, 1]), iyz=number_text(I[1, 2]), izz=number_text(I[2, 2]))
        el.insert(0, new)

    def counts(self) -> tuple[int, int, int]:
        """``(links, joints, moving joints)``."""
        return len(self.links()), len(self.joints()), len(self.moving_joints())


#: Attributes that hold one number, per element (written back in their shortest form; same float).
_SCALARS = {"mass": ("value",), "inertia": ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"),
            "limit": ("lower", "upper", "effort", "velocity"), "dynamics": ("damping", "friction")}


def _normalise_numbers(el: ET.Element) -> None:
    """Write the numbers of ``el`` in their shortest form (the same floats: ``0.0`` as ``0``, ``1e-3`` as
    ``0.001``); an attribute that does not read as numbers is left as written."""
    for attr in ("xyz", "rpy"):
        raw = el.get(attr)
        if raw is not None:
            try:
                el.set(attr, vector_text(float(x) for x in raw.split()))
            except ValueError:
                pass
    for attr in _SCALARS.get(el.tag, ()):
        raw = el.get(attr)
        if raw is not None:
            try:
                el.set(attr, number_text(float(raw)))
            except ValueError:
                pass


def _deepcopy(el: ET.Element) -> ET.Element:
    new = ET.Element(el.tag, dict(el.attrib))
    new.text, new.tail = el.text, el.tail
    for child in el:
        new.append(_deepcopy(child))
    return new


def transformed(inertial: Inertial | None, T: np.ndarray) -> Inertial | None:
    """``inertial`` (given in a frame ``B``) expressed in the frame ``A`` where ``T`` places ``B``."""
    if inertial is None:
        return None
    R = T[:3, :3]
    return Inertial(inertial.mass, R @ inertial.com + T[:3, 3], R @ inertial.inertia @ R.T)


__all__ += ["transformed"]
