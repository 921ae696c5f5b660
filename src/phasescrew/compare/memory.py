"""How much memory a comparison run takes, estimated before it starts, and the chunks of states it works in.

:func:`check_memory` refuses a run (:class:`~phasescrew.errors.InvalidInputError`, exit code 2 on the command
line) that cannot fit in what the process may still take (:func:`memory_available`: the address-space limit
minus what is mapped, else the machine's memory), instead of a ``MemoryError`` halfway, or the
out-of-memory killer. :func:`memory_need` adds up its parts: what stays per state, two chunks of states,
Pinocchio's ``Model`` and ``Data`` (:mod:`phasescrew.reference.footprint`: ``O(nv**3)`` bytes), and the
derivative quantities on their states (``dM_dq`` is ``nv**3`` numbers per state).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import InvalidInputError
from ..model.record import Chain
from ..reference.footprint import memory_available, pinocchio_bytes
from ..reference.quantities import BY_NAME

__all__ = ["CHUNK_BYTES", "DERIVATIVE_TRANSIENTS", "memory_need", "check_memory", "chunk_states", "memory_available"]

#: About how many bytes of arrays one chunk of states may hold (states, reference, implementation values).
CHUNK_BYTES = 64 * 2 ** 20

#: Copies of the largest derivative quantity a comparison holds at once besides every quantity's two (ours and
#: Pinocchio's): Pinocchio's raw array before our conventions, the difference, its NaN-guarded copy, a margin.
DERIVATIVE_TRANSIENTS = 4


def memory_need(chain: Chain, samples: int, names: Sequence[str], derivative_names: Sequence[str] = (),
                derivative_samples: int = 0, frames: int = 1) -> dict[str, int]:
    """About how many bytes a comparison of ``names`` on ``samples`` states of ``chain`` takes, by part.

    ``"states"``: what stays per state (8 bytes per compared quantity, the per-state errors, and two such
    arrays for the percentiles); ``"chunks"``: two chunks of states' arrays (:func:`chunk_states`, at least
    one state each, and at least ``derivative_samples`` states: the derivatives are compared on the first
    chunk); ``"pinocchio"``: its ``Model`` and ``Data`` (:func:`phasescrew.reference.footprint.pinocchio_bytes`,
    ``O(nv**3)``); ``"derivatives"``: each derivative quantity on ``derivative_samples`` states, ours and
    Pinocchio's, plus :data:`DERIVATIVE_TRANSIENTS` copies of the largest (``dM_dq``: ``nv**3`` per state).
    ``frames``: how many frames the frame-level quantities are compared on.
    """
    per_state = _per_state_doubles(chain, names, frames)
    states = max(chunk_states(chain, names, frames), int(derivative_samples))
    sizes = [8 * int(derivative_samples) * int(np.prod(BY_NAME[k].result_shape(1, chain.nv)))
             for k in derivative_names]
    return {"states": 8 * int(samples) * (len(names) + 2),
            "chunks": 2 * max(CHUNK_BYTES, 8 * per_state * states),
            "pinocchio": pinocchio_bytes(chain),
            "derivatives": 2 * sum(sizes) + DERIVATIVE_TRANSIENTS * max(sizes, default=0)}


_PARTS = {"states": "8 bytes per state for each quantity compared", "chunks": "the arrays of one chunk of states",
          "pinocchio": "Pinocchio's Model and Data, whose second-order derivative tensors are 32 nv^3 bytes",
          "derivatives": "the derivative quantities on their states (dM_dq is nv^3 numbers per state)"}


def check_memory(samples: int, names: Sequence[str], chain: Chain | None = None,
                 derivative_names: Sequence[str] = (), derivative_samples: int = 0, frames: int = 1) -> None:
    """:class:`InvalidInputError` before any work when the run cannot fit in :func:`memory_available`
    (:func:`memory_need`; without ``chain``, its per-state part and two chunks only)."""
    available = memory_available()
    if chain is None:
        need = {"states": 8 * int(samples) * (len(names) + 2), "chunks": 2 * CHUNK_BYTES}
    else:
        need = memory_need(chain, samples, names, derivative_names, derivative_samples, frames)
    total = sum(need.values())
    if available is None or total <= available:
        return
    gib = lambda b: f"{b / 2 ** 30:.3g} GiB"  # noqa: E731
    parts = "; ".join(f"{_PARTS[k]}: {gib(b)}" for k, b in sorted(need.items(), key=lambda kv: -kv[1]) if b)
    who = f"robot {chain.name!r} ({chain.nv} dof) with " if chain is not None else ""
    deriv = f", derivative_samples={derivative_samples}" if derivative_names else ""
    raise InvalidInputError(
        f"{who}samples={samples}{deriv} needs about {gib(total)} ({parts}); this process may take "
        f"{gib(max(available, 0))} more: use fewer samples" + (", fewer derivative samples" if derivative_names else "")
        + ", fewer quantities, or a machine with more memory")


def _per_state_doubles(chain: Chain, names: Sequence[str], frames: int = 1) -> int:
    nv = chain.nv
    per_state = chain.nq + 5 * nv + 8 * nv * nv     # inputs, p, v_p; M_ref with Pinocchio's copy and temporaries
    for k in names:
        per_state += 3 * int(np.prod(BY_NAME[k].result_shape(1, nv, frames)))     # ours, ref, a temporary
    return per_state


def chunk_states(chain: Chain, names: Sequence[str], frames: int = 1) -> int:
    """States per chunk: about :data:`CHUNK_BYTES` of arrays for the quantities ``names`` (at least 1) on
    ``frames`` frames."""
    return max(1, CHUNK_BYTES // (8 * _per_state_doubles(chain, names, frames)))
