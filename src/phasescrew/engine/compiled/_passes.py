"""The per-state passes of the compiled kernels: a forward pass over the joints (parents first) and a
backward pass (children first), fused per quantity, with the paper's formulas in their docstrings.

The paper's sums ``sum_{j >= i}`` run over the subtree of joint ``i``
(``X^c`` below: the composite, summed children first), so trees and the
paper's serial chains are one code; every motion column ``c`` of joint ``j``
uses the body twist ``V_j`` (``ds_c/dt = [V_j, s_c]``, :mod:`._table`).
Workspace names as in :mod:`._state`.
"""

from __future__ import annotations

from numba import njit

from ._state import (HELPER, PASS, apply_inertia, body_inertia, bracket, cobracket, first_moment, flag, joint_frame,
                     joint_screws)
from ._table import MASS, MC, NV, PARENT, REF, VI

__all__ = ["kinematics", "gravity_state", "twist", "rnea_pass", "composite", "mass_lower", "mass_state",
           "coriolis_state", "momenta", "potential", "hamilton_pass"]


@njit(**PASS)
def kinematics(jint, jflt, cols, q, fr, sw, bi, o, tmp, inertia):
    """Frames ``T_j``, screws ``s_c`` (eq. 26) and body inertias (eq. 32; the first moments only unless ``inertia``)."""
    for j in range(jint.shape[0]):
        joint_frame(jint, jflt, q, j, fr, o, tmp)
        joint_screws(jint, jflt, cols, j, fr, sw)
        if inertia:
            body_inertia(jflt, j, fr, bi)
        else:
            first_moment(jflt, j, fr, bi)


@njit(**HELPER)
def gravity_columns(jint, jflt, grav, sw, hc, j, out):
    """``out_c -= s_c . G^c_j`` for joint j's columns, ``G^c = (h^c x g; m^c g)`` (eqs. 40-41)."""
    mc = jflt[j, MC]
    h0, h1, h2 = hc[j, 0], hc[j, 1], hc[j, 2]
    G0, G1, G2 = h1 * grav[2] - h2 * grav[1], h2 * grav[0] - h0 * grav[2], h0 * grav[1] - h1 * grav[0]
    g0, g1, g2 = grav[0] * mc, grav[1] * mc, grav[2] * mc
    vi = jint[j, VI]
    for c in range(vi, vi + jint[j, NV]):
        out[c] -= sw[c, 0] * G0 + sw[c, 1] * G1 + sw[c, 2] * G2 + sw[c, 3] * g0 + sw[c, 4] * g1 + sw[c, 5] * g2


@njit(**PASS)
def gravity_state(jint, jflt, cols, grav, q, out, fr, sw, bi, o, tmp):
    """``g_i = -s_i . G^c_i`` (eqs. 40-41 at rest; ``= dE_p/dq``), ``G^c`` from the subtree's first moment."""
    kinematics(jint, jflt, cols, q, fr, sw, bi, o, tmp, flag(False, q))
    out[:] = 0.0
    for j in range(jint.shape[0] - 1, -1, -1):
        gravity_columns(jint, jflt, grav, sw, bi, j, out)
        par = jint[j, PARENT]
        if par >= 0:
            bi[par, 0] += bi[j, 0]
            bi[par, 1] += bi[j, 1]
            bi[par, 2] += bi[j, 2]


@njit(**HELPER)
def twist(jint, sw, v, j, Vb):
    """``V_j = V_parent + sum_c s_c v_c`` over joint j's columns (eq. 27)."""
    par = jint[j, PARENT]
    for k in range(6):
        Vb[j, k] = Vb[par, k] if par >= 0 else 0.0
    vi = jint[j, VI]
    for c in range(vi, vi + jint[j, NV]):
        vc = v[c]
        for k in range(6):
            Vb[j, k] += sw[c, k] * vc


