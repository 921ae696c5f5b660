"""Loading the kernels (numba, the on-disk cache) and running them over threads.

Nothing here imports numba until the first compiled call (:func:`kernels`),
so ``import phasescrew`` stays as fast as without the compiled backend.

Threads
    A call splits its states into chunks (:data:`CHUNKS_PER_THREAD` per
    thread, at most :data:`MAX_JOINT_STATES_PER_CHUNK` joint-states each) that
    the calling thread and ``threads - 1`` pool threads take in turn; each runs a kernel over its chunk with the GIL released and its own
    workspace. A state's result does not depend on the chunk it falls in
    (:mod:`.kernels`), so results are bitwise identical whatever the thread
    count and the chunking. ``PHASESCREW_NUM_THREADS`` sets the count
    (default: the cores this process may run on); :func:`set_num_threads`
    changes it. Small calls use fewer threads (:data:`MIN_JOINT_STATES_PER_THREAD`).

    These are Python threads, not numba's threading layer (``parallel=True``):
    phasescrew forks worker processes (``validate --jobs``, ``--isolate``,
    ``conformance``, the paper's controller pool) after the engine has run in
    the parent, and numba's OpenMP layer does not survive a fork (its
    ``workqueue`` layer does, but then aborts on concurrent launches from two
    threads). A forked child starts with no pool (:func:`os.register_at_fork`)
    and makes its own on its first call; before phasescrew forks workers, the
    parent loads every kernel once (:mod:`phasescrew.engine.backend`), so that
    the children inherit them. Serial kernels also compile in about half the
    time of ``parallel=True`` ones.

Cache
    ``cache=True`` stores each compiled kernel next to its source
    (``engine/compiled/__pycache__``, in an editable checkout and in a normal
    install alike) or, where that folder is not writable, in numba's user
    cache (``NUMBA_CACHE_DIR``, else ``~/.cache/numba``). numba keys a cached
    kernel on its own file only; the kernels inline helpers from three other
    files, so :func:`kernels` stores a fingerprint of all of them (and of the
    numba version) in each cache folder and empties the kernels' cache index
    when it changes.
"""

from __future__ import annotations

import hashlib
import itertools
import os
import sys
import threading
from pathlib import Path

import numpy as np

from ..._io import atomic_write_text
from ...errors import InvalidInputError, PhasescrewError
from ._table import work_size

__all__ = ["kernels", "num_threads", "set_num_threads", "run", "CHUNKS_PER_THREAD", "MIN_JOINT_STATES_PER_THREAD"]

#: Chunks of states per thread (more chunks balance the load when a core is busy with something else).
CHUNKS_PER_THREAD = 4
#: A call uses a second (third, ...) thread only for at least this many joint-states (states x joints) per
#: thread: handing a chunk to a pool thread costs some 20 µs, the work of about 200 joint-states.
MIN_JOINT_STATES_PER_THREAD = 2048
#: Chunks hold at most this many joint-states (some 0.1 s of work): a kernel runs without looking at signals,
#: so an interrupt (Ctrl-C, SIGTERM) waits for the chunk in flight, not for the whole batch.
MAX_JOINT_STATES_PER_CHUNK = 1 << 18
_SOURCES = ("_table.py", "_state.py", "_passes.py", "kernels.py")
_FINGERPRINT = "phasescrew-kernels.fingerprint"

_lock = threading.Lock()
_kernels = None
_pool = None
_pool_workers = 0
_threads: int | None = None


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _threads_from_env() -> int:
    raw = os.environ.get("PHASESCREW_NUM_THREADS", "").strip()
    if not raw:
        return _cores()
    try:
        k = int(raw)
    except ValueError:
        k = 0
    if k < 1:
        raise InvalidInputError(f"PHASESCREW_NUM_THREADS must be a positive integer, got {raw!r}")
    return k


def num_threads() -> int:
    """Threads a compiled call may use (``PHASESCREW_NUM_THREADS``, default: every core this process may use)."""
    global _threads
    if _threads is None:
        _threads = _threads_from_env()
    return _threads


def set_num_threads(k: int) -> None:
    """Use at most ``k >= 1`` threads per compiled call."""
    global _threads
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise InvalidInputError(f"the thread count must be a positive integer, got {k!r}")
    _threads = int(k)


