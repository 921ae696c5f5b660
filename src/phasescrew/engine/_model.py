"""Per-chain constants of the numpy engine, computed once per :class:`~phasescrew.Chain` and cached.

Motion columns
    The engine works on the chain's *motion columns* (``Chain.home_screws``,
    ``n`` of them): one per 1-DoF joint, three per planar joint, six per
    floating joint, three per spherical joint. The columns of a multi-DoF joint form a virtual chain
    (column ``c`` hangs from column ``c - 1`` of the same joint, the first
    from the last column of the parent joint); every column of a joint
    shares the joint's frame, and only the joint's last column carries the
    body (the others are massless). With the column's world screw
    ``s_c = Ad(T_j) X_c`` and the body twist ``V_j`` in every column of the
    joint (``ds_c/dt = [V_j, s_c]``: columns are constant in the child frame),
    the sums over descendants of eqs. 34-41 and 47-48 are the same sums over
    the virtual chain. A chain of 1-DoF joints has one column per joint and
    exactly the arrays (and floating-point operations) it had before
    multi-DoF joints existed.

Frames
    Each column ``c`` gets a constant home frame ``H_c = (A_c, x_c)``. For a
    1-DoF joint it is derived from the home screw, its z axis along the
    joint's axis (``A_c`` a rotation, ``x_c`` a point on the axis), so that
    the current frame is ``T_c = T_parent L_c Mz(q_c)`` with the constant
    ``L_c = H_parent^-1 H_c`` and ``Mz`` the screw motion of rotation rate
    ``alpha_c`` and translation rate ``beta_c`` along ``e_z``. For a planar,
    floating or spherical joint ``H`` is ``Chain.joint_frames[j]`` and
    ``T_j = T_parent L_j J(q_j)`` with ``J = Trans(x, y, 0) Rz(theta)``,
    ``Trans(x, y, z) R(quat / |quat|)`` or ``R(quat / |quat|)``. Body inertias are stored in the
    frame of the joint's last column (:func:`_move_inertia`). Positions
    (``x_c``, ``L`` of a root) are about the column's reference point (below).

Reference points
    Positions are taken about a point that sits with the robot, so that
    nothing depends on where the robot is. A root joint that is planar,
    floating (the free base) or spherical is its own subtree's *moving* reference point
    ``o`` (its current position: ``o_r`` plus its current position about
    ``o_r``); a 1-DoF root joint more than 1 m from the origin (a fixed-base
    robot far away) has the *constant* reference point ``o_r``, its home
    position rounded to 2 m (``Chain.reference_points``). The home frames,
    screws and inertias of such a subtree come from the chain's data about
    ``o_r`` (``Chain.home_screws_ref``, ``joint_frames_ref``,
    ``first_moments_ref``, ``rotational_inertias_ref``), which the loader
    composes without the root's large translation: about the origin an
    inertia ``~ m R^2`` carries ``m R^2 eps`` of rounding, and M had lost
    ``2e-15 (R / L)^2`` of its scale (9e-10 at 1 km, 1e-5 at 100 km). Every
    column of a subtree with a reference point has ``col_ref`` (moving roots
    first, then the constant ones); the kernels keep the points in ``W.O``
    ``(3, n_refs, B)``, and the outputs defined at the world origin
    (Jacobian, link twists and co-screws, inertias, poses, potential energy,
    total momentum) are moved back at the end: a screw ``(w; v)`` about ``o``
    is ``(w; v + o x w)`` at the origin, a co-screw ``(n; f)`` is ``(n + o x f;
    f)``. Columns under a root within 1 m of the origin keep the world origin
    (``col_ref = -1``) and the chain's world data, with the operations they
    had before reference points existed.

Armature
    ``armature`` ``(n, 1)``: each column's joint's ``Chain.armature`` (None when the chain has none); the
    kernels add it to M's diagonal, ``a`` to ``tau``, ``v`` to ``p`` and ``1/2 a v^2`` to ``E_k``
    (:mod:`phasescrew.model.record`, "Armature").

Per joint, everything the kernels need is derivable from the Chain: the
placement in the parent frame (``L``), the joint type, the motion columns in
the child frame and the body inertia. The cache is keyed weakly on the chain,
so it lives as long as the chain does.

Internal API (shared by the numpy engine and the compiled backend, whose
joint table :mod:`phasescrew.engine.compiled._table` is repacked from it):
:func:`model_of` (the cached :class:`ColumnModel` of an uncoupled chain; its
attributes are the arrays described above), :data:`PLANAR_COLUMNS`,
:data:`FLOATING_COLUMNS` and :data:`SPHERICAL_COLUMNS` (:data:`LOCAL_COLUMNS` by joint type). Changing an attribute's meaning changes both
backends; the cross-check tests (``tests/engine/compiled/test_compiled_cross_check.py``) hold them equal.
"""

