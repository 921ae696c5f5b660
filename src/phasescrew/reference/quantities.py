"""The quantity registry's previous home: :mod:`phasescrew.contract.quantities`, re-exported for user code."""

from ..contract.quantities import *  # noqa: F403
from ..contract.quantities import __all__  # noqa: F401
