"""Free bases in the peer adapters: what each adapter can represent, and the exact change of coordinates
between phasescrew's free base and a peer's.

phasescrew's free base (a chain loaded with ``floating_base=True``: joint 0,
``root_joint``, of type ``floating``):

* ``q_b = (x, y, z, qx, qy, qz, qw)``: the root link frame's position in the
  world and its orientation ``R`` (a quaternion, normalised here as
  everywhere in phasescrew);
* ``v_b = (w; v)``: the root link frame's *body* twist -- its angular
  velocity and the velocity of its origin, both in the root link frame
  (Pinocchio's free-flyer ``v_local``, reordered angular first);
* ``a_b = d v_b / dt`` (the derivative of those components, Pinocchio's ``a``);
* the generalized force ``tau_b = (n; f)``: the torque about the root link
  frame's origin and the force on the root body, in that frame (dual: ``tau_b . v_b``
  is a power).

A peer's base velocity ``nu_b`` is a linear function of ours,
``nu_b = B(q) v_b`` (:class:`FreeBase`, ``B`` square and invertible), and its
joint velocities are ours (matched by name). With ``T`` the whole map
(``nu = T v``) the peer's equations ``M_p nu' + h_p = tau_p`` become ours by
``nu' = T a + T' v`` and ``tau = T^T tau_p`` (power is invariant):

* ``M = T^T M_p T``;
* ``h(q, v) = T^T (h_p + M_p T' v)`` -- or the peer's inverse dynamics at the
  peer acceleration ``T' v`` (our ``a = 0``), converted by ``T^T``;
* ``tau = T^T ID_p(q, T v, T a + T' v)``;
* ``a = T^-1 (nu' - T' v)`` from the peer's forward dynamics driven by
  ``tau_p = T^-T tau``;
* a Jacobian ``J = J_p T``.

``B`` is described by the peer's *frame* ``F`` (fixed in the root body:
``offset`` is its pose in the root link frame; the identity for every peer
but PyBullet, whose base is the root link's inertial frame, and iDynTree when
the URDF root link is a frame of its child link) and the order and frame of
expression of its components: ``"w_body"`` / ``"w_world"`` (the angular
velocity of ``F`` in ``F`` or in the world) and ``"v_body"`` / ``"v_world"``
(the velocity of ``F``'s origin in ``F`` or in the world). ``T' v`` is zero
for the body components and ``R_F (w_F x v_F)`` for ``"v_world"``
(``d/dt (R_F v_F) = R_F (v_F' + w_F x v_F)``); ``R_F (w_F x w_F) = 0``.
``classical=True`` marks a peer whose *accelerations* are the classical
acceleration of ``F``'s origin in ``F``, ``v_F' + w_F x v_F``, although its
velocities are body components (PyBullet's inverse dynamics).
"""

from __future__ import annotations

import numpy as np

from ._common import PeerUnsupported

__all__ = ["FreeBase", "free_root", "require_floating_support", "quaternion_matrix", "adjoint", "origin_twist", "matrix_quaternion"]

_COMPONENTS = ("w_body", "w_world", "v_body", "v_world")


def quaternion_matrix(quat) -> np.ndarray:
    """The rotation ``(3, 3)`` of a quaternion ``(qx, qy, qz, qw)`` (normalised first)."""
    x, y, z, w = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_quaternion(R) -> np.ndarray:
    """The unit quaternion ``(qx, qy, qz, qw)``, ``qw >= 0``, of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    k = int(np.argmax([t, R[0, 0], R[1, 1], R[2, 2]]))
    if k == 0:
        w = 0.5 * np.sqrt(1.0 + t)
        x, y, z = (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    else:
        i, j, m = (k - 1, k % 3, (k + 1) % 3)
        u = np.zeros(3)
        u[i] = 0.5 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[m, m])
        u[j] = (R[j, i] + R[i, j]) / (4 * u[i])
        u[m] = (R[m, i] + R[i, m]) / (4 * u[i])
        w = (R[m, j] - R[j, m]) / (4 * u[i])
        x, y, z = u
    out = np.array([x, y, z, w])
    return out if w >= 0 else -out


def _skew(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def adjoint(H) -> np.ndarray:
    """``(6, 6)``: the body twist ``(w; v)`` of frame ``A`` to that of ``A H`` (``H`` the pose ``(4, 4)`` of the
    second frame in the first, fixed), ``V' = [[R^T, 0], [-R^T [p]x, R^T]] V``."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    X = np.zeros((6, 6))
    X[:3, :3] = R.T
    X[3:, 3:] = R.T
    X[3:, :3] = -R.T @ _skew(p)
    return X


