"""jaxsim (PyPI ``jaxsim``, on JAX): not available on a machine without Gazebo's ``gz sdf`` tool.

jaxsim builds its model from a URDF through ``rod``, which converts the URDF
to SDF by running Gazebo's command-line tool (``gz sdf -p``, or ``ign sdf``
of older Gazebo releases): measured with jaxsim 0.9.0 and rod 0.5.0,
``JaxSimModel.build_from_model_description(urdf)`` raises
``FileNotFoundError: Failed to find either the 'gz' or 'ign' executables in
PATH`` without it. That tool is not on PyPI (it comes with Gazebo: the OSRF
packages, or conda-forge's ``gz-tools`` and ``libsdformat``), so
:func:`peer_version` raises ImportError with that reason and the conformance
matrix lists jaxsim ``available: false``. Its quantities are not adapted:
they could not be measured here (docs/peers-learning.md says what is left).
"""

from __future__ import annotations

from ._common import PeerUnsupported
from ._common import peer_version as _installed

PEER = "jaxsim"
PACKAGE = "jaxsim"
batched = True

__all__ = ["PEER", "PACKAGE", "batched", "peer_version", "prepare"]

REASON = ("jaxsim reads a URDF through rod, which needs Gazebo's `gz sdf` (or `ign sdf`) executable on PATH; it is "
          "not on PyPI (install Gazebo: gz-tools and libsdformat from the OSRF packages or conda-forge)")


def peer_version() -> str:
    """jaxsim's installed version, or ImportError: not installed, or Gazebo's ``gz``/``ign`` missing."""
    import shutil
    version = _installed(PACKAGE, "jaxsim", find_only=True)
    if shutil.which("gz") is None and shutil.which("ign") is None:
        raise ImportError(REASON)
    return version


def prepare(chain):
    """Not adapted (see the module docstring): raises :class:`PeerUnsupported` saying so."""
    raise PeerUnsupported("the jaxsim adapter converts no quantity yet: it was written on a machine without "
                          "Gazebo, where jaxsim cannot read a URDF")
