"""Child processes that end with their parent, termination signals as interrupts, and the job runners.

One module for every process phasescrew starts: the workers of
``validate --jobs`` and ``conformance --jobs``, the per-robot child of
``--isolate`` and the controller pool of ``paper``. The rules:

* **Children end with their parent, whatever ends it.** Every child is
  started by :class:`Child` (a forked process) and, before it runs any task,
  asks the kernel to kill it when its parent dies (Linux
  ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` through ``ctypes``) and starts a
  watchdog thread that kills it as soon as ``os.getppid()`` changes (every
  0.2 s; the same guarantee where ``prctl`` does not exist, and a second one
  where it does). A ``SIGKILL`` of the parent therefore leaves no orphan.
* **Children never write files.** They send their result to the parent
  through a pipe; the parent writes (atomically, :mod:`._io`). Nothing is
  written after the parent has gone.
* **A death is seen by the exit** (the child's ``pidfd``, else ``waitpid``), never by the pipe's end of
  file, which a process the implementation forked without ``exec`` holds; such a copy gets that descriptor
  pointed at ``/dev/null`` (an ``os.register_at_fork`` hook) and dies with its child's process group.
* **The parent decides.** Children ignore ``SIGINT`` (a terminal's Ctrl-C
  reaches the whole process group) and take ``SIGTERM``'s default action;
  when the parent is interrupted, or fails, it kills its children with
  ``SIGKILL`` and waits for them before the exception goes on, so no task
  queued or in flight outlives the interrupt.
* **SIGTERM and SIGHUP are interrupts like SIGINT.**
  :func:`termination_as_interrupt` makes them raise :class:`Terminated`, a
  ``KeyboardInterrupt``; the command line exits with ``128 + signal``
  (130 for SIGINT, 143 for SIGTERM) and every report set is whole or absent.

Job runners: :func:`run_jobs` runs ``fn(*task)`` for every task in this
process (``jobs=1``), in at most ``jobs`` forked children, or on an existing
Dask distributed scheduler (``dask="tcp://host:port"``, where ``fn`` must be
importable on the workers); results arrive through ``on_done(i, result)``.
An exception raised by a task is raised in the parent (a bug's traceback
from the child is attached as a note); a child that dies by a signal raises
:class:`WorkerDied`.

Forked children need ``os.fork`` (Linux, macOS); elsewhere ``jobs > 1`` and
isolation raise :class:`~phasescrew.errors.InvalidInputError`.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
import traceback
from collections import deque

from .errors import InvalidInputError, PhasescrewError

__all__ = ["Terminated", "ImplementationInterrupt", "code_interrupts", "WorkerDied", "ChildExited", "termination_as_interrupt", "interrupt_exit_code",
           "describe_exit", "child_setup", "Child", "kill_descendants", "ISOLATION_MARK", "run_jobs", "run_parallel", "run_dask", "can_fork", "BEFORE_FORK"]

#: Signals handled like Ctrl-C by :func:`termination_as_interrupt`.
TERMINATING = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)

_WATCH_INTERVAL = 0.2       # seconds between two looks at os.getppid() in a child
_EXIT_POLL = 0.1            # seconds between two waitpid looks at a child, where there is no pidfd
DASK_TIMEOUT = 10.0         # seconds to reach the scheduler of --dask and to see a worker (--dask-timeout)
DASK_ALLOWED_FAILURES = 3    # distributed's default allowed-failures: workers a task may kill before KilledWorker
_PR_SET_PDEATHSIG = 1       # <linux/prctl.h>
_PR_SET_CHILD_SUBREAPER = 36
#: Set in an isolated child's environment (a random token per child): every process it starts inherits it, so
#: the parent finds them after they left its session or lost their parent (:func:`kill_descendants`).
#: Not ``PHASESCREW_*``: those are the user's settings, checked by the command line.
ISOLATION_MARK = "_PHASESCREW_ISOLATED_BY"


class Terminated(KeyboardInterrupt):
    """A termination signal (SIGTERM, SIGHUP, or SIGINT once handled here) raised as an interrupt."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal_name(self.signum))


class ImplementationInterrupt(Exception):
    """A ``KeyboardInterrupt`` or ``GeneratorExit`` that an implementation's own code raised (no signal came):
    an ordinary exception, so that it is that quantity's ``error`` like any other (:func:`code_interrupts`)."""


@contextlib.contextmanager
def code_interrupts():
    """Run an implementation's code: a ``KeyboardInterrupt``/``GeneratorExit`` it raises becomes
    :class:`ImplementationInterrupt`; a real signal still interrupts (a :class:`Terminated`).

    Under :func:`termination_as_interrupt` (the CLI) every signal already raises :class:`Terminated`. Elsewhere
    (the library, in the main thread, with Python's default SIGINT handler) a SIGINT handler raising
    ``Terminated(SIGINT)`` is installed for the block, so the two stay apart; in other threads no signal
    arrives, so any interrupt there is the code's.
    """
    installed = None
    if threading.current_thread() is threading.main_thread():
        with contextlib.suppress(OSError, ValueError, TypeError):
            if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
                def handler(signum, frame):
                    raise Terminated(signum)
                installed = signal.signal(signal.SIGINT, handler)
    try:
        yield
    except (KeyboardInterrupt, GeneratorExit) as exc:
        if isinstance(exc, Terminated):
            raise
        text = " ".join(str(exc).split())
        raise ImplementationInterrupt(f"the implementation raised {type(exc).__name__}"
                                      f"{': ' + text if text else ''} (no signal came)") from None
    finally:
        if installed is not None:
            with contextlib.suppress(OSError, ValueError, TypeError):
                signal.signal(signal.SIGINT, installed)


