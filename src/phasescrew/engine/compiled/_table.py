"""The compiled kernels' per-chain constants: one row per joint, derived from the numpy engine's model.

The numpy engine's :class:`~phasescrew.engine._model.ColumnModel` (:func:`~phasescrew.engine._model.model_of`, the internal API the two backends share) is the one
source of the frames, placements, motion columns and body inertias (see its
docstring); this module only repacks them per *joint* (the kernels loop over
joints, each with its ``joint_nv`` motion columns and one body), as plain
arrays that a single compilation of each kernel serves for every robot.

Joint model (the numpy engine's, per joint instead of per column)
    ``T_j = T_parent L_j J_j(q_j)`` with the constant placement
    ``L_j = (RL_j, pL_j)`` of the joint's frame in its parent joint's frame
    (in the world for a root) and the joint motion ``J_j``: ``Rz(alpha q)`` and
    ``beta q`` along ``z`` (SCREW: revolute, continuous, prismatic), ``Trans(x,
    y, 0) Rz(theta)`` (PLANAR), ``Trans(x, y, z) R(quat / |quat|)`` (FLOATING),
    ``R(quat / |quat|)`` (SPHERICAL).
    Every motion column ``X_c = (w; v)`` is constant in the child frame, so its
    world screw is ``s_c = Ad(T_j) X_c`` (eq. 26) and ``ds_c/dt = [V_j, s_c]``
    (eq. 39's brackets). The body (mass ``m``, first moment ``h_l = m c_l`` and
    rotational inertia ``I_l`` about the frame origin, in the frame's axes)
    rides on ``T_j``.

Reference points
    The numpy engine's: a root joint that is planar, floating (a free base) or
    spherical is its subtree's moving reference point (its current position), a 1-DoF
    root more than 1 m from the origin a constant one (its home position
    rounded to 2 m); positions below it are taken about that point (slot
    ``REF``), so nothing depends on where the robot is. Subtrees under a root
    near the origin use the world origin (``REF = -1``). A root's row holds
    the constant ``o_r`` (``OR``): the reference point of a fixed root, the
    home offset added to a moving root's position (zero within 1 m of the
    origin). The outputs defined at the world origin are moved back at the end.

Arrays (read-only)
    ``jint`` ``(n, 8)`` int64: TYPE, PARENT, QI, VI, NQ, NV, REF, MOVING_ROOT.
    ``jflt`` ``(n, 28)`` float64: RL row-major ``[0:9]``, pL ``[9:12]``, alpha
    ``[12]``, beta ``[13]``, mass ``[14]``, ``h_l`` ``[15:18]``, ``I_l`` packed
    ``(xx, yy, zz, xy, xz, yz)`` ``[18:24]``, the subtree's mass ``[24]``,
    a root's ``o_r`` ``[25:28]`` (zero in other rows).
    ``cols`` ``(nv, 6)`` the local columns ``X_c``; ``colj`` ``(nv,)`` the joint
    of each column; ``lam`` ``(nv,)`` each column's parent column (the previous
    column of its joint, else the last column of the parent joint, else -1):
    M's sparsity pattern is the tree ``lam`` (used by the LTDL factorisation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._cache import per_chain
from .._model import LOCAL_COLUMNS, model_of as numpy_model_of

__all__ = ["Table", "table_of", "work_size", "prefers_aba", "ABA_MEAN_SQUARED_DEPTH", "SCREW", "PLANAR", "FLOATING", "SPHERICAL"]

SCREW, PLANAR, FLOATING, SPHERICAL = 0, 1, 2, 3
TYPE, PARENT, QI, VI, NQ, NV, REF, MOVING_ROOT = range(8)
RL, PL, ALPHA, BETA, MASS, HL, IL, MC, OR = (slice(0, 9), slice(9, 12), 12, 13, 14, slice(15, 18), slice(18, 24), 24,
                                            slice(25, 28))
NINT, NFLT = 8, 28
_CODES = {"revolute": SCREW, "continuous": SCREW, "prismatic": SCREW, "planar": PLANAR, "floating": FLOATING,
          "spherical": SPHERICAL}
_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


@dataclass(frozen=True, eq=False)
class Table:
    """The joint table of one uncoupled chain (see the module docstring); arrays read-only."""

    name: str
    n: int                  # joints (bodies)
    nq: int
    nv: int
    n_refs: int             # reference points (moving roots, then fixed-base roots far from the origin)
    jint: np.ndarray
    jflt: np.ndarray
    cols: np.ndarray
    colj: np.ndarray
    lam: np.ndarray
    gravity: np.ndarray
    related_all: bool       # every pair of columns is ancestor-related (M and C have no structural zeros)
    aba: bool = False       # forward dynamics by the articulated-body algorithm (:func:`prefers_aba`)

    @property
    def arrays(self) -> tuple:
        """The arguments every kernel takes first."""
        return self.jint, self.jflt, self.cols, self.colj, self.lam, self.gravity


def _build(chain) -> Table:
    k = numpy_model_of(chain)
    n, nv = chain.n_joints, chain.nv
    jint = np.zeros((n, NINT), dtype=np.int64)
    jflt = np.zeros((n, NFLT))
    cols = np.zeros((nv, 6))
    colj = np.zeros(nv, dtype=np.int64)
    for j in range(n):
        c0, last, nvj = chain.column_index[j], int(k.joint_last[j]), chain.joint_nv[j]
        code = _CODES[chain.joint_types[j]]
        jint[j] = (code, chain.parents[j], chain.q_index[j], chain.v_index[j], chain.joint_nq[j], nvj,
                   k.col_ref[c0], int(code != SCREW and chain.parents[j] < 0))
        jflt[j, RL] = k.RLt[c0].T.reshape(9)
        jflt[j, PL] = k.pL[c0]
        jflt[j, ALPHA], jflt[j, BETA] = k.alpha[c0], k.beta[c0]
        jflt[j, MASS] = k.m[last]
        jflt[j, HL] = k.hl[last]
        jflt[j, IL] = [k.Il[last][a, b] for a, b in _SYM]
        jflt[j, MC] = k.mc_c[last, 0]
        if chain.parents[j] < 0 and k.col_ref[c0] >= 0:
            jflt[j, OR] = k.ref_home[:, k.col_ref[c0], 0]
        if code == SCREW:
            cols[c0] = (0.0, 0.0, k.alpha[c0], 0.0, 0.0, k.beta[c0])
        else:
            cols[c0:c0 + nvj] = LOCAL_COLUMNS[chain.joint_types[j]]
        colj[c0:c0 + nvj] = j
    lam = np.array(k.parents, dtype=np.int64).reshape(nv)
    depth_ok = all(lam[c] == c - 1 for c in range(nv))
    arrays = [jint, jflt, cols, colj, lam, np.array(chain.gravity, dtype=float).reshape(3)]
    for a in arrays:
        a.setflags(write=False)
    return Table(chain.name, n, chain.nq, nv, k.n_refs, jint, jflt, cols, colj, lam, arrays[-1], related_all=depth_ok,
                 aba=prefers_aba(lam))


#: The column depth (mean of ``depth_c^2``, :func:`prefers_aba`) from which the articulated-body algorithm
#: computes the forward dynamics faster than the RNEA bias, M and the LTDL solve (measured in the bench's
#: batched pairs, docs/performance.md: LTDL 0-6 % faster up to 30, 15 % on two ball joints; ABA 8-56 % faster
#: from 52 on).
ABA_MEAN_SQUARED_DEPTH = 40.0


def prefers_aba(lam) -> bool:
    """Whether the forward dynamics runs by ABA: ``sum_c depth_c^2 >= ABA_MEAN_SQUARED_DEPTH * nv``.

    ``depth_c`` is the number of columns from ``c`` to its root in the column tree ``lam`` (itself
    included): M's lower triangle holds ``sum_c depth_c`` entries and its LTDL factorisation costs about
    ``sum_c depth_c^2 / 2`` multiply-adds, while ABA costs a fixed amount per column (:func:`._passes.aba_pass`);
    the ratio of the two decides.
    """
    depth = np.zeros(len(lam), dtype=np.int64)
    for c, par in enumerate(lam):
        depth[c] = 1 + (depth[par] if par >= 0 else 0)
    return bool(len(lam) and float(np.sum(depth.astype(float) ** 2)) >= ABA_MEAN_SQUARED_DEPTH * len(lam))


def work_size(n: int, nv: int, dense: bool = True) -> int:
    """Doubles of one kernel workspace for ``n`` joints and ``nv`` columns (carved by :func:`._state.work`);
    ``dense=False``: without the ``nv x nv`` block ``M`` and the ``41 nv`` of the articulated-body algorithm
    (:func:`._state.aba_work`), for the kernels that never factor M."""
    return 63 * n + nv * (13 + (nv + 41 if dense else 0)) + 12


@per_chain
def table_of(chain) -> Table:
    """The cached :class:`Table` of an uncoupled chain (keyed weakly on the chain, like the numpy engine's model)."""
    return _build(chain)
