"""PyBullet (PyPI ``pybullet``) as a phasescrew implementation.

Model: a ``pybullet.connect(pybullet.DIRECT)`` client of its own per chain
(:func:`prepare`), ``loadURDF(file, useFixedBase=True,
flags=URDF_USE_INERTIA_FROM_FILE)`` of the chain's URDF written to a
temporary file (PyBullet loads URDF from files only), with the base at the
origin and the identity orientation. ``URDF_USE_INERTIA_FROM_FILE`` is
PyBullet's documented switch for "use the ``<inertia>`` of the URDF":
without it PyBullet recomputes every link's rotational inertia from its
mass and its collision shapes (a choice of the loader that this adapter
does not want to measure as "dynamics"; ``PYBULLET_FLAGS`` names it).
The mesh ``<visual>``/``<collision>`` elements are removed first (PyBullet
tries to open the mesh files); nothing else is changed. With
``useFixedBase`` the root link is fixed to the world; its frame is the
world frame. Gravity is the chain's (``setGravity``). Damping is zeroed
on every link (``changeDynamics(jointDamping=0, linearDamping=0,
angularDamping=0)``; PyBullet's inverse dynamics and mass matrix do not
use damping or friction anyway; it has no armature). PyBullet keeps links
joined by fixed joints as links of their own (its ``JOINT_FIXED``
joints, no degree of freedom); the moving joints are matched by name
(``getJointInfo``: name, ``qIndex``, ``uIndex``). The continuous joints are
revolute joints in PyBullet.

Quantities (PyBullet's calls take the full list of moving-joint
positions, velocities and accelerations, in its ``uIndex`` order):

* ``mass_matrix``: ``calculateMassMatrix(body, q)``.
* ``inverse_dynamics``: ``calculateInverseDynamics(body, q, v, a)``.
* ``bias_force``: ``calculateInverseDynamics(body, q, v, 0)``.
* ``gravity_torque``: ``calculateInverseDynamics(body, q, 0, 0)``.
* ``forward_dynamics``: ``solve(M, tau - bias)`` from PyBullet's own
  ``calculateMassMatrix`` and ``calculateInverseDynamics(q, v, 0)``:
  PyBullet has no forward-dynamics call (``stepSimulation`` integrates a
  time step with contacts and limits).
* ``space_jacobian``: per joint ``j``, ``calculateJacobian(body, link,
  localPosition, q, 0, 0)`` for ``j``'s child link, after ``resetJointState``
  to ``q``; the columns are ``(angular; linear)`` stacked. PyBullet's
  documentation says only that ``localPosition`` is "in the link frame";
  measured here (the point whose Jacobian it returns, solved from the
  columns, on panda), it is an offset from the URDF link origin
  (``getLinkState(...)[4]``) along the axes of the link's *inertial*
  frame (``getLinkState(...)[1]``), so the world origin is
  ``R_inertial^T (0 - p_link)``. ``getLinkState`` returns single-precision
  values (every coordinate is a float32), which limits this Jacobian to
  about 1e-7 relative.

No energies (PyBullet has none) and no ``coriolis_matrix``.

**Free base** (a chain loaded with ``floating_base=True``): ``loadURDF(...,
useFixedBase=False)``. PyBullet documents no floating-base convention for
these calls; its source does (``PhysicsServerCommandProcessor``,
Bullet's ``btInverseDynamics``), and the adapter follows it:

* the base frame ``F`` is the root link's *inertial* frame (PyBullet's base
  is the centre-of-mass frame; its pose in the root link frame is
  ``getDynamicsInfo(body, -1)[3:5]``);
* ``calculateMassMatrix(body, joint positions)`` has ``6 + n`` rows: the base
  rows first, computed with the base at the identity pose (only the joint
  positions are passed), in ``btInverseDynamics``' floating-joint
  coordinates ``(w; v)``: ``F``'s angular velocity and the velocity of its
  origin, both in ``F`` -- a body twist, so this M does not depend on the
  base pose;
* ``calculateInverseDynamics(body, q, u, du)`` with ``q = (position of F,
  quaternion xyzw of F, joints)``, ``u = (w; v)`` as above and ``du = (w';
  v' + w x v)`` (``btInverseDynamics`` takes the *classical* acceleration of
  ``F``'s origin in ``F``); it returns ``(f; n; joint torques)`` -- the base
  force before the torque (PyBullet swaps the order on output only).

So ``nu_b = X v_b`` (components ``w_body, v_body`` of
:class:`~phasescrew.peers._floating.FreeBase` with ``F``'s offset, and the
classical acceleration term ``w_F x v_F``): ``mass_matrix`` ``T^T M_p T``;
``gravity_torque``, ``bias_force`` and ``inverse_dynamics`` ``T^T`` of
``calculateInverseDynamics`` at ``du = T a + T' v`` (``a = 0``; and ``v = 0``
for gravity), its output reordered to ``(n; f)``; ``forward_dynamics``
``solve(M, tau - h)`` from those; ``space_jacobian``: with the base reset to
the identity pose, ``calculateJacobian`` at the point of each link at the
origin (base columns included), moved to the state's ``F`` pose and times
``T``. PyBullet's URDF importer makes a base of zero mass static whatever
``useFixedBase`` says (``isFixedBase = (mass == 0)``): a root link without
mass is :class:`PeerUnsupported`. The quaternion is passed as PyBullet's API takes it: PyBullet turns it
into Euler angles (``getEulerZYX``) for ``btInverseDynamics``, whose floating
joint composes them in another order -- see the project's findings; the
adapter does not correct that. Mimic-coupled chains and planar or floating
joints inside the tree are :class:`PeerUnsupported`
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import os
import tempfile

import numpy as np

from ._common import PeerUnsupported, check_joints, per_state, require, strip_mesh_geometry
from ._common import peer_version as _installed
from ._floating import FreeBase, origin_twist, quaternion_matrix, require_floating_support

PEER = "pybullet"
PACKAGE = "pybullet"
batched = True

#: What PyBullet 3.2.7 is known to do with a URDF (catalogue id -> the behaviour), evidence for the diagnosis
#: (:mod:`phasescrew.diagnosis.evidence`); shown on minimal URDFs in the peer findings.
KNOWN_BEHAVIOURS = {
    "inertia_zeroed": "its URDF importer zeroes a rotational inertia whose principal moments break the triangle "
                      "inequality (it prints \"Bad inertia tensor properties, setting inertia to zero for link\")",
    "missing_inertial": "its URDF importer gives a link without <inertial> 1 kg and unit inertia at the link origin",
    "precision": "its link poses (getLinkState, used for the Jacobian) are single precision",
}

#: ``loadURDF`` flags: take the rotational inertia from the URDF, not from the collision shapes.
PYBULLET_FLAGS = ("URDF_USE_INERTIA_FROM_FILE",)

__all__ = ["PEER", "PACKAGE", "batched", "KNOWN_BEHAVIOURS",
           "peer_version", "prepare", "PybulletState", "PYBULLET_FLAGS", "mass_matrix",
           "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics", "space_jacobian"]


def peer_version() -> str:
    """The installed ``pybullet`` distribution's version (raises ImportError when it is missing)."""
    return _installed(PACKAGE, "pybullet")


