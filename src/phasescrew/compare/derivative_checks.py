"""How :func:`~phasescrew.validate` judges the derivative quantities (issue 19).

The derivative quantities of the registry (:data:`~phasescrew.contract.quantities.DERIVATIVES`)
are compared on the first ``derivative_samples`` states of the draw (:data:`DERIVATIVE_SAMPLES` by
default: ``dM_dq`` is ``dof**3`` numbers per state and Pinocchio's derivatives are per-state Python calls,
so they are checked on fewer states than the values), with the same error measure
(:data:`~phasescrew.reference.metrics.DERIVATIVE_MEASURE`). Each result says how its derivatives were
computed (``method``) and which verdict was used (``verdict_basis``, ``tolerance``):

* ``"tolerance"``: analytical or automatic derivatives (``derivative_method`` ``"analytical"``, the default,
  or ``"autodiff"``) are judged like every value, against ``tolerance``;
* ``"reference precision"``: where the reference itself is Richardson-extrapolated differences
  (``dpdot_dq``), the tolerance is at least the reference's stated precision (the registry's
  ``reference_precision``);
* ``"finite-difference band"``: an implementation that declares ``derivative_method =
  "finite_difference"`` (a str for all its derivatives or a dict quantity -> str) is judged against the
  band its step allows, :func:`fd_band`: ``FD_ALLOWANCE (h + eps / h)`` for forward differences,
  ``FD_ALLOWANCE (h**2 + eps / h)`` for central ones (truncation plus rounding, relative to the
  quantity's scale), with ``h`` its declared ``derivative_step`` (default: the optimal forward step
  ``sqrt(eps)``) and ``derivative_scheme`` ``"forward"`` (default) or ``"central"``.

Columns of ``q``-derivatives are tangent-space columns (``nv``). An implementation whose ``q``-derivatives
have ``nq`` columns (quaternion coordinates) declares ``derivative_coordinates = "q"``; they are then
mapped through the Jacobian of ``integrate`` (:func:`integrate_jacobian`) and the report says so;
undeclared, they are a named error (:func:`coordinates_error`).
"""

from __future__ import annotations

import numpy as np

from ..contract.implementation import METHODS, SCHEMES, Declared
from ..contract.quantities import BY_NAME
from ..errors import ImplementationError
from ..model.record import Chain

__all__ = ["DERIVATIVE_SAMPLES", "METHODS", "FD_ALLOWANCE", "fd_band", "verdict", "integrate_jacobian",
           "to_tangent", "coordinates_error"]

#: States on which validate checks the derivative quantities by default (the first ones of the draw).
DERIVATIVE_SAMPLES = 8
#: The allowance of a finite-difference band: the ratio of the dynamics' second (third) derivative to its
#: scale that the band admits (per rad or m); the band is this times the step's truncation plus rounding.
FD_ALLOWANCE = 10.0
_EPS = float(np.finfo(float).eps)


def fd_band(step: float | None = None, scheme: str = "forward") -> float:
    """The relative error a finite difference of ``step`` allows: truncation plus rounding, times the allowance."""
    if scheme not in SCHEMES:
        raise ImplementationError(f"derivative_scheme {scheme!r}: must be 'forward' or 'central'")
    h = float(np.sqrt(_EPS) if step is None else step)
    if not h > 0:
        raise ImplementationError(f"derivative_step must be a positive number, got {step!r}")
    return FD_ALLOWANCE * ((h if scheme == "forward" else h * h) + _EPS / h)


