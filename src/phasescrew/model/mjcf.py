"""phasescrew's MJCF reader, step 2: the kinematic tree as MuJoCo's compiler reads it (:class:`MJCFModel`).

:func:`read_mjcf` turns a document (:mod:`.mjcf_xml`: includes, defaults) into bodies, joints and geoms in
their body frames, with every attribute resolved as MuJoCo does; :mod:`.mjcf_inertia` then computes each
body's mass and inertia (the compiler's ``inertiafromgeom``, ``boundmass``, ``settotalmass``, ...) and
:mod:`.mjcf_build` turns the result into a :class:`~phasescrew.Chain`. MuJoCo's semantics, followed here
(``src/user/user_objects.cc``, ``src/xml/xml_native_reader.cc``, ``doc/XMLreference.rst``):

``<compiler>``
    ``angle`` (``degree`` by default: ``euler``, ``axisangle``, hinge ``range``/``ref``/``springref`` in
    degrees), ``eulerseq`` (``xyz``: lower case axes rotate with the frame, upper case stay fixed),
    ``inertiafromgeom``, ``inertiagrouprange``, ``boundmass``, ``boundinertia``, ``balanceinertia``,
    ``settotalmass``, ``alignfree``, ``fusestatic``, ``autolimits``, ``meshdir``/``assetdir``/``strippath``;
    ``coordinate="global"`` is refused (MuJoCo refuses it too). Several ``<compiler>`` elements: later
    attributes win.
``<option>``
    ``gravity`` (default ``0 0 -9.81``) and ``<flag gravity="disable"/>`` (no gravity).
Frames
    ``pos`` and one of ``quat`` (normalised), ``axisangle``, ``xyaxes``, ``zaxis``, ``euler`` (two is an error);
    an alternative set by a default class outlives an element's own ``quat`` (MuJoCo keeps the class's
    ``alt``). ``<frame>`` elements compose into their direct children (bodies, geoms, joints: a joint's
    ``pos`` and ``axis`` are moved by the frames between it and its body) and carry a ``childclass``.
Joints
    ``hinge`` (default), ``slide``, ``ball``, ``free`` (``<freejoint>``: no default class, zero armature);
    ``pos`` (ignored for free joints), ``axis`` (normalised; too short is an error), ``ref`` and
    ``springref`` (degrees for hinges under ``angle="degree"``), ``armature``, ``damping`` (its first
    coefficient; MuJoCo's polynomial ``b``, ``c`` noted when not zero), ``range``/``limited`` with
    ``autolimits``. Several joints in one body compose in document order; a ball followed by a rotation,
    more than 6 degrees of freedom, and a free joint that is not alone or not in a top-level body are the
    compiler's errors. A joint or body without a name is named ``joint<id>`` / ``body<id>`` (MuJoCo's ids,
    a depth-first walk in document order), made unique (:func:`element_names`).
Left out, with one note each
    What has no effect on M or g, or makes passive and constraint forces (which none of phasescrew's
    quantities include): sites, cameras, lights, tendons, actuators, sensors, contacts, keyframes, non-joint equalities, visual
    and size settings, ``stiffness``/``springref`` (springs), ``frictionloss``, ``gravcomp`` (a passive
    force in MuJoCo), ``mocap`` bodies (fixed in the dynamics). Refused (:class:`~phasescrew.errors.MJCFUnsupportedError`):
    ``<composite>``, ``<flexcomp>``, ``<flex>``, ``<attach>``, ``<replicate>`` and body plugins.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import MJCFUnsupportedError
from .mjcf_frames import (MJ_EPS, accumulate, axis_angle_quat, euler_quat, frame_to_quat, normalized, quat_to_matrix,
                          z_to_quat)
from .mjcf_xml import ALTERNATIVES, Defaults, Document, numbers, read_defaults, read_document

__all__ = ["MJCFModel", "MJCFBody", "MJCFJoint", "MJCFGeom", "MJCFInertial", "MJCFMesh", "MJCFEquality",
           "Compiler", "read_mjcf", "element_names", "JOINT_TYPES", "GEOM_TYPES"]

JOINT_TYPES = ("free", "ball", "slide", "hinge")
GEOM_TYPES = ("plane", "hfield", "sphere", "capsule", "ellipsoid", "cylinder", "box", "mesh", "sdf")
_REFUSED = {"composite": "composite objects (generated bodies and joints)",
            "flexcomp": "flex objects (deformable bodies)", "attach": "attached sub-models (mjs_attach)",
            "replicate": "replicated sub-trees", "flex": "flex objects (deformable bodies)"}
_IGNORED_SECTIONS = {"tendon": "tendons (passive and constraint forces, not part of M or g)",
                     "actuator": "actuators (forces from controls)", "sensor": "sensors",
                     "contact": "contact pairs and exclusions", "keyframe": "keyframes",
                     "visual": "visual settings", "statistic": "statistics", "size": "size settings",
                     "custom": "custom data", "extension": "plugins' extensions"}


@dataclass(frozen=True)
class Compiler:
    """The ``<compiler>`` settings that change the reading (module docstring)."""

    degree: bool = True
    eulerseq: str = "xyz"
    inertiafromgeom: str = "auto"           # "false", "true" or "auto"
    inertiagrouprange: tuple[int, int] = (0, 5)
    boundmass: float = 0.0
    boundinertia: float = 0.0
    balanceinertia: bool = False
    settotalmass: float = -1.0
    alignfree: bool = False
    fusestatic: bool = False
    autolimits: bool = True
    meshdir: str = ""
    strippath: bool = False


@dataclass
class MJCFInertial:
    """An explicit ``<inertial>``: mass, centre of mass and rotational inertia about it (body frame)."""

    mass: float
    pos: np.ndarray
    quat: np.ndarray                         # (w, x, y, z) of the principal frame
    diag: np.ndarray | None                  # diaginertia, or None with fullinertia
    full: np.ndarray | None                  # fullinertia (xx, yy, zz, xy, xz, yz), or None


@dataclass
class MJCFGeom:
    """A ``<geom>`` with its attributes resolved (its frame in the body frame, frames applied)."""

    type: str
    size: np.ndarray
    pos: np.ndarray
    quat: np.ndarray
    fromto: np.ndarray | None
    mass: float | None
    density: float
    shell: bool
    group: int
    mesh: str | None
    frame_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))     # the enclosing <frame>s, composed
    frame_quat: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    mass_from_class: bool = False            # its mass is a default class's (the element sets none)
    contype: int = 1
    conaffinity: int = 1
    element: object = field(repr=False, default=None)


@dataclass
class MJCFJoint:
    """A joint: its type, its anchor and axis in the body frame, and what MuJoCo reads of it."""

    index: int                               # MuJoCo's joint id
    name: str                                # given or generated (element_names)
    given_name: str | None
    type: str                                # "hinge", "slide", "ball", "free"
    body: int
    pos: np.ndarray
    axis: np.ndarray
    ref: float
    springref: float
    armature: float
    damping: float
    limited: bool
    range: tuple[float, float]
    align: str = "auto"                      # a free joint's align ("false", "true", "auto": the compiler's)
    element: object = field(repr=False, default=None)


@dataclass
class MJCFBody:
    """A body: its frame in its parent's (``pos``, ``quat``), its joints, geoms and inertial, then (compiled by
    :mod:`.mjcf_inertia`) its mass, centre of mass ``com`` and rotational inertia about it ``inertia`` (body
    frame)."""

    index: int
    name: str
    given_name: str | None
    parent: int
    pos: np.ndarray
    quat: np.ndarray
    joints: list[MJCFJoint] = field(default_factory=list)
    geoms: list[MJCFGeom] = field(default_factory=list)
    inertial: MJCFInertial | None = None
    mocap: bool = False
    element: object = field(repr=False, default=None)
    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    diag: np.ndarray = field(default_factory=lambda: np.zeros(3))     # principal moments (MuJoCo's body_inertia)
    iR: np.ndarray = field(default_factory=lambda: np.eye(3))         # principal axes (MuJoCo's body_iquat)
    aligned: bool = False                    # a free body whose frame MuJoCo moved to its inertial frame


@dataclass(frozen=True)
class MJCFMesh:
    """A mesh asset: its file (resolved) or inline data, scale and inertia mode."""

    name: str
    file: str | None
    scale: np.ndarray
    inertia: str                             # "legacy", "convex", "exact", "shell"
    vertex: np.ndarray | None
    face: np.ndarray | None
    refpos: np.ndarray
    refquat: np.ndarray
    element: object = field(repr=False, default=None)


@dataclass(frozen=True)
class MJCFEquality:
    """An ``<equality><joint>``: ``joint1 - ref1 = polycoef(joint2 - ref2)``."""

    joint1: str
    joint2: str | None
    polycoef: tuple[float, ...]
    active: bool
    element: object = field(repr=False, default=None)


@dataclass
class MJCFModel:
    """The reading of an MJCF file: bodies in MuJoCo's order (0 is the world), joints, meshes, settings, notes."""

    name: str
    document: Document
    compiler: Compiler
    gravity: np.ndarray
    bodies: list[MJCFBody]
    joints: list[MJCFJoint]
    meshes: dict[str, MJCFMesh]
    equalities: list[MJCFEquality]
    notes: list[str]

    @property
    def source(self) -> str:
        return self.document.file or "<string>"


