"""MuJoCo MJX (PyPI ``mujoco-mjx``, on JAX) as a phasescrew implementation, in its float32 default.

Precision: **float32** (:data:`DTYPE`), JAX's default, which is what an MJX
user gets unless they enable x64. :mod:`phasescrew.peers.mjx64` is the same
adapter with x64 enabled. The precision is set per adapter, never globally:
every JAX call of this module runs inside ``jax.enable_x64(False)`` (the
context manager of JAX's ``jax_enable_x64`` flag; ``mjx64`` uses
``jax.enable_x64(True)``), the model is put on the device inside it (so its
arrays are float32 here, float64 there) and the inputs are cast to that
dtype; a jitted function traced under one setting is never reused under the
other (each prepared state jits its own). So ``mjx`` and ``mjx64`` give
their own precision whether they run in separate child processes (the
conformance default) or one after the other in one process
(``--no-isolate``); tests/peers/test_peers_learning.py checks both orders.

Model: the MuJoCo model exactly as :mod:`phasescrew.peers.mujoco` builds it
(``mujoco.MjModel.from_xml_string`` of the URDF without its mesh geometry;
armature, damping, friction and stiffness zeroed; constraints disabled;
the chain's gravity), then ``mjx.put_model(model)`` -- how MJX users get an
MJX model: from a compiled ``MjModel``. ``mjENBL_ENERGY`` is cleared first:
MJX refuses it (``put_model`` raises ``NotImplementedError:
mjENBL_ENERGY``), so MJX gives no energies here. ``mjx.make_data(model)``
is the data every state starts from.

Quantities, all states at once (``jax.jit(jax.vmap(...))`` of one function,
traced once per batch size: the batched way MJX is used), each state's
``qpos``/``qvel``/``qfrc_applied`` set on that data:

* ``mass_matrix``: ``mjx.full_m(model, mjx.forward(model, d))``.
* ``bias_force``: ``d.qfrc_bias`` after ``mjx.forward`` (``C(q, v) v + g``).
* ``gravity_torque``: ``d.qfrc_bias`` of ``mjx.fwd_velocity`` with
  ``qvel = 0`` on the position stage of that data.
* ``inverse_dynamics``: ``d.qfrc_inverse`` of ``mjx.inverse`` with
  ``qacc = a``.
* ``forward_dynamics``: ``d.qacc`` of ``mjx.forward`` with
  ``qfrc_applied = tau``.
* ``space_jacobian``: per joint, ``mjx.jac(model, d, point=0, body)`` of
  the joint's body at the world origin (``jacr`` the angular rows, ``jacp``
  the linear ones, stacked ``(w; v)``; MJX returns them ``(nv, 3)``).

The quantities of one call are computed together and kept for the next
call with the same states (the harness asks for ``M`` and ``g`` at the same
``q``), so one batch costs one compilation. The results are converted to
float64 numpy arrays for the comparison: the values are the peer's
float32 numbers. Free bases, mimic couplings and planar/floating joints
inside the tree raise :class:`PeerUnsupported` (MJX has free joints; this
adapter does not convert their coordinates).

Importing this module imports neither JAX nor MJX; :func:`peer_version`
reads the installed package's version without importing JAX (JAX in the
parent would be inherited by the forked children of the isolated run).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._common import PeerUnsupported, as_states
from ._common import peer_version as _installed

PEER = "mjx"
PACKAGE = "mujoco-mjx"
#: MJX computes a batch at once (``jax.vmap``): its functions take the ``(B, n)`` arrays whole.
batched = True
#: The precision MJX computes in here (the numbers compared are its float32 values).
DTYPE = "float32"

__all__ = ["PEER", "PACKAGE", "batched", "DTYPE", "peer_version", "prepare", "MjxState", "mass_matrix", "gravity_torque",
           "bias_force", "inverse_dynamics", "forward_dynamics", "space_jacobian", "dtau_dq", "dtau_dv",
           "derivative_method"]


def peer_version() -> str:
    """``mujoco-mjx``'s installed version (raises ImportError naming the package when MJX or JAX is missing)."""
    return mjx_version()


def mjx_version() -> str:
    """The version of ``mujoco-mjx`` with ``jax`` findable, without importing either (JAX's import takes seconds)."""
    return _installed(PACKAGE, ("jax", "jax"), ("mujoco", "mujoco"), find_only=True)


