"""From a parsed URDF (:class:`~.urdf.URDFModel`) to the :class:`~.record.Chain`: bodies, motion columns, inertias.

:func:`build_chain` walks the tree once (any depth; time and memory linear
in the joints), merges fixed joints into bodies, composes the home screws,
frames and world inertias (and, far from the origin, the same about each
root's reference point, see :mod:`.record`), couples mimic joints and finds
massless subtrees (singular mass matrix). The magnitudes of the result are
checked by :func:`.checks.checked`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..algebra import screw as sc
from ..errors import (
    InvalidInputError,
    URDFError,
    URDFStructureError,
    URDFUnsafeError,
    URDFValueError,
    URDFWarning,
)
from .checks import REFUSE_ABOVE, checked
from .frames import plane_frame, rpy_matrix
from .mimic import MIMIC_JOINT_TYPES
from .record import (
    DEFAULT_GRAVITY,
    JOINT_NQ_NV,
    MAX_JOINTS,
    ROOT_JOINT,
    Chain,
    readonly,
)
from .urdf import URDFJoint, URDFModel

__all__ = ["build_chain"]


def _link_inertia_world(link, R_link: np.ndarray, p_link: np.ndarray):
    """(m, h, I_o) of a URDF link whose frame is at (R_link, p_link) in the world."""
    m = link.mass
    c = R_link @ np.asarray(link.com_xyz) + p_link
    Rc = R_link @ rpy_matrix(link.com_rpy)
    Ic = Rc @ np.asarray(link.inertia) @ Rc.T
    Io = Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
    return m, m * c, Io


def _coupled_mimics(model: URDFModel) -> dict[str, tuple[str, float, float]]:
    """``{mimic joint: (independent master, multiplier, offset)}`` for ``mimic=True``, composed along mimic chains.

    The tags :func:`~phasescrew.model.urdf.parse_urdf` (``mimic=True``) left
    in force: a moving joint whose ``<mimic>`` names an existing moving joint.
    """
    joints = model.joints

    def follows(j: URDFJoint) -> bool:
        return (j.mimic is not None and j.type in MIMIC_JOINT_TYPES and j.mimic in joints
                and joints[j.mimic].type in MIMIC_JOINT_TYPES)

    out = {}
    for joint in joints.values():
        if not follows(joint):
            continue
        a, b, at, seen = 1.0, 0.0, joint, set()
        while follows(at):
            if at.name in seen:              # parse_urdf(mimic=True) refuses cycles; never loop regardless
                raise URDFStructureError("the <mimic> tags form a cycle", file=model.file, line=joint.mimic_line,
                                         element="joint", name=joint.name)
            seen.add(at.name)
            a, b = a * at.mimic_multiplier, a * at.mimic_offset + b     # q = a (m q' + o) + b
            assert at.mimic is not None                                # follows(at): it names its master
            at = joints[at.mimic]
        if not abs(a) <= REFUSE_ABOVE or not abs(b) <= REFUSE_ABOVE:
            raise URDFValueError(f"the <mimic> multipliers composed along the mimic chain to {at.name!r} reach "
                                 f"{a:g} (offset {b:g}), over {REFUSE_ABOVE:g}: numbers too large (the mass matrix "
                                 "grows with the square)", file=model.file, line=joint.mimic_line, element="joint",
                                 name=joint.name)
        out[joint.name] = (at.name, a, b)
    return out


@dataclass
class _Body:
    """One moving joint and the body it moves, as the walk builds it: the joint's name, type and parent joint,
    its child link, its column screws ``(k, 6)`` and home frame, its coordinates' limits, and the body's mass,
    first moment ``h`` and rotational inertia ``I_o`` about the world origin (accumulated over the links fused
    into it)."""

    name: str
    type: str
    parent: int
    link: str
    screws: np.ndarray
    frame: np.ndarray
    lower: list[float]
    upper: list[float]
    mass: float = 0.0
    h: np.ndarray = field(default_factory=lambda: np.zeros(3))
    I: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))


@checked                                         # the magnitudes of the composed quantities (model/checks.py)
@np.errstate(over="ignore", invalid="ignore")   # overflow is checked below and raised as URDFError
def build_chain(model: URDFModel, *, gravity=DEFAULT_GRAVITY, strict: bool = False, floating_base: bool = False,
                mimic: bool = False) -> Chain:
    """Turn a parsed URDF into a :class:`Chain` (iteratively: any depth; time and memory linear in the joints).

    Moving joints are numbered from the root as a depth-first walk meets
    their parent links, children in document order (every parent before its
    children). Home screws come from GA (eqs. 20, 23, 24) for revolute and
    continuous joints, ``(0; axis)`` for prismatic ones, and ``Ad(H) X`` for
    the columns ``X`` of planar and floating joints (``H`` the joint's home
    frame, see the module docstring). ``floating_base=True`` adds the free
    joint :data:`ROOT_JOINT` between the world and the root link (at the
    world origin: ``q = (0, 0, 0, 0, 0, 0, 1)`` is the URDF's own placement).
    ``mimic=True`` couples each ``<mimic>`` joint to its master (no coordinate
    of its own). More than :data:`MAX_JOINTS` joints is a
    :class:`~phasescrew.errors.URDFUnsafeError`. The steps are those of :class:`_ChainBuilder`.
    """
    builder = _ChainBuilder(model, floating_base=floating_base, mimic=mimic)
    builder.walk()
    builder.revolute_screws()
    builder.check_finite()
    return builder.chain(gravity=gravity, strict=strict)


class _ChainBuilder:
    """The steps of :func:`build_chain`, in order: check the model (:meth:`__init__`), walk the tree
    (:meth:`walk`: the bodies, their columns, frames and inertias; the links' frames; the reference points),
    the revolute joints' GA screws in one batch (:meth:`revolute_screws`), the overflow check
    (:meth:`check_finite`), then the coordinates, the singular joints and the :class:`Chain` (:meth:`chain`)."""

    def __init__(self, model: URDFModel, *, floating_base: bool, mimic: bool) -> None:
        if len(model.joints) > MAX_JOINTS:
            raise URDFUnsafeError(f"{len(model.joints)} joints, over the cap of {MAX_JOINTS} (MAX_JOINTS): refused",
                                  file=model.file, element="robot", name=model.name)
        if floating_base and ROOT_JOINT in model.joints:
            joint = model.joints[ROOT_JOINT]
            raise URDFStructureError(f"floating_base=True adds a free joint named {ROOT_JOINT!r}, and the URDF "
                                     "already has a joint of that name", file=model.file, line=joint.line,
                                     element="joint", name=ROOT_JOINT)
        self.model, self.floating_base = model, floating_base
        self.coupled = _coupled_mimics(model) if mimic else {}
        self.bodies: list[_Body] = []
        self.frames = _Frames()
        self.revolute: list[tuple[int, np.ndarray, np.ndarray]] = []   # (joint, axis, point): batched GA screws
        self.ref: dict[int, tuple] = {}   # body -> (o, F, block, revolute axis, p - o, [h, I_o] about o) below o
        self.diagnostics = list(model.diagnostics)

    def _new_joint(self, name: str, jtype: str, parent: int, child: str, Rf: np.ndarray, pf: np.ndarray, block,
                   lo, hi) -> int:
        self.bodies.append(_Body(name, jtype, parent, child, np.asarray(block, dtype=float).reshape(-1, 6),
                                 sc.transform_matrix(Rf, pf), list(lo), list(hi)))
        return len(self.bodies) - 1

    def _add_link(self, body: int, link, R: np.ndarray, p: np.ndarray) -> None:
        """A link's inertia (in the world, at its frame ``(R, p)``) added to the body that carries it."""
        if body < 0 or not link.has_inertial:
            return
        m, h, Io = _link_inertia_world(link, R, p)
        b = self.bodies[body]
        b.mass += m
        b.h = b.h + h
        b.I = b.I + Io

    def walk(self) -> None:
        """Iterative depth-first walk from the root: ``(link name, R, p, body index of the link, p - o, the
        subtree's reference point o, the parent link's frame, the joint above the link)`` per stack entry."""
        model = self.model
        children = model.children()
        root_body = -1
        if self.floating_base:
            root_body = self._new_joint(ROOT_JOINT, "floating", -1, model.root, np.eye(3), np.zeros(3),
                                        _free_columns(np.eye(3), np.zeros(3)), [math.nan] * 7, [math.nan] * 7)
        stack = [(model.root, np.eye(3), np.zeros(3), root_body, None, None, -1, "")]
        while stack:
            link_name, R, p, body, pr, o, parent_frame, above = stack.pop()
            here = self.frames.add(link_name, body, parent_frame, above, R, p, pr)
            link = model.links[link_name]
            self._add_link(body, link, R, p)
            if o is not None and link.has_inertial:
                _, h, Io = _link_inertia_world(link, R, pr)
                self.ref[body][5][0] += h
                self.ref[body][5][1] += Io
            pending = [self._child(joint, R, p, body, pr, o, here) for joint in children[link_name]]
            stack.extend(reversed(pending))

    def _child(self, joint: URDFJoint, R: np.ndarray, p: np.ndarray, body: int, pr, o, here: int) -> tuple:
        """One joint below a link: a new body when it moves (its columns, limits and reference point); the walk's
        entry of its child link."""
        Rj = R @ (rpy_matrix(joint.rpy) if joint.rotation is None else np.asarray(joint.rotation, dtype=float))
        pj = R @ np.asarray(joint.xyz) + p
        oj, prj = o, (None if o is None else R @ np.asarray(joint.xyz) + pr)
        if body < 0 and joint.type != "fixed" and (near := 2.0 * np.round(0.5 * pj)).any():
            oj, prj = near, pj - near        # a root joint over 1 m from the origin: its reference point
        child_body = body
        if joint.type != "fixed":
            F, block, axis = _columns(joint, Rj, pj)
            if axis is not None:             # GA screws of all revolute joints in one batch (revolute_screws)
                self.revolute.append((len(self.bodies), axis, pj))
            limited = joint.type in ("revolute", "prismatic") and joint.name not in self.coupled
            own = joint.name not in self.coupled          # a coupled mimic joint has no coordinate, so no limits
            k = JOINT_NQ_NV[joint.type][0] if own else 0
            lo = [joint.lower if limited and joint.lower is not None else math.nan] * k
            hi = [joint.upper if limited and joint.upper is not None else math.nan] * k
            child_body = self._new_joint(joint.name, joint.type, body, joint.child, F, pj, block, lo, hi)
            if oj is not None:
                assert prj is not None
                self.ref[child_body] = (oj, *_columns(joint, Rj, prj), prj, [np.zeros(3), np.zeros((3, 3))])
        return joint.child, Rj, pj, child_body, prj, oj, here, joint.name

    def revolute_screws(self) -> None:
        """Eqs. 20, 23, 24, batched over the revolute joints (the same numbers, joint by joint)."""
        if not self.revolute:
            return
        batch = sc.revolute_screw_ga(np.array([a for _, a, _ in self.revolute]),
                                     np.array([x for _, _, x in self.revolute]))
        for (j, _, _), screw in zip(self.revolute, batch):
            self.bodies[j].screws = screw.reshape(1, 6)

    def check_finite(self) -> None:
        """Finite numbers as written can still overflow (``xyz="1e300 0 0"``): a named error."""
        for b in self.bodies:
            if not (np.all(np.isfinite(b.screws)) and np.all(np.isfinite(b.h)) and np.all(np.isfinite(b.I))
                    and np.all(np.isfinite(b.frame))):
                joint = self.model.joints.get(b.name)
                raise URDFValueError("numbers too large: the world-frame screw or inertia of this joint's body "
                                     "overflows (not finite)", file=self.model.file,
                                     line=joint.line if joint else None, element="joint", name=b.name)

    def _coordinates(self) -> dict:
        """The mimic coupling and the coordinates of every joint: ``mimic_*``, ``nq``, ``nv``, ``joint_n*``,
        ``q_index``, ``v_index``."""
        names = [b.name for b in self.bodies]
        n, coupled = len(names), self.coupled
        index = {name: j for j, name in enumerate(names)}
        master = [index[coupled[name][0]] if name in coupled else -1 for name in names]
        joint_nq = [0 if master[j] >= 0 else JOINT_NQ_NV[self.bodies[j].type][0] for j in range(n)]
        joint_nv = [0 if master[j] >= 0 else JOINT_NQ_NV[self.bodies[j].type][1] for j in range(n)]
        q_index = list(np.cumsum([0] + joint_nq[:-1])) if n else []
        v_index = list(np.cumsum([0] + joint_nv[:-1])) if n else []
        return {"mimic_master": tuple(master),
                "mimic_multiplier": tuple(float(coupled[k][1]) if k in coupled else 1.0 for k in names),
                "mimic_offset": tuple(float(coupled[k][2]) if k in coupled else 0.0 for k in names),
                "nq": int(sum(joint_nq)), "nv": int(sum(joint_nv)), "joint_nq": tuple(joint_nq),
                "joint_nv": tuple(joint_nv), "q_index": tuple(int(i) for i in q_index),
                "v_index": tuple(int(i) for i in v_index)}

    def _singular(self, master, m: np.ndarray, I: np.ndarray, strict: bool) -> list[str]:
        """The joints that make M singular (a massless subtree; a lone joint below a massless free body), each
        a warning (an error with ``strict``)."""
        names = [b.name for b in self.bodies]
        types, parents = [b.type for b in self.bodies], [b.parent for b in self.bodies]
        singular = [names[j] for j in _singular_joints(types, parents, master, m, I)]
        redundant = [names[j] for j in _redundant_joints(types, parents, master, m) if names[j] not in singular]
        for joints, why in ((singular, "move a massless subtree"),
                            (redundant, "hang alone from a massless floating joint's body, which can make any "
                                        "motion they make")):
            if not joints:
                continue
            first_joint = self.model.joints.get(joints[0])
            line = first_joint.line if first_joint else None
            reason = (f"joint(s) {', '.join(joints)} {why}: the mass matrix is singular "
                      "(momentum does not determine velocity)")
            err = URDFError(reason, file=self.model.file, line=line, element="joint", name=joints[0])
            if strict:
                raise URDFValueError(reason + " (strict mode)", file=err.file, line=err.line, element="joint",
                                     name=joints[0])
            self.diagnostics.append(str(err))
            warnings.warn(str(err), URDFWarning, stacklevel=5)
        return singular + redundant

    def chain(self, *, gravity, strict: bool) -> Chain:
        """The :class:`Chain` of the walk."""
        model, bodies = self.model, self.bodies
        n = len(bodies)
        coordinates = self._coordinates()
        m_arr = np.array([b.mass for b in bodies], dtype=float).reshape(n)
        h_arr = np.array([b.h for b in bodies], dtype=float).reshape(n, 3)
        I_arr = np.array([b.I for b in bodies], dtype=float).reshape(n, 3, 3)
        singular = self._singular(coordinates["mimic_master"], m_arr, I_arr, strict)
        g = np.asarray(gravity, dtype=float).reshape(3)
        if not np.all(np.isfinite(g)):
            raise InvalidInputError(f"gravity must be 3 finite numbers, got {gravity!r}")
        screws, frames = [b.screws for b in bodies], [b.frame for b in bodies]
        return Chain(
            name=model.name, dof=coordinates["nv"], joint_names=tuple(b.name for b in bodies),
            joint_types=tuple(b.type for b in bodies), parents=tuple(b.parent for b in bodies),
            home_screws=readonly(np.concatenate(screws).reshape(-1, 6) if n else np.zeros((0, 6))),
            masses=readonly(m_arr), first_moments=readonly(h_arr), rotational_inertias=readonly(I_arr),
            gravity=readonly(g), lower=readonly(np.array([x for b in bodies for x in b.lower], dtype=float)),
            upper=readonly(np.array([x for b in bodies for x in b.upper], dtype=float)),
            link_names=tuple(b.link for b in bodies),
            source=model.source, urdf_sha256=model.sha256, urdf_text=model.text,
            diagnostics=tuple(self.diagnostics), singular_joints=tuple(singular),
            joint_frames=readonly(np.array(frames).reshape(n, 4, 4)), floating_base=bool(self.floating_base),
            **coordinates, **_reference_fields(self.ref, screws, frames, [b.h for b in bodies],
                                               [b.I for b in bodies]),
            **self.frames.fields(bool(self.ref)),
        )


class _Frames:
    """The frames of the walk: every URDF link, in the order the walk meets them (the root first).

    Each link's frame is its URDF frame (a joint's child link's frame is the joint's frame), carried by the
    body of the moving joint above it (``-1``: fixed to the world) at its home pose; below a reference point
    ``o`` (a root far from the origin, see :mod:`.record`) the pose about ``o`` too, composed without the
    root's large translation.
    """

    def __init__(self) -> None:
        self.names: list[str] = []
        self.bodies: list[int] = []
        self.parents: list[int] = []
        self.joints: list[str] = []
        self.home: list[np.ndarray] = []
        self.home_ref: list[np.ndarray] = []

    def add(self, name: str, body: int, parent: int, joint: str, R: np.ndarray, p: np.ndarray, pr) -> int:
        self.names.append(name)
        self.bodies.append(int(body))
        self.parents.append(int(parent))
        self.joints.append(joint)
        self.home.append(sc.transform_matrix(R, p))
        self.home_ref.append(sc.transform_matrix(R, p if pr is None else pr))
        return len(self.names) - 1

    def fields(self, with_ref: bool) -> dict:
        nf = len(self.names)
        out = {"frame_names": tuple(self.names), "frame_bodies": tuple(self.bodies),
               "frame_parents": tuple(self.parents), "frame_joints": tuple(self.joints),
               "frame_placements": readonly(np.array(self.home).reshape(nf, 4, 4))}
        if with_ref:
            out["frame_placements_ref"] = readonly(np.array(self.home_ref).reshape(nf, 4, 4))
        return out


def _columns(joint, Rj: np.ndarray, pj: np.ndarray):
    """``(frame rotation, column screws, revolute axis or None)`` of a moving joint at ``(Rj, pj)``.

    A revolute joint's screw is left zero here: its GA screw (eqs. 20, 23, 24) is batched by the caller.
    """
    if joint.type == "planar":
        F = Rj @ plane_frame(joint.axis)
        return F, [sc.prismatic_screw(F[:, 0]), sc.prismatic_screw(F[:, 1]), sc.revolute_screw_ga(F[:, 2], pj)], None
    if joint.type == "floating":
        return Rj, _free_columns(Rj, pj), None
    if joint.type == "spherical":                # not a URDF type: the MJCF reader's ball joint
        return Rj, _free_columns(Rj, pj)[:3], None
    axis = Rj @ np.asarray(joint.axis)
    if joint.type == "prismatic":
        return Rj, sc.prismatic_screw(axis), None
    return Rj, np.zeros(6), axis


def _reference_fields(ref: dict, screws, frames, first, rot) -> dict:
    """The Chain's :attr:`~Chain.reference_points` and ``*_ref`` fields from the walk's ``ref`` (none if empty).

    Joints under no reference point keep their world values (the same arrays).
    """
    if not ref:
        return {}
    n = len(screws)
    points, S, F, h, I = np.zeros((n, 3)), list(screws), list(frames), list(first), list(rot)
    revolute = [(j, r[3], r[4]) for j, r in ref.items() if r[3] is not None]
    for j, (o, R, block, _, pr, (hj, Ij)) in ref.items():
        points[j], S[j], F[j], h[j], I[j] = o, np.reshape(block, (-1, 6)), sc.transform_matrix(R, pr), hj, Ij
    if revolute:
        batch = sc.revolute_screw_ga(np.array([a for _, a, _ in revolute]), np.array([x for _, _, x in revolute]))
        for (j, _, _), screw in zip(revolute, batch):
            S[j] = screw.reshape(1, 6)
    return {"reference_points": points, "home_screws_ref": np.concatenate(S).reshape(-1, 6),
            "joint_frames_ref": np.array(F).reshape(n, 4, 4), "first_moments_ref": np.array(h).reshape(n, 3),
            "rotational_inertias_ref": np.array(I).reshape(n, 3, 3)}


def _free_columns(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """World screws of a floating joint's six columns (the unit twists of its frame ``(R, p)``), ``(6, 6)``; the
    first three are a spherical joint's."""
    return np.array([sc.revolute_screw_ga(R[:, a], p) for a in range(3)] + [sc.prismatic_screw(R[:, a])
                                                                              for a in range(3)])


def _singular_joints(types, parents, master, m, I) -> list[int]:
    """Indices of the joints that move a massless subtree: M is then singular.

    Subtree totals by one reverse pass over ``parents`` (linear). A joint
    with translation (prismatic, planar, floating) needs mass below it, a
    revolute one mass or rotational inertia; a master counts its mimics'
    subtrees too; mimic joints themselves have no coordinate.
    """
    n = len(types)
    sub_m = np.array(m, dtype=float)
    sub_I = np.abs(np.asarray(I, dtype=float)).reshape(n, 9).sum(axis=1)
    for j in range(n - 1, -1, -1):
        if parents[j] >= 0:
            sub_m[parents[j]] += sub_m[j]
            sub_I[parents[j]] += sub_I[j]
    moved_m, moved_I = sub_m.copy(), sub_I.copy()
    for j in range(n):
        if master[j] >= 0:
            moved_m[master[j]] += sub_m[j]
            moved_I[master[j]] += sub_I[j]
    out = []
    for j in range(n):
        if master[j] >= 0:
            continue
        if types[j] in ("planar", "floating"):
            bad = moved_m[j] == 0.0 or moved_I[j] == 0.0
        else:
            bad = moved_m[j] == 0.0 and (types[j] == "prismatic" or moved_I[j] == 0.0)
        if bad:
            out.append(j)
    return out


def _redundant_joints(types, parents, master, m) -> list[int]:
    """Indices of joints whose motion a floating parent can make as well: M is singular.

    A floating joint whose own body is massless and carries exactly one
    moving child joint (the free base of a robot whose root link is a
    massless ``world`` or ``base`` link, say) can move that child's subtree
    in every way the child can: the child's column is redundant.
    """
    below: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        if p >= 0 and master[j] < 0:
            below.setdefault(p, []).append(j)
    return [below[j][0] for j, t in enumerate(types)
            if t == "floating" and m[j] == 0.0 and len(below.get(j, ())) == 1]
