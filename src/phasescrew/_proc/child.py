"""Child processes that end with their parent: :class:`Child`, the setup every child runs, the clean-up.

The processes phasescrew starts (the workers of :mod:`.jobs`, the per-robot child of ``--isolate``, the
controller pool of ``paper``) are all :class:`Child` processes; the rules:

* **Children end with their parent, whatever ends it.** Every child is
  started by :class:`Child` (a forked process) and, before it runs any task,
  asks the kernel to kill it when its parent dies (Linux
  ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ``ctypes``) and starts a
  watchdog thread that kills it as soon as ``os.getppid()`` changes (every
  0.2 s; the same guarantee where ``prctl`` does not exist, and a second one
  where it does). A ``SIGKILL`` of the parent therefore leaves no orphan.
* **Children never write files.** They send their result to the parent
  through a pipe; the parent writes (atomically, :mod:`phasescrew._io`). Nothing is
  written after the parent has gone.
* **The parent decides.** Children ignore ``SIGINT`` (a terminal's Ctrl-C
  reaches the whole process group) and take ``SIGTERM``'s default action;
  when the parent is interrupted, or fails, it kills its children with
  ``SIGKILL`` and waits for them before the exception goes on, so no task
  queued or in flight outlives the interrupt (signals as interrupts: :mod:`.signals`).
* **The caller prepares what every child would repeat.** A child inherits the parent's memory, so the caller
  loads before it forks what each child would load again (the compiled engine's kernels:
  :func:`phasescrew.engine.prepare_to_fork`); this module knows nothing of the engine.

Forked children need ``os.fork`` (Linux, macOS); elsewhere a :class:`Child`
raises :class:`~phasescrew.errors.InvalidInputError`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
import traceback

from ..errors import InvalidInputError
from .signals import TERMINATING, describe_exit

__all__ = ["ChildExited", "child_setup", "Child", "kill_descendants", "ISOLATION_MARK", "can_fork"]

_WATCH_INTERVAL = 0.2       # seconds between two looks at os.getppid() in a child
_PR_SET_PDEATHSIG = 1       # <linux/prctl.h>
_PR_SET_CHILD_SUBREAPER = 36
#: Set in an isolated child's environment (a random token per child): every process it starts inherits it, so
#: the parent finds them after they left its session or lost their parent (:func:`kill_descendants`).
#: Not ``PHASESCREW_*``: those are the user's settings, checked by the command line.
ISOLATION_MARK = "_PHASESCREW_ISOLATED_BY"


class ChildExited(Exception):
    """Raised by :meth:`Child.recv` when the child has ended; ``description`` says how."""

    def __init__(self, exitcode: int | None) -> None:
        self.exitcode = exitcode
        self.description = describe_exit(exitcode)
        super().__init__(self.description)


# --------------------------------------------------------------------------- children

def can_fork() -> bool:
    return hasattr(os, "fork")


def _prctl(option: int, value: int) -> None:
    """Linux ``prctl(option, value)`` through ``ctypes`` (no-op elsewhere, or where it fails)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(option, value, 0, 0, 0)
    except (OSError, AttributeError):
        pass


def _set_parent_death_signal() -> None:
    """Linux: ask the kernel to SIGKILL this process when its parent dies (no-op elsewhere)."""
    _prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL))


