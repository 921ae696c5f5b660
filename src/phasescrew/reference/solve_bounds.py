"""The first-order error bound of every quantity that solves with ``M``, per state: what ``agrees_at_precision`` means.

A quantity that solves ``M x = b`` inherits the conditioning of ``M``: on a
robot with very light links ``cond(M)`` reaches 1e10-1e12 and a correct
float64 implementation, Pinocchio's included, differs from another by far
more than a flat tolerance of 1e-9. This module bounds, per state, how far
two correct implementations computing in precision ``eps`` may differ, to
first order in ``eps``; :func:`bound_coefficients` returns the coefficient
``c_s`` of ``|error_s| <= k eps c_s`` (``k eps`` =
:func:`~.precision.solve_factor`: :data:`~.precision.SAFETY` times the
:func:`recursion_depth`, the roundings a body's terms pass through on the
way to the root; the componentwise products below already sum over every
coordinate).

The error model (componentwise, per state). An implementation computes
``M`` with ``|dM| <= eps E``, ``E_ij = max(sqrt(M_ii M_jj), M_bar_ij)``
(each entry within the rounding of the composite inertias it sums:
``|M_ij| <= sqrt(M_ii M_jj)`` for a positive definite ``M``, so ``E >= |M|``
also covers entries that cancel, and it is the backward error of a Cholesky
solve, ``|R^T| |R| <= E``; ``M_bar = sum_j |S_j|^T |N_j| |S_j|`` the
magnitude of the world-frame sums that form ``M``, :func:`rounding_model`),
and each right-hand side ``b`` with ``|db| <= eps beta``. A backward-stable
solve ``x = M^-1 b`` then errs by ``dx = M^-1 (db - dM x)`` (Skeel)::

    |dx| <= eps |M^-1| r,   r = E |x| + beta                                  (the solve's residual scale)

and each quantity propagates ``dx`` (and ``d(M^-1)``) to first order, the
signed products formed before the absolute value (``|A B| r``, never
``|A| |B| r``: the second loses every cancellation between the solve and
what it feeds, 1e4 on iCub's ``dFD_dq``):

================== ================================================= ==============================================
quantity           value                                             coefficient (entrywise, then its largest entry)
================== ================================================= ==============================================
forward_dynamics   ``a = M^-1 b``, ``b = tau - h``                   ``|M^-1| r_a``, ``beta = |tau| + |h| + h_bar``
dH_dp              ``v = M^-1 p``                                    ``|M^-1| r_v``, ``beta = |p|``
hamiltonian        ``E_k(q, v) + E_p``                               ``|v|^T (r_v + 1/2 E |v|)`` (``p^T dv = v^T (dp - dM v)``)
dH_dq              ``g - 1/2 (v^T dM/dq_k v)_k``                     ``|Y|^T r_v`` (``K^T dv``)
momentum_rate      ``tau - dH_dq``                                   ``|Y|^T r_v``
M_inv              ``M^-1``                                          ``|M^-1| E |M^-1| + |M^-1|``
dFD_dv             ``X = -M^-1 dtau/dv``                             ``|M^-1| 2 E |X| + W(v)``
dFD_dq             ``X = -M^-1 dtau/dq (a = FD)``                    ``|M^-1| 2 E |X| + W(a) + |M^-1 dM_l M^-1| r_a``
dpdot_dp           ``X = K^T M^-1``                                  ``(|M^-1| 2 E |Y| + W(v) + |M^-1 dM_l M^-1| r_v)^T``
dpdot_dq           ``1/2 v^T d2M v - K^T M^-1 K - dg/dq``            ``|dK_l^T M^-1| r_v + T^T |Y| + |Y|^T T + 2 |Y|^T E |Y|``
                                                                     ``+ t(v)^T |Y|``
================== ================================================= ==============================================

with ``K_jk = sum_i dM_ji/dq_k v_i = d(M(q) v)_j / dq_k`` at fixed ``v`` (the
momentum's Jacobian, ``dtau/dq(q, 0, v) - dg/dq``), ``Y = M^-1 K``,
``T_jl = (|dM_l M^-1| r_v)_j`` (how far ``K`` moves when ``v`` errs),
``|M^-1 dM_l M^-1| r_a`` the same for the forward dynamics' error (the
derivative of ``tau`` at ``a = FD`` moves with the error of ``FD``:
``dtau/dq`` holds ``d(M a)/dq``), column ``l`` by column. ``t(x)_il = 2
lever_l (E |x|)_i`` is the rounding of ``d(M x)_i/dq_l`` (the world-frame
sums turned by column ``l``, ``lever_l = max |s_l|``), and ``W(x) = 2
lever_l sum_j |M^-1 S_j^T| |N_j| |S_j| |x|`` the same reaching the
coordinates through each body's own columns ``S_j`` (``|M^-1| t(x)`` where
the chain's kinematics are not modelled). ``dFD_dv`` and ``dFD_dq`` are
solves of ``M X = B`` column by column with ``B = -M X`` (the derivative of
``tau``, computed with its own rounding: ``beta = |B| <= E |X|``);
``dpdot_dp`` is the transpose of the solve ``Y = M^-1 K``; ``dpdot_dq``
differentiates ``dH_dq`` at fixed ``p`` (``dv/dq_l = -M^-1 K e_l``), its
first term the change of ``K`` along ``q`` at the perturbed ``v``
(``dK/dq``, central differences of ``K`` along the tangent, the step in
:data:`K_STEP`). Terms of second order in ``eps`` are dropped, and so are
the errors of the recursions that do not solve (``M``, ``g``, ``dM/dq`` and
the outputs' own rounding: the flat tolerance covers them).

These are bounds of the problem as a backward-stable implementation meets
it (what the data's rounding allows), not of one algorithm: the
articulated-body algorithm and a Cholesky solve of the same ``M`` both fall
within them. Measured against the answer in extended precision
(``docs/precision.md``): the largest error of Pinocchio and of phasescrew's
engine is at most 0.11 of the bound where the error exceeds the tolerance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..contract.quantities import ALL_NAMES, BY_NAME, STATE_ARRAYS
from ..engine import integrate
from .extended import Kinematics, kinematics, rounding_scales, unsupported

__all__ = ["SOLVES_M", "AUXILIARY", "K_STEP", "scaled_magnitude", "solve_vector", "bound_coefficients",
           "momentum_jacobian", "recursion_depth", "Rounding", "rounding_model",
           "state_coefficients"]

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


def recursion_depth(chain) -> int:
    """The velocity coordinates on the longest path from the root to a leaf (at least 1): how many roundings of the
    recursions' sums a body's terms pass through on their way to ``M`` and ``h``, the constant of the bounds (the
    componentwise products of :func:`bound_coefficients` already sum over every coordinate)."""
    nv = tuple(int(x) for x in chain.joint_nv) or (1,) * int(chain.dof)
    depth = [0] * len(nv)
    for j, k in enumerate(chain.parents):               # parents come before their children
        depth[j] = nv[j] + (depth[k] if k >= 0 else 0)
    return max([1] + depth)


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


@dataclass(frozen=True)
class Rounding:
    """The rounding model of one batch of states (:func:`rounding_model`).

    ``E`` ``(B, n, n)``: the entrywise scale of the rounding of ``M``, ``max(sqrt(M_ii M_jj), M_bar)``; ``h_bar``
    ``(B, n)``: that of the bias ``h`` (zero where unknown); ``lever`` ``(B, n)``: each column's ``max |s_l|`` (1
    where unknown); ``kinematics``: the world screws and inertias the sums are made of (float64,
    :func:`~.extended.kinematics`; ``None`` for a chain it does not model), for the body-level terms of
    :func:`bound_coefficients`.
    """

    E: np.ndarray
    h_bar: np.ndarray
    lever: np.ndarray
    kinematics: Kinematics | None = None


def rounding_model(chain, M, inputs: dict) -> Rounding:
    """The :class:`Rounding` of ``M`` and ``h`` at the states ``inputs``, with ``M_bar, h_bar`` of
    :func:`~.extended.rounding_scales` (the paper's world-frame sums; a chain it does not model keeps
    ``sqrt(M_ii M_jj)`` alone)."""
    E = scaled_magnitude(M)
    v = np.asarray(inputs["v"], dtype=float)
    if unsupported(chain) is not None and "longdouble" not in str(unsupported(chain)):
        return Rounding(E, np.zeros(v.shape), np.ones(v.shape))
    M_bar, h_bar, lever = rounding_scales(chain, inputs["q"], v, np.zeros_like(v))
    return Rounding(np.maximum(E, M_bar), h_bar, lever, kinematics(chain, inputs["q"], dtype=np.float64))


def _body_turning(kin: Kinematics, Minv, x, lever) -> np.ndarray:
    """``|M^-1| turning(x)`` kept at the body level: ``2 lever_l sum_j |M^-1 S_j^T| |N_j| |S_j| |x|`` ``(B, n, n)``.

    The rounding of ``d(M x)/dq_l`` arises in each body's force (``N_j`` times the motion of its ancestors'
    columns ``S_j``, turned by column ``l``: at most ``2 lever_l |N_j| |S_j| |x|``) and reaches the coordinates
    through ``S_j^T``; keeping the signs of ``M^-1 S_j^T`` (a body's force moves the coordinates along its own
    columns only) is what ``M_bar = sum_j |S_j|^T |N_j| |S_j|`` loses: on two parallel axes 1e-5 m apart the
    body-level term is 6e4 times smaller, and equal on a serial arm whose light links are its last.
    """
    S, body, below = kin.screws, kin.body, kin.below
    out = np.zeros(np.shape(x))
    ax = np.abs(np.asarray(x, dtype=float))
    for j in range(kin.inertias.shape[1]):
        Sj = np.where(below[body, j][None, :, None], S, 0.0)          # the columns of j's ancestors and its own
        f = np.einsum("bxy,by->bx", np.abs(kin.inertias[:, j]), np.einsum("bcx,bc->bx", np.abs(Sj), ax))
        out += np.einsum("bix,bx->bi", np.abs(Minv @ Sj), f)
    return 2 * out[..., :, None] * lever[..., None, :]


def _propagated(D, Minv, r, *, left: bool = False) -> np.ndarray:
    """``out_jl = sum_m |(D_l M^-1)_jm| r_m`` ``(B, n, n)`` (``left``: ``|(M^-1 D_l M^-1)_jm|``), ``D_l = D[..., l]``.

    How far a matrix ``D_l`` applied to the error ``dx = M^-1 dr`` of a solve (``|dr| <= r``) moves, column by
    column: the signed product taken before the absolute value, so that the solve's and ``D``'s cancellations are
    kept (``|D_l| |M^-1| r`` would not keep them: on iCub it exceeds this by 1e4).
    """
    D = np.asarray(D, dtype=float)                                     # (B, j, i, l)
    B, n, _, L = D.shape
    P = (np.moveaxis(D, -1, 1).reshape(B, L * n, n) @ Minv).reshape(B, L, n, n)       # D_l M^-1: one product
    if left:                                                                          # M^-1 D_l M^-1
        P = (Minv @ np.moveaxis(P, 1, 2).reshape(B, n, L * n)).reshape(B, n, L, n)
        return np.einsum("bjlm,bm->bjl", np.abs(P), r)
    return np.einsum("bljm,bm->bjl", np.abs(P), r)


def bound_coefficients(name: str, M, value, inputs: dict, aux: dict | None = None, *,
                       rounding: Rounding | None = None) -> np.ndarray:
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
    rounding : Rounding
        Of :func:`rounding_model` (default: ``E = sqrt(M_ii M_jj)``, ``h_bar = 0``, ``lever = 1``, no body-level
        terms).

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
    rounding = rounding or Rounding(scaled_magnitude(M), np.zeros(M.shape[:-1]), np.ones(M.shape[:-1]))
    E, h_bar, lever = rounding.E, rounding.h_bar, rounding.lever
    singular = ~np.all(np.isfinite(Minv), axis=(-1, -2))  # a singular M at some state: its bound is infinite
    Minv = np.where(singular[:, None, None], 0.0, Minv)

    def turning(x):                                      # the rounding of d(M x)/dq_l: 2 lever_l E |x|, per column l
        return 2 * np.einsum("bij,bj->bi", E, np.abs(x))[..., :, None] * lever[..., None, :]
    A = np.abs(Minv)

    def turned(x):                                       # |M^-1| turning(x), at the body level where it is known
        if rounding.kinematics is None:
            return A @ turning(x)
        return _body_turning(rounding.kinematics, Minv, x, lever)
    v, p = np.asarray(inputs["v"], dtype=float), np.asarray(inputs["p"], dtype=float)
    r_v = np.einsum("bij,bj->bi", E, np.abs(v)) + np.abs(p)       # |dp - dM v| of the solve M v = p, over eps
    tau = np.asarray(inputs["tau"], dtype=float)

    def r_fd(a):                                         # FD's: b = tau - h rounds with |tau| + |h| + h_bar
        return (np.einsum("bij,bj->bi", E, np.abs(a)) + np.abs(tau) + np.abs(tau - np.einsum("bij,bj->bi", M, a))
                + h_bar)
    if name == "forward_dynamics":
        out = np.einsum("bij,bj->bi", A, r_fd(X))
    elif name == "dH_dp":
        out = np.einsum("bij,bj->bi", A, r_v)
    elif name == "hamiltonian":                          # p^T dv = v^T (dp - dM v), and 1/2 v^T dM v from E_k
        out = np.einsum("bi,bi->b", np.abs(v), r_v + 0.5 * np.einsum("bij,bj->bi", E, np.abs(v)))
    elif name in ("dH_dq", "momentum_rate"):             # K^T dv = (M^-1 K)^T (dp - dM v)
        Y = Minv @ np.asarray(aux["K"], dtype=float)
        out = np.einsum("bjk,bj->bk", np.abs(Y), r_v)
    elif name == "M_inv":
        out = A @ E @ A + A
    elif name == "dFD_dv":
        out = _vector(A, E, X, E @ np.abs(X)) + turned(v)
    elif name == "dFD_dq":                               # and M^-1 dM/dq_l da, da = M^-1 (db - dM a)
        a = np.asarray(aux["forward_dynamics"], dtype=float)
        out = _vector(A, E, X, E @ np.abs(X)) + turned(a) + _propagated(aux["dM_dq"], Minv, r_fd(a), left=True)
    elif name == "dpdot_dp":
        Y = np.swapaxes(X, -1, -2)                       # M^-1 K
        out = np.swapaxes(_vector(A, E, Y, E @ np.abs(Y)) + turned(v)
                          + _propagated(aux["dM_dq"], Minv, r_v, left=True), -1, -2)
    else:                                                # dpdot_dq
        out = _dpdot_dq(aux, Minv, E, r_v, turning(v))
    out = np.asarray(out, dtype=float).reshape(B, -1)
    top = np.max(out, axis=1) if out.shape[1] else np.zeros(B)
    return np.where(np.isfinite(top) & ~singular, top, np.inf)


def _vector(A, E, x, beta):
    """``|M^-1| (E |x| + beta)`` (``A = |M^-1|``), for ``x`` ``(B, n)`` or ``(B, n, m)``."""
    xx, bb = (x[..., None], beta[..., None]) if x.ndim == 2 else (x, beta)
    out = A @ (E @ np.abs(xx) + bb)
    return out[..., 0] if x.ndim == 2 else out


def _dpdot_dq(aux: dict, Minv, E, r_v, turning_v):
    """``dpdot_dq``'s first-order error over ``eps`` (:func:`bound_coefficients`; ``turning_v``: the rounding of
    ``d(M v)/dq``): ``K``'s own error through ``dK/dq``, ``K`` moved by the error of ``v`` and ``M^-1 K``'s."""
    K = np.asarray(aux["K"], dtype=float)
    Y = np.abs(Minv @ K)
    T = _propagated(aux["dM_dq"], Minv, r_v)             # how far K moves when v errs
    first = (_propagated(np.swapaxes(np.asarray(aux["dK_dq"], dtype=float), 1, 2), Minv, r_v)
             + np.swapaxes(turning_v, -1, -2) @ Y)
    return first + np.swapaxes(T, -1, -2) @ Y + np.swapaxes(Y, -1, -2) @ T + 2 * np.swapaxes(Y, -1, -2) @ E @ Y


def _auxiliary(chain, reference, name: str, inputs: dict, ref: dict, v_p) -> dict:
    """The arrays :data:`AUXILIARY` names for ``name``'s bound, from Pinocchio (``reference``: a
    :class:`~.pinocchio.PinocchioReference`; ``K = dtau/dq(q, 0, v_p) - dg/dq``; ``dM_dq``; ``dK/dq`` by central
    differences along the tangent, step :data:`K_STEP`)."""
    need, out = AUXILIARY[name], {}
    q = inputs["q"]

    def jacobian(qq, vv):
        e = reference.evaluate(qq, np.zeros_like(vv), vv, quantities=("dtau_dq", "dg_dq"))
        return e["dtau_dq"] - e["dg_dq"]
    if "K" in need:
        out["K"] = jacobian(q, v_p)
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
            cols.append((jacobian(integrate(chain, q, step), v_p) - jacobian(integrate(chain, q, -step), v_p))
                        / (2 * K_STEP))
        out["dK_dq"] = np.stack(cols, axis=-1)
    return out


def state_coefficients(chain, reference, name: str, inputs: dict, ref: dict, idx) -> np.ndarray:
    """:func:`bound_coefficients` of ``name`` at the states ``idx`` of a batch (``inputs``: ``q, v, tau, p``;
    ``ref``: Pinocchio's values there, ``mass_matrix`` and ``name`` at least, ``v_p`` when ``name`` is a quantity
    of ``(q, p)``), the auxiliary arrays from Pinocchio (``reference``). The verdict
    (:mod:`phasescrew.compare.verdicts`) and the diagnosis's ``precision`` hypothesis both call this."""
    idx = np.asarray(idx, dtype=int)
    sub = {a: np.asarray(inputs[a])[idx] for a in STATE_ARRAYS}
    v_p = np.asarray(ref["v_p"])[idx] if "v_p" in ref else sub["v"]
    M = np.asarray(ref["mass_matrix"])[idx]
    sub["v"] = v_p if BY_NAME[name].arguments[1:2] == ("p",) else sub["v"]
    aux = _auxiliary(chain, reference, name, sub, {k: np.asarray(x)[idx] for k, x in ref.items()
                                                    if k in ("dM_dq", "forward_dynamics")}, v_p)
    return bound_coefficients(name, M, np.asarray(ref[name])[idx], sub, aux, rounding=rounding_model(chain, M, sub))
