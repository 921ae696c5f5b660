"""The registry's derivative quantities, each a function of its own name: one spelling for the engine and the registry.

The derivatives are computed together (:mod:`.numpy.derivatives`, :mod:`.compiled`):
``inverse_dynamics_derivatives`` returns ``(dtau_dq, dtau_dv)``, ``forward_dynamics_derivatives``
``(dFD_dq, dFD_dv, M_inv)``, ``momentum_rate_derivatives`` ``(dpdot_dq, dpdot_dp)`` and
``centroidal_derivatives`` ``(dh_dq, dhdot_dq, dhdot_dv, dhdot_da)``; those bundles stay the engine's API (they
are what a caller who wants several pays for once). Each quantity of
:data:`phasescrew.contract.quantities.DERIVATIVES` is also the function of its registry name, taking the
registry's arguments (``dtau_dq(chain, q, v, a)``, ``M_inv(chain, q)``, ...), so that the engine is an
implementation of the protocol under the same names as any other (:mod:`phasescrew.compare.protocol`).
:func:`derivative_quantities` builds them from the dispatched bundles; every one takes ``backend=``.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable

import numpy as np

from ..contract.quantities import ARGUMENTS

__all__ = ["DERIVATIVE_BUNDLES", "derivative_quantities"]

#: Each derivative quantity's bundle, the element of the bundle's result it is (``-1``: the whole result) and how
#: many zero velocity arrays follow its own arguments: ``M_inv`` is ``forward_dynamics_derivatives(chain, q, 0, 0)[2]``.
DERIVATIVE_BUNDLES: dict[str, tuple[str, int, int]] = {
    "dtau_dq": ("inverse_dynamics_derivatives", 0, 0), "dtau_dv": ("inverse_dynamics_derivatives", 1, 0),
    "dg_dq": ("gravity_torque_derivative", -1, 0), "dM_dq": ("mass_matrix_derivative", -1, 0),
    "dFD_dq": ("forward_dynamics_derivatives", 0, 0), "dFD_dv": ("forward_dynamics_derivatives", 1, 0),
    "M_inv": ("forward_dynamics_derivatives", 2, 2),
    "dpdot_dq": ("momentum_rate_derivatives", 0, 0), "dpdot_dp": ("momentum_rate_derivatives", 1, 0),
    "dh_dq": ("centroidal_derivatives", 0, 0), "dhdot_dq": ("centroidal_derivatives", 1, 0),
    "dhdot_dv": ("centroidal_derivatives", 2, 0), "dhdot_da": ("centroidal_derivatives", 3, 0),
}

_MEANING = {
    "dtau_dq": "``d tau / dq`` of eq. 41 in the tangent space, ``(..., nv, nv)``",
    "dtau_dv": "``d tau / dv`` of eq. 41, ``(..., nv, nv)``",
    "dg_dq": "``d g / dq`` of eqs. 40-41 in the tangent space, ``(..., nv, nv)``",
    "dM_dq": "``dM_ij / dq_k`` of eqs. 34-35 (``dM_dq[..., i, j, k]``), ``(..., nv, nv, nv)``",
    "dFD_dq": "``d FD / dq = -M^-1 dtau/dq`` at ``a = FD`` (eqs. 46-48), ``(..., nv, nv)``",
    "dFD_dv": "``d FD / dv = -M^-1 dtau/dv`` at ``a = FD`` (eqs. 46-48), ``(..., nv, nv)``",
    "M_inv": "``M^-1 = d FD / d tau`` (eq. 43), ``(..., nv, nv)``",
    "dpdot_dq": "``d(dp/dt)/dq`` at fixed ``p`` (eq. 48), ``(..., nv, nv)``",
    "dpdot_dp": "``d(dp/dt)/dp`` at fixed ``q`` (eq. 48), ``(..., nv, nv)``",
    "dh_dq": "``d h_G / dq`` (eq. 33) in the tangent space, ``(..., 6, nv)``",
    "dhdot_dq": "``d(dh_G/dt)/dq`` (eqs. 39-41) in the tangent space, ``(..., 6, nv)``",
    "dhdot_dv": "``d(dh_G/dt)/dv`` (eqs. 39-41), ``(..., 6, nv)``",
    "dhdot_da": "``d(dh_G/dt)/da = A_G`` (eq. 33), ``(..., 6, nv)``",
}


def _quantity(name: str, bundle: Callable, index: int, zeros: int, arguments: tuple[str, ...]) -> Callable:
    def function(chain, *args, backend=None):
        if len(args) != len(arguments):
            raise TypeError(f"{name}() takes the chain and {', '.join(arguments)} ({len(args)} state arrays given)")
        if zeros:
            args = args + (np.zeros(np.shape(args[0])[:-1] + (chain.nv,)),) * zeros
        out = bundle(chain, *args, backend=backend)
        return out if index < 0 else out[index]

    function.__name__ = function.__qualname__ = name
    function.__module__ = "phasescrew.engine"
    P = inspect.Parameter                  # the signature it is called with: the registry's arguments, then backend
    function.__signature__ = inspect.Signature(   # type: ignore[attr-defined]
        [P("chain", P.POSITIONAL_ONLY)] + [P(a, P.POSITIONAL_ONLY) for a in arguments]
        + [P("backend", P.KEYWORD_ONLY, default=None)])
    function.__doc__ = (f"{_MEANING[name]}: ``{bundle.__name__}(chain, {', '.join(arguments)}"
                        + ", 0" * zeros + ")" + ("" if index < 0 else f"[{index}]") + "``.\n\n"
                        f"    ``{name}(chain, {', '.join(arguments)}, backend=None)``; ``backend`` as for every "
                        "engine function.\n")
    return function


def derivative_quantities(bundles: dict[str, Callable]) -> dict[str, Callable]:
    """Quantity name -> its function, from the engine's dispatched bundles (``name -> function``)."""
    return {name: _quantity(name, bundles[fn], index, zeros, ARGUMENTS[name])
            for name, (fn, index, zeros) in DERIVATIVE_BUNDLES.items()}
