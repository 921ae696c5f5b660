"""What Pinocchio needs besides the state arrays: the memory of its ``Model`` and ``Data``, and the stack of its
URDF parser.

Both grow faster than the robot, and both end a process without a Python exception when they run out, so
phasescrew estimates them before it calls Pinocchio:

* **Memory.** Pinocchio 3's ``Data`` holds four ``nv x nv x nv`` tensors (the second-order derivatives of
  the inverse dynamics), so one ``Data`` takes about :data:`DATA_BYTES_PER_NV3` ``nv**3`` bytes: 0.97 GB for
  a 300-joint chain, 36 GB for 1,000 joints (measured with Pinocchio 3.x: 32.7, 34.4 and 37.4 bytes per
  ``nv**3`` at ``nv`` = 500, 200 and 100, the rest ``nv**2`` terms). Its ``Model`` keeps, per joint, the joints
  that support it and its subtree: :data:`MODEL_BYTES_PER_PAIR` bytes per (joint, ancestor) pair, 0.8 GB for a
  5,000-joint serial chain. :func:`pinocchio_bytes` is the sum, the reference's share of
  :func:`phasescrew.compare.memory.check_memory`.
* **Stack.** ``buildModelFromXML`` walks the link tree recursively, about 2 kB of C++ stack per level
  (a serial chain of 5,000 links overflows a main thread's 8 MB stack, a segmentation fault). A file of
  more than :data:`THREAD_ABOVE_LINKS` links is parsed in a thread whose stack holds
  :data:`STACK_BYTES_PER_LINK` per link plus :data:`STACK_BASE_BYTES` (:func:`with_parse_stack`), four times
  the measured need: a tree as deep as the loader's cap of joints parses. Smaller files (at most 0.6 MB of
  stack) are parsed in the calling thread.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable
from typing import Any

from ..model.record import Chain

__all__ = ["DATA_BYTES_PER_NV3", "MODEL_BYTES_PER_PAIR", "STACK_BYTES_PER_LINK", "STACK_BASE_BYTES",
           "THREAD_ABOVE_LINKS", "pinocchio_bytes", "data_bytes", "model_bytes", "parse_stack_bytes", "with_parse_stack",
           "memory_available"]

#: Bytes of one ``pinocchio.Data`` per ``nv**3`` (its four second-order derivative tensors, 32, and the
#: allocator's share, rounded up).
DATA_BYTES_PER_NV3 = 36
#: Bytes per ``nv**2`` of one ``pinocchio.Data`` (its matrices; measured about 540).
DATA_BYTES_PER_NV2 = 800
#: Bytes of a ``pinocchio.Model`` per (joint, supporting joint) pair (measured 92 to 120).
MODEL_BYTES_PER_PAIR = 128
#: Bytes of a ``pinocchio.Model`` per joint (names, frames, inertias, placements), rounded up.
MODEL_BYTES_PER_JOINT = 16 * 1024
#: Stack reserved for Pinocchio's URDF parse per link of the file (measured: 1.7 to 2.4 kB per level).
STACK_BYTES_PER_LINK = 8 * 1024
#: Stack reserved for the parse whatever the file (urdfdom's XML parser, Python's frames).
STACK_BASE_BYTES = 16 * 2 ** 20
#: Files of at most this many links are parsed in the calling thread (0.6 MB of stack at the measured need).
THREAD_ABOVE_LINKS = 256

_LINK = re.compile(r"<link[\s/>]")


def memory_available() -> int | None:
    """Bytes this process may still take: what its address-space limit leaves (``RLIMIT_AS`` minus what it
    maps now), else the machine's physical memory; ``None`` when neither is known."""
    import os
    try:
        import resource
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft != resource.RLIM_INFINITY and soft > 0:
            with open("/proc/self/statm") as f:
                mapped = int(f.read().split()[0]) * int(os.sysconf("SC_PAGE_SIZE"))
            return int(soft) - mapped
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (ImportError, OSError, ValueError, AttributeError):      # not Linux: no estimate
        return None


def data_bytes(nv: int) -> int:
    """About how many bytes one ``pinocchio.Data`` of a model with ``nv`` velocity coordinates takes."""
    nv = int(nv)
    return DATA_BYTES_PER_NV3 * nv ** 3 + DATA_BYTES_PER_NV2 * nv ** 2 + 4 * 2 ** 20


def model_bytes(chain: Chain) -> int:
    """About how many bytes Pinocchio's ``Model`` of the chain takes: per joint its ancestors (supports) and
    its subtree, one (joint, ancestor) pair each."""
    depth = [0] * chain.n_joints
    for j, p in enumerate(chain.parents):
        depth[j] = 1 if p < 0 else depth[p] + 1
    return MODEL_BYTES_PER_PAIR * sum(depth) + MODEL_BYTES_PER_JOINT * (chain.n_joints + 2)


def pinocchio_bytes(chain: Chain) -> int:
    """About how many bytes Pinocchio's ``Model`` and one ``Data`` of the chain take (a free base adds 6 ``nv``)."""
    return model_bytes(chain) + data_bytes(chain.nv + (6 if chain.floating_base else 0))


def parse_stack_bytes(text: str) -> int:
    """The stack :func:`with_parse_stack` reserves for Pinocchio's parse of the URDF ``text``."""
    return STACK_BASE_BYTES + STACK_BYTES_PER_LINK * len(_LINK.findall(text))


def with_parse_stack(text: str, fn: Callable[..., Any], *args: Any) -> Any:
    """``fn(*args)`` in a thread whose stack holds :func:`parse_stack_bytes` of ``text``: its result, or its
    exception raised here (a file of at most :data:`THREAD_ABOVE_LINKS` links: ``fn(*args)`` here).

    The thread is a daemon: an interrupt of the waiting thread (Ctrl-C) is not held up by it.
    """
    if len(_LINK.findall(text)) <= THREAD_ABOVE_LINKS:
        return fn(*args)
    result: dict = {}

    def run() -> None:
        try:
            result["value"] = fn(*args)
        except BaseException as exc:  # noqa: BLE001 - raised in the calling thread
            result["error"] = exc

    previous = threading.stack_size()
    threading.stack_size(parse_stack_bytes(text))
    try:
        worker = threading.Thread(target=run, name="phasescrew-pinocchio-parse", daemon=True)
        worker.start()
    finally:
        threading.stack_size(previous)
    worker.join()
    if "error" in result:
        raise result["error"]
    return result["value"]
