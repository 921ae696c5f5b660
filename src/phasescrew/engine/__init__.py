"""The engine: the paper's screw / co-screw dynamics, batched (Sections 3-4).

Every function takes a :class:`~phasescrew.Chain` and states with leading
batch axes: ``q`` of shape ``(..., nq)`` and ``v, a, p, tau`` of shape
``(..., nv)`` (``nv == dof``; ``nq == nv`` unless the chain has planar,
floating or coupled mimic joints, see :mod:`phasescrew.model.record` for the
coordinates; any number of leading axes, including none, broadcast against
each other). Results are ``(...)``, ``(..., nv)``, ``(..., nv, nv)``,
``(..., 6)``, ``(..., n, 6)`` or ``(..., n, 6, 6)`` float64 (``n`` the
joints, one body each, or the motion columns).

The paper's sums ``sum_{j=i..n}`` run over the *descendants* of joint ``i``
(itself included), so kinematic trees work; the paper's serial chains are
the special case. Inertias are kept in structured form, mass ``m``, first
moment ``h = m c`` and rotational inertia ``I_o`` about the world origin,

    N = [[I_o, [h]], [-[h], m 1]]      (eq. 32, world frame),

so that singular ``N`` (point masses, massless links) never needs an inverse:
where the paper writes ``N_i^-1 P_i`` the engine uses the twist ``V_i`` it
stands for (:mod:`phasescrew.paper.literal` evaluates the printed forms).

Backends (:mod:`.backend`): every function above runs either the compiled
kernels (:mod:`.compiled`: the same formulas as fused per-state loops,
numba, threaded) or the numpy engine described here, the readable
statement of the formulas and the kernels' cross-check. The default,
``"auto"``, serves small work with the numpy engine (no numba import, no
compile) and loads the kernels once the work pays for them
(:mod:`._auto`); :func:`backend_info` says which served each function.
``backend="numpy"`` or ``"compiled"`` on a call, :func:`set_backend` /
:func:`use_backend`, or ``PHASESCREW_BACKEND`` choose one.

Implementation of the numpy engine: states are processed in chunks of
``B`` states whose scratch arrays, about :data:`CHUNK_BYTES` in all, are
allocated once per call and reused by every chunk (fresh temporaries cost a
page fault per 4 KiB here, as much as the arithmetic). Inside a chunk the
layout is component-major, batch last: vectors ``(3, n, B)``, screws
``(6, n, B)``, rotations ``(3, 3, n, B)``, symmetric inertias packed
``(xx, yy, zz, xy, xz, yz)``, so that every arithmetic call runs over a
contiguous block of ``n B`` numbers. Each joint carries a constant home frame
``H_j`` with its axis along ``e_z``; the frames ``T_j = g_j H_j`` follow from
``T_j = T_parent L_j Rz(q_j)`` (one 3x3 by 3xB product per joint) and the
current screw is ``s_j = (z_j; p_j x z_j)`` read off ``T_j``. Products that
the paper writes with 6x6 matrices are written out for the structure of
``N`` (and of the Coriolis term ``B_j``, see :func:`coriolis_matrix`).
"""

from __future__ import annotations

from .numpy import centroidal as _centroidal
from .numpy import derivatives as _derivatives
from .numpy import dynamics as _dynamics
from .numpy import hamiltonian as _hamiltonian
from .numpy import frames as _frames
from .numpy import kinematics as _kinematics
from .numpy import CHUNK_BYTES
from .backend import (BACKENDS, CHOICES, COMPILED_KERNELS, BackendInfo, backend_info, dispatching, get_backend,
                      numpy_only, prepare_to_fork, set_backend, use_backend)
from .compiled import num_threads, set_num_threads, warm_up
from .derivative_quantities import DERIVATIVE_BUNDLES, derivative_quantities
from .numpy.frames import CLASSICAL, LOCAL, LOCAL_WORLD_ALIGNED, SPATIAL, WORLD, AccelerationKind, ReferenceFrame

