"""adam (PyPI ``adam-robotics``, numpy backend ``adam.numpy``) as a phasescrew implementation.

Model: ``adam.numpy.KinDynComputations(path, chain.joint_names,
gravity=(g; 0, 0, 0))``, once per chain in :func:`prepare`, ``path`` a
temporary ``.urdf`` file holding ``chain.urdf_text`` unchanged: adam's users
load a robot from its file, and adam takes a string for URDF text only when
``<robot`` appears within its first 2,048 characters (a longer licence
header makes it read the text as a path, and fail), so the adapter measures
adam as it reads a file. adam parses the URDF with ``urdf_parser_py`` and
never opens mesh files. Passing ``chain.joint_names`` as adam's joint list is
how adam matches joints by name (its ``s`` follows that list; joints not
listed would be frozen). Gravity is the chain's, as adam's 6-vector
``(linear; angular)`` (adam's own default is ``-9.80665`` in float32). adam
has no joint damping, friction or armature.

adam only models a floating base. Its base is the URDF root link (chosen
by adam as the link without parent); the base pose is the identity
``H_b = I`` (so the root link's frame is the world frame) and the base
velocity is zero. With ``nu = (0, v)`` the joint rows of the free-floating
equations ``M nu' + h(q, nu) = (f_base; tau)`` are ``M_jj a + h_j = tau``:
``M_jj`` is the fixed-base mass matrix and ``h_j`` the fixed-base
``C(q, v) v + g(q)``, because a base held fixed contributes nothing but
the reaction wrench of the base rows. adam's default velocity
representation (``MIXED_REPRESENTATION``) is kept for the dynamics: the
joint block of M and, at zero base velocity, the joint part of ``h`` do not
depend on the representation.

Quantities (per state, ``H_b = I``, base velocity 0):

* ``mass_matrix``: ``kd.mass_matrix(H_b, q)[6:, 6:]`` (CRBA).
* ``gravity_torque``: ``kd.gravity_term(H_b, q)[6:]``.
* ``bias_force``: ``kd.bias_force(H_b, q, 0, v)[6:]`` (RNEA without acceleration).
* ``inverse_dynamics``: ``M_jj a + h_j`` from adam's own ``mass_matrix`` and
  ``bias_force`` (adam has no inverse-dynamics call with accelerations).
* ``forward_dynamics``: ``solve(M_jj, tau - h_j)`` from adam's own M and h:
  adam's ``aba`` is a floating-base ABA, which would accelerate the base.
* ``space_jacobian``: column ``j`` of ``kd.jacobian(child_link_j, H_b, q)``
  with ``INERTIAL_FIXED_REPRESENTATION`` (set for that call only): adam's
  rows are ``(v at the world origin; w)`` in the world frame, swapped to
  ``(w; v)``; the 6 base columns are dropped.

No energies and no ``coriolis_matrix`` (adam gives only ``C(q, v) v``).

Derivatives (``derivative_method = "autodiff"``; a free base mapped to the tangent coordinates): ``dtau_dq``, ``dtau_dv``, ``dFD_dq``,
``dFD_dv``, ``M_inv`` (``d FD / d tau``), ``dg_dq`` and ``dM_dq`` are ``casadi.jacobian`` s of adam's CasADi
backend's ``mass_matrix_fun()``, ``bias_force_fun()`` and ``gravity_term_fun()`` composed as above (see the
section "derivatives" below; it needs the PyPI package ``liecasadi``).

**Free base** (a chain loaded with ``floating_base=True``): the same model,
``kd.set_frame_velocity_representation(BODY_FIXED_REPRESENTATION)``, ``H_b``
the state's root pose (adam's base is the root link, so its frame is ours)
and the base velocity the root link's body twist. adam's documentation
(after iDynTree, whose conventions it follows): base velocities ``(v; w)``
linear first, in the base frame for the body-fixed representation; their
time derivative as accelerations; generalized forces the dual (base wrench
``(f; n)`` in the base frame). So ``nu_b = P v_b`` (components ``v_body,
w_body`` of :class:`~phasescrew.peers._floating.FreeBase`, ``P`` the swap,
no rate term): ``mass_matrix`` ``T^T M_p T``; ``gravity_torque`` and
``bias_force`` ``T^T`` of ``gravity_term(H_b, q)`` and ``bias_force(H_b, q,
P v_b, v_joints)``; ``inverse_dynamics`` ``M a + h``; ``forward_dynamics``
adam's own ``aba(H_b, q, P v_b, v_joints, tau_joints, external_wrenches)``
(its floating-base ABA), the base's generalized force given as the external
wrench ``P tau_b`` on the root link (adam adds ``J^T w`` of each listed
link's Jacobian, the identity on the base rows of the root link), and the
base acceleration swapped back; ``space_jacobian``: per link the body-fixed
``jacobian`` moved to the world origin with adam's ``forward_kinematics``,
times ``T``. Mimic-coupled chains and planar or floating joints inside the
tree are :class:`PeerUnsupported`
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import os
import pathlib
import tempfile

import numpy as np

from ._common import peer_version as _installed, per_state, require, urdf_outline
from ._floating import FreeBase, origin_twist, require_floating_support

PEER = "adam"
PACKAGE = "adam-robotics"
batched = True

__all__ = ["PEER", "PACKAGE", "batched", "peer_version", "prepare", "AdamState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "space_jacobian"]


def peer_version() -> str:
    """The installed ``adam-robotics`` distribution's version (raises ImportError when it is missing)."""
    return _installed(PACKAGE, "adam.numpy")


