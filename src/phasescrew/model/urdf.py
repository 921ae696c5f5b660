"""phasescrew's own URDF parser (never Pinocchio's).

``parse_urdf(source)`` reads a URDF (a path or the XML text) into a
:class:`URDFModel`: plain, validated data, links and joints as written, no
physics yet. :func:`phasescrew.model.chain.build_chain` turns it into a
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

The warning of :func:`~phasescrew.model.chain.build_chain` (a moving joint whose
whole subtree is massless) completes the list.
"""

from __future__ import annotations

import hashlib
import math
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
from defusedxml import DefusedXmlException
from defusedxml.ElementTree import DefusedXMLParser

from . import checks
from ._source import MAX_BYTES, read_source as _read_source
from ..errors import (URDFError, URDFStructureError, URDFSyntaxError, URDFUnsafeError,
                      URDFUnsupportedError, URDFValueError, URDFWarning, URDFXacroError)
from .mimic import MIMIC_JOINT_TYPES, check_mimics

__all__ = ["URDFModel", "URDFLink", "URDFJoint", "parse_urdf", "MAX_BYTES", "MAX_ELEMENTS",
           "JOINT_TYPES", "SUPPORTED_JOINT_TYPES", "MIMIC_JOINT_TYPES", "INERTIA_RTOL", "INERTIA_ATOL_PER_KG",
           "is_xacro_namespace"]

MAX_ELEMENTS = 2_000_000
JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
#: Every URDF joint type loads. ``planar`` moves in the plane normal to its ``<axis>`` (URDF's default axis
#: ``1 0 0`` when none is written), ``floating`` is a free 6-DoF joint (its ``<axis>`` is ignored, as urdfdom does).
SUPPORTED_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")
INERTIA_RTOL = 1e-4
INERTIA_ATOL_PER_KG = 1e-12          # kg m^2 per kg: the mass spread over 1 micrometre
AXIS_NORM_TOL = 1e-6
#: the namespace URIs xacro files use in the wild (any URI containing "xacro" counts)
XACRO_NS = ("http://www.ros.org/wiki/xacro", "http://ros.org/wiki/xacro", "http://wiki.ros.org/xacro")
# Unambiguous (linear-time) finite decimal: digits[.digits] or .digits, optional exponent. ASCII only.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
#: the whitespace that separates numbers (XML's, plus form feed and vertical tab); no other space counts
_ASCII_SPACE = " \t\n\r\f\v"
_SPACES = re.compile("[ \t\n\r\f\v]+")


def is_xacro_namespace(uri: str) -> bool:
    """True for a namespace URI of xacro (``http://www.ros.org/wiki/xacro`` and its variants)."""
    return "xacro" in uri.lower()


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
    mimic_line: int | None = None
    mimic_multiplier: float = 1.0          # URDF's defaults: q = 1 q_master + 0
    mimic_offset: float = 0.0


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

    @property
    def file(self) -> str | None:
        """The path, or ``None`` for URDF text."""
        return None if self.source == "<string>" else self.source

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

    def error(self, reason: str, el=None, element: str | None = None, name: str | None = None,
              line: int | None = None, kind: type[URDFError] = URDFValueError) -> URDFError:
        """An error at XML element ``el`` (its line) inside URDF ``<element name=...>``.

        When ``el`` is a sub-element (``<inertia>`` of a ``<link>``), its tag
        prefixes the reason.
        """
        if el is not None:
            if element is None:
                element = el.tag
            elif el.tag != element:
                reason = f"<{el.tag}>: {reason}"
            if line is None:
                line = self.line(el)
        return kind(reason, file=self.file, line=line, element=element, name=name)

    def warn(self, reason: str, el=None, element: str | None = None, name: str | None = None,
             line: int | None = None, kind: type[URDFError] = URDFValueError) -> None:
        """A :class:`URDFWarning` (kept in ``diagnostics``); in strict mode a ``kind`` error instead."""
        err = self.error(reason, el, element, name, line)
        if self.strict:
            raise kind(err.reason + " (strict mode)", file=err.file, line=err.line,
                            element=err.element, name=err.name)
        msg = str(err)
        self.diagnostics.append(msg)
        warnings.warn(msg, URDFWarning, stacklevel=4)


