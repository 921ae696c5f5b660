"""Loading the kernels (numba, the on-disk cache) and running them over threads.

Nothing here imports numba until the first compiled call (:func:`kernels`),
so ``import phasescrew`` stays as fast as without the compiled backend.

Threads
    A call splits its states into chunks (:data:`CHUNKS_PER_THREAD` per
    thread, at most :data:`MAX_JOINT_STATES_PER_CHUNK` joint-states each) that
    the calling thread and ``threads - 1`` pool threads take in turn; each runs a kernel over its chunk with the GIL released and its own
    workspace. A state's result does not depend on the chunk it falls in
    (:mod:`._kernels`), so results are bitwise identical whatever the thread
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
    phasescrew, not numba, chooses where the kernels are cached: a folder per
    phasescrew version, Python, numba and llvmlite version and fingerprint of
    this package's sources, with a checksum of every file checked before numba
    reads it, a lock for processes starting together, the removal of other
    versions' folders unused for 30 days, and a self-test of each
    kernel family at its first use in a process (:mod:`._diskcache`,
    :mod:`._selftest`). The derivative kernels' modules are imported at the
    first use of a derivative kernel, not with the others. :func:`kernel` is the one way to a kernel:
    ``kernel("gravity_kernel")`` loads, checks and returns it.

numba internals
    Two uses, each justified where it is, each with a test that fails when
    numba changes it (``tests/engine/compiled/test_kernel_cache_numba.py``), and
    ``numba<`` the next minor version CI has not tested in ``pyproject.toml``:
    ``numba.config.CACHE_DIR`` set while :func:`_relocate` re-creates each
    function's cache (``Dispatcher.enable_caching``), the deferred
    ``ensure_blas`` (:func:`_defer_scipy_import`) and ``_nrt=False``
    (:mod:`._kernels`). The cache's own ``_cache_path`` is no longer read
    (phasescrew names the folder).
"""

from __future__ import annotations

import itertools
import os
import sys
import threading
from typing import Any

import numpy as np

from ...errors import InvalidInputError, PhasescrewError
from ._table import work_size

__all__ = ["kernels", "kernel", "frame_kernels", "loaded", "loaded_kernels", "cache_folder", "num_threads",
           "set_num_threads", "run", "CHUNKS_PER_THREAD", "MIN_JOINT_STATES_PER_THREAD"]

#: Chunks of states per thread (more chunks balance the load when a core is busy with something else).
CHUNKS_PER_THREAD = 4
#: A call uses a second (third, ...) thread only for at least this many joint-states (states x joints) per
#: thread: handing a chunk to a pool thread costs some 20 µs, the work of about 200 joint-states.
MIN_JOINT_STATES_PER_THREAD = 2048
#: Chunks hold at most this many joint-states (some 0.1 s of work): a kernel runs without looking at signals,
#: so an interrupt (Ctrl-C, SIGTERM) waits for the chunk in flight, not for the whole batch.
MAX_JOINT_STATES_PER_CHUNK = 1 << 18

_lock = threading.RLock()
_kernels = None
_cache: Any = None               # the KernelCache of this process (see kernels())
_checked: dict = {}              # kernel name -> the kernel, self-tested in this process
_in_test: set = set()
_discarded: list = []            # files this process discarded (one warning, see _warn_discarded)
_warned: set = set()             # the cache modes (read, none) warned about in this process
_in_use_fd: int | None = None    # the shared lock on the folder's .in-use, held for the process's life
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


def _relocate(modules, folder, mode: str = "write") -> None:
    """Point every numba function of ``modules`` at phasescrew's cache folder.

    numba internal (justified): numba has no per-function cache location. A
    dispatcher picks its cache folder when its cache is created (at
    ``@njit(cache=True)``, :meth:`Dispatcher.enable_caching`), the first
    locator that applies being ``numba.config.CACHE_DIR`` (the documented
    ``NUMBA_CACHE_DIR``, read once at numba's import). Setting it for the
    moment of re-creating each of *our* dispatchers' caches, then restoring
    it, leaves every other numba function of the process where its owner put
    it, and does not depend on when this package was imported.
    ``test_kernel_cache_numba.py`` checks that the files land in the folder.
    A cache folder that cannot be written (``mode`` "read" or "none", :class:`._diskcache.KernelCache`) gets
    the caches of :mod:`._numba_cache` instead: read without saving, or none.
    """
    from numba.core import config
    from numba.core.dispatcher import Dispatcher

    from . import _numba_cache
    previous = config.CACHE_DIR
    config.CACHE_DIR = str(folder)
    try:
        for module in modules:
            for value in vars(module).values():
                if isinstance(value, Dispatcher) and value.__module__ == module.__name__:
                    if mode == "write":
                        value.enable_caching()
                    elif mode == "read":
                        value._cache = _numba_cache.read_only_cache(value.py_func, folder)
                    else:
                        value._cache = _numba_cache.NullCache()
    finally:
        config.CACHE_DIR = previous