class PybulletState:
    """A DIRECT PyBullet client holding one fixed-base body of the chain, and the joint maps."""

    #: PyBullet's link index of each link name (-1: the base), built by the first frame quantity
    frame_links: dict[str, int] | None = None

    def __init__(self, chain) -> None:
        pb = require("pybullet", "pybullet")
        self.pb = pb
        self.chain = chain
        self.client = pb.connect(pb.DIRECT)
        try:
            self._load(chain)
        except BaseException:
            pb.disconnect(physicsClientId=self.client)
            raise

    def _load(self, chain) -> None:
        pb, cid = self.pb, self.client
        free = require_floating_support(chain, PEER, floating="useFixedBase=False")
        flags = 0
        for name in PYBULLET_FLAGS:
            flags |= getattr(pb, name)
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix="phasescrew-pybullet-")
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(strip_mesh_geometry(chain.urdf_text))
            self.body = pb.loadURDF(path, basePosition=[0, 0, 0], baseOrientation=[0, 0, 0, 1],
                                    useFixedBase=not free, flags=flags, physicsClientId=cid)
        finally:
            os.unlink(path)
        pb.setGravity(*map(float, chain.gravity), physicsClientId=cid)
        info = [pb.getJointInfo(self.body, i, physicsClientId=cid) for i in range(pb.getNumJoints(self.body, physicsClientId=cid))]
        for link in range(-1, len(info)):
            pb.changeDynamics(self.body, link, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0,
                              physicsClientId=cid)
        moving = [i for i in info if i[2] != pb.JOINT_FIXED]
        check_joints(chain, [i[1].decode() for i in moving], PEER, free_root=free)
        names = chain.joint_names[1:] if free else chain.joint_names
        self.ndof = len(moving)
        by_name = {i[1].decode(): i for i in moving}
        u_order = sorted(i[4] for i in moving)           # uIndex of each moving joint
        self.v_index = np.array([u_order.index(by_name[n][4]) for n in names], dtype=int)
        self.joint_index = [by_name[n][0] for n in names]   # PyBullet joint = its child link
        self.base = None
        if free:
            info = pb.getDynamicsInfo(self.body, -1, physicsClientId=cid)
            if info[0] == 0.0:
                raise PeerUnsupported(
                    "PyBullet makes a base of zero mass static whatever useFixedBase says (its URDF importer: "
                    f"isFixedBase = (mass == 0)); the root link {pb.getBodyInfo(self.body, physicsClientId=cid)[0].decode()!r} "
                    "has no mass, so PyBullet cannot float it")
            offset = np.eye(4)                             # the base (inertial) frame in the root link frame
            offset[:3, :3] = quaternion_matrix(info[4])
            offset[:3, 3] = info[3]
            self.base = FreeBase(chain, ("w_body", "v_body"), range(6), 6 + self.v_index, 6 + self.ndof,
                                 offset=offset, classical=True)

    def to_peer(self, x) -> list[float]:
        out = np.zeros(self.ndof)
        out[self.v_index] = x
        return out.tolist()

    def from_peer(self, x) -> np.ndarray:
        return np.asarray(x, dtype=float)[self.v_index]

    def close(self) -> None:
        """Disconnect the PyBullet client (also done when the state is garbage-collected)."""
        if getattr(self, "client", None) is not None:
            try:
                self.pb.disconnect(physicsClientId=self.client)
            except Exception:  # noqa: BLE001 - already gone at interpreter exit
                pass
            self.client = None

    def __del__(self) -> None:
        self.close()