@njit(**PASS)
def rnea_pass(jint, jflt, grav, sw, bi, v, a, has_a, Vb, Ab, Fb, out):
    """tau (eq. 41) on computed kinematics: ``tau_i = s_i . sum_{j >= i} F_j``; ``a`` is read only if ``has_a``.

    ``F_j = N_j dV_j + {V_j, N_j V_j} - G_j`` with ``dV_j = dV_parent + sum_c
    (s_c a_c + [V_j, s_c] v_c)`` and ``G_j = (h_j x g; m_j g)``; ``s_i^T F`` is
    eq. 41's ``dV^T N s_i + V^T N [s_i, V] - G^T s_i`` term by term (the co-bracket identity).
    """
    n = jint.shape[0]
    for j in range(n):
        twist(jint, sw, v, j, Vb)
        par = jint[j, PARENT]
        V0, V1, V2, V3, V4, V5 = Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5]
        A0 = A1 = A2 = A3 = A4 = A5 = 0.0
        if par >= 0:
            A0, A1, A2, A3, A4, A5 = Ab[par, 0], Ab[par, 1], Ab[par, 2], Ab[par, 3], Ab[par, 4], Ab[par, 5]
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            vc = v[c]
            d0, d1, d2, d3, d4, d5 = bracket(V0, V1, V2, V3, V4, V5,
                                             sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            ac = a[c] if has_a else 0.0
            A0 += d0 * vc + sw[c, 0] * ac
            A1 += d1 * vc + sw[c, 1] * ac
            A2 += d2 * vc + sw[c, 2] * ac
            A3 += d3 * vc + sw[c, 3] * ac
            A4 += d4 * vc + sw[c, 4] * ac
            A5 += d5 * vc + sw[c, 5] * ac
        Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5] = A0, A1, A2, A3, A4, A5
        m = jflt[j, MASS]
        P = apply_inertia(m, bi, j, V0, V1, V2, V3, V4, V5)
        NA = apply_inertia(m, bi, j, A0, A1, A2, A3, A4, A5)
        Q = cobracket(V0, V1, V2, V3, V4, V5, P[0], P[1], P[2], P[3], P[4], P[5])
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        Fb[j, 0] = NA[0] + Q[0] - (h1 * grav[2] - h2 * grav[1])
        Fb[j, 1] = NA[1] + Q[1] - (h2 * grav[0] - h0 * grav[2])
        Fb[j, 2] = NA[2] + Q[2] - (h0 * grav[1] - h1 * grav[0])
        Fb[j, 3] = NA[3] + Q[3] - grav[0] * m
        Fb[j, 4] = NA[4] + Q[4] - grav[1] * m
        Fb[j, 5] = NA[5] + Q[5] - grav[2] * m
    for j in range(n - 1, -1, -1):
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            out[c] = (sw[c, 0] * Fb[j, 0] + sw[c, 1] * Fb[j, 1] + sw[c, 2] * Fb[j, 2]
                      + sw[c, 3] * Fb[j, 3] + sw[c, 4] * Fb[j, 4] + sw[c, 5] * Fb[j, 5])
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(6):
                Fb[par, k] += Fb[j, k]


@njit(**PASS)
def composite(jint, bi, bc):
    """``bc_j = sum_{k in subtree(j)} bi_k`` (composite ``[h; I]``; the composite mass is a constant)."""
    for j in range(jint.shape[0]):
        for k in range(9):
            bc[j, k] = bi[j, k]
    for j in range(jint.shape[0] - 1, -1, -1):
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(9):
                bc[par, k] += bc[j, k]


