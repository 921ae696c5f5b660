"""The band an implementation's floating-point precision allows: the verdict "agrees at its precision".

A peer that computes in float32 (MuJoCo MJX by default, Newton, Genesis)
cannot meet a tolerance of ``1e-9``: its relative errors against Pinocchio
are ``~1e-7`` when it is right and ``~1e-1`` when it is wrong. A failing row
whose largest error lies within the band of its dtype is marked
``agrees_at_precision`` (its ``status`` stays ``failed``: the tolerance was
not met), so that the matrix tells the two apart.

The band (:func:`precision_band`), for a quantity of a robot with ``dof``
velocity coordinates computed in ``dtype``::

    band = SAFETY * dof * eps(dtype)                        (recursions: M, g, tau, h, J, energies)
    band = SAFETY * dof * eps(dtype) * amplification        (quantities that solve M x = b: forward
                                                             dynamics and the Hamiltonian's)

``eps`` is the machine epsilon of the dtype (``numpy.finfo``: 1.19e-7 for
float32, 2.22e-16 for float64); ``dof * eps`` is the rounding that a
recursion over ``dof`` bodies accumulates in the error measure of
:mod:`~phasescrew.reference.metrics` (each entry a sum of ``O(dof)``
products, relative to the quantity's largest magnitude); :data:`SAFETY` = 10
covers the constant of those bounds (measured: MJX float32 on ur5 and
xarm7, Newton float32 on ur5, xarm7 and solo12 stay within 2 ``dof eps``,
i.e. a fifth of the band).

The solve's ``amplification`` (:func:`solve_weight`, divided by the
quantity's scale ``D``) is the first-order *componentwise* error bound of
``x = M^-1 b`` when ``M`` and ``b`` carry relative errors of one unit each
(``|dM| <= |M|``, ``|db| <= |b|``; Skeel's bound): per state
``|dx| <= |M^-1| (|M| |x| + |b|) <= 2 |M^-1| |M| |x|`` (``b = M x``), its
largest entry over the states, relative to ``D``. It uses each state's own
``M`` and solution (not the largest ``cond(M)`` over the states, which
the normwise bound ``cond(M) |x|`` would use): on solo12's free base, where
``cond(M)`` reaches 3.5e4, the normwise band of float32 is 0.75 of the scale
(a 0.1 error from a genuine fault would "agree at precision"), the
componentwise one 4.8e-4, while float32 rounding of ``M`` and ``tau - h``
before the solve gives 1.6e-7. For ``forward_dynamics`` ``x`` is the
reference's solution; for the Hamiltonian quantities, which solve
``M v_p = p`` with ``p = M_ref v``, ``x = v`` and the bound relative to
``|v|`` scales each state's largest value. The band of float64 is far below
the default tolerance, so it only matters for implementations that compute
in a lower precision, or for quantities that solve a badly conditioned
``M``. The diagnosis's ``precision`` hypothesis uses the same function
(with ``float32``).
"""

from __future__ import annotations

import math

import numpy as np

from .solve_bounds import SOLVES_M

__all__ = ["SAFETY", "SOLVES_M", "DEFAULT_DTYPE", "machine_epsilon", "precision_band", "agrees_at_precision",
           "solve_error", "solve_weight"]

#: The constant of the band (see the module docstring).
SAFETY = 10.0

#: The precision of an implementation that declares none (``DTYPE`` attribute absent).
DEFAULT_DTYPE = "float64"


def machine_epsilon(dtype) -> float:
    """``numpy.finfo(dtype).eps``; a clear ValueError for a dtype that is not a float type."""
    try:
        return float(np.finfo(np.dtype(dtype)).eps)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"DTYPE {dtype!r} is not a floating-point dtype (e.g. 'float32', 'float64')") from exc