def _warn_discarded(files) -> None:
    if files:
        import warnings
        _discarded.extend(files)
        warnings.warn(f"phasescrew discarded {len(files)} damaged or unrecorded file(s) of its kernel cache "
                      f"{_cache.folder} ({', '.join(sorted(files)[:4])}{', ...' if len(files) > 4 else ''}); "
                      "the kernels they held are compiled again", RuntimeWarning, stacklevel=4)


def _defer_scipy_import() -> None:
    """Keep numba from importing scipy before anything needs it.

    When numba first loads a function (a kernel from the cache included) it
    imports its array-math registry, which imports ``scipy.linalg`` (0.2 s
    here, a third of a warm start) only to set a flag: whether BLAS is there,
    for its own ``np.dot``-like functions. That registry is imported here
    with the check answered from whether scipy is installed, without
    importing it; numba's own check runs again, importing scipy, when
    compiled code first needs BLAS. Nothing else changes.

    numba internal (justified): ``numba.np.arraymath`` binds ``ensure_blas``
    from ``numba.np.linalg`` at its import (numba 0.68: it imports
    ``scipy.linalg``, 1 s of a loaded machine's warm start); the binding is
    swapped for that import only and the real function put back right after,
    so numba keeps its own check. If numba renames either, nothing is patched
    (the ``getattr`` below) and only the time comes back;
    ``test_kernel_cache_numba.py`` says which.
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


#: The modules of kernels :func:`kernel` finds a name in: :mod:`._kernels`, then (once a derivative kernel is
#: asked for, :func:`derivative_kernels`) :mod:`._deriv_core`.
_families: list = []
#: Every module whose numba functions :func:`_relocate` pointed at the cache folder (helpers included).
_relocated: list = []


def kernels():
    """The kernels module, imported (with numba) on the first call, its cache folder verified first.

    The derivative kernels (:mod:`._deriv_core`, :mod:`._derivative_passes`) are not imported here but
    at the first use of one of them (:func:`kernel`): a process that never asks for a derivative does not
    define (nor relocate) their numba functions; their cache files are verified here with the others.
    """
    global _kernels, _cache
    if _kernels is None:
        with _lock:
            if _kernels is None:
                try:
                    import numba  # noqa: F401
                except ImportError as exc:
                    raise PhasescrewError(f"the compiled backend needs numba ({exc}); install numba, or use "
                                          "backend='numpy' (PHASESCREW_BACKEND=numpy)") from exc
                from . import _diskcache
                cache = _diskcache.KernelCache(_diskcache.cache_folder())   # a KernelCacheError: exit 2
                cache.touch()                        # in use: not pruned by another process (see _diskcache)
                _hold_in_use(cache)
                with cache.locked():
                    gone = cache.verify()
                if gone and cache.mode == "read":    # damaged and not ours to repair: none of it is loaded
                    cache.mode, cache.why = "none", (f"{len(gone)} of its files differ from its manifest "
                                                     f"({', '.join(gone[:3])}{', ...' if len(gone) > 3 else ''})")
                    gone = []
                if cache.mode == "write":
                    try:
                        _diskcache.prune_unused(cache.folder.parent, cache.folder)
                    except Exception:                # noqa: BLE001 - pruning never fails a run
                        pass
                from . import _passes, _state
                from . import kernels as module
                _defer_scipy_import()
                _relocated.extend((_state, _passes, module))
                _relocate(_relocated, cache.folder, cache.mode)
                _cache = cache
                _warn_discarded(gone)
                _warn_mode()
                _kernels = module
                _families.append(module)
    return _kernels


def derivative_kernels():
    """Import :mod:`._deriv_core` (and :mod:`._derivative_passes`) into the kernel families, once."""
    kernels()
    with _lock:
        from . import derivative_kernels
        if derivative_kernels not in _families:
            from . import _derivative_passes
            _relocated.extend((_derivative_passes, derivative_kernels))
            _relocate((_derivative_passes, derivative_kernels), _cache.folder, _cache.mode)
            _families.append(derivative_kernels)
    return derivative_kernels


def frame_kernels():
    """Import :mod:`.frame_kernels` (the frames and the centroidal momentum) into the kernel families, once."""
    kernels()
    with _lock:
        from . import frame_kernels as module
        if module not in _families:
            _relocate((module,), _cache.folder)
            _families.append(module)
    return module


def cache_folder():
    """The folder this process's compiled kernels are cached in (see :mod:`._diskcache`)."""
    from ._diskcache import cache_folder as folder
    return _cache.folder if _cache is not None else folder()


