"""The numpy engine's kernels: one chunk of states, component-major (see :mod:`phasescrew.engine`).

Kinematics (eqs. 26-27, 32) and the dynamics cores (eqs. 34-35, 39-41)
that the public functions of :mod:`.kinematics`, :mod:`.dynamics` and
:mod:`.hamiltonian` call for each chunk.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ._ops import (_SYM, _SYM_INDEX, _add, _apply_inertia, _bracket, _cobracket_acc, _cross, _cross_const, _kdot, _mul,
                   _root_sum, _sub, _subtree_sum, _sym_apply)

if TYPE_CHECKING:
    from .._model import ColumnModel

__all__ = []


def _frames(k: ColumnModel, qT, W):
    """Joint frames ``T_j = T_parent L_j Mz(q_j)``: R (3, 3, n, B), p (3, n, B).

    Planar and floating joints (:func:`_multi_frame`) write their frame into
    every one of their columns; a moving root's position is its subtree's
    reference point, kept in ``W.O`` ``(3, n_refs, B)``, followed there by
    the constant ``o_r`` of the fixed roots far from the origin (see
    :mod:`._model`); positions are about each column's reference point.
    """
    n, B = qT.shape
    R = W("R", 3, 3, n)
    p = W("p", 3, n)
    th = W("th", n)
    _mul(qT, k.alpha_c, out=th)
    c = np.cos(th, out=W("cos", n))
    s = np.sin(th, out=W("sin", n))
    Q = W("Q", 3, 4)
    t3 = W("t3", 3)
    multi = {mj.c0: mj for mj in k.multi}
    if k.n_refs:
        W.O = W("O", 3, k.n_refs)
        W.O[:, len(k.moving_roots):] = k.ref_home[:, len(k.moving_roots):]
    skip = -1
    for j in range(n):
        if j <= skip:
            continue
        par = k.parents[j]
        if par < 0:
            Qj = k.RLt[j].T[:, :, None]
            p[:, j] = k.pL[j][:, None]
        else:
            # [R_par R_L | R_par p_L], written as an einsum (not BLAS) so that each
            # state's result does not depend on the chunk it falls in.
            np.einsum("alk,lb->abk", R[:, :, par], k.RLp[j], out=Q)
            Qj = Q[:, :3]
            _add(Q[:, 3], p[:, par], out=p[:, j])
        if j in multi:
            skip = _multi_frame(k, multi[j], Qj, R, p, W)
            continue
        if k.rot[j]:
            q0, q1 = Qj[:, 0], Qj[:, 1]
            cj, sj = c[j], s[j]
            r0, r1 = R[:, 0, j], R[:, 1, j]
            _mul(q0, cj, out=r0)
            _mul(q1, sj, out=t3)
            _add(r0, t3, out=r0)
            _mul(q1, cj, out=r1)
            _mul(q0, sj, out=t3)
            _sub(r1, t3, out=r1)
            R[:, 2, j] = Qj[:, 2]
        else:
            R[:, :, j] = Qj
        if k.beta[j] != 0.0:
            _mul(Qj[:, 2], k.beta[j] * qT[j], out=t3)
            _add(p[:, j], t3, out=p[:, j])
    return R, p


def _quaternion_matrix(quat, out):
    """Rotation ``(3, 3, B)`` of the quaternions ``(qx, qy, qz, qw)`` ``(4, B)``, normalised: ``s = 2 / |quat|^2``."""
    x, y, z, w = quat
    s = 2.0 / (x * x + y * y + z * z + w * w)
    xx, yy, zz = s * x * x, s * y * y, s * z * z
    xy, xz, yz, wx, wy, wz = s * x * y, s * x * z, s * y * z, s * w * x, s * w * y, s * w * z
    out[0, 0], out[0, 1], out[0, 2] = 1.0 - (yy + zz), xy - wz, xz + wy
    out[1, 0], out[1, 1], out[1, 2] = xy + wz, 1.0 - (xx + zz), yz - wx
    out[2, 0], out[2, 1], out[2, 2] = xz - wy, yz + wx, 1.0 - (xx + yy)
    return out


def _multi_frame(k: ColumnModel, mj, Qj, R, p, W) -> int:
    """The frame ``T_parent L J(q)`` of a planar, floating or spherical joint into its columns; returns its last column.

    ``Qj`` is ``R_parent R_L`` (``(3, 3, 1)`` for a root) and ``p[:, c0]``
    already holds ``p_parent + R_parent p_L``. Planar: ``J = Trans(x, y, 0)
    Rz(theta)``; floating: ``J = Trans(x, y, z) R(quat)``; spherical: ``J = R(quat)``. A root's position
    goes to ``W.O`` and its columns' positions are zero (its own reference point).
    """
    q = W.q_raw[mj.qi:mj.qi + {"planar": 3, "floating": 7, "spherical": 4}[mj.kind]]
    c0 = mj.c0
    Qb = np.broadcast_to(Qj, Qj.shape[:2] + (q.shape[1],))
    Rj = R[:, :, c0]
    if mj.kind == "planar":
        th = q[2]
        cth, sth = np.cos(th), np.sin(th)
        Rj[:, 0] = Qb[:, 0] * cth + Qb[:, 1] * sth
        Rj[:, 1] = Qb[:, 1] * cth - Qb[:, 0] * sth
        Rj[:, 2] = Qb[:, 2]
        p[:, c0] += Qb[:, 0] * q[0] + Qb[:, 1] * q[1]
    elif mj.kind == "floating":
        Rq = _quaternion_matrix(q[3:7], W("Rq", 3, 3))
        np.einsum("alk,lbk->abk", Qb, Rq, out=Rj)
        p[:, c0] += np.einsum("alk,lk->ak", Qb, q[0:3])
    else:
        Rq = _quaternion_matrix(q[0:4], W("Rq", 3, 3))
        np.einsum("alk,lbk->abk", Qb, Rq, out=Rj)
    if mj.root:
        r = k.moving_roots.index(mj)
        W.O[:, r] = p[:, c0] + k.ref_home[:, r] if k.ref_offset[r] else p[:, c0]
        p[:, c0] = 0.0
    for c in range(c0 + 1, c0 + mj.k):
        R[:, :, c] = Rj
        p[:, c] = p[:, c0]
    return mj.last


def _screws(k: ColumnModel, R, p, W):
    """Current screws ``s_j = (alpha z; p x alpha z + beta z)`` (eq. 26), (6, n, B).

    The columns ``X_c = (w; v)`` of planar and floating joints, constant in
    the child frame, become ``s_c = Ad(T_j) X_c = (R w; p x R w + R v)``.
    """
    S = W("S", 6, k.n)
    z = R[:, 2]
    _mul(z, k.alpha_c, out=S[:3])
    t = W("t", k.n)
    _cross(p, S[:3], S[3:], t)
    if k.any_beta:
        t3 = W("t3n", 3, k.n)
        _mul(z, k.beta_c, out=t3)
        _add(S[3:], t3, out=S[3:])
    for mj in k.multi:
        for i in range(mj.k):
            c = mj.c0 + i
            w, v = mj.local[i, :3], mj.local[i, 3:]
            if w.any():
                S[:3, c] = R[:, int(np.argmax(w)), c]
                S[3:, c] = np.cross(p[:, c], S[:3, c], axis=0)
            else:
                S[:3, c] = 0.0
                S[3:, c] = R[:, int(np.argmax(v)), c]
    return S


def _first_moments(k: ColumnModel, R, p, W, h):
    """``h1 = R h_l`` (3, n, B), returned, and ``h = h1 + m p`` written into ``h``."""
    n = k.n
    h1 = W("h1", 3, n)
    t = W("t", n)
    for a in range(3):
        o = h1[a]
        _mul(R[a, 0], k.hl_c[0], out=o)
        _mul(R[a, 1], k.hl_c[1], out=t)
        _add(o, t, out=o)
        _mul(R[a, 2], k.hl_c[2], out=t)
        _add(o, t, out=o)
    _mul(p, k.m_c, out=h)
    _add(h, h1, out=h)
    return h1


def _rot_inertias(k: ColumnModel, R, p, h1, W, out):
    """World rotational inertias about the origin into ``out`` (6, n, B), packed symmetric (eq. 32).

    ``I_o = R I_l R^T + 2 (u.p) 1 - p u^T - u p^T`` with ``u = R h_l + m p / 2``.
    """
    n = k.n
    t = W("t", n)
    X = W("X", 3, 3, n)                            # X[a, c] = (R I_l)[a, c]
    Il = k.Il_c
    for a in range(3):
        for cc in range(3):
            o = X[a, cc]
            _mul(R[a, 0], Il[0][cc], out=o)
            _mul(R[a, 1], Il[1][cc], out=t)
            _add(o, t, out=o)
            _mul(R[a, 2], Il[2][cc], out=t)
            _add(o, t, out=o)
    for i, (a, d) in enumerate(_SYM):
        o = out[i]
        _mul(X[a, 0], R[d, 0], out=o)
        _mul(X[a, 1], R[d, 1], out=t)
        _add(o, t, out=o)
        _mul(X[a, 2], R[d, 2], out=t)
        _add(o, t, out=o)
    u = W("u", 3, n)
    _mul(p, k.half_m_c, out=u)
    _add(u, h1, out=u)
    pu = W("pu", 3, n)                             # p_a u_a
    _mul(p, u, out=pu)
    t2 = W("t2", n)
    for a, (b, c) in enumerate(((1, 2), (0, 2), (0, 1))):
        _add(pu[b], pu[c], out=t)
        _mul(t, 2.0, out=t)
        _add(out[a], t, out=out[a])
    for i, (a, b) in ((3, (0, 1)), (4, (0, 2)), (5, (1, 2))):
        _mul(p[a], u[b], out=t)
        _mul(u[a], p[b], out=t2)
        _add(t, t2, out=t)
        _sub(out[i], t, out=out[i])
    return out


def _twists(k: ColumnModel, S, vT, W, key="V"):
    """``V_j = V_parent + s_j v_j`` (eq. 27), (6, n, B); every column of a multi-DoF joint gets its body's twist."""
    V = W(key, 6, k.n)
    _mul(S, vT, out=V)
    _root_sum(k, V)
    for mj in k.multi:
        V[:, mj.c0:mj.last] = V[:, mj.last][:, None]
    return V


