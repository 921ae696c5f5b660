"""URDF variants: the robot's file with one reading changed, loaded as a :class:`~phasescrew.Chain`.

An :class:`Edit` changes the URDF text of the chain (through
:mod:`xml.etree.ElementTree`, on the text the loader already accepted) in
the way one importer's reading differs from the file as written: an axis
reversed, an inertial rotation dropped, a link without ``<inertial>``
given a default, a fixed body dropped or re-hung, a joint origin's ``rpy``
read in another convention. :func:`variant_chain` applies edits and loads the
result with phasescrew's own loader (warnings silenced: a variant may well
hold an inertia that is not physical, that is the point); the reference is
then evaluated on it through the one reference path
(:class:`phasescrew.reference.PinocchioReference`).

:class:`Layout` reads the parsed file (:func:`phasescrew.model.urdf.parse_urdf`)
once: which moving body each link belongs to, the links fixed to the root,
the fixed children of each link, the root-to-leaf paths.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass
from collections.abc import Callable
from xml.etree import ElementTree as ET

import numpy as np

from ..errors import URDFWarning
from ..model.record import ROOT_JOINT, Chain
from ..model.load import load_urdf
from ..model.mjcf_build import links_of
from ..model.frames import rpy_matrix
from ..model.urdf import URDFModel, parse_urdf
from .localize import joint_depths

__all__ = ["Edit", "Layout", "variant_chain", "rpy_from_matrix", "rpy_moving_axes", "rpy_reversed",
           "set_axis", "set_inertial", "drop_inertial", "default_inertial", "set_joint_rpy", "set_joint_origin",
           "set_joint_type",
           "set_parent", "repeat_segment",
           "move_inertial_by"]


def rpy_from_matrix(R) -> tuple[float, float, float]:
    """URDF ``rpy`` (fixed axes X-Y-Z, ``R = Rz(y) Ry(p) Rx(r)``) of a rotation matrix; inverse of ``rpy_matrix``."""
    R = np.asarray(R, dtype=float)
    sp = -float(np.clip(R[2, 0], -1.0, 1.0))
    p = math.asin(sp)
    if abs(sp) < 1.0 - 1e-12:
        r = math.atan2(R[2, 1], R[2, 2])
        y = math.atan2(R[1, 0], R[0, 0])
    else:                                   # gimbal lock: roll and yaw share one axis; put it all in yaw
        r = 0.0
        y = math.atan2(-R[0, 1], R[1, 1])
    return (r, p, y)


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def rpy_moving_axes(rpy) -> np.ndarray:
    """``rpy`` read about moving axes X-Y-Z: ``R = Rx(r) Ry(p) Rz(y)`` (URDF's is ``Rz(y) Ry(p) Rx(r)``)."""
    r, p, y = rpy
    return _rx(r) @ _ry(p) @ _rz(y)


def rpy_reversed(rpy) -> np.ndarray:
    """``rpy`` read in the reverse order, as ``(y, p, r)``: ``R = Rz(r) Ry(p) Rx(y)``."""
    r, p, y = rpy
    return _rz(r) @ _ry(p) @ _rx(y)


# --------------------------------------------------------------------------- the file's layout

@dataclass(frozen=True)
class Layout:
    """What the edits and the search need to know about the chain's URDF (read once)."""

    model: URDFModel
    body_of: dict            # link name -> index of the moving joint whose body it is in (-1: fixed to the world;
                             # on a free base the root link's body is the free joint's)
    parent_joint: dict       # link name -> the joint whose child it is (absent for the root)
    depth: tuple             # per moving joint: number of moving ancestors
    leaves: tuple            # leaf link names, document order

    @classmethod
    def of(cls, chain: Chain) -> Layout:
        """The layout of the chain's URDF, or of the links and joints an MJCF chain was built from
        (:func:`~phasescrew.model.mjcf_build.links_of`: bodies as links, a body's joints as joints)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", URDFWarning)
            model = parse_urdf(chain.urdf_text) if chain.source_format == "urdf" else links_of(chain)
        index = {n: i for i, n in enumerate(chain.joint_names)}
        children = model.children()
        # On a free base the root link and what is welded to it move with the free joint ``root_joint``.
        root_body = index[ROOT_JOINT] if getattr(chain, "floating_base", False) else -1
        body_of, parent_joint = {model.root: root_body}, {}
        stack = [model.root]
        while stack:
            link = stack.pop()
            for j in children[link]:
                parent_joint[j.child] = j.name
                body_of[j.child] = index[j.name] if j.type != "fixed" else body_of[link]
                stack.append(j.child)
        depth = joint_depths(chain)
        leaves = tuple(n for n in model.links if not children[n] and n != model.root)
        return cls(model, body_of, parent_joint, tuple(depth), leaves)

    def fixed_children(self, link: str) -> list[str]:
        """Links welded to ``link`` by fixed joints, document order."""
        return [j.child for j in self.model.children()[link] if j.type == "fixed"]

    def path_to(self, link: str) -> list[str]:
        """Links from the root to ``link``, both included."""
        out = [link]
        while out[-1] in self.parent_joint:
            out.append(self.model.joints[self.parent_joint[out[-1]]].parent)
        return out[::-1]

    def fixed_offset(self, link: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """``(R, p, joints)``: the fixed joints' transform from ``link``'s nearest moving (or root) frame to it.

        Walks up through fixed joints only; ``joints`` are those crossed,
        nearest first.
        """
        R, p, crossed = np.eye(3), np.zeros(3), []
        while link in self.parent_joint:
            j = self.model.joints[self.parent_joint[link]]
            if j.type != "fixed":
                break
            Rj = rpy_matrix(j.rpy)
            R, p = Rj @ R, Rj @ p + np.asarray(j.xyz, dtype=float)
            crossed.append(j.name)
            link = j.parent
        return R, p, crossed

    def last_of_branch(self, link: str) -> str:
        """The last link of ``link``'s subtree in depth-first document order."""
        children = self.model.children()
        while children[link]:
            link = children[link][-1].child
        return link

    def moving(self, link: str) -> bool:
        """True when the link moves (its body is a moving joint's)."""
        return self.body_of.get(link, -1) >= 0


# --------------------------------------------------------------------------- edits

@dataclass(frozen=True)
class Edit:
    """One change of the URDF: ``apply(root)`` edits the element tree in place; ``key`` names what it touches."""

    key: tuple                # ("link", name) or ("joint", name): two edits of one element do not combine
    apply: Callable[[ET.Element], None]


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _find(root: ET.Element, tag: str, name: str) -> ET.Element:
    for el in root:
        if _local(el.tag) == tag and el.get("name") == name:
            return el
    raise KeyError(f"no <{tag} name={name!r}> in the URDF")


def _child(el: ET.Element, tag: str, create: bool = False) -> ET.Element | None:
    for c in el:
        if _local(c.tag) == tag:
            return c
    if create:
        return ET.SubElement(el, tag)
    return None


def _made(el: ET.Element, tag: str) -> ET.Element:
    """``el``'s child ``tag``, made when it has none."""
    found = _child(el, tag)
    return found if found is not None else ET.SubElement(el, tag)


def _num(x: float) -> str:
    return repr(float(x))


def _vec(xs) -> str:
    return " ".join(_num(x) for x in xs)


def set_axis(joint: str, axis) -> Edit:
    """The joint's ``<axis xyz>`` replaced by ``axis``."""
    def apply(root):
        el = _find(root, "joint", joint)
        _made(el, "axis").set("xyz", _vec(axis))
    return Edit(("joint", joint), apply)


def set_joint_rpy(joint: str, rpy) -> Edit:
    """The joint's ``<origin rpy>`` replaced (its ``xyz`` kept)."""
    def apply(root):
        el = _find(root, "joint", joint)
        origin = _made(el, "origin")
        origin.set("rpy", _vec(rpy))
    return Edit(("joint", joint), apply)


def set_joint_origin(joint: str, xyz, rpy) -> Edit:
    """The joint's ``<origin>`` replaced."""
    def apply(root):
        origin = _made(_find(root, "joint", joint), "origin")
        origin.set("xyz", _vec(xyz))
        origin.set("rpy", _vec(rpy))
    return Edit(("joint", joint), apply)


def set_joint_type(joint: str, kind: str) -> Edit:
    """The joint's ``type`` replaced (a ``<limit>`` added when a revolute or prismatic joint needs one)."""
    def apply(root):
        el = _find(root, "joint", joint)
        el.set("type", kind)
        if kind in ("revolute", "prismatic") and _child(el, "limit") is None:
            ET.SubElement(el, "limit", lower="-3.14159", upper="3.14159", effort="1", velocity="1")
    return Edit(("joint", joint), apply)


def set_parent(joint: str, parent: str) -> Edit:
    """The joint hung on another parent link (its origin kept, now relative to the new parent)."""
    def apply(root):
        _made(_find(root, "joint", joint), "parent").set("link", parent)
    return Edit(("joint", joint), apply)


def repeat_segment(joint: str, child: str, suffix: str = "__twice") -> Edit:
    """The fixed joint and its child link repeated once more after themselves (what hung below moves along).

    The copy ``<child><suffix>`` hangs on ``child`` through a copy of the
    joint (same origin); every joint that hung on ``child`` hangs on the copy.
    """
    def apply(root):
        j = _find(root, "joint", joint)
        link = _find(root, "link", child)
        for el in root:
            if _local(el.tag) == "joint" and el is not j:
                parent = _child(el, "parent")
                if parent is not None and parent.get("link") == child:
                    parent.set("link", child + suffix)
        jd = copy.deepcopy(j)
        jd.set("name", joint + suffix)
        _made(jd, "parent").set("link", child)
        _made(jd, "child").set("link", child + suffix)
        ld = copy.deepcopy(link)
        ld.set("name", child + suffix)
        root.append(ld)
        root.append(jd)
    return Edit(("joint", joint), apply)


def set_inertial(link: str, mass: float, xyz, rpy, inertia) -> Edit:
    """The link's ``<inertial>`` replaced (created when absent): ``inertia`` 3x3 about the centre of mass."""
    I = np.asarray(inertia, dtype=float)

    def apply(root):
        el = _find(root, "link", link)
        old = _child(el, "inertial")
        if old is not None:
            el.remove(old)
        inertial = ET.SubElement(el, "inertial")
        ET.SubElement(inertial, "origin", xyz=_vec(xyz), rpy=_vec(rpy))
        ET.SubElement(inertial, "mass", value=_num(mass))
        ET.SubElement(inertial, "inertia", ixx=_num(I[0, 0]), ixy=_num(I[0, 1]), ixz=_num(I[0, 2]),
                      iyy=_num(I[1, 1]), iyz=_num(I[1, 2]), izz=_num(I[2, 2]))
    return Edit(("link", link), apply)


def drop_inertial(link: str) -> Edit:
    """The link's ``<inertial>`` removed."""
    def apply(root):
        el = _find(root, "link", link)
        old = _child(el, "inertial")
        if old is not None:
            el.remove(old)
    return Edit(("link", link), apply)


def default_inertial(link: str, mass: float = 1.0, inertia: float = 1.0) -> Edit:
    """A link without ``<inertial>`` given ``mass`` kg and ``inertia * 1`` at its origin (some importers' default)."""
    return set_inertial(link, mass, (0, 0, 0), (0, 0, 0), inertia * np.eye(3))


def move_inertial_by(link: str, model: URDFModel, R, p) -> Edit:
    """The link's inertial re-expressed as if it sat at ``(R, p) * (its origin)`` in the link frame.

    With ``(R, p)`` the inverse of the link's parent joint origin, the
    inertial is placed at the parent's frame instead of the link's: the
    joint's offset kept for what hangs below, dropped for the link's own
    mass.
    """
    ln = model.links[link]
    R = np.asarray(R, dtype=float)
    xyz = R @ np.asarray(ln.com_xyz) + np.asarray(p, dtype=float)
    rpy = rpy_from_matrix(R @ rpy_matrix(ln.com_rpy))
    return set_inertial(link, ln.mass, xyz, rpy, ln.inertia)


# --------------------------------------------------------------------------- the variant chain

@functools.lru_cache(maxsize=8)
def dynamics_text(text: str) -> str:
    """The URDF text without its ``<visual>`` and ``<collision>`` elements (nothing of the dynamics: the variants
    are parsed and loaded hundreds of times, and meshes are most of a file)."""
    root = ET.fromstring(text)
    for link in root:
        if _local(link.tag) == "link":
            for el in [c for c in link if _local(c.tag) in ("visual", "collision")]:
                link.remove(el)
    return ET.tostring(root, encoding="unicode")


def apply_edits(text: str, edits) -> str:
    """The URDF text with ``edits`` applied in order (its visual and collision elements left out)."""
    root = ET.fromstring(dynamics_text(text))
    for e in edits:
        e.apply(root)
    return ET.tostring(root, encoding="unicode")


def variant_chain(chain: Chain, edits=(), gravity_factor: float | None = None) -> Chain:
    """The chain's URDF with ``edits`` applied (and gravity scaled), loaded by phasescrew's loader.

    With the chain's model settings: a free base (``floating_base``) stays
    a free base and coupled mimic joints stay coupled (``mimic``), so a
    variant means the same reading of the file on that model.

    The variant keeps the chain's name and source; its joint order may
    differ (an edit can re-hang a subtree): outputs are mapped back by joint
    name by the caller. Loader warnings are silenced (the variant is a
    hypothesis, not a file a user wrote).
    """
    gravity = np.asarray(chain.gravity, dtype=float) * (1.0 if gravity_factor is None else float(gravity_factor))
    if not edits:
        return dataclasses.replace(chain, gravity=gravity)
    text = apply_edits(chain.urdf_text, edits)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", URDFWarning)
        out = load_urdf(text, gravity=gravity, floating_base=bool(getattr(chain, "floating_base", False)),
                        mimic=any(m >= 0 for m in getattr(chain, "mimic_master", ())))
    return dataclasses.replace(out, name=chain.name, source=chain.source)
