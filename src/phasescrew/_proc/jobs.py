"""The job runners: :func:`run_jobs` here, in forked children (:mod:`.child`) or on a Dask scheduler.

:func:`run_jobs` runs ``fn(*task)`` for every task in this
process (``jobs=1``), in at most ``jobs`` forked children, or on an existing
Dask distributed scheduler (``dask="tcp://host:port"``, where ``fn`` must be
importable on the workers); results arrive through ``on_done(i, result)``.
An exception raised by a task is raised in the parent (a bug's traceback
from the child is attached as a note); a child that dies by a signal raises
:class:`WorkerDied`. Forked children need ``os.fork``; elsewhere ``jobs > 1``
raises :class:`~phasescrew.errors.InvalidInputError`.
"""

from __future__ import annotations

import contextlib
from collections import deque

from ..errors import InvalidInputError, PhasescrewError
from .child import Child, ChildExited

__all__ = ["WorkerDied", "run_jobs", "run_parallel", "run_dask", "DASK_TIMEOUT", "DASK_ALLOWED_FAILURES"]

DASK_TIMEOUT = 10.0         # seconds to reach the scheduler of --dask and to see a worker (--dask-timeout)
DASK_ALLOWED_FAILURES = 3    # distributed's default allowed-failures: workers a task may kill before KilledWorker


class WorkerDied(PhasescrewError):
    """A worker process ended without a result (killed by a signal, or exited) while running a task."""

def _call(send, fn, task) -> None:
    send(("ok", fn(*task)))


def _raise_from_child(exc: BaseException, text: str):
    if not isinstance(exc, PhasescrewError) and hasattr(exc, "add_note"):
        exc.add_note("raised in a worker process:\n" + text.rstrip())
    raise exc


def run_parallel(fn, tasks, jobs: int, on_done, *, describe=None) -> None:
    """``fn(*task)`` for every task in at most ``jobs`` forked children (one per task, none queued ahead).

    ``on_done(i, result)`` is called in the parent as each finishes. On any
    exception or interrupt, every running child is killed and reaped before
    it propagates. ``describe(i)`` names task ``i`` in :class:`WorkerDied`.
    """
    from multiprocessing.connection import wait
    pending = deque(enumerate(tasks))
    running: dict = {}
    try:
        while pending or running:
            while pending and len(running) < max(1, int(jobs)):
                i, task = pending.popleft()
                child = Child(_call, (fn, tuple(task)))
                running[child.conn] = (i, child)
            for conn in wait(list(running)):
                i, child = running.pop(conn)
                try:
                    message = child.recv(0)
                except ChildExited as exc:
                    what = describe(i) if describe else f"task {i}"
                    raise WorkerDied(f"{what}: the worker process was {exc.description}") from None
                finally:
                    child.close()
                if message[0] == "raise":
                    _raise_from_child(message[1], message[2])
                on_done(i, message[1])
    finally:
        for _, child in running.values():
            child.kill()
        for _, child in running.values():
            child.close()


def _dask_client(address: str, timeout: float):
    """A connected ``distributed.Client`` with at least one worker, or a one-line :class:`InvalidInputError`."""
    try:
        from distributed import Client
    except ImportError as exc:
        raise InvalidInputError(f"--dask needs the 'distributed' package ({exc}); pip install 'phasescrew[dask]'") \
            from None
    import re
    if re.fullmatch(r"[\w.\-\[\]:]+:\d+", address):     # host:port, as distributed accepts it
        address = "tcp://" + address
    scheme, sep, rest = address.partition("://")
    if not sep or scheme not in ("tcp", "tls", "ucx", "inproc", "ws", "wss"):
        raise InvalidInputError(f"--dask {address!r}: not a Dask scheduler address (tcp://host:port)")
    client = Client.__new__(Client)
    try:
        client.__init__(address, set_as_default=False, timeout=timeout)  # type: ignore[misc]  # see __new__ above
    except BaseException as exc:
        with contextlib.suppress(BaseException):
            client.close(timeout=1)
        if isinstance(exc, KeyboardInterrupt):
            raise
        reason = " ".join(str(exc).split()) or type(exc).__name__
        if isinstance(exc, MemoryError):
            reason = "the server there does not speak Dask's protocol"
        raise InvalidInputError(f"--dask {address!r}: cannot reach a Dask scheduler within {timeout:g} s "
                                f"(--dask-timeout): {reason[:300]}") from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except BaseException as exc:
        with contextlib.suppress(BaseException):
            client.close(timeout=1)
        if isinstance(exc, KeyboardInterrupt):
            raise
        raise InvalidInputError(f"--dask {address!r}: the scheduler has no worker (none joined within "
                                f"{timeout:g} s, --dask-timeout)") from None
    return client


def run_dask(address: str, fn, tasks, on_done, *, timeout: float | None = None) -> None:
    """``fn(*task)`` for every task on the Dask distributed scheduler at ``address`` (``fn`` importable there).

    A wrong address, a server that is not a Dask scheduler and a scheduler without workers are an
    :class:`InvalidInputError` within ``timeout`` seconds (default :data:`DASK_TIMEOUT`). While tasks run, a
    worker lost mid-task is Dask's to handle: it re-runs the task on another worker, and a task that kills
    :data:`DASK_ALLOWED_FAILURES` + 1 workers ends the run with :class:`WorkerDied`.
    """
    from distributed import as_completed
    timeout = DASK_TIMEOUT if timeout is None else float(timeout)
    client = _dask_client(address, timeout)
    futures = []
    try:
        futures = [client.submit(fn, *task, pure=False) for task in tasks]
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures, loop=client.loop):
            try:
                result = fut.result()
            except Exception as exc:
                if type(exc).__name__ == "KilledWorker":
                    raise WorkerDied(f"task {index[fut.key]} on --dask {address!r}: its worker process died "
                                     f"({' '.join(str(exc).split())[:300]})") from None
                raise
            on_done(index[fut.key], result)
    finally:
        with contextlib.suppress(Exception):
            client.cancel(futures)
        with contextlib.suppress(Exception):
            client.close(timeout=timeout)


def run_jobs(fn, tasks, on_done, *, jobs: int = 1, dask: str | None = None, describe=None,
             dask_timeout: float | None = None) -> None:
    """Run ``fn(*task)`` for every task: on ``dask``, in ``jobs`` children, or here (``jobs=1``)."""
    tasks = [tuple(t) for t in tasks]
    if dask:
        run_dask(dask, fn, tasks, on_done, timeout=dask_timeout)
    elif jobs > 1 and len(tasks) > 1:
        run_parallel(fn, tasks, min(int(jobs), len(tasks)), on_done, describe=describe)
    else:
        for i, task in enumerate(tasks):
            on_done(i, fn(*task))
