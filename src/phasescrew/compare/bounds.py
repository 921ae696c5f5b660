"""The per-state bound of a solve quantity at the states of a comparison, with what Pinocchio gives it.

:func:`solve_bound` evaluates :func:`phasescrew.reference.solve_bounds.bound_coefficients` at some states of a
batch, computing the auxiliary arrays it needs from Pinocchio (:data:`~phasescrew.reference.solve_bounds.AUXILIARY`).
"""

from __future__ import annotations

import numpy as np

from ..model.record import Chain
from ..contract.quantities import BY_NAME, STATE_ARRAYS
from ..reference.solve_bounds import AUXILIARY, K_STEP, bound_coefficients, rounding_model

__all__ = ["solve_bound"]


def _auxiliary(chain: Chain, reference, name: str, inputs: dict, ref: dict, v_p) -> dict:
    """The arrays :data:`~phasescrew.reference.solve_bounds.AUXILIARY` names for ``name``'s bound, from Pinocchio
    (``K = dtau/dq(q, 0, v_p) - dg/dq``; ``dM_dq``; ``dK/dq`` by central differences along the tangent)."""
    from ..engine import integrate
    need, out = AUXILIARY[name], {}
    q = inputs["q"]

    def momentum_jacobian(qq, vv):
        e = reference.evaluate(qq, np.zeros_like(vv), vv, quantities=("dtau_dq", "dg_dq"))
        return e["dtau_dq"] - e["dg_dq"]
    if "K" in need:
        out["K"] = momentum_jacobian(q, v_p)
    if "dM_dq" in need:
        out["dM_dq"] = ref["dM_dq"] if "dM_dq" in ref else reference.evaluate(q, quantities=("dM_dq",))["dM_dq"]
    if "forward_dynamics" in need:
        out["forward_dynamics"] = (ref["forward_dynamics"] if "forward_dynamics" in ref else reference.evaluate(
            q, inputs["v"], tau=inputs["tau"], quantities=("forward_dynamics",))["forward_dynamics"])
    if "dK_dq" in need:
        cols = []
        for col in range(chain.nv):
            step = np.zeros((q.shape[0], chain.nv))
            step[:, col] = K_STEP
            cols.append((momentum_jacobian(integrate(chain, q, step), v_p)
                         - momentum_jacobian(integrate(chain, q, -step), v_p)) / (2 * K_STEP))
        out["dK_dq"] = np.stack(cols, axis=-1)
    return out


def solve_bound(chain: Chain, reference, name: str, inputs: dict, ref: dict, idx: np.ndarray) -> np.ndarray:
    """:func:`~phasescrew.reference.solve_bounds.bound_coefficients` of ``name`` at the states ``idx`` of a batch
    (``inputs``, Pinocchio's values ``ref`` there)."""
    sub = {a: np.asarray(inputs[a])[idx] for a in STATE_ARRAYS}
    v_p = np.asarray(ref["v_p"])[idx] if "v_p" in ref else sub["v"]
    M = np.asarray(ref["mass_matrix"])[idx]
    sub["v"] = v_p if BY_NAME[name].arguments[1:2] == ("p",) else sub["v"]
    aux = _auxiliary(chain, reference, name, sub, {k: np.asarray(x)[idx] for k, x in ref.items()
                                                    if k in ("dM_dq", "forward_dynamics")}, v_p)
    return bound_coefficients(name, M, np.asarray(ref[name])[idx], sub, aux, rounding=rounding_model(chain, M, sub))