def verdict(declared: Declared, name: str, tolerance: float) -> tuple[str, float, str]:
    """``(method, tolerance used, verdict_basis)`` for the derivative quantity ``name`` of an implementation that
    declares ``declared`` (its ``derivative_method``, ``derivative_step`` and ``derivative_scheme``)."""
    method = declared.method(name)
    if method == "finite_difference":
        step, scheme = declared.derivative_step, declared.derivative_scheme
        band = fd_band(step, scheme)
        if band > tolerance:
            return method, band, (f"finite-difference band {band:.1e} ({scheme} differences, step "
                                  f"{'sqrt(eps)' if step is None else format(float(step), 'g')}: "
                                  f"{FD_ALLOWANCE:g} x (h{'' if scheme == 'forward' else '^2'} + eps/h))")
    precision = BY_NAME[name].reference_precision
    if precision is not None and precision >= tolerance:
        return method, precision, (f"reference precision {precision:.0e} (Richardson-extrapolated central "
                                   "differences of Pinocchio's values)")
    return method, tolerance, "tolerance"


def integrate_jacobian(chain: Chain, q) -> np.ndarray:
    """``d integrate(chain, q, eps e_c) / d eps`` at 0: ``(B, nq, nv)``, how each coordinate moves along each column.

    1-DoF joints: 1; planar ``(x, y, theta)``: ``R(theta)`` on ``(v_x, v_y)`` and 1 on ``omega``; floating
    ``(x, y, z, qx, qy, qz, qw)``: ``R(quat)`` on the child-frame linear velocity and
    ``1/2 quat (x) (omega; 0)`` on the angular one (``T(q (+) v) = T(q) exp(v)``), ``quat`` normalised.
    """
    q = np.asarray(q, dtype=float).reshape(-1, chain.nq)
    B = q.shape[0]
    J = np.zeros((B, chain.nq, chain.nv))
    for j, t in enumerate(chain.joint_types):
        qi, vi, nq = chain.q_index[j], chain.v_index[j], chain.joint_nq[j]
        if nq == 0:
            continue
        if t == "planar":
            c, s = np.cos(q[:, qi + 2]), np.sin(q[:, qi + 2])
            J[:, qi, vi], J[:, qi, vi + 1] = c, -s
            J[:, qi + 1, vi], J[:, qi + 1, vi + 1] = s, c
            J[:, qi + 2, vi + 2] = 1.0
        elif t == "floating":
            x, y, z, w = (q[:, qi + 3 + i] for i in range(4))
            norm = np.sqrt(x * x + y * y + z * z + w * w)
            x, y, z, w = x / norm, y / norm, z / norm, w / norm          # integrate returns unit quaternions
            R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                          np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                          np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
            J[:, qi:qi + 3, vi + 3:vi + 6] = R
            # d quat / d omega = 1/2 quat (x) (omega, 0) (Hamilton product, (x, y, z, w) order)
            Q = 0.5 * np.stack([np.stack([w, -z, y], -1), np.stack([z, w, -x], -1),
                                                      np.stack([-y, x, w], -1), np.stack([-x, -y, -z], -1)], -2)
            J[:, qi + 3:qi + 7, vi:vi + 3] = Q
        else:
            J[:, qi, vi] = 1.0
    return J


def to_tangent(name: str, value: np.ndarray, chain: Chain, q) -> np.ndarray:
    """A ``q``-derivative with ``nq`` columns (last axis) mapped to the tangent columns: ``X J_integrate``."""
    flat = value.reshape(value.shape[0], -1, chain.nq)
    return np.einsum("bmk,bkc->bmc", flat, integrate_jacobian(chain, q)).reshape(value.shape[:-1] + (chain.nv,))


def coordinates_error(name: str, shape, chain: Chain) -> str | None:
    """The named error of a ``q``-derivative returned with ``nq`` columns without the declaration (else ``None``)."""
    if BY_NAME[name].wrt != "q" or chain.nq == chain.nv or not shape or shape[-1] != chain.nq:
        return None
    return (f"returned shape {tuple(shape)}: {name} has {chain.nq} columns, one per coordinate of q (quaternion "
            f"coordinates), where the reference has nv = {chain.nv} tangent-space columns (integrate(chain, q, "
            "eps e_c), Pinocchio's LOCAL convention); declare derivative_coordinates = 'q' to have them mapped "
            "through the Jacobian of integrate")
