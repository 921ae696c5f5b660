"""The record: the immutable robot model :class:`Chain`, its coordinates and conventions.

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
computes from them (:mod:`phasescrew.engine._model`). :func:`~phasescrew.model.load_urdf`
(:mod:`.chain`) loads a URDF; :func:`~.build.build_chain` builds the record from the parsed URDF.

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
    spherical            ``(qx, qy, qz, qw)``: the child frame's    ``omega``: the child frame's angular
                         orientation in the joint frame, about      velocity relative to the parent, **in
                         the joint's origin, normalised on input    the child frame** (3; Pinocchio's
                         (4; Pinocchio's ``JointModelSpherical``)   ``JointModelSpherical``)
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
twists for floating, ``(e_x; 0), (e_y; 0), (e_z; 0)`` for spherical; their world screws at home are :attr:`Chain.home_screws`.

Armature
    A rotor inertia ``a_j`` on joint ``j`` adds ``a_j`` to the diagonal of M on each of the joint's
    coordinates (MJCF's joint ``armature``, which "applies to all degrees of freedom created by this joint";
    Pinocchio's ``model.armature``): ``M_a = M + diag(a)``, so ``tau = M_a a + C v + g``, ``p = M_a v``,
    ``E_k = 1/2 v^T M_a v``, and every quantity that solves with M solves with ``M_a``; C, g, the Jacobian
    and the bodies' momenta (the total momentum) are unchanged (the rotor is not a body). ``Chain.armature``
    is what the engine and the reference add: zero unless :func:`~phasescrew.model.with_armature` (the
    ``--armature model`` setting) sets it to ``Chain.model_armature``, what the file declares (URDF: none).

Quaternions are ``(x, y, z, w)`` (Pinocchio's order, :data:`QUATERNION_OFFSET` says where in a
joint's slice of ``q``); MJCF's ``(w, x, y, z)`` is converted by the MJCF reader and the MuJoCo peer only.

Without planar, floating, spherical or coupled mimic joints, ``nq == nv == dof`` and
every axis of size ``dof`` follows ``joint_names``, as before those joints existed.
Nothing in the loader or the Chain is of size ``dof x dof``: ancestor queries
walk the ``parents`` array (:meth:`Chain.is_ancestor`, :meth:`Chain.subtree`),
so loading is linear in the number of joints (capped at :data:`MAX_JOINTS`).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InvalidInputError
from .frames import spatial_inertia

__all__ = ["Chain", "with_armature", "ARMATURE_SETTINGS", "DEFAULT_GRAVITY", "MAX_JOINTS", "ROOT_JOINT", "JOINT_NQ_NV", "MULTI_DOF_JOINT_TYPES",
           "QUATERNION_OFFSET"]

DEFAULT_GRAVITY = (0.0, 0.0, -9.81)
#: The loader refuses URDFs with more joints than this (a URDFError naming the cap): far above any real
#: robot (humanoids have about a hundred), it bounds the loader's memory (linear, about 1 KB per joint).
MAX_JOINTS = 100_000
#: The name of the free joint that ``floating_base=True`` puts between the world and the root link
#: (Pinocchio's name for its ``JointModelFreeFlyer`` root).
ROOT_JOINT = "root_joint"
#: ``(nq, nv)`` of each moving joint type.
JOINT_NQ_NV = {"revolute": (1, 1), "continuous": (1, 1), "prismatic": (1, 1), "planar": (3, 3), "floating": (7, 6),
               "spherical": (4, 3)}
#: The joint types with several coordinates (their motion columns form a virtual chain in the engine).
MULTI_DOF_JOINT_TYPES = ("planar", "floating", "spherical")
#: The armature settings: ``"zero"`` (the default: no armature, as a URDF), ``"model"`` (the model's own).
ARMATURE_SETTINGS = ("zero", "model")
#: Where a joint's unit quaternion ``(x, y, z, w)`` starts in its slice of ``q`` (joint types with one).
QUATERNION_OFFSET = {"floating": 3, "spherical": 0}


def readonly(a) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


#: The default of the Chain's array fields: ``None`` at construction, then either filled by ``__post_init__``
#: (``joint_frames``, the armatures, ``frame_placements``) or left ``None`` where the comment says what that means
#: (the ``*_ref`` fields). Typed ``Any`` so that the fields keep the type of what every reader gets: an array.
_NONE: Any = None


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
    joint_types: tuple[str, ...]            # "revolute", "continuous", "prismatic", "planar", "floating", "spherical"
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
    joint_nq: tuple[int, ...] = ()          # per joint: 1, 3 (planar), 7 (floating), 4 (spherical), 0 (coupled mimic)
    joint_nv: tuple[int, ...] = ()          # per joint: 1, 3, 6, 3, 0
    q_index: tuple[int, ...] = ()           # per joint: start of its slice q[q_index : q_index + joint_nq]
    v_index: tuple[int, ...] = ()           # per joint: start of its slice of v (and of a, tau, p)
    joint_frames: np.ndarray = field(default=_NONE, repr=False)  # (n_joints, 4, 4): joint (plane) frame at home
    mimic_master: tuple[int, ...] = ()      # per joint: the independent joint it follows, -1 if none
    mimic_multiplier: tuple[float, ...] = ()  # q_j = multiplier q_master + offset (composed along mimic chains)
    mimic_offset: tuple[float, ...] = ()
    floating_base: bool = False             # joint 0 is the free joint ROOT_JOINT added by the loader
    xacro_files: tuple[str, ...] = ()       # expanded from xacro: the xacro file, then its includes (urdf_text: the URDF)
    # The home data about each root subtree's reference point (None: every root within 1 m of the world origin;
    # module docstring); the world fields above are these moved to the origin. Joints under none: world values.
    reference_points: np.ndarray = field(default=_NONE, repr=False)       # (n_joints, 3): o_r of j's root subtree
    home_screws_ref: np.ndarray = field(default=_NONE, repr=False)        # (n_columns, 6) about o_r
    joint_frames_ref: np.ndarray = field(default=_NONE, repr=False)       # (n_joints, 4, 4), positions - o_r
    first_moments_ref: np.ndarray = field(default=_NONE, repr=False)      # (n_joints, 3) about o_r
    rotational_inertias_ref: np.ndarray = field(default=_NONE, repr=False)  # (n_joints, 3, 3) about o_r
    # Where the chain was read from: "urdf" (urdf_text holds the file), "mjcf" (mjcf_text; urdf_text empty).
    source_format: str = "urdf"
    mjcf_text: str = field(default="", repr=False)
    # Per joint, the same value on each of its coordinates (module docstring, "Armature"): the armature the
    # engine and the reference add to M (zero unless a setting asks for the model's: with_armature), the
    # armature the file declares, and the file's viscous damping (read, never part of a quantity).
    armature: np.ndarray = field(default=_NONE, repr=False)        # (n_joints,) kg m^2 (or kg)
    model_armature: np.ndarray = field(default=_NONE, repr=False)  # (n_joints,)
    damping: np.ndarray = field(default=_NONE, repr=False)         # (n_joints,) N m s/rad (or N s/m)
    # What the reader read and left out, for the reports (not warnings: the MJCF reader's "ignored: ..." notes).
    notes: tuple[str, ...] = ()
    # The frames: every URDF link (a link fixed to its parent through fixed joints included), depth-first from the
    # root link, named as the URDF names them (see :meth:`frame_index`).
    frame_names: tuple[str, ...] = ()       # the links, the root first
    frame_bodies: tuple[int, ...] = ()      # per frame: the joint whose body carries it, -1 when fixed to the world
    frame_parents: tuple[int, ...] = ()     # per frame: its parent link's frame, -1 for the root link
    frame_joints: tuple[str, ...] = ()      # per frame: the URDF joint whose child it is ("" for the root link and,
                                            # in MJCF, a body frame off its last joint's anchor: mjcf_build)
    frame_placements: np.ndarray = field(default=_NONE, repr=False)       # (n_frames, 4, 4): world pose at home
    frame_placements_ref: np.ndarray = field(default=_NONE, repr=False)   # (n_frames, 4, 4): about o_r (None: none)

    def __post_init__(self) -> None:
        # Every array is the Chain's own read-only copy, however the Chain was made (the constructor,
        # dataclasses.replace): the engine caches per-chain constants computed from them.
        n = len(self.joint_names)
        for key in ("armature", "model_armature", "damping"):
            if getattr(self, key) is None:
                object.__setattr__(self, key, np.zeros(n))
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
        for key in ("armature", "model_armature", "damping"):
            value = getattr(self, key)
            if value.shape != (n,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise InvalidInputError(f"Chain {self.name!r}: {key} must be {n} finite non-negative numbers, one "
                                        f"per joint, got shape {value.shape}")

    @property
    def has_armature(self) -> bool:
        """True when the engine and the reference add an armature to M (``armature`` not all zero)."""
        return bool(np.any(self.armature != 0.0))

    @functools.cached_property
    def armature_v(self) -> np.ndarray:
        """``(nv,)`` the armature on each velocity coordinate (a joint's value on each of its coordinates)."""
        out = np.zeros(self.nv)
        for j in range(self.n_joints):
            out[self.v_index[j]:self.v_index[j] + self.joint_nv[j]] = self.armature[j]
        out.setflags(write=False)
        return out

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
        """True when a planar, floating or spherical joint (or the free base) is present (then joints are not
        coordinates)."""
        return any(t in MULTI_DOF_JOINT_TYPES for t in self.joint_types)

    @functools.cached_property
    def has_mimic(self) -> bool:
        """True when some joint is coupled to a master (``mimic=True``): it has no coordinate of its own (computed
        once: every engine call asks)."""
        return any(m >= 0 for m in self.mimic_master)

    @property
    def is_one_dof(self) -> bool:
        """True when every joint is one coordinate (no multi-DoF or coupled mimic joint), so ``nq == nv == n_joints``."""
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

    @property
    def n_frames(self) -> int:
        """The number of frames (URDF links), the length of every per-frame field."""
        return len(self.frame_names)

    @functools.cached_property
    def default_frames(self) -> tuple[str, ...]:
        """The frame set of a frame-level check unless one is named, the root link then every leaf link (a link
        no joint has as parent), in :attr:`frame_names` order."""
        parents = set(self.frame_parents)
        return tuple(n for f, n in enumerate(self.frame_names) if self.frame_parents[f] < 0 or f not in parents)

    def frame_index(self, name: str) -> int:
        """Position of frame ``name`` in :attr:`frame_names`: a URDF link's name, or a URDF joint's name for the
        frame of its child link (in a URDF the two coincide); a ``KeyError`` naming the robot and some frames."""
        if not isinstance(name, str):
            raise KeyError(f"robot {self.name!r}: a frame is named by a string (a URDF link, or a joint for its child "
                           f"link), got {type(name).__name__}")
        try:
            return self.frame_names.index(name)
        except ValueError:
            pass
        if name and name in self.frame_joints:
            return self.frame_joints.index(name)
        shown = ", ".join(repr(n) for n in self.frame_names[:8]) + (" ..." if self.n_frames > 8 else "")
        raise KeyError(f"robot {self.name!r} has no frame {name!r} (neither a link nor a joint of its URDF; "
                       f"its {self.n_frames} frames: {shown})") from None

    def index(self, joint_name: str) -> int:
        """Position of ``joint_name`` in ``joint_names`` (and every per-joint field)."""
        try:
            return self.joint_names.index(joint_name)
        except ValueError:
            raise KeyError(f"robot {self.name!r} has no moving joint {joint_name!r}") from None


def with_armature(chain: Chain, setting: str = "model") -> Chain:
    """``chain`` with the armature the engine and the reference include set by ``setting``.

    ``"model"``: the model's own (``Chain.model_armature``: an MJCF file's joint ``armature``; zero for a
    URDF); ``"zero"``: none (the default of every loader, for URDF compatibility). Returns ``chain`` itself
    when nothing changes.
    """
    if setting not in ARMATURE_SETTINGS:
        raise InvalidInputError(f"armature must be one of {', '.join(map(repr, ARMATURE_SETTINGS))}, got {setting!r}")
    target = chain.model_armature if setting == "model" else np.zeros(chain.n_joints)
    if np.array_equal(target, chain.armature):
        return chain
    return dataclasses.replace(chain, armature=target)