def _gravity_k(k: ColumnModel, h, W, out):
    """``G_j = (h_j x g; m_j g)`` into ``out`` (6, n, B)."""
    _cross_const(h, k.g, out[:3], W("t", k.n))
    out[3:] = k.mg
    return out


# --------------------------------------------------------------------------- dynamics kernels

def _batch_first(X, out):
    """``(K, n, B) -> (B, n, K)`` into ``out``."""
    np.copyto(out, X.transpose(2, 1, 0))
    return out


def _combine(k: ColumnModel, upper, lower, out):
    """``upper`` where i is an ancestor-or-self of k, ``lower`` where k is a strict ancestor of i."""
    if k.all_related:
        np.copyto(out, lower)
        np.copyto(out, upper, where=k.anc)
    else:
        out[...] = 0.0
        np.copyto(out, lower, where=k.desc)
        np.copyto(out, upper, where=k.anc)
    return out


def _body_state(k: ColumnModel, qT, W, inertia=True):
    """Frames, screws and structured world inertias: ``S, h, I`` with ``[h; I]`` in W("hI") (9, n, B)."""
    R, p = _frames(k, qT, W)
    S = _screws(k, R, p, W)
    hI = W("hI", 9, k.n)
    h1 = _first_moments(k, R, p, W, hI[:3])
    if inertia:
        _rot_inertias(k, R, p, h1, W, hI[3:])
    return S, hI


