"""From an MJCF reading to the :class:`~phasescrew.Chain`: :func:`load_mjcf`.

The reading (:func:`.mjcf.read_mjcf`, masses by :func:`.mjcf_inertia.compile_inertias`) becomes the
tree of links and joints the URDF loader builds chains from (:class:`~.urdf.URDFModel`), and
:func:`~.build.build_chain` (the one chain builder) does the rest: bodies welded together merge, world
inertias, motion columns, mimic couplings, the singular-subtree checks. What each MuJoCo element becomes:

======================== ===================================================================================
MJCF                     chain
======================== ===================================================================================
``worldbody``            the fixed root link ``world``; its geoms carry no mass (MuJoCo's rule)
body without joints      welded to its parent (a fixed joint: its mass joins the parent's body)
``free`` joint           a ``floating`` joint from the world, at the world origin: ``q`` is MuJoCo's ``qpos``
                         of the joint, its quaternion reordered to ``(x, y, z, w)``, and ``v`` the body's
                         twist in the body frame ``(omega; v)`` (MuJoCo's ``qvel`` is the linear velocity
                         in the world frame, then the angular one in the body frame)
``ball`` joint           a ``spherical`` joint at the joint's ``pos``: ``q`` is ``qpos`` reordered, ``v`` is
                         ``qvel`` (the angular velocity in the body frame)
``hinge`` / ``slide``    ``revolute`` / ``prismatic`` (limits from ``range`` when limited): ``q = qpos``.
                         MuJoCo moves the body by ``qpos - ref``, so the joint's home frame (``q = 0``) is
                         the file's pose turned (shifted) by ``-ref`` about (along) the axis
several joints in a body composed in document order, as MuJoCo's ``mj_kinematics``: the body's frame is
                         ``T_body prod_i Trans(p_i) J_i(q_i) Trans(-p_i)``; each joint but the last gets a
                         massless link ``body/joint`` at its anchor, and the body's link sits at the last
                         joint's anchor ``p_k`` (its inertia and its children's frames moved by ``-p_k``)
the frames               (``Chain.frame_names``) the frame named after a body is MuJoCo's body frame
                         (``data.xpos``, ``data.xmat``), for every joint arrangement; the frame ``body/joint``
                         is joint ``i``'s: ``T_body prod_{l<=i} Trans(p_l) J_l(q_l) Trans(-p_l) Trans(p_i)``,
                         at its anchor with the body's axes after the joints up to ``i`` (the massless links
                         above, and, when the last joint sits off the body origin, the last joint's link:
                         the body frame is then that link's frame moved by ``-p_k``, :func:`body_frames`).
                         A joint's name names its frame too (:meth:`~phasescrew.Chain.frame_index`)
``<inertial>``, geoms    the body's mass, centre of mass and inertia as MuJoCo's compiler computes them
                         (:mod:`.mjcf_inertia`)
``<option gravity>``     the chain's gravity (unless ``gravity=`` is given)
joint ``armature``       ``Chain.model_armature`` (included in M only under ``armature="model"``);
joint ``damping``        ``Chain.damping`` (the linear coefficient; never part of a quantity)
``<equality><joint>``    with ``mimic=True``, a linear, active coupling of two hinges or slides
                         (``polycoef = (a0, a1, 0, 0, 0)``) makes ``joint1`` a mimic of ``joint2``:
                         ``q1 = a1 q2 + a0 + ref1 - a1 ref2``; otherwise (MuJoCo's own reading: both joints
                         are degrees of freedom, the equality a constraint force) both stay independent
======================== ===================================================================================

So phasescrew's ``q`` is MuJoCo's ``qpos`` (quaternions ``(x, y, z, w)`` instead of ``(w, x, y, z)``), its
home ``q = 0`` is MuJoCo's ``qpos = 0`` (not ``qpos0``), and joints are named as MuJoCo names them
(:func:`.mjcf.element_names` for the unnamed).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from ..errors import MJCFError
from .build import build_chain
from .formats import is_mjcf
from .mjcf import MJCFBody, MJCFModel, read_mjcf
from .mjcf_frames import axis_angle_quat, quat_to_matrix
from .mjcf_inertia import MUJOCO, ReadingVariant, compile_inertias
from .record import ARMATURE_SETTINGS, Chain, with_armature
from .urdf import URDFJoint, URDFLink, URDFModel

__all__ = ["load_mjcf", "read_compiled", "to_links", "links_of", "body_frames", "WORLD", "is_mjcf"]

#: The root link of every MJCF chain (MuJoCo's world body).
WORLD = "world"
_TYPES = {"hinge": "revolute", "slide": "prismatic", "ball": "spherical", "free": "floating"}


def read_compiled(source, *, source_name: str | None = None, variant: ReadingVariant = MUJOCO) -> MJCFModel:
    """The reading of an MJCF file with every body's mass and inertia compiled (:mod:`.mjcf_inertia`; ``variant``:
    another reader's choices, for the diagnosis)."""
    return compile_inertias(read_mjcf(source, source_name=source_name), variant)


