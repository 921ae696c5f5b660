"""Output transforms for importer bugs that no URDF edit spells: a scaled coordinate, a frozen joint, a Coriolis
matrix factorized otherwise or scaled.

Like those of :mod:`.predict` and :mod:`.transforms`, each wraps a predictor
(``transform.wrap(predictor, fit) -> predictor``):

* :class:`CoordinateScale`: joint coordinates scaled, ``q_true = k q`` (an axis used as written, not
  normalised: the joint turns ``|a|`` times its coordinate). Inputs ``q, v, a -> k q, k v, k a`` and
  ``tau, p -> tau / k, p / k``; on each joint axis of an output a covector (``force``, ``d_motion``: the
  registry's ``axes``) is multiplied by ``k``, a vector (``motion``, ``d_force``) divided by it:
  ``M -> K M K``, ``g -> K g``, ``FD -> K^-1 FD``, ``J -> J K``;
* :class:`Frozen`: one joint made fixed at its zero position (an importer that freezes it): Pinocchio on the
  model without it, its outputs embedded with zero rows and columns for the joint's coordinates;
* :class:`SameProduct`: a Coriolis matrix that is a valid factorization of the velocity terms other than
  Pinocchio's (``C v`` the same, ``C`` not): the prediction is the matrix closest to the implementation's with
  Pinocchio's product, ``C_ours - ((C_ours - C) v) v^T / |v|^2``, which is ``C_ours`` exactly when
  ``C_ours v = C v``;
* :class:`CoriolisScale`: ``C' = c C`` (``c`` fitted by least squares when ``None``).
"""

from __future__ import annotations

import numpy as np

from ..reference.pinocchio import PinocchioReference
from ..contract.quantities import BY_NAME, STATE_ARRAYS
from .predict import coordinate_index, dof_axes

__all__ = ["CoordinateScale", "Frozen", "SameProduct", "CoriolisScale"]

_COVECTOR = ("force", "d_motion")


class CoordinateScale:
    """Velocity coordinates scaled by ``k`` (``(nv,)``, 1 where unscaled), ``q`` through ``qk`` (``(nq,)``)."""

    key = ("coordinates", "scale")

    def __init__(self, k, qk) -> None:
        self.k = np.asarray(k, dtype=float)
        self.qk = np.asarray(qk, dtype=float)

    def wrap(self, predict, fit=None):
        k, qk = self.k, self.qk

        def scaled(inputs, names):
            x = {"q": inputs["q"] * qk, "v": inputs["v"] * k, "a": inputs["a"] * k, "tau": inputs["tau"] / k,
                 "p": inputs["p"] / k}
            out = predict(x, names)
            res = {}
            for n in names:
                y = out.get(n)
                if y is not None:
                    for ax, kind in zip(dof_axes(n), BY_NAME[n].axes):
                        shape = [1] * np.ndim(y)
                        shape[ax] = -1
                        y = y * np.reshape(k if kind in _COVECTOR else 1.0 / k, shape)
                res[n] = y
            return res
        return scaled


class Frozen:
    """One joint fixed at its zero position: the outputs of ``variant`` (the chain without it) with zeros in its
    coordinates' rows and columns."""

    key = ("frozen",)

    def __init__(self, chain, variant) -> None:
        self.chain, self.variant = chain, variant

    def wrap(self, predict=None, fit=None):
        chain, variant = self.chain, self.variant
        reference = PinocchioReference(variant)
        iv, iq = coordinate_index(variant, chain, "v"), coordinate_index(variant, chain, "q")

        def frozen(inputs, names):
            x = {k: np.asarray(inputs[k])[..., iq if k == "q" else iv] for k in STATE_ARRAYS}
            raw = reference.evaluate(x["q"], x["v"], x["a"], x["tau"], p=x["p"], quantities=tuple(names))
            out: dict[str, np.ndarray | None] = {}
            for n in names:
                y = raw.get(n)
                if y is None:
                    out[n] = None
                    continue
                for ax in dof_axes(n):
                    shape = list(np.shape(y))
                    shape[ax] = chain.nv
                    full = np.zeros(shape)
                    idx: list = [slice(None)] * len(shape)
                    idx[ax] = iv
                    full[tuple(idx)] = y
                    y = full
                out[n] = y
            return out
        return frozen


def _ours(fit, inputs, name):
    """The implementation's ``name`` at ``inputs`` when those are the fitted states (else ``None``)."""
    if fit is None or name not in fit["ours"]:
        return None
    given = fit["inputs"]
    if any(np.shape(given[k]) != np.shape(inputs[k]) or not np.array_equal(given[k], inputs[k]) for k in ("q", "v")):
        return None
    return np.asarray(fit["ours"][name], dtype=float)


class SameProduct:
    """The implementation's Coriolis matrix taken as any factorization with Pinocchio's ``C v`` (module docstring)."""

    key = ("coriolis",)

    def wrap(self, predict, fit=None):
        def product(inputs, names):
            out = dict(predict(inputs, names))
            if "coriolis_matrix" in names and out.get("coriolis_matrix") is not None:
                ours = _ours(fit, inputs, "coriolis_matrix")
                C, v = out["coriolis_matrix"], np.asarray(inputs["v"], dtype=float)
                if ours is None:
                    out["coriolis_matrix"] = None
                else:
                    vv = np.maximum(np.sum(v * v, axis=-1), 1e-300)[..., None, None]
                    out["coriolis_matrix"] = ours - ((ours - C) @ v[..., None]) @ v[..., None, :] / vv
            return out
        return product


class CoriolisScale:
    """``C' = c C`` (``c`` fitted from the implementation's ``C`` when ``None``)."""

    key = ("coriolis",)

    def __init__(self, c: float | None = None) -> None:
        self.c = c

    @staticmethod
    def estimate(predict, fit) -> float | None:
        ours = fit["ours"].get("coriolis_matrix")
        if ours is None:
            return None
        C = predict(fit["inputs"], ("coriolis_matrix",)).get("coriolis_matrix")
        cc = float(np.sum(C * C)) if C is not None else 0.0
        return float(np.sum(np.asarray(ours) * C) / cc) if cc > 0 else None

    def wrap(self, predict, fit=None):
        c = self.c if self.c is not None else self.estimate(predict, fit)

        def scaled(inputs, names):
            out = dict(predict(inputs, names))
            if "coriolis_matrix" in out and out["coriolis_matrix"] is not None:
                out["coriolis_matrix"] = None if c is None else c * out["coriolis_matrix"]
            return out
        return scaled
