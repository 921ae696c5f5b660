"""Compiling kernels: in this process, in worker processes side by side, in the background.

Whenever kernels compile, one line on stderr says so first (:mod:`._announce`).

Three ways a kernel gets compiled:

* **in this process**, at the first use of a kernel that is not in the cache (:func:`._runtime.kernel`, under
  the cache's lock): one kernel, when a call with ``backend="compiled"`` needs it;
* **in worker processes** (:func:`compile_kernels`): several kernels split over ``jobs`` processes (each a
  fresh interpreter, compiling into a private cache root, self-testing there; the results adopted into the
  shared cache under its lock, :meth:`._diskcache.KernelCache.adopt`). :func:`.api.warm_up`
  (``phasescrew warm-up``) and the runs that know the kernels they need before they start use it: on two cores
  the cold compile of every kernel takes about half the time of one process;
* **in the background** (:func:`compile_in_background`): ``backend="auto"`` asks for the kernels a large call
  would pay for and serves that call, and every call until they are in the cache, with the numpy backend; a
  thread waits for the workers (they compile in their own processes: no lock of this process, nor the
  interpreter's, is held meanwhile) and the next call loads them.

Workers (:mod:`._compile_worker`) end with the process that started them
(:func:`phasescrew._proc.child.child_setup`), and never write into the shared cache themselves. The line and the
progress: :mod:`._announce`.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from pathlib import Path

from ...errors import PhasescrewError
from . import _catalog
from ._announce import Compiling, missing

__all__ = ["compile_kernels", "compile_in_background", "background_compiling", "default_jobs"]

def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def default_jobs() -> int:
    """Worker processes for a compile: the cores this process may use that are free now (the cores less the
    1-minute load average, rounded; at least 1). Side by side, the workers compile the passes their kernels
    share once each, about a third more work in all: on a saturated machine that only adds, so one worker then."""
    cores = _cores()
    try:
        load = os.getloadavg()[0]
    except (AttributeError, OSError):
        return cores
    return max(1, min(cores, int(round(cores - load))))


_background_lock = threading.Lock()
_background_pending: set = set()
_background_running: set = set()
_background_thread: threading.Thread | None = None


def compile_kernels(names, jobs: int | None = None, *, background: bool = False) -> list[str]:
    """Compile every kernel of ``names`` missing from the disk cache, in at most ``jobs`` worker processes
    (default :func:`default_jobs`), and adopt them into the cache; returns the kernels compiled.

    Raises :class:`~phasescrew.PhasescrewError` when a worker fails (its last line of stderr said); the
    kernels the other workers compiled are adopted all the same.
    """
    import shutil           # here, not at the top: ``import phasescrew`` does not pay for them
    import subprocess
    import tempfile

    from ._diskcache import BUILD_PREFIX, KernelCache, cache_folder
    cache = KernelCache(cache_folder())
    todo = [k for k in names if not cache.has_kernel(k)]
    if not todo:
        return []
    jobs = max(1, min(int(jobs or default_jobs()), len(todo)))
    groups = _catalog.balanced(todo, jobs)
    build = Path(tempfile.mkdtemp(prefix=BUILD_PREFIX, dir=str(cache.folder.parent)))
    procs: list = []
    failed: list[str] = []
    try:
        with Compiling(todo, len(groups), background=background) as shown:
            for i, group in enumerate(groups):
                env = {**os.environ, "PHASESCREW_CACHE_DIR": str(build / f"worker{i}")}
                with open(build / f"worker{i}.err", "w") as err:     # a file: a chatty worker never blocks
                    procs.append(subprocess.Popen(
                        [sys.executable, "-m", "phasescrew.engine.compiled._compile_worker", str(os.getpid()), *group],
                        env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=err, text=True))
            readers = [threading.Thread(target=_read_done, args=(p, shown), daemon=True) for p in procs]
            for r in readers:
                r.start()
            for i, (p, r) in enumerate(zip(procs, readers)):
                p.wait()
                r.join()
                if p.returncode != 0:
                    lines = (build / f"worker{i}.err").read_text(errors="replace").strip().splitlines()
                    failed.append(lines[-1] if lines else f"exit status {p.returncode}")
            with cache.locked():
                for i in range(len(groups)):
                    for folder in (build / f"worker{i}").glob("kernels-*"):
                        cache.adopt(folder)
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait()
            with contextlib.suppress(Exception):
                p.stdout.close()
        shutil.rmtree(build, ignore_errors=True)
    if failed:
        raise PhasescrewError(f"compiling phasescrew's kernels in worker processes failed: {failed[0]}")
    return todo


def _read_done(proc, shown: Compiling) -> None:
    for line in proc.stdout:
        parts = line.split()
        if len(parts) >= 2 and parts[0] == "done":
            shown.done(parts[1])


def compile_in_background(names) -> list[str]:
    """Start compiling the kernels of ``names`` the cache lacks in worker processes, from a thread of this
    process, and return at once the kernels asked for (those already on their way included); a second call
    while one runs adds its kernels to the next round."""
    global _background_thread
    todo = missing(names)
    with _background_lock:
        new = [k for k in todo if k not in _background_pending and k not in _background_running]
        _background_pending.update(new)
        if new and (_background_thread is None or not _background_thread.is_alive()):
            _background_thread = threading.Thread(target=_background, name="phasescrew-compile", daemon=True)
            _background_thread.start()
    return todo


def background_compiling() -> tuple:
    """The kernels compiling in the background now, or waiting to."""
    with _background_lock:
        return tuple(sorted(_background_pending | _background_running))


def _background() -> None:
    while True:
        with _background_lock:
            batch = sorted(_background_pending)
            _background_pending.clear()
            _background_running.update(batch)
            if not batch:
                return
        try:
            compile_kernels(batch, background=True)
        except Exception as exc:  # noqa: BLE001 - the numpy backend goes on serving; say why once
            with contextlib.suppress(Exception):
                sys.stderr.write(f"phasescrew: compiling kernels in the background failed ({exc}); the numpy "
                                 "backend serves on\n")
        finally:
            with _background_lock:
                _background_running.difference_update(batch)