class MjxState:
    """One chain's MJX model and data at one precision, and the jitted batch of every quantity."""

    def __init__(self, chain, x64: bool, peer: str) -> None:
        if chain.floating_base or chain.has_multi_dof_joints or any(m >= 0 for m in chain.mimic_master):
            raise PeerUnsupported(f"{peer}: this adapter converts fixed-base chains of 1-DoF joints only "
                                  "(no free base, mimic coupling or planar/floating joint)")
        import jax
        import mujoco
        from mujoco import mjx

        from .mujoco import MujocoState
        self.jax, self.mjx, self.x64, self.chain = jax, mjx, bool(x64), chain
        host = MujocoState(chain)               # the MuJoCo model as phasescrew.peers.mujoco builds it
        host.model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_ENERGY)    # MJX refuses the flag
        self.v_index = host.v_index
        self.q_index = host.q_index
        self.nq, self.nv = host.model.nq, host.model.nv
        with jax.enable_x64(self.x64):
            self.model = mjx.put_model(host.model)
            self.data = mjx.make_data(self.model)
            self.dtype = self.data.qpos.dtype
        self.bodies = np.array(host.body, dtype=int)
        self._fn: Any = None
        self._last: tuple | None = None
        self.dfn: Any = None        # jax.jacfwd of the inverse dynamics, jitted at the first derivative

    def _batch(self):
        jax, mjx, m, d0 = self.jax, self.mjx, self.model, self.data
        import jax.numpy as jnp
        bodies = jnp.asarray(self.bodies)

        def one(q, v, a, tau):
            d = mjx.forward(m, d0.replace(qpos=q, qvel=v, qfrc_applied=tau))
            M = mjx.full_m(m, d)
            dg = mjx.fwd_velocity(m, d.replace(qvel=jnp.zeros_like(v)))
            di = mjx.inverse(m, d.replace(qacc=a))
            point = jnp.zeros(3, dtype=q.dtype)
            jacp, jacr = jax.vmap(lambda b: mjx.jac(m, d, point, b))(bodies)    # (n, nv, 3) each
            return {"M": M, "h": d.qfrc_bias, "g": dg.qfrc_bias, "tau": di.qfrc_inverse, "qacc": d.qacc,
                    "jacp": jacp, "jacr": jacr}
        return jax.jit(jax.vmap(one))

    def evaluate(self, q, v=None, a=None, tau=None) -> dict:
        """Every quantity at the states (float64 numpy arrays of the peer's values, peer coordinates)."""
        B = q.shape[0]
        full = {}
        for name, x, n, index in (("q", q, self.nq, self.q_index), ("v", v, self.nv, self.v_index),
                                  ("a", a, self.nv, self.v_index), ("tau", tau, self.nv, self.v_index)):
            arr = np.zeros((B, n))
            if x is not None:
                arr[:, index] = x
            full[name] = arr
        key = tuple(full[k].tobytes() for k in ("q", "v", "a", "tau"))
        if self._last is not None and self._last[0] == key:
            return self._last[1]
        jax = self.jax
        with jax.enable_x64(self.x64):
            if self._fn is None:
                self._fn = self._batch()
            out = self._fn(*(jax.numpy.asarray(full[k], dtype=self.dtype) for k in ("q", "v", "a", "tau")))
            out = {k: np.asarray(x, dtype=float) for k, x in out.items()}
        self._last = (key, out)
        return out


def prepare(chain, *, x64: bool = False, peer: str = PEER) -> MjxState:
    """Put the chain's MuJoCo model on JAX's CPU device at float32 (``x64=False``) or float64."""
    return MjxState(chain, x64, peer)


def _vec(state, x) -> np.ndarray:
    return x[:, state.v_index]


def mass_matrix(state: MjxState, q) -> np.ndarray:
    """``(B, dof, dof)``: ``mjx.full_m`` after ``mjx.forward``."""
    q = as_states(q, state.chain.nq)
    M = state.evaluate(q)["M"]
    return M[:, state.v_index][:, :, state.v_index]