def prepare(chain) -> PybulletState:
    """Load the chain's URDF into a PyBullet client once; the state is passed back to every function."""
    return PybulletState(chain)


def _mass(state, qb):
    n = state.chain.dof
    if state.base is not None:
        base = state.base.at(qb)
        M = np.asarray(state.pb.calculateMassMatrix(state.body, state.to_peer(base.joints_q(qb)),
                                                    physicsClientId=state.client))
        return base.mass(M.reshape(6 + state.ndof, 6 + state.ndof))
    M = np.asarray(state.pb.calculateMassMatrix(state.body, state.to_peer(qb), physicsClientId=state.client))
    return M.reshape(state.ndof, state.ndof)[np.ix_(state.v_index, state.v_index)].reshape(n, n)


def _rnea_free(state, qb, vb, ab):
    base = state.base.at(qb)
    zero = np.zeros(state.chain.nv)
    vb = zero if vb is None else vb
    q = [*base.pF, *base.quat_F(), *state.to_peer(base.joints_q(qb))]
    u, du = base.velocity(vb), base.acceleration(vb, zero if ab is None else ab)
    out = np.asarray(state.pb.calculateInverseDynamics(state.body, q, u.tolist(), du.tolist(),
                                                       physicsClientId=state.client), dtype=float)
    return base.force(np.r_[out[3:6], out[0:3], out[6:]])        # PyBullet's (f; n; joints) -> (n; f; joints)