def _mass_core(k: ColumnModel, S, hI, W, out):
    """M (plus the armature on its diagonal) into ``out`` (B, n, n); leaves the composite ``[h; I]^c`` in W("hIc")."""
    n = k.n
    hIc = W("hIc", 9, n)
    np.copyto(hIc, hI)
    _subtree_sum(k, hIc)
    t = W("t", n)
    Y = _apply_inertia(k.mc_c, hIc[:3], hIc[3:], S, W("Y", 6, n), t)
    St = _batch_first(S, W.first("St", n, 6))
    Yt = _batch_first(Y, W.first("Yt", n, 6))
    U = np.matmul(St, np.swapaxes(Yt, 1, 2), out=W.first("U", n, n))
    if n < 16:                                     # mirror by a gather (cheapest for small n)
        Uf = U.reshape(U.shape[0], n * n)
        np.take(Uf, k.mirror, axis=1, out=out.reshape(U.shape[0], n * n))
    else:                                          # two streaming passes (cheaper for large n)
        np.copyto(out, np.swapaxes(U, 1, 2))
        np.copyto(out, U, where=k.anc)
    if not k.all_related:
        out[:, k.unrelated] = 0.0
    if k.armature is not None:                     # M + diag(armature)
        i = np.arange(k.n)
        out[:, i, i] += k.armature[:, 0]
    return out


