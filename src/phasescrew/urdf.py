"""phasescrew's own URDF parser (never Pinocchio's).

``parse_urdf(source)`` reads a URDF (a path or the XML text) into a
:class:`URDFModel`: plain, validated data, links and joints as written, no
physics yet. :func:`phasescrew.chain.build_chain` turns it into a
:class:`~phasescrew.Chain`.

Safety: the XML goes through :mod:`defusedxml` with DTDs, entities and
external references forbidden, so "billion laughs" and external-entity files
are refused before any expansion; inputs larger than :data:`MAX_BYTES` are
refused unread.

Numbers are validated as text before conversion: URDF writes finite decimals
(``-1.5``, ``2e-3``); ``nan``, ``inf``, ``1_0``, ``1,5`` and words are errors
(Python's ``float()`` would accept some of them).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree as ET

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

from .errors import URDFError, URDFWarning

__all__ = ["URDFModel", "URDFLink", "URDFJoint", "parse_urdf", "MAX_BYTES", "JOINT_TYPES"]

MAX_BYTES = 64 * 1024 * 1024
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
XACRO_NS = "http://www.ros.org/wiki/xacro"
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


@dataclass(frozen=True)
class URDFLink:
    """A ``<link>``: mass, centre of mass and inertia as written (link frame)."""

    name: str
    mass: float = 0.0
    com_xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    com_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: rotational inertia about the centre of mass, in the ``<inertial><origin>`` frame
    inertia: tuple[tuple[float, ...], ...] = ((0.0,) * 3,) * 3
    has_inertial: bool = False
    line: int | None = None


@dataclass(frozen=True)
class URDFJoint:
    """A ``<joint>`` as written."""

    name: str
    type: str
    parent: str
    child: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    has_limit: bool = False
    lower: float | None = None
    upper: float | None = None
    mimic: str | None = None
    line: int | None = None


@dataclass(frozen=True)
class URDFModel:
    """A validated URDF tree: ``root`` link, links and joints by name."""

    name: str
    links: dict[str, URDFLink]
    joints: dict[str, URDFJoint]
    root: str
    source: str                    # the path, or "<string>"
    text: str = field(repr=False)
    sha256: str = ""
    diagnostics: tuple[str, ...] = ()

    def children(self) -> dict[str, list[URDFJoint]]:
        """Joints below each link, in document order."""
        out: dict[str, list[URDFJoint]] = {name: [] for name in self.links}
        for j in self.joints.values():
            out[j.parent].append(j)
        return out


class _Ctx:
    """Error/warning context: the file name, the line table and the strict flag."""

    def __init__(self, file: str | None, lines: dict[int, int], strict: bool) -> None:
        self.file = file
        self.lines = lines
        self.strict = strict
        self.diagnostics: list[str] = []

    def line(self, el) -> int | None:
        return self.lines.get(id(el)) if el is not None else None

    def error(self, reason: str, el=None, element: str | None = None, name: str | None = None) -> URDFError:
        if el is not None and element is None:
            element = el.tag
        return URDFError(reason, file=self.file, line=self.line(el), element=element, name=name)

    def warn(self, reason: str, el=None, element: str | None = None, name: str | None = None) -> None:
        err = self.error(reason, el, element, name)
        if self.strict:
            raise URDFError(str(err.reason) + " (strict mode)", file=err.file, line=err.line,
                            element=err.element, name=err.name)
        msg = str(err)
        self.diagnostics.append(msg)
        warnings.warn(msg, URDFWarning, stacklevel=4)


def _read_source(source) -> tuple[str, str | None]:
    """Return (text, file name or None). A str with '<' in it is URDF text."""
    if isinstance(source, (bytes, bytearray)):
        if len(source) > MAX_BYTES:
            raise URDFError(f"input is {len(source)} bytes, over the {MAX_BYTES}-byte cap")
        return bytes(source).decode("utf-8", errors="replace"), None
    if isinstance(source, os.PathLike) or (isinstance(source, str) and "<" not in source):
        path = Path(source)
        if not path.is_file():
            raise URDFError("no such URDF file", file=str(path))
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise URDFError(f"file is {size} bytes, over the {MAX_BYTES}-byte cap", file=str(path))
        try:
            return path.read_text(encoding="utf-8", errors="replace"), str(path)
        except OSError as exc:
            raise URDFError(f"cannot read: {exc.strerror}", file=str(path)) from None
    if isinstance(source, str):
        if len(source) > MAX_BYTES:
            raise URDFError(f"input is {len(source)} characters, over the {MAX_BYTES}-byte cap")
        return source, None
    raise TypeError(f"URDF source must be a path or URDF text, not {type(source).__name__}")


def _parse_xml(text: str, file: str | None) -> tuple[ET.Element, dict[int, int]]:
    if not text.strip():
        raise URDFError("empty input: no URDF to read", file=file)
    lines: dict[int, int] = {}
    keep: list = []

    class Target(ET.TreeBuilder):
        def start(self, tag, attrs):  # noqa: D401 - TreeBuilder protocol
            el = super().start(tag, attrs)
            lines[id(el)] = parser.parser.CurrentLineNumber
            keep.append(el)
            return el

    parser = DefusedXMLParser(target=Target(), forbid_dtd=True, forbid_entities=True, forbid_external=True)
    try:
        parser.feed(text)
        root = parser.close()
    except DefusedXmlException as exc:
        raise URDFError(f"DTDs and entities are refused (unsafe XML): {type(exc).__name__}", file=file) from None
    except ET.ParseError as exc:
        line = getattr(exc, "position", (None,))[0]
        raise URDFError(f"not well-formed XML: {exc}", file=file, line=line) from None
    return root, lines


def _number(text: str | None, ctx: _Ctx, el, attr: str, name: str | None) -> float:
    if text is None:
        raise ctx.error(f"missing attribute {attr!r}", el, name=name)
    t = text.strip()
    if not _NUMBER.fullmatch(t):
        raise ctx.error(f"attribute {attr}={text!r} is not a finite decimal number", el, name=name)
    value = float(t)
    if not math.isfinite(value):
        raise ctx.error(f"attribute {attr}={text!r} is not finite", el, name=name)
    return value


def _vector(el, attr: str, ctx: _Ctx, name: str | None, default=None, count: int = 3) -> tuple[float, ...]:
    text = el.get(attr) if el is not None else None
    if text is None:
        if default is None:
            raise ctx.error(f"missing attribute {attr!r}", el, name=name)
        return tuple(default)
    parts = text.split()
    if len(parts) != count:
        raise ctx.error(f"attribute {attr}={text!r} must hold {count} numbers, it holds {len(parts)}", el, name=name)
    return tuple(_number(p, ctx, el, attr, name) for p in parts)


def _check_xacro(root: ET.Element, ctx: _Ctx) -> None:
    for el in root.iter():
        tag = el.tag if isinstance(el.tag, str) else ""
        if tag.startswith("{" + XACRO_NS + "}") or tag.startswith("xacro:"):
            raise ctx.error("this is a xacro file, not a URDF: run xacro first", el, element=tag.split("}")[-1])
        for key, value in el.attrib.items():
            if "${" in value or "$(" in value:
                raise ctx.error(f"attribute {key}={value!r} holds a xacro expression: run xacro first",
                                el, name=el.get("name"))


def _parse_link(el, ctx: _Ctx) -> URDFLink:
    name = el.get("name")
    if not name:
        raise ctx.error("link without a name", el)
    inertial = el.find("inertial")
    if inertial is None:
        return URDFLink(name=name, line=ctx.line(el))
    origin = inertial.find("origin")
    xyz = _vector(origin, "xyz", ctx, name, (0, 0, 0))
    rpy = _vector(origin, "rpy", ctx, name, (0, 0, 0))
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise ctx.error("<inertial> without <mass>", inertial, element="link", name=name)
    mass = _number(mass_el.get("value"), ctx, mass_el, "value", name)
    if mass < 0:
        raise ctx.error(f"negative mass {mass}", mass_el, element="link", name=name)
    in_el = inertial.find("inertia")
    if in_el is None:
        raise ctx.error("<inertial> without <inertia>", inertial, element="link", name=name)
    vals = {k: _number(in_el.get(k), ctx, in_el, k, name) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    inertia = ((vals["ixx"], vals["ixy"], vals["ixz"]),
               (vals["ixy"], vals["iyy"], vals["iyz"]),
               (vals["ixz"], vals["iyz"], vals["izz"]))
    return URDFLink(name=name, mass=mass, com_xyz=xyz, com_rpy=rpy, inertia=inertia,
                    has_inertial=True, line=ctx.line(el))


def _parse_joint(el, ctx: _Ctx) -> URDFJoint:
    name = el.get("name")
    if not name:
        raise ctx.error("joint without a name", el)
    jtype = el.get("type")
    if jtype not in JOINT_TYPES:
        raise ctx.error(f"unknown joint type {jtype!r} (URDF knows {', '.join(JOINT_TYPES)})", el, name=name)
    if jtype not in SUPPORTED_JOINT_TYPES:
        raise ctx.error(f"joint type {jtype!r} is not supported yet (supported: {', '.join(SUPPORTED_JOINT_TYPES)})",
                        el, name=name)
    parent_el, child_el = el.find("parent"), el.find("child")
    if parent_el is None or not parent_el.get("link"):
        raise ctx.error("joint without <parent link=...>", el, name=name)
    if child_el is None or not child_el.get("link"):
        raise ctx.error("joint without <child link=...>", el, name=name)
    origin = el.find("origin")
    xyz = _vector(origin, "xyz", ctx, name, (0, 0, 0))
    rpy = _vector(origin, "rpy", ctx, name, (0, 0, 0))
    axis = (1.0, 0.0, 0.0)
    axis_el = el.find("axis")
    if axis_el is not None and jtype != "fixed":
        if axis_el.get("xyz") is None:
            raise ctx.error("<axis> without xyz", axis_el, element="joint", name=name)
        axis = _vector(axis_el, "xyz", ctx, name)
        norm = math.sqrt(sum(a * a for a in axis))
        if norm == 0.0:
            raise ctx.error("zero joint axis", axis_el, element="joint", name=name)
        if abs(norm - 1.0) > 1e-6:
            ctx.warn(f"axis {axis} is not a unit vector (norm {norm:.6g}): normalised", axis_el, "joint", name)
        axis = tuple(a / norm for a in axis)
    limit_el = el.find("limit")
    lower = upper = None
    if limit_el is not None:
        if limit_el.get("lower") is not None:
            lower = _number(limit_el.get("lower"), ctx, limit_el, "lower", name)
        if limit_el.get("upper") is not None:
            upper = _number(limit_el.get("upper"), ctx, limit_el, "upper", name)
    elif jtype in ("revolute", "prismatic"):
        ctx.warn(f"{jtype} joint without <limit>", el, name=name)
    mimic_el = el.find("mimic")
    mimic = None
    if mimic_el is not None:
        mimic = mimic_el.get("joint")
        if not mimic:
            raise ctx.error("<mimic> without joint=", mimic_el, element="joint", name=name)
    return URDFJoint(name=name, type=jtype, parent=parent_el.get("link"), child=child_el.get("link"),
                     xyz=xyz, rpy=rpy, axis=axis, has_limit=limit_el is not None, lower=lower, upper=upper,
                     mimic=mimic, line=ctx.line(el))


def parse_urdf(source, *, strict: bool = False) -> URDFModel:
    """Read and validate a URDF; raise :class:`URDFError` if it cannot be a tree.

    ``source`` is a path (``str`` without ``<``, or ``os.PathLike``) or the
    URDF text. Warnings (:class:`URDFWarning`) are issued for doubtful
    input that still loads and kept in ``URDFModel.diagnostics``; with
    ``strict=True`` they are errors.
    """
    text, file = _read_source(source)
    root, lines = _parse_xml(text, file)
    ctx = _Ctx(file, lines, strict)
    if root.tag != "robot":
        raise ctx.error(f"the XML root is <{root.tag}>, not <robot>: not a URDF", root)
    _check_xacro(root, ctx)
    robot_name = root.get("name") or (Path(file).stem if file else "robot")

    links: dict[str, URDFLink] = {}
    for el in root.findall("link"):
        link = _parse_link(el, ctx)
        if link.name in links:
            raise ctx.error("duplicate link name", el, name=link.name)
        links[link.name] = link
    if not links:
        raise ctx.error("no <link> in the robot", root, name=robot_name)

    joints: dict[str, URDFJoint] = {}
    child_of: dict[str, str] = {}
    for el in root.findall("joint"):
        joint = _parse_joint(el, ctx)
        if joint.name in joints:
            raise ctx.error("duplicate joint name", el, name=joint.name)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise ctx.error(f"{role} link {link!r} does not exist", el, name=joint.name)
        if joint.parent == joint.child:
            raise ctx.error(f"link {joint.child!r} is its own parent (a cycle)", el, name=joint.name)
        if joint.child in child_of:
            raise ctx.error(f"link {joint.child!r} is the child of two joints, {child_of[joint.child]!r} "
                            f"and {joint.name!r}", el, name=joint.name)
        child_of[joint.child] = joint.name
        joints[joint.name] = joint

    for joint in joints.values():
        if joint.mimic is not None:
            if joint.mimic == joint.name:
                raise ctx.error("<mimic> names the joint itself", element="joint", name=joint.name)
            if joint.mimic not in joints:
                # Lenient: the mimic is ignored anyway, so the model is not wrong (example-robot-data's
                # alex_psyonic_hands names a missing joint); strict mode makes it an error.
                ctx.warn(f"<mimic> names joint {joint.mimic!r}, which does not exist: ignored",
                         element="joint", name=joint.name)
                continue
            if joint.type != "fixed":
                ctx.warn(f"<mimic> of {joint.mimic!r} ignored: treated as an independent joint "
                         "(as Pinocchio's loader does by default)", element="joint", name=joint.name)

    roots = [name for name in links if name not in child_of]
    if not roots:
        raise ctx.error("the joints form a cycle: no root link", root, name=robot_name)
    if len(roots) > 1:
        raise ctx.error(f"more than one root link: {', '.join(roots)}", root, name=robot_name)

    # Reachability (iterative): every link must hang below the root, else a cycle exists.
    below: dict[str, list[str]] = {name: [] for name in links}
    for joint in joints.values():
        below[joint.parent].append(joint.child)
    seen = {roots[0]}
    stack = [roots[0]]
    while stack:
        for child in below[stack.pop()]:
            if child not in seen:
                seen.add(child)
                stack.append(child)
    unreached = [name for name in links if name not in seen]
    if unreached:
        raise ctx.error(f"the joints form a cycle through link(s) {', '.join(unreached[:5])}",
                        root, name=robot_name)

    return URDFModel(name=robot_name, links=links, joints=joints, root=roots[0],
                     source=file or "<string>", text=text,
                     sha256=hashlib.sha256(text.encode("utf-8")).hexdigest(),
                     diagnostics=tuple(ctx.diagnostics))
