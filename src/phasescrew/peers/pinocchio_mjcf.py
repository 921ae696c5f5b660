"""Pinocchio's own MJCF reader as a peer: the row ``pinocchio-mjcf`` (``pinocchio.buildModelFromMJCF``).

The reference on an MJCF robot is Pinocchio's algorithms on the bodies as *MuJoCo* reads them
(:mod:`phasescrew.reference.from_chain`). This adapter is Pinocchio as its users get it on the same file: its
own reader (``buildModelFromMJCF(path)``), its model unchanged (gravity set to the chain's; armature zeroed
unless the chain carries its model's, then Pinocchio's reading of it is kept), and its algorithms
(``crba``, ``computeGeneralizedGravity``, ``nonLinearEffects``, ``rnea``, ``aba``, the energies,
``computeJointJacobians``), and its frames and centre of mass (:mod:`.pinocchio_mjcf_frames`: the ``BODY`` frame
its reader gives each body, ``centerOfMass``).

Coordinates
    Joints are matched by name (Pinocchio names an unnamed joint after its body, ``<body>Joint_<k>``: those are
    matched by their body's place in the first top-level body's subtree). Pinocchio composes the joints of one body into a ``JointModelComposite`` named
    ``Composite_<first joint>``, whose coordinates are the body's joints' in document order: matched
    coordinate by coordinate. Its reader reads the first ``<body>`` of ``<worldbody>`` only: the other
    top-level bodies are missing from its model, which the refusal names. Pinocchio's ``q = 0`` is the file's pose, MuJoCo's ``qpos0``: a hinge's or
    slide's Pinocchio coordinate is our ``q - ref``. A free joint's ``q`` is ours moved into its placement
    (``M_0^-1`` of our world pose), its velocity ``(v; w)`` ours reordered; ball joints are the same
    coordinates. A body or joint that Pinocchio's model does not have is the adapter's refusal (the
    peer's reading: every row ``error``), naming the bodies.

How its reading differs
    (:func:`reading_differences`; the diagnosis of a failing row evaluates the reference on :func:`reading`, the
    declared ``READING`` hook: :mod:`phasescrew.diagnosis.file_reading`.)
    Pinocchio's model places each body's ``BODY`` frame (at the file's pose) where MuJoCo places the body, or
    elsewhere (:func:`_body_frames`: at a composed joint's ``pos``, a welded top-level body's pose dropped, turned
    by a hinge's ``ref``: named so). Pinocchio's model gives each
    of our moving bodies a mass; where it is not MuJoCo's, the choices of
    :class:`~phasescrew.model.mjcf_inertia.ReadingVariant` (``settotalmass`` ignored, a default class's geom
    ``mass`` lost, visual geoms massless, mesh geoms read as 1 kg with a unit inertia) are tried, alone and
    together, on phasescrew's reader: the smallest set whose masses are Pinocchio's, body by body, names
    the cause. A failing quantity is then evaluated on the reference built from Pinocchio's own body
    inertias (the diagnosis's hypothesis that the peer reads the bodies this way): it *explains* when that
    brings the quantity within the tolerance.
"""

from __future__ import annotations

import dataclasses
import itertools
from pathlib import Path

import numpy as np

from ..model.mjcf_build import read_compiled, to_links
from ..model.mjcf_inertia import ReadingVariant
from ..contract import FileReading
from ..model.build import build_chain
from ._common import PeerUnsupported, per_state, require
from ._common import peer_version as _installed

PEER = "pinocchio-mjcf"
PACKAGE = "pin"
batched = True
formats = ("mjcf",)
#: Masses agree when within this relative difference (the diagnosis's threshold for "the same body mass").
MASS_RTOL = 1e-9

__all__ = ["PEER", "PACKAGE", "batched", "formats", "peer_version", "prepare", "PinocchioMjcfState", "mass_matrix",
           "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics", "kinetic_energy",
           "potential_energy", "space_jacobian", "reading_differences", "reading", "READING"]

