"""The immutable robot model :class:`Chain` and the loaders.

A ``Chain`` is built once from a URDF and never changes; states ``(q, v, ...)``
are separate arrays passed to free functions (Pinocchio's Model/Data split).
Every moving joint ``j`` carries one *body*: its child link plus every link
hanging below it through fixed joints, their inertias added (Pinocchio merges
fixed joints the same way). Links fixed to the base are not part of any body
and play no role in the dynamics of a fixed-base robot; with
``floating_base=True`` they form the body of the free joint ``root_joint``.

Conventions (the paper's): screws ``(w; v)`` angular first, at the world
origin; spatial inertias in the world frame with angular-first blocks
(eq. 32)::

    N = [[I_o, [h]], [-[h], m 1]]        h = m c (first moment)

where ``I_o`` is the rotational inertia about the world origin.

Reference points: a root joint (parent ``-1``) more than 1 m from the world
origin at home makes its subtree's *reference point* ``o_r``, its home
position rounded to a multiple of 2 m (exact; a robot within a metre of the
origin keeps the origin). For such chains the loader also stores the home
screws, frames and inertias about ``o_r`` (``Chain.*_ref``), composed from the
URDF origins below the root without ever adding the root's large
translation: a world-origin inertia ``~ m R^2`` keeps only ``eps R^2`` of
absolute precision, the data about ``o_r`` keep every digit, and the engine
computes from them (:mod:`phasescrew.engine._model`).

Coordinates (``q`` of size ``nq``, velocities ``v`` and forces of size ``nv == dof``)
    ==================== ========================================= =====================================
    joint                q (``joint_nq``)                          v (``joint_nv``)
    ==================== ========================================= =====================================
    revolute, continuous the angle (1)                             its rate (1)
    prismatic            the length (1)                            its rate (1)
    planar               ``(x, y, theta)`` in the plane frame (3)  ``(vx, vy, omega)``: the child frame's
                                                                   planar velocity **in the child frame**
                                                                   (Pinocchio's convention), i.e.
                                                                   ``(xdot, ydot)`` rotated by ``-theta``,
                                                                   and ``thetadot`` (3)
    floating (and the    ``(x, y, z, qx, qy, qz, qw)``: the child   ``(omega; v)``: the child frame's twist
    free base)           frame's position in the joint frame and    relative to the parent, **in the child
                         its orientation, a quaternion that is      frame**, angular first (6)
                         normalised on input (7)
    mimic (mimic=True)   none: ``q = multiplier q_master + offset`` none: ``v = multiplier v_master``
    ==================== ========================================= =====================================

The joint frame is the parent link's frame moved by the joint's ``<origin>``;
a planar joint's *plane frame* is the joint frame turned by the smallest
rotation that takes ``e_z`` to its ``<axis>`` (the identity for ``0 0 1``,
a half turn about ``x`` for ``0 0 -1``), and it moves in that frame's xy plane
(Pinocchio ignores the axis: a planar axis other than z warns). Generalized
forces are dual to ``v``: for a floating joint the wrench on the child in the
child frame ``(angular; linear)``, for a planar one ``(fx, fy, torque)`` in
the child frame. Each joint's *motion columns* (the unit velocities of its
coordinates) are constant in the child frame: ``(alpha e_z; beta e_z)`` along
the 1-DoF axis, ``(0; e_x), (0; e_y), (e_z; 0)`` for planar, the six unit
twists for floating; their world screws at home are :attr:`Chain.home_screws`.

Without planar, floating or coupled mimic joints, ``nq == nv == dof`` and
every axis of size ``dof`` follows ``joint_names``, as before those joints existed.
Nothing in the loader or the Chain is of size ``dof x dof``: ancestor queries
walk the ``parents`` array (:meth:`Chain.is_ancestor`, :meth:`Chain.subtree`),
so loading is linear in the number of joints (capped at :data:`MAX_JOINTS`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass, field

import numpy as np

from ..algebra import screw as sc
from ..errors import InvalidInputError, URDFError, URDFStructureError, URDFUnsafeError, URDFValueError, URDFWarning
from .checks import checked
from .mimic import MIMIC_JOINT_TYPES
from .urdf import URDFJoint, URDFModel, parse_urdf

__all__ = ["Chain", "build_chain", "load_urdf", "rpy_matrix", "spatial_inertia", "DEFAULT_GRAVITY", "MAX_JOINTS",
           "ROOT_JOINT", "JOINT_NQ_NV", "plane_frame"]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: The loader refuses URDFs with more joints than this (a URDFError naming the cap): far above any real
#: robot (humanoids have about a hundred), it bounds the loader's memory (linear, about 1 KB per joint).
MAX_JOINTS = 100_000
#: The name of the free joint that ``floating_base=True`` puts between the world and the root link
#: (Pinocchio's name for its ``JointModelFreeFlyer`` root).
ROOT_JOINT = "root_joint"
#: ``(nq, nv)`` of each moving joint type.
JOINT_NQ_NV = {"revolute": (1, 1), "continuous": (1, 1), "prismatic": (1, 1), "planar": (3, 3), "floating": (7, 6)}


def rpy_matrix(rpy) -> np.ndarray:
    """URDF roll-pitch-yaw, fixed axes X-Y-Z: ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, p, y = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def plane_frame(axis) -> np.ndarray:
    """The rotation taking ``e_z`` to the unit ``axis`` by the smallest angle (a half turn about x for ``-e_z``)."""
    n = np.asarray(axis, dtype=float)
    c = float(n[2])
    if c > 1.0 - 1e-15:
        return np.eye(3)
    if c < -1.0 + 1e-15:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross([0.0, 0.0, 1.0], n)               # sin(angle) times the unit rotation axis
    K = sc.hat(k)
    return np.eye(3) + K + K @ K / (1.0 + c)


