"""MuJoCo on an MJCF file, read natively: the state of the ``mujoco`` adapter for a chain read from MJCF.

The model is ``mujoco.MjModel.from_xml_path(chain.source)`` (``from_xml_string(chain.mjcf_text)`` for MJCF
given as text): MuJoCo's own reading of the file, compiled once, never repaired. Zeroed on the compiled model,
as for a URDF (the quantities are the rigid-body dynamics, without passive, actuator or constraint forces):
``dof_damping``, ``dof_dampingpoly``, ``dof_frictionloss``, ``jnt_stiffness``, ``jnt_stiffnesspoly``,
``body_gravcomp``, the fluid's ``density``, ``viscosity`` and ``wind``; actuation, springs, dampers and
constraints disabled (``mjDSBL_ACTUATION``, ``mjDSBL_SPRING``, ``mjDSBL_DAMPER``, ``mjDSBL_CONSTRAINT``).
``dof_armature`` is zeroed unless the chain carries its model's armature (the ``--armature model`` setting),
then MuJoCo keeps the file's own; ``mj_setConst`` then recomputes what the compiler derived from them (MuJoCo 4
keeps the mass matrix block of each "simple" body, armature included, precomputed: without it, the armature
zeroed after compiling stays in M). Gravity is the chain's. The integrator is set to Euler (``mjd_inverseFD``
refuses RK4; none of the quantities integrates). The potential energy is ``energy[0]`` less the constant
energy of the bodies welded to the world or to a mocap body (``mj_energyPos`` counts them; Pinocchio's zero
does not, and phasescrew's reader fixes mocap bodies to the world).

Coordinates (:mod:`phasescrew.model.mjcf_build`): joints are matched by MuJoCo's names (the unnamed named by
:func:`phasescrew.model.mjcf.element_names`, as phasescrew's reader names them); hinge and slide ``qpos`` and
``qvel`` are phasescrew's ``q`` and ``v``; a ball joint's ``qpos`` is the quaternion ``(w, x, y, z)`` (ours
``(x, y, z, w)``) and its ``qvel`` our ``v`` (the angular velocity in the body frame); a free joint's ``qpos``
is ``(p, w, x, y, z)`` and its ``qvel = (R v_b; w_b)``, the linear velocity in the world, then the angular
velocity in the body frame, for our ``(w_b; v_b)``. So ``nu = T v`` with ``T`` a permutation except the
free joints' ``R`` blocks, and ``T' v`` is ``R (w_b x v_b)`` on each free joint's linear rows:
:class:`MjcfCoordinates` has the interface of :class:`~._floating.FreeBase`, and the ``mujoco`` adapter's
quantities convert with it (``M = T^T M_p T``, ``tau = T^T ID_p(q, T v, T a + T' v)``, ...).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.mjcf import element_names
from ._common import PeerUnsupported, check_joints, require, strip_mesh_geometry
from ._floating import quaternion_matrix

__all__ = ["MjcfState", "MjcfCoordinates", "mjcf_model", "mujoco_conversion"]


def mjcf_model(mj, chain):
    """MuJoCo's compiled model of the chain's MJCF file (its path when it is one, else its text)."""
    if chain.source and Path(chain.source).is_file():
        return mj.MjModel.from_xml_path(str(chain.source))
    return mj.MjModel.from_xml_string(chain.mjcf_text)


class MjcfCoordinates:
    """The change of coordinates ``nu = T v`` between a chain read from MJCF and MuJoCo's model of the file."""

    def __init__(self, chain, model, ids) -> None:
        self.nv, self.n_peer = chain.nv, int(model.nv)
        self.blocks = []                       # (type, our q, our v, MuJoCo qpos adr, MuJoCo dof adr)
        for j, i in enumerate(ids):
            self.blocks.append((chain.joint_types[j], chain.q_index[j], chain.v_index[j], int(model.jnt_qposadr[i]),
                                int(model.jnt_dofadr[i])))
        self.T = np.zeros((self.n_peer, self.nv))
        for t, _, vi, _, da in self.blocks:
            k = {"floating": 6, "spherical": 3}.get(t, 1)
            self.T[da:da + k, vi:vi + k] = np.eye(k)
        self.free = [b for b in self.blocks if b[0] == "floating"]
        self._q = np.zeros(chain.nq)

    def qpos(self, q, out) -> None:
        """MuJoCo's ``qpos`` of our ``q`` (into ``out``)."""
        for t, qi, _, qa, _ in self.blocks:
            if t == "floating":
                out[qa:qa + 3] = q[qi:qi + 3]
                out[qa + 3], out[qa + 4:qa + 7] = q[qi + 6], q[qi + 3:qi + 6]
            elif t == "spherical":
                out[qa], out[qa + 1:qa + 4] = q[qi + 3], q[qi:qi + 3]
            else:
                out[qa] = q[qi]

    def at(self, q) -> MjcfCoordinates:
        """Set the state: each free joint's rotation enters ``T``."""
        self._q = np.asarray(q, dtype=float)
        for _, qi, vi, _, da in self.free:
            R = quaternion_matrix(self._q[qi + 3:qi + 7])
            self.T[da:da + 3, vi:vi + 3] = 0.0
            self.T[da:da + 3, vi + 3:vi + 6] = R          # linear velocity in the world from ours in the body
            self.T[da + 3:da + 6, vi:vi + 3] = np.eye(3)  # angular velocity in the body: the same
            self.T[da + 3:da + 6, vi + 3:vi + 6] = 0.0
        return self

    def rate(self, v) -> np.ndarray:
        out = np.zeros(self.n_peer)
        for _, qi, vi, _, da in self.free:
            R = quaternion_matrix(self._q[qi + 3:qi + 7])
            out[da:da + 3] = R @ np.cross(v[vi:vi + 3], v[vi + 3:vi + 6])
        return out

    def velocity(self, v) -> np.ndarray:
        return self.T @ np.asarray(v, dtype=float)

    def acceleration(self, v, a) -> np.ndarray:
        return self.T @ np.asarray(a, dtype=float) + self.rate(np.asarray(v, dtype=float))

    def from_acceleration(self, v, nu_dot) -> np.ndarray:
        return np.linalg.solve(self.T, np.asarray(nu_dot, dtype=float) - self.rate(np.asarray(v, dtype=float)))

    def force(self, f_peer) -> np.ndarray:
        return self.T.T @ np.asarray(f_peer, dtype=float)

    def force_to_peer(self, tau) -> np.ndarray:
        return np.linalg.solve(self.T.T, np.asarray(tau, dtype=float))

    def mass(self, M_peer) -> np.ndarray:
        return self.T.T @ np.asarray(M_peer, dtype=float) @ self.T

    def jacobian(self, J_peer) -> np.ndarray:
        return np.asarray(J_peer, dtype=float) @ self.T