class WorkerDied(PhasescrewError):
    """A worker process ended without a result (killed by a signal, or exited) while running a task."""


class ChildExited(Exception):
    """Raised by :meth:`Child.recv` when the child has ended; ``description`` says how."""

    def __init__(self, exitcode: int | None) -> None:
        self.exitcode = exitcode
        self.description = describe_exit(exitcode)
        super().__init__(self.description)


def signal_name(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def describe_exit(exitcode: int | None) -> str:
    """``"killed by SIGSEGV"``, ``"exited with status 3"``, ...: how a child process ended."""
    if exitcode is None:
        return "ended without a result"
    if exitcode < 0:
        text = f"killed by {signal_name(-exitcode)}"
        if -exitcode == getattr(signal, "SIGKILL", 9):
            text += " (the kernel's out-of-memory killer sends SIGKILL)"
        return text
    return f"exited with status {exitcode} before sending its result"


def interrupt_exit_code(exc: BaseException) -> int:
    """The shell's exit status for an interrupt: ``128 + signal`` (130 for Ctrl-C, 143 for SIGTERM)."""
    return 128 + int(getattr(exc, "signum", signal.SIGINT))


@contextlib.contextmanager
def termination_as_interrupt():
    """Within the block, SIGINT, SIGTERM and SIGHUP raise :class:`Terminated` (once; repeats are ignored
    while the first unwinds, so clean-up is not cut short). Outside the main thread it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    fired = []

    def handler(signum, frame):
        if fired:
            return
        fired.append(signum)
        raise Terminated(signum)

    saved = {}
    for s in (signal.SIGINT,) + TERMINATING:
        try:
            saved[s] = signal.signal(s, handler)
        except (OSError, ValueError):
            pass
    try:
        yield
    finally:
        for s, old in saved.items():
            with contextlib.suppress(OSError, ValueError, TypeError):
                signal.signal(s, old)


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


#: Work done in the parent before it forks a child, that every child would otherwise repeat: callables without
#: arguments, cheap once done (the compiled engine loads its kernels, which each child would load again).
#: A failure is ignored: the child then does the work itself.
BEFORE_FORK: list = []


def _before_fork() -> None:
    for prepare in list(BEFORE_FORK):
        with contextlib.suppress(Exception):
            prepare()


def child_setup(parent_pid: int) -> None:
    """Run first in every child: die with the parent, leave interrupts to the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for s in TERMINATING:
        signal.signal(s, signal.SIG_DFL)
    _set_parent_death_signal()
    if os.getppid() != parent_pid:           # the parent died before prctl took effect
        os.kill(os.getpid(), signal.SIGKILL)
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="phasescrew-parent-watch", daemon=True).start()


#: The write end of this process's result pipe (a :class:`Child`), which a process it forks must not hold.
_result_fd: int | None = None


def _forget_result_pipe() -> None:
    """In a process forked by a child: its copy of the result pipe's write end points at ``/dev/null`` (it
    neither holds the pipe open nor writes into it; the descriptor stays valid for its Connection object)."""
    global _result_fd
    fd, _result_fd = _result_fd, None
    if fd is not None:
        with contextlib.suppress(OSError):
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, fd)
            os.close(null)


os.register_at_fork(after_in_child=_forget_result_pipe)