def _gravity_core(k: ColumnModel, S, h, W, out):
    """``g_i = -s_i . G^c_i`` into ``out`` (n, B)."""
    n = k.n
    hc = W("hc", 3, n)
    np.copyto(hc, h)
    _subtree_sum(k, hc)
    t = W("t", n)
    Ga = _cross_const(hc, k.g, W("Ga", 3, n), t)
    _kdot(S[:3], Ga, out, t)
    for c in range(3):
        if k.g[c] != 0.0:
            _mul(S[3 + c], k.mcg[c], out=t)
            _add(out, t, out=out)
    return np.negative(out, out=out)


def _rnea_core(k: ColumnModel, S, hI, vT, aT, W, out):
    n = k.n
    t = W("t", n)
    h, I = hI[:3], hI[3:]
    V = _twists(k, S, vT, W)
    A = W("A", 6, n)
    _bracket(V, S, A, t)
    _mul(A, vT, out=A)
    T6 = W("T6", 6, n)
    _mul(S, aT, out=T6)
    _add(A, T6, out=A)
    _root_sum(k, A)
    P = _apply_inertia(k.m_c, h, I, V, W("P", 6, n), t)
    F = _apply_inertia(k.m_c, h, I, A, W("F", 6, n), t)
    _cobracket_acc(V, P, F, t)
    G = _gravity_k(k, h, W, T6)
    _sub(F, G, out=F)
    _subtree_sum(k, F)
    _kdot(S, F, out, t)
    if k.armature is not None:                     # + armature a
        out += k.armature * aT
    return out