def _unique(name: str, taken: set[str]) -> str:
    while name in taken:
        name += "_"
    taken.add(name)
    return name


def _mat(R: np.ndarray) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in R)


def _vec(v) -> tuple[float, float, float]:
    return float(v[0]), float(v[1]), float(v[2])


def _anchor(b: MJCFBody) -> np.ndarray:
    """Where the body's link sits in the body frame: its last joint's anchor (zero without joints or free)."""
    if b.joints and b.joints[-1].type != "free":
        return np.asarray(b.joints[-1].pos, float)
    return np.zeros(3)


def _origin(b: MJCFBody, offset_parent: np.ndarray):
    """The body frame in its parent's link frame: ``Trans(-offset_parent) (pos, quat)`` as ``(xyz, R)``."""
    return np.asarray(b.pos, float) - offset_parent, quat_to_matrix(b.quat)


def _mimics(model: MJCFModel, mimic: bool, notes: list[str]) -> dict[str, tuple[str, float, float]]:
    """``{joint1: (joint2, multiplier, offset)}`` of the equalities read as mimic joints (module docstring)."""
    out: dict[str, tuple[str, float, float]] = {}
    by_given = {j.given_name: j for j in model.joints if j.given_name}
    for eq in model.equalities:
        j1, j2 = by_given.get(eq.joint1), by_given.get(eq.joint2) if eq.joint2 else None
        if j1 is None or (eq.joint2 and j2 is None):
            raise model.document.error(f"equality names a joint that does not exist ({eq.joint1!r}, "
                                       f"{eq.joint2!r})", eq.element)
        linear = all(c == 0.0 for c in eq.polycoef[2:])
        scalar = j1.type in ("hinge", "slide") and (j2 is None or j2.type in ("hinge", "slide"))
        if not scalar:
            raise model.document.error("joint equality between joints that are not hinges or slides", eq.element)
        if not mimic:
            notes.append(f"note: equality joint {eq.joint1!r} = f({eq.joint2!r}) read as two independent joints "
                         "(MuJoCo's degrees of freedom; mimic=True couples a linear one)")
            continue
        if not (eq.active and j2 is not None and linear and j1.name not in out):
            notes.append(f"note: equality joint {eq.joint1!r} = f({eq.joint2!r}) not coupled (inactive, one joint, "
                         "non-linear or a second coupling)")
            continue
        a0, a1 = eq.polycoef[0], eq.polycoef[1]
        out[j1.name] = (j2.name, a1, a0 + j1.ref - a1 * j2.ref)
    return out


def to_links(model: MJCFModel, *, mimic: bool = False) -> tuple[URDFModel, list[str]]:
    """The compiled reading as links and joints (:class:`~.urdf.URDFModel`, the chain builder's input), and
    the notes of what was left out (module docstring)."""
    urdf, notes, _ = _links(model, mimic)
    return urdf, notes