# --------------------------------------------------------------------------- parsing

def _parse_xml(text: str, file: str | None):
    """Parse with DTDs/entities forbidden; return (root, line table, namespace declarations)."""
    if not text.strip():
        raise URDFSyntaxError("empty input: no URDF to read", file=file)
    lines: dict[int, int] = {}
    keep: list = []                      # keeps the elements alive so that their id()s stay unique
    namespaces: list[tuple[str, str, int]] = []

    class Target(ET.TreeBuilder):
        def start(self, tag, attrs):  # noqa: D401 - TreeBuilder protocol
            if len(keep) >= MAX_ELEMENTS:
                raise URDFUnsafeError(f"more than {MAX_ELEMENTS} XML elements: refused", file=file,
                                line=parser.parser.CurrentLineNumber)
            el = super().start(tag, attrs)
            lines[id(el)] = parser.parser.CurrentLineNumber
            keep.append(el)
            return el

        def start_ns(self, prefix, uri):
            namespaces.append((prefix or "", uri, parser.parser.CurrentLineNumber))

    parser = DefusedXMLParser(target=Target(), forbid_dtd=True, forbid_entities=True, forbid_external=True)
    try:
        parser.feed(text)
        root = parser.close()
    except DefusedXmlException as exc:
        line = _safe_line(parser)
        raise URDFUnsafeError(f"DTDs and entities are refused (unsafe XML, not expanded): {type(exc).__name__}",
                        file=file, line=line) from None
    except ET.ParseError as exc:
        line, col = getattr(exc, "position", (None, None))
        msg = str(exc)
        if "unbound prefix" in msg and line:
            src = text.splitlines()[line - 1] if line - 1 < len(text.splitlines()) else ""
            tagm = re.match(r"</?\s*([A-Za-z_][\w.-]*):", src[col or 0:])
            if tagm and tagm.group(1).lower() == "xacro":
                raise URDFXacroError("this is a xacro file (xacro: elements), not a URDF: run xacro first",
                                file=file, line=line) from None
        if "no element found" in msg or "unclosed token" in msg:
            msg += " (is the file truncated?)"
        raise URDFSyntaxError(f"not well-formed XML: {msg}", file=file, line=line) from None
    except UnicodeError as exc:          # e.g. a lone surrogate in a str
        raise URDFSyntaxError(f"not valid Unicode text: {exc.reason}", file=file, line=_safe_line(parser)) from None
    return root, lines, namespaces


def _safe_line(parser) -> int | None:
    try:
        return int(parser.parser.CurrentLineNumber)
    except Exception:  # noqa: BLE001 - the expat parser may be gone
        return None


# --------------------------------------------------------------------------- values

def _number(text: str | None, ctx: _Ctx, el, attr: str, element: str, name: str | None) -> float:
    if text is None:
        raise ctx.error(f"missing attribute {attr!r}", el, element, name, kind=URDFValueError)
    t = text.strip(_ASCII_SPACE)
    if not _NUMBER.fullmatch(t):
        raise ctx.error(f"{attr}={text!r} is not a finite decimal number{_space_hint(text)}", el, element, name,
                        kind=URDFValueError)
    value = float(t)
    if not math.isfinite(value):
        raise ctx.error(f"{attr}={text!r} is not finite", el, element, name, kind=URDFValueError)
    return value


def _vector(el, attr: str, ctx: _Ctx, element: str, name: str | None, default=None,
            count: int = 3) -> tuple[float, ...]:
    text = el.get(attr) if el is not None else None
    if text is None:
        if default is None:
            raise ctx.error(f"missing attribute {attr!r}", el, element, name, kind=URDFValueError)
        return tuple(default)
    parts = _SPACES.split(text.strip(_ASCII_SPACE)) if text.strip(_ASCII_SPACE) else []
    if len(parts) != count:
        raise ctx.error(f"{attr}={text!r} must hold {count} numbers, it holds {len(parts)}{_space_hint(text)}", el,
                        element, name, kind=URDFValueError)
    out = []
    for p in parts:
        if not _NUMBER.fullmatch(p):
            raise ctx.error(f"{attr}={text!r}: {p!r} is not a finite decimal number{_space_hint(p)}", el, element,
                            name, kind=URDFValueError)
        out.append(_number(p, ctx, el, attr, element, name))
    return tuple(out)