def gravity_torque(state: MjxState, q) -> np.ndarray:
    """``(B, dof)``: ``qfrc_bias`` of ``mjx.fwd_velocity`` at zero velocity."""
    return _vec(state, state.evaluate(as_states(q, state.chain.nq))["g"])


def bias_force(state: MjxState, q, v) -> np.ndarray:
    """``(B, dof)``: ``qfrc_bias`` after ``mjx.forward``."""
    n = state.chain.dof
    return _vec(state, state.evaluate(as_states(q, state.chain.nq), as_states(v, n, "v"))["h"])


def inverse_dynamics(state: MjxState, q, v, a) -> np.ndarray:
    """``(B, dof)``: ``qfrc_inverse`` of ``mjx.inverse`` with ``qacc = a``."""
    n = state.chain.dof
    out = state.evaluate(as_states(q, state.chain.nq), as_states(v, n, "v"), as_states(a, n, "a"))
    return _vec(state, out["tau"])


def forward_dynamics(state: MjxState, q, v, tau) -> np.ndarray:
    """``(B, dof)``: ``qacc`` of ``mjx.forward`` with ``qfrc_applied = tau``."""
    n = state.chain.dof
    out = state.evaluate(as_states(q, state.chain.nq), as_states(v, n, "v"), tau=as_states(tau, n, "tau"))
    return _vec(state, out["qacc"])


def space_jacobian(state: MjxState, q) -> np.ndarray:
    """``(B, 6, dof)``: column ``j`` from ``mjx.jac`` of joint ``j``'s body at the world origin."""
    out = state.evaluate(as_states(q, state.chain.nq))
    n = state.chain.dof
    cols = np.arange(n)
    jr = out["jacr"][:, cols, state.v_index, :]          # (B, n, 3): joint j's column of its own body's Jacobian
    jp = out["jacp"][:, cols, state.v_index, :]
    return np.concatenate([np.swapaxes(jr, 1, 2), np.swapaxes(jp, 1, 2)], axis=1)


# --------------------------------------------------------------------------- derivatives (CONTRACTS.md names)
#
# ``jax.jacfwd`` of MJX's own inverse dynamics (``qfrc_inverse`` of ``mjx.inverse`` after ``mjx.forward``,
# the function ``inverse_dynamics`` uses) with respect to ``qpos`` and ``qvel``, vmapped over the states and
# jitted once per batch size, at the adapter's precision. Fixed-base chains of 1-DoF joints only (as the
# adapter), so the ``qpos`` columns are the tangent columns of the contract.

#: How this adapter's derivative quantities are computed.
derivative_method = "autodiff"


def _derivatives(state: MjxState, q, v, a):
    jax, mjx, m, d0 = state.jax, state.mjx, state.model, state.data
    n = state.chain.dof
    q, v, a = as_states(q, state.chain.nq), as_states(v, n, "v"), as_states(a, n, "a")
    full = []
    for x, size, index in ((q, state.nq, state.q_index), (v, state.nv, state.v_index), (a, state.nv, state.v_index)):
        arr = np.zeros((x.shape[0], size))
        arr[:, index] = x
        full.append(arr)
    with jax.enable_x64(state.x64):
        if state.dfn is None:
            def tau(qb, vb, ab):
                d = mjx.forward(m, d0.replace(qpos=qb, qvel=vb))
                return mjx.inverse(m, d.replace(qacc=ab)).qfrc_inverse
            state.dfn = jax.jit(jax.vmap(jax.jacfwd(tau, argnums=(0, 1))))
        dq, dv = state.dfn(*(jax.numpy.asarray(x, dtype=state.dtype) for x in full))
        dq, dv = np.asarray(dq, dtype=float), np.asarray(dv, dtype=float)
    ix = (slice(None),) + np.ix_(state.v_index, state.q_index)
    iv = (slice(None),) + np.ix_(state.v_index, state.v_index)
    return dq[ix], dv[iv]


def dtau_dq(state: MjxState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``jax.jacfwd`` of MJX's inverse dynamics with respect to ``qpos``."""
    return _derivatives(state, q, v, a)[0]


def dtau_dv(state: MjxState, q, v, a) -> np.ndarray:
    """``(B, dof, dof)``: ``jax.jacfwd`` of MJX's inverse dynamics with respect to ``qvel``."""
    return _derivatives(state, q, v, a)[1]