def element_names(kind: str, given) -> list[str]:
    """The names of MuJoCo's elements of one kind in id order: given names, ``<kind><id>`` for the unnamed
    (with ``_`` appended until unique). The MuJoCo peer names MuJoCo's compiled joints the same way."""
    given = [g or "" for g in given]
    taken = set(given)
    out = []
    for i, g in enumerate(given):
        if g:
            out.append(g)
            continue
        name = f"{kind}{i}"
        while name in taken:
            name += "_"
        taken.add(name)
        out.append(name)
    return out


class _Attrs:
    """An element's attributes over its default class (see :mod:`.mjcf_xml`)."""

    def __init__(self, doc: Document, el, cls: dict) -> None:
        self.doc, self.el, self.cls = doc, el, cls

    def text(self, key: str, default: str | None = None) -> str | None:
        if key in self.el.attrib:
            return self.el.get(key)
        return self.cls[key][0] if key in self.cls else default

    def has(self, key: str) -> bool:
        return key in self.el.attrib or key in self.cls

    def vec(self, key: str, n: int, default, exact: bool = True) -> np.ndarray:
        out = np.array(default, dtype=float).reshape(n)
        if key in self.cls:
            value, owner = self.cls[key]
            got = numbers(self.doc, owner, key, value, count=n if exact else None, at_most=None if exact else n)
            out[:got.size] = got
        if key in self.el.attrib:
            got = numbers(self.doc, self.el, key, count=n if exact else None, at_most=None if exact else n)
            out[:got.size] = got
        return out

    def num(self, key: str, default: float) -> float:
        return float(self.vec(key, 1, [default])[0])

    def choice(self, key: str, options, default: str) -> str:
        value = self.text(key, default) or default
        if value not in options:
            raise self.doc.error(f"attribute {key!r}: {value!r} is not one of {', '.join(options)}", self.el)
        return value

    def flag(self, key: str, default: bool) -> bool:
        return self.choice(key, ("false", "true"), "true" if default else "false") == "true"


