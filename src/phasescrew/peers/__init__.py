"""Adapters that run other rigid-body libraries ("peers") as phasescrew implementations.

Each ``phasescrew.peers.<name>`` module is a valid implementation for the
harness: ``PEER`` (its name), ``PACKAGE`` (the PyPI distribution it measures),
``peer_version()`` (imports the peer lazily and
raises ImportError naming the PyPI package when it is missing),
``prepare(chain)`` (builds the peer's model from ``chain.urdf_text`` once and
returns a per-chain state), and quantity functions that take that state
first: ``mass_matrix(state, q)``, ``gravity_torque(state, q)``,
``bias_force(state, q, v)`` (``C(q, v) v + g(q)``),
``inverse_dynamics(state, q, v, a)``, ``forward_dynamics(state, q, v, tau)``
(``M^-1 (tau - C v - g)``) and, where the peer offers them,
``kinetic_energy``, ``potential_energy``, ``space_jacobian`` and
``coriolis_matrix``. States are ``q`` ``(B, nq)`` and ``v, a, tau`` ``(B, nv)``
in ``chain.joint_names`` order (``nq == nv == dof`` but on a free base),
continuous joints as angles; ``batched = True``: the peers' APIs being per state, each quantity is written
for one state and made batched by :func:`phasescrew.contract.per_state` (the one loop over the states, the
input checks and the stacking); MJX, batched itself (``jax.vmap``), takes the batch whole. Every adapter
follows :class:`phasescrew.contract.PeerAdapter` (``PEER``, ``PACKAGE``, ``batched``, ``peer_version()``,
``prepare(chain)``; :mod:`.adapters` binds each to it for mypy), its version read by
:func:`phasescrew.contract.peer_version`.

A chain loaded with ``floating_base=True`` (a free root ``root_joint``: ``q``
starts with ``(x, y, z, qx, qy, qz, qw)``, ``v`` with the root's body twist
``(w; v)``, forces with the dual wrench ``(n; f)``) is built as the peer's own
floating-base model by the adapters of the peers that have one (drake,
mujoco, pybullet, idyntree, adam), each converting the peer's base
coordinates exactly (:mod:`._floating`; every module docstring says how);
the others, mimic-coupled chains (``mimic=True``) and planar or floating
joints inside the tree raise :class:`PeerUnsupported` with the reason.

Conventions every adapter converts to: the world is the URDF root link's
frame (the root fixed to the world at the identity); Jacobian columns
``(w; v)`` at the world origin; potential energy with Pinocchio's zero
(``E_p = -sum m g . c`` over the moving bodies; bodies fixed to the root
excluded); gravity ``chain.gravity``; the peer's armature, damping and
friction zeroed. An adapter never repairs the peer's reading of the URDF:
what the peer makes of a file is what is measured. What a peer cannot
represent raises :class:`PeerUnsupported` (reported as skipped with the
reason); what it refuses to load raises the peer's own error.

An adapter may declare ``DTYPE`` (``"float32"``, ``"float64"``): the precision the peer computes in; each
compared quantity then records it, and a failing one within the band of that precision is marked
``agrees_at_precision`` (:mod:`phasescrew.reference.precision`). Absent means float64.

Importing this package imports no peer.
"""

from ._common import PeerUnsupported

#: The adapter modules, in the order the issue lists them: the classical engines, the default set of
#: ``phasescrew conformance`` (``--peers all``).
PEERS = ("drake", "mujoco", "pybullet", "idyntree", "adam", "rtb", "urdf2casadi", "modern_robotics")

#: The engines of robot-learning work (JAX, Warp, Taichi/Quadrants; extra ``peers-learning``): selected by name
#: or all at once with ``--peers learning``. Kept out of the default set: several compile kernels for minutes on
#: a CPU (MJX's jit, Warp's and Genesis's kernels) and their packages take gigabytes (docs/peers-learning.md).
#: Each declares the precision it computes in (``DTYPE``: mjx, newton, genesis float32; mjx64, dart float64).
LEARNING_PEERS = ("mjx", "mjx64", "genesis", "newton", "jaxsim", "dart")

#: The peers that read an MJCF file natively (``--peers mjcf``): MuJoCo, and Pinocchio's own MJCF reader
#: (``pinocchio-mjcf``: Pinocchio as its users get it on the file, against the reference, which is Pinocchio's
#: algorithms on MuJoCo's reading). MJX, Newton and Genesis, where installed, are selected by name.
MJCF_PEERS = ("mujoco", "pinocchio-mjcf")


def module_name(peer: str) -> str:
    """The adapter module of a peer's row name (``pinocchio-mjcf`` -> ``pinocchio_mjcf``)."""
    return peer.replace("-", "_")


__all__ = ["PEERS", "LEARNING_PEERS", "MJCF_PEERS", "PeerUnsupported", "module_name"]