def _coriolis_core(k: ColumnModel, S, hI, vT, W, out):
    """C into ``out`` (B, n, n)."""
    n = k.n
    t = W("t", n)
    t2 = W("t2", n)
    h, I = hI[:3], hI[3:]
    V = _twists(k, S, vT, W)
    Sdot = _bracket(V, S, W("Sdot", 6, n), t)
    Wv, Vl = V[:3], V[3:]
    # Composite [h; I; Ssym; P_ang; b] (21, n, B): B_j = [[Ssym - 1/2 [P_ang], 0], [-[b], 0]],
    # Ssym = 1/2 (E + E^T - h v^T - v h^T) + (h.v) 1 with E = [w] I_o, b = w x h + m v.
    Kc = W("Kc", 21, n)
    np.copyto(Kc[:9], hI)
    Ssym, Pa, b = Kc[9:15], Kc[15:18], Kc[18:21]
    w0, w1, w2 = Wv[0], Wv[1], Wv[2]
    Ix = _SYM_INDEX

    def E(a, bb, o):   # o = E[a, bb] = ([w] I)[a, bb]
        if a == 0:
            _mul(w1, I[Ix[(2, bb)]], out=o)
            _mul(w2, I[Ix[(1, bb)]], out=t2)
        elif a == 1:
            _mul(w2, I[Ix[(0, bb)]], out=o)
            _mul(w0, I[Ix[(2, bb)]], out=t2)
        else:
            _mul(w0, I[Ix[(1, bb)]], out=o)
            _mul(w1, I[Ix[(0, bb)]], out=t2)
        _sub(o, t2, out=o)
        return o

    hv = _kdot(h, Vl, W("hv", n), t)
    e2 = W("e2", n)
    for i, (a, d) in enumerate(_SYM):
        o = Ssym[i]
        if a == d:
            E(a, a, o)
            _mul(h[a], Vl[a], out=t)
            _sub(o, t, out=o)
            _add(o, hv, out=o)
        else:
            E(a, d, o)
            _add(o, E(d, a, e2), out=o)
            _mul(h[a], Vl[d], out=t)
            _sub(o, t, out=o)
            _mul(Vl[a], h[d], out=t)
            _sub(o, t, out=o)
            _mul(o, 0.5, out=o)
    _sym_apply(I, Wv, Pa, t)                       # P_ang = I w + h x v
    _cross(h, Vl, Pa, t, acc=1)
    _cross(Wv, h, b, t)
    _mul(Vl, k.m_c, out=W("t3n", 3, n))
    _add(b, W("t3n", 3, n), out=b)
    _subtree_sum(k, Kc)
    hc, Ic, Sc, Pc, bc = Kc[:3], Kc[3:9], Kc[9:15], Kc[15:18], Kc[18:21]
    Y = _apply_inertia(k.mc_c, hc, Ic, S, W("Y", 6, n), t)          # N^c_i s_i
    F = _apply_inertia(k.mc_c, hc, Ic, Sdot, W("F", 6, n), t)       # N^c_k ds_k + B^c_k s_k
    w = S[:3]
    Sw = _sym_apply(Sc, w, W("Sw", 3, n), t)
    X = _cross(Pc, w, W("Xp", 3, n), t)
    _mul(X, 0.5, out=X)
    _add(F[:3], Sw, out=F[:3])
    _sub(F[:3], X, out=F[:3])
    _cross(bc, w, F[3:], t, acc=-1)
    L1 = W("L1", 9, n)                            # [N^c_i s_i; B^c_i^T s_i (angular)]
    np.copyto(L1[:6], Y)
    _add(Sw, X, out=L1[6:])
    _cross(bc, S[3:], L1[6:], t, acc=1)
    L2 = W("L2", 9, n)
    np.copyto(L2[:6], Sdot)
    np.copyto(L2[6:], w)
    St = _batch_first(S, W.first("St", n, 6))
    Ft = _batch_first(F, W.first("Ft", n, 6))
    upper = np.matmul(St, np.swapaxes(Ft, 1, 2), out=W.first("U", n, n))
    L1t = _batch_first(L1, W.first("L1t", n, 9))
    L2t = _batch_first(L2, W.first("L2t", n, 9))
    lower = np.matmul(L1t, np.swapaxes(L2t, 1, 2), out=W.first("Lo", n, n))
    return _combine(k, upper, lower, out)


def _potential(k, hI, W):
    """``E_p = -sum_j h_j . g`` with ``h_j`` about the world origin (``h + m o`` below a reference point), ``(B,)``."""
    hs = np.sum(hI[:3], axis=1)                   # (3, B)
    for r in range(k.n_refs):
        hs = hs + k.root_mass[r] * W.O[:, r]
    return -(k.g @ hs)


# --------------------------------------------------------------------------- back to the world origin

def _origin_offsets(k: ColumnModel, W, cols):
    """The reference point ``o`` ``(3, len(cols), B)`` of each column in ``cols`` (zero under none), or None."""
    if not k.n_refs:
        return None
    ref = k.col_ref[cols]
    O = np.zeros((3, len(ref), W.B))
    for r in range(k.n_refs):
        O[:, ref == r] = W.O[:, r][:, None]
    return O


def _screws_to_origin(k: ColumnModel, X, W, cols):
    """Screws ``(w; v)`` about each column's reference point, ``(6, len(cols), B)``, moved to the origin in place."""
    O = _origin_offsets(k, W, cols)
    if O is not None:
        X[3:] += np.cross(O, X[:3], axis=0)
    return X


def _coscrews_to_origin(k: ColumnModel, X, W, cols):
    """Co-screws ``(n; f)`` about each column's reference point moved to the origin in place."""
    O = _origin_offsets(k, W, cols)
    if O is not None:
        X[:3] += np.cross(O, X[3:], axis=0)
    return X
