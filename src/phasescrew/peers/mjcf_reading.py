"""phasescrew's reading of an MJCF file checked body by body against MuJoCo's compiled ``MjModel``.

MuJoCo's compiler owns MJCF's semantics: :func:`compare_reading` compiles the file with MuJoCo
(``mujoco.MjModel.from_xml_path``), reads it with phasescrew (:func:`phasescrew.model.mjcf_build.read_compiled`)
and compares, for every body, at MuJoCo's reference configuration ``qpos0`` (where both readings place every
body as the file does):

* the tree: the parent of each body, the number and types of its joints;
* the mass (``body_mass``), the centre of mass in the world (``xipos``) and the rotational inertia about it
  in the world (``ximat diag(body_inertia) ximat^T``): MuJoCo's principal axes and phasescrew's full tensor
  are compared as tensors, so the principal decomposition's choices do not matter;
* each joint's axis (``xaxis``, hinges and slides) and anchor (``xanchor``, all but free joints) in the world.

Errors are relative: the mass to the body's mass, the inertia to the largest entry of the body's tensor,
positions to the model's extent (the largest distance of a centre of mass or anchor from the origin, at least
1 mm), axes absolute (unit vectors). A body agrees when every error is at most ``tolerance`` (1e-9).
Bodies are matched by MuJoCo's id (phasescrew numbers them in MuJoCo's order); a model compiled with
``fusestatic`` (fewer bodies) is matched by name, and a fused body is compared with the phasescrew bodies it
absorbed.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.mjcf import MJCFModel
from ..model.mjcf_build import read_compiled
from ..model.mjcf_frames import quat_to_matrix
from ._common import require

__all__ = ["BodyComparison", "ReadingComparison", "compare_reading", "world_poses", "TOLERANCE"]

TOLERANCE = 1e-9


@dataclass(frozen=True)
class BodyComparison:
    """One body: MuJoCo's and phasescrew's mass, and the relative errors (module docstring)."""

    body: str
    mass_mujoco: float
    mass_phasescrew: float
    mass_error: float
    com_error: float
    inertia_error: float
    axis_error: float             # the largest over the body's joints (0 without hinges and slides)
    anchor_error: float
    tree: str                     # "" when the parent and the joints agree, else what differs

    @property
    def worst(self) -> float:
        return max(self.mass_error, self.com_error, self.inertia_error, self.axis_error, self.anchor_error)

    def agrees(self, tolerance: float = TOLERANCE) -> bool:
        return not self.tree and self.worst <= tolerance

    def to_dict(self) -> dict:
        return {"body": self.body, "mass_mujoco": self.mass_mujoco, "mass_phasescrew": self.mass_phasescrew,
                "mass_error": self.mass_error, "com_error": self.com_error, "inertia_error": self.inertia_error,
                "axis_error": self.axis_error, "anchor_error": self.anchor_error, "tree": self.tree}


@dataclass(frozen=True)
class ReadingComparison:
    """The per-body comparison of one file (``bodies`` in MuJoCo's order, the world excluded)."""

    source: str
    bodies: tuple[BodyComparison, ...]
    nv_mujoco: int
    nv_phasescrew: int
    total_mass_mujoco: float
    total_mass_phasescrew: float
    notes: tuple[str, ...] = field(default=())

    @property
    def worst(self) -> float:
        return max((b.worst for b in self.bodies), default=0.0)

    def agrees(self, tolerance: float = TOLERANCE) -> bool:
        return self.nv_mujoco == self.nv_phasescrew and all(b.agrees(tolerance) for b in self.bodies)

    def disagreeing(self, tolerance: float = TOLERANCE) -> list[BodyComparison]:
        return [b for b in self.bodies if not b.agrees(tolerance)]

    def to_dict(self) -> dict:
        return {"source": self.source, "nv_mujoco": self.nv_mujoco, "nv_phasescrew": self.nv_phasescrew,
                "total_mass_mujoco": self.total_mass_mujoco, "total_mass_phasescrew": self.total_mass_phasescrew,
                "worst": self.worst, "agrees": self.agrees(), "bodies": [b.to_dict() for b in self.bodies],
                "notes": list(self.notes)}


def world_poses(model: MJCFModel) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each body's frame ``(p, R)`` in the world at ``qpos0`` (the file's pose: every joint at its reference)."""
    out = [(np.zeros(3), np.eye(3))]
    for b in model.bodies[1:]:
        Rb = quat_to_matrix(b.quat)
        if b.joints and b.joints[0].type == "free":
            out.append((np.asarray(b.pos, float), Rb))
            continue
        p0, R0 = out[b.parent]
        out.append((p0 + R0 @ b.pos, R0 @ Rb))
    return out


def _ours(model: MJCFModel):
    poses = world_poses(model)
    rows = []
    for b, (p, R) in zip(model.bodies, poses):
        joints = [(j.type, R @ j.axis, p + R @ j.pos) for j in b.joints]
        rows.append((b.mass, p + R @ b.com, R @ b.inertia @ R.T, joints))
    return rows


def _theirs(mj, m):
    d = mj.MjData(m)
    mj.mj_kinematics(m, d)
    types = {int(mj.mjtJoint.mjJNT_FREE): "free", int(mj.mjtJoint.mjJNT_BALL): "ball",
             int(mj.mjtJoint.mjJNT_SLIDE): "slide", int(mj.mjtJoint.mjJNT_HINGE): "hinge"}
    rows = []
    for i in range(m.nbody):
        Ri = d.ximat[i].reshape(3, 3)
        inertia = Ri @ np.diag(m.body_inertia[i]) @ Ri.T
        adr, num = int(m.body_jntadr[i]), int(m.body_jntnum[i])
        joints = [(types[int(m.jnt_type[k])], np.array(d.xaxis[k]), np.array(d.xanchor[k]))
                  for k in range(adr, adr + num)] if num > 0 else []
        rows.append((float(m.body_mass[i]), np.array(d.xipos[i]), inertia, joints))
    return rows


def _fused(model: MJCFModel, rows, keep: set[int]):
    """Each kept body's row with the static bodies below it that MuJoCo fused into it added (``fusestatic``)."""
    out = {i: list(rows[i]) for i in keep}
    for b in model.bodies[1:]:
        if b.index in keep:
            continue
        k = b.parent
        while k not in keep:
            k = model.bodies[k].parent
        if k == 0:
            continue
        m0, c0, I0, j0 = out[k]
        m1, c1, I1, _ = rows[b.index]
        m = m0 + m1
        c = (m0 * c0 + m1 * c1) / m if m > 0 else c0
        shift = np.zeros((3, 3))
        for mm, cc in ((m0, c0), (m1, c1)):
            dcc = cc - c
            shift += mm * (float(dcc @ dcc) * np.eye(3) - np.outer(dcc, dcc))
        out[k] = [m, c, I0 + I1 + shift, j0]
    return out


