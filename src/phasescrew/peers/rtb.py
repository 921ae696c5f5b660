"""Robotics Toolbox for Python (PyPI ``roboticstoolbox-python``) as a phasescrew implementation.

Model: ``roboticstoolbox.models.URDF.URDFRobot.URDF_file(io.StringIO(urdf))``
(the toolbox's URDF reader, which runs xacro on the text, then converts
each URDF link into a ``Link`` with an ETS), then ``roboticstoolbox.Robot(
links, name=...)``, once per chain in :func:`prepare`. The mesh
``<visual>``/``<collision>`` elements are removed first: the reader rejects
a mesh it cannot find (``package://`` URIs resolve nowhere here); nothing
else is changed. The base is the URDF root link with ``robot.base`` the
identity, so the root link's frame is the world frame. Gravity is the
chain's (``robot.gravity``). Zeroed on every link: ``Jm`` (motor inertia,
the toolbox's armature ``G^2 Jm``), ``B`` (viscous friction — the reader
copies the URDF's ``<dynamics friction>`` there) and ``Tc`` (Coulomb
friction). A joint is matched by name through its child link: the toolbox
names each ``Link`` after the URDF link that the joint moves, and ``jindex``
gives its place in ``q``.

Quantities (the toolbox's calls take one state ``(n,)`` in ``jindex`` order):

* ``mass_matrix``: ``robot.inertia(q)``.
* ``gravity_torque``: ``robot.gravload(q, gravity=g)``.
* ``bias_force``: ``robot.rne(q, v, 0, gravity=g)``.
* ``inverse_dynamics``: ``robot.rne(q, v, a, gravity=g)``.
* ``forward_dynamics``: ``robot.accel(q, v, tau, gravity=g)``.
* ``coriolis_matrix``: ``robot.coriolis(q, v)`` (the toolbox's matrix with
  ``C(q, v) v`` the velocity terms of ``rne``; which of the many such
  matrices it is, is what the comparison with Pinocchio's
  Christoffel-consistent one shows).
* ``space_jacobian``: for joint ``j``, the last column of
  ``robot.jacob0(q, end=child_link_j)`` (the toolbox's base-frame Jacobian
  ``(v; w)`` of the origin ``p`` of that link's frame, ``robot.fkine(q,
  end=child_link_j).t``), moved to the world origin ``v_O = v_p - w x p``
  and reordered to ``(w; v)``. The last column of the Jacobian of joint
  ``j``'s own child link is joint ``j``'s screw.

No energies (the toolbox has none).

A chain loaded with ``floating_base=True``, with ``mimic=True`` coupling, or with planar or
floating joints is :class:`PeerUnsupported` with the reason
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

import io

import numpy as np

from ._common import check_joints, per_state, require, strip_mesh_geometry, urdf_outline
from ._common import peer_version as _installed
from ._floating import require_floating_support

PEER = "rtb"
PACKAGE = "roboticstoolbox-python"
batched = True

#: What Robotics Toolbox 1.5.0 is known to do with a URDF (catalogue id -> the behaviour), evidence for the
#: diagnosis (:mod:`phasescrew.diagnosis.evidence`); each is shown on a minimal URDF in the peer findings.
KNOWN_BEHAVIOURS = {
    "axis_sign": "its dynamics (rne) ignore the sign of a negative joint axis, while its Jacobian (jacob0) uses it",
    "fixed_bodies": "it hangs a second fixed sibling on the first, and places a joint after a fixed link from its "
                    "moving body's frame (the fixed offset lost for the joints that follow)",
    "axis_cardinal": "its URDF reader (models/URDF/URDFRobot.py) turns a non-cardinal axis into z by rotating the joint "
                     "frame with angvec2r(norm, unit): by the axis vector's norm, 1 rad, about the axis, not by the "
                     "rotation taking z onto it (roboticstoolbox-python 1.5.0: a random serial chain of non-cardinal "
                     "axes agrees to 6e-16 once so read)",
}

__all__ = ["PEER", "PACKAGE", "batched", "KNOWN_BEHAVIOURS",
           "peer_version", "prepare", "RtbState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "coriolis_matrix", "space_jacobian"]


def peer_version() -> str:
    """The installed ``roboticstoolbox-python`` version (raises ImportError when it is missing)."""
    return _installed(PACKAGE, "roboticstoolbox")


class RtbState:
    """A Robotics Toolbox ``Robot`` of one chain and the joint index map."""

    def __init__(self, chain) -> None:
        rtb = require("roboticstoolbox", "roboticstoolbox-python")
        from roboticstoolbox.models.URDF.URDFRobot import URDF_file
        self.chain = chain
        require_floating_support(chain, PEER, floating=None)    # fixed bases of 1-DoF joints only
        links, name, _ = URDF_file(io.StringIO(strip_mesh_geometry(chain.urdf_text)))
        robot = rtb.Robot(links, name=name)
        for link in robot.links:
            if link.isjoint:
                link.Jm = 0.0
                link.B = 0.0
                link.Tc = [0.0, 0.0]
        self.gravity = np.asarray(chain.gravity, dtype=float)
        robot.gravity = self.gravity
        self.robot = robot
        outline = urdf_outline(chain.urdf_text)
        by_link = {link.name: link for link in robot.links if link.isjoint}
        child = {outline.child_link(j): j for j in outline.joints if outline.joints[j][0] != "fixed"}
        check_joints(chain, [child.get(n, f"<link {n}>") for n in by_link], PEER)
        if robot.n != chain.dof:
            raise ValueError(f"rtb on robot {chain.name!r}: {robot.n} joints for {chain.dof}")
        self.links = [by_link[outline.child_link(j)] for j in chain.joint_names]
        self.v_index = np.array([link.jindex for link in self.links])

    def to_peer(self, x) -> np.ndarray:
        out = np.zeros(self.chain.dof)
        out[self.v_index] = x
        return out

    def from_peer(self, x) -> np.ndarray:
        return np.asarray(x, dtype=float).reshape(-1)[self.v_index]


def prepare(chain) -> RtbState:
    """Read the chain's URDF with the Robotics Toolbox once."""
    return RtbState(chain)


