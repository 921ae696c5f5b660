"""Modern Robotics (PyPI ``modern-robotics``, Lynch and Park's library) as a phasescrew implementation.

Modern Robotics has no URDF reader: its dynamics take the product-of-
exponentials description of a serial chain, ``Slist`` (the joints' space
screws at home, columns ``(w; v)``), ``Mlist`` (the home pose of each link
frame ``{i}`` relative to ``{i-1}``, then of an end-effector frame) and
``Glist`` (each link's 6x6 spatial inertia in its frame ``{i}``). This
adapter builds those from the URDF text once per chain (:func:`prepare`),
as a user of the library must, with these rules (the adapter's, stated so
that a disagreement can be traced to them):

* poses from ``<origin xyz rpy>``, ``R = Rz(yaw) Ry(pitch) Rx(roll)``;
  a missing ``<origin>`` is the identity, a missing ``<axis>`` is (1, 0, 0),
  the axis is normalised; the world is the root link's frame;
* ``S_j = (w; -w x p)`` for a revolute or continuous joint with world axis
  ``w`` through the joint origin ``p`` at home, ``(0; w)`` for a prismatic one;
* link ``j`` is joint ``j``'s child link together with every link fixed
  below it (masses added, inertias moved with the parallel-axis theorem);
  the inertial's rotation is applied, ``R I R^T``; bodies fixed to the
  root are left out (they do not move);
* frame ``{j}`` is at link ``j``'s centre of mass with the axes of joint
  ``j``'s child link frame (at the child link origin for a massless link), so
  ``G_j = [[I_c, 0], [0, m 1]]`` with ``I_c`` about the centre of mass in
  those axes (the form of the book's examples);
* the end-effector frame is ``{n}`` itself and ``Ftip = 0``.

Modern Robotics models serial chains only: a tree raises
:class:`PeerUnsupported`. It has no joint friction, damping or armature.
Joints are matched by name (the chain's joints root to tip, mapped to
``chain.joint_names``). This row checks Modern Robotics' algorithms on
this conversion; what another user's conversion would give is not measured.

Quantities (per state, ``g = chain.gravity``):

* ``mass_matrix``: ``mr.MassMatrix(q, Mlist, Glist, Slist)``.
* ``gravity_torque``: ``mr.GravityForces(q, g, Mlist, Glist, Slist)``.
* ``bias_force``: ``mr.InverseDynamics(q, v, 0, g, 0, Mlist, Glist, Slist)``.
* ``inverse_dynamics``: ``mr.InverseDynamics(q, v, a, g, 0, Mlist, Glist, Slist)``.
* ``forward_dynamics``: ``mr.ForwardDynamics(q, v, tau, g, 0, Mlist, Glist, Slist)``.
* ``space_jacobian``: ``mr.JacobianSpace(Slist, q)`` (columns ``(w; v)`` at the
  space-frame origin: phasescrew's convention already).

No energies and no ``coriolis_matrix`` (``VelQuadraticForces`` is ``C(q, v) v``).

A chain loaded with ``floating_base=True``, with ``mimic=True`` coupling, or with planar or
floating joints is :class:`PeerUnsupported` with the reason
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import math

import numpy as np

from ._common import PeerUnsupported, parse_urdf_xml, per_state, require, urdf_outline
from ._common import peer_version as _installed
from ._floating import require_floating_support

PEER = "modern_robotics"
PACKAGE = "modern-robotics"
batched = True

__all__ = ["PEER", "PACKAGE", "batched", "peer_version", "prepare", "ModernRoboticsState", "mr_description",
           "mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics", "space_jacobian"]


def peer_version() -> str:
    """The installed ``modern-robotics`` version (raises ImportError when it is missing)."""
    return _installed(PACKAGE, "modern_robotics")


def _floats(text, default, count=3):
    if text is None:
        return np.array(default, dtype=float)
    values = [float(x) for x in text.split()]
    if len(values) != count:
        raise ValueError(f"expected {count} numbers, got {text!r}")
    return np.array(values)


def _rpy(r, p, y) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def _pose(origin) -> np.ndarray:
    T = np.eye(4)
    if origin is not None:
        T[:3, :3] = _rpy(*_floats(origin.get("rpy"), (0, 0, 0)))
        T[:3, 3] = _floats(origin.get("xyz"), (0, 0, 0))
    return T


def _inertial(link):
    """``(m, c, I_c)`` of a link in its own frame (``I_c`` about the centre of mass, link axes)."""
    el = link.find("inertial")
    if el is None or el.find("mass") is None:
        return 0.0, np.zeros(3), np.zeros((3, 3))
    T = _pose(el.find("origin"))
    m = float(el.find("mass").get("value"))
    i = el.find("inertia")
    get = (lambda k: float(i.get(k, 0.0))) if i is not None else (lambda k: 0.0)
    I = np.array([[get("ixx"), get("ixy"), get("ixz")],
                  [get("ixy"), get("iyy"), get("iyz")],
                  [get("ixz"), get("iyz"), get("izz")]])
    R = T[:3, :3]
    return m, T[:3, 3], R @ I @ R.T


def mr_description(chain) -> tuple[list[str], np.ndarray, list[np.ndarray], list[np.ndarray]]:
    """``(joint names root to tip, Slist (6, n), Mlist (n + 1 poses), Glist (n spatial inertias))``."""
    outline = urdf_outline(chain.urdf_text)
    root = parse_urdf_xml(chain.urdf_text)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = {el.get("name"): el for el in root.findall("joint")}
    children: dict[str, list[str]] = {}
    for name, (_, parent, _) in outline.joints.items():
        children.setdefault(parent, []).append(name)

    home = {outline.root: np.eye(4)}          # link frames at q = 0, world = root
    order = [outline.root]
    for link in order:
        for j in children.get(link, []):
            child = outline.child_link(j)
            home[child] = home[link] @ _pose(joints[j].find("origin"))
            order.append(child)

    moving = [j for j in outline.joints if outline.joints[j][0] != "fixed"]
    owner: dict = {}                                 # link -> the moving joint whose body it belongs to
    for link in order[1:]:
        j = next(name for name, (_, _, child) in outline.joints.items() if child == link)
        kind, parent, _ = outline.joints[j]
        owner[link] = j if kind != "fixed" else owner.get(parent)
    serial, parent_joint = [], None
    for j in moving:
        up = owner.get(outline.joints[j][1])
        if up != parent_joint or j in serial:
            break
        serial.append(j)
        parent_joint = j
    if len(serial) != len(moving):
        raise PeerUnsupported("Modern Robotics models serial chains only; the moving joints of "
                              f"{chain.name!r} form a tree")

    S = np.zeros((6, len(serial)))
    Mlist, Glist = [], []
    previous = np.eye(4)
    for k, j in enumerate(serial):
        el = joints[j]
        child = outline.child_link(j)
        T = home[child]
        axis = _floats(ax.get("xyz") if (ax := el.find("axis")) is not None else None, (1, 0, 0))
        w = T[:3, :3] @ (axis / np.linalg.norm(axis))
        S[:, k] = np.r_[np.zeros(3), w] if outline.joints[j][0] == "prismatic" else np.r_[w, -np.cross(w, T[:3, 3])]
        m, h, I_o = 0.0, np.zeros(3), np.zeros((3, 3))      # mass, first moment, inertia about world origin
        for link in (l for l in order if owner.get(l) == j):
            mi, ci, Ii = _inertial(links[link])
            R, c = home[link][:3, :3], home[link][:3, :3] @ ci + home[link][:3, 3]
            m += mi
            h += mi * c
            I_o += R @ Ii @ R.T + mi * (c @ c * np.eye(3) - np.outer(c, c))
        c = h / m if m > 0 else T[:3, 3]
        I_c = I_o - m * (c @ c * np.eye(3) - np.outer(c, c))
        frame = np.eye(4)
        frame[:3, :3], frame[:3, 3] = T[:3, :3], c
        R = frame[:3, :3]
        G = np.zeros((6, 6))
        G[:3, :3] = R.T @ I_c @ R
        G[3:, 3:] = m * np.eye(3)
        Mlist.append(np.linalg.inv(previous) @ frame)
        Glist.append(G)
        previous = frame
    Mlist.append(np.eye(4))
    return serial, S, Mlist, Glist


class ModernRoboticsState:
    """The Modern Robotics description (Slist, Mlist, Glist) of one chain."""

    def __init__(self, chain) -> None:
        self.mr = require("modern_robotics", "modern-robotics")
        self.chain = chain
        require_floating_support(chain, PEER, floating=None)    # fixed bases of 1-DoF joints only
        names, self.Slist, self.Mlist, self.Glist = mr_description(chain)
        if sorted(names) != sorted(chain.joint_names):
            raise ValueError(f"modern_robotics on robot {chain.name!r}: joints {names} differ from "
                             f"{list(chain.joint_names)}")
        self.v_index = np.array([names.index(n) for n in chain.joint_names])
        self.g = np.asarray(chain.gravity, dtype=float)
        self.Ftip = np.zeros(6)

    def to_peer(self, x) -> np.ndarray:
        out = np.zeros(self.chain.dof)
        out[self.v_index] = x
        return out

    def from_peer(self, x) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(-1)[self.v_index]

    def rnea(self, qb, vb, ab) -> np.ndarray:
        return self.from_peer(self.mr.InverseDynamics(self.to_peer(qb), self.to_peer(vb), self.to_peer(ab), self.g,
                                                      self.Ftip, self.Mlist, self.Glist, self.Slist))


def prepare(chain) -> ModernRoboticsState:
    """Convert the chain's URDF into Modern Robotics' Slist, Mlist, Glist once."""
    return ModernRoboticsState(chain)


@per_state
def mass_matrix(state: ModernRoboticsState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``MassMatrix``."""
    n = state.chain.dof
    M = np.asarray(state.mr.MassMatrix(state.to_peer(q), state.Mlist, state.Glist, state.Slist)).reshape(n, n)
    return M[np.ix_(state.v_index, state.v_index)]