_PHRASES = {"settotalmass": "the compiler's settotalmass is ignored (the masses are not scaled)",
            "class_geom_mass": "a geom mass set by a default class is lost (its density, 1000 by default, counts)",
            "visual_geom_mass": "visual geoms (contype = conaffinity = 0) carry no mass",
            "mesh_inertia": "mesh geoms are read as 1 kg with a unit inertia (no mesh inertia; their mass ignored)"}


def peer_version() -> str:
    """Pinocchio's version, the installed ``pin`` (raises ImportError when Pinocchio is missing)."""
    return _installed(PACKAGE, "pinocchio")


def _pin_model(pin, chain):
    if not (chain.source and Path(chain.source).is_file()):
        raise PeerUnsupported("pinocchio-mjcf reads MJCF files by path (buildModelFromMJCF): this robot is MJCF text")
    model = pin.buildModelFromMJCF(str(chain.source))
    return model[0] if isinstance(model, tuple) else model


def _joint_map(pin, chain, model):
    """``{our joint: (Pinocchio joint id, q offset, v offset, kind)}`` and the per-body structural differences."""
    reading = read_compiled(chain.source)
    by_name = {model.names[i]: i for i in range(1, model.njoints)}
    moving = [b for b in reading.bodies[1:] if b.joints]
    by_order = {}            # unnamed joints (Pinocchio: "<body>Joint_<k>"): the first body's subtree, in order
    first_tree = [b for b in moving if _root(reading, b) is _root(reading, moving[0])] if moving else []
    if len(first_tree) == model.njoints - 1:
        by_order = {b.index: i + 1 for i, b in enumerate(first_tree)}
    out, dropped, composed = {}, [], []
    for b in reading.bodies[1:]:
        if not b.joints:
            continue
        first = b.joints[0].name
        jid = by_name.get(first, by_name.get(f"Composite_{first}"))
        if jid is None and b.joints[0].given_name is None:
            jid = by_order.get(b.index)
        if jid is None:
            dropped.append(f"body {b.name!r} (joints {', '.join(j.name for j in b.joints)})")
            continue
        if len(b.joints) > 1:
            composed.append(f"{', '.join(j.name for j in b.joints)} of body {b.name!r} into {model.names[jid]}")
        qo = vo = 0
        subs = model.joints[jid].extract().joints if len(b.joints) > 1 else [model.joints[jid]]
        if len(subs) != len(b.joints):
            dropped.append(f"body {b.name!r}: Pinocchio has {len(subs)} of its {len(b.joints)} joints")
            continue
        for j, sub in zip(b.joints, subs):
            out[j.name] = (jid, qo, vo, j)
            qo, vo = qo + sub.nq, vo + sub.nv
    return reading, out, dropped, composed


def _root(reading, b):
    while b.parent != 0:
        b = reading.bodies[b.parent]
    return b


def _pin_joint(model, reading, b) -> int:
    """Pinocchio's joint of one of our moving bodies (by name; unnamed: the body's place in the first subtree)."""
    first = b.joints[0].name
    if model.existJointName(first):
        return model.getJointId(first)
    if model.existJointName(f"Composite_{first}"):
        return model.getJointId(f"Composite_{first}")
    moving = [x for x in reading.bodies[1:] if x.joints and _root(reading, x) is _root(reading, b)]
    return 1 + moving.index(b)


def _why_dropped(reading, model) -> str:
    """The cause when every dropped body hangs from a top-level body other than the first: Pinocchio's reader
    reads the first ``<body>`` of ``<worldbody>`` only (``get_child("body")``)."""
    top = [b for b in reading.bodies[1:] if b.parent == 0]
    names = {model.names[i] for i in range(1, model.njoints)} | {model.names[i].removeprefix("Composite_")
                                                                 for i in range(1, model.njoints)}

    def root(b):
        return _root(reading, b)
    lost = [b for b in reading.bodies[1:] if b.joints and b.joints[0].name not in names]
    if top and lost and all(root(b) is not top[0] for b in lost):
        return (f"; cause: Pinocchio's reader reads the first body of <worldbody> ({top[0].name!r}) and its "
                f"subtree only: the other top-level bodies ({', '.join(sorted({root(b).name for b in lost}))}) "
                "are dropped")
    return ""