def _space_hint(text: str) -> str:
    """`` (it holds the non-ASCII space U+00A0; only ASCII spaces separate numbers)`` or ``""``."""
    odd = next((c for c in text if c.isspace() and c not in _ASCII_SPACE), None)
    return "" if odd is None else f" (it holds the non-ASCII space U+{ord(odd):04X}; only ASCII spaces separate numbers)"


def _optional_numbers(el, attrs, ctx: _Ctx, element: str, name: str) -> dict[str, float]:
    out = {}
    if el is not None:
        for attr in attrs:
            if el.get(attr) is not None:
                out[attr] = _number(el.get(attr), ctx, el, attr, element, name)
    return out


# --------------------------------------------------------------------------- xacro

def _check_xacro_elements(root, namespaces, ctx: _Ctx) -> None:
    xacro_uris = {uri for prefix, uri, _ in namespaces if prefix == "xacro" or is_xacro_namespace(uri)}
    for el in root.iter():
        tag = el.tag
        if tag.startswith("{"):
            uri, _, local = tag[1:].partition("}")
            if uri in xacro_uris or is_xacro_namespace(uri):
                raise ctx.error("a xacro element: this is a xacro file, not a URDF: run xacro first",
                                None, element=f"xacro:{local}", name=el.get("name"), line=ctx.line(el), kind=URDFXacroError)
        for key in el.attrib:
            if key.startswith("{"):
                uri, _, local = key[1:].partition("}")
                if uri in xacro_uris or is_xacro_namespace(uri):
                    raise ctx.error(f"attribute xacro:{local} is xacro: run xacro first", el,
                                    element=_local(tag), name=el.get("name"), kind=URDFXacroError)


def _check_xacro_attributes(root, ctx: _Ctx) -> None:
    for el in root.iter():
        for key, value in el.attrib.items():
            if "${" in value or "$(" in value:
                owner, owner_name = el.tag, el.get("name")
                raise ctx.error(f"{_local(key)}={value!r} holds a xacro expression: run xacro first",
                                el, element=owner, name=owner_name, kind=URDFXacroError)


def _local(tag: str) -> str:
    return tag.rpartition("}")[2] if tag.startswith("{") else tag


def _strip_default_namespace(root, namespaces) -> None:
    """``<robot xmlns="...">``: urdfdom ignores namespaces, so the default one is dropped."""
    defaults = {uri for prefix, uri, _ in namespaces if prefix == "" and not is_xacro_namespace(uri)}
    if not defaults:
        return
    for el in root.iter():
        if el.tag.startswith("{"):
            uri, _, local = el.tag[1:].partition("}")
            if uri in defaults:
                el.tag = local


# --------------------------------------------------------------------------- links and joints

def _magnitudes(ctx: _Ctx, el, element: str, name: str, **attrs) -> None:
    """The per-number bounds of :mod:`.checks` on ``attr=(quantity, values)`` read from ``el``.

    The first refused attribute is an error; otherwise the first doubtful
    one is a warning (one per element: six doubtful inertia entries are one
    finding).
    """
    found = [(attr, checks.magnitude_problem(quantity, values)) for attr, (quantity, values) in attrs.items()]
    found = sorted(((not f[0], attr, f[1]) for attr, f in found if f is not None), key=lambda x: x[0])
    if el is not None and found:
        doubt, attr, reason = found[0]
        if not doubt:
            raise ctx.error(f"{attr}={el.get(attr)!r}: {reason}", el, element, name, kind=URDFValueError)
        ctx.warn(f"{attr}={el.get(attr)!r}: {reason}", el, element, name)


def _check_inertia(link: URDFLink, in_el, ctx: _Ctx) -> None:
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


