"""Helpers of the printed forms: the generic matrix exponential and the paper's sum ranges."""

from __future__ import annotations

import math

import numpy as np

from ...model.record import Chain


def expm(A) -> np.ndarray:
    """Matrix exponential of ``(..., k, k)`` matrices: scaling and squaring of the Taylor series.

    Generic (no Rodrigues formula), so that ``e^{theta ad(s)}`` in eqs. 26 and 32 is
    evaluated as printed. Relative accuracy about 1e-15 times the norm.
    """
    A = np.asarray(A, dtype=float)
    norm = float(np.max(np.sum(np.abs(A), axis=-2))) if A.size else 0.0
    s = max(0, int(math.ceil(math.log2(norm / 0.125)))) if norm > 0.125 else 0
    X = A / 2.0**s
    eye = np.broadcast_to(np.eye(A.shape[-1]), A.shape)
    E = eye.copy()
    term = eye.copy()
    for k in range(1, 19):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def _strict_ancestors(chain: Chain, j: int) -> list[int]:
    """Ancestors of joint j, proximal first (parents have lower indices)."""
    return [i for i in range(j) if chain.ancestor_mask[i, j]]


def _sum_mask(chain: Chain, mode: str) -> np.ndarray:
    """``(dof, dof)`` mask ``[i, j]``: does the paper's ``sum_{j=i}^n`` include j?

    ``"descendants"``: j is i or below i in the tree (the serial chain's j >= i);
    ``"index"``: j >= i by joint index (the print read literally on a tree).
    """
    if mode == "descendants":
        return np.array(chain.ancestor_mask, dtype=float)
    if mode == "index":
        return np.triu(np.ones((chain.dof, chain.dof)))
    raise ValueError(f"unknown sum mode {mode!r}")


def _twist_mask(chain: Chain, mode: str) -> np.ndarray:
    """``[k, j]``: does ``V_j = sum_k s_k thetadot_k`` (eq. 27) include k?

    ``"ancestors"``: k is j or an ancestor of j; ``"index"``: k <= j by index.
    """
    if mode == "ancestors":
        return np.array(chain.ancestor_mask, dtype=float)
    if mode == "index":
        return np.triu(np.ones((chain.dof, chain.dof)))
    raise ValueError(f"unknown twist mode {mode!r}")


def _ein(spec, *ops):
    return np.einsum(spec, *ops)
