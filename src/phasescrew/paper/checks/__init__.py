"""The verdict's checks, one module per part of the paper, registered in this order (the order of ``paper.json``).

Each module registers its checks with :func:`._registry.check` when
imported; the import order below is the row order of the report.
"""

from . import screws, kinematics, inertias, lagrange, hamilton, control, examples, identities  # noqa: F401
from . import linearised  # noqa: F401 - the linearised Hamilton's equations (issue 19), fixed bases
from . import floating  # noqa: F401 - the free-base rows come after every fixed-base row
from ._registry import CHECKS, GAINS, NOT_EVALUATED, TOLERANCE, Check, check

__all__ = ["CHECKS", "Check", "check", "GAINS", "NOT_EVALUATED", "TOLERANCE"]