class PinocchioMjcfState:
    """Pinocchio's model of the MJCF file, its data and the coordinate maps (module docstring)."""

    def __init__(self, chain) -> None:
        pin = require("pinocchio", "pin")
        self.pin, self.chain = pin, chain
        model = _pin_model(pin, chain)
        self.reading, jmap, dropped, composed = _joint_map(pin, chain, model)
        self.composed = composed
        if dropped or model.nv != chain.nv:
            raise ValueError(f"pinocchio-mjcf on robot {chain.name!r}: its model has nv = {model.nv} for "
                             f"MuJoCo's {chain.nv}: it drops " + "; ".join(dropped or ["no body (joints differ)"])
                             + _why_dropped(self.reading, model))
        if not chain.has_armature:
            model.armature[:] = 0.0
        model.gravity.linear = np.asarray(chain.gravity, dtype=float)
        self.model, self.data = model, model.createData()
        self.perm = np.empty(chain.nv, dtype=int)
        self.blocks = []
        for j, name in enumerate(chain.joint_names):
            jid, qo, vo, mj = jmap[name]
            iq, iv = model.idx_qs[jid] + qo, model.idx_vs[jid] + vo
            vi, t = chain.v_index[j], chain.joint_types[j]
            if t == "floating":
                self.perm[vi:vi + 6] = np.r_[iv + 3:iv + 6, iv:iv + 3]
            else:
                self.perm[vi:vi + chain.joint_nv[j]] = np.arange(iv, iv + chain.joint_nv[j])
            self.blocks.append((t, chain.q_index[j], iq, mj.ref if t in ("revolute", "prismatic") else 0.0,
                                model.jointPlacements[jid]))

    def q(self, q) -> np.ndarray:
        pin, out = self.pin, self.pin.neutral(self.model)
        for t, qi, iq, ref, M0 in self.blocks:
            if t == "floating":
                quat = q[qi + 3:qi + 7] / np.linalg.norm(q[qi + 3:qi + 7])
                pose = M0.inverse() * pin.XYZQUATToSE3(np.r_[q[qi:qi + 3], quat])
                out[iq:iq + 7] = pin.SE3ToXYZQUAT(pose)
            elif t == "spherical":
                out[iq:iq + 4] = q[qi:qi + 4] / np.linalg.norm(q[qi:qi + 4])
            else:
                out[iq] = q[qi] - ref
        return out

    def v(self, v) -> np.ndarray:
        out = np.zeros(self.model.nv)
        out[self.perm] = v
        return out

    def joint_of(self, body) -> int:
        """Pinocchio's joint of one of the reading's moving bodies (:func:`_pin_joint`)."""
        return _pin_joint(self.model, self.reading, body)


def prepare(chain) -> PinocchioMjcfState:
    """Read the MJCF file with Pinocchio's reader once; the state is passed back to every function."""
    return PinocchioMjcfState(chain)


@per_state
def mass_matrix(state: PinocchioMjcfState, q) -> np.ndarray:
    """``(B, nv, nv)``: ``crba`` (upper triangle mirrored)."""
    M = state.pin.crba(state.model, state.data, state.q(q))
    M = np.triu(M) + np.triu(M, 1).T
    return M[np.ix_(state.perm, state.perm)]


@per_state
def gravity_torque(state: PinocchioMjcfState, q) -> np.ndarray:
    """``(B, nv)``: ``computeGeneralizedGravity``."""
    return np.array(state.pin.computeGeneralizedGravity(state.model, state.data, state.q(q)))[state.perm]


@per_state
def bias_force(state: PinocchioMjcfState, q, v) -> np.ndarray:
    """``(B, nv)``: ``nonLinearEffects``."""
    return np.array(state.pin.nonLinearEffects(state.model, state.data, state.q(q), state.v(v)))[state.perm]


@per_state
def inverse_dynamics(state: PinocchioMjcfState, q, v, a) -> np.ndarray:
    """``(B, nv)``: ``rnea``."""
    return np.array(state.pin.rnea(state.model, state.data, state.q(q), state.v(v), state.v(a)))[state.perm]