def _identity(pid: int, needle: bytes) -> tuple[int, bool] | None:
    """``(parent pid, whether its environment holds needle)`` of a live process (``/proc``), else None."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[1].split()
        if fields[0] == b"Z":                            # a zombie is dead already
            return None
        with open(f"/proc/{pid}/environ", "rb") as f:
            return int(fields[1]), needle in f.read().split(b"\0")
    except (OSError, ValueError, IndexError):            # gone, or not ours to read
        return None


def _scan(root: int, needle: bytes) -> set[int]:
    """The live processes (``/proc``) whose parent chain reaches ``root`` or whose environment holds ``needle``."""
    parents: dict[int, int] = {}
    marked = set()
    try:
        names = os.listdir("/proc")
    except OSError:
        return set()
    for name in names:
        if not name.isdigit() or int(name) in (os.getpid(), root):
            continue
        seen = _identity(int(name), needle)
        if seen is not None:
            parents[int(name)] = seen[0]
            if seen[1]:
                marked.add(int(name))
    children: dict[int, list] = {}
    for pid, ppid in parents.items():
        children.setdefault(ppid, []).append(pid)
    found, stack = set(marked), [root, *marked]
    while stack:
        for pid in children.get(stack.pop(), ()):
            if pid not in found:
                found.add(pid)
                stack.append(pid)
    return found


def kill_descendants(root: int, mark: str) -> int:
    """``SIGKILL`` every process descended from ``root`` or carrying ``ISOLATION_MARK=mark`` in its environment,
    until a look at ``/proc`` finds none (Linux; elsewhere nothing is done); returns how many were killed.

    The parent chain finds what an isolated child started while the child lives (it is a child subreaper:
    a daemon's double fork stays below it); the mark finds the rest, a helper in a session of its own included,
    even after the child died (its orphans then belong to init). A helper with a cleared environment whose
    parent chain broke (the child crashed) escapes. Each process is signalled through a ``pidfd`` opened
    before it is looked at again, so a pid reused since the scan is never hit.
    """
    if not os.path.isdir("/proc") or not mark:
        return 0
    needle = f"{ISOLATION_MARK}={mark}".encode()
    killed: set[int] = set()
    for _ in range(50):                                  # a helper forking while we look: look again
        found = _scan(root, needle) - killed
        if not found:
            break
        tree = found | killed | {root}
        for pid in found:
            _kill_checked(pid, needle, tree)
        killed |= found
    return len(killed)


def _kill_checked(pid: int, needle: bytes, tree: set) -> None:
    """SIGKILL ``pid`` if, seen through a pidfd (Linux 5.3+), it still carries the mark or a parent in ``tree``."""
    with contextlib.suppress(OSError):
        if not (hasattr(os, "pidfd_open") and hasattr(signal, "pidfd_send_signal")):   # pragma: no cover
            os.kill(pid, signal.SIGKILL)
            return
        fd = os.pidfd_open(pid)                          # this process, whatever the pid later names
        try:
            seen = _identity(pid, needle)
            if seen is not None and (seen[1] or seen[0] in tree):
                signal.pidfd_send_signal(fd, signal.SIGKILL)
        finally:
            os.close(fd)


def _watch_parent(parent_pid: int) -> None:
    while True:
        time.sleep(_WATCH_INTERVAL)
        if os.getppid() != parent_pid:
            os.kill(os.getpid(), signal.SIGKILL)


def child_setup(parent_pid: int) -> None:
    """Run first in every child: die with the parent, leave interrupts to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in TERMINATING:
        signal.signal(s, signal.SIG_DFL)
    _set_parent_death_signal()
    if os.getppid() != parent_pid:           # the parent died before prctl took effect
        os.kill(os.getpid(), signal.SIGKILL)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="phasescrew-parent-watch", daemon=True).start()


def _child_main(conn, parent_pid: int, target, args, group: bool = False, mark: str = "") -> None:
    if group:
        with contextlib.suppress(OSError):
            os.setsid()                      # its own session and process group: ended whole (Child.close)
        os.environ[ISOLATION_MARK] = mark    # inherited by whatever it starts, a new session included
        _prctl(_PR_SET_CHILD_SUBREAPER, 1)   # orphans of what it starts stay its descendants while it lives
    child_setup(parent_pid)
    try:
        target(conn.send, *args)
    except BaseException as exc:  # noqa: BLE001 - sent to the parent, which raises it
        _send_exception(conn, exc)
    finally:
        with contextlib.suppress(Exception):
            conn.close()


def _send_exception(conn, exc: BaseException) -> None:
    text = "".join(traceback.format_exception(exc))
    try:
        conn.send(("raise", exc, text))
    except Exception:  # noqa: BLE001 - an exception that does not pickle: its text
        conn.send(("raise", RuntimeError(f"{type(exc).__name__}: {exc}"), text))