def _rnea(state, qb, vb, ab):
    if state.base is not None:
        return _rnea_free(state, qb, vb, ab)
    zero = np.zeros(state.chain.dof)
    tau = state.pb.calculateInverseDynamics(
        state.body, state.to_peer(qb), state.to_peer(zero if vb is None else vb),
        state.to_peer(zero if ab is None else ab), physicsClientId=state.client)
    return state.from_peer(tau)


@per_state
def mass_matrix(state: PybulletState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``calculateMassMatrix``."""
    return _mass(state, q)


@per_state
def gravity_torque(state: PybulletState, q) -> np.ndarray:
    """``(B, dof)``: ``calculateInverseDynamics(q, 0, 0)``."""
    return _rnea(state, q, None, None)


@per_state
def bias_force(state: PybulletState, q, v) -> np.ndarray:
    """``(B, dof)``: ``calculateInverseDynamics(q, v, 0)``."""
    return _rnea(state, q, v, None)


@per_state
def inverse_dynamics(state: PybulletState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``calculateInverseDynamics(q, v, a)``."""
    return _rnea(state, q, v, a)


@per_state
def forward_dynamics(state: PybulletState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``M^-1 (tau - bias)`` from PyBullet's mass matrix and inverse dynamics."""
    return np.linalg.solve(_mass(state, q), tau - _rnea(state, q, v, None))


@per_state
def space_jacobian(state: PybulletState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, ``calculateJacobian`` of its child link at the world origin."""
    n = state.chain.dof
    pb, cid, body = state.pb, state.client, state.body
    free = state.base is not None
    zero = state.to_peer(np.zeros(n - 6 * free))

    def column_block(link, qp):
        """``calculateJacobian`` of the point of ``link`` at the origin (PyBullet's base columns first), (w; v)."""
        ls = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)
        R = np.asarray(pb.getMatrixFromQuaternion(ls[1])).reshape(3, 3)     # inertial frame's axes
        local = (-R.T @ np.asarray(ls[4])).tolist()    # from the URDF link origin to the world origin
        lin, ang = pb.calculateJacobian(body, link, local, qp, zero, zero, physicsClientId=cid)
        return np.vstack([np.asarray(ang), np.asarray(lin)])

    joints = q
    if state.base is not None:
        base = state.base.at(q)
        joints = base.joints_q(q)
        pb.resetBasePositionAndOrientation(body, [0, 0, 0], [0, 0, 0, 1], physicsClientId=cid)
    for name_index, value in zip(state.joint_index, joints):
        pb.resetJointState(body, name_index, float(value), 0.0, physicsClientId=cid)
    qp = state.to_peer(joints)
    J = np.empty((6, n))
    for j, link in enumerate(state.joint_index):
        if state.base is not None:      # the base at the identity: the world origin is F's; move to the state's F
            col = state.base.v_joints[j]
            J[:, col] = (origin_twist(base.pose_F()) @ state.base.jacobian(column_block(link, qp)))[:, col]
            continue
        J[:, j] = column_block(link, qp)[:, state.v_index[j]]
    if state.base is not None:
        lin, ang = pb.calculateJacobian(body, -1, [0, 0, 0], qp, zero, zero, physicsClientId=cid)
        J[:, :6] = (origin_twist(base.pose_F()) @ state.base.jacobian(np.vstack([ang, lin])))[:, :6]
    return J


# --------------------------------------------------------------------------- frames

from .pybullet_frames import frame_jacobian, frame_poses  # noqa: E402

__all__ += ["frame_poses", "frame_jacobian"]
