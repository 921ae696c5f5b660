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

from ._state import (HELPER, PASS, apply_inertia, body_inertia, bracket, cobracket, first_moment, flag,
                     joint_cos_sin, joint_frame_at, joint_screws)
from ._table import MASS, MC, NV, PARENT, REF, VI

__all__ = ["kinematics", "gravity_state", "twist", "rnea_pass", "composite", "mass_lower", "mass_state",
           "coriolis_state", "momenta", "potential", "hamilton_pass", "aba_pass"]


@njit(**PASS)
def kinematics(jint, jflt, cols, q, fr, sw, bi, o, tmp, inertia):
    """Frames ``T_j``, screws ``s_c`` (eq. 26) and body inertias (eq. 32; the first moments only unless ``inertia``).

    Every joint's ``(cos, sin)`` (:func:`._state.joint_cos_sin`) first, held in ``fr[j, 10:12]`` until the frame
    ``T_j`` overwrites them (read into locals before :func:`._state.joint_frame_at` writes ``fr[j]``): they do not
    depend on each other, and out of the chain of frames (each waiting on its parent's) they overlap instead of
    adding their latency to it (tiago_dual, 101 joints: 7.5 -> 5.1 µs per state; a 7-joint arm alike)."""
    n = jint.shape[0]
    for j in range(n):
        fr[j, 10], fr[j, 11] = joint_cos_sin(jint, jflt, q, j)
    for j in range(n):
        joint_frame_at(jint, jflt, q, j, fr, o, tmp, fr[j, 10], fr[j, 11])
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