@per_state
def gravity_torque(state: ModernRoboticsState, q) -> np.ndarray:
    """``(B, dof)``: ``GravityForces``."""
    return state.from_peer(state.mr.GravityForces(state.to_peer(q), state.g, state.Mlist, state.Glist, state.Slist))


@per_state
def bias_force(state: ModernRoboticsState, q, v) -> np.ndarray:
    """``(B, dof)``: ``InverseDynamics(q, v, 0)``."""
    return state.rnea(q, v, np.zeros(state.chain.dof))


@per_state
def inverse_dynamics(state: ModernRoboticsState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``InverseDynamics(q, v, a)``."""
    return state.rnea(q, v, a)


@per_state
def forward_dynamics(state: ModernRoboticsState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``ForwardDynamics(q, v, tau)``."""
    return state.from_peer(state.mr.ForwardDynamics(state.to_peer(q), state.to_peer(v), state.to_peer(tau), state.g,
                                                    state.Ftip, state.Mlist, state.Glist, state.Slist))


@per_state
def space_jacobian(state: ModernRoboticsState, q) -> np.ndarray:
    """``(B, 6, dof)``: ``JacobianSpace(Slist, q)``."""
    return np.asarray(state.mr.JacobianSpace(state.Slist, state.to_peer(q)))[:, state.v_index]
