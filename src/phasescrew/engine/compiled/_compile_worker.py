"""A compile worker process: ``python -m phasescrew.engine.compiled._compile_worker PARENT_PID KERNEL ...``.

Started by :func:`._compile.compile_kernels` with ``PHASESCREW_CACHE_DIR`` set to a private root: compiles and
self-tests each kernel there (:func:`._runtime.kernel`, its line left unsaid: the parent said it) and says
``done <kernel> <seconds>`` on stdout as each is ready. It ends with its parent
(:func:`phasescrew._proc.child.child_setup`).
"""

from __future__ import annotations

import sys
import time

__all__ = ["worker"]


def worker(parent: int, names) -> None:
    """A compile worker: compile and self-test ``names`` into this process's cache root (set by the parent),
    saying ``done <name> <seconds>`` on stdout as each is ready."""
    from ..._proc.child import child_setup
    child_setup(parent)
    from . import _runtime, api
    from ._announce import quiet
    with quiet():
        for name in names:
            t0 = time.perf_counter()
            _runtime.kernel(name, api.self_test_of(name))
            print(f"done {name} {time.perf_counter() - t0:.2f}", flush=True)


if __name__ == "__main__":
    worker(int(sys.argv[1]), sys.argv[2:])