@per_state
def forward_dynamics(state: PinocchioMjcfState, q, v, tau) -> np.ndarray:
    """``(B, nv)``: ``aba``."""
    return np.array(state.pin.aba(state.model, state.data, state.q(q), state.v(v), state.v(tau)))[state.perm]


@per_state
def kinetic_energy(state: PinocchioMjcfState, q, v) -> np.ndarray:
    """``(B,)``: ``computeKineticEnergy``."""
    return state.pin.computeKineticEnergy(state.model, state.data, state.q(q), state.v(v))


@per_state
def potential_energy(state: PinocchioMjcfState, q) -> np.ndarray:
    """``(B,)``: ``computePotentialEnergy``."""
    return state.pin.computePotentialEnergy(state.model, state.data, state.q(q))


@per_state
def space_jacobian(state: PinocchioMjcfState, q) -> np.ndarray:
    """``(B, 6, nv)``: ``computeJointJacobians``' world Jacobian, rows swapped to ``(w; v)``."""
    J = np.array(state.pin.computeJointJacobians(state.model, state.data, state.q(q))).reshape(6, -1)
    return J[np.r_[3:6, 0:3]][:, state.perm]


# --------------------------------------------------------------------------- how its reading differs

def _body_masses(chain) -> dict[str, float]:
    """Each moving joint's body mass, by the joint's name."""
    return {n: float(m) for n, m in zip(chain.joint_names, chain.masses)}


def _pin_masses(state: PinocchioMjcfState) -> dict[str, float]:
    """Pinocchio's mass of each of our moving bodies (a composite's body on the body's last joint)."""
    out = {n: 0.0 for n in state.chain.joint_names}
    model = state.model
    for b in state.reading.bodies[1:]:
        if b.joints:
            out[b.joints[-1].name] = float(model.inertias[_pin_joint(model, state.reading, b)].mass)
    return out


def _variant_masses(chain, variant: ReadingVariant) -> dict[str, float]:
    reading = read_compiled(chain.source, variant=variant)
    links, _ = to_links(reading)
    return _body_masses(build_chain(links, gravity=chain.gravity))


def _same(a: dict[str, float], b: dict[str, float]) -> bool:
    return all(abs(a[k] - b[k]) <= MASS_RTOL * max(abs(a[k]), abs(b[k]), 1e-300) for k in a)


def reading_differences(state: PinocchioMjcfState) -> tuple[list[str], tuple[str, ...] | None]:
    """``(sentences, causes)``: how Pinocchio's reading differs, body by body, and the smallest set of
    :class:`~phasescrew.model.mjcf_inertia.ReadingVariant` choices that reproduces its masses (``None`` when none
    of the sets tried does; ``()`` when the masses are MuJoCo's)."""
    chain = state.chain
    ours, theirs = _body_masses(chain), _pin_masses(state)
    differ = [n for n in chain.joint_names if not _same({n: ours[n]}, {n: theirs[n]})]
    lines = [f"Pinocchio composes the joints {c} (the same coordinates)" for c in state.composed]
    lines += _body_frames(state) + _hinge_axes(state)
    if not differ:
        return lines, ()
    names = [f.name for f in dataclasses.fields(ReadingVariant)]
    causes = None
    for k in range(1, len(names) + 1):
        for combo in itertools.combinations(names, k):
            try:
                masses = _variant_masses(chain, ReadingVariant(**{n: False for n in combo}))
            except Exception:  # noqa: BLE001 - a variant the reader refuses reproduces nothing
                continue
            if _same(masses, theirs):
                causes = combo
                break
        if causes is not None:
            break
    body_of = {b.joints[-1].name: b.name for b in state.reading.bodies[1:] if b.joints}
    shown = ", ".join(f"{body_of.get(n, n)} {theirs[n]:.6g} kg (MuJoCo {ours[n]:.6g})" for n in differ[:6])
    more = f" and {len(differ) - 6} more" if len(differ) > 6 else ""
    total = f"total {sum(theirs.values()):.6g} kg for MuJoCo's {sum(ours.values()):.6g}"
    why = ("; ".join(_PHRASES[c] for c in causes) if causes else
           "none of the reading choices tried (" + ", ".join(_PHRASES) + ") reproduces its masses")
    lines.append(f"Pinocchio's MJCF reader gives {len(differ)} of {len(ours)} moving bodies another mass ({total}): "
                 f"{shown}{more}; cause: {why}")
    return lines, causes


