"""MuJoCo MJX (PyPI ``mujoco-mjx``) with JAX's x64 enabled: float64, as an MJX user who asks for it gets it.

The adapter of :mod:`phasescrew.peers.mjx` (same model, same MJX calls,
same quantities; its docstring says how each comes out of MJX's API) with
every JAX call inside ``jax.enable_x64(True)`` and the model put on the
device there, so MJX computes in **float64** (:data:`DTYPE`). Enabling x64
here never changes :mod:`~phasescrew.peers.mjx`: the flag is set by a
context manager around this adapter's own calls only, not globally.
"""

from __future__ import annotations

from . import mjx as _mjx
from .mjx import (bias_force, derivative_method, dtau_dq, dtau_dv, forward_dynamics, gravity_torque,
                  inverse_dynamics, mass_matrix, space_jacobian)

PEER = "mjx64"
PACKAGE = "mujoco-mjx"
batched = True
#: The precision MJX computes in here.
DTYPE = "float64"

__all__ = ["PEER", "PACKAGE", "batched", "DTYPE", "peer_version", "prepare", "mass_matrix", "gravity_torque", "bias_force",
           "inverse_dynamics", "forward_dynamics", "space_jacobian", "dtau_dq", "dtau_dv", "derivative_method"]


def peer_version() -> str:
    """``mujoco-mjx``'s installed version (without importing JAX)."""
    return _mjx.mjx_version()


def prepare(chain):
    """Put the chain's MuJoCo model on JAX's CPU device in float64."""
    return _mjx.prepare(chain, x64=True, peer=PEER)