class MjcfState:
    """The ``mujoco`` adapter's state for a chain read from MJCF (module docstring); the adapter's quantity
    functions take it as they take the URDF state (``base`` converts; None for hinges and slides only)."""

    def __init__(self, chain, peer: str) -> None:
        mj = require("mujoco", "mujoco")
        self.mj, self.chain = mj, chain
        if chain.has_mimic:
            raise PeerUnsupported(f"{peer} keeps both joints of a joint equality as degrees of freedom (a "
                                  "constraint): it has no dynamics in the coupled coordinates of mimic=True")
        model = mjcf_model(mj, chain)
        for arr in (model.dof_damping, model.dof_dampingpoly, model.dof_frictionloss, model.jnt_stiffness,
                    model.jnt_stiffnesspoly, model.body_gravcomp):
            arr[...] = 0.0
        if not chain.has_armature:
            model.dof_armature[...] = 0.0
        model.opt.density, model.opt.viscosity = 0.0, 0.0
        model.opt.wind[:] = 0.0
        model.opt.gravity[:] = np.asarray(chain.gravity, dtype=float)
        off = mj.mjtDisableBit
        model.opt.disableflags |= int(off.mjDSBL_CONSTRAINT) | int(off.mjDSBL_ACTUATION) | int(off.mjDSBL_SPRING) \
            | int(off.mjDSBL_DAMPER)
        model.opt.enableflags |= int(mj.mjtEnableBit.mjENBL_ENERGY)
        model.opt.integrator = int(mj.mjtIntegrator.mjINT_EULER)   # mjd_inverseFD refuses RK4; no quantity uses it
        self.model, self.data = model, mj.MjData(model)
        mj.mj_setConst(model, self.data)   # MuJoCo precomputes the M block of a "simple" body, armature included
        names = element_names("joint", [mj.mj_id2name(model, mj.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)])
        check_joints(chain, names, peer)
        if model.nv != chain.nv:
            raise ValueError(f"{peer} on robot {chain.name!r}: nv={model.nv} for nv={chain.nv}")
        ids = [names.index(n) for n in chain.joint_names]
        self.q_index = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
        self.v_index = np.array([model.jnt_dofadr[i] for i in ids], dtype=int)
        self.body = [int(model.jnt_bodyid[i]) for i in ids]
        scalar = all(t in ("revolute", "prismatic", "continuous") for t in chain.joint_types)
        self.base = None if scalar else MjcfCoordinates(chain, model, ids)
        self._M = np.zeros((model.nv, model.nv))
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        # mj_energyPos counts the bodies welded to the world (a constant): Pinocchio's zero leaves them out
        mj.mj_kinematics(model, self.data)
        static = [b for b in range(1, model.nbody)
                  if model.body_weldid[b] == 0 or model.body_mocapid[model.body_weldid[b]] >= 0]
        self.static_energy = -float(sum(model.body_mass[b] * (model.opt.gravity @ self.data.xipos[b]) for b in static))

    def set(self, q, v=None, *, applied=None) -> None:
        d = self.data
        if self.base is None:
            d.qpos[self.q_index] = q
            d.qvel[:] = 0.0
            if v is not None:
                d.qvel[self.v_index] = v
            d.qfrc_applied[:] = 0.0
            if applied is not None:
                d.qfrc_applied[self.v_index] = applied
            return
        base = self.base.at(q)
        base.qpos(np.asarray(q, dtype=float), d.qpos)
        d.qvel[:] = 0.0 if v is None else base.velocity(v)
        d.qfrc_applied[:] = 0.0 if applied is None else base.force_to_peer(applied)

    def from_peer(self, x) -> np.ndarray:
        return np.array(x)[self.v_index] if self.base is None else self.base.force(x)

    def space_jacobian(self, qb) -> np.ndarray:
        """``(6, nv)`` at one state: each joint's MuJoCo columns of its body's point at the world origin, ``J_p T``."""
        mj, m, d = self.mj, self.model, self.data
        self.set(qb)
        mj.mj_fwdPosition(m, d)
        J = np.zeros((6, m.nv))
        origin = np.zeros(3)
        for j, body in enumerate(self.body):
            mj.mj_jac(m, d, self._jacp, self._jacr, origin, body)
            k = self.chain.joint_nv[j]
            cols = slice(self.v_index[j], self.v_index[j] + k)
            J[:3, cols], J[3:, cols] = self._jacr[:, cols], self._jacp[:, cols]
        if self.base is None:
            return J[:, self.v_index]
        return self.base.jacobian(J)


def mujoco_conversion(urdf_chain, out) -> Path:
    """Convert the chain's URDF with MuJoCo's URDF compiler and ``mj_saveLastXML`` into ``out``; returns ``out``."""
    mj = require("mujoco", "mujoco")
    model = mj.MjModel.from_xml_string(strip_mesh_geometry(urdf_chain.urdf_text))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    mj.mj_saveLastXML(str(out), model)
    return out