def _links(model: MJCFModel, mimic: bool) -> tuple[URDFModel, list[str], dict[str, tuple[str, np.ndarray]]]:
    """:func:`to_links`, and the bodies whose link sits off the body frame: ``{body: (the name of its last
    joint's frame, that joint's anchor p_k)}`` (:func:`body_frames`)."""
    notes = list(model.notes)
    anchors: dict[str, tuple[str, np.ndarray]] = {}
    links: dict[str, URDFLink] = {WORLD: URDFLink(WORLD, line=None)}
    joints: dict[str, URDFJoint] = {}
    taken = {b.name for b in model.bodies} | {j.name for j in model.joints}
    coupled = _mimics(model, mimic, notes)
    offset = {0: np.zeros(3)}
    for b in model.bodies[1:]:
        parent = model.bodies[b.parent]
        parent_link = WORLD if b.parent == 0 else parent.name
        xyz, R = _origin(b, offset[b.parent])
        off = _anchor(b)
        offset[b.index] = off
        if np.any(off != 0.0):
            anchors[b.name] = (_unique(f"{b.name}/{b.joints[-1].name}", taken), off)
        line = model.document.where(b.element)[1]
        if not b.joints:
            name = _unique(f"{b.name}:weld", taken)
            joints[name] = URDFJoint(name, "fixed", parent_link, b.name, xyz=_vec(xyz), rotation=_mat(R), line=line)
        elif b.joints[0].type == "free":
            j = b.joints[0]
            joints[j.name] = URDFJoint(j.name, "floating", WORLD, b.name, line=model.document.where(j.element)[1])
        else:
            prev_link, prev_anchor = parent_link, None
            for k, j in enumerate(b.joints):
                last = k == len(b.joints) - 1
                child = b.name if last else _unique(f"{b.name}/{j.name}", taken)
                p = np.asarray(j.pos, float)
                if prev_anchor is None:                  # T_body Trans(p_1)
                    jxyz, jR = xyz + R @ p, R
                else:                                    # Trans(p_i - p_{i-1})
                    jxyz, jR = p - prev_anchor, np.eye(3)
                if j.type == "hinge" and j.ref != 0.0:   # the home frame turned by -ref about the axis
                    jR = jR @ quat_to_matrix(axis_angle_quat(j.axis, -j.ref))
                elif j.type == "slide" and j.ref != 0.0:  # ... shifted by -ref along it
                    jxyz = jxyz - jR @ (j.ref * np.asarray(j.axis, float))
                lo, hi = (j.range if j.limited and j.type in ("hinge", "slide") else (None, None))
                master = coupled.get(j.name)
                joints[j.name] = URDFJoint(
                    j.name, _TYPES[j.type], prev_link, child, xyz=_vec(jxyz), rotation=_mat(jR),
                    axis=_vec(j.axis), has_limit=lo is not None, lower=lo, upper=hi,
                    mimic=master[0] if master else None, mimic_multiplier=master[1] if master else 1.0,
                    mimic_offset=master[2] if master else 0.0, line=model.document.where(j.element)[1])
                if not last:
                    links[child] = URDFLink(child, line=line)
                prev_link, prev_anchor = child, p
        links[b.name] = URDFLink(b.name, mass=float(b.mass), com_xyz=_vec(b.com - off),
                                 inertia=_mat(b.inertia), has_inertial=True, line=line)
    urdf = URDFModel(name=model.name, links=links, joints=joints, root=WORLD, source=model.source, text="",
                     sha256=model.document.sha256)
    return urdf, notes, anchors


def links_of(chain: Chain) -> URDFModel:
    """The links and joints a chain read from MJCF was built from (:func:`to_links`; its file read again, its
    text when it was given as text), with the chain's mimic setting: what the diagnosis's layout reads."""
    source = chain.source if chain.source and Path(chain.source).is_file() else chain.mjcf_text
    return to_links(read_compiled(source), mimic=chain.has_mimic)[0]