def free_root(chain) -> bool:
    """True when the chain has a free base (joint 0 of type ``floating``, from ``floating_base=True``)."""
    return len(chain.joint_types) > 0 and chain.joint_types[0] == "floating" and chain.parents[0] < 0


def require_floating_support(chain, peer: str, *, floating: str | None) -> bool:
    """Raise :class:`PeerUnsupported` for what the adapter of ``peer`` cannot represent; True for a free base.

    ``floating``: ``None`` when the peer has no floating-base dynamics (the
    reason is then that), else a note on how the adapter builds the peer's
    free base (unused here). Refused for every peer: joints coupled by
    ``mimic=True`` (no peer offers dynamics in coupled coordinates; coupling
    the peer's values here would measure phasescrew's coupling, not the
    peer), and planar or floating joints other than the free root (the
    adapters convert the coordinates of a free root only).
    """
    coupled = [chain.joint_names[j] for j, m in enumerate(chain.mimic_master) if m >= 0]
    if coupled:
        raise PeerUnsupported(
            f"{peer} has no dynamics in coupled coordinates for <mimic> joints (the chain was loaded with "
            f"mimic=True: {', '.join(coupled)} follow their masters); the adapter gives the peer's own "
            "model of independent joints only (load without mimic=True)")
    root = free_root(chain)
    inner = [(n, t) for j, (n, t) in enumerate(zip(chain.joint_names, chain.joint_types))
             if t in ("planar", "floating") and not (j == 0 and root)]
    if inner:
        raise PeerUnsupported(f"the {peer} adapter converts the coordinates of a free root only; joint(s) "
                              + ", ".join(f"{n!r} ({t})" for n, t in inner) + " inside the tree are not converted")
    if root and floating is None:
        raise PeerUnsupported(f"{peer} has no floating-base dynamics (its algorithms take the root fixed to the "
                              "world): load the robot without floating_base=True")
    return root