from __future__ import annotations

import functools

import numpy as np

from ._cache import per_chain

__all__ = ["model_of", "ColumnModel", "PLANAR_COLUMNS", "FLOATING_COLUMNS", "SPHERICAL_COLUMNS", "LOCAL_COLUMNS"]


def _cross3(a, b) -> np.ndarray:
    """``a x b`` of two 3-vectors, the same floating-point operations as ``np.cross`` without its overhead."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def _joint_frame(s: np.ndarray):
    w, v = s[:3], s[3:]
    alpha = float(np.sqrt(w @ w))
    if alpha >= 1e-12:
        u = w / alpha
        x = _cross3(u, v) / alpha
        beta = float(u @ v)
    else:
        alpha = 0.0
        nv = float(np.sqrt(v @ v))
        u = v / nv if nv > 0 else np.array([0.0, 0.0, 1.0])
        x = np.zeros(3)
        beta = nv
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = a - (a @ u) * u
    b1 = b1 / np.sqrt(b1 @ b1)
    b2 = _cross3(u, b1)
    out = np.empty((3, 3))
    out[:, 0], out[:, 1], out[:, 2] = b1, b2, u
    return out, x, alpha, beta


def _move_inertia(m, h, Io, R, p):
    h1 = R @ h
    u = h1 + 0.5 * m * p
    Io2 = R @ Io @ R.T + 2.0 * (u @ p) * np.eye(3) - np.outer(p, u) - np.outer(u, p)
    return h1 + m * p, Io2


#: The local motion columns ``X_c = (w; v)`` of the multi-DoF joints, constant in the child frame.
PLANAR_COLUMNS = np.array([[0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 1, 0, 0, 0]], dtype=float)
FLOATING_COLUMNS = np.eye(6)
SPHERICAL_COLUMNS = np.eye(6)[:3]
LOCAL_COLUMNS = {"planar": PLANAR_COLUMNS, "floating": FLOATING_COLUMNS, "spherical": SPHERICAL_COLUMNS}


class _Multi:
    """A planar, floating or spherical joint: its columns ``c0 .. c0 + k - 1`` and where its coordinates are in ``q``."""

    def __init__(self, joint: int, kind: str, c0: int, k: int, qi: int, root: bool) -> None:
        self.joint, self.kind, self.c0, self.k, self.qi, self.root = joint, kind, c0, k, qi, root
        self.cols = slice(c0, c0 + k)
        self.last = c0 + k - 1
        self.local = LOCAL_COLUMNS[kind]


class ColumnModel:
    """The numpy engine's per-column constants of one uncoupled chain (see the module docstring)."""

    def __init__(self, chain) -> None:
        if chain.has_mimic:
            raise AssertionError("the kernels see uncoupled chains only (see _coupling)")
        self._columns(chain)
        here = chain.reference_points is not None
        points = np.asarray(chain.reference_points, float) if here else np.zeros((chain.n_joints, 3))
        self._references(chain, points)
        self._home_frames(chain, here)
        self._bodies(chain, here)

    def _columns(self, chain) -> None:
        """The columns: each joint's (``joint_last``, ``col_joint``), their parents along the virtual chain
        (``parents``, ``serial``) and the multi-DoF joints among them (``multi``, ``is_multi``)."""
        n, nj = chain.n_columns, chain.n_joints
        self.n = n
        self.nq, self.nv = chain.nq, chain.nv
        self.one_dof = chain.is_one_dof
        col0 = chain.column_index
        ncols = [chain.joint_nv[j] for j in range(nj)]
        self.joint_last = np.array([col0[j] + ncols[j] - 1 for j in range(nj)], dtype=int)
        self.multi: list[_Multi] = []
        parents = []
        col_joint = np.empty(n, dtype=int)
        for j in range(nj):
            pj = chain.parents[j]
            above = int(self.joint_last[pj]) if pj >= 0 else -1
            for c in range(ncols[j]):
                parents.append(above if c == 0 else col0[j] + c - 1)
                col_joint[col0[j] + c] = j
            if chain.joint_types[j] in LOCAL_COLUMNS:
                self.multi.append(_Multi(j, chain.joint_types[j], col0[j], ncols[j], chain.q_index[j], pj < 0))
        self.parents = tuple(parents)
        self.col_joint = col_joint
        self.serial = all(p == j - 1 for j, p in enumerate(self.parents))
        self.is_multi = np.zeros(n, dtype=bool)
        for mj in self.multi:
            self.is_multi[mj.cols] = True

    def _references(self, chain, points: np.ndarray) -> None:
        """The reference points: the moving roots, then the fixed-base roots far from the origin (see the
        docstring); each column's reference (moving back to the origin) and the constant ``o_r`` of each."""
        n, nj, col0 = self.n, chain.n_joints, chain.column_index
        self.moving_roots = [mj for mj in self.multi if mj.root]
        roots = [mj.joint for mj in self.moving_roots] + [
            j for j in range(nj) if chain.parents[j] < 0 and chain.joint_types[j] not in LOCAL_COLUMNS
            and points[j].any()]
        self.n_refs = len(roots)
        self.ref_home = np.zeros((3, self.n_refs, 1))
        joint_ref = dict(zip(roots, range(self.n_refs)))
        self.col_ref = np.full(n, -1, dtype=int)
        for j in range(nj):                       # parents first: one pass
            r = joint_ref.setdefault(j, joint_ref.get(chain.parents[j], -1))
            self.col_ref[col0[j]:col0[j] + chain.joint_nv[j]] = r
        for r, root in enumerate(roots):
            self.ref_home[:, r, 0] = points[root]
        self.ref_offset = [bool(points[j].any()) for j in roots]           # a moving root's home is not the origin
        self.col_home = np.array([points[j] for j in self.col_joint]).reshape(n, 3)   # o_r of each column (0: none)

    def _home_frames(self, chain, here: bool) -> None:
        """Each column's home frame ``(A, x)`` (its screw's ``alpha``, ``beta``) and its placement in its parent's
        (``RLt``, ``RLp``, ``pL``)."""
        n, col_joint = self.n, self.col_joint
        screws = chain.home_screws_ref if here else chain.home_screws
        frames = chain.joint_frames_ref if here else chain.joint_frames
        self.q_col = np.array([chain.q_index[col_joint[c]] for c in range(n)], dtype=int)   # 1-DoF columns' q
        A = np.empty((n, 3, 3))
        x = np.empty((n, 3))
        self.alpha = np.zeros(n)
        self.beta = np.zeros(n)
        for c in range(n):
            if self.is_multi[c]:
                F = np.asarray(frames[col_joint[c]], float)
                A[c], x[c] = F[:3, :3], F[:3, 3]
            else:
                A[c], x[c], self.alpha[c], self.beta[c] = _joint_frame(np.asarray(screws[c], float))
        self.A, self.x = A, x
        self.x_world = x + self.col_home if self.col_home.any() else x     # the home frames' origins in the world
        self.rot = self.alpha != 0.0
        self.any_beta = bool(np.any(self.beta != 0.0))
        self.RLt = np.empty((n, 3, 3))
        self.RLp = np.empty((n, 3, 4))
        self.pL = np.empty((n, 3))
        for c in range(n):
            par = self.parents[c]
            if par < 0:
                RL, pL = A[c], x[c]
            else:
                RL = A[par].T @ A[c]
                pL = A[par].T @ (x[c] - x[par])
            self.RLt[c] = RL.T
            self.pL[c] = pL
            self.RLp[c, :, :3] = RL
            self.RLp[c, :, 3] = pL

    def _bodies(self, chain, here: bool) -> None:
        """The bodies: joint j's sits on its last column (the only column of a 1-DoF joint); its inertia in the
        column's frame, the composite masses, gravity, the armature."""
        n, A, x = self.n, self.A, self.x
        m = np.zeros(n)
        h = np.zeros((n, 3))
        I = np.zeros((n, 3, 3))
        m[self.joint_last] = chain.masses
        h[self.joint_last] = chain.first_moments_ref if here else chain.first_moments
        I[self.joint_last] = chain.rotational_inertias_ref if here else chain.rotational_inertias
        self.m = m
        hl = np.empty((n, 3))
        Il = np.empty((n, 3, 3))
        for c in range(n):
            At = A[c].T
            hl[c], Ic = _move_inertia(self.m[c], h[c], I[c], At, -(At @ x[c]))
            Il[c] = 0.5 * (Ic + Ic.T)
        self.hl, self.Il = hl, Il
        self.hl_c = [hl[:, b][:, None] for b in range(3)]                 # (n, 1)
        self.Il_c = [[Il[:, b, c][:, None] for c in range(3)] for b in range(3)]
        self.m_c = self.m[:, None]
        self.half_m_c = 0.5 * self.m_c
        self.alpha_c = self.alpha[:, None]
        self.beta_c = self.beta[:, None]
        mc = self.m.copy()
        for c in range(n - 1, -1, -1):
            if self.parents[c] >= 0:
                mc[self.parents[c]] += mc[c]
        self.mc_c = mc[:, None]
        self.g = np.array(chain.gravity, dtype=float)
        # gravity co-screw linear part m_j g and its composite, (3, n, 1)
        self.mg = (self.g[:, None] * self.m[None, :])[:, :, None]
        self.mcg = (self.g[:, None] * mc[None, :])[:, :, None]
        self.rot_joints = [c for c in range(n) if self.rot[c]]
        # The armature on each column (its joint's, Chain.armature), added to M's diagonal; None when zero.
        arm = np.asarray(chain.armature, dtype=float)[self.col_joint]
        self.armature = arm[:, None] if arm.any() else None
        self.root_mass = [float(self.m[self.col_ref == r].sum()) for r in range(self.n_refs)]

    # The column-by-column ancestor structure, built only by the O(n^2) kernels (M, C): n x n.
    @functools.cached_property
    def anc(self) -> np.ndarray:
        """``(n, n)`` bool: ``[i, k]`` = column i is k or an ancestor of k (along the virtual chain)."""
        n = self.n
        anc = np.zeros((n, n), dtype=bool)
        for k in range(n):
            i = k
            while i >= 0:
                anc[i, k] = True
                i = self.parents[i]
        return anc

    @functools.cached_property
    def desc(self) -> np.ndarray:
        return self.anc.T & ~np.eye(self.n, dtype=bool)

    @functools.cached_property
    def all_related(self) -> bool:
        return bool((self.anc | self.anc.T).all())

    @functools.cached_property
    def mirror(self) -> np.ndarray:
        n = self.n
        idx = np.arange(n * n).reshape(n, n)
        return np.where(self.anc, idx, idx.T).ravel()

    @functools.cached_property
    def unrelated(self) -> np.ndarray:
        return ~(self.anc | self.anc.T)


@per_chain
def model_of(chain) -> ColumnModel:
    """The cached :class:`ColumnModel` of an uncoupled chain."""
    return ColumnModel(chain)
