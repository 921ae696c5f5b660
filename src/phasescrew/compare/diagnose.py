"""``diagnose``: one comparison run (:func:`~phasescrew.compare.comparison.run_comparison`), then its diagnosis.

The run is the one :func:`~phasescrew.validate` makes (the same states,
reference, skips and scaling) and judged as it judges (the precision
verdicts of :mod:`.verdicts`: a quantity that passes at its precision there
is not diagnosed here either); :func:`.api.diagnose_values` then works on
its values. Kept apart from :mod:`.api` because the comparison module sits
below the diagnosis entry it feeds: :mod:`.api` never runs anything.
"""

from __future__ import annotations


import os
from typing import Any

from ..diagnosis.api import DEFAULT_SAMPLES, TIME_BUDGET, Diagnosis, diagnose_values, unsupported, with_derivatives
from ..diagnosis.derivative_diagnosis import derivative_findings
from ..errors import InvalidInputError
from ..model.options import LoadOptions
from ..model.record import Chain
from .comparison import run_comparison
from .protocol import implementation_label
from .settings import RunSettings, run_settings
from .validate import loaded_chain
from .verdicts import diagnosis_dtype, precision_verdicts, verdict_dtype

__all__ = ["diagnose"]


def diagnose(robot: Chain | str | os.PathLike, implementation: Any = None, *, settings: RunSettings | None = None,
             options: LoadOptions | None = None, values: dict | None = None, time_budget: float = TIME_BUDGET,
             **keywords: Any) -> Diagnosis:
    """Why ``implementation`` disagrees with Pinocchio on ``robot``: a ranked list of causes per failing quantity.

    ``robot``, ``implementation``, ``settings``, ``options`` and their keywords (``quantities``, ``seed``,
    ``tolerance``, ``frames``, ``strict``, ``floating_base``, ``mimic``, ...): as for :func:`~phasescrew.validate`
    (``implementation=None`` is phasescrew's engine), with :data:`~phasescrew.diagnosis.DEFAULT_SAMPLES` states
    by default. The implementation is run once, on ``samples`` states drawn from ``seed``
    (:func:`~phasescrew.reference.draw_states`; ``p = M_ref v``) -- or not at all when ``values`` gives its
    arrays on those states (quantity -> ``(samples, ...)``). ``time_budget``: seconds the search may take
    before it stops and says so (``Diagnosis.search["stopped"]``). See :mod:`phasescrew.diagnosis.api` for the
    entries.
    """
    settings, options = run_settings(settings, options, keywords, defaults={"samples": DEFAULT_SAMPLES})
    chain = loaded_chain(robot, options, settings, "diagnose")
    if unsupported(chain):
        raise InvalidInputError(f"robot {chain.name!r}: {unsupported(chain)}")
    if implementation is None and values is None:
        from .. import engine as implementation
    label = None
    if values is not None:
        label = implementation_label(implementation) if implementation is not None else "given values"
    run = run_comparison(chain, implementation, settings=settings, values=values, label=label)
    judged = precision_verdicts(run, dict(run.results), verdict_dtype(run))
    results = {k: r for k, r in judged.items() if k in run.values}
    found = diagnose_values(chain, run.values, run.reference, run.inputs, results, settings.tolerance,
                            implementation=run.implementation, samples=settings.samples, time_budget=time_budget,
                            messages=list(run.messages), known=run.declared.known_behaviours,
                            dtype=diagnosis_dtype(run))
    return with_derivatives(found, derivative_findings(chain, run.derivatives, judged, found.causes))