class AdamState:
    """adam's numpy ``KinDynComputations`` of one chain."""

    #: adam's CasADi functions of this chain, built at the first derivative (:func:`_derivatives`)
    casadi: _CasadiDerivatives | None = None

    def __init__(self, chain) -> None:
        numpy_backend = require("adam.numpy", "adam-robotics")
        from adam.core.constants import Representations
        self.chain = chain
        self.representations = Representations
        free = require_floating_support(chain, PEER, floating="BODY_FIXED_REPRESENTATION")
        names = list(chain.joint_names[1:] if free else chain.joint_names)
        g = np.zeros(6)
        g[:3] = np.asarray(chain.gravity, dtype=float)
        self.kd = _from_file(numpy_backend, chain.urdf_text, names, g)
        if self.kd.NDoF != len(names):
            raise ValueError(f"adam on robot {chain.name!r}: {self.kd.NDoF} degrees of freedom for {len(names)} joints")
        outline = urdf_outline(chain.urdf_text)
        self.child_links = [outline.child_link(j) for j in names]
        self.H = np.eye(4)
        self.zero_base = np.zeros(6)
        self.base = None
        if free:
            self.kd.set_frame_velocity_representation(Representations.BODY_FIXED_REPRESENTATION)
            self.root = outline.root
            self.base = FreeBase(chain, ("v_body", "w_body"), range(6), 6 + np.arange(len(names)), 6 + len(names))

    @property
    def free_base(self) -> FreeBase:
        """The chain's free base (``floating_base=True``): asked for only where the chain has one."""
        if self.base is None:
            raise ValueError(f"{PEER}: robot {self.chain.name!r} has no free base")
        return self.base

    def free(self, qb, vb=None):
        """Free base: ``(H_b, joint q, base velocity, joint velocities)`` in adam's coordinates."""
        base = self.free_base.at(qb)
        nu = base.velocity(np.zeros(self.chain.nv) if vb is None else vb)
        return base.pose_F(), base.joints_q(qb), nu[:6], nu[6:]

    def M_free(self, qb) -> np.ndarray:
        H, s, _, _ = self.free(qb)
        return self.free_base.mass(self.kd.mass_matrix(H, s))

    def h_free(self, qb, vb) -> np.ndarray:
        H, s, nub, sd = self.free(qb, vb)
        return self.free_base.force(np.asarray(self.kd.bias_force(H, s, nub, sd)).reshape(-1))

    def M(self, qb) -> np.ndarray:
        return np.asarray(self.kd.mass_matrix(self.H, qb))[6:, 6:]

    def h(self, qb, vb) -> np.ndarray:
        return np.asarray(self.kd.bias_force(self.H, qb, self.zero_base, vb)).reshape(-1)[6:]


