"""Drake (PyPI ``drake``, ``pydrake.multibody``) as a phasescrew implementation.

Model: ``Parser(plant).AddModelsFromString(urdf, "urdf")`` into a
continuous-time ``MultibodyPlant(time_step=0)``, once per chain in
:func:`prepare`. The URDF's mesh ``<visual>``/``<collision>`` elements are
removed first (Drake resolves and opens ``package://`` meshes at parse
time); nothing else is changed. The root link's frame is welded to the world
at the identity (``plant.WeldFrames(world_frame, root_frame)``); a root link
named ``world`` *is* Drake's world body, so nothing is welded then. Gravity
is the chain's (``mutable_gravity_field().set_gravity_vector``). Joint
damping is zeroed (``joint.set_default_damping_vector(0)``) and so are the
actuators' rotor inertia and gear ratio (reflected inertia) — Drake's URDF
parser reads ``<dynamics damping>`` and ``drake:rotor_inertia``; friction
and joint limits play no role in a continuous plant's dynamics. Joints are
matched by name (``plant.GetJointByName``); each has one velocity
(``velocity_start()``) and one position (``position_start()``), continuous
joints included (Drake models them as revolute joints without limits).

Quantities, one ``context`` per state (``plant.SetPositions``/``SetVelocities``):

* ``mass_matrix``: ``plant.CalcMassMatrix(context)``.
* ``gravity_torque``: ``-plant.CalcGravityGeneralizedForces(context)``. Drake
  returns the generalized *applied* force of gravity, ``tau_g`` in
  ``M v' + C v = tau_g + ...``; phasescrew's ``g`` is on the other side
  (``M v' + C v + g = tau``), hence the sign.
* ``bias_force``: ``plant.CalcBiasTerm(context)`` (``C(q, v) v``, no gravity)
  ``- CalcGravityGeneralizedForces``.
* ``inverse_dynamics``: ``plant.CalcInverseDynamics(context, a, forces)``
  with ``forces`` from ``plant.CalcForceElementsContribution(context,
  forces)`` — gravity is a force element, and Drake's inverse dynamics
  subtracts the applied forces it is given (``M a + C v - tau_app``).
* ``forward_dynamics``: ``plant.CalcTimeDerivatives(context, derivatives)``
  with ``tau`` on ``get_applied_generalized_force_input_port()``; the
  velocity part of the state derivative is ``v' = M^-1 (tau - C v - g)``.
* ``kinetic_energy``: ``plant.CalcKineticEnergy(context)``.
* ``potential_energy``: ``plant.CalcPotentialEnergy(context)`` minus the
  constant gravitational energy ``-m g . c`` of the bodies welded to the
  world (Drake counts every body but the world; Pinocchio's zero leaves
  out the bodies fixed to the root), computed from Drake's own
  ``body.default_mass()``, ``body.default_com()`` and
  ``plant.EvalBodyPoseInWorld`` once in :func:`prepare`.
* ``space_jacobian``: column ``j`` of
  ``plant.CalcJacobianSpatialVelocity(context, JacobianWrtVariable.kV,
  child_body_frame, p_BoWo_B, world_frame, world_frame)`` for joint ``j``'s
  child body ``B``, at the point ``Bp`` of ``B`` that coincides with the
  world origin (``p_BoWo_B = X_WB^-1 * 0``); Drake's rows are
  ``(angular; translational)``, i.e. already ``(w; v)``.

No ``coriolis_matrix``: Drake gives only ``C(q, v) v``.

**Free base** (a chain loaded with ``floating_base=True``): the root link is
not welded; ``Finalize`` gives the free body Drake's default floating joint,
a ``QuaternionFloatingJoint`` between the world and the root link's body
frame (the URDF link frame). Drake's documentation of that joint: ``q =
(qw, qx, qy, qz, x, y, z)`` -- the quaternion ``wxyz`` of ``R_WB`` then the
position of ``B``'s origin in the world -- and ``v = (w_WB; v_WB)``, the
angular velocity and the velocity of ``B``'s origin, *expressed in the
world*; generalized forces the dual (torque about ``B``'s origin and force,
in the world). So ``nu_b = diag(R, R) v_b`` (components ``w_world,
v_world`` of :class:`~phasescrew.peers._floating.FreeBase`), Drake's
``v'`` has the extra term ``(0; R (w x v))``, and every quantity is converted
by ``T`` (``M = T^T M_p T``; forces ``T^T``): ``mass_matrix`` from
``CalcMassMatrix``; ``gravity_torque`` ``-T^T CalcGravityGeneralizedForces``;
``bias_force`` and ``inverse_dynamics`` ``T^T CalcInverseDynamics`` at Drake's
acceleration ``T a + T' v`` (``a = 0`` for the bias) with gravity as above;
``forward_dynamics`` ``T^-1 (v' - T' v)`` from ``CalcTimeDerivatives`` with
the applied force ``T^-T tau``; the energies as for a fixed base (no body is
welded to the world, so the potential energy counts every body, Pinocchio's
zero for a free base); ``space_jacobian`` ``J_p T`` (the base's columns from
the root body's Jacobian). A URDF whose root link is named ``world`` is
Drake's world body itself, which cannot float: :class:`PeerUnsupported`.
Mimic-coupled chains and planar or floating joints inside the tree are
:class:`PeerUnsupported` (:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported, check_joints, per_state, require, strip_mesh_geometry, urdf_outline
from ._common import peer_version as _installed
from ._floating import FreeBase, require_floating_support

PEER = "drake"
PACKAGE = "drake"
batched = True

#: What Drake 1.51.1 is known to do with a URDF (catalogue id -> the behaviour), evidence for the diagnosis
#: (:mod:`phasescrew.diagnosis.evidence`); shown on minimal URDFs in the peer findings.
KNOWN_BEHAVIOURS = {
    "inertia_sphere": "its URDF parser replaces a rotational inertia that fails CouldBePhysicallyValid() (and the "
                      "inertia of a link of mass 0) by a solid sphere of water, 1000 kg/m^3, of the link's mass "
                      "(1 kg where the mass is 0), about the same centre of mass",
}

__all__ = ["PEER", "PACKAGE", "batched", "KNOWN_BEHAVIOURS",
           "peer_version", "prepare", "DrakeState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "kinetic_energy", "potential_energy",
           "space_jacobian"]


def peer_version() -> str:
    """The installed ``drake`` distribution's version (raises ImportError when pydrake is missing)."""
    return _installed(PACKAGE, "pydrake.multibody.plant")


