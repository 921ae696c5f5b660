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
    band = SAFETY * dof * eps(dtype) * cond(M)              (quantities that solve M x = y: forward
                                                             dynamics and the Hamiltonian's)

``eps`` is the machine epsilon of the dtype (``numpy.finfo``: 1.19e-7 for
float32, 2.22e-16 for float64); ``dof * eps`` is the rounding that a
recursion over ``dof`` bodies accumulates in the error measure of
:mod:`~phasescrew.reference.metrics` (each entry a sum of ``O(dof)``
products, relative to the quantity's largest magnitude); ``cond(M)`` (the
largest 2-norm condition number of Pinocchio's ``M`` over the states) is
the amplification of a solve; :data:`SAFETY` = 10 covers the constant of
those bounds (measured: MJX float32 on ur5 and xarm7, Newton float32 on
ur5, xarm7 and solo12 stay within 2 ``dof eps``, i.e. a fifth of the band).
The band of float64 is far below the default tolerance, so it only matters
for implementations that compute in a lower precision, or for quantities
that solve a badly conditioned ``M``. The diagnosis's ``precision``
hypothesis uses the same function.
"""

from __future__ import annotations

import math

import numpy as np

from .quantities import HAMILTONIAN

__all__ = ["SAFETY", "SOLVES_M", "DEFAULT_DTYPE", "machine_epsilon", "precision_band", "agrees_at_precision"]

#: The constant of the band (see the module docstring).
SAFETY = 10.0

#: The quantities whose error a solve with ``M`` amplifies by ``cond(M)``.
SOLVES_M = ("forward_dynamics",) + tuple(HAMILTONIAN)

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
        The largest ``cond(M)`` over the states (used for :data:`SOLVES_M` only; ``inf`` gives ``inf``).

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