def _compiler(doc: Document) -> Compiler:
    values: dict = {}
    for el in doc.root.findall("compiler"):
        a = _Attrs(doc, el, {})
        if a.text("coordinate", "local") == "global":
            raise doc.error("global coordinates are no longer supported (MuJoCo refuses them too)", el)
        if "angle" in el.attrib:
            values["degree"] = a.choice("angle", ("radian", "degree"), "degree") == "degree"
        if "eulerseq" in el.attrib:
            seq = el.get("eulerseq")
            if len(seq) != 3 or any(c not in "xyzXYZ" for c in seq):
                raise doc.error(f"eulerseq {seq!r} must be three of x, y, z, X, Y, Z", el)
            values["eulerseq"] = seq
        if "inertiafromgeom" in el.attrib:
            values["inertiafromgeom"] = a.choice("inertiafromgeom", ("false", "true", "auto"), "auto")
        if "inertiagrouprange" in el.attrib:
            g = a.vec("inertiagrouprange", 2, [0, 5])
            values["inertiagrouprange"] = (int(g[0]), int(g[1]))
        for key in ("boundmass", "boundinertia", "settotalmass"):
            if key in el.attrib:
                values[key] = a.num(key, 0.0)
        for key in ("balanceinertia", "alignfree", "fusestatic", "autolimits", "strippath"):
            if key in el.attrib:
                values[key] = a.flag(key, False)
        for key in ("assetdir", "meshdir"):          # meshdir overrides assetdir (MuJoCo's order)
            if key in el.attrib:
                values["meshdir"] = el.get(key)
    return Compiler(**values)


