"""The first-order error bound of every quantity that solves with ``M``, per state: what ``agrees_at_precision`` means.

A quantity that solves ``M x = b`` inherits the conditioning of ``M``: on a
robot with very light links ``cond(M)`` reaches 1e10-1e12 and a correct
float64 implementation, Pinocchio's included, differs from another by far
more than a flat tolerance of 1e-9. This module bounds, per state, how far
two correct implementations computing in precision ``eps`` may differ, to
first order in ``eps``; :func:`bound_coefficients` returns the coefficient
``c_s`` of ``|error_s| <= k eps c_s`` (``k`` = :data:`~.precision.SAFETY`
``* dof``, the constant of the recursions' rounding, see :mod:`.precision`).

The error model (componentwise, per state). An implementation computes
``M`` with ``|dM| <= eps E``, ``E_ij = sqrt(M_ii M_jj)`` (each entry within
the rounding of the composite inertias it sums: ``|M_ij| <= sqrt(M_ii M_jj)``
for a positive definite ``M``, so ``E >= |M|`` also covers entries that
cancel; it is also the backward error of a Cholesky solve,
``|R^T| |R| <= E``), and each right-hand side ``b`` with ``|db| <= eps beta``.
A solve ``x = M^-1 b`` then errs by ``dx = M^-1 (db - dM x)`` (Skeel)::

    |dx| <= eps s,   s = |M^-1| (E |x| + beta)                                (the solve vector)

and each quantity propagates ``dx`` (and ``d(M^-1)``) to first order:

================== ================================================= ==============================================
quantity           value                                             coefficient (entrywise, then its largest entry)
================== ================================================= ==============================================
forward_dynamics   ``a = M^-1 b``, ``b = tau - h``                   ``s_a``, ``beta = |tau| + |h|``, ``h = tau - M a``
dH_dp              ``v = M^-1 p``                                    ``s_v``, ``beta = |p|``
hamiltonian        ``1/2 p^T v + E_p``                               ``1/2 |p|^T s_v``
dH_dq              ``g - 1/2 (v^T dM/dq_k v)_k``                     ``|K|^T s_v``
momentum_rate      ``tau - dH_dq``                                   ``|K|^T s_v``
M_inv              ``M^-1``                                          ``|M^-1| E |M^-1| + |M^-1|``
dFD_dv             ``X = -M^-1 dtau/dv``                             ``|M^-1| (E |X| + |M X|)``
dFD_dq             ``X = -M^-1 dtau/dq (a = FD)``                    ``|M^-1| (E |X| + |M X| + |dM/dq| s_a)``
dpdot_dp           ``X = K^T M^-1``                                  ``(|M^-1| (E |Y| + |K| + |dM/dq| s_v))^T``
dpdot_dq           ``1/2 v^T d2M v - K^T M^-1 K - dg/dq``            ``|dK/dq| s_v + T^T |Y| + |Y|^T T + |Y|^T E |Y|``
                                                                     ``+ |K|^T |M^-1| |K|``
================== ================================================= ==============================================

with ``K_jk = sum_i dM_ji/dq_k v_i = d(M(q) v)_j / dq_k`` at fixed ``v`` (the
momentum's Jacobian, ``dtau/dq(q, 0, v) - dg/dq``), ``Y = M^-1 K``,
``T_jk = sum_i |dM_ji/dq_k| s_v,i`` (``K`` at the perturbed ``v``) and
``|dM/dq| s_a`` the same contraction with the forward dynamics' vector (the
derivative of ``tau`` at ``a = FD`` moves with the error of ``FD``:
``dtau/dq`` holds ``d(M a)/dq``). ``dFD_dv`` and ``dFD_dq`` are solves of
``M X = B`` column by column with ``B = -M X`` (the derivative of ``tau``,
computed with its own rounding: ``beta = |B|``); ``dpdot_dp`` is the
transpose of the solve ``Y = M^-1 K``; ``dpdot_dq`` differentiates
``dH_dq`` at fixed ``p`` (``dv/dq_l = -M^-1 K e_l``), its first term the
change of ``K`` along ``q`` at the perturbed ``v`` (``dK/dq``, central
differences of ``K`` along the tangent, the step in
:data:`K_STEP`). Terms of second order in ``eps`` are dropped, and so are the
errors of the recursions that do not solve (``M``, ``g``, ``dM/dq`` to their
own rounding: the flat tolerance covers them).

These are bounds of the problem (what the data's rounding allows any
implementation), not of one algorithm: the articulated-body algorithm and a
Cholesky solve of the same ``M`` both fall within them.
"""

from __future__ import annotations

