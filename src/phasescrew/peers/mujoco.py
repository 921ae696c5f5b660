"""MuJoCo (PyPI ``mujoco``) as a phasescrew implementation.

Model: ``mujoco.MjModel.from_xml_string(urdf)`` — MuJoCo's own URDF
compiler, with its URDF defaults (``fusestatic``: links joined by fixed
joints are fused into their parent body; ``discardvisual``;
``inertiafromgeom="auto"``: a link's ``<inertial>`` is used when present),
once per chain in :func:`prepare`. The URDF's mesh ``<visual>``/``<collision>``
elements are removed first (MuJoCo opens mesh files while compiling);
nothing else is changed. MuJoCo's URDF compiler places the root link in the
world body at the identity (a root without joint is fused into the world),
so the root link's frame is MuJoCo's world frame. Gravity is the chain's
(``model.opt.gravity``). Zeroed on the compiled model: ``dof_armature``,
``dof_damping``, ``dof_dampingpoly``, ``dof_frictionloss``, ``jnt_stiffness``,
``jnt_stiffnesspoly`` (the compiler reads ``<dynamics damping friction>``);
constraints are disabled (``mjDSBL_CONSTRAINT``: joint limits, contacts of
primitive geoms, and the equality that MuJoCo makes of a ``<mimic>``), so
that ``qacc`` and ``qfrc_inverse`` are the unconstrained dynamics.
``mjENBL_ENERGY`` is set for the energies. Joints are matched by name
(``mj_name2id(..., mjOBJ_JOINT, name)``, then ``jnt_qposadr`` and
``jnt_dofadr``); URDF continuous joints are hinges.

Quantities, one ``MjData`` reused, per state ``qpos``/``qvel`` set and:

* ``mass_matrix``: ``mj_fwdPosition`` then ``mj_fullM(model, data, M)``
  (MuJoCo 4 has no ``MjData.qM``; ``mj_fullM`` expands the sparse M).
* ``gravity_torque``: ``data.qfrc_bias`` after ``mj_forward`` at ``qvel = 0``.
* ``bias_force``: ``data.qfrc_bias`` after ``mj_forward`` (``C(q, v) v + g(q)``).
* ``inverse_dynamics``: ``data.qfrc_inverse`` after ``mj_inverse`` with
  ``qacc = a`` (``M a + qfrc_bias - qfrc_passive``; passive forces are zero).
* ``forward_dynamics``: ``data.qacc`` after ``mj_forward`` with
  ``qfrc_applied = tau``.
* ``kinetic_energy``, ``potential_energy``: ``data.energy[1]``, ``data.energy[0]``
  after ``mj_forward`` with ``mjENBL_ENERGY`` (``mj_energyPos`` sums
  ``-m g . c`` over the bodies, not the world body: the fused root link is
  part of the world, so the zero is Pinocchio's; spring energy is zero).
* ``space_jacobian``: column ``j`` of ``mj_jac(model, data, jacp, jacr,
  point=(0, 0, 0), body)`` for joint ``j``'s body: the Jacobian of the point
  of that body at the world origin, ``jacr`` the angular rows, ``jacp`` the
  linear ones, stacked ``(w; v)``.

No ``coriolis_matrix``: MuJoCo gives only ``C(q, v) v``.

**MJCF** (a chain read by :func:`phasescrew.load_mjcf`): MuJoCo reads the file itself, and its joints,
ball and free joints included, are converted by :mod:`.mujoco_mjcf` (the derivatives for hinges and slides
only).

**Free base** (a chain loaded with ``floating_base=True``): the URDF is read
into an ``MjSpec`` (``mujoco.MjSpec.from_string``, the same URDF compiler),
the root link's body gets MuJoCo's free joint (``body.add_freejoint()``,
named ``root_joint``; documented as the free joint of a body "at the body
frame origin") and the spec is compiled (``spec.compile()``): the root
link is then a moving body instead of being fused into the world. MuJoCo's
free joint: ``qpos = (x, y, z, qw, qx, qy, qz)`` -- the body frame's
position in the world and its quaternion, ``wxyz`` -- and ``qvel = (v; w)``:
the linear velocity of the body frame's origin *in the world frame*, then
the angular velocity *in the body frame*; generalized forces the dual
(force in the world, torque about the origin in the body frame). So
``nu_b = (R v; w)`` (components ``v_world, w_body`` of
:class:`~phasescrew.peers._floating.FreeBase`), and MuJoCo's ``qacc`` has
the extra term ``(R (w x v); 0)``. Converted by ``T``: ``mass_matrix``
``T^T mj_fullM T``; ``gravity_torque`` ``T^T qfrc_bias`` at zero velocity;
``bias_force`` and ``inverse_dynamics`` ``T^T qfrc_inverse`` after
``mj_inverse`` with ``qacc = T a + T' v`` (``a = 0`` for the bias);
``forward_dynamics`` ``T^-1 (qacc - T' v)`` after ``mj_forward`` with
``qfrc_applied = T^-T tau``; the energies as for a fixed base (the root
body is a body now, so ``mj_energyPos`` counts it: Pinocchio's zero for a
free base); ``space_jacobian`` ``[jacr; jacp] T`` (the base's columns from
the root body). Mimic-coupled chains and planar or floating joints inside
the tree are :class:`PeerUnsupported`
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, check_joints, per_state, require, strip_mesh_geometry
from ._common import peer_version as _installed
from ._floating import FreeBase, require_floating_support
from .mujoco_mjcf import MjcfState

PEER = "mujoco"
PACKAGE = "mujoco"
#: MuJoCo computes in double precision (``mjtNum`` is ``double``): its users get float64 values.
DTYPE = "float64"
batched = True
#: The robot files the adapter reads: URDF (MuJoCo's URDF compiler) and MJCF (natively, :mod:`.mujoco_mjcf`).
formats = ("urdf", "mjcf")

__all__ = ["PEER", "PACKAGE", "batched", "formats", "peer_version", "prepare", "MujocoState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "potential_energy",
           "space_jacobian"]


def peer_version() -> str:
    """The installed ``mujoco`` version (raises ImportError when MuJoCo is missing)."""
    return _installed(PACKAGE, "mujoco")


class MujocoState:
    """A compiled ``MjModel`` of one chain, one ``MjData`` and the joint index maps."""

    def __init__(self, chain) -> None:
        mj = require("mujoco", "mujoco")
        self.mj = mj
        self.chain = chain
        free = require_floating_support(chain, PEER, floating="free joint")
        if free:
            spec = mj.MjSpec.from_string(strip_mesh_geometry(chain.urdf_text))
            root = spec.worldbody.first_body()
            if root is None:
                raise ValueError(f"mujoco on robot {chain.name!r}: its URDF compiler put no body under the world "
                                 "to give the free joint")
            root.add_freejoint().name = chain.joint_names[0]
            model = spec.compile()
        else:
            model = mj.MjModel.from_xml_string(strip_mesh_geometry(chain.urdf_text))
        for arr in (model.dof_armature, model.dof_damping, model.dof_dampingpoly, model.dof_frictionloss,
                    model.jnt_stiffness, model.jnt_stiffnesspoly):
            arr[...] = 0.0
        model.opt.gravity[:] = np.asarray(chain.gravity, dtype=float)
        model.opt.disableflags |= int(mj.mjtDisableBit.mjDSBL_CONSTRAINT)
        model.opt.enableflags |= int(mj.mjtEnableBit.mjENBL_ENERGY)
        self.model = model
        self.data = mj.MjData(model)
        names = [mj.mj_id2name(model, mj.mjtObj.mjOBJ_JOINT, i) for i in range(model.njnt)]
        check_joints(chain, names, PEER)
        if model.nv != chain.nv or model.nq != chain.nq:
            raise ValueError(f"mujoco on robot {chain.name!r}: nq={model.nq}, nv={model.nv} for "
                             f"nq={chain.nq}, nv={chain.nv}")
        ids = [mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, n) for n in chain.joint_names[int(free):]]
        self.q_index = np.array([model.jnt_qposadr[i] for i in ids], dtype=int)
        self.v_index = np.array([model.jnt_dofadr[i] for i in ids], dtype=int)
        self.body = [int(model.jnt_bodyid[i]) for i in ids]
        self.base = None
        if free:
            i = mj.mj_name2id(model, mj.mjtObj.mjOBJ_JOINT, chain.joint_names[0])
            self.base_q, vs = int(model.jnt_qposadr[i]), int(model.jnt_dofadr[i])
            self.root_body = int(model.jnt_bodyid[i])
            self.base = FreeBase(chain, ("v_world", "w_body"), range(vs, vs + 6), self.v_index, model.nv)
        self._M = np.zeros((model.nv, model.nv))
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self.static_energy = 0.0          # MuJoCo's URDF compiler fuses the bodies fixed to the world into it

    @property
    def free_base(self) -> FreeBase:
        """The chain's free base (``floating_base=True``): asked for only where the chain has one."""
        if self.base is None:
            raise ValueError(f"{PEER}: robot {self.chain.name!r} has no free base")
        return self.base

    def set(self, q, v=None, *, applied=None) -> None:
        d = self.data
        if self.base is not None:
            base = self.base.at(q)
            d.qpos[self.base_q:self.base_q + 3] = base.p
            d.qpos[self.base_q + 3:self.base_q + 7] = (base.quat[3], *base.quat[:3])     # MuJoCo: w, x, y, z
            d.qpos[self.q_index] = base.joints_q(q)
            d.qvel[:] = 0.0 if v is None else base.velocity(v)
            d.qfrc_applied[:] = 0.0 if applied is None else base.force_to_peer(applied)
            return
        d.qpos[self.q_index] = q
        d.qvel[:] = 0.0
        if v is not None:
            d.qvel[self.v_index] = v
        d.qfrc_applied[:] = 0.0
        if applied is not None:
            d.qfrc_applied[self.v_index] = applied

    def from_peer(self, x) -> np.ndarray:
        return np.array(x)[self.v_index] if self.base is None else self.base.force(x)

    def frame_body(self, name: str) -> int:
        """The MuJoCo body whose frame is the chain's frame ``name``: the body of that URDF link (the world body
        for a fixed root link); a :class:`~._common.PeerUnsupported` for a link fused into its parent."""
        mj, chain = self.mj, self.chain
        link = chain.frame_names[chain.frame_index(name)]
        b = mj.mj_name2id(self.model, mj.mjtObj.mjOBJ_BODY, link)
        if b >= 0:
            return int(b)
        if link == chain.frame_names[0] and self.base is None:
            return 0                                # a fixed root link is MuJoCo's world body
        raise PeerUnsupported(f"mujoco's URDF compiler fused link {link!r} into its parent body (fusestatic): it "
                              "has no body, so no frame of its own")