def _readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Chain:
    """A robot: a kinematic tree of joints (a serial chain is the special case).

    Arrays are read-only. Per joint (``len(joint_names)`` = :attr:`n_joints`,
    in topological order, ``parents[j] < j``, ``-1`` for the fixed world):
    names, types, parents, link names, the body's mass, first moment and
    rotational inertia, ``joint_frames``, ``joint_nq``/``joint_nv`` and
    ``q_index``/``v_index`` (the start of the joint's slice of ``q`` and
    ``v``), and the mimic coupling. ``lower``/``upper`` follow ``q``
    (``nq``); ``home_screws`` follow the motion columns (:attr:`n_columns`:
    ``nv``, plus one per coupled mimic joint). See the module docstring for the
    coordinates and the reference points (``reference_points`` and the
    ``*_ref`` fields, None when every root is within 1 m of the origin);
    ``dof == nv``.
    """

    name: str
    dof: int
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]            # "revolute", "continuous", "prismatic", "planar" or "floating"
    parents: tuple[int, ...]
    home_screws: np.ndarray                 # (n_columns, 6): world screws of the motion columns at home, (w; v)
    masses: np.ndarray                      # (n_joints,): m_j of body j
    first_moments: np.ndarray               # (n_joints, 3): h_j = m_j c_j(0), world frame
    rotational_inertias: np.ndarray         # (n_joints, 3, 3): I_o of body j about the world origin at home
    gravity: np.ndarray                     # (3,), world frame
    lower: np.ndarray                       # (nq,) joint limits, nan where none
    upper: np.ndarray
    link_names: tuple[str, ...] = ()        # the child link of each joint
    source: str = "<string>"
    urdf_sha256: str = ""
    urdf_text: str = field(default="", repr=False)
    diagnostics: tuple[str, ...] = ()
    singular_joints: tuple[str, ...] = ()   # moving joints whose whole subtree is massless
    nq: int = -1                            # size of q (-1: dof, the default for 1-DoF joints)
    nv: int = -1                            # size of v, a, tau, p (== dof)
    joint_nq: tuple[int, ...] = ()          # per joint: 1, 3 (planar), 7 (floating), 0 (coupled mimic)
    joint_nv: tuple[int, ...] = ()          # per joint: 1, 3, 6, 0
    q_index: tuple[int, ...] = ()           # per joint: start of its slice q[q_index : q_index + joint_nq]
    v_index: tuple[int, ...] = ()           # per joint: start of its slice of v (and of a, tau, p)
    joint_frames: np.ndarray = field(default=None, repr=False)  # (n_joints, 4, 4): joint (plane) frame at home
    mimic_master: tuple[int, ...] = ()      # per joint: the independent joint it follows, -1 if none
    mimic_multiplier: tuple[float, ...] = ()  # q_j = multiplier q_master + offset (composed along mimic chains)
    mimic_offset: tuple[float, ...] = ()
    floating_base: bool = False             # joint 0 is the free joint ROOT_JOINT added by the loader
    # The home data about each root subtree's reference point (None: every root within 1 m of the world origin;
    # module docstring); the world fields above are these moved to the origin. Joints under none: world values.
    reference_points: np.ndarray = field(default=None, repr=False)       # (n_joints, 3): o_r of j's root subtree
    home_screws_ref: np.ndarray = field(default=None, repr=False)        # (n_columns, 6) about o_r
    joint_frames_ref: np.ndarray = field(default=None, repr=False)       # (n_joints, 4, 4), positions - o_r
    first_moments_ref: np.ndarray = field(default=None, repr=False)      # (n_joints, 3) about o_r
    rotational_inertias_ref: np.ndarray = field(default=None, repr=False)  # (n_joints, 3, 3) about o_r

    def __post_init__(self) -> None:
        # Every array is the Chain's own read-only copy, however the Chain was made (the constructor,
        # dataclasses.replace): the engine caches per-chain constants computed from them.
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray):
                copy = np.array(value, dtype=bool if value.dtype == bool else float)
                copy.setflags(write=False)
                object.__setattr__(self, f.name, copy)
        n = len(self.joint_names)
        defaults = {"nq": self.dof if self.nq < 0 else self.nq, "nv": self.dof if self.nv < 0 else self.nv,
                    "joint_nq": self.joint_nq or (1,) * n, "joint_nv": self.joint_nv or (1,) * n,
                    "q_index": self.q_index or tuple(range(n)), "v_index": self.v_index or tuple(range(n)),
                    "mimic_master": self.mimic_master or (-1,) * n,
                    "mimic_multiplier": self.mimic_multiplier or (1.0,) * n,
                    "mimic_offset": self.mimic_offset or (0.0,) * n}
        for key, value in defaults.items():
            object.__setattr__(self, key, value)
        if self.nv != self.dof:
            raise InvalidInputError(f"Chain {self.name!r}: nv ({self.nv}) must equal dof ({self.dof})")

    def __repr__(self) -> str:
        extra = f", nq={self.nq}" if self.nq != self.dof else ""
        return f"Chain(name={self.name!r}, dof={self.dof}{extra}, source={self.source!r})"

    @property
    def n_joints(self) -> int:
        """The number of moving joints (bodies), the length of every per-joint field."""
        return len(self.joint_names)

    @property
    def home_inertias(self) -> np.ndarray:
        """``(n_joints, 6, 6)``: N_j(0) of eq. 32, world frame, angular-first blocks."""
        return spatial_inertia(self.masses, self.first_moments, self.rotational_inertias)

    @property
    def is_serial(self) -> bool:
        """True when every joint's parent is the joint before it."""
        return all(p == j - 1 for j, p in enumerate(self.parents))

    @property
    def has_multi_dof_joints(self) -> bool:
        """True when a planar or floating joint (or the free base) is present (then joints are not coordinates)."""
        return any(t in ("planar", "floating") for t in self.joint_types)

    @property
    def has_mimic(self) -> bool:
        """True when some joint is coupled to a master (``mimic=True``): it has no coordinate of its own."""
        return any(m >= 0 for m in self.mimic_master)

    @property
    def is_one_dof(self) -> bool:
        """Whether every joint is one coordinate (no planar, floating, coupled mimic joint), ``nq == nv == n_joints``."""
        return not self.has_multi_dof_joints and not self.has_mimic

    @functools.cached_property
    def column_index(self) -> tuple[int, ...]:
        """Per joint, the start of its rows in :attr:`home_screws` (its ``joint_nv`` columns, one for a mimic joint)."""
        out, c = [], 0
        for j in range(self.n_joints):
            out.append(c)
            c += self.joint_nv[j] if self.mimic_master[j] < 0 else 1
        return tuple(out)

    @property
    def n_columns(self) -> int:
        """The number of motion columns, ``nv`` plus one per coupled mimic joint."""
        return int(self.home_screws.shape[0])

    @functools.cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        out: list[list[int]] = [[] for _ in range(self.n_joints)]
        for j, p in enumerate(self.parents):
            if p >= 0:
                out[p].append(j)
        return tuple(tuple(c) for c in out)

    def ancestors(self, j: int) -> tuple[int, ...]:
        """The joints from ``j`` itself up to its root, walking ``parents`` (O(depth))."""
        out = []
        while j >= 0:
            out.append(j)
            j = self.parents[j]
        return tuple(out)

    def is_ancestor(self, i: int, k: int) -> bool:
        """True when joint ``i`` is ``k`` or one of its ancestors (``k`` is in the subtree of ``i``)."""
        while k > i:
            k = self.parents[k]
        return k == i

    def subtree(self, i: int) -> tuple[int, ...]:
        """Joint ``i`` and its descendants, ascending (one pass over ``parents``, O(n))."""
        inside = {i}
        for k in range(i + 1, self.n_joints):
            if self.parents[k] in inside:
                inside.add(k)
        return tuple(sorted(inside))

    @property
    def ancestor_mask(self) -> np.ndarray:
        """``(n_joints, n_joints)`` bool, ``[i, k]`` = joint ``i`` is ``k`` or an ancestor of ``k``.

        Built on request from ``parents`` (O(n^2) memory: for the paper's
        small robots); the loader and the engine never build it.
        """
        n = self.n_joints
        anc = np.zeros((n, n), dtype=bool)
        for k in range(n):
            for i in self.ancestors(k):
                anc[i, k] = True
        return anc

    def index(self, joint_name: str) -> int:
        """Position of ``joint_name`` in ``joint_names`` (and every per-joint field)."""
        try:
            return self.joint_names.index(joint_name)
        except ValueError:
            raise KeyError(f"robot {self.name!r} has no moving joint {joint_name!r}") from None


