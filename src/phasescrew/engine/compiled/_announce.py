"""The line announcing a compile of kernels, on stderr, and the progress line on a terminal.

Whenever phasescrew compiles kernels it first writes one line to stderr, terminal or not (:class:`Compiling`)::

    compiling phasescrew's kernels (first run after install, about 25 s): gravity_kernel, rnea_kernel

before numba is imported, so within a second of the call that needs them; on a terminal a progress line
follows (kernels done, seconds) and ends with what it took. The seconds are :func:`._catalog.compile_estimate`.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import time

from . import _catalog

__all__ = ["Compiling", "missing", "quiet", "MESSAGE"]

#: The start of the line written to stderr whenever kernels compile (the issue of this feature spells it).
MESSAGE = "compiling phasescrew's kernels (first run after install, about {seconds} s)"

_quiet = False
_background_lock = threading.Lock()
_background_pending: set = set()
_background_running: set = set()
_background_thread: threading.Thread | None = None


@contextlib.contextmanager
def quiet():
    """No compile line while the block runs (a compile worker: its parent said it)."""
    global _quiet
    before, _quiet = _quiet, True
    try:
        yield
    finally:
        _quiet = before


def missing(names) -> list[str]:
    """The kernels of ``names`` that the disk cache lacks (they would compile), in order; imports no numba."""
    from ._diskcache import KernelCache, cache_folder
    cache = KernelCache(cache_folder())
    return [k for k in names if not cache.has_kernel(k)]


class Compiling:
    """The line announcing a compile of ``names`` (written at once) and, on a terminal, a progress line.

    ``with Compiling(names, jobs) as c: ...; c.done(name)`` -- :meth:`done` as each kernel is ready.
    ``background``: the line says the numpy backend serves meanwhile; no progress line (the caller goes on).
    """

    def __init__(self, names, jobs: int = 1, *, background: bool = False, stream=None) -> None:
        self.names = list(names)
        self.jobs = max(1, int(jobs))
        self.background = background
        self.stream = sys.stderr if stream is None else stream
        self.finished: list[str] = []
        self.t0 = time.monotonic()
        self._stop = threading.Event()
        self._ticker: threading.Thread | None = None
        self._tty = False

    def line(self) -> str:
        seconds = max(1, int(round(_catalog.compile_estimate(self.names, self.jobs))))
        text = MESSAGE.format(seconds=seconds) + ": " + ", ".join(self.names)
        if self.jobs > 1:
            text += f" ({self.jobs} processes)"
        if self.background:
            text += "; in the background: the numpy backend serves until they are ready"
        return text

    def __enter__(self) -> Compiling:
        if _quiet or not self.names:
            return self
        with contextlib.suppress(Exception):
            self.stream.write(self.line() + "\n")
            self.stream.flush()
            self._tty = bool(self.stream.isatty()) and not self.background
        if self._tty:
            self._ticker = threading.Thread(target=self._tick, name="phasescrew-compile-progress", daemon=True)
            self._ticker.start()
        return self

    def done(self, name: str) -> None:
        self.finished.append(name)

    def _progress(self) -> str:
        return (f"  {len(self.finished)} of {len(self.names)} kernels compiled, "
                f"{time.monotonic() - self.t0:.0f} s")

    def _tick(self) -> None:
        while not self._stop.wait(0.5):
            with contextlib.suppress(Exception):
                self.stream.write("\r" + self._progress())
                self.stream.flush()

    def __exit__(self, *exc) -> None:
        self._stop.set()
        if self._ticker is not None:
            self._ticker.join()
            with contextlib.suppress(Exception):
                what = "compiled" if exc[0] is None else "stopped after"
                self.stream.write(f"\r  {what} {len(self.finished) if exc[0] else len(self.names)} of "
                                  f"{len(self.names)} kernels in {time.monotonic() - self.t0:.0f} s\n")
                self.stream.flush()


