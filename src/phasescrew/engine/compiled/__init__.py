"""The compiled backend: the engine's formulas as fused per-state loops, compiled by numba.

One kernel per quantity family (:mod:`.kernels`) runs a forward pass over the
joints and a backward pass, fused, for each state of a block; the per-state
passes (:mod:`._passes`) and building blocks (:mod:`._state`) carry the
paper's equation numbers. The per-chain constants come from the numpy
engine's model (:mod:`._table`); mimic joints, shape checks and errors are the
numpy engine's (:mod:`.api`). Threads, the on-disk cache and fork safety:
:mod:`._runtime`. Importing this package does not import numba; the first
compiled call does.
"""

from ._runtime import CHUNKS_PER_THREAD, MIN_JOINT_STATES_PER_THREAD, num_threads, set_num_threads
from .api import *  # noqa: F401,F403
from .api import __all__ as _api_all

__all__ = ["num_threads", "set_num_threads", "warm_up", "CHUNKS_PER_THREAD", "MIN_JOINT_STATES_PER_THREAD",
           *_api_all]


def warm_up() -> float:
    """Compile (or load from the disk cache) every kernel; returns the seconds it took."""
    import time

    import numpy as np

    from ...model.registry import load_robot
    t0 = time.perf_counter()
    chain = load_robot("paper_2dof")
    q, v = np.zeros((1, chain.nq)), np.ones((1, chain.nv))
    mass_matrix(chain, q)
    gravity_torque(chain, q)
    coriolis_matrix(chain, q, v)
    inverse_dynamics(chain, q, v, v)
    forward_dynamics(chain, q, v, v)
    kinetic_energy(chain, q, v)
    dH_dq(chain, q, v)
    space_jacobian(chain, q)
    return time.perf_counter() - t0