class DrakeState:
    """A finalized continuous ``MultibodyPlant`` of one chain, its context and index maps."""

    #: the plant as ``AutoDiffXd`` and its context, built at the first derivative (:func:`_autodiff_inverse`)
    ad: tuple | None = None

    def __init__(self, chain) -> None:
        require("pydrake.multibody.plant", "drake")
        from pydrake.multibody.parsing import Parser
        from pydrake.multibody.plant import MultibodyPlant
        from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces

        self.chain = chain
        self._kV = JacobianWrtVariable.kV
        free = require_floating_support(chain, PEER, floating="QuaternionFloatingJoint")
        outline = urdf_outline(chain.urdf_text)
        if free and outline.root == "world":
            raise PeerUnsupported("Drake's URDF parser reads a root link named 'world' as its world body, which "
                                  "cannot float (load the robot without floating_base=True)")
        plant = MultibodyPlant(time_step=0.0)
        Parser(plant).AddModelsFromString(strip_mesh_geometry(chain.urdf_text), "urdf")
        if outline.root != "world" and not free:
            plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(outline.root))
        plant.mutable_gravity_field().set_gravity_vector(np.asarray(chain.gravity, dtype=float))
        joints = [plant.get_joint(i) for i in plant.GetJointIndices()]
        for joint in joints:
            if joint.num_velocities() > 0:
                joint.set_default_damping_vector(np.zeros(joint.num_velocities()))
        for i in plant.GetJointActuatorIndices():
            actuator = plant.get_joint_actuator(i)
            actuator.set_default_rotor_inertia(0.0)
            actuator.set_default_gear_ratio(1.0)
        plant.Finalize()
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        self.forces = MultibodyForces(plant)               # the force elements' contribution, refilled per state
        moving = [j for j in joints if j.num_velocities() > 0]       # the joints of the URDF (before Finalize)
        check_joints(chain, [j.name() for j in moving], PEER, free_root=free)
        if plant.num_positions() != chain.nq or plant.num_velocities() != chain.nv:
            raise ValueError(f"drake on robot {chain.name!r}: {plant.num_positions()} positions and "
                             f"{plant.num_velocities()} velocities for {chain.nq} and {chain.nv}")
        names = chain.joint_names[1:] if free else chain.joint_names
        self.q_index = np.array([plant.GetJointByName(n).position_start() for n in names], dtype=int)
        self.v_index = np.array([plant.GetJointByName(n).velocity_start() for n in names], dtype=int)
        self.child_frames = [plant.GetJointByName(n).child_body().body_frame() for n in names]
        self.base = None
        if free:
            body = plant.GetBodyByName(outline.root)
            if not (body.is_floating_base_body() and body.has_quaternion_dofs()):
                raise ValueError(f"drake on robot {chain.name!r}: the root body {outline.root!r} did not get a "
                                 "quaternion floating joint")
            self.base_q = int(body.floating_positions_start())
            vs = int(body.floating_velocities_start_in_v())
            self.base = FreeBase(chain, ("w_world", "v_world"), range(vs, vs + 6), self.v_index,
                                 plant.num_velocities())
            self.root_frame = body.body_frame()
        self.derivatives = plant.AllocateTimeDerivatives()
        self.tau_port = plant.get_applied_generalized_force_input_port()
        self.world = plant.world_frame()
        self.fixed_potential = self._welded_potential()

    def _welded_potential(self) -> float:
        """``-sum m g . c`` over the bodies whose path to the world is welds only (Drake's own values)."""
        plant, ctx = self.plant, self.context
        plant.SetPositions(ctx, np.zeros(plant.num_positions()))
        g = np.asarray(self.chain.gravity, dtype=float)
        world = plant.world_body()
        total = 0.0
        for i in range(plant.num_bodies()):
            body = plant.get_body(_body_index(i))
            if body.index() == world.index() or not _welded_to_world(plant, body):
                continue
            c_W = plant.EvalBodyPoseInWorld(ctx, body).multiply(body.default_com())
            total -= body.default_mass() * float(g @ c_W)
        return total

    def set(self, q, v=None) -> None:
        x = np.zeros(self.plant.num_positions())
        if self.base is not None:
            base = self.base.at(q)
            x[self.base_q:self.base_q + 4] = (base.quat[3], *base.quat[:3])          # Drake: w, x, y, z
            x[self.base_q + 4:self.base_q + 7] = base.p
            x[self.q_index] = base.joints_q(q)
            self.plant.SetPositions(self.context, x)
            self.plant.SetVelocities(self.context, base.velocity(np.zeros(self.chain.nv) if v is None else v))
            return
        x[self.q_index] = q
        self.plant.SetPositions(self.context, x)
        self.plant.SetVelocities(self.context, self.to_peer(np.zeros(self.chain.dof) if v is None else v))

    def to_peer(self, v) -> np.ndarray:
        out = np.zeros(self.plant.num_velocities())
        out[self.v_index] = v
        return out

    def from_peer(self, x) -> np.ndarray:
        return np.asarray(x)[self.v_index]


