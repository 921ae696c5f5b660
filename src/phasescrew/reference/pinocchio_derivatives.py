"""Pinocchio's derivatives of the dynamics in phasescrew's conventions (issue 19), for :meth:`PinocchioReference.evaluate`.

The derivative quantities of the registry (:data:`~phasescrew.contract.quantities.DERIVATIVES`) come from

* ``dtau_dq``, ``dtau_dv``: ``computeRNEADerivatives(q, v, a)`` (Carpentier & Mansard, RSS 2018);
* ``dg_dq``: ``computeGeneralizedGravityDerivatives(q)``;
* ``dM_dq``: column ``j`` of ``M`` differentiated, ``dM[:, j, :] = dtau_dq(q, 0, e_j) - dg_dq(q)``
  (``tau(q, 0, a) = M(q) a + g(q)``, eq. 41), one RNEA-derivative call per coordinate;
* ``dFD_dq``, ``dFD_dv``, ``M_inv``: ``computeABADerivatives(q, v, tau)`` (Pinocchio fills only the upper
  triangle of ``M^-1``: symmetrised here); with coupled mimic joints, where the uncoupled model's ABA is not
  the coupled dynamics, the identity ``dFD/dq = -M_c^-1 S^T dtau/dq(q, S v, S a) S`` at ``a = FD``
  (same for ``v``) with Pinocchio's RNEA derivatives and ``M_c = S^T M S``;
* ``dpdot_dq`` (at fixed ``p``): Pinocchio has no algorithm (it would need second derivatives of RNEA,
  which its Python API does not give), so it is Pinocchio's own ``momentum_rate`` (the one reference
  path) differentiated along ``pinocchio.integrate(q, +-h S e_c)`` (the tangent space) by central
  differences extrapolated by Richardson (:func:`richardson`, steps ``Q_STEP / 2**l``, ``LEVELS``
  levels). Its precision is the registry's ``reference_precision``; the a-posteriori estimate of each
  call (the change of the last extrapolation) is returned as ``"dpdot_dq:precision"``;
* ``dpdot_dp`` (at fixed ``q``): composed from Pinocchio's algorithms (:func:`_dpdot_dp`: ``dp/dt`` is
  ``tau + (dM/dt) v - C v - g``, each term with an analytical derivative in ``v``), so no differences are
  needed; ``tests/reference`` checks it against Richardson differences of ``momentum_rate`` too.

Conventions (those of :mod:`.pinocchio`): Pinocchio's derivative matrices have rows in its velocity
(force) order and columns along its LOCAL tangent (``q (+) dq``, ``integrate``), which is phasescrew's
tangent once the velocity order is mapped by joint name and the free flyer's ``(v; omega)`` is permuted to
``(omega; v)``: ``X -> S^T X S`` (mimic coupling included); ``dM -> einsum(S, dM, S, S)``. Every value
is taken with free roots moved to the origin (as the reference's other dynamics: the local derivatives do
not depend on where the robot is).
"""

from __future__ import annotations

import numpy as np

from .metrics import natural_floor
from ..contract.quantities import BY_NAME, DERIVATIVE_NAMES

__all__ = ["derivative_values", "richardson", "from_pin_q", "stated_precision", "Q_STEP", "LEVELS"]

#: The first central-difference step along the tangent (rad or m) and the number of Richardson levels
#: (steps ``Q_STEP / 2**l``, ``l < LEVELS``; truncation error ``O(Q_STEP**(2 LEVELS))``).
Q_STEP = 0.01
LEVELS = 5
#: About how many bytes of arrays one evaluation of the differenced states may hold: the ``2 nv`` displaced
#: states of every derivative state are evaluated a piece at a time (``B 2 nv`` mass matrices at once would be
#: ``16 B nv**3`` bytes: 0.9 GB for 56 states of a 101-joint robot).
PIECE_BYTES = 64 * 2 ** 20


