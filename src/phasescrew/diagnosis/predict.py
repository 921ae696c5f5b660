"""Predictions: what an implementation would return if a hypothesis were true.

A *predictor* is a callable ``predict(inputs, names) -> {name: array or None}``
on a batch of states ``inputs = {"q", "v", "a", "tau", "p"}`` (each
``(B, dof)``, the original chain's joint order), giving the value of each
quantity of ``names`` (``None`` when it cannot be computed, e.g. a singular
mass matrix on the momentum side).

* :class:`ReferencePredictor` is Pinocchio on a chain or a URDF variant of it,
  through the one reference path :meth:`phasescrew.reference.PinocchioReference.evaluate`,
  its outputs mapped back to the original joint order by joint name.
* The output transforms wrap a predictor (``transform.wrap(predictor, fit)``):
  :class:`Coordinates` (joint coordinates negated, ``D = diag(+-1)``, or
  permuted, in the inputs and/or the outputs), :class:`Armature` (``M + A``,
  ``A = diag(a)``), :class:`EnergyOffset` (``E_p + c``) and :class:`Float32`
  (inputs and outputs rounded to single precision). Parameters left ``None``
  are estimated from the implementation's values by least squares
  (``fit``: the implementation's values and the states).
"""

from __future__ import annotations

import numpy as np

from ..reference.pinocchio import PinocchioReference
from ..contract.quantities import BY_NAME, HAMILTONIAN, STATE_ARRAYS

__all__ = ["ReferencePredictor", "Coordinates", "Armature", "EnergyOffset", "dof_axes", "map_joints",
           "coordinate_joints", "single_joints", "free_coordinates", "coordinate_index"]


def coordinate_joints(chain) -> np.ndarray:
    """``(nv,)``: the index (in ``chain.joint_names``) of the joint each velocity coordinate belongs to."""
    out = np.empty(chain.dof, dtype=int)
    for j, (i, n) in enumerate(zip(chain.v_index, chain.joint_nv)):
        out[i:i + n] = j
    return out


def single_joints(chain) -> list[int]:
    """The joints of one velocity coordinate (1-DoF), in chain order: those the coordinate maps act on."""
    return [j for j, n in enumerate(chain.joint_nv) if n == 1]


def free_coordinates(chain) -> np.ndarray:
    """``(nv,)`` bool: the velocity coordinates of multi-DoF joints (the free base's 6), never negated or permuted."""
    owner = coordinate_joints(chain)
    return np.array([chain.joint_nv[j] != 1 for j in owner], dtype=bool)


def coordinate_index(chain, other, kind: str = "v") -> np.ndarray:
    """Per coordinate of ``chain`` (``kind`` "v": velocity, "q": configuration), its position in ``other``.

    ``other``: a chain with the same joints (a variant, possibly in
    another joint order), matched by joint name, each joint's slice kept
    whole.
    """
    start, size = (("v_index", "joint_nv") if kind == "v" else ("q_index", "joint_nq"))
    out: list = []
    for n in chain.joint_names:
        j = other.index(n)
        i0 = getattr(other, start)[j]
        out.extend(range(i0, i0 + getattr(other, size)[j]))
    return np.array(out, dtype=int)


def dof_axes(name: str) -> tuple[int, ...]:
    """The axes of one batched value of ``name`` that run over the joints (negative, from the end)."""
    shape = BY_NAME[name].shape
    return tuple(i - len(shape) for i, s in enumerate(shape) if s == "dof")


def map_joints(name: str, x, index=None, sign=None):
    """``x`` with every joint axis mapped: ``out[..., i] = sign[i] * x[..., index[i]]``."""
    if x is None:
        return None
    x = np.asarray(x)
    for ax in dof_axes(name):
        if index is not None:
            x = np.take(x, index, axis=ax)
        if sign is not None:
            shape = [1] * x.ndim
            shape[ax] = -1
            x = x * np.reshape(sign, shape)
    return x


def _key(inputs: dict, names) -> tuple:
    return (tuple(sorted(names)),) + tuple(hash(np.ascontiguousarray(inputs[k]).tobytes()) for k in STATE_ARRAYS)