def _body_index(i: int):
    from pydrake.multibody.tree import BodyIndex
    return BodyIndex(i)


def _welded_to_world(plant, body) -> bool:
    """True when every joint from ``body`` up to the world is a weld."""
    world = plant.world_body().index()
    joint_to = {}
    for ji in plant.GetJointIndices():
        joint = plant.get_joint(ji)
        joint_to[joint.child_body().index()] = joint
    index = body.index()
    while index != world:
        joint = joint_to.get(index)
        if joint is None or joint.num_velocities() > 0:
            return False
        index = joint.parent_body().index()
    return True


def prepare(chain) -> DrakeState:
    """Parse the chain's URDF into a Drake plant once; the state is passed back to every function."""
    return DrakeState(chain)


@per_state
def mass_matrix(state: DrakeState, q) -> np.ndarray:
    """``(B, dof, dof)`` from ``CalcMassMatrix`` (free base: ``T^T M_p T``)."""
    state.set(q)
    M = state.plant.CalcMassMatrix(state.context)
    return M[np.ix_(state.v_index, state.v_index)] if state.base is None else state.base.mass(M)


def _convert_force(state: DrakeState, f) -> np.ndarray:
    return state.from_peer(f) if state.base is None else state.base.force(f)


@per_state
def gravity_torque(state: DrakeState, q) -> np.ndarray:
    """``(B, dof)``: ``-CalcGravityGeneralizedForces`` (Drake's sign is that of an applied force)."""
    state.set(q)
    return -_convert_force(state, state.plant.CalcGravityGeneralizedForces(state.context))


@per_state
def bias_force(state: DrakeState, q, v) -> np.ndarray:
    """``(B, dof)``: ``C(q, v) v + g(q)`` = ``CalcBiasTerm - CalcGravityGeneralizedForces`` (free base: the
    inverse dynamics at our zero acceleration)."""
    if state.base is not None:
        return inverse_dynamics.one(state, q, v, np.zeros_like(v))
    state.set(q, v)
    p, c = state.plant, state.context
    return state.from_peer(p.CalcBiasTerm(c) - p.CalcGravityGeneralizedForces(c))


@per_state
def inverse_dynamics(state: DrakeState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``CalcInverseDynamics`` given the force elements' (gravity's) contribution."""
    state.set(q, v)
    state.plant.CalcForceElementsContribution(state.context, state.forces)
    acc = state.to_peer(a) if state.base is None else state.base.acceleration(v, a)
    return _convert_force(state, state.plant.CalcInverseDynamics(state.context, acc, state.forces))


@per_state
def forward_dynamics(state: DrakeState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: the velocity part of ``CalcTimeDerivatives`` with ``tau`` as applied generalized force."""
    state.set(q, v)
    state.tau_port.FixValue(state.context, state.to_peer(tau) if state.base is None else state.base.force_to_peer(tau))
    state.plant.CalcTimeDerivatives(state.context, state.derivatives)
    vdot = state.derivatives.get_vector().CopyToVector()[state.plant.num_positions():]
    return state.from_peer(vdot) if state.base is None else state.base.from_acceleration(v, vdot)