def kernel(name: str, self_test):
    """The kernel ``name`` of :mod:`.kernels`, :mod:`.derivative_kernels` or :mod:`.frame_kernels` (imported at
    the first use of one of its kernels), loaded (or compiled) and self-tested at its first use here.

    A kernel the disk cache lacks is announced first (one line on stderr, :class:`._compile.Compiling`, before
    numba is imported). The first use holds the cache folder's lock, calls ``self_test(name)``
    (:mod:`.api` passes :func:`._selftest.mismatches` on itself: the kernel's
    family of :data:`._selftest.SELF_TESTS` on the fixed chain, which loads
    or compiles it; a list of what differs), and records the checksums of
    the files it wrote. An exception from
    numba while loading discards that cache's files and compiles again, once;
    a self-test that still fails empties the cache folder and raises
    :class:`~phasescrew.PhasescrewError` naming it: no wrong number leaves.
    """
    k = _checked.get(name)
    if k is not None:
        return k
    if name in _in_test:                              # its own self-test, running now
        return _raw(name)
    from . import _announce
    with _announce.Compiling(_announce.missing([name])) as shown:     # the line, before numba is imported
        raw = _raw(name)
        with _lock:
            if name in _checked:
                return _checked[name]
            if name in _in_test:
                return raw
            _in_test.add(name)
            try:
                with _cache.locked():
                    _first_use(name, self_test)
            finally:
                _in_test.discard(name)
            _checked[name] = raw
        shown.done(name)
    return raw


def _raw(name: str):
    module = kernels()
    raw = getattr(module, name, None)
    if raw is None and name.startswith(("frames_", "centroidal_")):
        raw = getattr(frame_kernels(), name)
    return raw if raw is not None else getattr(derivative_kernels(), name)


def loaded(name: str) -> bool:
    """Whether kernel ``name`` is loaded and self-tested in this process (no import, no lock)."""
    return name in _checked


def loaded_kernels() -> tuple:
    """The kernels loaded and self-tested in this process."""
    return tuple(sorted(_checked))


def _first_use(name: str, mismatches) -> None:
    before = _cache.snapshot()
    try:
        try:
            bad = mismatches(name)
        except Exception as exc:
            full = _disk_full(exc)
            if full is None:
                raise
            _go_uncached(full)                        # a full disk: this process runs its kernels uncached
            bad = mismatches(name)
    except PhasescrewError:
        raise
    except Exception as exc:  # noqa: BLE001 - numba could not load what the checksums let through: any error, retried once
        _warn_discarded(_cache.discard_all())
        before = {}
        try:
            bad = mismatches(name)
        except PhasescrewError:
            raise
        except Exception as again:  # noqa: BLE001 - any error of numba, as one PhasescrewError naming the way out
            _cache.discard_all()
            raise PhasescrewError(f"the compiled backend cannot load or compile its kernel {name} ({again!r}, "
                                  f"first {exc!r}); its cache {_cache.folder} has been emptied; use "
                                  "backend='numpy' (PHASESCREW_BACKEND=numpy) if this persists") from None
    if bad:
        _cache.discard_all()
        raise PhasescrewError(f"the compiled kernel {name} failed its self-test ({', '.join(bad)} against the "
                              f"numpy engine's stored values): its cache {_cache.folder} was damaged and has been "
                              "emptied, the next process compiles it again; use backend='numpy' in this one")
    try:
        _cache.record(before)
    except OSError as exc:                            # the manifest cannot be written (a full disk): the files
        if _disk_full(exc) is None:                   # stay unrecorded, so the next process compiles them again
            raise
        _go_uncached(exc)
    _warn_compiled_here()


