"""What the derivative diagnosis predicts with: a model's values and derivatives, and the ways a derivative is
taken otherwise.

* :class:`DerivativeModel`: a predictor of values (:mod:`.predict`: Pinocchio on the robot, on a URDF
  variant, or wrapped by output transforms) and the derivatives of that model -- Pinocchio's analytical
  derivatives when the predictor is Pinocchio on a chain (``analytic``), else central differences of its
  values along the tangent (``integrate``) extrapolated by Richardson
  (:func:`phasescrew.reference.differences.differenced`), whose precision
  is :data:`DIFFERENCE_PRECISION`;
* :class:`Cause`: the value diagnosis' explanation of a failing value (a candidate of the catalogue), which
  the derivative diagnosis applies to the derivative reference (``propagated``);
* the free base's coordinates taken another way, on chosen axes of a derivative (:func:`base_order`,
  :func:`world_frame`): each axis transforms by its kind (:data:`~phasescrew.contract.quantities.AXIS_KINDS`);
* :func:`term_split` (the static, ``dM/dq . a`` and velocity terms of ``dtau_dq``, and of ``dFD_dq`` through
  ``-M^-1``) and :func:`forward_differences` (the differences an undeclared finite-difference implementation
  takes).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..model.record import Chain
from ..contract.quantities import BY_NAME
from ..reference.differences import differenced, differentiated, perturbed
from .predict import ReferencePredictor

__all__ = ["DerivativeModel", "Cause", "free_root", "base_order", "world_frame", "along", "term_split",
           "forward_differences", "residual", "DIFFERENCE_PRECISION", "differenced_quantity"]

#: The precision (relative to the quantity's scale) that those differences are trusted to: the derivative of
#: a model known only by its values (a URDF variant with output transforms, the implementation's own values)
#: explains within ``max(tolerance, DIFFERENCE_PRECISION)``. Measured against Pinocchio's analytical derivatives
#: on ur5, panda and a free-base solo12 (8 states, seed 0; dtau_dq, dtau_dv, dg_dq, dM_dq, dFD_dq, dFD_dv,
#: dpdot_dp): 8.5e-14 .. 7.0e-11 of the largest entry.
DIFFERENCE_PRECISION = 1e-8


def residual(ours, predicted, scale: float) -> float:
    """``max |ours - predicted| / scale`` (NaN as infinite; ``inf`` when the shapes differ or nothing is given)."""
    if predicted is None:
        return float("inf")
    ours, predicted = np.asarray(ours, dtype=float), np.asarray(predicted, dtype=float)
    if ours.shape != predicted.shape:
        return float("inf")
    dev = np.abs(ours - predicted)
    worst = float(np.max(np.where(np.isnan(dev), np.inf, dev))) if dev.size else 0.0
    return worst / scale if scale > 0 else (0.0 if worst == 0.0 else float("inf"))


def differenced_quantity(chain: Chain, values: Callable[[dict, tuple], dict], name: str, inputs: dict):
    """The derivative quantity ``name`` of a model known by its ``values(states, names)``: ``(value, estimate)``.

    ``M_inv`` is the inverse of the model's mass matrix (estimate 0); every other derivative is
    differenced from its value quantity (``dM_dq[..., i, j, k] = dM_ij/dq_k``).
    """
    if name == "M_inv":
        M = values(inputs, ("mass_matrix",))["mass_matrix"]
        return (None, None) if M is None else (np.linalg.inv(M), np.zeros_like(M))
    value, wrt = differentiated(name)

    def f(states):
        y = values(states, (value,))[value]
        if y is None:
            raise ValueError(f"the model gives no {value}")
        return y
    return differenced(chain, f, wrt, inputs)


class DerivativeModel:
    """A model's values and derivatives in the chain's joint order (module docstring).

    ``predict``: a predictor (``predict(inputs, names) -> {name: array or None}``); ``analytic``: it is
    Pinocchio on a chain (a :class:`~.predict.ReferencePredictor`), whose derivative quantities it evaluates
    itself; else they are differenced from its values (precision :data:`DIFFERENCE_PRECISION`).
    """

    def __init__(self, chain: Chain, predict=None, *, analytic: bool = True) -> None:
        self.chain = chain
        self.predict = predict if predict is not None else ReferencePredictor(chain, chain)
        self.analytic = bool(analytic)

    def values(self, inputs: dict, names) -> dict:
        return self.predict(inputs, tuple(names))

    def derivative(self, inputs: dict, name: str):
        """The derivative quantity ``name`` at ``inputs`` (``None`` when the model cannot give it)."""
        if self.analytic:
            return self.predict(inputs, (name,)).get(name)
        try:
            return differenced_quantity(self.chain, self.values, name, inputs)[0]
        except (ValueError, np.linalg.LinAlgError):
            return None

    def precision(self, tolerance: float) -> float:
        """Within what its derivatives are trusted: the tolerance, or :data:`DIFFERENCE_PRECISION` when differenced."""
        return float(tolerance) if self.analytic else max(float(tolerance), DIFFERENCE_PRECISION)


@dataclass(frozen=True)
class Cause:
    """The value diagnosis' explanation of a failing value: what the derivative diagnosis propagates.

    ``label``: ``"inertial_rotation [link2]"``; ``phrase``: what completes "agrees with Pinocchio once ...";
    ``explains``: the value quantities it explains; ``model``: builds its :class:`DerivativeModel`
    (a URDF variant is Pinocchio on that variant: analytic; output transforms: differenced).
    """

    label: str
    phrase: str
    explains: tuple
    model: Callable[[], DerivativeModel]


# --------------------------------------------------------------------------- the free base's coordinates

def free_root(chain: Chain) -> int | None:
    """The velocity index of a free root joint's 6 coordinates, or ``None``."""
    for j, t in enumerate(chain.joint_types):
        if t == "floating" and chain.parents[j] < 0 and chain.joint_nv[j] == 6:
            return int(chain.v_index[j])
    return None