def richardson(central, h0: float | np.ndarray, levels: int):
    """Richardson extrapolation of central differences: ``(derivative, error estimate)``.

    ``central(h)`` returns ``(f(x + h) - f(x - h)) / (2 h)`` (any shape; ``h`` broadcasts against it).
    The table ``T[l, k] = (4**k T[l+1, k-1] - T[l, k-1]) / (4**k - 1)`` over steps ``h0 / 2**l`` removes
    the even powers of ``h`` from the error; the estimate is ``|T[0, L-1] - T[0, L-2]|`` (the change of the
    last extrapolation), an upper bound of the error when the table converges.
    """
    column = [central(h0 / 2.0 ** level) for level in range(levels)]
    previous = column[0]
    for k in range(1, levels):
        previous = column[0]
        column = [(4.0 ** k * column[i + 1] - column[i]) / (4.0 ** k - 1.0) for i in range(len(column) - 1)]
    best = column[0]
    return best, np.abs(best - previous)


def from_pin_q(ref, qp) -> np.ndarray:
    """Our ``q`` ``(..., nq)`` from Pinocchio's ``(..., model.nq)``: :meth:`.conventions.Conventions.from_pin_q`."""
    return ref.conventions.from_pin_q(qp)


def _coupling(ref) -> np.ndarray:
    """``S`` ``(model.nv, nv)``: ``pin_v = S v`` (a permutation matrix without mimic joints)."""
    return ref.to_pin_v(np.eye(ref.chain.nv)).T


def _square(x, nv) -> np.ndarray:
    """A copy of a Pinocchio matrix (it may be a view of ``data``) as ``(nv, nv)`` (1-dof results come back flat)."""
    return np.array(x, dtype=float).reshape(nv, nv)


def derivative_values(ref, want, q, v, a, tau, p, M) -> dict[str, np.ndarray]:
    """Each derivative quantity of ``want`` at the states (our arrays, ``M`` ours from the same pass).

    ``ref`` is the :class:`~phasescrew.reference.PinocchioReference`; ``q`` ``(B, nq)``, ``v, a, tau, p``
    ``(B, nv)``, ``M`` ``(B, nv, nv)``. Returns ``(B, nv, nv)`` arrays (``dM_dq`` ``(B, nv, nv, nv)``) and,
    for the differenced ones, ``"<name>:precision"``: the Richardson estimate divided by the quantity's
    error denominator (:func:`~phasescrew.reference.relative_errors`), the largest over the states.
    """
    want = [k for k in DERIVATIVE_NAMES if k in set(want)]
    if not want:
        return {}
    S = _coupling(ref)
    qt = ref._translated(ref.to_pin_q(q))
    need = set(want)
    raw = _pinocchio_derivatives(ref, need, S, qt, ref.to_pin_v(v), ref.to_pin_v(a), ref.to_pin_v(tau), tau, M)
    out = _in_our_coordinates(ref, need, S, raw, M)
    if "dpdot_dq" in need:
        out["dpdot_dq"], out["dpdot_dq:precision"] = _dpdot_dq(ref, qt, p, tau, M)
    if "dpdot_dp" in need:
        out["dpdot_dp"] = _dpdot_dp(ref, qt, p, M)
    return out


