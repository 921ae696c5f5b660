"""Batched vector algebra and tree sweeps of the numpy engine, component-major.

Vectors are ``(3, n, B)``, screws ``(6, n, B)``, packed symmetric 3x3
matrices ``(6, n, B)`` in the order ``xx yy zz xy xz yz``; ``n`` joints, ``B``
states. Every function writes into ``out`` (and a scratch ``t`` of ``(n, B)``)
so that no temporary is allocated per call.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .._model import ColumnModel

__all__ = ["solve_states"]

_mul, _add, _sub = np.multiply, np.add, np.subtract


def solve_states(M, b) -> np.ndarray:
    """``x = M^-1 b`` per state, ``M`` ``(..., n, n)``, ``b`` ``(..., n)`` (leading axes broadcast); ``(..., n)``.

    Non-finite states are contained: a state whose ``M`` or ``b`` holds NaN or
    inf gets NaN, and so does a state whose ``M`` is exactly singular, where
    numpy's batched solve raises ``LinAlgError`` for the whole batch. The
    other states are solved as one stack, by the same LAPACK call per matrix
    as alone, so their results are bitwise those they have alone. Only when a
    finite state is exactly singular (rare: a massless subtree is refused
    before, :class:`~phasescrew.SingularMassMatrixError`) are the finite
    states solved one by one to find it.
    """
    M = np.asarray(M, dtype=float)
    b = np.asarray(b, dtype=float)
    lead = np.broadcast_shapes(M.shape[:-2], b.shape[:-1])
    n = b.shape[-1]
    M = np.broadcast_to(M, lead + M.shape[-2:])
    b = np.broadcast_to(b, lead + (n,))
    try:
        if np.isfinite(M).all() and np.isfinite(b).all():
            return np.linalg.solve(M, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        pass
    Mf, bf = M.reshape((-1, n, n)), b.reshape((-1, n))
    out = np.full(bf.shape, np.nan)
    good = np.flatnonzero(np.isfinite(Mf).all(axis=(1, 2)) & np.isfinite(bf).all(axis=1))
    try:
        out[good] = np.linalg.solve(Mf[good], bf[good][..., None])[..., 0]
    except np.linalg.LinAlgError:
        for i in good:                                  # the exceptional path only: find the singular state(s)
            try:
                out[i] = np.linalg.solve(Mf[i], bf[i])
            except np.linalg.LinAlgError:
                pass
    return out.reshape(lead + (n,))

_SYM = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))     # packed symmetric 3x3: xx yy zz xy xz yz
_SYM_INDEX = {(0, 0): 0, (1, 1): 1, (2, 2): 2, (0, 1): 3, (1, 0): 3, (0, 2): 4, (2, 0): 4, (1, 2): 5, (2, 1): 5}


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

def _subtree_sum(k: ColumnModel, X):
    """In place: ``X_i <- sum_{j descendant of i} X_j`` along the joint axis 1."""
    for j in range(k.n - 1, -1, -1):
        par = k.parents[j]
        if par >= 0:
            _add(X[:, par], X[:, j], out=X[:, par])
    return X


def _root_sum(k: ColumnModel, X):
    """In place: ``X_j <- sum_{i ancestor-or-self of j} X_i`` along axis 1."""
    for j in range(k.n):
        par = k.parents[j]
        if par >= 0:
            _add(X[:, j], X[:, par], out=X[:, j])
    return X
