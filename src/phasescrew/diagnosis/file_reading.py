"""The diagnosis of a peer that reads the robot's file itself: its own reading, evaluated by the reference.

A peer adapter that reads an MJCF file natively (Pinocchio's ``buildModelFromMJCF``, the ``pinocchio-mjcf``
row) declares a ``READING(chain)`` hook (:class:`~phasescrew.contract.Declared`'s ``reading``): the robot with the
bodies as the peer reads them, and how that reading differs from phasescrew's (a
:class:`~phasescrew.contract.FileReading`). The adapter imports no reference; the diagnosis does: a failing
quantity is evaluated by Pinocchio's algorithms on the peer's reading (:func:`reading_findings`) and the entry
*explains* when that brings it within the tolerance. The hypotheses of the catalogue are variants of a URDF and
do not apply to such a robot (:func:`.api.unsupported`).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..contract.implementation import FileReading
from ..model.record import Chain
from ..reference import PinocchioReference
from ..report.finding import Finding

__all__ = ["reading_findings", "READING_HYPOTHESIS"]

#: The id of the entry that is the peer's own reading of the file.
READING_HYPOTHESIS = "mjcf_reading"


def reading_findings(reading: Callable[[Chain], FileReading], chain: Chain, values: dict, inputs: dict,
                     results: dict, tolerance: float) -> dict[str, list[Finding]]:
    """The diagnosis entries of the failing quantities of a peer that reads the file itself.

    ``reading``: the peer's declared hook; ``values``: quantity -> the peer's values at ``inputs`` (the
    comparison's); ``results``: quantity -> its result (its ``scale`` is the error measure's denominator).
    Returns quantity -> its :class:`~phasescrew.report.finding.Finding` (``hypothesis`` ``mjcf_reading``).
    """
    failing = [k for k, r in results.items() if getattr(r.status, "value", r.status) == "failed" and k in values]
    if not failing:
        return {}
    read = reading(chain)
    ref = PinocchioReference(read.chain)
    args = {k: inputs[k] for k in ("q", "v", "a", "tau") if k in inputs}
    got = ref.evaluate(args["q"], args.get("v"), args.get("a"), args.get("tau"), p=inputs.get("p"),
                       quantities=failing, frames=inputs.get("frames"))
    out = {}
    for k in failing:
        mine, theirs = np.asarray(values[k], float), np.asarray(got[k], float)
        scale = float(results[k].scale) if results[k].scale else max(float(np.max(np.abs(theirs))), 1e-300)
        r = float(np.max(np.abs(mine - theirs))) / scale
        explains = r <= tolerance
        text = ("explains: " if explains else "closest, does not explain: ") + \
            f"Pinocchio's algorithms on its own reading of the bodies leave {r:.1e}; " + "; ".join(read.differences)
        out[k] = [Finding(READING_HYPOTHESIS, list(read.causes) if read.causes else None, r, bool(explains), text,
                          closest=not explains)]
    return out