def _gravity(doc: Document) -> np.ndarray:
    g = np.array([0.0, 0.0, -9.81])
    for el in doc.root.findall("option"):
        if "gravity" in el.attrib:
            g = numbers(doc, el, "gravity", count=3)
        for flag in el.findall("flag"):
            if flag.get("gravity") == "disable":
                g = np.zeros(3)
    return g


class _Reader:
    def __init__(self, doc: Document, defaults: Defaults, compiler: Compiler) -> None:
        self.doc, self.defaults, self.compiler = doc, defaults, compiler
        self.bodies: list[MJCFBody] = []
        self.joints: list[MJCFJoint] = []
        self.notes: dict[str, int] = {}

    def note(self, what: str) -> None:
        self.notes[what] = self.notes.get(what, 0) + 1

    def attrs(self, el, tag: str, childclass: str | None) -> _Attrs:
        cls = el.get("class") or childclass or self.defaults.top
        if cls not in self.defaults.classes:
            raise self.doc.error(f"unknown default class {cls!r}", el)
        return _Attrs(self.doc, el, self.defaults.of(cls, tag))

    def angle(self, value: float) -> float:
        return value * np.pi / 180.0 if self.compiler.degree else value

    def orientation(self, a: _Attrs) -> np.ndarray:
        """The ``(w, x, y, z)`` quaternion of an element's frame (``ResolveOrientation``)."""
        el = a.el
        own = [k for k in ALTERNATIVES if k in el.attrib]
        if len(own) + ("quat" in el.attrib) > 1:
            raise self.doc.error("multiple orientation specifiers are not allowed", el)
        alt = own[0] if own else next((k for k in ALTERNATIVES if k in a.cls), None)
        if alt is None:
            quat = a.vec("quat", 4, [1.0, 0.0, 0.0, 0.0])
            if not np.any(quat):
                raise self.doc.error("attribute 'quat': the zero quaternion is not a rotation", el)
            return normalized(quat)[0]
        v = a.vec(alt, ALTERNATIVES[alt], [np.nan] * ALTERNATIVES[alt], exact=alt != "axisangle")
        if np.any(np.isnan(v)):
            raise self.doc.error(f"attribute {alt!r} must hold {ALTERNATIVES[alt]} numbers", el)
        if alt == "axisangle":
            axis, n = normalized(v[:3])
            if n < MJ_EPS:
                raise self.doc.error("axisangle too small", el)
            return axis_angle_quat(axis, self.angle(v[3]))
        if alt == "xyaxes":
            x, nx = normalized(v[:3])
            if nx < MJ_EPS:
                raise self.doc.error("xaxis too small", el)
            y, ny = normalized(v[3:] - x * float(x @ v[3:]))
            if ny < MJ_EPS:
                raise self.doc.error("yaxis too small", el)
            z, nz = normalized(np.cross(x, y))
            if nz < MJ_EPS:
                raise self.doc.error("cross(xaxis, yaxis) too small", el)
            return frame_to_quat(x, y, z)
        if alt == "zaxis":
            z, nz = normalized(v)
            if nz < MJ_EPS:
                raise self.doc.error("zaxis too small", el)
            return z_to_quat(z)
        return euler_quat(np.array([self.angle(e) for e in v]), self.compiler.eulerseq)

    # ------------------------------------------------------------------ the tree
    def read(self) -> None:
        world = self.doc.root.findall("worldbody")
        self.bodies.append(MJCFBody(0, "world", "world", -1, np.zeros(3), np.array([1.0, 0, 0, 0]),
                                    element=world[0] if world else None))
        stack: list = []
        for wb in reversed(world):
            stack.extend((child, 0, np.zeros(3), np.array([1.0, 0, 0, 0]), None) for child in reversed(list(wb)))
        # (element, body index, frame pos, frame quat, childclass); bodies get ids when popped (preorder)
        while stack:
            el, body, fpos, fquat, cc = stack.pop()
            tag = el.tag
            if tag == "body":
                index = self.body(el, body, fpos, fquat, cc)
                stack.extend((child, index, np.zeros(3), np.array([1.0, 0, 0, 0]), el.get("childclass") or cc)
                             for child in reversed(list(el)))
            elif tag == "frame":
                a = self.attrs(el, "frame", cc)
                pos, quat = accumulate(fpos, fquat, a.vec("pos", 3, [0, 0, 0]), self.orientation(a))
                cc_f = el.get("childclass") or cc
                stack.extend((child, body, pos, quat, cc_f) for child in reversed(list(el)))
            elif tag in ("geom",):
                self.geom(el, body, fpos, fquat, cc)
            elif tag in ("joint", "freejoint"):
                if body == 0:
                    raise self.doc.error("joints cannot be defined in the world body", el)
                self.joint(el, body, fpos, fquat, cc)
            elif tag == "inertial":
                if body == 0:
                    raise self.doc.error("the world body has no <inertial>", el)
                self.inertial(el, body)
            elif tag in _REFUSED:
                raise self.doc.error(f"<{tag}> is not read by phasescrew: {_REFUSED[tag]} would change the bodies "
                                     "and joints", el, kind=MJCFUnsupportedError)
            elif tag == "plugin":
                raise self.doc.error("a body plugin (its passive forces) is not read by phasescrew", el,
                                     kind=MJCFUnsupportedError)
            elif tag in ("site", "camera", "light"):
                self.note(f"{tag}s (no mass: not part of the dynamics)")
            else:
                raise self.doc.error(f"unknown element <{tag}> in the kinematic tree", el)

    def body(self, el, parent: int, fpos, fquat, cc) -> int:
        a = _Attrs(self.doc, el, {})
        pos, quat = accumulate(fpos, fquat, a.vec("pos", 3, [0, 0, 0]), self.orientation(a))
        index = len(self.bodies)
        mocap = a.flag("mocap", False)
        if mocap:
            if parent != 0:
                raise self.doc.error("a mocap body must be a child of the world body", el)
            self.note("mocap bodies (fixed in the dynamics)")
        if a.num("gravcomp", 0.0) != 0.0:
            self.note("gravcomp (gravity compensation: a passive force in MuJoCo, not part of g)")
        self.bodies.append(MJCFBody(index, el.get("name") or "", el.get("name"), parent, pos, quat, mocap=mocap,
                                    element=el))
        return index

    def geom(self, el, body: int, fpos, fquat, cc) -> None:
        a = self.attrs(el, "geom", cc)
        gtype = a.choice("type", GEOM_TYPES, "sphere")
        fromto = a.vec("fromto", 6, [np.nan] * 6) if a.has("fromto") else None
        pos = a.vec("pos", 3, [0, 0, 0])
        quat = self.orientation(a) if fromto is None else np.array([1.0, 0, 0, 0])
        mass = a.num("mass", 0.0) if a.has("mass") else None
        g = MJCFGeom(gtype, a.vec("size", 3, [0, 0, 0], exact=False), pos, quat, fromto, mass,
                     a.num("density", 1000.0), a.flag("shellinertia", False), int(a.num("group", 0)),
                     a.text("mesh"), np.asarray(fpos, float), np.asarray(fquat, float),
                     mass is not None and "mass" not in el.attrib, int(a.num("contype", 1)),
                     int(a.num("conaffinity", 1)), element=el)
        if body > 0:
            self.bodies[body].geoms.append(g)

    def joint(self, el, body: int, fpos, fquat, cc) -> None:
        free = el.tag == "freejoint"
        a = _Attrs(self.doc, el, {}) if free else self.attrs(el, "joint", cc)
        jtype = "free" if free else a.choice("type", JOINT_TYPES, "hinge")
        pos = np.zeros(3) if jtype == "free" else a.vec("pos", 3, [0, 0, 0])
        if jtype in ("free", "ball"):
            axis = np.array([0.0, 0.0, 1.0])
        else:
            axis, n = normalized(a.vec("axis", 3, [0, 0, 1]))
            if n < MJ_EPS:
                raise self.doc.error("axis too small in joint", el)
        if jtype != "free" and (np.any(fpos) or np.any(fquat != [1, 0, 0, 0])):
            pos, _ = accumulate(fpos, fquat, pos, np.array([1.0, 0, 0, 0]))
            if jtype != "ball":
                axis = normalized(quat_to_matrix(fquat) @ axis)[0]
        limited_text = a.choice("limited", ("false", "true", "auto"), "auto")
        rng = a.vec("range", 2, [0, 0])
        if jtype == "free":
            limited = False
        elif limited_text == "auto":
            if bool(np.any(rng != 0)) and not self.compiler.autolimits:
                raise self.doc.error("joint has `range` but not `limited`: set autolimits=\"true\" in <compiler>, "
                                     "set `limited`, or remove `range`", el)
            limited = bool(rng[0] < rng[1])
        else:
            limited = limited_text == "true"
        ref, springref = a.num("ref", 0.0), a.num("springref", 0.0)
        if jtype == "hinge":
            ref, springref = self.angle(ref), self.angle(springref)
            rng = np.array([self.angle(r) for r in rng])
        if limited and jtype not in ("ball",) and rng[0] >= rng[1]:
            raise self.doc.error("range[0] should be smaller than range[1] in joint", el)
        damping = a.vec("damping", 3, [0, 0, 0], exact=False)
        if np.any(damping[1:]):
            self.note("polynomial damping terms b, c (only the linear coefficient is kept)")
        if np.any(a.vec("stiffness", 3, [0, 0, 0], exact=False)) or np.any(a.vec("springdamper", 2, [0, 0])):
            self.note("joint springs (stiffness, springref: passive forces, not part of M or g)")
        if a.num("frictionloss", 0.0):
            self.note("joint frictionloss (a constraint force)")
        arm = 0.0 if free else a.num("armature", 0.0)
        if arm < 0 or damping[0] < 0:
            raise self.doc.error("armature and damping must not be negative", el)
        align = a.choice("align", ("false", "true", "auto"), "auto") if free else "auto"
        j = MJCFJoint(len(self.joints), "", el.get("name"), jtype, body, pos, axis, ref, springref, arm,
                      float(damping[0]), limited, (float(rng[0]), float(rng[1])), align, element=el)
        self.joints.append(j)
        self.bodies[body].joints.append(j)

    def inertial(self, el, body: int) -> None:
        a = _Attrs(self.doc, el, {})
        for key in ("pos", "mass"):
            if key not in el.attrib:
                raise self.doc.error(f"missing attribute {key!r}", el)
        full = a.vec("fullinertia", 6, [0] * 6) if "fullinertia" in el.attrib else None
        diag = a.vec("diaginertia", 3, [0, 0, 0]) if "diaginertia" in el.attrib else None
        if full is not None and diag is not None and np.any(diag):
            raise self.doc.error("fullinertia and diagonal inertia cannot both be specified", el)
        if full is not None and any(k in el.attrib for k in ("quat", *ALTERNATIVES)):
            raise self.doc.error("fullinertia and inertial orientation cannot both be specified", el)
        if full is None and diag is None:
            raise self.doc.error("one of 'diaginertia' and 'fullinertia' is required", el)
        mass = a.num("mass", 0.0)
        self.bodies[body].inertial = MJCFInertial(mass, a.vec("pos", 3, [0, 0, 0]), self.orientation(a),
                                                  None if full is not None else diag, full)