import numpy as np

from .extended import rounding_scales, unsupported
from ..contract.quantities import ALL_NAMES, BY_NAME

__all__ = ["SOLVES_M", "AUXILIARY", "K_STEP", "scaled_magnitude", "solve_vector", "bound_coefficients",
           "momentum_jacobian"]

#: Every registry quantity that solves with ``M`` (``needs_regular_mass``), in registry order.
SOLVES_M: tuple[str, ...] = tuple(k for k in ALL_NAMES if BY_NAME[k].needs_regular_mass)

#: What each bound needs besides ``M``, the value and the states: ``"K"`` the momentum's Jacobian
#: ``d(M v)/dq`` at ``v = v_p``; ``"dM_dq"``; ``"dK_dq"`` the change of ``K`` along the tangent;
#: ``"forward_dynamics"`` the reference's ``a`` (its solve vector enters ``dFD_dq``).
AUXILIARY: dict[str, tuple[str, ...]] = {
    "forward_dynamics": (), "dH_dp": (), "hamiltonian": (), "dH_dq": ("K",), "momentum_rate": ("K",),
    "M_inv": (), "dFD_dv": (), "dFD_dq": ("dM_dq", "forward_dynamics"), "dpdot_dp": ("dM_dq",),
    "dpdot_dq": ("K", "dM_dq", "dK_dq"),
}

#: The central-difference step (rad or m along the tangent) of ``dK/dq``: a bound needs two digits.
K_STEP = 1e-5


def scaled_magnitude(M) -> np.ndarray:
    """``E_ij = sqrt(|M_ii| |M_jj|)`` ``(B, n, n)``: the entrywise scale of the rounding of ``M``."""
    d = np.sqrt(np.abs(np.diagonal(np.asarray(M, dtype=float), axis1=-2, axis2=-1)))
    return d[..., :, None] * d[..., None, :]


def _inverse(M) -> np.ndarray:
    """``M^-1`` per state, ``inf`` entries where ``M`` is singular (the bound is then infinite)."""
    M = np.asarray(M, dtype=float)
    out = np.full(M.shape, np.inf)
    for i in range(M.shape[0]):
        try:
            out[i] = np.linalg.inv(M[i])
        except np.linalg.LinAlgError:
            pass
    return out


def solve_vector(M, x, beta, Minv=None) -> np.ndarray:
    """``s = |M^-1| (E |x| + beta)``: per entry of ``x = M^-1 b``, its first-order error over ``eps``.

    ``x``, ``beta``: ``(B, n)`` or ``(B, n, m)`` (columns solved at once).
    """
    A = np.abs(_inverse(M) if Minv is None else Minv)
    E = scaled_magnitude(M)
    x, beta = np.asarray(x, dtype=float), np.asarray(beta, dtype=float)
    vec = x.ndim == 2
    xx, bb = (x[..., None], beta[..., None]) if vec else (x, beta)
    s = A @ (E @ np.abs(xx) + bb)
    return s[..., 0] if vec else s


def momentum_jacobian(dM, v) -> np.ndarray:
    """``K_jk = sum_i dM_ji/dq_k v_i`` ``(B, n, n)`` from ``dM_dq`` ``(B, n, n, n)`` and ``v`` ``(B, n)``."""
    return np.einsum("bjik,bi->bjk", np.asarray(dM, dtype=float), np.asarray(v, dtype=float))


def _contract(dM, s) -> np.ndarray:
    """``T_jk = sum_i |dM_ji/dq_k| s_i``: how far ``K`` moves when ``v`` errs by ``s``."""
    return np.einsum("bjik,bi->bjk", np.abs(np.asarray(dM, dtype=float)), s)