def _child_main(conn, parent_pid: int, target, args, group: bool = False, mark: str = "") -> None:
    global _result_fd
    with contextlib.suppress(OSError):       # a session (isolated) or a process group of its own: ended whole
        os.setsid() if group else os.setpgid(0, 0)
    os.environ[ISOLATION_MARK] = mark        # inherited by whatever it starts, a new session included
    _prctl(_PR_SET_CHILD_SUBREAPER, 1)       # orphans of what it starts stay its descendants while it lives
    _result_fd = conn.fileno()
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

    Every child leads a process group (``group=True``, an isolated implementation: a session) that
    :meth:`close` kills whole before reaping it, on a timeout, a crash or a normal end alike: helpers it
    started (a solver server, a Python fork) go with it. On Linux, helpers that left the group go too: the
    child marks its environment (:data:`ISOLATION_MARK`, seen by what it starts with ``exec``) and is a child
    subreaper, and :meth:`close` kills what carries the mark or descends from it (:func:`kill_descendants`).
    A helper that leaves the group, clears its environment and loses its parent (a crash of the child), or
    outlives a ``SIGKILL`` of phasescrew itself, is beyond this.
    """

    def __init__(self, target, args=(), *, group: bool = False) -> None:
        if not can_fork():
            raise InvalidInputError("child processes need os.fork (Linux or macOS); run without --jobs/--isolate")
        import multiprocessing
        _before_fork()
        self.conn, child_conn = multiprocessing.Pipe(duplex=False)
        # a plain fork, not multiprocessing.Process: a daemonic process (a Dask worker under a nanny, a
        # multiprocessing pool worker) may not start Process children, and an isolated implementation runs in
        # such a worker under --dask; the parent kills and reaps its children itself, and they die with it
        # (child_setup)
        self.group = bool(group)
        self.mark = os.urandom(8).hex()      # every child: what it starts is found and ended with it (close)
        self.process = _Forked(_child_main, (child_conn, os.getpid(), target, tuple(args), self.group, self.mark),
                               self.conn, True)
        if not self.group:                   # no window before the child's own setpgid (a session leader cannot)
            with contextlib.suppress(OSError):
                os.setpgid(self.process.pid, self.process.pid)
        child_conn.close()                   # the parent's copy: EOF on self.conn once the child is gone

    @property
    def pid(self) -> int | None:
        return self.process.pid

    def waitables(self) -> list:
        """Its pipe and, where the kernel gives one (Linux 5.3+), its ``pidfd`` (readable once it ended)."""
        return [self.conn] + ([self.process.sentinel] if self.process.sentinel is not None else [])

    def recv(self, timeout: float | None = None):
        """The next message; ``TimeoutError`` after ``timeout`` seconds; :class:`ChildExited` once it ended (seen
        by its exit: ``pidfd``, else ``waitpid`` every :data:`_EXIT_POLL` s); messages sent before come first."""
        from multiprocessing.connection import wait
        deadline = None if timeout is None else time.monotonic() + max(0.0, float(timeout))
        watched = self.waitables()
        while True:
            left = None if deadline is None else max(0.0, deadline - time.monotonic())
            poll = _EXIT_POLL if left is None else min(left, _EXIT_POLL)      # where there is no pidfd
            ready = wait(watched, left if self.process.sentinel is not None else poll)
            if self.conn in ready:
                with contextlib.suppress(EOFError):
                    return self.conn.recv()
                return self._ended()
            if ready or not self.process.is_alive():
                return self._ended()
            if deadline is not None and time.monotonic() >= deadline:
                raise TimeoutError(f"no message within {timeout} s")

    def _ended(self):
        """The child ended: a message it sent before, else :class:`ChildExited` (read without blocking: a message
        it did not finish writing, in a pipe a forked process still holds, is none)."""
        with contextlib.suppress(OSError, ValueError, EOFError):
            os.set_blocking(self.conn.fileno(), False)
            if self.conn.poll(0):
                return self.conn.recv()
        self.process.join()
        raise ChildExited(self.process.exitcode) from None

    def kill(self) -> None:
        if self.process.is_alive():
            with contextlib.suppress(OSError):
                self.process.kill()

    def close(self) -> None:
        """Kill (if still running) and reap the child, its process group and what it started; close the pipe."""
        kill_descendants(self.process.pid, self.mark)      # every helper it started, by ancestry and by the mark
        self.process.kill_group()            # the child and its group (not reaped yet): a Python fork is there
        self.kill()
        kill_descendants(self.process.pid, self.mark)      # what they started while they were being killed
        self.process.join()
        with contextlib.suppress(Exception):                # the pidfd (None where there is none: TypeError)
            os.close(self.process.sentinel)  # type: ignore[arg-type]
        self.process.sentinel = None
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
        self.sentinel: int | None = None         # a pidfd: readable once the child has ended (Linux 5.3+)
        with contextlib.suppress(AttributeError, OSError):
            self.sentinel = os.pidfd_open(pid)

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
    running: dict = {}                       # a child's pipe and pidfd -> (task index, child)
    try:
        while pending or running:
            while pending and len({id(c) for _, c in running.values()}) < max(1, int(jobs)):
                i, task = pending.popleft()
                child = Child(_call, (fn, tuple(task)))
                for w in child.waitables():
                    running[w] = (i, child)
            polled = all(child.process.sentinel is not None for _, child in running.values())
            ready = wait(list(running), None if polled else _EXIT_POLL)
            finished = {id(c): (i, c) for w, (i, c) in running.items()
                        if w in ready or (not polled and not c.process.is_alive())}
            for i, child in finished.values():
                for w in child.waitables():
                    running.pop(w, None)
                try:
                    message = child.recv(0)
                except ChildExited as exc:
                    what = describe(i) if describe else f"task {i}"
                    how = exc.description if exc.description.startswith("exited") else f"was {exc.description}"
                    raise WorkerDied(f"{what}: the worker process {how}") from None
                finally:
                    child.close()
                if message[0] == "raise":
                    _raise_from_child(message[1], message[2])
                on_done(i, message[1])
    finally:
        left = {id(c): c for _, c in running.values()}.values()
        for child in left:
            child.kill()
        for child in left:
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
    except BaseException as exc:      # noqa: BLE001 - an unreachable or foreign server: one line, exit 2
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
    except BaseException as exc:      # noqa: BLE001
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
            except Exception as exc:  # noqa: BLE001 - sorted below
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
