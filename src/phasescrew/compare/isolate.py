"""Run an implementation in a child process, so that its crash or hang is a result, not the end of the run.

:func:`isolated_values` is the in-process step of :func:`~.comparison.run_comparison` (bind
the implementation to the chain, then compute each quantity) moved into a
forked child (:class:`phasescrew._proc.child.Child`: it ends with its parent),
in a session and process group of its own that is killed whole when the
child is done, times out or crashes (helper processes the implementation
started go with it).
Pinocchio's reference values stay in the parent. The child tells the parent
which quantity it starts before computing it, then sends the value (or the
``error``/``skipped`` result the implementation's exception gave); so when
the child dies the parent knows where:

* killed by a signal (a segfault, ``abort()``, the out-of-memory killer):
  that quantity is an ``error`` "killed by SIGSEGV in mass_matrix"; a new
  child is started for the quantities after it (``prepare`` runs again);
* a death in ``prepare(chain)`` or the constructor: every quantity is that
  ``error`` ("killed by SIGABRT in prepare(chain)");
* ``timeout`` seconds (for the whole robot, children and re-starts
  included) run out: the child is killed; the quantity it was in is an
  ``error`` "timed out after T s in forward_dynamics", every quantity not
  yet computed an ``error`` saying it was not run.

A Python exception in ``prepare`` or the constructor is raised here as the
same :class:`~phasescrew.errors.ImplementationError` that the in-process run
raises. What the child prints on its stdout and stderr (C++ libraries log
there) is captured, not shown; its lines are appended to ``printed``, with
the Python stack of a crash (``faulthandler``), which tells where it was:
the first :data:`phasescrew._io.MAX_CAPTURED_BYTES` (64 kB) per
implementation and robot, lines cut at 500 characters, the rest counted.
"""

from __future__ import annotations

import faulthandler
import os
import tempfile
import time

from .._io import capped_lines, read_capped
from .._proc.child import Child, ChildExited
from ..engine.backend import prepare_to_fork
from ..model.record import Chain
from .protocol import bind
from ..report.result import QuantityResult, Status
from .values import quantity_value

__all__ = ["isolated_values", "PREPARE"]

#: Where a child that dies before its first quantity was: binding the implementation to the chain.
PREPARE = "prepare(chain)"


def _produce(send, implementation, chain: Chain, names, inputs: dict, log_fd: int) -> None:
    """The child: bind, then for each quantity send ``("start", k)`` and ``("value", k, value)``."""
    os.dup2(log_fd, 1)
    os.dup2(log_fd, 2)
    faulthandler.enable(file=log_fd, all_threads=False)     # a crash's Python stack goes to the captured output
    bound = bind(implementation, chain)    # an ImplementationError (its KeyboardInterrupt included) is sent to
    send(("bound",))                        # the parent and raised there, as in process
    for k in names:
        send(("start", k))
        send(("value", k, quantity_value(bound, k, chain, inputs, extended=True)))
    send(("end",))


def _error(reason: str) -> QuantityResult:
    return QuantityResult(Status.ERROR, reason=reason)


def isolated_values(implementation, chain: Chain, names, inputs: dict, *, timeout: float | None = None,
                    printed: list | None = None, limit: float | None = None) -> dict:
    """Each quantity of ``names`` on the states ``inputs`` (an array or a result), computed in child processes.

    Returns ``{name: array or QuantityResult}`` for every name; see the
    module docstring for what a crash, a hang and ``timeout`` give. ``limit``: the time limit the messages
    name, when ``timeout`` is what is left of it (a run in several chunks; default ``timeout``).
    """
    remaining = list(names)
    out: dict = {}
    deadline = None if timeout is None else time.monotonic() + float(timeout)
    limit = timeout if limit is None else limit
    with tempfile.TemporaryFile() as log:
        while remaining:
            where: str | None = PREPARE
            prepare_to_fork()              # what the child would load again (the compiled kernels), loaded here
            child = Child(_produce, (implementation, chain, list(remaining), inputs, log.fileno()), group=True)
            try:
                while True:
                    left = None if deadline is None else max(0.0, deadline - time.monotonic())
                    message = child.recv(left)
                    kind = message[0]
                    if kind == "start":
                        where = message[1]
                    elif kind == "value":
                        out[message[1]] = message[2]
                        remaining.remove(message[1])
                        where = None
                    elif kind == "raise":
                        raise message[1]
                    elif kind == "end":
                        break
            except ChildExited as exc:
                if where == PREPARE:
                    for k in remaining:
                        out[k] = _error(f"{exc.description} in {PREPARE}")
                    remaining = []
                elif where is not None:
                    out[where] = _error(f"{exc.description} in {where}")
                    remaining.remove(where)
                else:                              # between two quantities (only an outside kill lands here)
                    for k in remaining:
                        out[k] = _error(f"not run: the implementation's process was {exc.description}")
                    remaining = []
            except TimeoutError:
                place = where if where is not None else "between two quantities"
                for k in remaining:
                    out[k] = (_error(f"timed out after {limit:g} s in {place}") if k == where or where == PREPARE
                              else _error(f"not run: the time limit of {limit:g} s ran out in {place}"))
                remaining = []
            finally:
                child.close()
        if printed is not None:
            printed.extend(capped_lines(*read_capped(log)))
    return {k: out[k] for k in names}
