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

The quantities that solve with ``M`` are not judged by one band: each state
is judged against the first-order componentwise bound of its own solve
(:mod:`~phasescrew.reference.solve_bounds`), ``solve_factor(chain, dtype) *
c_s / scale`` (:func:`solve_factor`: ``SAFETY`` times the recursion depth
times ``eps``; the coefficient ``c_s`` of
:func:`~phasescrew.reference.solve_bounds.bound_coefficients`). The verdict
(:mod:`phasescrew.compare.verdicts`), the diagnosis's ``precision``
hypothesis and the conformance matrix's ``≈`` (which reads the verdict's
``agrees_at_precision``) all use that bound. :func:`precision_band`'s
``condition`` (a solve's amplification, one number for a batch: the largest
:func:`solve_error` over the states relative to the scale) remains for
callers that have no per-state bound; the componentwise bound of one state's
solve for unit relative errors in ``M`` and ``b``, :func:`solve_error`, is
Skeel's ``|M^-1| (|M| |x| + |M x|)``.
"""

from __future__ import annotations

import math

import numpy as np

from .solve_bounds import SOLVES_M, recursion_depth

__all__ = ["SAFETY", "SOLVES_M", "DEFAULT_DTYPE", "machine_epsilon", "precision_band", "agrees_at_precision",
           "solve_error", "solve_factor"]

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


def solve_factor(chain, dtype) -> float:
    """``SAFETY * depth * eps(dtype)``: what turns a state's coefficient ``c_s``
    (:func:`~phasescrew.reference.solve_bounds.bound_coefficients`) into the bound of a correct implementation
    computing in ``dtype``, ``depth`` the velocity coordinates on the chain's longest root-to-leaf path
    (:func:`~phasescrew.reference.solve_bounds.recursion_depth`).

    The componentwise products of the coefficient already sum over every coordinate; the constant stands for the
    roundings that a body's terms accumulate through the recursions' sums on the way to the root. Measured (see
    ``docs/precision.md``): the largest error of a float64 implementation against the extended-precision answer is
    at most 0.11 of this bound (phasescrew's engine on a ur5 with 1e-4 kg wrists, depth 6), and 3e-3 or less on
    iCub (depth 16 of 38 coordinates) and the MJCF fruit fly (depth 20 of 108).
    """
    return SAFETY * recursion_depth(chain) * machine_epsilon(dtype)
