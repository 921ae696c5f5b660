"""urdf2casadi (PyPI ``urdf2casadi``) as a phasescrew implementation.

Model: ``urdfparser.URDFparser().from_string(urdf)`` (urdf2casadi reads
the URDF with ``urdf_parser_py`` and never opens meshes, so the text is
passed unchanged), then one CasADi function per quantity for the chain
from ``root`` to ``tip``, built once per chain in :func:`prepare`.
urdf2casadi models a single root-to-tip chain: ``root`` is the URDF root
link and ``tip`` the deepest link whose path from the root passes every
moving joint (the adapter's choice, a user's natural one: the end of the
arm, tool frames included). A robot whose moving joints are not all on one
such path, or that has links with mass off that path (they would be
silently left out), raises :class:`PeerUnsupported` ("serial chains
only"). Bodies fixed to the root play no role (urdf2casadi drops them too).
The root link's frame is the world frame. Gravity is the chain's, passed to
the functions that take it. urdf2casadi has no armature; its URDF
friction and damping appear only in ``get_friction_matrices``, which this
adapter does not use. Joints are matched by name: the order of urdf2casadi's
``q`` is the chain's joints from root to tip (``get_joint_info``), mapped
to ``chain.joint_names``. Continuous joints are revolute joints there.

Quantities (CasADi functions evaluated per state, ``.full()``):

* ``mass_matrix``: ``get_inertia_matrix_crba(root, tip)(q)``.
* ``gravity_torque``: ``get_gravity_rnea(root, tip, g)(q)``.
* ``bias_force``: ``get_inverse_dynamics_rnea(root, tip, gravity=g)(q, v, 0)``.
* ``inverse_dynamics``: ``get_inverse_dynamics_rnea(root, tip, gravity=g)(q, v, a)``.
* ``forward_dynamics``: ``get_forward_dynamics_aba(root, tip, gravity=g)(q, v, tau)``.

urdf2casadi's ``get_coriolis_rnea`` returns the vector ``C(q, v) v``, not a
matrix, so there is no ``coriolis_matrix``; no energies and no Jacobian
(``get_forward_kinematics`` gives poses only).

A chain loaded with ``floating_base=True``, with ``mimic=True`` coupling, or with planar or
floating joints is :class:`PeerUnsupported` with the reason
(:func:`~phasescrew.peers._floating.require_floating_support`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._common import PeerUnsupported, parse_urdf_xml, per_state, require, urdf_outline
from ._common import peer_version as _installed
from ._floating import require_floating_support

PEER = "urdf2casadi"
PACKAGE = "urdf2casadi"
batched = True

#: What urdf2casadi 1.0.0 is known to do with a URDF (catalogue id -> the behaviour), evidence for the
#: diagnosis (:mod:`phasescrew.diagnosis.evidence`); shown on minimal URDFs in the peer findings.
KNOWN_BEHAVIOURS = {
    "inertial_rotation": "it ignores the rotation (rpy) of a link's inertial frame",
    "fixed_bodies": "it counts a fixed joint named like its child link (and that link) twice",
}

__all__ = ["PEER", "PACKAGE", "batched", "KNOWN_BEHAVIOURS",
           "peer_version", "prepare", "Urdf2casadiState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics"]


def peer_version() -> str:
    """The installed ``urdf2casadi`` version (raises ImportError when it or CasADi is missing)."""
    return _installed(PACKAGE, "urdf2casadi.urdfparser")


def _masses(text: str) -> dict[str, float]:
    out = {}
    for link in parse_urdf_xml(text).findall("link"):
        m = link.find("inertial/mass")
        try:
            out[link.get("name", "")] = float(m.get("value", "")) if m is not None else 0.0
        except (TypeError, ValueError):
            out[link.get("name", "")] = 0.0
    return out


def serial_path(chain) -> tuple[str, str, list[str]]:
    """``(root, tip, links on the path)`` for urdf2casadi, or raise PeerUnsupported."""
    outline = urdf_outline(chain.urdf_text)
    parent = {child: (name, par) for name, (_, par, child) in outline.joints.items()}
    moving = set(chain.joint_names)

    def path(link):
        links, joints = [link], []
        while link in parent:
            name, link = parent[link]
            joints.append(name)
            links.append(link)
        return links[::-1], set(joints)

    has_child = {par for _, par, _ in outline.joints.values()}
    candidates = []
    for leaf in outline.links:
        if leaf in has_child:
            continue
        links, joints = path(leaf)
        if moving <= joints:
            candidates.append((len(links), leaf, links))
    if not candidates:
        raise PeerUnsupported(f"urdf2casadi models one root-to-tip chain; the moving joints of {chain.name!r} "
                              "are not all on one path from the root (a tree)")
    _, tip, links = max(candidates)
    masses = _masses(chain.urdf_text)
    off = sorted(name for name, m in masses.items()
                 if m > 0 and name not in links and name not in outline.fixed_to_root)
    if off:
        raise PeerUnsupported(f"urdf2casadi models one root-to-tip chain ({outline.root} to {tip}); links with "
                              f"mass off that chain would be left out: {', '.join(off)}")
    return outline.root, tip, links


class Urdf2casadiState:
    """urdf2casadi's CasADi functions for one chain and the joint index map."""

    #: ``casadi.jacobian`` of its RNEA as one ``casadi.Function``, built at the first derivative (:func:`_jacobians`)
    dID: Any = None

    def __init__(self, chain) -> None:
        parser_module = require("urdf2casadi.urdfparser", "urdf2casadi")
        self.chain = chain
        require_floating_support(chain, PEER, floating=None)    # fixed bases of 1-DoF joints only
        root, tip, _ = serial_path(chain)
        self.root, self.tip = root, tip
        parser = parser_module.URDFparser()
        parser.from_string(chain.urdf_text)
        names = list(parser.get_joint_info(root, tip)[1])     # the actuated joints, root to tip
        if sorted(names) != sorted(chain.joint_names):
            twice = sorted({n for n in names if names.count(n) > 1})
            hint = (f" (urdf2casadi lists {', '.join(twice)} twice: a joint that has the name of a link is "
                    "read as both)") if twice else ""
            raise ValueError(f"urdf2casadi on robot {chain.name!r}: its actuated joints root to tip {names} "
                             f"differ from phasescrew's {list(chain.joint_names)}{hint}")
        self.v_index = np.array([names.index(n) for n in chain.joint_names])
        g = [float(x) for x in chain.gravity]
        self.M = parser.get_inertia_matrix_crba(root, tip)
        self.G = parser.get_gravity_rnea(root, tip, g)
        self.ID = parser.get_inverse_dynamics_rnea(root, tip, gravity=g)
        self.FD = parser.get_forward_dynamics_aba(root, tip, gravity=g)

    def to_peer(self, x) -> np.ndarray:
        out = np.zeros(self.chain.dof)
        out[self.v_index] = x
        return out

    def from_peer(self, x) -> np.ndarray:
        return np.asarray(x.full() if hasattr(x, "full") else x, dtype=float).reshape(-1)[self.v_index]


