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

from ..model.record import Chain
from ..reference.differences import H0, LEVELS, differenced, differentiated, perturbed
from ..report.result import QuantityResult, Status
from .values import quantity_value

__all__ = ["own_differences", "differenced", "perturbed", "differentiated", "H0", "LEVELS"]

def _values(bound, implementation, chain, name, states, isolate, deadline, printed):
    """The implementation's ``name`` at ``states`` (an array), or ``None`` when it raised or is not there."""
    if isolate:
        import time
        from .isolate import isolated_values
        left = None if deadline is None else max(1e-3, deadline - time.monotonic())
        got = isolated_values(implementation, chain, [name], states, timeout=left, printed=printed, limit=left)
        value = got.get(name)
    else:
        value = quantity_value(bound, name, chain, states)
    return None if value is None or isinstance(value, QuantityResult) else np.asarray(value, dtype=float)


def own_differences(chain: Chain, implementation, bound, derivatives: dict, results: dict, offered, *,
                    isolate: bool = False, deadline=None, printed: list | None = None) -> dict:
    """``name -> {"value", "array", "estimate"}`` for each failing derivative whose value the implementation
    gives (module docstring); ``estimate``: the differences' error estimate over the derivative's scale."""
    out: dict = {}
    inputs = derivatives.get("inputs")
    if inputs is None:
        return out
    for name, ours in derivatives.get("values", {}).items():
        r = results.get(name)
        if r is None or r.status is not Status.FAILED or not isinstance(ours, np.ndarray):
            continue
        value, wrt = differentiated(name)
        if name == "M_inv" and "mass_matrix" in offered:
            M = _values(bound, implementation, chain, "mass_matrix", inputs, isolate, deadline, printed)
            if M is not None and np.all(np.isfinite(M)):
                try:
                    out[name] = {"value": "mass_matrix", "array": np.linalg.inv(M), "estimate": 0.0}
                except np.linalg.LinAlgError:
                    pass
            continue
        if value not in offered:
            continue

        def f(states, value=value):
            y = _values(bound, implementation, chain, value, states, isolate, deadline, printed)
            if y is None:
                raise ValueError(value)
            return y
        try:
            array, estimate = differenced(chain, f, wrt, inputs)
        except ValueError:
            continue
        scale = float(r.scale) if r.scale else 1.0
        out[name] = {"value": value, "array": array, "estimate": float(np.max(estimate)) / scale}
    return out
