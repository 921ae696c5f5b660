"""Capture what C++ code (urdfdom, Pinocchio) prints on the process's stdout and stderr.

urdfdom reports why it refuses a URDF on the C-level stderr; the reference
layer captures it so that the reason reaches the user once, in a one-line
error, never as raw log lines.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

from .._io import read_capped

__all__ = ["captured_output", "log_lines"]


@contextlib.contextmanager
def captured_output():
    """Redirect the C-level stdout and stderr to a temporary file; yield a list receiving the text (its first
    :data:`phasescrew._io.MAX_CAPTURED_BYTES`, then a line counting the bytes not kept)."""
    out: list[str] = []
    saved = []
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except Exception:  # noqa: BLE001 - streams may be replaced or closed
        pass
    tmp = tempfile.TemporaryFile()
    try:
        for fd in (1, 2):
            try:
                saved.append((fd, os.dup(fd)))
                os.dup2(tmp.fileno(), fd)
            except OSError:
                pass
        yield out
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
        text, dropped = read_capped(tmp)
        out.append(text + (f"\n... ({dropped} more bytes of output not kept)" if dropped else ""))
        tmp.close()


def log_lines(log: str) -> list[str]:
    """urdfdom's ``Error:``/``Warning:`` lines, without the ``at line N in file.cpp`` trailers."""
    lines = []
    for raw in log.splitlines():
        line = raw.strip()
        if not line or line.startswith("at line "):
            continue
        for prefix in ("Error:", "Warning:", "Info:", "Debug:"):
            if line.startswith(prefix):
                line = line[len(prefix):].strip()
        lines.append(line)
    return lines