def _file_pose(state: PinocchioMjcfState) -> np.ndarray:
    """Our ``q`` of the file's pose, MuJoCo's ``qpos0``: hinges and slides at their ``ref``, ball joints at the
    identity, a free body at its ``pos`` and ``quat`` in the world."""
    chain, q = state.chain, _home(state.chain)
    for b in state.reading.bodies[1:]:
        for j in b.joints:
            k = chain.index(j.name)
            i, t = chain.q_index[k], chain.joint_types[k]
            if t == "floating":
                w, x, y, z = (float(c) for c in b.quat)
                q[i:i + 7] = [*np.asarray(b.pos, float), x, y, z, w]
            elif t in ("revolute", "prismatic"):
                q[i] = j.ref
    return q


def _body_frames(state: PinocchioMjcfState) -> list[str]:
    """The bodies whose ``BODY`` frame Pinocchio's reading places elsewhere than MuJoCo's body frame at the file's
    pose (:func:`_file_pose`, through the adapter's ``q`` map), with what the measured placement matches: one of
    the body's joints' ``pos`` (the offset not undone in the body frame: the bodies below move with it; measured on
    joints Pinocchio composes), a welded top-level body's pose in ``<worldbody>`` dropped, a hinge's ``-ref``
    about its axis not undone (a turned frame)."""
    from .mjcf_reading import world_poses
    pin, model, reading = state.pin, state.model, state.reading
    data = model.createData()
    pin.framesForwardKinematics(model, data, state.q(_file_pose(state)))
    poses = world_poses(reading)
    out = []
    for b in reading.bodies[1:]:
        if not model.existFrame(b.name, pin.FrameType.BODY):
            continue
        H = data.oMf[model.getFrameId(b.name, pin.FrameType.BODY)]
        p, R = poses[b.index]
        at = np.array(H.translation)
        c = float(np.clip((np.trace(R.T @ np.array(H.rotation)) - 1.0) / 2.0, -1.0, 1.0))
        angle, d = float(np.arccos(c)), float(np.linalg.norm(at - p))
        tol = 1e-9 * max(1.0, float(np.linalg.norm(p)))
        dropped = " (its pose in <worldbody> dropped: the bodies below move with it)" if b.parent == 0 and \
            not b.joints else ""
        if d > tol:
            anchor = next((j for j in b.joints if float(np.linalg.norm(at - (p + R @ j.pos))) <= tol), None)
            why = (f" (at the pos of joint {anchor.name!r}: the offset is not undone in the body frame, so the bodies "
                   "below move with it)" if anchor is not None else dropped)
            out.append(f"Pinocchio places the frame of body {b.name!r} {d:.6g} m from MuJoCo's{why}")
        if angle > 1e-9:
            ref = next((j for j in b.joints if j.type == "hinge" and abs(abs(j.ref) - angle) <= 1e-9), None)
            out.append(f"Pinocchio turns the frame of body {b.name!r} {np.degrees(angle):.6g} deg from MuJoCo's"
                       + (f" (by the ref of joint {ref.name!r}, about its axis: not undone in the body frame)" if ref
                          else "" if d > tol else dropped))
    return out


