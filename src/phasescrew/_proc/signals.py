"""Termination signals as interrupts, and the interrupts an implementation's own code raises.

**SIGTERM and SIGHUP are interrupts like SIGINT.** :func:`termination_as_interrupt` makes them raise
:class:`Terminated`, a ``KeyboardInterrupt``; the command line exits with ``128 + signal`` (130 for SIGINT, 143 for
SIGTERM, :func:`interrupt_exit_code`) and every report set is whole or absent. :func:`code_interrupts` keeps a
``KeyboardInterrupt`` that an implementation raises itself apart from a real signal.
"""

from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["TERMINATING", "Terminated", "ImplementationInterrupt", "code_interrupts", "signal_name", "describe_exit",
           "interrupt_exit_code", "termination_as_interrupt"]

#: Signals handled like Ctrl-C by :func:`termination_as_interrupt`.
TERMINATING = tuple(s for s in (getattr(signal, "SIGTERM", None), getattr(signal, "SIGHUP", None)) if s is not None)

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
    fired: list[int] = []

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