def _parse_link(el, ctx: _Ctx) -> URDFLink:
    name = el.get("name")
    if name is None or not name.strip():
        raise ctx.error("link without a name", el, "link", kind=URDFStructureError)
    inertial = el.find("inertial")
    if inertial is None:
        return URDFLink(name=name, line=ctx.line(el))
    origin = inertial.find("origin")
    xyz = _vector(origin, "xyz", ctx, "link", name, (0, 0, 0))
    rpy = _vector(origin, "rpy", ctx, "link", name, (0, 0, 0))
    _magnitudes(ctx, origin, "link", name, xyz=("length", xyz), rpy=("angle", rpy))
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise ctx.error("no <mass>", inertial, "link", name, kind=URDFValueError)
    mass = _number(mass_el.get("value"), ctx, mass_el, "value", "link", name)
    if mass < 0:
        raise ctx.error(f"negative mass {mass:g}", mass_el, "link", name, kind=URDFValueError)
    _magnitudes(ctx, mass_el, "link", name, value=("mass", (mass,)))
    in_el = inertial.find("inertia")
    if in_el is None:
        raise ctx.error("no <inertia>", inertial, "link", name, kind=URDFValueError)
    vals = {k: _number(in_el.get(k), ctx, in_el, k, "link", name)
            for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    _magnitudes(ctx, in_el, "link", name, **{k: ("inertia", (v,)) for k, v in vals.items()})
    inertia = ((vals["ixx"], vals["ixy"], vals["ixz"]),
               (vals["ixy"], vals["iyy"], vals["iyz"]),
               (vals["ixz"], vals["iyz"], vals["izz"]))
    link = URDFLink(name=name, mass=mass, com_xyz=xyz, com_rpy=rpy, inertia=inertia,
                    has_inertial=True, line=ctx.line(el))
    _check_inertia(link, in_el, ctx)
    return link


def _parse_joint(el, ctx: _Ctx) -> URDFJoint:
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
    xyz = _vector(origin, "xyz", ctx, "joint", name, (0, 0, 0))
    rpy = _vector(origin, "rpy", ctx, "joint", name, (0, 0, 0))
    _magnitudes(ctx, origin, "joint", name, xyz=("length", xyz), rpy=("angle", rpy))
    axis = (1.0, 0.0, 0.0)
    axis_el = el.find("axis")
    if axis_el is not None and jtype not in ("fixed", "floating"):   # urdfdom ignores their axes too
        if axis_el.get("xyz") is None:
            raise ctx.error("no xyz attribute (Pinocchio would load a zero axis)", axis_el, "joint", name, kind=URDFValueError)
        axis = _vector(axis_el, "xyz", ctx, "joint", name)
        norm = math.hypot(*axis)                       # no square formed: no overflow, no underflow
        if norm == 0.0:
            raise ctx.error(f"zero joint axis xyz={axis_el.get('xyz')!r}", axis_el, "joint", name, kind=URDFValueError)
        if abs(norm - 1.0) > AXIS_NORM_TOL:
            ctx.warn(f"axis xyz={axis_el.get('xyz')!r} is not a unit vector (norm {norm:.6g}): normalised",
                     axis_el, "joint", name)
        axis = tuple(a / norm for a in axis)
    if jtype == "planar" and not (abs(axis[2] - 1.0) <= AXIS_NORM_TOL and abs(axis[0]) + abs(axis[1]) <= AXIS_NORM_TOL):
        written = f"<axis xyz={axis_el.get('xyz')!r}>" if axis_el is not None else "no <axis> (URDF's default 1 0 0)"
        ctx.warn(f"planar joint with {written}: it moves in the plane normal to that axis; Pinocchio ignores the "
                 "axis and moves it in the joint frame's xy plane (normal 0 0 1)", axis_el if axis_el is not None
                 else el, "joint", name)
    limit_el = el.find("limit")
    lim = _optional_numbers(limit_el, ("lower", "upper", "effort", "velocity"), ctx, "joint", name)
    _optional_numbers(el.find("dynamics"), ("damping", "friction"), ctx, "joint", name)
    if limit_el is None and jtype in ("revolute", "prismatic"):
        ctx.warn(f"{jtype} joint without <limit>", el, "joint", name)
    mimic_el = el.find("mimic")
    mimic = None
    coupling: dict[str, float] = {}
    if mimic_el is not None:
        mimic = mimic_el.get("joint")
        if mimic is None or not mimic.strip():
            raise ctx.error("no joint= attribute", mimic_el, "joint", name, kind=URDFValueError)
        coupling = _optional_numbers(mimic_el, ("multiplier", "offset"), ctx, "joint", name)
    return URDFJoint(name=name, type=jtype, parent=parent_el.get("link"), child=child_el.get("link"),
                     xyz=xyz, rpy=rpy, axis=axis, has_limit=limit_el is not None,
                     lower=lim.get("lower"), upper=lim.get("upper"), mimic=mimic, line=ctx.line(el),
                     mimic_line=ctx.line(mimic_el), mimic_multiplier=coupling.get("multiplier", 1.0),
                     mimic_offset=coupling.get("offset", 0.0))


def _names(items, limit: int = 10) -> str:
    items = list(items)
    shown = ", ".join(repr(x) for x in items[:limit])
    return shown + (f" and {len(items) - limit} more ({len(items)} in all)" if len(items) > limit else "")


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
    if file is not None and source_name:
        file = str(source_name)                 # how the file is named in messages and in URDFModel.source
    root, lines, namespaces = _parse_xml(text, file)
    ctx = _Ctx(file, lines, strict)
    _check_xacro_elements(root, namespaces, ctx)
    _strip_default_namespace(root, namespaces)
    if root.tag != "robot":
        raise ctx.error(f"the XML root is <{root.tag}>, not <robot>: not a URDF", root, element=root.tag,
                        name=root.get("name"), kind=URDFSyntaxError)
    _check_xacro_attributes(root, ctx)
    robot_name = root.get("name") or (Path(file).stem if file else "robot")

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
        joint = _parse_joint(el, ctx)
        if joint.name in joints:
            raise ctx.error(f"duplicate joint name (first defined at line {joints[joint.name].line})", el,
                            "joint", joint.name, kind=URDFStructureError)
        for role, link in (("parent", joint.parent), ("child", joint.child)):
            if link not in links:
                raise ctx.error(f"{role} link {link!r} does not exist", el, "joint", joint.name, kind=URDFStructureError)
        if joint.parent == joint.child:
            raise ctx.error(f"link {joint.child!r} is its own parent (a cycle)", el, "joint", joint.name, kind=URDFStructureError)
        if joint.child in child_of:
            first = joints[child_of[joint.child]]
            raise ctx.error(f"link {joint.child!r} is the child of two joints, {first.name!r} (line {first.line}) "
                            f"and {joint.name!r}", el, "joint", joint.name, kind=URDFStructureError)
        child_of[joint.child] = joint.name
        joints[joint.name] = joint

    check_mimics(joints, ctx, mimic, _names)

    roots = [name for name in links if name not in child_of]
    if not roots:
        cycle = _cycle_from(next(iter(links)), child_of, joints)
        raise ctx.error(f"the joints {_names(cycle)} form a cycle: no root link", root, "robot", robot_name, kind=URDFStructureError)
    if len(roots) > 1:
        raise ctx.error(f"more than one root link (a URDF is one tree): {_names(roots)}", root, "robot",
                        robot_name, kind=URDFStructureError)

    # Reachability (iterative): a link not below the root hangs in a cycle of joints.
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
        cycle = _cycle_from(unreached[0], child_of, joints)
        first = joints[cycle[0]]
        raise ctx.error(f"the joints {_names(cycle)} form a cycle (through link(s) {_names(unreached, 5)}, "
                        f"not below the root {roots[0]!r})", None, "joint", first.name, line=first.line, kind=URDFStructureError)

    return URDFModel(name=robot_name, links=links, joints=joints, root=roots[0],
                     source=file or "<string>", text=text,
                     sha256=hashlib.sha256(text.encode("utf-8", errors="surrogatepass")).hexdigest(),
                     diagnostics=tuple(ctx.diagnostics))


def _cycle_from(link: str, child_of: dict[str, str], joints: dict[str, URDFJoint]) -> list[str]:
    """Joint names of the cycle reached by walking up the parents from ``link`` (iteratively)."""
    order: list[str] = []
    at: dict[str, int] = {}
    while link in child_of and link not in at:
        at[link] = len(order)
        joint = child_of[link]
        order.append(joint)
        link = joints[joint].parent
    start = at.get(link, 0)
    return list(reversed(order[start:]))
