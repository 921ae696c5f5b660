"""Central differences along the tangent, extrapolated by Richardson: what an implementation's own values are
differenced with (:mod:`phasescrew.compare.own_values`) and what the diagnosis predicts with
(:mod:`phasescrew.diagnosis.derivative_models`).

``q`` moves along ``integrate(chain, q, +-h e_c)``; ``v``, ``p``, ``tau`` by ``+-h e_c``; the steps are
``H0 / 2**l`` (``l < LEVELS``), extrapolated by :func:`~.pinocchio_derivatives.richardson`. Pure array functions:
the caller computes the values.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..engine import integrate
from ..model.record import Chain
from .pinocchio_derivatives import richardson
from ..contract.quantities import BY_NAME, STATE_ARRAYS

__all__ = ["differenced", "perturbed", "differentiated", "H0", "LEVELS"]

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