def precision_band(dtype, quantity: str, dof: int, condition: float = 1.0) -> float:
    """The largest relative error that a correct implementation computing in ``dtype`` may show.

    Parameters
    ----------
    dtype : str or numpy dtype
        The precision the implementation computed in (``"float32"``, ``"float64"``).
    quantity : str
        The registry name (``"mass_matrix"``, ``"forward_dynamics"``, ...).
    dof : int
        Velocity coordinates of the robot (``nv``).
    condition : float
        The solve's amplification in the error measure, :func:`solve_weight` divided by the quantity's
        scale (used for :data:`SOLVES_M` only; ``inf`` gives ``inf``; values below 1 count as 1).

    Returns
    -------
    float
        ``SAFETY * dof * eps(dtype)``, times ``condition`` for the quantities that solve with ``M``.
    """
    band = SAFETY * max(int(dof), 1) * machine_epsilon(dtype)
    if quantity in SOLVES_M:
        c = float(condition)
        band *= c if math.isfinite(c) and c >= 1.0 else (math.inf if not math.isfinite(c) else 1.0)
    return band


def agrees_at_precision(max_rel_error, band: float) -> bool:
    """True when a finite ``max_rel_error`` is within ``band`` (NaN and inf never agree)."""
    if max_rel_error is None:
        return False
    x = float(max_rel_error)
    return math.isfinite(x) and x <= band


def solve_error(M, x) -> np.ndarray:
    """Per state, the largest entry of ``|M^-1| (|M| |x| + |M x|)``: the first-order componentwise error of
    ``x = M^-1 b`` for unit relative errors in ``M`` and ``b = M x`` (Skeel's bound).

    Parameters
    ----------
    M : array_like, shape (..., n, n)
        Mass matrices (symmetric positive definite where the bound is finite).
    x : array_like, shape (..., n)
        The solutions.

    Returns
    -------
    numpy.ndarray, shape (...)
        The bound per state (``inf`` where ``M`` is singular); multiplied by ``eps`` it bounds
        ``max_i |dx_i|`` to first order.
    """
    M = np.asarray(M, dtype=float)
    x = np.asarray(x, dtype=float)
    try:
        Minv = np.linalg.inv(M)
    except np.linalg.LinAlgError:
        return np.full(M.shape[:-2], math.inf)
    ax = np.abs(x)[..., None]
    e = np.abs(Minv) @ (np.abs(M) @ ax + np.abs(M @ x[..., None]))
    out = np.max(e[..., 0], axis=-1)
    return np.where(np.all(np.isfinite(Minv), axis=(-1, -2)), out, math.inf)


def solve_weight(quantity: str, M, value, v) -> float:
    """The largest first-order error of a solve quantity over a batch, in its own units (divide by its scale).

    Parameters
    ----------
    quantity : str
        ``"forward_dynamics"`` or one of the Hamiltonian quantities (:data:`SOLVES_M`).
    M : array_like, shape (B, n, n)
        The reference's mass matrices.
    value : array_like, shape (B, ...)
        The reference's values of ``quantity``.
    v : array_like, shape (B, n)
        The velocities (the Hamiltonian quantities solve ``M v_p = p`` with ``p = M v``: ``v_p = v``).

    Returns
    -------
    float
        ``forward_dynamics``: ``max_s solve_error(M_s, FD_s)``; the others: ``max_s
        solve_error(M_s, v_s) / max|v_s| * max|value_s|`` (1 where ``v_s = 0``); 0 for an empty batch.
    """
    value = np.asarray(value, dtype=float)
    if value.shape[0] == 0:
        return 0.0
    if quantity == "forward_dynamics":
        return float(np.max(solve_error(M, value)))
    v = np.asarray(v, dtype=float)
    top = np.max(np.abs(v), axis=-1)
    rel = np.where(top > 0, solve_error(M, v) / np.where(top > 0, top, 1.0), 1.0)
    mag = np.max(np.abs(value.reshape(value.shape[0], -1)), axis=-1) if value.ndim > 1 else np.abs(value)
    return float(np.max(rel * mag))