def spatial_inertia(m, h, Io) -> np.ndarray:
    """``N = [[I_o, [h]], [-[h], m 1]]`` from mass ``(...)``, first moment ``(..., 3)``, ``I_o`` ``(..., 3, 3)``."""
    m = np.asarray(m, dtype=float)
    h = np.asarray(h, dtype=float)
    Io = np.asarray(Io, dtype=float)
    out = np.zeros(m.shape + (6, 6))
    H = sc.hat(h)
    out[..., :3, :3] = Io
    out[..., :3, 3:] = H
    out[..., 3:, :3] = -H
    out[..., 3:, 3:] = m[..., None, None] * np.eye(3)
    return out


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
            at = joints[at.mimic]
        out[joint.name] = (at.name, a, b)
    return out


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
    :class:`~phasescrew.errors.URDFUnsafeError`.
    """
    if len(model.joints) > MAX_JOINTS:
        raise URDFUnsafeError(f"{len(model.joints)} joints, over the cap of {MAX_JOINTS} (MAX_JOINTS): refused",
                              file=model.file, element="robot", name=model.name)
    if floating_base and ROOT_JOINT in model.joints:
        joint = model.joints[ROOT_JOINT]
        raise URDFStructureError(f"floating_base=True adds a free joint named {ROOT_JOINT!r}, and the URDF already "
                                 "has a joint of that name", file=model.file, line=joint.line, element="joint",
                                 name=ROOT_JOINT)
    coupled = _coupled_mimics(model) if mimic else {}
    children = model.children()
    names: list[str] = []
    types: list[str] = []
    parents: list[int] = []
    screws: list[np.ndarray] = []            # one (k, 6) block of column screws per joint
    frames: list[np.ndarray] = []
    link_names: list[str] = []
    lower: list[float] = []
    upper: list[float] = []
    mass: list[float] = []
    first: list[np.ndarray] = []
    rot: list[np.ndarray] = []
    diagnostics = list(model.diagnostics)

    def add(body: int, link) -> None:
        if body < 0 or not link.has_inertial:
            return
        m, h, Io = _link_inertia_world(link, R, p)
        mass[body] += m
        first[body] = first[body] + h
        rot[body] = rot[body] + Io

    def new_joint(name: str, jtype: str, parent: int, child: str, Rf: np.ndarray, pf: np.ndarray, block, lo, hi) -> int:
        names.append(name)
        types.append(jtype)
        parents.append(parent)
        link_names.append(child)
        screws.append(np.asarray(block, dtype=float).reshape(-1, 6))
        frames.append(sc.transform_matrix(Rf, pf))
        lower.extend(lo)
        upper.extend(hi)
        mass.append(0.0)
        first.append(np.zeros(3))
        rot.append(np.zeros((3, 3)))
        return len(names) - 1

    revolute: list[tuple[int, np.ndarray, np.ndarray]] = []
    root_body = -1
    if floating_base:
        root_body = new_joint(ROOT_JOINT, "floating", -1, model.root, np.eye(3), np.zeros(3), _free_columns(np.eye(3),
                              np.zeros(3)), [math.nan] * 7, [math.nan] * 7)
    # Iterative depth-first walk: (link name, R, p, body index of the link, p - o, the subtree's reference point o).
    ref: dict[int, tuple] = {}      # body -> (o, F, block, revolute axis, p - o, [h, I_o] about o) below a point o
    stack = [(model.root, np.eye(3), np.zeros(3), root_body, None, None)]
    while stack:
        link_name, R, p, body, pr, o = stack.pop()
        add(body, model.links[link_name])
        if o is not None and model.links[link_name].has_inertial:
            _, h, Io = _link_inertia_world(model.links[link_name], R, pr)
            ref[body][5][0] += h
            ref[body][5][1] += Io
        pending = []
        for joint in children[link_name]:
            Rj = R @ rpy_matrix(joint.rpy)
            pj = R @ np.asarray(joint.xyz) + p
            oj, prj = o, (None if o is None else R @ np.asarray(joint.xyz) + pr)
            if body < 0 and joint.type != "fixed" and (near := 2.0 * np.round(0.5 * pj)).any():
                oj, prj = near, pj - near        # a root joint over 1 m from the origin: its reference point
            child_body = body
            if joint.type != "fixed":
                F, block, axis = _columns(joint, Rj, pj)
                if axis is not None:             # GA screws of all revolute joints in one batch, below
                    revolute.append((len(names), axis, pj))
                limited = joint.type in ("revolute", "prismatic") and joint.name not in coupled
                own = joint.name not in coupled          # a coupled mimic joint has no coordinate, so no limits
                k = JOINT_NQ_NV[joint.type][0] if own else 0
                lo = [joint.lower if limited and joint.lower is not None else math.nan] * k
                hi = [joint.upper if limited and joint.upper is not None else math.nan] * k
                child_body = new_joint(joint.name, joint.type, body, joint.child, F, pj, block, lo, hi)
                if oj is not None:
                    ref[child_body] = (oj, *_columns(joint, Rj, prj), prj, [np.zeros(3), np.zeros((3, 3))])
            pending.append((joint.child, Rj, pj, child_body, prj, oj))
        stack.extend(reversed(pending))

    n = len(names)
    if revolute:                         # eqs. 20, 23, 24, batched over the joints (the same numbers, joint by joint)
        batch = sc.revolute_screw_ga(np.array([a for _, a, _ in revolute]), np.array([x for _, _, x in revolute]))
        for (j, _, _), screw in zip(revolute, batch):
            screws[j] = screw.reshape(1, 6)
    index = {name: j for j, name in enumerate(names)}
    master = [index[coupled[name][0]] if name in coupled else -1 for name in names]
    multiplier = [coupled[name][1] if name in coupled else 1.0 for name in names]
    offset = [coupled[name][2] if name in coupled else 0.0 for name in names]
    joint_nq = [0 if master[j] >= 0 else JOINT_NQ_NV[types[j]][0] for j in range(n)]
    joint_nv = [0 if master[j] >= 0 else JOINT_NQ_NV[types[j]][1] for j in range(n)]
    q_index = list(np.cumsum([0] + joint_nq[:-1])) if n else []
    v_index = list(np.cumsum([0] + joint_nv[:-1])) if n else []
    for j in range(n):                 # finite numbers as written can still overflow (xyz="1e300 0 0")
        if not (np.all(np.isfinite(screws[j])) and np.all(np.isfinite(first[j])) and np.all(np.isfinite(rot[j]))
                and np.all(np.isfinite(frames[j]))):
            joint = model.joints.get(names[j])
            raise URDFValueError("numbers too large: the world-frame screw or inertia of this joint's body "
                            "overflows (not finite)", file=model.file, line=joint.line if joint else None,
                            element="joint", name=names[j])
    m_arr = np.array(mass, dtype=float).reshape(n)
    h_arr = np.array(first, dtype=float).reshape(n, 3)
    I_arr = np.array(rot, dtype=float).reshape(n, 3, 3)
    singular = [names[j] for j in _singular_joints(types, parents, master, m_arr, I_arr)]
    redundant = [names[j] for j in _redundant_joints(types, parents, master, m_arr) if names[j] not in singular]
    for joints, why in ((singular, "move a massless subtree"),
                        (redundant, "hang alone from a massless floating joint's body, which can make any motion "
                                    "they make")):
        if not joints:
            continue
        first_joint = model.joints.get(joints[0])
        line = first_joint.line if first_joint else None
        reason = (f"joint(s) {', '.join(joints)} {why}: the mass matrix is singular "
                  "(momentum does not determine velocity)")
        err = URDFError(reason, file=model.file, line=line, element="joint", name=joints[0])
        if strict:
            raise URDFValueError(reason + " (strict mode)", file=err.file, line=err.line, element="joint",
                                 name=joints[0])
        diagnostics.append(str(err))
        warnings.warn(str(err), URDFWarning, stacklevel=3)
    singular += redundant
    g = np.asarray(gravity, dtype=float).reshape(3)
    if not np.all(np.isfinite(g)):
        raise InvalidInputError(f"gravity must be 3 finite numbers, got {gravity!r}")
    nv = int(sum(joint_nv))
    return Chain(
        name=model.name, dof=nv, joint_names=tuple(names), joint_types=tuple(types),
        parents=tuple(parents), home_screws=_readonly(np.concatenate(screws).reshape(-1, 6) if n else
                                                      np.zeros((0, 6))),
        masses=_readonly(m_arr), first_moments=_readonly(h_arr), rotational_inertias=_readonly(I_arr),
        gravity=_readonly(g), lower=_readonly(np.array(lower, dtype=float)),
        upper=_readonly(np.array(upper, dtype=float)), link_names=tuple(link_names),
        source=model.source, urdf_sha256=model.sha256, urdf_text=model.text,
        diagnostics=tuple(diagnostics), singular_joints=tuple(singular),
        nq=int(sum(joint_nq)), nv=nv, joint_nq=tuple(joint_nq), joint_nv=tuple(joint_nv),
        q_index=tuple(int(i) for i in q_index), v_index=tuple(int(i) for i in v_index),
        joint_frames=_readonly(np.array(frames).reshape(n, 4, 4)), mimic_master=tuple(master),
        mimic_multiplier=tuple(float(a) for a in multiplier), mimic_offset=tuple(float(b) for b in offset),
        floating_base=bool(floating_base), **_reference_fields(ref, screws, frames, first, rot),
    )


def _columns(joint, Rj: np.ndarray, pj: np.ndarray):
    """``(frame rotation, column screws, revolute axis or None)`` of a moving joint at ``(Rj, pj)``.

    A revolute joint's screw is left zero here: its GA screw (eqs. 20, 23, 24) is batched by the caller.
    """
    if joint.type == "planar":
        F = Rj @ plane_frame(joint.axis)
        return F, [sc.prismatic_screw(F[:, 0]), sc.prismatic_screw(F[:, 1]), sc.revolute_screw_ga(F[:, 2], pj)], None
    if joint.type == "floating":
        return Rj, _free_columns(Rj, pj), None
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
    """World screws of a floating joint's six columns (the unit twists of its frame ``(R, p)``), ``(6, 6)``."""
    return np.array([sc.revolute_screw_ga(R[:, a], p) for a in range(3)] + [sc.prismatic_screw(R[:, a])
                                                                              for a in range(3)])