@per_state
def mass_matrix(state: RtbState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``robot.inertia(q)``."""
    n = state.chain.dof
    return np.asarray(state.robot.inertia(state.to_peer(q))).reshape(n, n)[np.ix_(state.v_index, state.v_index)]


@per_state
def gravity_torque(state: RtbState, q) -> np.ndarray:
    """``(B, dof)``: ``robot.gravload(q)``."""
    return state.from_peer(state.robot.gravload(state.to_peer(q), gravity=state.gravity))


def _rne(state, q, v, a):
    return state.from_peer(state.robot.rne(state.to_peer(q), state.to_peer(v), state.to_peer(a),
                                           gravity=state.gravity))


@per_state
def bias_force(state: RtbState, q, v) -> np.ndarray:
    """``(B, dof)``: ``robot.rne(q, v, 0)``."""
    return _rne(state, q, v, np.zeros(state.chain.dof))


@per_state
def inverse_dynamics(state: RtbState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``robot.rne(q, v, a)``."""
    return _rne(state, q, v, a)


@per_state
def forward_dynamics(state: RtbState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``robot.accel(q, v, tau)``."""
    return state.from_peer(state.robot.accel(state.to_peer(q), state.to_peer(v), state.to_peer(tau),
                                             gravity=state.gravity))


@per_state
def coriolis_matrix(state: RtbState, q, v) -> np.ndarray:
    """``(B, dof, dof)``: ``robot.coriolis(q, v)``."""
    n = state.chain.dof
    C = np.asarray(state.robot.coriolis(state.to_peer(q), state.to_peer(v))).reshape(n, n)
    return C[np.ix_(state.v_index, state.v_index)]


@per_state
def space_jacobian(state: RtbState, q) -> np.ndarray:
    """``(B, 6, dof)``: per joint, the last column of ``jacob0`` of its child link, at the world origin."""
    robot = state.robot
    qp = state.to_peer(q)
    J = np.empty((6, state.chain.dof))
    for j, link in enumerate(state.links):
        col = np.asarray(robot.jacob0(qp, end=link))[:, -1]
        p = np.asarray(robot.fkine(qp, end=link).t)
        v, w = col[:3], col[3:]
        J[:3, j] = w
        J[3:, j] = v - np.cross(w, p)
    return J
