"""The engine: the paper's screw / co-screw dynamics, batched (Sections 3-4).

Every function takes a :class:`~phasescrew.Chain` and states with leading
batch axes: ``q, v, a, p, tau`` of shape ``(..., dof)`` (any number of
leading axes, including none, broadcast against each other). Results are
``(...)``, ``(..., dof)``, ``(..., dof, dof)``, ``(..., dof, 6)`` or
``(..., dof, 6, 6)`` float64.

The paper's sums ``sum_{j=i..n}`` run over the *descendants* of joint ``i``
(itself included), so kinematic trees work; the paper's serial chains are
the special case. Inertias are kept in structured form, mass ``m``, first
moment ``h = m c`` and rotational inertia ``I_o`` about the world origin,

    N = [[I_o, [h]], [-[h], m 1]]      (eq. 32, world frame),

so that singular ``N`` (point masses, massless links) never needs an inverse:
where the paper writes ``N_i^-1 P_i`` the engine uses the twist ``V_i`` it
stands for (:mod:`phasescrew.literal` evaluates the printed forms).

Implementation (issue 6, performance): states are processed in chunks of
``B`` states whose scratch arrays, about :data:`CHUNK_BYTES` in all, are
allocated once per call and reused by every chunk (fresh temporaries cost a
page fault per 4 KiB here, as much as the arithmetic). Inside a chunk the
layout is component-major, batch last: vectors ``(3, n, B)``, screws
``(6, n, B)``, rotations ``(3, 3, n, B)``, symmetric inertias packed
``(xx, yy, zz, xy, xz, yz)``, so that every arithmetic call runs over a
contiguous block of ``n B`` numbers. Each joint carries a constant home frame
``H_j`` with its axis along ``e_z``; the frames ``T_j = g_j H_j`` follow from
``T_j = T_parent L_j Rz(q_j)`` (one 3x3 by 3xB product per joint) and the
current screw is ``s_j = (z_j; p_j x z_j)`` read off ``T_j``. Products that
the paper writes with 6x6 matrices are written out for the structure of
``N`` (and of the Coriolis term ``B_j``, see :func:`coriolis_matrix`).
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from .chain import Chain, spatial_inertia
from .errors import SingularMassMatrixError

__all__ = [
    "current_screws", "space_jacobian", "link_poses", "link_twists", "link_inertias",
    "momentum_coscrews", "gravity_coscrews", "mass_matrix", "gravity_torque", "coriolis_matrix",
    "inverse_dynamics", "kinetic_energy", "potential_energy", "momentum", "hamiltonian",
    "dH_dp", "dH_dq", "momentum_rate", "CHUNK_BYTES",
]

CHUNK_BYTES = 4 * 2**20

_mul, _add, _sub = np.multiply, np.add, np.subtract

_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))     # packed symmetric 3x3: xx yy zz xy xz yz
_SYM_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (1, 0): 3, (0, 2): 4, (2, 0): 4, (1, 2): 5, (2, 1): 5}


# --------------------------------------------------------------------------- constants per chain

def _joint_frame(s: np.ndarray):
    w, v = s[:3], s[3:]
    alpha = float(np.sqrt(w @ w))
    if alpha >= 1e-12:
        u = w / alpha
        x = np.cross(u, v) / alpha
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
    b2 = np.cross(u, b1)
    return np.stack([b1, b2, u], axis=1), x, alpha, beta


def _move_inertia(m, h, Io, R, p):
    h1 = R @ h
    u = h1 + 0.5 * m * p
    Io2 = R @ Io @ R.T + 2.0 * (u @ p) * np.eye(3) - np.outer(p, u) - np.outer(u, p)
    return h1 + m * p, Io2


class _Model:
    def __init__(self, chain) -> None:
        n = chain.dof
        self.n = n
        self.parents = tuple(int(p) for p in chain.parents)
        self.serial = all(p == j - 1 for j, p in enumerate(self.parents))
        A = np.empty((n, 3, 3))
        x = np.empty((n, 3))
        self.alpha = np.empty(n)
        self.beta = np.empty(n)
        for j in range(n):
            A[j], x[j], self.alpha[j], self.beta[j] = _joint_frame(np.asarray(chain.home_screws[j], float))
        self.A, self.x = A, x
        self.rot = self.alpha != 0.0
        self.any_beta = bool(np.any(self.beta != 0.0))
        self.RLt = np.empty((n, 3, 3))
        self.RLp = np.empty((n, 3, 4))
        self.pL = np.empty((n, 3))
        for j in range(n):
            par = self.parents[j]
            if par < 0:
                RL, pL = A[j], x[j]
            else:
                RL = A[par].T @ A[j]
                pL = A[par].T @ (x[j] - x[par])
            self.RLt[j] = RL.T
            self.pL[j] = pL
            self.RLp[j] = np.concatenate([RL, pL[:, None]], axis=1)
        self.m = np.array(chain.masses, dtype=float)
        hl = np.empty((n, 3))
        Il = np.empty((n, 3, 3))
        for j in range(n):
            At = A[j].T
            hl[j], I = _move_inertia(self.m[j], np.asarray(chain.first_moments[j], float),
                                     np.asarray(chain.rotational_inertias[j], float), At, -(At @ x[j]))
            Il[j] = 0.5 * (I + I.T)
        self.hl, self.Il = hl, Il
        self.hl_c = [hl[:, b][:, None] for b in range(3)]                 # (n, 1)
        self.Il_c = [[Il[:, b, c][:, None] for c in range(3)] for b in range(3)]
        self.m_c = self.m[:, None]
        self.half_m_c = 0.5 * self.m_c
        self.alpha_c = self.alpha[:, None]
        self.beta_c = self.beta[:, None]
        self.anc = np.asarray(chain.ancestor_mask, dtype=bool)
        self.desc = self.anc.T & ~np.eye(n, dtype=bool)
        self.all_related = bool((self.anc | self.anc.T).all())
        mc = self.m.copy()
        for j in range(n - 1, -1, -1):
            if self.parents[j] >= 0:
                mc[self.parents[j]] += mc[j]
        self.mc_c = mc[:, None]
        self.g = np.array(chain.gravity, dtype=float)
        # gravity co-screw linear part m_j g and its composite, (3, n, 1)
        self.mg = (self.g[:, None] * self.m[None, :])[:, :, None]
        self.mcg = (self.g[:, None] * mc[None, :])[:, :, None]
        if n:
            idx = np.arange(n * n).reshape(n, n)
            self.mirror = np.where(self.anc, idx, idx.T).ravel()
            self.unrelated = ~(self.anc | self.anc.T)
        self.rot_joints = [j for j in range(n) if self.rot[j]]


_MODELS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _model_of(chain) -> _Model:
    k = _MODELS.get(chain)
    if k is None:
        k = _Model(chain)
        _MODELS[chain] = k
    return k


class _Work:
    """Named scratch arrays ``shape + (B,)`` kept across the chunks of one call."""

    def __init__(self, n: int) -> None:
        self.n = n
        self.B = 0
        self._flat: dict = {}

    def __call__(self, key, *shape):
        shape = shape + (self.B,)
        size = math.prod(shape)
        buf = self._flat.get(key)
        if buf is None or buf.size < size:
            buf = np.empty(size)
            self._flat[key] = buf
        return buf[:size].reshape(shape)

    def first(self, key, *shape):
        """A batch-first scratch array ``(B,) + shape``."""
        size = self.B * math.prod(shape)
        buf = self._flat.get(key)
        if buf is None or buf.size < size:
            buf = np.empty(size)
            self._flat[key] = buf
        return buf[:size].reshape((self.B,) + shape)


# --------------------------------------------------------------------------- vector algebra
# Component-major: vectors (3, n, B), screws (6, n, B), packed symmetric (6, n, B).

def _cross(a, b, out, t, acc=0):
    """``out = a x b`` (acc=0), ``out += a x b`` (acc=1) or ``out -= a x b`` (acc=-1); ``t`` a scratch (n, B)."""
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        o = out[i]
        if acc == 0:
            _mul(a[j], b[k], out=o)
            _mul(a[k], b[j], out=t)
            _sub(o, t, out=o)
        else:
            first, second = (_add, _sub) if acc > 0 else (_sub, _add)
            _mul(a[j], b[k], out=t)
            first(o, t, out=o)
            _mul(a[k], b[j], out=t)
            second(o, t, out=o)
    return out


def _cross_const(a, g, out, t):
    """``out = a x g`` for a constant vector ``g`` (zero terms skipped)."""
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        o = out[i]
        if g[k] != 0.0:
            _mul(a[j], g[k], out=o)
            if g[j] != 0.0:
                _mul(a[k], g[j], out=t)
                _sub(o, t, out=o)
        elif g[j] != 0.0:
            _mul(a[k], -g[j], out=o)
        else:
            o[...] = 0.0
    return out


def _kdot(a, b, out, t):
    """``out = sum_c a[c] b[c]`` over the first axis."""
    _mul(a[0], b[0], out=out)
    for c in range(1, a.shape[0]):
        _mul(a[c], b[c], out=t)
        _add(out, t, out=out)
    return out


def _sym_apply(I, w, out, t, acc=0):
    """``out (=|+=) I w`` for packed symmetric ``I`` (6, n, B) and ``w`` (3, n, B)."""
    for a in range(3):
        o = out[a]
        start = 0
        if acc == 0:
            _mul(I[_SYM_INDEX[(a, 0)]], w[0], out=o)
            start = 1
        for b in range(start, 3):
            _mul(I[_SYM_INDEX[(a, b)]], w[b], out=t)
            _add(o, t, out=o)
    return out


def _apply_inertia(m_c, h, I, x, out, t):
    """``out = N x = (I w + h x v; m v - h x w)``, ``m_c`` (n, 1)."""
    w, v = x[:3], x[3:]
    _sym_apply(I, w, out[:3], t)
    _cross(h, v, out[:3], t, acc=1)
    _mul(v, m_c, out=out[3:])
    _cross(h, w, out[3:], t, acc=-1)
    return out


def _bracket(a, b, out, t):
    """``out = [a, b] = (wa x wb; wa x vb + va x wb)``."""
    _cross(a[:3], b[:3], out[:3], t)
    _cross(a[:3], b[3:], out[3:], t)
    _cross(a[3:], b[:3], out[3:], t, acc=1)
    return out


def _cobracket_acc(a, h, out, t):
    """``out += {a, h} = (wa x ha + va x hl; wa x hl)``."""
    _cross(a[:3], h[:3], out[:3], t, acc=1)
    _cross(a[3:], h[3:], out[:3], t, acc=1)
    _cross(a[:3], h[3:], out[3:], t, acc=1)
    return out


# --------------------------------------------------------------------------- tree sweeps (axis 1)

def _subtree_sum(k: _Model, X):
    """In place: ``X_i <- sum_{j descendant of i} X_j`` along the joint axis 1."""
    for j in range(k.n - 1, -1, -1):
        par = k.parents[j]
        if par >= 0:
            _add(X[:, par], X[:, j], out=X[:, par])
    return X


def _root_sum(k: _Model, X):
    """In place: ``X_j <- sum_{i ancestor-or-self of j} X_i`` along axis 1."""
    for j in range(k.n):
        par = k.parents[j]
        if par >= 0:
            _add(X[:, j], X[:, par], out=X[:, j])
    return X


# --------------------------------------------------------------------------- kinematics

def _frames(k: _Model, qT, W):
    """Joint frames ``T_j = T_parent L_j Mz(q_j)``: R (3, 3, n, B), p (3, n, B)."""
    n, B = qT.shape
    R = W("R", 3, 3, n)
    p = W("p", 3, n)
    th = W("th", n)
    _mul(qT, k.alpha_c, out=th)
    c = np.cos(th, out=W("cos", n))
    s = np.sin(th, out=W("sin", n))
    Q = W("Q", 3, 4)
    t3 = W("t3", 3)
    for j in range(n):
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


def _screws(k: _Model, R, p, W):
    """Current screws ``s_j = (alpha z; p x alpha z + beta z)`` (eq. 26), (6, n, B)."""
    S = W("S", 6, k.n)
    z = R[:, 2]
    _mul(z, k.alpha_c, out=S[:3])
    t = W("t", k.n)
    _cross(p, S[:3], S[3:], t)
    if k.any_beta:
        t3 = W("t3n", 3, k.n)
        _mul(z, k.beta_c, out=t3)
        _add(S[3:], t3, out=S[3:])
    return S


def _first_moments(k: _Model, R, p, W, h):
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


def _rot_inertias(k: _Model, R, p, h1, W, out):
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


def _twists(k: _Model, S, vT, W, key="V"):
    """``V_j = V_parent + s_j v_j`` (eq. 27), (6, n, B)."""
    V = W(key, 6, k.n)
    _mul(S, vT, out=V)
    return _root_sum(k, V)


def _gravity_k(k: _Model, h, W, out):
    """``G_j = (h_j x g; m_j g)`` into ``out`` (6, n, B)."""
    _cross_const(h, k.g, out[:3], W("t", k.n))
    out[3:] = k.mg
    return out


# --------------------------------------------------------------------------- dynamics kernels

def _batch_first(X, out):
    """``(K, n, B) -> (B, n, K)`` into ``out``."""
    np.copyto(out, X.transpose(2, 1, 0))
    return out


def _combine(k: _Model, upper, lower, out):
    """``upper`` where i is an ancestor-or-self of k, ``lower`` where k is a strict ancestor of i."""
    if k.all_related:
        np.copyto(out, lower)
        np.copyto(out, upper, where=k.anc)
    else:
        out[...] = 0.0
        np.copyto(out, lower, where=k.desc)
        np.copyto(out, upper, where=k.anc)
    return out


def _body_state(k: _Model, qT, W, inertia=True):
    """Frames, screws and structured world inertias: ``S, h, I`` with ``[h; I]`` in W("hI") (9, n, B)."""
    R, p = _frames(k, qT, W)
    S = _screws(k, R, p, W)
    hI = W("hI", 9, k.n)
    h1 = _first_moments(k, R, p, W, hI[:3])
    if inertia:
        _rot_inertias(k, R, p, h1, W, hI[3:])
    return S, hI


def _mass_core(k: _Model, S, hI, W, out):
    """M into ``out`` (B, n, n); leaves the composite ``[h; I]^c`` in W("hIc")."""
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
    return out


def _gravity_core(k: _Model, S, h, W, out):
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


def _rnea_core(k: _Model, S, hI, vT, aT, W, out):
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
    return _kdot(S, F, out, t)


def _coriolis_core(k: _Model, S, hI, vT, W, out):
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


# --------------------------------------------------------------------------- batching

def _flatten(chain: Chain, *arrays):
    """Broadcast state arrays ``(..., dof)`` and flatten them to ``(B, dof)``."""
    out = []
    for a in arrays:
        a = np.asarray(a, dtype=float)
        if a.ndim == 0 or a.shape[-1] != chain.dof:
            raise ValueError(f"robot {chain.name!r} has {chain.dof} joints: state arrays must have shape "
                             f"(..., {chain.dof}), got {a.shape}")
        out.append(a)
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in out))
    size = math.prod(lead)
    flat = [np.broadcast_to(a, lead + (chain.dof,)).reshape(size, chain.dof) for a in out]
    return lead, flat


MIN_CHUNK = 128
#: Functions whose work is O(dof) per state take chunks of at least this many states (memory permitting,
#: see :data:`MAX_CHUNK_BYTES`): their Python overhead is O(dof) per chunk, so a chunk size that does not
#: shrink with dof keeps their cost per state O(dof).
LINEAR_MIN_CHUNK = 1024
MAX_CHUNK_BYTES = 16 * 2**20


def _chunk_size(chain: Chain, per_state_doubles: int, linear: bool = False) -> int:
    """States per chunk: about :data:`CHUNK_BYTES` of scratch, but at least :data:`MIN_CHUNK`.

    The floor keeps the per-joint calls long on large trees (their Python
    overhead is paid once per chunk); it costs ``MIN_CHUNK`` times the
    per-state scratch (about 40 MB for a 100-joint tree). For O(dof) work
    (``linear``) the floor is :data:`LINEAR_MIN_CHUNK`, capped so that a
    chunk's scratch stays under :data:`MAX_CHUNK_BYTES`.
    """
    per_state = 8 * max(1, per_state_doubles)
    size = max(MIN_CHUNK, int(CHUNK_BYTES // per_state))
    if linear:
        size = max(size, min(LINEAR_MIN_CHUNK, int(MAX_CHUNK_BYTES // per_state)))
    return size


def _run(chain: Chain, core, arrays, per_state_doubles: int, tail: tuple[int, ...], *, linear: bool = False):
    """Apply ``core(model, work, out_chunk, *states_T)`` chunk by chunk.

    ``states_T`` are the chunk's states transposed to ``(dof, B)``; ``core``
    writes the chunk's result into ``out_chunk`` of shape ``(B,) + tail``.
    """
    lead, flat = _flatten(chain, *arrays)
    B = flat[0].shape[0]
    n = chain.dof
    out = np.empty((B,) + tail)
    if B == 0 or n == 0:
        out[...] = 0.0
        return out.reshape(lead + tail)
    k = _model_of(chain)
    size = _chunk_size(chain, per_state_doubles, linear=linear)
    W = _Work(n)
    for start in range(0, B, size):
        stop = min(B, start + size)
        W.B = stop - start
        states = []
        for i, f in enumerate(flat):
            t = W(("state", i), n)
            np.copyto(t, f[start:stop].T)
            states.append(t)
        core(k, W, out[start:stop], *states)
    return out.reshape(lead + tail)


def _vec_out(out, x):
    """Write a ``(n, B)`` kernel result into ``out`` ``(B, n)``."""
    np.copyto(out, x.T)


def _screw_out(out, X):
    """Write a ``(6, n, B)`` kernel result into ``out`` ``(B, n, 6)``."""
    np.copyto(out, X.transpose(2, 1, 0))


def _solve(M, pT):
    """``v = M^-1 p`` per state: ``M`` ``(B, n, n)``, ``pT`` ``(n, B)``; returns ``(n, B)``."""
    return np.linalg.solve(M, pT.T[..., None])[..., 0].T


# --------------------------------------------------------------------------- public kinematics

def current_screws(chain: Chain, q) -> np.ndarray:
    """``s_j(q)``, eq. 26: the home screw moved by the exponentials of its ancestors.

    ``(..., dof) -> (..., dof, 6)``, ``(w; v)`` at the world origin.
    """
    def core(k, W, out, qT):
        R, p = _frames(k, qT, W)
        _screw_out(out, _screws(k, R, p, W))
    return _run(chain, core, (q,), 40 * chain.dof, (chain.dof, 6), linear=True)


def space_jacobian(chain: Chain, q) -> np.ndarray:
    """Space Jacobian ``(..., 6, dof)``: columns are the current screws (eqs. 25-27).

    ``V_n = J(q) v`` only for a serial chain's last link; in a tree column
    ``j`` is nonzero for every link (use the ancestor mask to select).
    """
    return np.swapaxes(current_screws(chain, q), -1, -2)


def link_poses(chain: Chain, q) -> tuple[np.ndarray, np.ndarray]:
    """Displacement ``g_j = (R_j, p_j)`` of each body from its home pose, ``(..., dof, 3, 3)`` and ``(..., dof, 3)``."""
    def core(k, W, out, qT):
        R, p = _frames(k, qT, W)                  # T_j = g_j H_j, so g_j = T_j H_j^-1
        Rt = R.transpose(3, 2, 0, 1)              # (B, n, 3, 3)
        Rg = Rt @ np.swapaxes(k.A, 1, 2)
        pg = p.transpose(2, 1, 0) - (Rg @ k.x[:, :, None])[..., 0]
        out[..., :9] = Rg.reshape(Rg.shape[:2] + (9,))
        out[..., 9:] = pg
    out = _run(chain, core, (q,), 60 * chain.dof, (chain.dof, 12), linear=True)
    return out[..., :9].reshape(out.shape[:-1] + (3, 3)), out[..., 9:]


def link_twists(chain: Chain, q, v) -> np.ndarray:
    """``V_j = sum_{k ancestor of j} s_k v_k`` (eq. 27), ``(..., dof, 6)``."""
    def core(k, W, out, qT, vT):
        R, p = _frames(k, qT, W)
        _screw_out(out, _twists(k, _screws(k, R, p, W), vT, W))
    return _run(chain, core, (q, v), 50 * chain.dof, (chain.dof, 6), linear=True)


def link_inertias(chain: Chain, q) -> np.ndarray:
    """``N_j(q)`` of eq. 32 in the world frame, ``(..., dof, 6, 6)``."""
    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W)
        h = hI[:3].transpose(2, 1, 0)
        I = hI[3:].transpose(2, 1, 0)[..., [[0, 3, 4], [3, 1, 5], [4, 5, 2]]]
        out[...] = spatial_inertia(np.broadcast_to(k.m, h.shape[:-1]), h, I)
    return _run(chain, core, (q,), 120 * chain.dof, (chain.dof, 6, 6), linear=True)


def momentum_coscrews(chain: Chain, q, v) -> np.ndarray:
    """``P_j = N_j V_j`` (eq. 33), ``(..., dof, 6)`` (angular; linear) about the world origin."""
    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        _screw_out(out, _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), W("t", k.n)))
    return _run(chain, core, (q, v), 80 * chain.dof, (chain.dof, 6), linear=True)


def gravity_coscrews(chain: Chain, q) -> np.ndarray:
    """``G_j = (c_j x m_j g; m_j g)``, the gravity wrench on body j about the origin, ``(..., dof, 6)``."""
    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        _screw_out(out, _gravity_k(k, hI[:3], W, W("G", 6, k.n)))
    return _run(chain, core, (q,), 60 * chain.dof, (chain.dof, 6), linear=True)


# --------------------------------------------------------------------------- dynamics

def mass_matrix(chain: Chain, q) -> np.ndarray:
    """M(q), ``(..., dof, dof)``, from the kinetic energy of eqs. 34-35.

    With ``V_j = sum_k s_k v_k`` (eq. 27), ``E_k = 1/2 v^T M v`` gives
    ``M_ik = sum_{j common descendant of i, k} s_i^T N_j s_k = s_i^T N^c_k s_k``
    for ``i`` an ancestor of ``k`` (``N^c`` the composite inertia of the
    subtree), zero for unrelated joints. Symmetric; positive definite unless
    a joint moves a massless subtree.
    """
    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W)
        _mass_core(k, S, hI, W, out)
    n = chain.dof
    return _run(chain, core, (q,), 90 * n + 3 * n * n, (n, n))


def gravity_torque(chain: Chain, q) -> np.ndarray:
    """g(q) in ``tau = M a + C v + g``: ``g_i = -sum_{j >= i} G_j^T s_i`` (eqs. 40-41).

    Equals ``dE_p/dq``; ``(..., dof)``.
    """
    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        _vec_out(out, _gravity_core(k, S, hI[:3], W, W("o", k.n)))
    return _run(chain, core, (q,), 60 * chain.dof, (chain.dof,), linear=True)


def inverse_dynamics(chain: Chain, q, v, a) -> np.ndarray:
    """tau, eq. 41: ``tau_i = sum_{j >= i} dV_j^T N_j s_i + V_j^T N_j [s_i, V_j] - G_j^T s_i``.

    Evaluated as ``tau_i = s_i^T sum_j (N_j dV_j + {V_j, N_j V_j} - G_j)`` with
    the co-bracket ``{V, P} = -ad(V)^T P``, which is the same sum term by term
    (``V^T N [s, V] = {V, N V}^T s``). ``(..., dof)``.
    """
    def core(k, W, out, qT, vT, aT):
        S, hI = _body_state(k, qT, W)
        _vec_out(out, _rnea_core(k, S, hI, vT, aT, W, W("o", k.n)))
    return _run(chain, core, (q, v, a), 110 * chain.dof, (chain.dof,), linear=True)


def coriolis_matrix(chain: Chain, q, v) -> np.ndarray:
    """C(q, v) with ``dM/dt = C + C^T`` and ``C v`` the velocity terms of eq. 41.

    The Christoffel-consistent factorisation (the one Pinocchio's
    ``computeCoriolisMatrix`` returns): ``C = sum_j J_j^T (N_j dJ_j/dt + B_j J_j)``
    with ``B_j = 1/2 ({V_j, .}N_j - N_j [V_j, .] + {., N_j V_j})``, so that
    ``B_j + B_j^T = dN_j/dt = -ad^T(V_j) N_j - N_j ad(V_j)``; columns of
    ``dJ/dt`` are ``[V_k, s_k]`` (the bracket terms of eq. 39). Accumulated
    over subtrees: ``C_ik = s_i^T (N^c_k ds_k + B^c_k s_k)`` for ``i`` an
    ancestor of ``k``, ``(N^c_i s_i)^T ds_k + (B^c_i^T s_i)^T s_k`` for ``k`` an
    ancestor of ``i``. ``(..., dof, dof)``.

    With ``N = [[I, [h]], [-[h], m 1]]`` and ``V = (w; v)`` the 6x6 ``B_j``
    has two nonzero blocks only, ``B_j = [[S_j - 1/2 [I w + h x v], 0], [-[w x h + m v], 0]]``
    with the symmetric ``S_j = 1/2 ([w] I - I [w] - h v^T - v h^T) + (h.v) 1``,
    so the engine accumulates 12 numbers per body instead of 36.
    """
    n = chain.dof

    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        _coriolis_core(k, S, hI, vT, W, out)
    return _run(chain, core, (q, v), 200 * n + 5 * n * n, (n, n))


def kinetic_energy(chain: Chain, q, v) -> np.ndarray:
    """``E_k = sum_j 1/2 V_j^T N_j V_j`` (eq. 35), ``(...)``."""
    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        t = W("t", k.n)
        P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), t)
        e = _kdot(V, P, W("o", k.n), t)
        out[...] = 0.5 * np.sum(e, axis=0)
    return _run(chain, core, (q, v), 80 * chain.dof, (), linear=True)


def _potential(k, hI, W):
    """``E_p = -sum_j h_j . g``, ``(B,)``."""
    hs = np.sum(hI[:3], axis=1)                   # (3, B)
    return -(k.g @ hs)


def potential_energy(chain: Chain, q) -> np.ndarray:
    """``E_p = -sum_j m_j g . c_j`` (eq. 36 with the sign fixed; Pinocchio's zero), ``(...)``.

    With ``g = (0, 0, -9.81)`` this is ``sum_j m_j 9.81 z_j``. (The paper's
    printed ``g~^T c~`` of eq. 37 has the opposite sign; see :mod:`phasescrew.literal`.)
    """
    def core(k, W, out, qT):
        S, hI = _body_state(k, qT, W, inertia=False)
        out[...] = _potential(k, hI, W)
    return _run(chain, core, (q,), 60 * chain.dof, (), linear=True)


def momentum(chain: Chain, q, v) -> np.ndarray:
    """Generalised momentum ``p_i = dL/dv_i = sum_{j >= i} s_i^T N_j V_j`` (eq. A4, eq. 33), ``= M v``."""
    def core(k, W, out, qT, vT):
        S, hI = _body_state(k, qT, W)
        V = _twists(k, S, vT, W)
        t = W("t", k.n)
        P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, k.n), t)
        _subtree_sum(k, P)
        _vec_out(out, _kdot(S, P, W("o", k.n), t))
    return _run(chain, core, (q, v), 80 * chain.dof, (chain.dof,), linear=True)


def _check_regular(chain: Chain) -> None:
    if chain.singular_joints:
        raise SingularMassMatrixError(chain.singular_joints, chain.name)


def _velocity_core(k, W, S, hI, pT):
    """``v = M^-1 p`` ``(n, B)`` from the chunk's body state."""
    M = _mass_core(k, S, hI, W, W.first("M", k.n, k.n))
    return _solve(M, pT)


def hamiltonian(chain: Chain, q, p) -> np.ndarray:
    """``H = 1/2 p^T M^-1 p + E_p`` (eq. 42, the Legendre transform of eq. A1), ``(...)``.

    Raises :class:`~phasescrew.SingularMassMatrixError` when M is singular.
    """
    _check_regular(chain)

    def core(k, W, out, qT, pT):
        S, hI = _body_state(k, qT, W)
        v = _velocity_core(k, W, S, hI, pT)
        out[...] = 0.5 * np.sum(pT * v, axis=0) + _potential(k, hI, W)
    n = chain.dof
    return _run(chain, core, (q, p), 90 * n + 5 * n * n, ())


def dH_dp(chain: Chain, q, p) -> np.ndarray:
    """``dH/dp = v = M(q)^-1 p`` (eqs. 43, 46), ``(..., dof)``."""
    _check_regular(chain)
    n = chain.dof

    def core(k, W, out, qT, pT):
        S, hI = _body_state(k, qT, W)
        _vec_out(out, _velocity_core(k, W, S, hI, pT))
    return _run(chain, core, (q, p), 90 * n + 5 * n * n, (n,))


def _dH_dq_core(k, W, qT, pT):
    """``dH/dq`` ``(n, B)``: eq. 47 with ``N_i^-1 P_i = V_i``."""
    n = k.n
    S, hI = _body_state(k, qT, W)
    v = W("v", n)
    np.copyto(v, _velocity_core(k, W, S, hI, pT))
    V = _twists(k, S, v, W)
    t = W("t", n)
    P = _apply_inertia(k.m_c, hI[:3], hI[3:], V, W("P", 6, n), t)
    _subtree_sum(k, P)
    sV = _bracket(S, V, W("Sdot", 6, n), t)
    out = _kdot(sV, P, W("o", n), t)             # sum_{j >= i} P_j^T [s_i, V_i]
    g = _gravity_core(k, S, hI[:3], W, W("g", n))  # = -sum_{j >= i} G_j^T s_i
    return _add(out, g, out=out)


def dH_dq(chain: Chain, q, p) -> np.ndarray:
    """``dH/dq`` at fixed p, eq. 47: ``sum_{j >= i} P_j^T [s_i, V_i] - G_j^T s_i``.

    ``V_i = M^-1``-determined twist of link i (the paper's ``N_i^-1 P_i``).
    Equals ``g - C^T v``. ``(..., dof)``.
    """
    _check_regular(chain)
    n = chain.dof

    def core(k, W, out, qT, pT):
        _vec_out(out, _dH_dq_core(k, W, qT, pT))
    return _run(chain, core, (q, p), 110 * n + 5 * n * n, (n,))


def momentum_rate(chain: Chain, q, p, tau) -> np.ndarray:
    """``dp/dt = tau - dH/dq`` (eq. 48): ``tau_i + sum_{j >= i} G_j^T s_i - P_j^T [s_i, V_i]``."""
    _check_regular(chain)
    n = chain.dof

    def core(k, W, out, qT, pT, tauT):
        d = _dH_dq_core(k, W, qT, pT)
        _vec_out(out, _sub(tauT, d, out=d))
    return _run(chain, core, (q, p, tau), 110 * n + 5 * n * n, (n,))
