"""phasescrew's own URDF parser (never Pinocchio's).

``parse_urdf(source)`` reads a URDF (a path or the XML text) into a
:class:`URDFModel`: plain, validated data, links and joints as written, no
physics yet. :func:`phasescrew.model.build.build_chain` turns it into a
:class:`~phasescrew.Chain`.

Every error is a :class:`~phasescrew.errors.URDFError` whose message names the file
(when there is one), the line, the URDF element (``<link>``/``<joint>``/
``<robot>``) and its ``name``, and the sub-element at fault, e.g.::

    arm.urdf:14: <link name='forearm'>: <inertia>: missing attribute 'ixx'

Safety
    The XML goes through :mod:`defusedxml` with DTDs, entities and external
    references forbidden: a ``<!DOCTYPE`` is refused when the parser meets
    it, before any entity is declared or expanded ("billion laughs",
    external entities). Inputs over :data:`MAX_BYTES` (64 MiB) are refused
    unread, documents with more than :data:`MAX_ELEMENTS` elements while
    parsing. Nothing here recurses over the document or the kinematic tree.

Numbers
    Validated as text before conversion: URDF writes finite decimals
    (``-1.5``, ``2e-3``, ``.5``); ``nan``, ``inf``, ``1_0``, ``1,5``, ``0x1``,
    non-ASCII digits, words and empty strings are errors (Python's
    ``float()`` would accept some of them). Vectors must hold exactly three
    numbers. Only ASCII whitespace (space, tab, line breaks, form feed,
    vertical tab) separates or surrounds numbers: U+00A0, U+3000, U+2003,
    U+0085 and every other non-ASCII space are errors that name the
    character (Pinocchio refuses such files too). The magnitudes of the
    numbers that enter the physics are bounded (:mod:`.checks`): refused
    over 1e50, doubtful (a warning) over 1e9 kg, 1e17 kg m^2, 1e4 m or
    1e6 rad.

Text
    Bytes are decoded by their byte-order mark, else the XML declaration's
    encoding, else as UTF-8; every decoding failure is a
    :class:`~phasescrew.errors.URDFSyntaxError` (:mod:`._source`).

xacro
    A file with elements or attributes in a xacro namespace (any namespace
    URI containing ``xacro``, or an undeclared ``xacro:`` prefix), or with
    ``${...}`` / ``$(...)`` in an attribute value, is refused with "run xacro
    first". A bare ``xmlns:xacro`` declaration and comments do not count
    (processed URDFs keep both), except in a ``<robot>`` without any
    ``<link>`` (a macro-only wrapper such as example-robot-data's
    ``ur_description/urdf/ur3.urdf``).

Warnings (:class:`~phasescrew.URDFWarning`; errors with ``strict=True``), kept
in :attr:`URDFModel.diagnostics`, each issued once:

* an inertia that is not positive semi-definite, or whose principal moments
  ``l1 <= l2 <= l3`` break the triangle inequality ``l3 <= l1 + l2``, by more
  than ``INERTIA_RTOL * (|l1| + |l2| + |l3|) + INERTIA_ATOL_PER_KG * mass``,
  i.e. a relative tolerance of 1e-4 of the trace plus the inertia of the
  link's mass spread over 1 micrometre (1e-12 kg m^2 per kg), which absorbs
  the rounding noise of point masses written as ``ixz="2.4e-35"``;
* a joint axis that is not a unit vector (it is normalised; tolerance 1e-6
  on the norm);
* a revolute or prismatic joint without ``<limit>``;
* a planar joint whose ``<axis>`` is not ``0 0 1`` (phasescrew moves it in
  the plane normal to the axis, as URDF says; Pinocchio in the joint frame's
  xy plane whatever the axis);
* a ``<mimic>`` joint (treated as an independent joint, as Pinocchio's
  loader does by default; ``mimic=True`` couples it instead, see
  :func:`phasescrew.model.mimic.check_mimics`), or a ``<mimic>`` naming a joint that does not
  exist (ignored; an error in strict mode). A ``<mimic>`` naming its own
  joint is always an error.

* a doubtful magnitude (:mod:`.checks`), per number, and for the whole
  robot (its total mass, its reach).

The warning of :func:`~phasescrew.model.build.build_chain` (a moving joint whose
whole subtree is massless) completes the list.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from ..errors import (
    URDFStructureError,
    URDFSyntaxError,
    URDFUnsupportedError,
    URDFValueError,
    URDFXacroError,
)
from ._source import MAX_BYTES
from ._source import read_source as _read_source
from .parse_context import ParseContext
from .mimic import MIMIC_JOINT_TYPES, check_mimics
from .numbers import check_magnitudes, read_number, read_optional_numbers, read_vector, read_vector3
from .._text import names_text
from .tree import root_link
from .urdf_types import URDFJoint, URDFLink, URDFModel
from .xml_safety import (
    MAX_ELEMENTS,
    check_xacro_attributes,
    check_xacro_elements,
    is_xacro_namespace,
    parse_xml,
    strip_default_namespace,
)

__all__ = ["URDFModel", "URDFLink", "URDFJoint", "parse_urdf", "MAX_BYTES", "MAX_ELEMENTS",
           "JOINT_TYPES", "SUPPORTED_JOINT_TYPES", "MIMIC_JOINT_TYPES", "INERTIA_RTOL", "INERTIA_ATOL_PER_KG",
           "is_xacro_namespace"]

JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Every URDF joint type loads. ``planar`` moves in the plane normal to its ``<axis>`` (URDF's default axis
#: ``1 0 0`` when none is written), ``floating`` is a free 6-DoF joint (its ``<axis>`` is ignored, as urdfdom does).
SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
INERTIA_RTOL = 1e-4
INERTIA_ATOL_PER_KG = 1e-12          # kg m^2 per kg: the mass spread over 1 micrometre
AXIS_NORM_TOL = 1e-6


# --------------------------------------------------------------------------- parsing


# --------------------------------------------------------------------------- values


# --------------------------------------------------------------------------- xacro


# --------------------------------------------------------------------------- links and joints


def _check_inertia(link: URDFLink, in_el, ctx: ParseContext) -> None:
    """Warn on an inertia that is not PSD or breaks the triangle inequality (tolerance: module doc).

    Computed on the inertia divided by its largest entry (a power of two
    would do as well): no square of an entry is formed, so no magnitude
    overflows or underflows.
    """
    scale = max(abs(x) for row in link.inertia for x in row)
    if scale == 0.0:
        return                                          # a point mass
    lam = [float(x) * scale for x in np.linalg.eigvalsh(np.asarray(link.inertia, dtype=float) / scale)]
    tol = INERTIA_RTOL * sum(abs(x) for x in lam) + INERTIA_ATOL_PER_KG * link.mass   # Python floats: no warning
    moments = "(" + ", ".join(f"{x:.6g}" for x in lam) + ")"
    problems = []
    if lam[0] < -tol:
        problems.append(f"is not positive semi-definite (principal moments {moments})")
    if lam[2] - lam[1] > lam[0] + tol:                  # l3 > l1 + l2, without forming l1 + l2 (may overflow)
        problems.append(f"breaks the triangle inequality: principal moments {moments}, "
                        f"{lam[2]:.6g} > {lam[0]:.6g} + {lam[1]:.6g}")
    if problems:
        ctx.warn("inertia " + " and ".join(problems) + " (not a physical rigid body; loaded as written)",
                 in_el, "link", link.name)


class _Unread(Exception):
    """A part of an ``<inertial>`` that urdfdom cannot read: ``reason`` at element ``el``."""

    def __init__(self, reason: str, el) -> None:
        super().__init__(reason)
        self.reason, self.el = reason, el


def _readable(read, *args):
    """``read(*args)``, a malformed or missing number raised as :class:`_Unread` (urdfdom stops reading there)."""
    try:
        return read(*args)
    except URDFValueError as exc:
        raise _Unread(exc.reason, args[0] if read is read_vector else args[2]) from None


def _parse_link(el, ctx: ParseContext) -> URDFLink:
    name = el.get("name")
    if name is None or not name.strip():
        raise ctx.error("link without a name", el, "link", kind=URDFStructureError)
    inertial = el.find("inertial")
    if inertial is None:
        return URDFLink(name=name, line=ctx.line(el))
    got: dict = {}
    try:
        _read_inertial(inertial, ctx, name, got)
    except _Unread as gap:
        _warn_unread(gap, inertial, ctx, name, got)
    zero = ((0.0,) * 3,) * 3
    link = URDFLink(name=name, mass=got.get("mass", 0.0), com_xyz=got.get("xyz", (0.0, 0.0, 0.0)),
                    com_rpy=got.get("rpy", (0.0, 0.0, 0.0)), inertia=got.get("inertia", zero),
                    has_inertial=True, line=ctx.line(el))
    if "inertia" in got:
        _check_inertia(link, inertial.find("inertia"), ctx)
    return link


def _read_inertial(inertial, ctx: ParseContext, name: str, got: dict) -> None:
    """Read an ``<inertial>`` into ``got`` as urdfdom does: ``<origin>``, then ``<mass>``, then ``<inertia>``.

    urdfdom (6.0, Pinocchio's) stops at the first part it cannot read -- a missing ``<mass>`` or
    ``<inertia>``, a missing attribute, a malformed number -- logs it and keeps the link with what it read
    before (the rest zero): :class:`_Unread` says where. The six inertia entries are read all or none.
    A negative mass and numbers over the magnitude bounds are errors all the same (:mod:`.checks`).
    """
    origin = inertial.find("origin")
    xyz = _readable(read_vector, origin, "xyz", ctx, "link", name, (0, 0, 0))
    rpy = _readable(read_vector, origin, "rpy", ctx, "link", name, (0, 0, 0))
    check_magnitudes(ctx, origin, "link", name, xyz=("length", xyz), rpy=("angle", rpy))
    got.update(xyz=xyz, rpy=rpy)
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise _Unread("no <mass>", inertial)
    mass = _readable(read_number, mass_el.get("value"), ctx, mass_el, "value", "link", name)
    if mass < 0:
        raise ctx.error(f"negative mass {mass:g}: not a physical body (Pinocchio loads it as written, with an "
                        "indefinite mass matrix; phasescrew refuses it)", mass_el, "link", name, kind=URDFValueError)
    check_magnitudes(ctx, mass_el, "link", name, value=("mass", (mass,)))
    got["mass"] = mass
    in_el = inertial.find("inertia")
    if in_el is None:
        raise _Unread("no <inertia>", inertial)
    vals = {k: _readable(read_number, in_el.get(k), ctx, in_el, k, "link", name)
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    check_magnitudes(ctx, in_el, "link", name, **{k: ("inertia", (v,)) for k, v in vals.items()})
    got["inertia"] = ((vals["ixx"], vals["ixy"], vals["ixz"]),
                      (vals["ixy"], vals["iyy"], vals["iyz"]),
                      (vals["ixz"], vals["iyz"], vals["izz"]))


def _warn_unread(gap: _Unread, inertial, ctx: ParseContext, name: str, got: dict) -> None:
    """The warning (an error in strict mode) for an ``<inertial>`` read as urdfdom reads it, up to ``gap``."""
    if "mass" not in got:
        got.pop("xyz", None), got.pop("rpy", None)
        kept = "the link is massless (its <inertial> is dropped)"
    else:
        kept = (f"mass {got['mass']:g} kg at the <inertial><origin>, with a zero rotational inertia "
                "(a point mass)")
    el = gap.el if gap.el is not None else inertial
    ctx.warn(f"{gap.reason}: read as urdfdom reads it, which stops reading the <inertial> there: {kept}",
             el, "link", name)


def _parse_joint(el, ctx: ParseContext, coupled: bool = False) -> URDFJoint:
    name = el.get("name")
    if name is None or not name.strip():
        raise ctx.error("joint without a name", el, "joint", kind=URDFStructureError)
    jtype = el.get("type")
    if jtype is None:
        raise ctx.error("joint without type=", el, "joint", name, kind=URDFValueError)
    if jtype not in JOINT_TYPES:
        raise ctx.error(f"unknown joint type {jtype!r} (URDF knows {', '.join(JOINT_TYPES)})", el, "joint", name, kind=URDFValueError)
    if jtype not in SUPPORTED_JOINT_TYPES:
        raise ctx.error(f"joint type {jtype!r} is not supported yet (supported: {', '.join(SUPPORTED_JOINT_TYPES)})",
                        el, "joint", name, kind=URDFUnsupportedError)
    parent_el, child_el = el.find("parent"), el.find("child")
    if parent_el is None or not parent_el.get("link"):
        raise ctx.error("joint without <parent link=...>", el, "joint", name, kind=URDFStructureError)
    if child_el is None or not child_el.get("link"):
        raise ctx.error("joint without <child link=...>", el, "joint", name, kind=URDFStructureError)
    origin = el.find("origin")
    xyz = read_vector3(origin, "xyz", ctx, "joint", name, (0, 0, 0))
    rpy = read_vector3(origin, "rpy", ctx, "joint", name, (0, 0, 0))
    check_magnitudes(ctx, origin, "joint", name, xyz=("length", xyz), rpy=("angle", rpy))
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    axis_el = el.find("axis")
    if axis_el is not None and jtype not in ("fixed", "floating"):   # urdfdom ignores their axes too
        if axis_el.get("xyz") is None:
            raise ctx.error("no xyz attribute (Pinocchio would load a zero axis)", axis_el, "joint", name, kind=URDFValueError)
        axis = read_vector3(axis_el, "xyz", ctx, "joint", name)
        norm = math.hypot(*axis)                       # no square formed: no overflow, no underflow
        if norm == 0.0:
            raise ctx.error(f"zero joint axis xyz={axis_el.get('xyz')!r}", axis_el, "joint", name, kind=URDFValueError)
        if abs(norm - 1.0) > AXIS_NORM_TOL:
            ctx.warn(f"axis xyz={axis_el.get('xyz')!r} is not a unit vector (norm {norm:.6g}): normalised",
                     axis_el, "joint", name)
        axis = (axis[0] / norm, axis[1] / norm, axis[2] / norm)
    if jtype == "planar" and not (abs(axis[2] - 1.0) <= AXIS_NORM_TOL and abs(axis[0]) + abs(axis[1]) <= AXIS_NORM_TOL):
        written = f"<axis xyz={axis_el.get('xyz')!r}>" if axis_el is not None else "no <axis> (URDF's default 1 0 0)"
        ctx.warn(f"planar joint with {written}: it moves in the plane normal to that axis; Pinocchio ignores the "
                 "axis and moves it in the joint frame's xy plane (normal 0 0 1)", axis_el if axis_el is not None
                 else el, "joint", name)
    limit_el = el.find("limit")
    lim = read_optional_numbers(limit_el, ("lower", "upper", "effort", "velocity"), ctx, "joint", name)
    read_optional_numbers(el.find("dynamics"), ("damping", "friction"), ctx, "joint", name)
    if limit_el is None and jtype in ("revolute", "prismatic"):
        ctx.warn(f"{jtype} joint without <limit>", el, "joint", name)
    mimic_el = el.find("mimic")
    mimic = None
    coupling: dict[str, float] = {}
    if mimic_el is not None:
        mimic = mimic_el.get("joint")
        if mimic is None or not mimic.strip():
            raise ctx.error("no joint= attribute", mimic_el, "joint", name, kind=URDFValueError)
        coupling = read_optional_numbers(mimic_el, ("multiplier", "offset"), ctx, "joint", name)
        if coupled:                              # the numbers enter the physics (model/checks.py)
            offset_kind = "length" if jtype == "prismatic" else "angle"
            check_magnitudes(ctx, mimic_el, "joint", name,
                             **{k: (kind, (coupling[k],)) for k, kind in (("multiplier", "ratio"),
                                                                          ("offset", offset_kind)) if k in coupling})
    return URDFJoint(name=name, type=jtype, parent=parent_el.get("link"), child=child_el.get("link"),
                     xyz=xyz, rpy=rpy, axis=axis, has_limit=limit_el is not None,
                     lower=lim.get("lower"), upper=lim.get("upper"), mimic=mimic, line=ctx.line(el),
                     mimic_line=ctx.line(mimic_el), mimic_multiplier=coupling.get("multiplier", 1.0),
                     mimic_offset=coupling.get("offset", 0.0))


def parse_urdf(source, *, strict: bool = False, source_name: str | None = None, mimic: bool = False) -> URDFModel:
    """Read and validate a URDF; raise :class:`URDFError` if it cannot be a tree.

    ``source`` is a path (``os.PathLike``, or a ``str`` without ``<`` or a
    line break), the URDF text, or its bytes. Warnings (:class:`URDFWarning`)
    are issued for doubtful input that still loads and kept in
    ``URDFModel.diagnostics``; with ``strict=True`` they are errors. See the
    module docstring for what is refused and what is warned about.
    ``source_name`` replaces a path in messages and in ``source``.
    ``mimic=True`` checks the ``<mimic>`` tags for coupling (see
    :func:`phasescrew.model.mimic.check_mimics`) instead of warning that they are ignored.
    """
    text, file = _read_source(source)
    if source_name:
        file = str(source_name)                 # how the file (or the text) is named in messages and in URDFModel.source
    parsed = parse_xml(text, file)
    root, namespaces = parsed.root, parsed.namespaces
    ctx = ParseContext(file, parsed.lines, strict)
    check_xacro_elements(root, namespaces, ctx)
    strip_default_namespace(root, namespaces)
    if root.tag != "robot":
        raise ctx.error(f"the XML root is <{root.tag}>, not <robot>: not a URDF", root, element=root.tag,
                        name=root.get("name"), kind=URDFSyntaxError)
    check_xacro_attributes(root, ctx)
    robot_name = root.get("name") or (Path(file).stem if file else "robot")
    if parsed.undeclared:
        prefixes = ", ".join(f"{prefix!r} (line {line})" for prefix, line in parsed.undeclared)
        ctx.warn(f"undeclared namespace prefix(es) {prefixes}: their elements and attributes are read as plain "
                 "names (e.g. <limit drake:acceleration=...> is a <limit> with an attribute 'drake:acceleration'), "
                 "as urdfdom, which knows no namespaces, reads them", None, "robot", robot_name,
                 line=parsed.undeclared[0][1])

    links: dict[str, URDFLink] = {}
    for el in root.findall("link"):
        link = _parse_link(el, ctx)
        if link.name in links:
            raise ctx.error(f"duplicate link name (first defined at line {links[link.name].line})", el,
                            "link", link.name, kind=URDFStructureError)
        links[link.name] = link
    if not links:
        declared = [(uri, line) for prefix, uri, line in namespaces if is_xacro_namespace(uri)]
        if declared:
            raise ctx.error(f"no <link> in the robot, and the file declares the xacro namespace "
                            f"{declared[0][0]!r} (line {declared[0][1]}): a xacro macro wrapper, not a URDF: "
                            "run xacro first on the file that instantiates its macros", root, "robot", robot_name, kind=URDFXacroError)
        raise ctx.error("no <link> in the robot", root, "robot", robot_name, kind=URDFStructureError)

    joints: dict[str, URDFJoint] = {}
    child_of: dict[str, str] = {}
    for el in root.findall("joint"):
        joint = _parse_joint(el, ctx, mimic)
        if joint.name in joints:
            raise ctx.error(f"duplicate joint name (first defined at line {joints[joint.name].line})", el,
                            "joint", joint.name, kind=URDFStructureError)
        for role, link_name in (("parent", joint.parent), ("child", joint.child)):
            if link_name not in links:
                raise ctx.error(f"{role} link {link_name!r} does not exist", el, "joint", joint.name,
                                kind=URDFStructureError)
        if joint.parent == joint.child:
            raise ctx.error(f"link {joint.child!r} is its own parent (a cycle)", el, "joint", joint.name, kind=URDFStructureError)
        if joint.child in child_of:
            first = joints[child_of[joint.child]]
            raise ctx.error(f"link {joint.child!r} is the child of two joints, {first.name!r} (line {first.line}) "
                            f"and {joint.name!r}", el, "joint", joint.name, kind=URDFStructureError)
        child_of[joint.child] = joint.name
        joints[joint.name] = joint

    check_mimics(joints, ctx, mimic, names_text)

    root_name = root_link(links, joints, child_of, ctx, root, robot_name)

    return URDFModel(name=robot_name, links=links, joints=joints, root=root_name,
                     source=file or "<string>", text=text,
                     sha256=hashlib.sha256(text.encode("utf-8", errors="surrogatepass")).hexdigest(),
                     diagnostics=tuple(ctx.diagnostics))