@per_state
def kinetic_energy(state: DrakeState, q, v) -> np.ndarray:
    """``(B,)`` from ``CalcKineticEnergy``."""
    state.set(q, v)
    return state.plant.CalcKineticEnergy(state.context)


@per_state
def potential_energy(state: DrakeState, q) -> np.ndarray:
    """``(B,)``: ``CalcPotentialEnergy`` without the welded bodies' constant (Pinocchio's zero)."""
    state.set(q)
    return state.plant.CalcPotentialEnergy(state.context) - state.fixed_potential


@per_state
def space_jacobian(state: DrakeState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, its child body's spatial-velocity Jacobian at the world origin."""
    p, c = state.plant, state.context

    def at_origin(frame):
        origin_in_B = p.CalcRelativeTransform(c, frame, state.world).translation()   # X_BW * 0
        return p.CalcJacobianSpatialVelocity(c, state._kV, frame, origin_in_B, state.world, state.world)

    state.set(q)
    J = np.empty((6, state.chain.dof))
    for j, frame in enumerate(state.child_frames):
        J[:, state.base.v_joints[j] if state.base is not None else j] = at_origin(frame)[:, state.v_index[j]]
    if state.base is not None:
        J[:, :6] = state.base.jacobian(at_origin(state.root_frame))[:, :6]
    return J


# --------------------------------------------------------------------------- derivatives (CONTRACTS.md names)
#
# Drake's automatic differentiation: ``plant.ToAutoDiffXd()`` (the same finalized plant, scalar AutoDiffXd),
# positions and velocities seeded with ``pydrake.autodiffutils.InitializeAutoDiff`` (2 nv derivatives), then
# ``CalcForceElementsContribution`` and ``CalcInverseDynamics`` as in ``inverse_dynamics``; the gradient
# (``ExtractGradient``) splits into ``dtau_dq`` and ``dtau_dv``. Fixed-base chains only here.

#: How this adapter's derivative quantities are computed.
derivative_method = "autodiff"


def _autodiff_inverse(state: DrakeState, q, v, a) -> tuple[np.ndarray, np.ndarray]:
    """``(dtau_dq, dtau_dv)`` of one state: the gradient of ``CalcInverseDynamics`` on the AutoDiffXd plant."""
    if state.base is not None:
        raise NotImplementedError("drake: the derivatives are adapted for fixed-base chains only")
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff
    from pydrake.multibody.tree import MultibodyForces_
    if state.ad is None:
        ad_plant = state.plant.ToAutoDiffXd()
        state.ad = (ad_plant, ad_plant.CreateDefaultContext())
    plant, ctx = state.ad
    nq, nv = plant.num_positions(), plant.num_velocities()
    x = np.zeros(nq + nv)
    x[state.q_index], x[nq + state.v_index] = q, v
    xa = InitializeAutoDiff(x).reshape(-1)
    plant.SetPositions(ctx, xa[:nq])
    plant.SetVelocities(ctx, xa[nq:])
    forces = MultibodyForces_[type(xa[0])](plant)
    plant.CalcForceElementsContribution(ctx, forces)
    acc = np.zeros(nv)
    acc[state.v_index] = a
    tau = plant.CalcInverseDynamics(ctx, np.array([AutoDiffXd(float(x)) for x in acc]), forces)
    grad = ExtractGradient(tau)                   # (nv, nq + nv)
    return grad[np.ix_(state.v_index, state.q_index)], grad[np.ix_(state.v_index, nq + state.v_index)]


@per_state
def dtau_dq(state: DrakeState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: the AutoDiffXd gradient of ``CalcInverseDynamics`` with respect to the positions."""
    return _autodiff_inverse(state, q, v, a)[0]


@per_state
def dtau_dv(state: DrakeState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: the AutoDiffXd gradient of ``CalcInverseDynamics`` with respect to the velocities."""
    return _autodiff_inverse(state, q, v, a)[1]


# --------------------------------------------------------------------------- frames and the centre of mass

from .drake_frames import (center_of_mass, centroidal_momentum, com_jacobian, frame_acceleration,  # noqa: E402
                           frame_jacobian, frame_jacobian_dot_v, frame_poses, frame_velocity)

__all__ += ["frame_poses", "frame_jacobian", "frame_velocity", "frame_jacobian_dot_v", "frame_acceleration",
            "center_of_mass", "com_jacobian", "centroidal_momentum"]
