"""Every adapter module, checked by mypy against the :class:`~phasescrew.contract.PeerAdapter` Protocol.

Nothing imports this module at run time (the adapters import their engines lazily, and importing
:mod:`phasescrew.peers` imports no peer); under ``TYPE_CHECKING`` it binds each adapter module to the
Protocol, so that a missing ``PEER``, ``PACKAGE``, ``batched``, ``peer_version()`` or ``prepare(chain)`` is a
type error. ``tests/peers/test_peer_adapters.py`` checks the same at run time for the installed peers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..contract.peer import PeerAdapter
    from . import (adam, dart, drake, genesis, idyntree, jaxsim, mjx, mjx64, modern_robotics, mujoco, newton,
                   pinocchio_mjcf, pybullet, rtb, urdf2casadi)

    ADAPTERS: tuple[PeerAdapter, ...] = (adam, dart, drake, genesis, idyntree, jaxsim, mjx, mjx64, modern_robotics,
                                         mujoco, newton, pinocchio_mjcf, pybullet, rtb, urdf2casadi)