class FreeBase:
    """The change of coordinates between phasescrew's free base and a peer's (see the module docstring).

    ``components``: the peer's six base velocity components in its order, two
    of :data:`_COMPONENTS` (each covers three); ``offset``: the pose ``(4, 4)``
    of the peer's base frame ``F`` in the root link frame; ``classical``: the
    peer's linear base acceleration is ``v_F' + w_F x v_F``. ``base_index``
    (6 ints) and ``joint_index``: where the base components and our joints
    ``1 ..`` sit in the peer's velocity vector of length ``n_peer``.
    Call :meth:`at` with each state's ``q`` before the other methods.
    """

    def __init__(self, chain, components, base_index, joint_index, n_peer: int, *, offset=None,
                 classical: bool = False) -> None:
        if len(components) != 2 or any(c not in _COMPONENTS for c in components) or \
                {c[0] for c in components} != {"w", "v"}:
            raise ValueError(f"components must be one angular and one linear kind of {_COMPONENTS}: {components}")
        self.components = tuple(components)
        self.offset = np.eye(4) if offset is None else np.asarray(offset, dtype=float)
        self.X = adjoint(self.offset)                         # v_F = X v_b (body twists, angular first)
        self.classical = bool(classical)
        self.nv = chain.nv
        self.q_joints = np.array([chain.q_index[j] for j in range(1, len(chain.joint_names))], dtype=int)
        self.v_joints = np.array([chain.v_index[j] for j in range(1, len(chain.joint_names))], dtype=int)
        self.base_index = np.asarray(base_index, dtype=int)
        self.joint_index = np.asarray(joint_index, dtype=int)
        self.n_peer = int(n_peer)
        self.T = np.zeros((self.n_peer, self.nv))
        self.T[self.joint_index, self.v_joints] = 1.0

    # ----------------------------------------------------------------- the pose
    def at(self, q) -> FreeBase:
        """Set the state's pose: ``p``, ``R`` (root link), ``pF``, ``RF`` (the peer's frame), ``B`` and ``T``."""
        q = np.asarray(q, dtype=float)
        self.p = q[:3].copy()
        self.quat = q[3:7] / np.linalg.norm(q[3:7])
        self.R = quaternion_matrix(self.quat)
        self.RF = self.R @ self.offset[:3, :3]
        self.pF = self.p + self.R @ self.offset[:3, 3]
        S = np.zeros((6, 6))
        for k, c in enumerate(self.components):
            rows = slice(3 * k, 3 * k + 3)
            cols = slice(0, 3) if c[0] == "w" else slice(3, 6)
            S[rows, cols] = self.RF if c.endswith("world") else np.eye(3)
        self.B = S @ self.X
        self.T[np.ix_(self.base_index, np.arange(6))] = self.B
        return self

    def pose_F(self) -> np.ndarray:
        """The peer's base frame in the world, ``(4, 4)``."""
        H = np.eye(4)
        H[:3, :3], H[:3, 3] = self.RF, self.pF
        return H

    def quat_F(self) -> np.ndarray:
        """The quaternion ``(qx, qy, qz, qw)`` of the peer's frame ``RF`` (``quat`` when there is no offset)."""
        if np.array_equal(self.offset[:3, :3], np.eye(3)):
            return self.quat.copy()
        return matrix_quaternion(self.RF)

    def joints_q(self, q) -> np.ndarray:
        return np.asarray(q)[self.q_joints]

    # ----------------------------------------------------------------- vectors
    def rate(self, v) -> np.ndarray:
        """``T' v`` in the peer's velocity order (``(n_peer,)``; zero but in the base components)."""
        wF, vF = np.split(self.X @ np.asarray(v)[:6], 2)
        out = np.zeros(self.n_peer)
        for k, c in enumerate(self.components):
            if c == "v_world":
                out[self.base_index[3 * k:3 * k + 3]] = self.RF @ np.cross(wF, vF)
            elif c == "v_body" and self.classical:
                out[self.base_index[3 * k:3 * k + 3]] = np.cross(wF, vF)
        return out

    def velocity(self, v) -> np.ndarray:
        """The peer's velocity ``T v``."""
        return self.T @ np.asarray(v, dtype=float)

    def acceleration(self, v, a) -> np.ndarray:
        """The peer's acceleration ``T a + T' v``."""
        return self.T @ np.asarray(a, dtype=float) + self.rate(v)

    def from_acceleration(self, v, nu_dot) -> np.ndarray:
        """Our ``a = T^-1 (nu' - T' v)`` from the peer's acceleration ``nu'``."""
        d = np.asarray(nu_dot, dtype=float) - self.rate(v)
        out = np.empty(self.nv)
        out[:6] = np.linalg.solve(self.B, d[self.base_index])
        out[self.v_joints] = d[self.joint_index]
        return out

    def force(self, f_peer) -> np.ndarray:
        """Our generalized force ``T^T f_p`` from the peer's (in its velocity order)."""
        return self.T.T @ np.asarray(f_peer, dtype=float)

    def force_to_peer(self, tau) -> np.ndarray:
        """The peer's generalized force ``f_p`` with ``T^T f_p = tau`` (``T^-T tau``)."""
        tau = np.asarray(tau, dtype=float)
        out = np.zeros(self.n_peer)
        out[self.base_index] = np.linalg.solve(self.B.T, tau[:6])
        out[self.joint_index] = tau[self.v_joints]
        return out

    def mass(self, M_peer) -> np.ndarray:
        """``T^T M_p T``."""
        return self.T.T @ np.asarray(M_peer, dtype=float) @ self.T

    def jacobian(self, J_peer) -> np.ndarray:
        """``J_p T`` (columns in our velocity order)."""
        return np.asarray(J_peer, dtype=float) @ self.T


def origin_twist(H) -> np.ndarray:
    """``(6, 6)``: a body twist ``(w; v)`` of the frame at pose ``H`` (in the world) to its twist at the world
    origin in world axes, ``(R w; R v + p x R w)``."""
    R, p = np.asarray(H)[:3, :3], np.asarray(H)[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[3:, 3:] = R
    A[3:, :3] = _skew(p) @ R
    return A
