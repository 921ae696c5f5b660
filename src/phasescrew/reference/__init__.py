"""The reference layer: Pinocchio in phasescrew's conventions, random states and the error measure.

This is the only layer that imports Pinocchio (lazily, inside
:class:`PinocchioReference`); it imports :mod:`phasescrew.model` below it.
"""

from ._capture import captured_output
from .metrics import draw_states, natural_floor, relative_errors, summarize
from .pinocchio import ALL_QUANTITIES, PinocchioReference, pinocchio_version

__all__ = ["PinocchioReference", "pinocchio_version", "ALL_QUANTITIES", "draw_states", "natural_floor",
           "relative_errors", "summarize", "captured_output"]