class ReferencePredictor:
    """Pinocchio's values on ``variant`` (a chain or a URDF variant of ``chain``), in ``chain``'s joint order.

    The joints are matched by name, each joint's coordinates as one slice
    (a free base's 7 ``q`` / 6 ``v`` coordinates move together).

    ``seed``: values already known at some inputs, ``(inputs, {name: array})``
    (the validation's reference values), returned without evaluating again.
    """

    def __init__(self, chain, variant, *, seed=None, frames=None) -> None:
        self.reference = PinocchioReference(variant)
        self.index = coordinate_index(chain, variant, "v")
        self.inverse = np.argsort(self.index)
        self.inverse_q = np.argsort(coordinate_index(chain, variant, "q"))
        self.identity = bool(np.all(self.index == np.arange(chain.dof))
                             and np.all(self.inverse_q == np.arange(chain.nq)))
        self.cache: dict = {}
        self.seed = seed
        # the frame set of the frame-level quantities, for inputs that do not carry it (a transform's new inputs)
        self.frames = frames if frames is not None else (seed[0].get("frames") if seed is not None else None)

    def __call__(self, inputs: dict, names) -> dict:
        names = tuple(names)
        if self.seed is not None:
            known_inputs, known = self.seed
            if all(n in known for n in names) and all(inputs[k] is known_inputs[k] for k in STATE_ARRAYS):
                return {n: known[n] for n in names}
        key = _key(inputs, names)
        if key not in self.cache:
            if len(self.cache) > 64:
                self.cache.clear()
            self.cache[key] = self._evaluate(inputs, names)
        return self.cache[key]

    def _evaluate(self, inputs: dict, names) -> dict:
        x = {k: (inputs[k] if self.identity else inputs[k][..., self.inverse_q if k == "q" else self.inverse])
             for k in STATE_ARRAYS}
        try:
            raw = self.reference.evaluate(x["q"], x["v"], x["a"], x["tau"], p=x["p"], quantities=names,
                                          frames=inputs.get("frames", self.frames))
        except np.linalg.LinAlgError:            # this variant's M is singular: no momentum side
            direct = tuple(n for n in names if n not in HAMILTONIAN)
            raw = self.reference.evaluate(x["q"], x["v"], x["a"], x["tau"], p=x["p"], quantities=direct,
                                          frames=inputs.get("frames", self.frames))
        return {n: (raw[n] if self.identity or n not in raw else map_joints(n, raw[n], self.index))
                for n in names if n in raw} | {n: None for n in names if n not in raw}


class Coordinates:
    """Joint coordinates negated (``sign``, ``D = diag(+-1)``) or permuted (``perm``) between model and caller.

    With ``D``: the implementation's model is the reference's in coordinates
    ``D q`` (``q_too``: the axis reversed in the kinematics too) or with
    only the velocity coordinate reversed (``q_too=False``: the motion
    subspace negated, the placement kept), so every rate and force input is
    multiplied by ``D`` and every joint axis of the outputs too::

        M -> D M D,  g -> D g,  tau(q, v, a) -> D tau(q, D v, D a),  J -> J D, ...

    With ``perm`` (``sigma``): the implementation writes joint ``sigma[i]``'s
    value at position ``i`` (``out[..., i] = ref[..., sigma[i]]``); with
    ``inputs_too`` it also reads input position ``i`` as joint ``sigma[i]``
    (``q`` through ``qperm``, the same permutation of the configuration
    coordinates; ``perm`` itself when ``q`` has one coordinate per joint).

    ``sign`` and ``perm`` run over the velocity coordinates; on a free base
    the catalogue builds them with the free joint's 6 coordinates kept
    (``+1``, in place): only 1-DoF joints' coordinates are negated or
    permuted, and ``q_too`` is for chains of 1-DoF joints only.
    """

    def __init__(self, *, sign=None, perm=None, q_too: bool = False, inputs_too: bool = True, qperm=None) -> None:
        self.sign = None if sign is None else np.asarray(sign, dtype=float)
        self.perm = None if perm is None else np.asarray(perm, dtype=int)
        self.qperm = self.perm if qperm is None else np.asarray(qperm, dtype=int)
        self.q_too, self.inputs_too = q_too, inputs_too
        self.key = ("coordinates", "sign" if sign is not None else "perm")

    def wrap(self, predict, fit=None):
        sign, perm = self.sign, self.perm
        inv = None if perm is None else np.argsort(perm)
        inv_q = None if perm is None or self.qperm is None else np.argsort(self.qperm)

        def mapped(inputs, names):
            x = {}
            for k in STATE_ARRAYS:
                v = inputs[k]
                if self.inputs_too and perm is not None:
                    v = v[..., inv_q if k == "q" else inv]
                if sign is not None and (k != "q" or self.q_too):
                    v = v * sign
                x[k] = v
            out = predict(x, names)
            return {n: map_joints(n, out[n], perm, sign) for n in names}
        return mapped


