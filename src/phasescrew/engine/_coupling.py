"""Mimic joints (``mimic=True``): the coupled chain as its uncoupled twin plus the coupling matrix ``S``.

A coupled mimic joint has no coordinate: ``q_m = a q_master + b``, ``v_m = a v_master``.
The engine computes on the *uncoupled* chain (every joint independent, the
mimic joints' own coordinates ``q_u``, ``v_u``) and maps with the coupling
matrix ``S`` (``v_u = S v``; the row of a mimic joint holds ``a`` in its
master's column, every other row is a unit row):

* configurations ``q_u = S_q q + b`` (the same map on angles and lengths);
* velocities and accelerations ``v_u = S v``, ``a_u = S a``;
* generalized forces and momenta ``tau = S^T tau_u``, matrices ``M = S^T M_u S``,
  ``C = S^T C_u S`` (``S`` is constant, so ``dM/dt = C + C^T`` carries over);
* the Jacobian ``J = J_u S``: the master's column gains ``a`` times the mimic's.

Energies and per-body quantities are those of the uncoupled chain at
``(q_u, v_u)``. ``S`` is never formed densely: the rows of the independent
joints are a gather, each mimic row one more term (a loop over the mimic
joints only).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._cache import per_chain

__all__ = ["coupling_of"]


class _Coupling:
    def __init__(self, chain) -> None:
        n = chain.n_joints
        joint_nq = [1 if chain.mimic_master[j] >= 0 else chain.joint_nq[j] for j in range(n)]
        joint_nv = [1 if chain.mimic_master[j] >= 0 else chain.joint_nv[j] for j in range(n)]
        q_index = [int(i) for i in np.cumsum([0] + joint_nq[:-1])]
        v_index = [int(i) for i in np.cumsum([0] + joint_nv[:-1])]
        nq_u, nv_u = int(sum(joint_nq)), int(sum(joint_nv))
        lower = np.full(nq_u, np.nan)
        upper = np.full(nq_u, np.nan)
        self.q_src = np.empty(nq_u, dtype=int)          # coupled index each uncoupled q reads
        self.v_src = np.empty(nv_u, dtype=int)
        self.q_mult = np.ones(nq_u)
        self.q_off = np.zeros(nq_u)
        self.v_mult = np.ones(nv_u)
        self.independent_u: list[int] = []               # uncoupled v indices of independent coordinates
        self.independent: list[int] = []                 # ... and their coupled indices
        self.mimics: list[tuple[int, int, float]] = []   # (uncoupled v index, coupled master v index, a)
        for j in range(n):
            m = chain.mimic_master[j]
            if m >= 0:
                a, b = chain.mimic_multiplier[j], chain.mimic_offset[j]
                self.q_src[q_index[j]] = chain.q_index[m]
                self.q_mult[q_index[j]], self.q_off[q_index[j]] = a, b
                self.v_src[v_index[j]] = chain.v_index[m]
                self.v_mult[v_index[j]] = a
                self.mimics.append((v_index[j], chain.v_index[m], a))
                continue
            for i in range(joint_nq[j]):
                self.q_src[q_index[j] + i] = chain.q_index[j] + i
                lower[q_index[j] + i] = chain.lower[chain.q_index[j] + i]
                upper[q_index[j] + i] = chain.upper[chain.q_index[j] + i]
            for i in range(joint_nv[j]):
                self.v_src[v_index[j] + i] = chain.v_index[j] + i
                self.independent_u.append(v_index[j] + i)
                self.independent.append(chain.v_index[j] + i)
        self.nv = chain.nv
        self.uncoupled = dataclasses.replace(
            chain, dof=nv_u, nq=nq_u, nv=nv_u, joint_nq=tuple(joint_nq), joint_nv=tuple(joint_nv),
            q_index=tuple(q_index), v_index=tuple(v_index), lower=lower, upper=upper,
            mimic_master=(-1,) * n, mimic_multiplier=(1.0,) * n, mimic_offset=(0.0,) * n)

    def q(self, q) -> np.ndarray:
        """``q_u = S_q q + b``, ``(..., nq) -> (..., nq_u)``."""
        return np.asarray(q, dtype=float)[..., self.q_src] * self.q_mult + self.q_off

    def v(self, v) -> np.ndarray:
        """``v_u = S v``, ``(..., nv) -> (..., nv_u)`` (also accelerations)."""
        return np.asarray(v, dtype=float)[..., self.v_src] * self.v_mult

    def force(self, x, axis: int = -1) -> np.ndarray:
        """``S^T x`` along ``axis``: ``(..., nv_u, ...) -> (..., nv, ...)`` (forces, momenta, rows of matrices)."""
        x = np.moveaxis(np.asarray(x, dtype=float), axis, -1)
        out = np.zeros(x.shape[:-1] + (self.nv,))
        out[..., self.independent] = x[..., self.independent_u]
        for i, m, a in self.mimics:
            out[..., m] += a * x[..., i]
        return np.moveaxis(out, -1, axis)

    def matrix(self, X) -> np.ndarray:
        """``S^T X S``, ``(..., nv_u, nv_u) -> (..., nv, nv)``."""
        return self.force(self.force(X, axis=-1), axis=-2)


@per_chain
def coupling_of(chain) -> _Coupling:
    """The cached :class:`_Coupling` of a chain with coupled mimic joints."""
    return _Coupling(chain)
