"""Where Pinocchio's conventions meet phasescrew's: the joint map and the conversions of arrays.

:class:`Conventions` is built once per :class:`~phasescrew.reference.PinocchioReference` from the chain
and Pinocchio's model of its URDF, and never changes. It holds:

* the joints matched **by name** (Pinocchio orders tree siblings by its own rule): ``joint_id``,
  Pinocchio's ``idx_q`` / ``idx_v`` of each of our joints (``pin_q``, ``pin_v``) and ``perm``, Pinocchio's
  velocity index of each of our coordinates;
* the coupling matrix ``S`` ``(model.nv, nv)`` of a chain with coupled mimic joints (``pin_v = S v``,
  ``pin_q = S q + offset``; ``None`` otherwise, where ``S`` is the permutation ``perm``);
* the conversions of arrays (``to_pin_q``, ``to_pin_v`` into Pinocchio's coordinates; ``from_pin_vec``,
  ``from_pin_mat``, ``from_pin_jacobian`` back into ours) and the home pose ``neutral``.

Per joint type: continuous joints are ``(cos, sin)`` in Pinocchio's ``q``, angles in ours; planar joints
``(x, y, cos, sin)`` there and ``(x, y, theta)`` here, with the same child-frame velocity
``(vx, vy, omega)``; floating joints share ``q`` (position, quaternion ``(qx, qy, qz, qw)``, normalised
here) and their velocities and forces are permutations, Pinocchio's ``(v; omega)`` / ``(f; n)`` and our
``(omega; v)`` / ``(n; f)``; spherical joints (``JointModelSpherical``) share ``q`` (the quaternion
``(qx, qy, qz, qw)``, normalised here) and ``v`` (the child-frame angular velocity). Pinocchio's spatial vectors are ``(linear; angular)``, ours
``(angular; linear)`` (:data:`SWAP`). A model that does not match the chain (other joint names, another
``nq`` for a joint type, another number of velocity coordinates) is a :class:`~phasescrew.errors.PinocchioError`.

The arrays are read-only; the object carries no Pinocchio data and computes no dynamics.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import PinocchioError
from ..model.record import QUATERNION_OFFSET, Chain

__all__ = ["Conventions", "SWAP", "PIN_NQ"]

#: Row order turning a Pinocchio spatial vector ``(linear; angular)`` into ours ``(angular; linear)``
#: (and back: the swap is its own inverse).
SWAP = np.r_[3:6, 0:3]

#: Pinocchio's ``nq`` of each of our joint types (mimic joints are 1-DoF in the uncoupled model).
PIN_NQ = {"revolute": 1, "prismatic": 1, "continuous": 2, "planar": 4, "floating": 7, "spherical": 4}


def _read_only(x: np.ndarray) -> np.ndarray:
    x.setflags(write=False)
    return x


@dataclass(frozen=True, eq=False)
class Conventions:
    """The joint map between a chain and Pinocchio's model of its URDF, and the conversions of arrays.

    Build it with :meth:`from_model`. ``nq``, ``nv`` below are the chain's (``chain.nq``, ``chain.nv``);
    ``pin_nq``, ``pin_nv`` Pinocchio's (``model.nq``, ``model.nv``: with coupled mimic joints Pinocchio's
    model is the uncoupled one: ``pin_nv`` is ``nv`` plus the number of mimic joints).

    Attributes
    ----------
    chain : Chain
        The chain (our conventions).
    pin_nq, pin_nv : int
        Pinocchio's ``model.nq`` and ``model.nv``.
    joint_id : numpy.ndarray
        ``(n_joints,)`` Pinocchio's joint id of each of our joints (matched by name).
    pin_q, pin_v : numpy.ndarray
        ``(n_joints,)`` Pinocchio's ``idx_q`` and ``idx_v`` of each of our joints.
    perm : numpy.ndarray
        ``(nv,)`` Pinocchio's velocity index of each of our independent coordinates (a floating joint's
        six are reordered from ``(v; omega)`` to ``(omega; v)``): ``pin_v[..., perm] = v`` without mimic joints.
    coupled : bool
        The chain couples mimic joints to their masters (``chain.has_mimic``).
    S : numpy.ndarray or None
        ``(pin_nv, nv)`` with ``pin_v = S v`` when ``coupled`` (the rows of the independent coordinates
        a permutation, a mimic joint's row its multiplier at its master's column); ``None`` otherwise.
    """

    chain: Chain
    pin_nq: int
    pin_nv: int
    joint_id: np.ndarray
    pin_q: np.ndarray
    pin_v: np.ndarray
    perm: np.ndarray
    coupled: bool
    S: np.ndarray | None = None

    @classmethod
    def from_model(cls, chain: Chain, model: Any) -> Conventions:
        """The conventions of ``chain`` and Pinocchio's ``model`` of its URDF.

        Parameters
        ----------
        chain : Chain
            The chain.
        model : object
            Pinocchio's model (``pinocchio.Model``) of the chain's URDF (uncoupled mimic joints; a free-flyer root
            ``root_joint`` for a chain loaded with ``floating_base=True``).

        Returns
        -------
        Conventions
            The joint map and the conversions.

        Raises
        ------
        PinocchioError
            Pinocchio's joint names differ from the chain's, its number of velocity coordinates is not
            ``chain.nv`` plus the number of mimic joints, or it models a joint with another ``nq`` than
            :data:`PIN_NQ` says for its type.
        """
        names = list(model.names)[1:]
        ours = set(chain.joint_names)
        n_mimic = sum(m >= 0 for m in chain.mimic_master)
        if set(names) != ours or model.nv != chain.nv + n_mimic:
            raise PinocchioError(f"robot {chain.name!r}: Pinocchio's joints {sorted(names)} differ from "
                                 f"phasescrew's {sorted(ours)}")
        joint_id = np.empty(chain.n_joints, dtype=int)
        pin_q = np.empty(chain.n_joints, dtype=int)
        pin_v = np.empty(chain.n_joints, dtype=int)
        perm = np.empty(chain.nv, dtype=int)
        for j, name in enumerate(chain.joint_names):
            jid = model.getJointId(name)
            joint_id[j] = jid
            pin_q[j], pin_v[j] = model.idx_qs[jid], model.idx_vs[jid]
            if chain.mimic_master[j] >= 0:
                continue
            if model.nqs[jid] != PIN_NQ[chain.joint_types[j]]:
                raise PinocchioError(f"robot {chain.name!r}: Pinocchio models joint {name!r} "
                                     f"({chain.joint_types[j]}) with nq = {model.nqs[jid]}")
            vi, nv, pv = chain.v_index[j], chain.joint_nv[j], pin_v[j]
            if chain.joint_types[j] == "floating":          # ours (omega; v), Pinocchio's (v; omega)
                perm[vi:vi + 6] = np.r_[pv + 3:pv + 6, pv:pv + 3]
            else:
                perm[vi:vi + nv] = np.arange(pv, pv + nv)
        conventions = cls(chain, int(model.nq), int(model.nv), _read_only(joint_id), _read_only(pin_q),
                          _read_only(pin_v), _read_only(perm), bool(chain.has_mimic))
        if not conventions.coupled:
            return conventions
        S = conventions.to_pin_v(np.eye(chain.nv)).T
        return dataclasses.replace(conventions, S=_read_only(S))

    # ------------------------------------------------------------------ into Pinocchio's coordinates
    def to_pin_q(self, q: ArrayLike) -> np.ndarray:
        """Our configurations as Pinocchio's.

        Continuous joints become ``(cos, sin)``, planar joints ``(x, y, cos, sin)``, quaternions are
        normalised, coupled mimic joints get ``multiplier * q_master + offset``.

        Parameters
        ----------
        q : array_like
            ``(..., nq)`` our configurations.

        Returns
        -------
        numpy.ndarray
            ``(..., pin_nq)`` Pinocchio's; every continuous joint's pair is unit-norm.
        """
        c = self.chain
        q = np.asarray(q, dtype=float)
        out = np.zeros(q.shape[:-1] + (self.pin_nq,))
        for j, t in enumerate(c.joint_types):
            iq, m = self.pin_q[j], c.mimic_master[j]
            if m >= 0:
                x = c.mimic_multiplier[j] * q[..., c.q_index[m]] + c.mimic_offset[j]
                if t == "continuous":
                    out[..., iq], out[..., iq + 1] = np.cos(x), np.sin(x)
                else:
                    out[..., iq] = x
                continue
            qi = c.q_index[j]
            if t == "continuous":
                out[..., iq] = np.cos(q[..., qi])
                out[..., iq + 1] = np.sin(q[..., qi])
            elif t == "planar":
                out[..., iq:iq + 2] = q[..., qi:qi + 2]
                out[..., iq + 2] = np.cos(q[..., qi + 2])
                out[..., iq + 3] = np.sin(q[..., qi + 2])
            elif t == "floating":
                out[..., iq:iq + 3] = q[..., qi:qi + 3]
                quat = q[..., qi + 3:qi + 7]
                out[..., iq + 3:iq + 7] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
            elif t == "spherical":
                quat = q[..., qi:qi + 4]
                out[..., iq:iq + 4] = quat / np.linalg.norm(quat, axis=-1, keepdims=True)
            else:
                out[..., iq] = q[..., qi]
        return out

    def from_pin_q(self, qp: ArrayLike) -> np.ndarray:
        """Pinocchio's configurations as ours: the inverse of :meth:`to_pin_q` on unit pairs and quaternions.

        Continuous joints ``(cos, sin) -> atan2``, planar ``(x, y, cos, sin) -> (x, y, theta)``, floating
        and spherical joints copied; coupled mimic joints have no coordinate of ours (their entries are not read).

        Parameters
        ----------
        qp : array_like
            ``(..., pin_nq)`` Pinocchio's configurations.

        Returns
        -------
        numpy.ndarray
            ``(..., nq)`` ours; ``to_pin_q(from_pin_q(x)) = x`` for unit pairs and quaternions.
        """
        c = self.chain
        qp = np.asarray(qp, dtype=float)
        out = np.zeros(qp.shape[:-1] + (c.nq,))
        for j, t in enumerate(c.joint_types):
            if c.mimic_master[j] >= 0:
                continue
            iq, qi = self.pin_q[j], c.q_index[j]
            if t == "continuous":
                out[..., qi] = np.arctan2(qp[..., iq + 1], qp[..., iq])
            elif t == "planar":
                out[..., qi:qi + 2] = qp[..., iq:iq + 2]
                out[..., qi + 2] = np.arctan2(qp[..., iq + 3], qp[..., iq + 2])
            elif t in ("floating", "spherical"):
                k = 7 if t == "floating" else 4
                out[..., qi:qi + k] = qp[..., iq:iq + k]
            else:
                out[..., qi] = qp[..., iq]
        return out

    def to_pin_v(self, v: ArrayLike) -> np.ndarray:
        """``S v``: our velocities (or accelerations, or torques of the independent joints) as Pinocchio's.

        Parameters
        ----------
        v : array_like
            ``(..., nv)`` in our coordinates.

        Returns
        -------
        numpy.ndarray
            ``(..., pin_nv)``: ``pin_v[..., perm] = v``, and each mimic joint's entry its multiplier times
            its master's velocity.
        """
        c = self.chain
        v = np.asarray(v, dtype=float)
        out = np.zeros(v.shape[:-1] + (self.pin_nv,))
        out[..., self.perm] = v
        for j, m in enumerate(c.mimic_master):
            if m >= 0:
                out[..., self.pin_v[j]] = c.mimic_multiplier[j] * v[..., c.v_index[m]]
        return out

    # ------------------------------------------------------------------ back into ours
    def from_pin_vec(self, x: ArrayLike) -> np.ndarray:
        """``S^T x``: a Pinocchio force (or, without mimic joints, velocity) vector in ours.

        Parameters
        ----------
        x : array_like
            ``(..., pin_nv)`` in Pinocchio's coordinates.

        Returns
        -------
        numpy.ndarray
            ``(..., nv)``; without mimic joints ``x[..., perm]``, so ``from_pin_vec(to_pin_v(v)) = v``.
        """
        x = np.asarray(x)
        return x @ self.S if self.S is not None else x[..., self.perm]

    def from_pin_mat(self, X: ArrayLike) -> np.ndarray:
        """``S^T X S``: a Pinocchio matrix (mass matrix, Coriolis matrix) in ours.

        Parameters
        ----------
        X : array_like
            ``(..., pin_nv, pin_nv)`` in Pinocchio's coordinates.

        Returns
        -------
        numpy.ndarray
            ``(..., nv, nv)``; ``v^T from_pin_mat(X) w = to_pin_v(v)^T X to_pin_v(w)``.
        """
        X = np.asarray(X)
        if self.S is not None:
            return np.swapaxes(self.S, 0, 1) @ X @ self.S
        return X[..., self.perm[:, None], self.perm[None, :]]

    def from_pin_jacobian(self, J: ArrayLike) -> np.ndarray:
        """``J S`` with rows swapped to ``(angular; linear)``: Pinocchio's world Jacobian in ours.

        Parameters
        ----------
        J : array_like
            ``(..., 6, pin_nv)``, rows ``(linear; angular)``.

        Returns
        -------
        numpy.ndarray
            ``(..., 6, nv)``, rows ``(angular; linear)``; ``from_pin_jacobian(J) v = (J to_pin_v(v))[SWAP]``.
        """
        J = np.asarray(J)[..., SWAP, :]
        return J @ self.S if self.S is not None else J[..., self.perm]

    def neutral(self) -> np.ndarray:
        """Our ``q`` of the home pose: zeros, unit quaternions ``(0, 0, 0, 1)`` on floating and spherical joints.

        Returns
        -------
        numpy.ndarray
            ``(nq,)``.
        """
        q = np.zeros(self.chain.nq)
        for j, t in enumerate(self.chain.joint_types):
            if t in QUATERNION_OFFSET and self.chain.mimic_master[j] < 0:
                q[self.chain.q_index[j] + QUATERNION_OFFSET[t] + 3] = 1.0
        return q