class Armature:
    """A rotor inertia ``A = diag(a)`` added to the mass matrix: ``M' = M + A`` (``a`` estimated when ``None``).

    ``C`` and ``g`` unchanged; ``tau' = tau + A a``, ``FD' = (M + A)^-1 (tau - h)``,
    ``E_k' = E_k + a . v^2 / 2``, ``p' = p + A v``; the momentum side solves
    ``(M + A) v' = p``: ``dH/dp = v'``, ``dH/dq = g - C(q, v')^T v'``,
    ``H = p . v' / 2 + E_p``. Estimate, per joint: the mean of
    ``M_ours,jj - M_jj`` (or least squares of ``tau_ours - tau`` on ``a``).
    ``mask``: the coordinates that may carry one (the catalogue's: the 1-DoF
    joints' -- a free base's 6 coordinates get none); the estimate is zero
    elsewhere.
    """

    key = ("armature",)

    def __init__(self, a=None, mask=None) -> None:
        self.a = None if a is None else np.asarray(a, dtype=float)
        self.mask = None if mask is None else np.asarray(mask, dtype=float)

    @classmethod
    def estimate(cls, predict, fit, mask=None) -> np.ndarray | None:
        a = cls._estimate(predict, fit)
        return a if a is None or mask is None else a * mask

    @staticmethod
    def _estimate(predict, fit) -> np.ndarray | None:
        ours, inputs = fit["ours"], fit["inputs"]
        base = predict(inputs, ("mass_matrix", "inverse_dynamics") if "inverse_dynamics" in ours
                       else ("mass_matrix",))
        if "mass_matrix" in ours:
            d = np.diagonal(ours["mass_matrix"] - base["mass_matrix"], axis1=-2, axis2=-1)
            return np.mean(d, axis=0)
        if "inverse_dynamics" in ours and base.get("inverse_dynamics") is not None:
            a = inputs["a"]
            return np.sum((ours["inverse_dynamics"] - base["inverse_dynamics"]) * a, axis=0) / np.sum(a * a, axis=0)
        return None

    def wrap(self, predict, fit=None):
        a = self.a if self.a is not None else self.estimate(predict, fit, self.mask)
        if a is None:
            return lambda inputs, names: {n: None for n in names}

        def armed(inputs, names):
            want = set(names)
            need = set(names) | {"mass_matrix"}
            if want & {"forward_dynamics"}:
                need.add("bias_force")
            if want & set(HAMILTONIAN):
                need |= {"gravity_torque", "potential_energy"}
            base = predict(inputs, tuple(sorted(need)))
            M = base["mass_matrix"] + np.diag(a)
            out = {}
            v_p = None
            if want & set(HAMILTONIAN):
                v_p = np.linalg.solve(M, inputs["p"][..., None])[..., 0]
                if want & {"dH_dq", "momentum_rate"}:
                    C2 = predict({**inputs, "v": v_p}, ("coriolis_matrix",))["coriolis_matrix"]
                    dq = base["gravity_torque"] - (np.swapaxes(C2, -1, -2) @ v_p[..., None])[..., 0]
            for n in names:
                x = base.get(n)
                if n == "mass_matrix":
                    x = M
                elif n == "inverse_dynamics":
                    x = x + a * inputs["a"]
                elif n == "forward_dynamics":
                    x = np.linalg.solve(M, (inputs["tau"] - base["bias_force"])[..., None])[..., 0]
                elif n == "kinetic_energy":
                    x = x + 0.5 * np.sum(a * inputs["v"] ** 2, axis=-1)
                elif n == "momentum":
                    x = x + a * inputs["v"]
                elif n == "dH_dp":
                    x = v_p
                elif n == "dH_dq":
                    x = dq
                elif n == "momentum_rate":
                    x = inputs["tau"] - dq
                elif n == "hamiltonian":
                    x = 0.5 * np.sum(inputs["p"] * v_p, axis=-1) + base["potential_energy"]
                out[n] = x
            return out
        return armed


class EnergyOffset:
    """The potential energy's zero moved: ``E_p' = E_p + c``, ``H' = H + c`` (``c`` estimated when ``None``)."""

    key = ("energy_zero",)

    def __init__(self, c=None) -> None:
        self.c = c

    @staticmethod
    def estimate(predict, fit) -> float | None:
        ours, inputs = fit["ours"], fit["inputs"]
        for n in ("potential_energy", "hamiltonian"):
            if n in ours:
                base = predict(inputs, (n,))[n]
                if base is not None:
                    return float(np.mean(ours[n] - base))
        return None

    def wrap(self, predict, fit=None):
        c = self.c if self.c is not None else self.estimate(predict, fit)

        def shifted(inputs, names):
            out = dict(predict(inputs, names))
            for n in ("potential_energy", "hamiltonian"):
                if n in out and out[n] is not None:
                    out[n] = None if c is None else out[n] + c
            return out
        return shifted
