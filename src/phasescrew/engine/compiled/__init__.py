"""The compiled backend: the engine's formulas as fused per-state loops, compiled by numba.

One kernel per quantity family (:mod:`._kernels`) runs a forward pass over the
joints and a backward pass, fused, for each state of a block; the per-state
passes (:mod:`._passes`) and building blocks (:mod:`._state`) carry the
paper's equation numbers. The per-chain constants come from the numpy
engine's model (:mod:`._table`); mimic joints, shape checks and errors are the
numpy engine's (:mod:`.api`). Threads, the on-disk cache and fork safety:
:mod:`._runtime`; where the cache lives and how it is checked:
:mod:`._diskcache` (:func:`cache_folder`; delete that folder to clear it).
Compiling (the line on stderr, worker processes, the background): :mod:`._compile`; the
kernels by name and the functions they serve: :mod:`._catalog`.
Importing this package does not import numba; the first compiled call does.
"""

from ._runtime import CHUNKS_PER_THREAD, MIN_JOINT_STATES_PER_THREAD, cache_folder, num_threads, set_num_threads
from .api import *  # noqa: F403
from .api import __all__ as _api_all
from ._announce import missing
from ._catalog import ALL_KERNELS as KERNEL_NAMES
from ._catalog import family_of, kernels_of
from ._compile import background_compiling, compile_in_background
from ._runtime import loaded, loaded_kernels
from .api import load_kernels, warm_up

__all__ = ["num_threads", "set_num_threads", "warm_up", "load_kernels", "cache_folder", "CHUNKS_PER_THREAD",
           "MIN_JOINT_STATES_PER_THREAD", "KERNEL_NAMES", "kernels_of", "family_of", "missing", "loaded",
           "loaded_kernels", "compile_in_background", "background_compiling", *_api_all]

