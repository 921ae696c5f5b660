"""The derivatives of an implementation's own values: what its derivatives are judged against besides Pinocchio.

When an implementation gives a derivative quantity and the value it differentiates (``dtau_dq`` and
``inverse_dynamics``; ``M_inv`` and ``mass_matrix``), and the derivative fails, the comparison run
(:func:`~.comparison.run_comparison`) differences its own values on the derivative's states: central
differences along the tangent (``integrate(chain, q, +-h e_c)``; ``v``, ``p``, ``tau`` by ``+-h e_c``) at the
steps ``H0 / 2**l`` (``l < LEVELS``), extrapolated by Richardson
(:mod:`phasescrew.reference.differences`); ``M_inv`` is the inverse of its own mass matrix.
Every perturbed state is computed in one call of the implementation (one child process when isolated).
The diagnosis (:mod:`phasescrew.diagnosis.derivative_diagnosis`) then tells "your derivatives are not those of your values"
from "your values' model differs from Pinocchio's, and your derivatives follow it".
"""

from __future__ import annotations

import numpy as np

from ..diagnosis.computed import DerivativeRun, OwnValues
from ..model.record import Chain
from ..reference.differences import H0, LEVELS, differenced, differentiated, perturbed
from ..report.result import QuantityResult, Status
from .sources import ValueSource

__all__ = ["own_differences", "differenced", "perturbed", "differentiated", "H0", "LEVELS"]

def _values(source: ValueSource, name: str, states: dict) -> np.ndarray | None:
    """The implementation's ``name`` at ``states`` (an array), or ``None`` when it raised or is not there."""
    value = source.values([name], states).get(name)
    return None if value is None or isinstance(value, QuantityResult) else np.asarray(value, dtype=float)


def own_differences(chain: Chain, source: ValueSource, derivatives: DerivativeRun, results: dict,
                    offered) -> dict[str, OwnValues]:
    """``name -> OwnValues`` for each failing derivative whose value the implementation gives (module docstring),
    from its values by ``source`` (the comparison's, :class:`~.sources.ValueSource`); ``estimate``: the
    differences' error estimate over the derivative's scale."""
    out: dict[str, OwnValues] = {}
    inputs = derivatives.inputs
    for name, ours in derivatives.values.items():
        r = results.get(name)
        if r is None or r.status is not Status.FAILED or not isinstance(ours, np.ndarray):
            continue
        value, wrt = differentiated(name)
        if name == "M_inv" and "mass_matrix" in offered:
            M = _values(source, "mass_matrix", inputs)
            if M is not None and np.all(np.isfinite(M)):
                try:
                    out[name] = OwnValues("mass_matrix", np.linalg.inv(M), 0.0)
                except np.linalg.LinAlgError:
                    pass
            continue
        if value not in offered:
            continue

        def f(states, value=value):
            y = _values(source, value, states)
            if y is None:
                raise ValueError(value)
            return y
        try:
            array, estimate = differenced(chain, f, wrt, inputs)
        except ValueError:
            continue
        scale = float(r.scale) if r.scale else 1.0
        out[name] = OwnValues(value, array, float(np.max(estimate)) / scale)
    return out