class Child:
    """A forked child running ``target(send, *args)``; ``send(message)`` reaches :meth:`recv`.

    The child runs :func:`child_setup` first. Arguments are inherited
    through ``fork`` (never pickled); messages are pickled. A target that
    raises sends ``("raise", exception, traceback_text)``.

    ``group=True`` (an isolated implementation): the child starts its own
    session, hence process group, and :meth:`close` kills the whole group
    (``SIGKILL`` to ``-pid``) before reaping the child, on a timeout, a crash
    or a normal end alike: helper processes the implementation started (a
    solver server) go with it. On Linux, helpers that left the group (a
    session of their own, ``start_new_session=True``) go too: the child
    marks its environment (:data:`ISOLATION_MARK`) and is a child
    subreaper, and :meth:`close` kills every process that carries the mark
    or descends from the child (:func:`kill_descendants`). A helper that
    clears its environment and loses its parent (a crash of the child), or
    outlives a ``SIGKILL`` of phasescrew itself, is beyond this.
    """

    def __init__(self, target, args=(), *, group: bool = False) -> None:
        if not can_fork():
            raise InvalidInputError("child processes need os.fork (Linux or macOS); run without --jobs/--isolate")
        import multiprocessing
        self.conn, child_conn = multiprocessing.Pipe(duplex=False)
        # a plain fork, not multiprocessing.Process: a daemonic process (a Dask worker under a nanny, a
        # multiprocessing pool worker) may not start Process children, and an isolated implementation runs in
        # such a worker under --dask; the parent kills and reaps its children itself, and they die with it
        # (child_setup)
        self.group = bool(group)
        self.mark = os.urandom(8).hex() if self.group else ""
        self.process = _Forked(_child_main, (child_conn, os.getpid(), target, tuple(args), self.group, self.mark),
                               self.conn, self.group)
        child_conn.close()                   # the parent's copy: EOF on self.conn once the child is gone

    @property
    def pid(self) -> int | None:
        return self.process.pid

    def recv(self, timeout: float | None = None):
        """The next message; ``TimeoutError`` after ``timeout`` seconds; :class:`ChildExited` when it ended."""
        if not self.conn.poll(timeout):
            raise TimeoutError(f"no message within {timeout} s")
        try:
            return self.conn.recv()
        except EOFError:
            self.process.join()
            raise ChildExited(self.process.exitcode) from None

    def kill(self) -> None:
        if self.process.is_alive():
            with contextlib.suppress(OSError):
                self.process.kill()

    def close(self) -> None:
        """Kill (if still running) and reap the child, with its process group if it has one; close the pipe."""
        if self.group:                       # every helper it started, by ancestry and by the mark; the group
            kill_descendants(self.process.pid, self.mark)
            self.process.kill_group()        # the child and its group (it is not reaped yet)
            kill_descendants(self.process.pid, self.mark)   # what the group started while it was being killed
        self.kill()
        self.process.join()
        with contextlib.suppress(Exception):
            self.conn.close()


class _Forked:
    """A forked process running ``fn(*args)`` then ``os._exit``; the parts of ``multiprocessing.Process`` that
    :class:`Child` uses (``pid``, ``is_alive``, ``kill``, ``join``, ``exitcode``: negative for a signal)."""

    def __init__(self, fn, args, parent_end, group: bool = False) -> None:
        self.group = group
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        pid = os.fork()
        if pid == 0:                                     # the child
            code = 1
            try:
                with contextlib.suppress(Exception):
                    parent_end.close()
                fn(*args)
                code = 0
            finally:
                for stream in (sys.stdout, sys.stderr):
                    with contextlib.suppress(Exception):
                        stream.flush()
                os._exit(code)
        self.pid = pid
        self.exitcode: int | None = None

    def _reaped(self, flags: int) -> bool:
        """Reap the child if it has ended (``flags=os.WNOHANG``) or once it ends (``0``); with ``group``, its
        process group is killed first, while the unreaped child still holds the group's id."""
        if self.exitcode is not None:
            return True
        try:
            if self.group:
                ended = os.waitid(os.P_PID, self.pid, os.WEXITED | os.WNOWAIT | flags)
                if ended is None:
                    return False
                self.kill_group()
            pid, status = os.waitpid(self.pid, flags)
        except ChildProcessError:                         # reaped elsewhere
            self.exitcode = -signal.SIGKILL
            return True
        if pid == 0:
            return False
        self.exitcode = os.waitstatus_to_exitcode(status)
        return True

    def kill_group(self) -> None:
        if self.exitcode is None:
            with contextlib.suppress(OSError):
                os.killpg(self.pid, signal.SIGKILL)

    def is_alive(self) -> bool:
        return not self._reaped(os.WNOHANG)

    def kill(self) -> None:
        if self.is_alive():                               # not yet reaped: its pid is still ours
            with contextlib.suppress(OSError):
                os.kill(self.pid, signal.SIGKILL)

    def join(self) -> None:
        self._reaped(0)


