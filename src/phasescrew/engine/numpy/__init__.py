"""The numpy backend: the readable statement of the engine's formulas, and the compiled kernels' cross-check.

The public functions of :mod:`phasescrew.engine` are this backend's (:mod:`.kinematics`, :mod:`.dynamics`,
:mod:`.hamiltonian`, :mod:`.derivatives`), dispatched to the selected backend (:mod:`phasescrew.engine.backend`).
They run over chunks of states (:mod:`._batch`) with component-major kernels (:mod:`._kernels`, the per-chunk
passes; :mod:`._ops`, the screw and inertia arithmetic; :mod:`._deriv_core`, the derivative recursions).
The per-chain model, the coupling of mimic joints and the input rules are the engine's, shared with
:mod:`phasescrew.engine.compiled`.
"""

from ._batch import CHUNK_BYTES

__all__ = ["CHUNK_BYTES"]
