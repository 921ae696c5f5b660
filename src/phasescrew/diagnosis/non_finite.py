"""The ``non_finite`` finding: the implementation returned NaN or inf at some states, and agrees at the others.

A quantity whose values are not finite at ``k`` of ``S`` states fails whatever its other states say (the error
measure is ``inf`` there). No hypothesis of the catalogue (:mod:`.catalogue`) turns a finite reference into
NaN, so before this finding such a quantity was ``unexplained`` even when every finite state agreed with
Pinocchio to rounding. The finding says what the outputs show, at the level the tool knows it, and no more:

* it **explains** the failure when the implementation's values at the ``S - k`` states where they are finite
  agree with Pinocchio's within the tolerance (the residual is that error: per state
  ``e_s = max_k |ours_s,k - ref_s,k| / D`` with the quantity's own scale ``D``, the measure of
  :data:`phasescrew.reference.metrics.ERROR_MEASURE`; ``0`` when no state is finite, so nothing else is left
  to compare);
* it is not proposed when the finite states disagree too (something else is wrong as well: the catalogue's
  search and the localization say what), nor when Pinocchio's own values are not finite.

Why the implementation returns NaN (a division by a zero mass or inertia, a singular solve inside it) is not
something its outputs tell: the evidence names the states and the counts of NaN and inf entries, not a cause
inside the peer.
"""

from __future__ import annotations

import numpy as np

from .._text import sci
from ..report.finding import Finding

__all__ = ["NON_FINITE", "non_finite_finding"]

#: The id of the finding (not a catalogue entry: it proposes no candidate, it reads the outputs as they are).
NON_FINITE = "non_finite"

#: How many of the non-finite states the evidence names (then "and n more").
STATES_NAMED = 5


def non_finite_finding(ours, ref, scale: float, tolerance: float) -> Finding | None:
    """The ``non_finite`` finding of one failing quantity, or ``None`` (module docstring).

    ``ours``, ``ref``: ``(S, ...)``, the implementation's and Pinocchio's values on the same ``S`` states;
    ``scale``: the quantity's error-measure denominator ``D`` (its result's ``scale``); ``tolerance``: the
    run's. ``None`` when every value is finite, when a reference value is not, or when the finite states
    disagree by more than ``tolerance``.
    """
    ours = np.asarray(ours, dtype=float)
    ref = np.asarray(ref, dtype=float)
    S = ours.shape[0]
    if ours.shape != ref.shape or S == 0 or not np.all(np.isfinite(ref)):
        return None
    flat = ours.reshape(S, -1)
    bad = ~np.isfinite(flat).all(axis=1)
    k = int(np.count_nonzero(bad))
    if k == 0:
        return None
    good = ~bad
    if good.any():
        dev = float(np.max(np.abs(flat[good] - ref.reshape(S, -1)[good])))
        residual = dev / scale if scale > 0 else (0.0 if dev == 0 else float("inf"))
    else:
        residual = 0.0
    if not residual <= tolerance:
        return None
    states = [int(i) for i in np.flatnonzero(bad)]
    named = ", ".join(map(str, states[:STATES_NAMED])) + (f" and {k - STATES_NAMED} more" if k > STATES_NAMED else "")
    n_nan, n_inf = int(np.count_nonzero(np.isnan(flat))), int(np.count_nonzero(np.isinf(flat)))
    text = (f"the implementation returned values that are not finite at {k} of {S} states (state{'s' if k > 1 else ''} "
            f"{named}; {n_nan} NaN and {n_inf} inf entries)")
    text += (f"; at the other {S - k} states it agrees with Pinocchio to {sci(residual, 0, zero='0')}" if good.any()
             else "; no state is finite, so nothing else is left to compare")
    return Finding(NON_FINITE, None, residual, True, text, closest=False)