def prepare(chain) -> MujocoState | MjcfState:
    """Compile the chain's URDF (or read its MJCF file natively: :mod:`.mujoco_mjcf`) with MuJoCo once; the
    state is passed back to every function."""
    if chain.source_format == "mjcf":
        return MjcfState(chain, PEER)
    return MujocoState(chain)


@per_state
def mass_matrix(state: MujocoState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``mj_fullM`` after ``mj_fwdPosition`` (free base: ``T^T M_p T``)."""
    state.set(q)
    state.mj.mj_fwdPosition(state.model, state.data)
    state.mj.mj_fullM(state.model, state.data, state._M)
    return state._M[np.ix_(state.v_index, state.v_index)] if state.base is None else state.base.mass(state._M)


def _bias(state, q, v):
    state.set(q, v)
    state.mj.mj_forward(state.model, state.data)
    return state.from_peer(state.data.qfrc_bias)


@per_state
def gravity_torque(state: MujocoState, q) -> np.ndarray:
    """``(B, dof)``: ``qfrc_bias`` at zero velocity."""
    return _bias(state, q, None)


@per_state
def bias_force(state: MujocoState, q, v) -> np.ndarray:
    """``(B, dof)``: ``qfrc_bias`` = ``C(q, v) v + g(q)`` (free base: ``qfrc_inverse`` at our zero acceleration)."""
    if state.base is not None:
        return inverse_dynamics.one(state, q, v, np.zeros_like(v))
    return _bias(state, q, v)


@per_state
def inverse_dynamics(state: MujocoState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``qfrc_inverse`` after ``mj_inverse`` with ``qacc = a``."""
    state.set(q, v)
    if state.base is None:
        state.data.qacc[:] = 0.0
        state.data.qacc[state.v_index] = a
    else:
        state.data.qacc[:] = state.base.acceleration(v, a)
    state.mj.mj_inverse(state.model, state.data)
    return state.from_peer(state.data.qfrc_inverse)


@per_state
def forward_dynamics(state: MujocoState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``qacc`` after ``mj_forward`` with ``qfrc_applied = tau`` (constraints disabled)."""
    state.set(q, v, applied=tau)
    state.mj.mj_forward(state.model, state.data)
    if state.base is None:
        return np.array(state.data.qacc)[state.v_index]
    return state.base.from_acceleration(v, state.data.qacc)


def _energy(state, q, v, k):
    state.set(q, v)
    state.mj.mj_forward(state.model, state.data)
    return state.data.energy[k] - (state.static_energy if k == 0 else 0.0)


@per_state
def kinetic_energy(state: MujocoState, q, v) -> np.ndarray:
    """``(B,)``: ``data.energy[1]``."""
    return _energy(state, q, v, 1)


@per_state
def potential_energy(state: MujocoState, q) -> np.ndarray:
    """``(B,)``: ``data.energy[0]`` (gravity; springs are zeroed), less the bodies welded to the world (MJCF)."""
    return _energy(state, q, None, 0)


@per_state
def space_jacobian(state: MujocoState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, ``mj_jac`` of its body's point at the world origin."""
    if isinstance(state, MjcfState):
        return state.space_jacobian(q)
    origin = np.zeros(3)
    free = state.base is not None
    state.set(q)
    state.mj.mj_fwdPosition(state.model, state.data)
    J = np.empty((6, state.chain.dof))
    for j, body in enumerate(state.body):
        state.mj.mj_jac(state.model, state.data, state._jacp, state._jacr, origin, body)
        col = state.base.v_joints[j] if state.base is not None else j
        J[:3, col] = state._jacr[:, state.v_index[j]]
        J[3:, col] = state._jacp[:, state.v_index[j]]
    if free:
        state.mj.mj_jac(state.model, state.data, state._jacp, state._jacr, origin, state.root_body)
        J[:, :6] = state.free_base.jacobian(np.vstack([state._jacr, state._jacp]))[:, :6]
    return J


# --------------------------------------------------------------------------- derivatives (CONTRACTS.md names)
#
# MuJoCo's own derivatives of the inverse dynamics: ``mujoco.mjd_inverseFD(model, data, eps, False, DfDq, DfDv,
# DfDa, None, None, None, None)`` at ``qpos = q, qvel = v, qacc = a`` -- finite differences (forward, step
# ``eps``) computed by MuJoCo itself, its matrices transposed (``DfDq[i, j] = d qfrc_inverse_j / d q_i``), so
# ``dtau_dq = DfDq.T`` and ``dtau_dv = DfDv.T``. Fixed-base chains only here (a free base would need its
# velocity representation converted column by column).

#: How this adapter's derivative quantities are computed (judged against the band their step allows).
derivative_method = "finite_difference"
#: The step MuJoCo's finite differences take (its documented default scale for mjd_inverseFD).
DERIVATIVE_EPS = 1e-6
#: What the harness judges the finite differences by (their band: forward differences of this step).
derivative_step = DERIVATIVE_EPS
derivative_scheme = "forward"


def _inverse_fd(state: MujocoState, q, v, a) -> tuple[np.ndarray, np.ndarray]:
    """``(dtau_dq, dtau_dv)`` of one state: ``mjd_inverseFD``'s matrices, transposed, at ``(q, v, a)``."""
    if state.base is not None:
        raise NotImplementedError("mujoco: the derivatives are adapted for fixed-base chains only")
    nv = state.model.nv
    ix = np.ix_(state.v_index, state.v_index)
    DfDq, DfDv, DfDa = np.zeros((nv, nv)), np.zeros((nv, nv)), np.zeros((nv, nv))
    state.set(q, v)
    state.data.qacc[:] = 0.0
    state.data.qacc[state.v_index] = a
    state.mj.mj_inverse(state.model, state.data)
    state.mj.mjd_inverseFD(state.model, state.data, DERIVATIVE_EPS, False, DfDq, DfDv, DfDa, None, None, None, None)
    return DfDq.T[ix], DfDv.T[ix]


@per_state
def dtau_dq(state: MujocoState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``DfDq.T`` of ``mjd_inverseFD`` (MuJoCo's finite differences)."""
    return _inverse_fd(state, q, v, a)[0]


@per_state
def dtau_dv(state: MujocoState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``DfDv.T`` of ``mjd_inverseFD`` (MuJoCo's finite differences)."""
    return _inverse_fd(state, q, v, a)[1]


# --------------------------------------------------------------------------- frames and the centre of mass

from .mujoco_frames import (center_of_mass, com_jacobian, frame_acceleration, frame_jacobian,  # noqa: E402
                            frame_jacobian_dot_v, frame_poses, frame_velocity)

__all__ += ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
            "center_of_mass", "com_jacobian"]