def _meshes(doc: Document, defaults: Defaults, compiler: Compiler) -> dict[str, MJCFMesh]:
    out: dict[str, MJCFMesh] = {}
    for asset in doc.root.findall("asset"):
        for el in asset.findall("mesh"):
            cls = el.get("class") or defaults.top
            if cls not in defaults.classes:
                raise doc.error(f"unknown default class {cls!r}", el)
            a = _Attrs(doc, el, defaults.of(cls, "mesh"))
            file = a.text("file")
            name = el.get("name") or (_stem(file) if file else None)
            if not name:
                raise doc.error("a mesh needs a name or a file", el)
            vertex = numbers(doc, el, "vertex") if "vertex" in el.attrib else None
            face = numbers(doc, el, "face").astype(int) if "face" in el.attrib else None
            if "refpos" in el.attrib or "refquat" in el.attrib:
                raise doc.error("refpos/refquat (a mesh's reference frame) is not read by phasescrew", el,
                                kind=MJCFUnsupportedError)
            out[name] = MJCFMesh(name, _mesh_path(doc, compiler, file) if file else None,
                                 a.vec("scale", 3, [1, 1, 1]),
                                 a.choice("inertia", ("convex", "exact", "legacy", "shell"), "legacy"), vertex, face,
                                 np.zeros(3), np.array([1.0, 0, 0, 0]), element=el)
    return out


