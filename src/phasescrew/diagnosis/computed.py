"""What a comparison hands the diagnosis, as typed records: the states, the derivative run, its own differences.

:func:`phasescrew.compare.run_comparison` computes; the diagnosis (:mod:`.api`, :mod:`.derivative_diagnosis`)
works on what it computed and never runs anything. The records sit here, in the room that reads them, below
the comparison that fills them:

* :data:`StateArrays`: the states of a batch by argument name (``q`` ``(B, nq)``; ``v, a, tau, p`` ``(B, nv)``,
  ``p = M_ref v``; the registry's ``STATE_ARRAYS``) and ``frames``, the frame set of the frame-level quantities
  (a ``dict``, as every function of the engine's and the reference's side takes its states);
* :class:`DerivativeRun`: the derivative quantities on the first ``derivative_samples`` states: their
  ``inputs``, Pinocchio's ``reference``, the implementation's ``values`` (arrays, or the result saying why
  there is none) and ``own``, the differences of the implementation's own values where a derivative failed;
* :class:`OwnValues`: one of those differences.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["StateArrays", "DerivativeRun", "OwnValues"]

#: The states of a batch: argument name (``q``, ``v``, ``a``, ``tau``, ``p``) -> ``(B, n)`` array, and ``frames``
#: -> the frame set (a tuple of names).
StateArrays = dict[str, Any]


@dataclass(frozen=True)
class OwnValues:
    """The differences of the implementation's own ``value`` along the derivative's argument
    (:mod:`phasescrew.compare.own_values`): ``array`` like the derivative, ``estimate`` their error
    estimate relative to the derivative's scale."""

    value: str
    array: np.ndarray
    estimate: float = 0.0


@dataclass(frozen=True)
class DerivativeRun:
    """The derivative quantities of one comparison (module docstring)."""

    inputs: StateArrays
    reference: dict[str, np.ndarray]
    values: dict[str, Any]
    own: dict[str, OwnValues] = field(default_factory=dict)