def _pinocchio_derivatives(ref, need: set, S: np.ndarray, qt, vp, ap, tp, tau, M) -> dict[str, np.ndarray]:
    """Pinocchio's derivatives at the states (its coordinates, ``qt`` translated), per state: RNEA's, the
    gravity's, ``dM/dq`` from RNEA at ``v = 0`` along each of our columns, ABA's (or, coupled, RNEA's at
    ``a = FD``)."""
    pin, m, d = ref.pin, ref.model, ref.data
    n, nvp = ref.chain.nv, m.nv
    B = qt.shape[0]
    raw: dict[str, np.ndarray] = {}
    rnea = bool(need & {"dtau_dq", "dtau_dv"})
    grav = bool(need & {"dg_dq", "dM_dq"})
    fd = bool(need & {"dFD_dq", "dFD_dv", "M_inv"})
    for k in ("dtau_dq", "dtau_dv", "dg_dq"):
        if k in need or (k == "dg_dq" and grav):
            raw[k] = np.empty((B, nvp, nvp))
    if "dM_dq" in need:
        raw["dM_dq"] = np.empty((B, nvp, n, nvp))          # [pin row, our column j of M, pin tangent]
    if fd:
        for k in ("dFD_dq", "dFD_dv", "M_inv"):
            raw[k] = np.empty((B, nvp, nvp))
    zero = np.zeros(nvp)
    if fd and ref.coupled:                                   # FD of the coupled dynamics, a_c = M_c^-1 (tau - S^T h)
        h = np.empty((B, nvp))
        for b in range(B):
            h[b] = pin.nonLinearEffects(m, d, qt[b], vp[b])
        a_fd = np.linalg.solve(M, (tau - h @ S)[..., None])[..., 0]
        a_fdp = ref.to_pin_v(a_fd)
    for b in range(B):
        x = qt[b]
        if rnea:
            dq, dv, _ = pin.computeRNEADerivatives(m, d, x, vp[b], ap[b])
            if "dtau_dq" in raw:
                raw["dtau_dq"][b] = _square(dq, nvp)
            if "dtau_dv" in raw:
                raw["dtau_dv"][b] = _square(dv, nvp)
        if grav:
            raw["dg_dq"][b] = _square(pin.computeGeneralizedGravityDerivatives(m, d, x), nvp)
        if "dM_dq" in raw:
            for j in range(n):                                # d/dq of tau(q, 0, S e_j) = M S e_j + g
                dq = _square(pin.computeRNEADerivatives(m, d, x, zero, S[:, j])[0], nvp)
                raw["dM_dq"][b, :, j, :] = dq - raw["dg_dq"][b]
        if fd and not ref.coupled:
            dq, dv, minv = pin.computeABADerivatives(m, d, x, vp[b], tp[b])
            raw["dFD_dq"][b], raw["dFD_dv"][b] = _square(dq, nvp), _square(dv, nvp)
            minv = _square(minv, nvp)
            raw["M_inv"][b] = np.triu(minv) + np.triu(minv, 1).T      # only the upper triangle is filled
        elif fd:
            dq, dv, _ = pin.computeRNEADerivatives(m, d, x, vp[b], a_fdp[b])
            raw["dFD_dq"][b], raw["dFD_dv"][b] = _square(dq, nvp), _square(dv, nvp)
    return raw


def _in_our_coordinates(ref, need: set, S: np.ndarray, raw: dict[str, np.ndarray], M) -> dict[str, np.ndarray]:
    """Pinocchio's derivatives in our coordinates: ``S^T X S`` (rows and columns), ``dM/dq`` on every axis; the
    coupled forward dynamics' derivatives ``-M^-1 S^T dtau S`` and ``M^-1`` from our ``M``."""
    fd = bool(need & {"dFD_dq", "dFD_dv", "M_inv"})
    out: dict[str, np.ndarray] = {}
    St = S.T
    for k in ("dtau_dq", "dtau_dv", "dg_dq"):
        if k in need:
            out[k] = St @ raw[k] @ S
    if "dM_dq" in need:
        out["dM_dq"] = np.einsum("ai,bajl,lk->bijk", S, raw["dM_dq"], S, optimize=True)
    if fd and not ref.coupled:
        for k in ("dFD_dq", "dFD_dv", "M_inv"):
            if k in need:
                out[k] = St @ raw[k] @ S       # S is a permutation here: rows are accelerations in v order
    elif fd:
        Minv = np.linalg.inv(M)
        Minv = 0.5 * (Minv + np.swapaxes(Minv, -1, -2))
        for k in ("dFD_dq", "dFD_dv"):
            if k in need:
                out[k] = -Minv @ (St @ raw[k] @ S)
        if "M_inv" in need:
            out["M_inv"] = Minv
    return out