def body_frames(chain: Chain, anchors: dict[str, tuple[str, np.ndarray]]) -> Chain:
    """``chain`` (built from :func:`to_links`) with MuJoCo's body frames (module docstring, "the frames").

    ``anchors``: ``{body: (name, p_k)}``, the bodies whose link (the frame the builder gives the body's name)
    sits at its last joint's anchor ``p_k != 0``. That frame keeps its pose and becomes the joint's, named
    ``name`` (``body/joint``); the body's frame follows it, on the same body, at ``H Trans(-p_k)``
    (``H`` its home pose: MuJoCo's ``T_body ... J_k Trans(-p_k)``), the frames of the child bodies below the
    body's. Only the frame fields change: the bodies, their inertias and screws are the builder's, bit for bit.
    """
    if not anchors:
        return chain
    names, bodies, parents, joints, home, home_ref = [], [], [], [], [], []
    new_index: dict[int, int] = {-1: -1}
    placed = chain.frame_placements_ref
    for f, name in enumerate(chain.frame_names):
        H = np.asarray(chain.frame_placements[f], float)
        Hr = None if placed is None else np.asarray(placed[f], float)
        parent = new_index[chain.frame_parents[f]]
        if name in anchors:
            joint_frame, p = anchors[name]
            names.append(joint_frame)
            bodies.append(chain.frame_bodies[f])
            parents.append(parent)
            joints.append(chain.frame_joints[f])
            home.append(H)
            home_ref.append(Hr)
            parent = len(names) - 1
            shift = np.eye(4)
            shift[:3, 3] = -np.asarray(p, float)
            H = H @ shift
            Hr = None if Hr is None else Hr @ shift
            joint = ""
        else:
            joint = chain.frame_joints[f]
        new_index[f] = len(names)
        names.append(name)
        bodies.append(chain.frame_bodies[f])
        parents.append(parent)
        joints.append(joint)
        home.append(H)
        home_ref.append(Hr)
    n = len(names)
    return dataclasses.replace(
        chain, frame_names=tuple(names), frame_bodies=tuple(bodies), frame_parents=tuple(parents),
        frame_joints=tuple(joints), frame_placements=np.array(home).reshape(n, 4, 4),
        frame_placements_ref=None if placed is None else np.array(home_ref).reshape(n, 4, 4))


def load_mjcf(source, *, mimic: bool = False, strict: bool = False, gravity=None, armature: str = "zero",
              source_name: str | None = None) -> Chain:
    """Load an MJCF file (a path) or MJCF text as a :class:`~phasescrew.Chain`, reading it as MuJoCo does.

    The reading is MuJoCo's (:mod:`.mjcf`, :mod:`.mjcf_inertia`, the table of this module). ``gravity``:
    the file's ``<option gravity>`` unless given. ``mimic=True`` couples linear joint equalities.
    ``armature="model"`` includes the joints' ``armature`` in M (the engine and the reference both: the
    ``--armature model`` setting); the default ``"zero"`` keeps it in ``Chain.model_armature`` only.
    ``strict=True`` makes the builder's warnings errors. What the file holds that the dynamics do not need is
    in ``Chain.notes`` (the reports list them). Errors: :class:`~phasescrew.errors.MJCFError`
    (file:line, element, name) and :class:`~phasescrew.errors.MJCFUnsupportedError` (what phasescrew does
    not read, with the reason).
    """
    if armature not in ARMATURE_SETTINGS:
        raise MJCFError(f"armature must be one of {', '.join(map(repr, ARMATURE_SETTINGS))}, got {armature!r}")
    model = read_compiled(source, source_name=source_name)
    links, notes, anchors = _links(model, mimic)
    g = model.gravity if gravity is None else gravity
    chain = body_frames(build_chain(links, gravity=g, strict=strict, mimic=mimic), anchors)
    by_name = {j.name: j for j in model.joints}
    arm = np.array([by_name[n].armature for n in chain.joint_names])
    damp = np.array([by_name[n].damping for n in chain.joint_names])
    source = model.document.file
    if source_name is None and source is not None:          # the peers open the file again, from any folder
        source = str(Path(source).resolve())
    chain = dataclasses.replace(chain, source=source or "<string>", source_format="mjcf",
                                mjcf_text=model.document.text, urdf_text="", model_armature=arm, damping=damp,
                                notes=tuple(notes))
    return with_armature(chain, armature)