def base_order(chain: Chain, X: np.ndarray, axes) -> np.ndarray:
    """``X`` with the free base's 6 coordinates in Pinocchio's ``(v; omega)`` order on the axes ``axes``."""
    vi = int(free_root(chain) or 0)
    order = np.arange(chain.nv)
    order[vi:vi + 6] = np.r_[vi + 3:vi + 6, vi:vi + 3]
    for ax in axes:
        X = np.take(X, order, axis=ax)
    return X


def _adjoint_inverse(chain: Chain, q) -> np.ndarray:
    """``(B, nv, nv)``: the identity with ``Ad(T^-1)`` on the free base's ``(omega; v)``: the body twist of a
    world-frame twist ``xi`` (``q (+) xi`` as ``exp(xi) T``)."""
    vi = int(free_root(chain) or 0)
    qi = next(chain.q_index[j] for j in range(len(chain.joint_names)) if chain.v_index[j] == vi
              and chain.joint_nv[j] == 6)
    q = np.asarray(q, dtype=float)
    quat = q[:, qi + 3:qi + 7] / np.linalg.norm(q[:, qi + 3:qi + 7], axis=1, keepdims=True)
    x, y, z, w = quat.T
    R = np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
                  np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
                  np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1)], -2)
    p = q[:, qi:qi + 3]
    hat = np.zeros((q.shape[0], 3, 3))
    hat[:, 0, 1], hat[:, 0, 2], hat[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    hat[:, 1, 0], hat[:, 2, 0], hat[:, 2, 1] = p[:, 2], -p[:, 1], p[:, 0]
    Rt = np.swapaxes(R, -1, -2)
    A = np.tile(np.eye(chain.nv), (q.shape[0], 1, 1))
    A[:, vi:vi + 3, vi:vi + 3], A[:, vi + 3:vi + 6, vi + 3:vi + 6] = Rt, Rt
    A[:, vi + 3:vi + 6, vi:vi + 3] = -Rt @ hat
    A[:, vi:vi + 3, vi + 3:vi + 6] = 0.0
    return A


def along(X: np.ndarray, ax: int, L: np.ndarray) -> np.ndarray:
    """``L`` applied along axis ``ax`` of ``X`` (``(B, ...)``): ``out[..., i, ...] = sum_j L[b, i, j] X[..., j, ...]``."""
    Xm = np.moveaxis(np.asarray(X, dtype=float), ax, -1)
    shape = Xm.shape
    Y = Xm.reshape(shape[0], -1, shape[-1]) @ np.swapaxes(L, -1, -2)
    return np.moveaxis(Y.reshape(shape), -1, ax)


def world_frame(chain: Chain, name: str, X: np.ndarray, q, axes) -> np.ndarray:
    """``X`` with the free base's coordinates taken along the world-frame twist on the axes ``axes``.

    With ``v = A xi`` (``A = Ad(T^-1)``, :func:`_adjoint_inverse`), a covector axis (``force``, ``d_motion``)
    transforms by ``A^T``, a vector axis (``motion``, ``d_force``) by ``A^-1`` (the registry's ``axes``).
    """
    A = _adjoint_inverse(chain, q)
    At, Ainv = np.swapaxes(A, -1, -2), np.linalg.inv(A)
    kinds = BY_NAME[name].axes
    for ax in axes:
        X = along(X, ax, At if kinds[ax - 1] in ("force", "d_motion") else Ainv)
    return X


# --------------------------------------------------------------------------- terms and differences

def term_split(model: DerivativeModel, name: str, inputs: dict) -> dict:
    """``dtau_dq`` (or ``dFD_dq``) of ``model`` split into its terms: hypothesis id -> (words, term).

    ``dtau/dq = dg/dq + dM/dq . a + (velocity terms D_q tau(q, v, 0) - dg/dq)``; for ``dFD_dq``, at ``a = FD``
    and through ``-M^-1`` (``dFD/dq = -M^-1 dtau/dq``).
    """
    x = dict(inputs)
    if name == "dFD_dq":
        x["a"] = model.values(inputs, ("forward_dynamics",))["forward_dynamics"]
    static = model.derivative(x, "dg_dq")
    dM = model.derivative(x, "dM_dq")
    full = model.derivative(x, "dtau_dq")
    if static is None or dM is None or full is None:
        return {}
    dMa = np.einsum("bijk,bj->bik", dM, x["a"])
    terms = {"dropped_gravity_term": ("static dg/dq", static), "dropped_dM_dq_term": ("dM/dq . a", dMa),
             "dropped_velocity_terms": ("velocity terms D_q tau(q, v, 0) - dg/dq", full - static - dMa)}
    if name == "dFD_dq":
        Minv = model.derivative(inputs, "M_inv")
        if Minv is None:
            return {}
        terms = {k: (what, -Minv @ t) for k, (what, t) in terms.items()}
    return terms


def forward_differences(model: DerivativeModel, name: str, inputs: dict, h: float, scheme: str):
    """The derivative an implementation differencing ``model``'s value with step ``h`` returns (``None`` for
    ``M_inv``): ``forward`` ``(f(x + h e_c) - f(x)) / h`` or ``central``, along the tangent for ``q``."""
    spec = BY_NAME[name]
    if spec.derivative_of is None:
        return None
    value, wrt = differentiated(name)
    chain = model.chain
    B, n = inputs["q"].shape[0], chain.nv
    y = model.values(perturbed(chain, inputs, wrt, h), (value,))[value]
    if y is None:
        return None
    y = np.asarray(y, dtype=float).reshape((2, n, B) + np.shape(y)[1:])
    if scheme == "forward":
        base = np.asarray(model.values(inputs, (value,))[value], dtype=float)
        d = (y[0] - base[None]) / h
    else:
        d = (y[0] - y[1]) / (2.0 * h)
    return np.moveaxis(d, 0, -1)