def _relative(estimate, value, name: str, M) -> float:
    """The largest estimate over the states relative to the quantity's error denominator."""
    denom = max(float(np.max(np.abs(value))) if value.size else 0.0,
                natural_floor(name, float(np.max(np.abs(M)))))
    return float(np.max(estimate) / denom) if denom > 0 else 0.0


def _dpdot_dq(ref, qt, p, tau, M):
    """``d(dp/dt)/dq`` at fixed ``p``: Richardson on ``momentum_rate(integrate(q, +-h S e_c), p, tau)``."""
    pin, m = ref.pin, ref.model
    B, n = p.shape
    S = _coupling(ref)

    def central(h):
        qs = np.empty((B, n, 2, m.nq))
        for b in range(B):
            for c in range(n):
                qs[b, c, 0] = pin.integrate(m, qt[b], h * S[:, c])
                qs[b, c, 1] = pin.integrate(m, qt[b], -h * S[:, c])
        qs, taus, ps = from_pin_q(ref, qs.reshape(-1, m.nq)), np.repeat(tau, 2 * n, axis=0), np.repeat(p, 2 * n, axis=0)
        f = np.empty((B * 2 * n, n))
        step = max(1, PIECE_BYTES // (8 * 8 * max(1, m.nv) ** 2))   # the evaluation's nv x nv arrays, a piece at a time
        for lo in range(0, len(f), step):
            f[lo:lo + step] = ref.evaluate(qs[lo:lo + step], tau=taus[lo:lo + step], p=ps[lo:lo + step],
                                           quantities=("momentum_rate",))["momentum_rate"]
        f = f.reshape(B, n, 2, n)
        return np.swapaxes((f[:, :, 0] - f[:, :, 1]) / (2.0 * h), -1, -2)     # [b, row, column c]

    value, estimate = richardson(central, Q_STEP, LEVELS)
    return value, _relative(estimate, value, "dpdot_dq", M)


def _dpdot_dp(ref, qt, p, M):
    """``d(dp/dt)/dp`` at fixed ``q`` from Pinocchio's algorithms (no differences), ``(B, nv, nv)``.

    With ``v = M^-1 p``, ``dp/dt = tau + C(q, v)^T v - g = tau + (dM/dt) v - C v - g`` (eq. 48 and
    ``dM/dt = C + C^T``, eq. 39), and ``(dM/dt) v = (D_q tau(q, 0, v) - D_q g) v`` (eq. 41 differentiated), so

        d(dp/dt)/dv = C + C^T + (D_q tau(q, 0, v) - D_q g) - D_v tau(q, v, 0),   d(dp/dt)/dp = d(dp/dt)/dv M^-1,

    with Pinocchio's ``computeCoriolisMatrix``, ``computeRNEADerivatives`` and
    ``computeGeneralizedGravityDerivatives``; exact up to ``cond(M) eps`` like every solve.
    """
    pin, m, d = ref.pin, ref.model, ref.data
    B, n = p.shape
    nvp = m.nv
    S = _coupling(ref)
    v = np.linalg.solve(M, p[..., None])[..., 0]
    vp = ref.to_pin_v(v)
    zero = np.zeros(nvp)
    raw = np.empty((B, nvp, nvp))
    for b in range(B):
        x = qt[b]
        C = _square(pin.computeCoriolisMatrix(m, d, x, vp[b]), nvp)
        dg = _square(pin.computeGeneralizedGravityDerivatives(m, d, x), nvp)
        dq0 = _square(pin.computeRNEADerivatives(m, d, x, zero, vp[b])[0], nvp)
        dv0 = _square(pin.computeRNEADerivatives(m, d, x, vp[b], zero)[1], nvp)
        raw[b] = C + C.T + (dq0 - dg) - dv0
    dv = S.T @ raw @ S
    return np.linalg.solve(np.swapaxes(M, -1, -2), np.swapaxes(dv, -1, -2)).swapaxes(-1, -2)    # dv M^-1


def stated_precision(name: str) -> float | None:
    """The registry's ``reference_precision`` of ``name`` (``None``: Pinocchio's analytical derivative)."""
    return BY_NAME[name].reference_precision
