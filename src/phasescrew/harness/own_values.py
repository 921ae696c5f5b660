"""The derivatives of an implementation's own values: what its derivatives are judged against besides Pinocchio.

When an implementation gives a derivative quantity and the value it differentiates (``dtau_dq`` and
``inverse_dynamics``; ``M_inv`` and ``mass_matrix``), and the derivative fails, the comparison run
(:func:`~.comparison.run_comparison`) differences its own values on the derivative's states: central
differences along the tangent (``integrate(chain, q, +-h e_c)``; ``v``, ``p``, ``tau`` by ``+-h e_c``) at the
steps ``H0 / 2**l`` (``l < LEVELS``), extrapolated by Richardson
(:func:`phasescrew.reference.derivatives.richardson`); ``M_inv`` is the inverse of its own mass matrix.
Every perturbed state is computed in one call of the implementation (one child process when isolated).
The diagnosis (:mod:`.diagnose.derivatives`) then tells "your derivatives are not those of your values"
from "your values' model differs from Pinocchio's, and your derivatives follow it".
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..engine import integrate
from ..model.chain import Chain
from ..reference.derivatives import richardson
from ..reference.quantities import BY_NAME, STATE_ARRAYS
from .result import QuantityResult, Status
from .values import quantity_value

__all__ = ["own_differences", "differenced", "perturbed", "differentiated", "H0", "LEVELS"]

#: The first step (rad or m) and the number of Richardson levels of the differences.
H0 = 1e-2
LEVELS = 4


def differentiated(name: str) -> tuple[str, str]:
    """``(value quantity, state array)`` a derivative differentiates (``M_inv``: ``forward_dynamics`` in ``tau``)."""
    spec = BY_NAME[name]
    if spec.derivative_of is None:
        return "forward_dynamics", "tau"
    return spec.derivative_of, str(spec.wrt)


def perturbed(chain: Chain, inputs: dict, wrt: str, h: float) -> dict:
    """The states moved by ``+h`` then ``-h`` along each tangent coordinate of ``wrt``: ``(2, nv, B)`` states flat.

    ``q`` moves along ``integrate(chain, q, +-h e_c)``; ``v``, ``p``, ``tau`` by ``+-h e_c``.
    """
    B, n = inputs["q"].shape[0], chain.nv
    out = {k: np.tile(np.asarray(inputs[k], dtype=float), (2 * n, 1)) for k in STATE_ARRAYS}
    steps = np.concatenate([np.repeat(s * h * np.eye(n), B, axis=0) for s in (1.0, -1.0)])     # (2 n B, nv)
    if wrt == "q":
        out["q"] = integrate(chain, out["q"], steps)
    else:
        out[wrt] = out[wrt] + steps
    return out


def differenced(chain: Chain, f: Callable[[dict], np.ndarray], wrt: str, inputs: dict, h0: float = H0,
                levels: int = LEVELS) -> tuple[np.ndarray, np.ndarray]:
    """Richardson-extrapolated central differences of ``f(states) -> (N, ...)`` along ``wrt``: ``(B, ..., nv)``
    and the error estimate. ``f`` is called once, on every level's perturbed states."""
    B, n = inputs["q"].shape[0], chain.nv
    steps = [h0 / 2.0 ** level for level in range(levels)]
    blocks = [perturbed(chain, inputs, wrt, h) for h in steps]
    y = np.asarray(f({k: np.concatenate([b[k] for b in blocks]) for k in STATE_ARRAYS}), dtype=float)
    y = y.reshape((levels, 2, n, B) + y.shape[1:])
    central = {level: np.moveaxis((y[level, 0] - y[level, 1]) / (2.0 * h), 0, -1) for level, h in enumerate(steps)}
    return richardson(lambda h: central[steps.index(h)], h0, levels)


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
