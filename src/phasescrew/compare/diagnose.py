"""``diagnose``: one comparison run (:func:`~phasescrew.compare.comparison.run_comparison`), then its diagnosis.

The run is the one :func:`~phasescrew.validate` makes (the same states,
reference, skips and scaling); :func:`.api.diagnose_values` then works on
its values. Kept apart from :mod:`.api` because the comparison module sits
below the diagnosis entry it feeds: :mod:`.api` never runs anything.
"""

from __future__ import annotations


import os
from collections.abc import Sequence
from typing import Any

from ..errors import InvalidInputError
from ..model.record import Chain
from ..model.registry import resolve_robot
from .comparison import checked_settings, run_comparison
from .protocol import implementation_label
from ..diagnosis.api import DEFAULT_SAMPLES, TIME_BUDGET, Diagnosis, diagnose_values, unsupported, with_derivatives
from ..diagnosis.derivative_diagnosis import derivative_findings
from ..diagnosis.evidence import known_behaviours
from .verdicts import diagnosis_dtype

__all__ = ["diagnose"]


def diagnose(robot: Chain | str | os.PathLike, implementation: Any = None, *, quantities: Sequence[str] | None = None,
             samples: int = DEFAULT_SAMPLES, seed: int = 0, tolerance: float = 1e-9, strict: bool = False,
             values: dict | None = None,
             time_budget: float = TIME_BUDGET, floating_base: bool = False, mimic: bool = False) -> Diagnosis:
    """Why ``implementation`` disagrees with Pinocchio on ``robot``: a ranked list of causes per failing quantity.

    ``robot``, ``implementation``, ``quantities``, ``seed``, ``tolerance``,
    ``strict``, ``floating_base``, ``mimic``: as for :func:`~phasescrew.validate` (``implementation=None``
    is phasescrew's engine). The implementation is run once, on ``samples``
    states drawn from ``seed`` (:func:`~phasescrew.reference.draw_states`;
    ``p = M_ref v``) -- or not at all when ``values`` gives its arrays on
    those states (quantity -> ``(samples, ...)``). ``time_budget``: seconds
    the search may take before it stops and says so
    (``Diagnosis.search["stopped"]``). See the module docstring for the
    entries.
    """
    samples, seed, tolerance = checked_settings(samples, seed, tolerance)
    chain = resolve_robot(robot, strict=strict, floating_base=floating_base, mimic=mimic)
    if chain.dof == 0:
        raise InvalidInputError(f"robot {chain.name!r} has no moving joint: nothing to diagnose")
    if unsupported(chain):
        raise InvalidInputError(f"robot {chain.name!r}: {unsupported(chain)}")
    if implementation is None and values is None:
        from .. import engine as implementation
    label = None
    if values is not None:
        label = implementation_label(implementation) if implementation is not None else "given values"
    run = run_comparison(chain, implementation, quantities=quantities, samples=samples, seed=seed,
                         tolerance=tolerance, values=values, label=label)
    results = {k: r for k, r in run.results.items() if k in run.values}
    found = diagnose_values(chain, run.values, run.reference, run.inputs, results, tolerance,
                            implementation=run.implementation, samples=samples, time_budget=time_budget,
                            messages=list(run.messages), known=known_behaviours(implementation),
                            dtype=diagnosis_dtype(implementation))
    return with_derivatives(found, derivative_findings(chain, run.derivatives, run.results, found.causes))
