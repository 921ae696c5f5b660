"""Chunking of the numpy engine: states ``(..., dof)`` flattened, processed in chunks with reused scratch.

States are processed in chunks of ``B`` states whose scratch arrays, about
:data:`CHUNK_BYTES` in all, are allocated once per call and reused by every
chunk (fresh temporaries cost a page fault per 4 KiB, as much as the
arithmetic).
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import InvalidInputError
from ...model.record import QUATERNION_OFFSET, Chain
from .._cache import per_chain
from .._inputs import real_states
from .._model import model_of

__all__ = ["CHUNK_BYTES", "MIN_CHUNK", "LINEAR_MIN_CHUNK", "MAX_CHUNK_BYTES"]

CHUNK_BYTES = 4 * 2**20


class _Work:
    """Named scratch arrays ``shape + (B,)`` kept across the chunks of one call."""

    q_raw: np.ndarray          # set per chunk: the raw configuration, transposed (multi-DoF joints)

    def __init__(self, n: int) -> None:
        self.n = n
        self.B = 0
        self._flat: dict = {}

    def __call__(self, key, *shape):
        shape = shape + (self.B,)
        size = math.prod(shape)
        buf = self._flat.get(key)
        if buf is None or buf.size < size:
            buf = np.empty(size)
            self._flat[key] = buf
        return buf[:size].reshape(shape)

    def first(self, key, *shape):
        """A batch-first scratch array ``(B,) + shape``."""
        size = self.B * math.prod(shape)
        buf = self._flat.get(key)
        if buf is None or buf.size < size:
            buf = np.empty(size)
            self._flat[key] = buf
        return buf[:size].reshape((self.B,) + shape)


def _flatten(chain: Chain, *arrays):
    """Broadcast state arrays and flatten them to ``(B, size)``: ``q`` ``(..., nq)`` first, then ``(..., nv)`` ones.

    For a chain of 1-DoF joints ``nq == nv == dof``. A floating or spherical joint's
    quaternion is normalised by the kernels; a zero quaternion (no
    orientation) is an :class:`~phasescrew.errors.InvalidInputError`.
    """
    out = []
    for i, a in enumerate(arrays):
        a = real_states(a)                 # complex or non-numeric input: InvalidInputError (engine/_inputs.py)
        size = chain.nq if i == 0 else chain.nv
        if a.ndim == 0 or a.shape[-1] != size:
            if chain.nq == chain.nv:
                raise InvalidInputError(f"robot {chain.name!r} has {chain.dof} joints: state arrays must have shape "
                                        f"(..., {chain.dof}), got {a.shape}")
            what = "q" if i == 0 else "velocity, acceleration, force and momentum arrays"
            raise InvalidInputError(f"robot {chain.name!r} has nq = {chain.nq} configuration and nv = {chain.nv} "
                                    f"velocity coordinates: {what} must have shape (..., {size}), got {a.shape}")
        out.append(a)
    lead = out[0].shape[:-1] if out else ()
    size = math.prod(lead)
    if all(a.shape[:-1] == lead for a in out):       # the usual call: no broadcasting (numpy's costs microseconds)
        flat = [a.reshape(size, a.shape[-1]) for a in out]
        for a in flat:
            a.flags.writeable = False                   # read-only, as broadcast_to's views: the input is never written
    else:
        lead = np.broadcast_shapes(*(a.shape[:-1] for a in out))
        size = math.prod(lead)
        flat = [np.broadcast_to(a, lead + (a.shape[-1],)).reshape(size, a.shape[-1]) for a in out]
    if flat:
        _check_quaternions(chain, flat[0])
    return lead, flat


#: The internal API the compiled backend shares (:mod:`phasescrew.engine.compiled.api`): the same checks and flattening.
flatten_states = _flatten


@per_chain
def _quaternion_columns(chain: Chain) -> tuple[list[int], np.ndarray]:
    """The joints whose quaternion the input check reads (not mimics) and their four ``q`` indices each,
    ``(k, 4)``."""
    joints = [j for j, t in enumerate(chain.joint_types) if t in QUATERNION_OFFSET and chain.mimic_master[j] < 0]
    idx = np.array([[chain.q_index[j] + QUATERNION_OFFSET[chain.joint_types[j]] + i for i in range(4)]
                    for j in joints], dtype=np.intp).reshape(len(joints), 4)
    return joints, idx


def _check_quaternions(chain: Chain, q) -> None:
    """A zero quaternion in any state: :class:`~phasescrew.errors.InvalidInputError` naming the joint and the
    count. One gather and one reduction over every quaternion of the batch (a call's fixed cost: a loop of numpy
    calls per joint was a tenth of a 400-state frame call on a tree of nine ball joints); the joints are named
    only when one is zero."""
    joints, idx = _quaternion_columns(chain)
    if not joints:
        return
    zero = np.all(q[:, idx] == 0.0, axis=2)                    # (B, k)
    if not zero.any():
        return
    counts = np.count_nonzero(zero, axis=0)
    for j, cols, count in zip(joints, idx, counts):
        if count:
            t, qi = chain.joint_types[j], int(cols[0])
            raise InvalidInputError(f"robot {chain.name!r}: the quaternion q[{qi}:{qi + 4}] of {t} joint "
                                    f"{chain.joint_names[j]!r} is zero in {int(count)} state(s): no orientation "
                                    "(any non-zero quaternion is normalised)")


MIN_CHUNK = 128
#: Functions whose work is O(dof) per state take chunks of at least this many states (memory permitting,
#: see :data:`MAX_CHUNK_BYTES`): their Python overhead is O(dof) per chunk, so a chunk size that does not
#: shrink with dof keeps their cost per state O(dof).
LINEAR_MIN_CHUNK = 1024
MAX_CHUNK_BYTES = 16 * 2**20


def _chunk_size(chain: Chain, per_state_doubles: int, linear: bool = False) -> int:
    """States per chunk: about :data:`CHUNK_BYTES` of scratch, but at least :data:`MIN_CHUNK`.

    The floor keeps the per-joint calls long on large trees (their Python
    overhead is paid once per chunk); it costs ``MIN_CHUNK`` times the
    per-state scratch (about 40 MB for a 100-joint tree). For O(dof) work
    (``linear``) the floor is :data:`LINEAR_MIN_CHUNK`, capped so that a
    chunk's scratch stays under :data:`MAX_CHUNK_BYTES`.
    """
    per_state = 8 * max(1, per_state_doubles)
    size = max(MIN_CHUNK, int(CHUNK_BYTES // per_state))
    if linear:
        size = max(size, min(LINEAR_MIN_CHUNK, int(MAX_CHUNK_BYTES // per_state)))
    return size


def _run(chain: Chain, core, arrays, per_state_doubles: int, tail: tuple[int, ...], *, linear: bool = False):
    """Apply ``core(model, work, out_chunk, *states_T)`` chunk by chunk.

    ``states_T`` are the chunk's states transposed, one row per motion
    column ``(n, B)`` (the chain's velocity coordinates); for ``q`` that is
    each 1-DoF column's coordinate (zero on the columns of planar and
    floating joints, whose coordinates the kernels read from ``work.q_raw``,
    ``(nq, B)``). ``core`` writes the chunk's result into ``out_chunk`` of
    shape ``(B,) + tail``.
    """
    lead, flat = _flatten(chain, *arrays)
    B = flat[0].shape[0]
    n = chain.n_columns
    out = np.empty((B,) + tail)
    if B == 0 or n == 0:
        out[...] = 0.0
        return out.reshape(lead + tail)
    k = model_of(chain)
    size = _chunk_size(chain, per_state_doubles, linear=linear)
    W = _Work(n)
    for start in range(0, B, size):
        stop = min(B, start + size)
        W.B = stop - start
        states = []
        for i, f in enumerate(flat):
            t = W(("state", i), n)
            if i == 0 and not k.one_dof:
                W.q_raw = W("q_raw", chain.nq)
                np.copyto(W.q_raw, f[start:stop].T)
                np.take(W.q_raw, k.q_col, axis=0, out=t)
                t[k.is_multi] = 0.0
            else:
                np.copyto(t, f[start:stop].T)
            states.append(t)
        core(k, W, out[start:stop], *states)
    return out.reshape(lead + tail)


def _vec_out(out, x):
    """Write a ``(n, B)`` kernel result into ``out`` ``(B, n)``."""
    np.copyto(out, x.T)


def _screw_out(out, X):
    """Write a ``(6, n, B)`` kernel result into ``out`` ``(B, n, 6)``."""
    np.copyto(out, X.transpose(2, 1, 0))


def _solve(M, pT):
    """``v = M^-1 p`` per state: ``M`` ``(B, n, n)``, ``pT`` ``(n, B)``; returns ``(n, B)``."""
    return np.linalg.solve(M, pT.T[..., None])[..., 0].T