def _disk_full(exc: BaseException) -> OSError | None:
    """The ``OSError`` of a folder that takes no more files (full, over quota, read-only) in ``exc``'s chain
    (numba wraps what a helper function's save raised in its own errors), else ``None``."""
    from ._diskcache import UNWRITABLE
    seen = set()
    link: BaseException | None = exc
    while link is not None and id(link) not in seen:
        seen.add(id(link))
        if isinstance(link, OSError) and link.errno in UNWRITABLE:
            return link
        link = link.__cause__ or link.__context__
    return None


def _hold_in_use(cache) -> None:
    """Keep a shared lock on the folder's ``.in-use`` for the life of the process (see Pruning)."""
    global _in_use_fd
    if _in_use_fd is None:
        _in_use_fd = cache.hold_in_use()


def _go_uncached(exc: OSError) -> None:
    """The cache folder cannot take more files (a full disk, a quota): every kernel of this process runs
    uncached (compiled in memory at its first use), with one warning."""
    if _cache.mode == "none":
        return
    _cache.mode, _cache.why = "none", exc.strerror or str(exc)
    _relocate(_relocated, _cache.folder, "none")
    _warn_mode()


def _warn_mode() -> None:
    """When the cache folder is not written: one ``RuntimeWarning`` when the kernels run uncached; a read-only
    cache is said in the log only (``phasescrew`` logger, INFO): it is a setting, not a problem, unless it
    lacks a kernel (:func:`_warn_compiled_here`)."""
    if _cache.mode == "write" or _cache.mode in _warned:
        return
    _warned.add(_cache.mode)
    if _cache.mode == "read":
        import logging
        logging.getLogger("phasescrew").info("reading the kernel cache %s without writing it (%s)", _cache.folder,
                                             _cache.why)
        return
    import warnings
    warnings.warn(f"phasescrew runs its compiled kernels uncached in this process: its kernel cache {_cache.folder} "
                  f"cannot be used ({_cache.why}); each kernel is compiled at its first use, in memory",
                  RuntimeWarning, stacklevel=4)


def _warn_compiled_here() -> None:
    """Once: the kernels a read-only cache did not hold, compiled in this process."""
    if _cache.mode != "read" or "compiled" in _warned:
        return
    from ._numba_cache import COMPILED_HERE
    if COMPILED_HERE:
        _warned.add("compiled")
        import warnings
        warnings.warn(f"phasescrew's read-only kernel cache {_cache.folder} does not hold {len(COMPILED_HERE)} "
                      f"kernel function(s) ({', '.join(COMPILED_HERE[:2])}...): compiled for this process only",
                      RuntimeWarning, stacklevel=4)


def _after_fork_in_child() -> None:
    global _pool, _pool_workers, _lock
    _pool, _pool_workers = None, 0    # the parent's pool threads do not exist here
    _lock = threading.RLock()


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


def run(kernel, table, inputs, out, *extra, visits: int | None = None) -> None:
    """``kernel(*table.arrays, W, *inputs_chunk, *extra, out_chunk)`` over chunks of the ``B`` states.

    ``inputs`` are C-contiguous ``(B, ...)`` float64 arrays, ``out`` ``(B, ...)``;
    each worker allocates one workspace ``W`` (:func:`._table.work_size`). ``visits``: the joints (and frames)
    the kernel visits per state, when fewer than the tree's (a frame's Jacobian: the joints above it): the
    threads and chunks are counted from them, so a call whose work is a few joints per state stays on one thread.
    """
    B = out.shape[0]
    if B == 0:
        return
    if table.n == 0:
        out[...] = 0.0
        return
    args = table.arrays
    doubles = work_size(table.n, table.nv, dense=kernel.__name__ not in kernels().LIGHT_WORK)
    joint_states = B * max(1, table.n if visits is None else visits)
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