def rounding_model(chain, M, inputs: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(E, h_bar, lever)``: the entrywise scale of the rounding of ``M`` (``max(sqrt(M_ii M_jj), M_bar)``) and of the
    bias ``h`` (``h_bar``, zero where unknown), with ``M_bar, h_bar`` of :func:`~.extended.rounding_scales`
    (the paper's world-frame sums; a chain it does not model keeps ``sqrt(M_ii M_jj)`` alone) and each column's
    ``lever`` (``max |s_l|``; 1 where unknown)."""
    E = scaled_magnitude(M)
    v = np.asarray(inputs["v"], dtype=float)
    if unsupported(chain) is not None and "longdouble" not in str(unsupported(chain)):
        return E, np.zeros(v.shape), np.ones(v.shape)
    M_bar, h_bar, lever = rounding_scales(chain, inputs["q"], v, np.zeros_like(v))
    return np.maximum(E, M_bar), h_bar, lever


def bound_coefficients(name: str, M, value, inputs: dict, aux: dict | None = None, *,
                       rounding: tuple | None = None) -> np.ndarray:
    """Per state, the largest entry of the first-order error of ``name`` over ``eps`` (the module's table).

    Parameters
    ----------
    name : str
        A quantity of :data:`SOLVES_M`.
    M : array_like, shape (B, n, n)
        The reference's mass matrices at the states.
    value : array_like, shape (B,) + the quantity's shape
        The reference's values of ``name``.
    inputs : dict
        The states (``q``, ``v``, ``tau``, ``p``: ``(B, n)``; ``v`` is the solution of ``M v = p``).
    aux : dict
        The arrays :data:`AUXILIARY` names for ``name``, ``(B, ...)`` at the same states.
    rounding : tuple
        ``(E, h_bar)`` of :func:`rounding_model` (default: ``E = sqrt(M_ii M_jj)``, ``h_bar = 0``).

    Returns
    -------
    numpy.ndarray, shape (B,)
        ``c_s``: to first order a correct implementation computing in ``eps`` errs by at most
        ``SAFETY * dof * eps * c_s`` in the quantity's units (``inf`` where ``M`` is singular).
    """
    if name not in SOLVES_M:
        raise ValueError(f"{name!r} does not solve with M; those that do: {', '.join(SOLVES_M)}")
    aux = aux or {}
    M = np.asarray(M, dtype=float)
    X = np.asarray(value, dtype=float)
    B = M.shape[0]
    Minv = _inverse(M)
    E, h_bar, lever = rounding if rounding is not None else (scaled_magnitude(M), np.zeros(M.shape[:-1]),
                                                             np.ones(M.shape[:-1]))

    def turning(x):                                      # the rounding of d(M x)/dq_l: 2 lever_l E |x|, per column l
        return 2 * np.einsum("bij,bj->bi", E, np.abs(x))[..., :, None] * lever[..., None, :]
    A = np.abs(Minv)
    v, p = np.asarray(inputs["v"], dtype=float), np.asarray(inputs["p"], dtype=float)

    def vector(x, beta):                                 # |M^-1| (E |x| + beta)
        xx, bb = (x[..., None], beta[..., None]) if x.ndim == 2 else (x, beta)
        out = A @ (E @ np.abs(xx) + bb)
        return out[..., 0] if x.ndim == 2 else out
    s_v = vector(v, np.abs(p))
    tau = np.asarray(inputs["tau"], dtype=float)

    def s_fd(a):                                         # FD's vector: b = tau - h rounds with |tau| + |h| + h_bar
        return vector(a, np.abs(tau) + np.abs(tau - np.einsum("bij,bj->bi", M, a)) + h_bar)
    if name == "forward_dynamics":
        out = s_fd(X)
    elif name == "dH_dp":
        out = s_v
    elif name == "hamiltonian":
        out = 0.5 * np.einsum("bi,bi->b", np.abs(p), s_v)
    elif name in ("dH_dq", "momentum_rate"):
        out = np.einsum("bjk,bj->bk", np.abs(aux["K"]), s_v)
    elif name == "M_inv":
        out = A @ E @ A + A
    elif name == "dFD_dv":
        out = vector(X, E @ np.abs(X) + turning(v))
    elif name == "dFD_dq":
        s_a = s_fd(np.asarray(aux["forward_dynamics"], dtype=float))
        a = np.abs(np.asarray(aux["forward_dynamics"], dtype=float))
        out = vector(X, E @ np.abs(X) + _contract(aux["dM_dq"], s_a) + turning(a))
    elif name == "dpdot_dp":
        Y = np.swapaxes(X, -1, -2)                       # M^-1 K
        out = np.swapaxes(vector(Y, E @ np.abs(Y) + _contract(aux["dM_dq"], s_v) + turning(v)), -1, -2)
    else:                                                # dpdot_dq
        K = np.asarray(aux["K"], dtype=float)
        Y = np.abs(Minv @ K)
        T = _contract(aux["dM_dq"], s_v)
        first = np.einsum("bjkl,bj->bkl", np.abs(aux["dK_dq"]), s_v) + np.swapaxes(turning(v), -1, -2) @ Y
        out = (first + np.swapaxes(T, -1, -2) @ Y + np.swapaxes(Y, -1, -2) @ T + 2 * np.swapaxes(Y, -1, -2) @ E @ Y)
    out = np.asarray(out, dtype=float).reshape(B, -1)
    top = np.max(out, axis=1) if out.shape[1] else np.zeros(B)
    return np.where(np.isfinite(top), top, np.inf)
