"""Large fresh outputs of the compiled derivatives from a small pool of recycled blocks.

A derivative call returns ``nv x nv`` matrices per state (two or three of them): 16 KiB per state on a
32-joint robot, 160 KiB on a 101-joint one. Fresh memory from the operating system costs a page fault per
4 KiB page at its first touch (measured on this project's 2-core machine: 1-2 µs each, more under load), as
much as the derivatives' arithmetic; the C allocator hands blocks of this size back to the system when they
are freed, so a loop of calls pays it at every call. Pinocchio's derivative calls write into the
preallocated matrices of its ``Data``.

So an output of at least :data:`POOL_MIN_BYTES` is a view of a block of this pool: when every array viewing
a block has been freed (its owner, :class:`_Block`, is then freed: every numpy view of it refers to that one
object), the block goes back to the pool and the next call of the same size writes into it, already
resident. At most :data:`POOL_MAX_BYTES` stay pooled, each block at most :data:`POOL_BLOCK_MAX_BYTES`; a
larger output is an ordinary fresh array. A result in use is never handed out again (its owner lives); the
kernels write every entry of a pooled output (the zeros included), so nothing of an earlier result shows.
The arrays' ``base`` is a :class:`_Block` (``flags.owndata`` is false), as for any view.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fresh", "POOL_MIN_BYTES", "POOL_MAX_BYTES", "POOL_BLOCK_MAX_BYTES", "pooled_bytes"]

#: Outputs from this size on come from the pool (smaller ones: the C allocator reuses its own memory).
POOL_MIN_BYTES = 1 << 20
#: At most this many bytes stay pooled (freed blocks beyond it go back to the system).
POOL_MAX_BYTES = 256 << 20
#: Blocks larger than this are never pooled.
POOL_BLOCK_MAX_BYTES = 64 << 20

_free: dict[int, list] = {}          # nbytes -> free blocks (float64 arrays); list appends and pops are atomic
_kept = [0]                          # bytes in _free (approximate under threads: a bound, not an account)


class _Block:
    """The owner of one pooled block while arrays view it: frees it back to the pool when it is freed."""

    __slots__ = ("buffer",)

    def __init__(self, buffer: np.ndarray) -> None:
        self.buffer = buffer

    @property
    def __array_interface__(self) -> dict:
        return self.buffer.__array_interface__

    def __del__(self) -> None:
        try:
            buffer = self.buffer
            if _kept[0] + buffer.nbytes <= POOL_MAX_BYTES:
                _free.setdefault(buffer.nbytes, []).append(buffer)
                _kept[0] += buffer.nbytes
        except Exception:  # noqa: BLE001 - at interpreter exit the module may be gone: nothing to keep
            pass


def pooled_bytes() -> int:
    """Bytes held by the pool's free blocks now."""
    return sum(b.nbytes for blocks in list(_free.values()) for b in list(blocks))


def fresh(shape: tuple, count: int = 1) -> tuple[tuple, bool]:
    """``count`` float64 arrays of ``shape`` and whether they hold zeros.

    From :data:`POOL_MIN_BYTES` to :data:`POOL_BLOCK_MAX_BYTES` per array: views of pooled blocks (recycled:
    not zero, the caller writes every entry); otherwise ``np.zeros`` (fresh pages, zero already)."""
    nbytes = int(np.prod(shape, dtype=np.int64)) * 8
    if not POOL_MIN_BYTES <= nbytes <= POOL_BLOCK_MAX_BYTES:
        return tuple(np.zeros(shape) for _ in range(count)), True
    out = []
    for _ in range(count):
        try:
            buffer = _free.get(nbytes, []).pop()
            _kept[0] -= nbytes
        except IndexError:
            buffer = np.empty(nbytes // 8)
        out.append(np.asarray(_Block(buffer)).reshape(shape))
    return tuple(out), False
