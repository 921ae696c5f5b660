"""Newton (PyPI ``newton``, on NVIDIA Warp) as a phasescrew implementation, in float32 on the CPU.

Precision: **float32** (:data:`DTYPE`): Newton's model and state arrays are
Warp ``float32`` and its inverse-dynamics functions take ``float32`` arrays
only, on the CPU as on a GPU; that is what its users run. Warp compiles its
kernels for the CPU on first use (about a minute per module on a loaded
2-core machine; cached in Warp's kernel cache afterwards).

Model: ``newton.ModelBuilder(up_axis=Z, gravity=chain.gravity)``, then
``builder.add_urdf(urdf, floating=False)`` -- Newton's URDF importer with
its defaults (fixed joints kept, ``<inertial>`` read) and the root attached
to the world -- of the URDF without its mesh geometry, then
``builder.finalize(device="cpu")``. The finalized model's
``joint_armature`` is zeroed (Newton adds it to ``M``). Joints are matched
by name (Newton labels them ``<robot>/<joint>``; ``model.joint_qd_start``
and ``joint_q_start`` give each one's coordinates).

Quantities, one ``State`` reused, per state ``newton.eval_fk(model, q, v,
state)`` (the state's ``joint_q``/``joint_qd`` set to the same) and
``newton.eval_inverse_dynamics_passive(model, state, mass_matrix=M,
gravity_force=g, coriolis_force=c)`` (float32 output arrays):

* ``mass_matrix``: ``M`` (its documented ``M(q)``).
* ``gravity_torque``: ``g`` (documented as ``dU/dq``, ``U = sum -m g . c``).
* ``bias_force``: ``c + g`` (``c`` is documented as ``C(q, v) v``).
* ``inverse_dynamics``: ``joint_f`` of ``newton.eval_inverse_dynamics_force``
  with ``joint_qdd = a`` and the three arrays above.

No ``forward_dynamics`` (Newton's solvers integrate a step; none returns the
acceleration ``M^-1 (tau - h)`` of a state), no energies, no Jacobian here.
Free bases, mimic couplings and planar/floating joints inside the tree are
:class:`PeerUnsupported`.

Importing this module imports neither Warp nor Newton; :func:`peer_version`
reads the installed version without importing them (Warp initialises
threads and a kernel cache at import, which the forked children of the
isolated run should not inherit).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._common import PeerUnsupported, check_joints, per_state, strip_mesh_geometry
from ._common import peer_version as _installed

PEER = "newton"
PACKAGE = "newton"
batched = True
#: Newton computes in float32.
DTYPE = "float32"

__all__ = ["PEER", "PACKAGE", "batched", "DTYPE", "peer_version", "prepare", "NewtonState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics"]


def peer_version() -> str:
    """``newton``'s installed version (raises ImportError naming the package when it or Warp is missing; neither
    is imported: Warp compiles its kernels at import)."""
    return _installed(PACKAGE, ("warp", "warp-lang"), ("newton", "newton"), find_only=True)


class NewtonState:
    """One chain's finalized Newton model on the CPU, a reusable state and float32 output arrays."""

    def __init__(self, chain) -> None:
        if chain.floating_base or chain.has_multi_dof_joints or any(m >= 0 for m in chain.mimic_master):
            raise PeerUnsupported("newton: this adapter converts fixed-base chains of 1-DoF joints only (no free "
                                  "base, mimic coupling or planar/floating joint)")
        import newton
        import warp as wp
        self.newton, self.wp, self.chain = newton, wp, chain
        gx, gy, gz = (float(x) for x in chain.gravity)
        builder = newton.ModelBuilder(up_axis=newton.Axis.Z, gravity=(gx, gy, gz))
        builder.add_urdf(strip_mesh_geometry(chain.urdf_text), floating=False)
        model = builder.finalize(device="cpu")
        armature, joint_type = model.joint_armature, model.joint_type
        qd_start_array, q_start_array = model.joint_qd_start, model.joint_q_start
        if armature is None or joint_type is None or qd_start_array is None or q_start_array is None:
            raise ValueError(f"newton on robot {chain.name!r}: its finalized model has no joints")
        armature.zero_()
        labels = [str(x).rsplit("/", 1)[-1] for x in model.joint_label]
        types = joint_type.numpy()
        qd_start, q_start = qd_start_array.numpy(), q_start_array.numpy()
        moving = [i for i in range(len(labels)) if qd_start[i + 1] > qd_start[i]]
        check_joints(chain, [labels[i] for i in moving], PEER)
        ids = [labels.index(n) for n in chain.joint_names]
        self.v_index = np.array([qd_start[i] for i in ids], dtype=int)
        self.q_index = np.array([q_start[i] for i in ids], dtype=int)
        self.nv, self.nq = int(model.joint_dof_count), int(model.joint_coord_count)
        self.types = types
        self.model = model
        self.state = model.state()
        zeros = dict(dtype=wp.float32, device="cpu")
        # Warp's arrays (its stubs type wp.zeros as a bare Array without zero_ and numpy)
        self.M: Any = wp.zeros((1, self.nv, self.nv), **zeros)
        self.g: Any = wp.zeros(self.nv, **zeros)
        self.c: Any = wp.zeros(self.nv, **zeros)
        self.f: Any = wp.zeros(self.nv, **zeros)

    def _array(self, x, n, index):
        full = np.zeros(n, dtype=np.float32)
        if x is not None:
            full[index] = x
        return self.wp.array(full, dtype=self.wp.float32, device="cpu")

    def passive(self, q, v=None):
        """``(M, g, c)`` of one state (float64 copies of Newton's float32 values, the chain's joints)."""
        jq, jqd = self._array(q, self.nq, self.q_index), self._array(v, self.nv, self.v_index)
        self.newton.eval_fk(self.model, jq, jqd, self.state)
        joint_q, joint_qd = self.state.joint_q, self.state.joint_qd
        if joint_q is None or joint_qd is None:
            raise ValueError(f"newton on robot {self.chain.name!r}: its state has no joint coordinates")
        joint_q.assign(jq)
        joint_qd.assign(jqd)
        for arr in (self.M, self.g, self.c):
            arr.zero_()
        self.newton.eval_inverse_dynamics_passive(self.model, self.state, mass_matrix=self.M, gravity_force=self.g,
                                                  coriolis_force=self.c)
        ix = self.v_index
        return (self.M.numpy()[0][np.ix_(ix, ix)].astype(float), self.g.numpy()[ix].astype(float),
                self.c.numpy()[ix].astype(float))

    def inverse(self, q, v, a):
        self.passive(q, v)
        self.f.zero_()
        self.newton.eval_inverse_dynamics_force(self.model, self.state, mass_matrix=self.M,
                                                joint_qdd=self._array(a, self.nv, self.v_index),
                                                coriolis_force=self.c, gravity_force=self.g, joint_f=self.f)
        return self.f.numpy()[self.v_index].astype(float)


def prepare(chain) -> NewtonState:
    """Import the chain's URDF with Newton's ``add_urdf`` and finalize the model on the CPU."""
    return NewtonState(chain)


@per_state
def mass_matrix(state: NewtonState, q) -> np.ndarray:
    """``(B, dof, dof)``: the ``mass_matrix`` of ``eval_inverse_dynamics_passive``."""
    return state.passive(q)[0]


@per_state
def gravity_torque(state: NewtonState, q) -> np.ndarray:
    """``(B, dof)``: the ``gravity_force`` of ``eval_inverse_dynamics_passive``."""
    return state.passive(q)[1]


@per_state
def bias_force(state: NewtonState, q, v) -> np.ndarray:
    """``(B, dof)``: ``coriolis_force + gravity_force`` of ``eval_inverse_dynamics_passive``."""
    _, g, c = state.passive(q, v)
    return c + g


@per_state
def inverse_dynamics(state: NewtonState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``joint_f`` of ``eval_inverse_dynamics_force`` with ``joint_qdd = a``."""
    return state.inverse(q, v, a)