def _hinge_axes(state: PinocchioMjcfState) -> list[str]:
    """The hinges whose axis line Pinocchio's model puts elsewhere than MuJoCo's anchor at the file's pose (its
    joint Jacobian column ``(v_O; w)`` there: the line's point nearest the origin ``w x v_O / |w|^2``) on a body
    whose frame it places where MuJoCo does (else :func:`_body_frames` says where), named when
    it passes through the body's origin while the anchor came from a default class (the element sets no
    ``pos``: measured, Pinocchio's reader loses a default class's joint ``pos``)."""
    from .mjcf_reading import world_poses
    pin, model, reading, chain = state.pin, state.model, state.reading, state.chain
    data = model.createData()
    qp = state.q(_file_pose(state))
    J = np.array(pin.computeJointJacobians(model, data, qp)).reshape(6, -1)
    pin.framesForwardKinematics(model, data, qp)
    poses = world_poses(reading)
    out = []
    for b in reading.bodies[1:]:
        p, R = poses[b.index]
        if model.existFrame(b.name, pin.FrameType.BODY) and float(np.linalg.norm(
                data.oMf[model.getFrameId(b.name, pin.FrameType.BODY)].translation - p)) > 1e-9 * max(1.0, float(
                np.linalg.norm(p))):
            continue                                  # the body itself is placed elsewhere (_body_frames says so)
        for j in b.joints:
            if j.type != "hinge":
                continue
            col = J[:, state.perm[chain.v_index[chain.index(j.name)]]]
            w = col[3:]
            if float(w @ w) == 0.0:
                continue
            on = np.cross(w, col[:3]) / float(w @ w)
            anchor = p + R @ j.pos
            d = float(np.linalg.norm(np.cross(anchor - on, w))) / float(np.linalg.norm(w))
            if d <= 1e-9 * max(1.0, float(np.linalg.norm(anchor))):
                continue
            origin = float(np.linalg.norm(np.cross(p - on, w))) / float(np.linalg.norm(w))
            lost = origin <= 1e-9 * max(1.0, float(np.linalg.norm(p))) and j.element is not None \
                and j.element.get("pos") is None
            out.append(f"Pinocchio's axis of joint {j.name!r} passes {d:.6g} m from MuJoCo's anchor"
                       + (" (through the body's origin: the pos its default class sets is lost)" if lost else ""))
    return out


def reading(chain) -> FileReading:
    """Pinocchio's own reading of the chain's MJCF file (the ``READING`` hook, :class:`~phasescrew.contract.Declared`):
    the chain with each moving body's inertia as Pinocchio's model has it, how its reading differs
    (:func:`reading_differences`) and the reading choices that reproduce it. The diagnosis evaluates the reference
    on it (:mod:`phasescrew.diagnosis.file_reading`)."""
    state = PinocchioMjcfState(chain)
    lines, causes = reading_differences(state)
    return FileReading(_pinocchio_bodies(state), tuple(lines), tuple(causes or ()))


#: The declared hook: the diagnosis of a failing row evaluates the reference on Pinocchio's own reading.
READING = reading


def _pinocchio_bodies(state: PinocchioMjcfState):
    """The chain with each moving body's inertia as Pinocchio's model has it (at our home pose, world frame)."""
    pin, chain, model = state.pin, state.chain, state.model
    data = model.createData()
    pin.forwardKinematics(model, data, state.q(_home(chain)))
    n = chain.n_joints
    m, h, I = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3))
    index = {name: j for j, name in enumerate(chain.joint_names)}
    for b in state.reading.bodies[1:]:
        if not b.joints:
            continue
        jid = _pin_joint(model, state.reading, b)
        Y = data.oMi[jid].act(model.inertias[jid])
        j = index[b.joints[-1].name]
        c = np.array(Y.lever)
        m[j], h[j] = Y.mass, Y.mass * c
        I[j] = np.array(Y.inertia) + Y.mass * (float(c @ c) * np.eye(3) - np.outer(c, c))
    return dataclasses.replace(chain, masses=m, first_moments=h, rotational_inertias=I, reference_points=None,
                               home_screws_ref=None, joint_frames_ref=None, first_moments_ref=None,
                               rotational_inertias_ref=None)


def _home(chain) -> np.ndarray:
    q = np.zeros(chain.nq)
    for j, t in enumerate(chain.joint_types):
        if t == "floating":
            q[chain.q_index[j] + 6] = 1.0
        elif t == "spherical":
            q[chain.q_index[j] + 3] = 1.0
    return q


# --------------------------------------------------------------------------- frames and the centre of mass
# At the end: pinocchio_mjcf_frames takes this module's state as it is.
from .pinocchio_mjcf_frames import (center_of_mass, com_jacobian, frame_acceleration, frame_jacobian,  # noqa: E402
                                    frame_jacobian_dot_v, frame_poses, frame_velocity)

__all__ += ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
            "center_of_mass", "com_jacobian"]