def _stem(file: str) -> str:
    base = file.replace("\\", "/").rsplit("/", 1)[-1]
    return base.rsplit(".", 1)[0] if "." in base else base


def _mesh_path(doc: Document, compiler: Compiler, file: str) -> str:
    """MuJoCo's rule: strippath, then an absolute file as is, else an absolute meshdir + file, else the main
    file's directory + meshdir + file."""
    from pathlib import Path
    if compiler.strippath:
        file = file.replace("\\", "/").rsplit("/", 1)[-1]
    if Path(file).is_absolute():
        return file
    if compiler.meshdir and Path(compiler.meshdir).is_absolute():
        return str(Path(compiler.meshdir) / file)
    base = doc.directory if doc.directory is not None else Path.cwd()
    return str(base / compiler.meshdir / file)


def _equalities(doc: Document, reader: _Reader) -> list[MJCFEquality]:
    out = []
    for section in doc.root.findall("equality"):
        for el in section:
            if el.tag != "joint":
                reader.note(f"equality <{el.tag}> constraints (constraint forces)")
                continue
            a = _Attrs(doc, el, reader.defaults.of(el.get("class") or reader.defaults.top, "equality"))
            if "joint1" not in el.attrib:
                raise doc.error("missing attribute 'joint1'", el)
            coef = a.vec("polycoef", 5, [0, 1, 0, 0, 0], exact=False)
            out.append(MJCFEquality(el.get("joint1"), el.get("joint2"), tuple(float(c) for c in coef),
                                    a.flag("active", True), element=el))
    return out


