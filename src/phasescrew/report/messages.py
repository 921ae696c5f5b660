"""What an implementation logs while it computes: :func:`capture_messages`.

Used by the comparison run (:mod:`.comparison`) around the implementation's in-process calls; the lines it
collects are evidence for the diagnosis (:mod:`phasescrew.diagnosis.evidence`), never shown in place of the records
(they still reach the other handlers).
"""

from __future__ import annotations

import contextlib
import logging

__all__ = ["capture_messages"]


class _Collect(logging.Handler):
    def __init__(self, out: list) -> None:
        super().__init__(logging.WARNING)
        self.out = out

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = record.getMessage()
        except Exception:  # noqa: BLE001 - a message that cannot be formatted is no evidence
            text = ""
        self.out.extend(line for line in text.splitlines() if line.strip())


@contextlib.contextmanager
def capture_messages():
    """Collect the warnings logged (``logging``, WARNING and above) while the block runs; yields the list of lines.

    The records still reach the other handlers (nothing is hidden from the user).
    """
    out: list[str] = []
    handler = _Collect(out)
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        yield out
    finally:
        root.removeHandler(handler)