@njit(**PASS)
def mass_lower(jflt, colj, lam, sw, bc, M):
    """Lower triangle of M: ``M_ca = s_a . N^c_j s_c`` for ``a`` ancestor-or-self of column ``c`` (eqs. 34-35).

    From ``E_k = 1/2 sum_j V_j^T N_j V_j`` with ``V_j = sum s_c v_c``: ``M_ac =
    sum_{j below both} s_a^T N_j s_c = s_a^T N^c_{j(c)} s_c``; unrelated columns give 0.
    """
    for c in range(M.shape[0]):
        j = colj[c]
        Y = apply_inertia(jflt[j, MC], bc, j, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
        a = c
        while a >= 0:
            M[c, a] = (sw[a, 0] * Y[0] + sw[a, 1] * Y[1] + sw[a, 2] * Y[2]
                       + sw[a, 3] * Y[3] + sw[a, 4] * Y[4] + sw[a, 5] * Y[5])
            a = lam[a]


@njit(**PASS)
def mass_state(jint, jflt, cols, colj, lam, q, fr, sw, bi, bc, o, tmp, M):
    """M(q) ``(nv, nv)`` into ``M`` (the composite-inertia form of eqs. 34-35, :func:`mass_lower`), mirrored.

    Only the entries of related columns are written: ``M`` must hold zeros elsewhere.
    """
    kinematics(jint, jflt, cols, q, fr, sw, bi, o, tmp, flag(True, q))
    composite(jint, bi, bc)
    mass_lower(jflt, colj, lam, sw, bc, M)
    for c in range(M.shape[0]):
        a = lam[c]
        while a >= 0:
            M[a, c] = M[c, a]
            a = lam[a]


@njit(**PASS)
def coriolis_state(jint, jflt, cols, colj, lam, q, v, out, fr, sw, bi, Vb, sd, K, o, tmp):
    """C(q, v), Christoffel-consistent: ``dM/dt = C + C^T``, ``C v`` the velocity terms of eq. 41.

    ``C = sum_j J_j^T (N_j dJ_j/dt + B_j J_j)`` with ``dJ/dt`` columns ``ds_c = [V_j(c), s_c]`` (eq. 39)
    and ``B_j = 1/2 ({V_j, .} N_j - N_j [V_j, .] + {., N_j V_j})`` (``B + B^T = dN/dt``). For the
    structured ``N``, ``B_j = [[S_j - 1/2 [P_j], 0], [-[b_j], 0]]`` with ``S_j = 1/2 ([w] I - I [w] - h v^T
    - v h^T) + (h.v) 1``, ``P_j = I w + h x v``, ``b_j = w x h + m v`` (12 numbers, summed over subtrees):

    * ``C_ac = s_a . (N^c_j ds_c + B^c_j s_c)`` for ``a`` an ancestor-or-same-joint column of ``c``;
    * ``C_ca = (N^c_j s_c) . ds_a + (B^c_j^T s_c)_ang . w_a`` for ``a`` a strict ancestor of ``c``'s joint.

    Only the entries of related columns are written: ``out`` must hold zeros elsewhere.
    """
    n = jint.shape[0]
    kinematics(jint, jflt, cols, q, fr, sw, bi, o, tmp, flag(True, q))
    for j in range(n):
        twist(jint, sw, v, j, Vb)
        w0, w1, w2, u0, u1, u2 = Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5]
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            d = bracket(w0, w1, w2, u0, u1, u2, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            for k in range(6):
                sd[c, k] = d[k]
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        Ixx, Iyy, Izz, Ixy, Ixz, Iyz = bi[j, 3], bi[j, 4], bi[j, 5], bi[j, 6], bi[j, 7], bi[j, 8]
        m = jflt[j, MASS]
        hv = h0 * u0 + h1 * u1 + h2 * u2
        E00 = w1 * Ixz - w2 * Ixy                          # E = [w] I
        E01 = w1 * Iyz - w2 * Iyy
        E02 = w1 * Izz - w2 * Iyz
        E10 = w2 * Ixx - w0 * Ixz
        E11 = w2 * Ixy - w0 * Iyz
        E12 = w2 * Ixz - w0 * Izz
        E20 = w0 * Ixy - w1 * Ixx
        E21 = w0 * Iyy - w1 * Ixy
        E22 = w0 * Iyz - w1 * Ixz
        K[j, 0] = E00 - h0 * u0 + hv                       # S, packed xx yy zz xy xz yz
        K[j, 1] = E11 - h1 * u1 + hv
        K[j, 2] = E22 - h2 * u2 + hv
        K[j, 3] = (E01 + E10 - h0 * u1 - u0 * h1) * 0.5
        K[j, 4] = (E02 + E20 - h0 * u2 - u0 * h2) * 0.5
        K[j, 5] = (E12 + E21 - h1 * u2 - u1 * h2) * 0.5
        K[j, 6] = Ixx * w0 + Ixy * w1 + Ixz * w2 + h1 * u2 - h2 * u1   # P_ang = I w + h x v
        K[j, 7] = Ixy * w0 + Iyy * w1 + Iyz * w2 + h2 * u0 - h0 * u2
        K[j, 8] = Ixz * w0 + Iyz * w1 + Izz * w2 + h0 * u1 - h1 * u0
        K[j, 9] = w1 * h2 - w2 * h1 + u0 * m                # b = w x h + m v
        K[j, 10] = w2 * h0 - w0 * h2 + u1 * m
        K[j, 11] = w0 * h1 - w1 * h0 + u2 * m
    for j in range(n - 1, -1, -1):                          # composites: N^c (bi), B^c (K)
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(9):
                bi[par, k] += bi[j, k]
            for k in range(12):
                K[par, k] += K[j, k]
    for c in range(out.shape[0]):
        j = colj[c]
        mc = jflt[j, MC]
        sw0, sw1, sw2 = sw[c, 0], sw[c, 1], sw[c, 2]
        F = apply_inertia(mc, bi, j, sd[c, 0], sd[c, 1], sd[c, 2], sd[c, 3], sd[c, 4], sd[c, 5])
        Y = apply_inertia(mc, bi, j, sw0, sw1, sw2, sw[c, 3], sw[c, 4], sw[c, 5])
        Sw0 = K[j, 0] * sw0 + K[j, 3] * sw1 + K[j, 4] * sw2
        Sw1 = K[j, 3] * sw0 + K[j, 1] * sw1 + K[j, 5] * sw2
        Sw2 = K[j, 4] * sw0 + K[j, 5] * sw1 + K[j, 2] * sw2
        X0 = (K[j, 7] * sw2 - K[j, 8] * sw1) * 0.5          # 1/2 P^c x w_s
        X1 = (K[j, 8] * sw0 - K[j, 6] * sw2) * 0.5
        X2 = (K[j, 6] * sw1 - K[j, 7] * sw0) * 0.5
        b0, b1, b2 = K[j, 9], K[j, 10], K[j, 11]
        F0, F1, F2 = F[0] + Sw0 - X0, F[1] + Sw1 - X1, F[2] + Sw2 - X2     # N^c ds + B^c s
        F3 = F[3] - (b1 * sw2 - b2 * sw1)
        F4 = F[4] - (b2 * sw0 - b0 * sw2)
        F5 = F[5] - (b0 * sw1 - b1 * sw0)
        L0 = Sw0 + X0 + b1 * sw[c, 5] - b2 * sw[c, 4]     # (B^c^T s)_ang
        L1 = Sw1 + X1 + b2 * sw[c, 3] - b0 * sw[c, 5]
        L2 = Sw2 + X2 + b0 * sw[c, 4] - b1 * sw[c, 3]
        vi = jint[j, VI]
        for a in range(vi, vi + jint[j, NV]):
            out[a, c] = (sw[a, 0] * F0 + sw[a, 1] * F1 + sw[a, 2] * F2
                         + sw[a, 3] * F3 + sw[a, 4] * F4 + sw[a, 5] * F5)
        a = lam[vi]
        while a >= 0:
            out[a, c] = (sw[a, 0] * F0 + sw[a, 1] * F1 + sw[a, 2] * F2
                         + sw[a, 3] * F3 + sw[a, 4] * F4 + sw[a, 5] * F5)
            out[c, a] = (Y[0] * sd[a, 0] + Y[1] * sd[a, 1] + Y[2] * sd[a, 2] + Y[3] * sd[a, 3]
                         + Y[4] * sd[a, 4] + Y[5] * sd[a, 5] + L0 * sw[a, 0] + L1 * sw[a, 1] + L2 * sw[a, 2])
            a = lam[a]


@njit(**PASS)
def momenta(jint, jflt, sw, bi, v, Vb, Pb):
    """``V_j`` (eq. 27) and ``P_j = N_j V_j`` (eq. 33) of every body; returns ``E_k = 1/2 sum V_j . P_j`` (eq. 35)."""
    ek = 0.0
    for j in range(jint.shape[0]):
        twist(jint, sw, v, j, Vb)
        P = apply_inertia(jflt[j, MASS], bi, j, Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5])
        e = 0.0
        for k in range(6):
            Pb[j, k] = P[k]
            e += Vb[j, k] * P[k]
        ek += e
    return 0.5 * ek