def _from_file(numpy_backend, text: str, names, gravity):
    """adam's ``KinDynComputations`` of ``text`` loaded from a temporary ``.urdf`` file (as its users load it)."""
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="phasescrew-adam-")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        return numpy_backend.KinDynComputations(pathlib.Path(path), names, gravity=gravity)
    finally:
        os.unlink(path)


def prepare(chain) -> AdamState:
    """Build adam's model of the chain once."""
    return AdamState(chain)


@per_state
def mass_matrix(state: AdamState, q) -> np.ndarray:
    """``(B, dof, dof)``: joint block of ``mass_matrix`` (free base: ``T^T M_p T``)."""
    return state.M(q) if state.base is None else state.M_free(q)


@per_state
def gravity_torque(state: AdamState, q) -> np.ndarray:
    """``(B, dof)``: joint part of ``gravity_term``."""
    if state.base is not None:
        H, s, _, _ = state.free(q)
        return state.base.force(np.asarray(state.kd.gravity_term(H, s)).reshape(-1))
    return np.asarray(state.kd.gravity_term(state.H, q)).reshape(-1)[6:]


@per_state
def bias_force(state: AdamState, q, v) -> np.ndarray:
    """``(B, dof)``: joint part of ``bias_force`` at zero base velocity."""
    return state.h(q, v) if state.base is None else state.h_free(q, v)