@njit(**PASS)
def aba_pass(jint, jflt, grav, colj, lam, sw, bi, v, tau, Vb, sd, IA, pA, U, A, Du, out):
    """``out = M^-1 (tau - C v - g)`` (eq. 41 solved for the acceleration) by the articulated-body algorithm.

    Featherstone's ABA (O(nv) per state) on the column tree ``lam``, in the world-aligned frame of the
    screws, so no transform between bodies: every motion column ``c`` is a one-column joint; joint ``j``'s
    body ``N_j`` (eq. 32) and the velocity-product acceleration ``a^v_j = sum_c [V_j, s_c] v_c`` (eq. 39's
    brackets, :func:`rnea_pass`'s) ride on its last column, the columns before it carry neither (massless
    links between the columns of a ball, planar or free joint: the same equations of motion). Children
    first, from ``I^A_c = N_j`` and ``p^A_c = {V_j, N_j V_j} - G_j`` (the velocity and gravity terms of
    :func:`rnea_pass`) on a joint's last column and zero on the others::

        U_c = I^A_c s_c,   D_c = s_c . U_c,   u_c = tau_c - s_c . p^A_c - U_c . a^v_c
        I^A_lam(c) += I^A_c - U_c U_c^T / D_c
        p^A_lam(c) += p^A_c + I^A_c a^v_c + U_c u_c / D_c

    then, parents first, ``dv_c = (u_c - U_c . A_lam(c)) / D_c`` and ``A_c = A_lam(c) + a^v_c + s_c dv_c``
    (``A`` at a joint's last column is :func:`rnea_pass`'s ``dV_j/dt``). The result satisfies ``tau = M out
    + C v + g`` with the M of :func:`mass_lower` and the bias of :func:`rnea_pass` (the identity the tests
    check); a state with a singular ``M`` gives inf or nan (``D_c = 0``), as the LTDL solve does.

    Workspace (:func:`._state.aba_work`): ``IA`` ``(nv, 21)`` the upper triangle of each symmetric 6x6
    ``I^A_c`` row by row; ``pA``, ``U``, ``A`` ``(nv, 6)``; ``Du`` ``(nv, 2)``: ``D_c`` and ``u_c``;
    ``sd`` ``(nv, 6)``: ``a^v`` on each joint's last column, zero on its other columns.
    """
    nv = sw.shape[0]
    for j in range(jint.shape[0]):
        twist(jint, sw, v, j, Vb)
        V0, V1, V2, V3, V4, V5 = Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5]
        vi = jint[j, VI]
        last = vi + jint[j, NV] - 1
        for k in range(6):
            sd[last, k] = 0.0
        for c in range(vi, last + 1):
            vc = v[c]
            d = bracket(V0, V1, V2, V3, V4, V5, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            for k in range(6):
                sd[last, k] += d[k] * vc
                pA[c, k] = 0.0
            if c < last:
                for k in range(6):
                    sd[c, k] = 0.0
                for k in range(21):
                    IA[c, k] = 0.0
        m = jflt[j, MASS]
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        N = IA[last]                                   # N_j (eq. 32), packed
        N[0], N[1], N[2], N[3], N[4], N[5] = bi[j, 3], bi[j, 6], bi[j, 7], 0.0, -h2, h1
        N[6], N[7], N[8], N[9], N[10] = bi[j, 4], bi[j, 8], h2, 0.0, -h0
        N[11], N[12], N[13], N[14] = bi[j, 5], -h1, h0, 0.0
        N[15], N[16], N[17], N[18], N[19], N[20] = m, 0.0, 0.0, m, 0.0, m
        P = apply_inertia(m, bi, j, V0, V1, V2, V3, V4, V5)
        Q = cobracket(V0, V1, V2, V3, V4, V5, P[0], P[1], P[2], P[3], P[4], P[5])
        pA[last, 0] = Q[0] - (h1 * grav[2] - h2 * grav[1])
        pA[last, 1] = Q[1] - (h2 * grav[0] - h0 * grav[2])
        pA[last, 2] = Q[2] - (h0 * grav[1] - h1 * grav[0])
        pA[last, 3] = Q[3] - grav[0] * m
        pA[last, 4] = Q[4] - grav[1] * m
        pA[last, 5] = Q[5] - grav[2] * m
    for c in range(nv - 1, -1, -1):
        Ic = IA[c]
        I00, I01, I02, I03, I04, I05 = Ic[0], Ic[1], Ic[2], Ic[3], Ic[4], Ic[5]
        I11, I12, I13, I14, I15 = Ic[6], Ic[7], Ic[8], Ic[9], Ic[10]
        I22, I23, I24, I25 = Ic[11], Ic[12], Ic[13], Ic[14]
        I33, I34, I35 = Ic[15], Ic[16], Ic[17]
        I44, I45 = Ic[18], Ic[19]
        I55 = Ic[20]
        s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
        a0, a1, a2, a3, a4, a5 = sd[c, 0], sd[c, 1], sd[c, 2], sd[c, 3], sd[c, 4], sd[c, 5]
        U0 = I00 * s0 + I01 * s1 + I02 * s2 + I03 * s3 + I04 * s4 + I05 * s5
        U1 = I01 * s0 + I11 * s1 + I12 * s2 + I13 * s3 + I14 * s4 + I15 * s5
        U2 = I02 * s0 + I12 * s1 + I22 * s2 + I23 * s3 + I24 * s4 + I25 * s5
        U3 = I03 * s0 + I13 * s1 + I23 * s2 + I33 * s3 + I34 * s4 + I35 * s5
        U4 = I04 * s0 + I14 * s1 + I24 * s2 + I34 * s3 + I44 * s4 + I45 * s5
        U5 = I05 * s0 + I15 * s1 + I25 * s2 + I35 * s3 + I45 * s4 + I55 * s5
        Y0 = Y1 = Y2 = Y3 = Y4 = Y5 = 0.0
        if c == nv - 1 or colj[c + 1] != colj[c]:           # the joint's last column: its body and a^v
            Y0 = I00 * a0 + I01 * a1 + I02 * a2 + I03 * a3 + I04 * a4 + I05 * a5
            Y1 = I01 * a0 + I11 * a1 + I12 * a2 + I13 * a3 + I14 * a4 + I15 * a5
            Y2 = I02 * a0 + I12 * a1 + I22 * a2 + I23 * a3 + I24 * a4 + I25 * a5
            Y3 = I03 * a0 + I13 * a1 + I23 * a2 + I33 * a3 + I34 * a4 + I35 * a5
            Y4 = I04 * a0 + I14 * a1 + I24 * a2 + I34 * a3 + I44 * a4 + I45 * a5
            Y5 = I05 * a0 + I15 * a1 + I25 * a2 + I35 * a3 + I45 * a4 + I55 * a5
        U[c, 0], U[c, 1], U[c, 2], U[c, 3], U[c, 4], U[c, 5] = U0, U1, U2, U3, U4, U5
        D = s0 * U0 + s1 * U1 + s2 * U2 + s3 * U3 + s4 * U4 + s5 * U5
        u = (tau[c] - (s0 * pA[c, 0] + s1 * pA[c, 1] + s2 * pA[c, 2] + s3 * pA[c, 3] + s4 * pA[c, 4]
                       + s5 * pA[c, 5]) - (U0 * a0 + U1 * a1 + U2 * a2 + U3 * a3 + U4 * a4 + U5 * a5))
        Du[c, 0] = D
        Du[c, 1] = u
        par = lam[c]
        if par < 0:
            continue
        f = u / D
        Ip = IA[par]
        i = 0
        for r in range(6):
            wr = U[c, r] / D
            for k in range(r, 6):
                Ip[i] += Ic[i] - wr * U[c, k]
                i += 1
        pA[par, 0] += pA[c, 0] + Y0 + U0 * f
        pA[par, 1] += pA[c, 1] + Y1 + U1 * f
        pA[par, 2] += pA[c, 2] + Y2 + U2 * f
        pA[par, 3] += pA[c, 3] + Y3 + U3 * f
        pA[par, 4] += pA[c, 4] + Y4 + U4 * f
        pA[par, 5] += pA[c, 5] + Y5 + U5 * f
    for c in range(nv):
        par = lam[c]
        acc = 0.0
        for k in range(6):
            a = sd[c, k] + (A[par, k] if par >= 0 else 0.0)
            A[c, k] = a
            acc += U[c, k] * (a - sd[c, k])
        dv = (Du[c, 1] - acc) / Du[c, 0]
        out[c] = dv
        for k in range(6):
            A[c, k] += sw[c, k] * dv