def _singular_joints(types, parents, master, m, I) -> list[str]:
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


def load_urdf(source, *, floating_base: bool = False, mimic: bool = False, strict: bool = False,
              gravity=DEFAULT_GRAVITY, source_name: str | None = None) -> Chain:
    """Load a URDF (a path or the URDF text) as a :class:`Chain`.

    Raises :class:`~phasescrew.errors.URDFError` for a file that cannot become a
    chain; issues :class:`~phasescrew.URDFWarning` (kept in
    ``Chain.diagnostics``) for doubtful physics, errors with ``strict=True``.
    ``floating_base=True`` puts the free joint ``root_joint`` between the
    world and the root link (Pinocchio's ``JointModelFreeFlyer`` root);
    ``mimic=True`` couples each ``<mimic>`` joint to its master as
    Pinocchio's ``mimic=True`` does (default: independent joints, with a
    warning, as Pinocchio's default). ``source_name`` names a file in
    messages and in ``Chain.source`` instead of its path (the registry's
    portable names, e.g.
    ``example-robot-data:robots/ur_description/urdf/ur5_robot.urdf``).
    """
    model = parse_urdf(source, strict=strict, source_name=source_name, mimic=mimic)
    return build_chain(model, gravity=gravity, strict=strict, floating_base=floating_base, mimic=mimic)