def read_mjcf(source, *, source_name: str | None = None) -> MJCFModel:
    """Read an MJCF file (a path) or MJCF text into an :class:`MJCFModel` (bodies, joints, geoms, settings).

    Masses and inertias are not computed yet (:func:`.mjcf_inertia.compile_inertias` does). Raises
    :class:`~phasescrew.errors.MJCFError` (file, line, element, name) for what MuJoCo's compiler refuses too,
    :class:`~phasescrew.errors.MJCFUnsupportedError` for what phasescrew does not read.
    """
    doc = read_document(source, source_name=source_name)
    defaults = read_defaults(doc)
    compiler = _compiler(doc)
    reader = _Reader(doc, defaults, compiler)
    reader.read()
    for tag, why in _IGNORED_SECTIONS.items():
        if doc.root.find(tag) is not None:
            reader.note(why)
    for el in doc.root.findall("deformable"):
        if len(el):
            raise doc.error("deformable objects (flex, skin bodies) are not read by phasescrew", el,
                            kind=MJCFUnsupportedError)
    bodies = reader.bodies
    joints = [j for b in bodies for j in b.joints]          # MuJoCo's joint ids: body by body, in document order
    for i, j in enumerate(joints):
        j.index = i
    for b, name in zip(bodies, element_names("body", [b.given_name for b in bodies])):
        b.name = name
    for j, name in zip(joints, element_names("joint", [j.given_name for j in joints])):
        j.name = name
    _check_structure(doc, bodies)
    meshes = _meshes(doc, defaults, compiler)
    equalities = _equalities(doc, reader)
    notes = [f"ignored: {what}" + (f" ({n})" if n > 1 else "") for what, n in reader.notes.items()]
    return MJCFModel(doc.root.get("model") or (_stem(doc.file) if doc.file else "mjcf"), doc, compiler,
                     _gravity(doc), bodies, joints, meshes, equalities, notes)


def _check_structure(doc: Document, bodies: list[MJCFBody]) -> None:
    """The compiler's checks on each body's joints (``mjCBody::Compile``, ``mjCModel`` for free joints)."""
    for b in bodies[1:]:
        types = [j.type for j in b.joints]
        if "free" in types and len(types) > 1:
            raise doc.error("free joint can only appear by itself", b.element, element="body", name=b.given_name)
        if "free" in types and b.parent != 0:
            raise doc.error("free joint can only be used on top level", b.element, element="body",
                            name=b.given_name)
        dofs = sum({"free": 6, "ball": 3}.get(t, 1) for t in types)
        if dofs > 6:
            raise doc.error(f"more than 6 dofs in body {b.name!r}", b.element, element="body", name=b.given_name)
        ball = False
        for t in types:
            if t in ("ball", "hinge") and ball:
                raise doc.error(f"ball followed by rotation in body {b.name!r}", b.element, element="body",
                                name=b.given_name)
            ball = ball or t == "ball"
        if b.mocap and b.joints:
            raise doc.error(f"mocap body {b.name!r} is not a fixed child of world", b.element, element="body",
                            name=b.given_name)