# The public functions: the numpy engine's, dispatched to the selected backend (see .backend).
mass_matrix = dispatching(_dynamics.mass_matrix)
gravity_torque = dispatching(_dynamics.gravity_torque)
coriolis_matrix = dispatching(_dynamics.coriolis_matrix)
inverse_dynamics = dispatching(_dynamics.inverse_dynamics)
bias_force = dispatching(_dynamics.bias_force)
kinetic_energy = dispatching(_dynamics.kinetic_energy)
potential_energy = dispatching(_dynamics.potential_energy)
momentum = dispatching(_dynamics.momentum)
hamiltonian = dispatching(_hamiltonian.hamiltonian)
dH_dp = dispatching(_hamiltonian.dH_dp)
dH_dq = dispatching(_hamiltonian.dH_dq)
momentum_rate = dispatching(_hamiltonian.momentum_rate)
forward_dynamics = dispatching(_hamiltonian.forward_dynamics)
current_screws = dispatching(_kinematics.current_screws)
space_jacobian = dispatching(_kinematics.space_jacobian)
link_twists = dispatching(_kinematics.link_twists)
momentum_coscrews = dispatching(_kinematics.momentum_coscrews)
gravity_coscrews = dispatching(_kinematics.gravity_coscrews)
total_momentum = dispatching(_kinematics.total_momentum)
inverse_dynamics_derivatives = dispatching(_derivatives.inverse_dynamics_derivatives)
gravity_torque_derivative = dispatching(_derivatives.gravity_torque_derivative)
mass_matrix_derivative = dispatching(_derivatives.mass_matrix_derivative)
forward_dynamics_derivatives = dispatching(_derivatives.forward_dynamics_derivatives)
momentum_rate_derivatives = dispatching(_derivatives.momentum_rate_derivatives)
phase_flow_jacobian = dispatching(_derivatives.phase_flow_jacobian)
# Frames and the centroidal momentum (:mod:`.frames`, :mod:`.centroidal`); a frame is named, the reference and kind
# are options (not state arrays).
frame_poses = dispatching(_frames.frame_poses, options=("frames",))
frame_velocity = dispatching(_frames.frame_velocity, options=("frame", "reference"))
frame_jacobian = dispatching(_frames.frame_jacobian, options=("frame", "reference"))
frame_jacobian_dot_v = dispatching(_frames.frame_jacobian_dot_v, options=("frame", "reference"))
frame_acceleration = dispatching(_frames.frame_acceleration, options=("frame", "reference", "kind"))
center_of_mass = dispatching(_centroidal.center_of_mass)
com_jacobian = dispatching(_centroidal.com_jacobian)
centroidal_momentum_matrix = dispatching(_centroidal.centroidal_momentum_matrix)
centroidal_momentum = dispatching(_centroidal.centroidal_momentum)
centroidal_momentum_rate = dispatching(_centroidal.centroidal_momentum_rate)
centroidal_derivatives = dispatching(_centroidal.centroidal_derivatives)
# The registry's derivative quantities under their own names (dtau_dq is inverse_dynamics_derivatives(...)[0], ...).
_BUNDLED = derivative_quantities({f.__name__: f for f in (
    inverse_dynamics_derivatives, gravity_torque_derivative, mass_matrix_derivative, forward_dynamics_derivatives,
    momentum_rate_derivatives, centroidal_derivatives)})
dtau_dq, dtau_dv, dg_dq, dM_dq = _BUNDLED["dtau_dq"], _BUNDLED["dtau_dv"], _BUNDLED["dg_dq"], _BUNDLED["dM_dq"]
dFD_dq, dFD_dv, M_inv = _BUNDLED["dFD_dq"], _BUNDLED["dFD_dv"], _BUNDLED["M_inv"]
dpdot_dq, dpdot_dp = _BUNDLED["dpdot_dq"], _BUNDLED["dpdot_dp"]
dh_dq, dhdot_dq, dhdot_dv, dhdot_da = _BUNDLED["dh_dq"], _BUNDLED["dhdot_dq"], _BUNDLED["dhdot_dv"], _BUNDLED["dhdot_da"]
#: The precision the engine computes in (its declaration as an implementation, :class:`phasescrew.contract.Declared`).
DTYPE = "float64"
#: The frame functions take a list of frame names too (the implementation protocol then calls them once per quantity).
frame_lists = True
link_poses = numpy_only(_kinematics.link_poses)
link_inertias = numpy_only(_kinematics.link_inertias)
integrate = numpy_only(_kinematics.integrate)
neutral_configuration = numpy_only(_kinematics.neutral_configuration)

__all__ = [
    "current_screws", "space_jacobian", "link_poses", "link_twists", "link_inertias",
    "momentum_coscrews", "gravity_coscrews", "mass_matrix", "gravity_torque", "coriolis_matrix",
    "inverse_dynamics", "bias_force", "kinetic_energy", "potential_energy", "momentum", "hamiltonian",
    "dH_dp", "dH_dq", "momentum_rate", "forward_dynamics", "total_momentum", "neutral_configuration", "integrate",
    "inverse_dynamics_derivatives", "gravity_torque_derivative", "mass_matrix_derivative",
    "forward_dynamics_derivatives", "momentum_rate_derivatives", "phase_flow_jacobian",
    "frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
    "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum", "centroidal_momentum_rate",
    "centroidal_derivatives", "dtau_dq", "dtau_dv", "dg_dq", "dM_dq", "dFD_dq", "dFD_dv", "M_inv", "dpdot_dq",
    "dpdot_dp", "dh_dq", "dhdot_dq", "dhdot_dv", "dhdot_da", "DERIVATIVE_BUNDLES", "DTYPE", "ReferenceFrame", "AccelerationKind", "LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED",
    "SPATIAL", "CLASSICAL",
    "CHUNK_BYTES", "BACKENDS", "CHOICES", "COMPILED_KERNELS", "get_backend", "set_backend", "use_backend",
    "backend_info", "BackendInfo", "num_threads", "set_num_threads", "warm_up", "prepare_to_fork",
]