def _fingerprint() -> str:
    import numba
    h = hashlib.sha256(f"numba {numba.__version__}".encode())
    here = Path(__file__).parent
    for name in _SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def _guard_cache(module) -> None:
    """Empty the kernels' cache index in each cache folder whose stored fingerprint differs from the sources'."""
    fp = _fingerprint()
    by_folder: dict[str, list] = {}
    for k in module.KERNELS:
        cache = getattr(k, "_cache", None)
        folder = getattr(cache, "_cache_path", None)
        if folder is not None:
            by_folder.setdefault(folder, []).append(cache)
    for folder, caches in by_folder.items():
        stamp = Path(folder) / _FINGERPRINT
        try:
            if stamp.read_text() == fp:
                continue
        except OSError:
            pass
        for cache in caches:
            try:
                cache.flush()
            except OSError:
                pass
        try:
            atomic_write_text(stamp, fp)          # another process may be reading it
        except OSError:
            pass


def _defer_scipy_import() -> None:
    """Keep numba from importing scipy before anything needs it.

    When numba first loads a function (a kernel from the cache included) it
    imports its array-math registry, which imports ``scipy.linalg`` (0.2 s
    here, a third of a warm start) only to set a flag: whether BLAS is there,
    for its own ``np.dot``-like functions. That registry is imported here
    with the check answered from whether scipy is installed, without
    importing it; numba's own check runs again, importing scipy, when
    compiled code first needs BLAS. Nothing else changes.
    """
    import importlib.util
    if "numba.np.arraymath" in sys.modules:
        return
    try:
        from numba.np import linalg
    except ImportError:
        return
    real = getattr(linalg, "ensure_blas", None)
    if real is None:
        return

    def installed() -> None:
        if importlib.util.find_spec("scipy") is None:
            raise ImportError("scipy is not installed")
    linalg.ensure_blas = installed
    try:
        from numba.np import arraymath
        arraymath.ensure_blas = real
    finally:
        linalg.ensure_blas = real


def kernels():
    """The kernels module, imported (with numba) and cache-checked on the first call."""
    global _kernels
    if _kernels is None:
        with _lock:
            if _kernels is None:
                try:
                    from . import kernels as module
                except ImportError as exc:
                    raise PhasescrewError(f"the compiled backend needs numba ({exc}); install numba, or use "
                                          "backend='numpy' (PHASESCREW_BACKEND=numpy)") from exc
                except RuntimeError as exc:       # numba found no writable cache folder
                    raise PhasescrewError(f"the compiled backend cannot cache its kernels ({exc}); set "
                                          "NUMBA_CACHE_DIR to a writable folder, or use backend='numpy'") from exc
                _defer_scipy_import()
                _guard_cache(module)
                _kernels = module
    return _kernels


def _after_fork_in_child() -> None:
    global _pool, _pool_workers, _lock
    _pool, _pool_workers = None, 0    # the parent's pool threads do not exist here
    _lock = threading.Lock()


os.register_at_fork(after_in_child=_after_fork_in_child)


def _get_pool(workers: int):
    global _pool, _pool_workers
    from concurrent.futures import ThreadPoolExecutor
    with _lock:
        if _pool is None or _pool_workers < workers:
            old = _pool
            _pool, _pool_workers = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="phasescrew"), workers
            if old is not None:
                old.shutdown(wait=False)
        return _pool


def run(kernel, table, inputs, out, *extra) -> None:
    """``kernel(*table.arrays, W, *inputs_chunk, *extra, out_chunk)`` over chunks of the ``B`` states.

    ``inputs`` are C-contiguous ``(B, ...)`` float64 arrays, ``out`` ``(B, ...)``;
    each worker allocates one workspace ``W`` (:func:`._table.work_size`).
    """
    B = out.shape[0]
    if B == 0:
        return
    if table.n == 0:
        out[...] = 0.0
        return
    args = table.arrays
    doubles = work_size(table.n, table.nv)
    joint_states = B * max(1, table.n)
    threads = max(1, min(num_threads(), joint_states // MIN_JOINT_STATES_PER_THREAD))
    nch = min(B, max(CHUNKS_PER_THREAD * threads if threads > 1 else 1,
                     -(-joint_states // MAX_JOINT_STATES_PER_CHUNK)))
    if nch == 1:
        kernel(*args, np.empty(doubles), *inputs, *extra, out)
        return
    bounds = [B * i // nch for i in range(nch + 1)]
    counter = itertools.count()
    failed: list = []

    def worker():
        W = np.empty(doubles)
        while not failed:
            i = next(counter)
            if i >= nch:
                return
            lo, hi = bounds[i], bounds[i + 1]
            kernel(*args, W, *(a[lo:hi] for a in inputs), *extra, out[lo:hi])

    futures = []
    if threads > 1:
        pool = _get_pool(threads - 1)
        futures = [pool.submit(worker) for _ in range(threads - 1)]
    try:
        worker()
        for f in futures:
            f.result()
    except BaseException:
        failed.append(True)          # the other workers stop after their current chunk
        for f in futures:
            f.exception()
        raise