def prepare(chain) -> Urdf2casadiState:
    """Build urdf2casadi's functions for the chain once."""
    return Urdf2casadiState(chain)


@per_state
def mass_matrix(state: Urdf2casadiState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``get_inertia_matrix_crba``."""
    n = state.chain.dof
    return np.asarray(state.M(state.to_peer(q)).full()).reshape(n, n)[np.ix_(state.v_index, state.v_index)]


@per_state
def gravity_torque(state: Urdf2casadiState, q) -> np.ndarray:
    """``(B, dof)``: ``get_gravity_rnea``."""
    return state.from_peer(state.G(state.to_peer(q)))


@per_state
def bias_force(state: Urdf2casadiState, q, v) -> np.ndarray:
    """``(B, dof)``: ``get_inverse_dynamics_rnea(q, v, 0)``."""
    return state.from_peer(state.ID(state.to_peer(q), state.to_peer(v), np.zeros(state.chain.dof)))


@per_state
def inverse_dynamics(state: Urdf2casadiState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``get_inverse_dynamics_rnea(q, v, a)``."""
    return state.from_peer(state.ID(state.to_peer(q), state.to_peer(v), state.to_peer(a)))


@per_state
def forward_dynamics(state: Urdf2casadiState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``get_forward_dynamics_aba(q, v, tau)``."""
    return state.from_peer(state.FD(state.to_peer(q), state.to_peer(v), state.to_peer(tau)))


# --------------------------------------------------------------------------- derivatives (CONTRACTS.md names)
#
# CasADi's automatic differentiation of urdf2casadi's own inverse dynamics: ``casadi.jacobian`` of
# ``get_inverse_dynamics_rnea(root, tip, gravity=g)(q, v, a)`` with respect to ``q`` and ``v`` (MX symbols),
# made a ``casadi.Function`` once per chain and evaluated per state in urdf2casadi's joint order.

#: How this adapter's derivative quantities are computed.
derivative_method = "autodiff"


def _jacobians(state: Urdf2casadiState):
    if state.dID is None:
        import casadi as cs
        n = state.chain.dof
        q, v, a = cs.MX.sym("q", n), cs.MX.sym("v", n), cs.MX.sym("a", n)
        tau = state.ID(q, v, a)
        state.dID = cs.Function("dID", [q, v, a], [cs.jacobian(tau, q), cs.jacobian(tau, v)])
    return state.dID


def _inverse_jacobians(state: Urdf2casadiState, q, v, a) -> tuple[np.ndarray, np.ndarray]:
    """``(dtau_dq, dtau_dv)`` of one state, in the chain's joint order."""
    ix = np.ix_(state.v_index, state.v_index)
    dq, dv = _jacobians(state)(state.to_peer(q), state.to_peer(v), state.to_peer(a))
    return np.asarray(dq)[ix], np.asarray(dv)[ix]


@per_state
def dtau_dq(state: Urdf2casadiState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of urdf2casadi's RNEA with respect to ``q``."""
    return _inverse_jacobians(state, q, v, a)[0]


@per_state
def dtau_dv(state: Urdf2casadiState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``casadi.jacobian`` of urdf2casadi's RNEA with respect to ``v``."""
    return _inverse_jacobians(state, q, v, a)[1]