@njit(**PASS)
def potential(jint, jflt, grav, bi, o):
    """``E_p = -g . sum_j h_j`` at the world origin: ``h_j`` about the reference point plus ``m o`` (eq. 36, sign
    fixed), the subtree masses of the roots with a reference point times its position."""
    s0 = s1 = s2 = 0.0
    for j in range(jint.shape[0]):
        s0 += bi[j, 0]
        s1 += bi[j, 1]
        s2 += bi[j, 2]
    for j in range(jint.shape[0]):
        r = jint[j, REF]
        if jint[j, PARENT] < 0 and r >= 0:
            mr = jflt[j, MC]
            s0 += mr * o[r, 0]
            s1 += mr * o[r, 1]
            s2 += mr * o[r, 2]
    return -(grav[0] * s0 + grav[1] * s1 + grav[2] * s2)


@njit(**PASS)
def hamilton_pass(jint, jflt, grav, sw, bi, v, Vb, Pb, out):
    """``out_c = dH/dq_c = g_c - (C^T v)_c`` with ``(C^T v)_c = [V_j, s_c] . P^c_j`` (eq. 47 with ``N^-1 P = V``).

    ``C^T v = sum_j dJ_j^T N_j V_j`` (``B_j^T V_j = 0``), i.e. eq. 47's
    ``sum_{j >= i} P_j^T [s_i, V_i]``; on a floating or planar joint the
    value that makes ``dp/dt = tau - dH/dq`` hold with ``p = M v`` (see :mod:`phasescrew.engine.numpy.hamiltonian`).
    """
    momenta(jint, jflt, sw, bi, v, Vb, Pb)
    out[:] = 0.0
    for j in range(jint.shape[0] - 1, -1, -1):
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            d = bracket(Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5],
                        sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            out[c] -= (d[0] * Pb[j, 0] + d[1] * Pb[j, 1] + d[2] * Pb[j, 2]
                       + d[3] * Pb[j, 3] + d[4] * Pb[j, 4] + d[5] * Pb[j, 5])
        gravity_columns(jint, jflt, grav, sw, bi, j, out)
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(6):
                Pb[par, k] += Pb[j, k]
            for k in range(3):
                bi[par, k] += bi[j, k]