@per_state
def inverse_dynamics(state: AdamState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``M_jj a + h_j`` from adam's mass matrix and bias force."""
    M, h = (state.M, state.h) if state.base is None else (state.M_free, state.h_free)
    return M(q) @ a + h(q, v)


@per_state
def forward_dynamics(state: AdamState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``solve(M_jj, tau - h_j)`` from adam's mass matrix and bias force (free base: adam's
    ``aba``, the base's force as a wrench on the root link)."""
    if state.base is None:
        return np.linalg.solve(state.M(q), tau - state.h(q, v))
    H, s, nub, sd = state.free(q, v)
    f = state.base.force_to_peer(tau)
    acc = state.kd.aba(H, s, nub, sd, f[6:], external_wrenches={state.root: f[:6]})
    return state.base.from_acceleration(v, np.asarray(acc).reshape(-1))


@per_state
def space_jacobian(state: AdamState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, its child link's inertial-fixed Jacobian column, rows ``(w; v)``."""
    if state.base is not None:
        return _free_jacobian(state, q)
    R = state.representations
    n = state.chain.dof
    cache: dict[str, np.ndarray] = {}
    J = np.empty((6, n))
    state.kd.set_frame_velocity_representation(R.INERTIAL_FIXED_REPRESENTATION)
    try:
        for j, link in enumerate(state.child_links):
            if link not in cache:
                cache[link] = np.asarray(state.kd.jacobian(link, state.H, q))
            col = cache[link][:, 6 + j]
            J[:3, j] = col[3:]
            J[3:, j] = col[:3]
    finally:
        state.kd.set_frame_velocity_representation(R.MIXED_REPRESENTATION)
    return J


def _free_jacobian(state: AdamState, qb) -> np.ndarray:
    """Free base: each link's body-fixed Jacobian, rows ``(w; v)`` at the world origin, our columns."""
    H, s, _, _ = state.free(qb)
    swap = np.r_[3:6, 0:3]
    cache: dict[str, np.ndarray] = {}

    def of(link):
        if link not in cache:
            Jb = np.asarray(state.kd.jacobian(link, H, s))[swap]
            cache[link] = state.free_base.jacobian(origin_twist(np.asarray(state.kd.forward_kinematics(link, H, s))) @ Jb)
        return cache[link]
    J = np.empty((6, state.chain.dof))
    for j, link in enumerate(state.child_links):
        c = state.free_base.v_joints[j]
        J[:, c] = of(link)[:, c]
    J[:, :6] = of(state.root)[:, :6]
    return J


# --------------------------------------------------------------------------- derivatives (CONTRACTS.md names)
#
# adam's CasADi backend (``adam.casadi.KinDynComputations``, which needs the PyPI package ``liecasadi``) on the
# same file, joint list and gravity: its symbolic ``mass_matrix_fun()``, ``bias_force_fun()`` and
# ``gravity_term_fun()``, composed as for the values (``tau = M a + h``, ``FD = solve(M, tau - h)``) and
# differentiated by ``casadi.jacobian`` -- what an adam user writes to get derivatives.
#
# Fixed base: ``H_b = I``, zero base velocity, the joint blocks; adam's joint coordinates are the tangent
# coordinates of CONTRACTS.md (continuous joints as angles). Free base (body-fixed representation, as for the
# values): the quantities in phasescrew's coordinates (``M = T^T M_p T``, ``h = T^T h_p``, ``tau = T^T tau_p``,
# ``T`` the swap of adam's ``(v; w)`` base components) are functions of ``H_b = H_0 (1 + xi^)``, ``xi = (w; v)``
# a body twist at 0, and of adam's joint positions: the Jacobian in ``(xi, s)`` at ``xi = 0`` is the derivative
# along ``integrate(q, eps e_c)`` (``H_0 exp(eps xi^)`` agrees with ``H_0 (1 + eps xi^)`` to first order) -- the
# mapping between the two coordinate conventions, the derivatives themselves adam's.

#: How this adapter's derivative quantities are computed.
derivative_method = "autodiff"

__all__ += ["derivative_method", "dtau_dq", "dtau_dv", "dFD_dq", "dFD_dv", "M_inv", "dg_dq", "dM_dq"]


class _CasadiDerivatives:
    """adam's symbolic dynamics of one chain in phasescrew's coordinates and their ``casadi.jacobian`` s."""

    def __init__(self, state: AdamState) -> None:
        try:
            cs = require("casadi", "casadi")
            backend = require("adam.casadi", "adam-robotics (its CasADi backend needs the PyPI package 'liecasadi')")
        except ImportError as exc:
            raise NotImplementedError(f"adam's CasADi backend is not importable: {' '.join(str(exc).split())}") from None
        chain = state.chain
        free = state.base is not None
        names = list(chain.joint_names[1:] if free else chain.joint_names)
        g = np.zeros(6)
        g[:3] = np.asarray(chain.gravity, dtype=float)
        kd = _from_file(backend, chain.urdf_text, names, g)
        n, nj = chain.dof, len(names)
        s, v, a, tau = cs.SX.sym("s", nj), cs.SX.sym("v", n), cs.SX.sym("a", n), cs.SX.sym("tau", n)
        H0 = cs.SX.sym("H0", 4, 4)
        if free:
            kd.set_frame_velocity_representation(state.representations.BODY_FIXED_REPRESENTATION)
            xi = cs.SX.sym("xi", 6)                  # (w; v): phasescrew's base tangent coordinates
            w, u = xi[:3], xi[3:]
            hat = cs.vertcat(cs.horzcat(cs.skew(w), u), cs.DM.zeros(1, 4))
            H = H0 @ (cs.DM.eye(4) + hat)
            T = np.eye(n)
            T[:6, :6] = np.block([[np.zeros((3, 3)), np.eye(3)], [np.eye(3), np.zeros((3, 3))]])   # nu = T v
            T = cs.DM(T)
            M = T.T @ kd.mass_matrix_fun()(H, s) @ T
            nu = T @ v
            h = T.T @ kd.bias_force_fun()(H, s, nu[:6], nu[6:])
            gt = T.T @ kd.gravity_term_fun()(H, s)
            x = cs.vertcat(xi, s)                   # the tangent coordinates of q
        else:
            xi = cs.SX.sym("xi", 0)
            H = cs.DM.eye(4)
            M = kd.mass_matrix_fun()(H, s)[6:, 6:]
            h = kd.bias_force_fun()(H, s, cs.DM.zeros(6), v)[6:]
            gt = kd.gravity_term_fun()(H, s)[6:]
            x = s
        t = M @ a + h
        fd = cs.solve(M, tau - h)
        self.n, self.free, self.state = n, free, state
        self.xi0 = np.zeros(6 if free else 0)
        inputs = [H0, xi, s]
        self.inverse = cs.Function("adam_dID", inputs + [v, a], [cs.jacobian(t, x), cs.jacobian(t, v)])
        self.forward = cs.Function("adam_dFD", inputs + [v, tau], [cs.jacobian(fd, x), cs.jacobian(fd, v),
                                                                    cs.jacobian(fd, tau)])
        self.gravity = cs.Function("adam_dg", inputs, [cs.jacobian(gt, x)])
        self.mass = cs.Function("adam_dM", inputs, [cs.jacobian(cs.vec(M), x)])

    def pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """``(H_0, adam's joint positions)`` of one state."""
        if not self.free:
            return np.eye(4), np.asarray(q, dtype=float)
        base = self.state.free_base.at(q)
        return base.pose_F(), base.joints_q(q)


def _derivatives(state: AdamState) -> _CasadiDerivatives:
    if state.casadi is None:
        state.casadi = _CasadiDerivatives(state)
    return state.casadi


def _inverse(state: AdamState, q, v, a) -> list[np.ndarray]:
    d = _derivatives(state)
    H0, s = d.pose(q)
    return [np.asarray(y) for y in d.inverse(H0, d.xi0, s, v, a)]


def _forward(state: AdamState, q, v, tau) -> list[np.ndarray]:
    d = _derivatives(state)
    H0, s = d.pose(q)
    return [np.asarray(y) for y in d.forward(H0, d.xi0, s, v, tau)]


@per_state
def dtau_dq(state: AdamState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``M a + h`` (adam's CasADi functions) along the tangent of ``q``."""
    return _inverse(state, q, v, a)[0]


@per_state
def dtau_dv(state: AdamState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``M a + h`` with respect to ``v``."""
    return _inverse(state, q, v, a)[1]


@per_state
def dFD_dq(state: AdamState, q, v, tau) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``casadi.solve(M, tau - h)`` along the tangent of ``q``."""
    return _forward(state, q, v, tau)[0]


@per_state
def dFD_dv(state: AdamState, q, v, tau) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``casadi.solve(M, tau - h)`` with respect to ``v``."""
    return _forward(state, q, v, tau)[1]


@per_state
def M_inv(state: AdamState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``casadi.solve(M, tau - h)`` with respect to ``tau``."""
    z = np.zeros(state.chain.dof)
    return _forward(state, q, z, z)[2]


@per_state
def dg_dq(state: AdamState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of ``gravity_term_fun()`` (our coordinates) along the tangent of ``q``."""
    d = _derivatives(state)
    H0, s = d.pose(q)
    return np.asarray(d.gravity(H0, d.xi0, s))


@per_state
def dM_dq(state: AdamState, q) -> np.ndarray:
    """``(B, dof, dof, dof)``: ``dM_ij/dq_k``, ``casadi.jacobian`` of ``vec(M)`` (column-major) reshaped."""
    d = _derivatives(state)
    H0, s = d.pose(q)
    n = d.n
    return np.transpose(np.asarray(d.mass(H0, d.xi0, s)).reshape(n, n, n), (1, 0, 2))


# --------------------------------------------------------------------------- frames, centre of mass, A_G

from .adam_frames import (center_of_mass, centroidal_momentum_matrix, com_jacobian, frame_acceleration,  # noqa: E402
                          frame_jacobian, frame_jacobian_dot_v, frame_poses)

__all__ += ["frame_poses", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration", "center_of_mass",
            "com_jacobian", "centroidal_momentum_matrix"]
