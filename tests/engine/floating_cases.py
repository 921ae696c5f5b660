"""The coadjoint term of a free or planar joint's left-trivialised derivative (shared by the test modules of this
folder: test modules import this, never each other)."""

from __future__ import annotations

import numpy as np

from phasescrew.algebra import screw as sc

#: Each joint type's local motion columns X_c (w; v), constant in the child frame.
COLUMNS = {"planar": np.array([[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0]], float),
           "floating": np.eye(6)}


def coadjoint(chain, v, p):
    """``(ad*_{v_j} p_j)_c = sum_c' p_c' [v_j, X_c]_c'`` for the columns of each planar or floating joint."""
    out = np.zeros(chain.nv)
    for j, t in enumerate(chain.joint_types):
        if t not in COLUMNS or not chain.joint_nv[j]:
            continue
        X = COLUMNS[t]
        vi, k = chain.v_index[j], chain.joint_nv[j]
        twist = v[vi:vi + k] @ X                              # the joint's relative twist in its child frame
        for c in range(k):
            bracket = sc.bracket(twist, X[c])
            comps = np.linalg.lstsq(X.T, bracket, rcond=None)[0]   # [v_j, X_c] on the joint's columns
            assert np.allclose(X.T @ comps, bracket, atol=1e-12)  # se(2) and se(3) are closed under brackets
            out[vi + c] = p[vi:vi + k] @ comps
    return out