def compare_reading(path, *, source_name: str | None = None) -> ReadingComparison:
    """Compare phasescrew's reading of the MJCF file ``path`` with MuJoCo's ``MjModel`` (module docstring).

    Raises what either reader raises (a file MuJoCo refuses raises MuJoCo's ``ValueError``; one phasescrew
    refuses, its :class:`~phasescrew.errors.MJCFError`).
    """
    mj = require("mujoco", "mujoco")
    m = mj.MjModel.from_xml_path(str(path))
    model = read_compiled(path, source_name=source_name)
    ours, theirs = _ours(model), _theirs(mj, m)
    names = [mj.mj_id2name(m, mj.mjtObj.mjOBJ_BODY, i) or "" for i in range(m.nbody)]
    if m.nbody == len(model.bodies):
        pairs = list(range(1, m.nbody))
        ours_by = {i: ours[i] for i in pairs}
        index = {i: i for i in pairs}
    else:                                    # fusestatic: match by name, fused bodies absorbed
        by_name = {b.given_name: b.index for b in model.bodies if b.given_name}
        index = {i: by_name.get(names[i], -1) for i in range(1, m.nbody)}
        missing = [names[i] or f"body{i}" for i, k in index.items() if k < 0]
        if missing:
            raise ValueError(f"{path}: MuJoCo's bodies {missing} are not phasescrew's (fusestatic renamed them?)")
        pairs = list(index)
        ours_by = _fused(model, ours, set(index.values()) | {0})
        ours_by = {i: ours_by[index[i]] for i in pairs}
    points = [r[1] for r in theirs[1:]] + [a for r in theirs[1:] for (_, _, a) in r[3]]
    extent = max([1e-3] + [float(np.linalg.norm(x)) for x in points])
    rows = []
    for i in pairs:
        (m_o, c_o, I_o, j_o), (m_t, c_t, I_t, j_t) = ours_by[i], theirs[i]
        b = model.bodies[index[i]]
        tree = []
        parent_t = int(m.body_parentid[i])
        parent_o = b.parent if m.nbody == len(model.bodies) else None
        if parent_o is not None and parent_o != parent_t:
            tree.append(f"parent {parent_o} (MuJoCo: {parent_t})")
        if [t for t, _, _ in j_o] != [t for t, _, _ in j_t]:
            tree.append(f"joints {[t for t, _, _ in j_o]} (MuJoCo: {[t for t, _, _ in j_t]})")
        axis = anchor = 0.0
        if not tree:
            for (t, a_o, p_o), (_, a_t, p_t) in zip(j_o, j_t):
                if t in ("hinge", "slide"):
                    axis = max(axis, float(np.max(np.abs(a_o - a_t))))
                if t != "free":
                    anchor = max(anchor, float(np.max(np.abs(p_o - p_t))) / extent)
        scale_I = float(np.max(np.abs(I_t)))
        rows.append(BodyComparison(
            body=names[i] or b.name, mass_mujoco=m_t, mass_phasescrew=float(m_o),
            mass_error=abs(m_o - m_t) / m_t if m_t > 0 else (0.0 if m_o == 0 else float("inf")),
            com_error=float(np.max(np.abs(c_o - c_t))) / extent,
            inertia_error=(float(np.max(np.abs(I_o - I_t))) / scale_I if scale_I > 0 else
                           (0.0 if not np.any(I_o) else float("inf"))),
            axis_error=axis, anchor_error=anchor, tree="; ".join(tree)))
    nv_ours = sum({"free": 6, "ball": 3}.get(j.type, 1) for j in model.joints)
    return ReadingComparison(str(source_name or path), tuple(rows), int(m.nv), nv_ours,
                             float(np.sum(m.body_mass)), float(sum(b.mass for b in model.bodies)),
                             tuple(model.notes))
