"""Which reader a robot file goes to, told from its name or its first element, without importing the readers.

:func:`is_mjcf` (the root element is ``<mujoco>``) and :func:`is_xacro_path` (the name ends in ``.xacro``) are
what :func:`phasescrew.load_robot` and :func:`phasescrew.model.load_file` check before they import the MJCF
reader (:mod:`.mjcf_build`) or xacro's (:mod:`.xacro`): a process that loads only URDF files never imports
either, which keeps ``import phasescrew`` and a first URDF load short (docs/performance.md, "First call").
"""

from __future__ import annotations

__all__ = ["is_mjcf", "is_xacro_path", "XACRO_SUFFIXES"]

#: file names that are xacro (``robot.urdf.xacro``, ``robot.xacro``)
XACRO_SUFFIXES = (".xacro",)


def is_xacro_path(path) -> bool:
    """True for a file name ending in ``.xacro``."""
    return str(path).lower().endswith(XACRO_SUFFIXES)


def is_mjcf(text: str) -> bool:
    """True when XML text's root element is ``<mujoco>`` (what :func:`phasescrew.load_robot` checks on ``.xml``)."""
    head = text.lstrip("\ufeff")
    at = 0
    while True:
        at = head.find("<", at)
        if at < 0:
            return False
        nxt = head[at + 1:at + 2]
        if nxt in ("?", "!"):
            at = head.find(">", at) + 1
            if at <= 0:
                return False
            continue
        return head[at + 1:at + 7] == "mujoco" and (len(head) <= at + 7 or not head[at + 7].isalnum())
