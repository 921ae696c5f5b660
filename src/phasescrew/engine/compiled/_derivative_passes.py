"""The per-state pass of the compiled derivatives: the recursion of :mod:`phasescrew.engine.numpy.derivatives`.

One forward pass (parents first: twists ``V_j``, accelerations ``A_j = dV_j/dt - a_g``, body forces
``f_j = N_j A_j + {V_j, N_j V_j}``, the 6x6 ``D_j = -N_j ad(V_j) - ad(V_j)^T N_j + X(N_j V_j)`` and, per
column, ``z_c = [s_c, V_l]``, ``y_c = [s_c, A_l] - [z_c, V_l]``, ``e_c = [V_j + V_l, s_c] = [V_j, s_c] - z_c``), one backward
pass (children first: the composites ``N^c``, ``D^c``, ``F`` and per column ``r_c = N^c s_c``,
``t_c = D^c^T s_c``, ``wq_c = -{s_c, F} + N^c y_c + D^c z_c``, ``wv_c = N^c e_c + D^c s_c``), then the
pairs of related columns: for ``k`` in ``i``'s joint or above it ``dq[i, k] = -(r_i . y_k + t_i . z_k)``,
``dv[i, k] = r_i . e_k + t_i . s_k``, and for ``k`` strictly above ``dq[k, i] = -s_k . wq_i``,
``dv[k, i] = s_k . wv_i``. Workspace names as in :mod:`._state`; the derivative scratch ``S`` (carved by
:func:`deriv_work`, :func:`deriv_size` doubles) is allocated once per kernel call.
"""

from __future__ import annotations

from numba import njit

from ._state import HELPER, PASS, apply_inertia, bracket, cobracket
from ._table import MASS, MC, NV, PARENT, VI

__all__ = ["deriv_size", "deriv_work", "derivative_state", "derivative_backward", "derivative_pairs", "d_matrix",
           "fd_velocity_state", "fd_bias_state", "fd_derivative_state", "gravity_derivative_state",
           "psi_derivative_state", "mass_derivative_state"]


@njit(**HELPER)
def deriv_size(n, nv):
    """Doubles of the derivative scratch for ``n`` joints and ``nv`` columns."""
    return 12 * n + 42 * nv + 72 + 4 * nv * nv + nv


@njit(**HELPER)
def deriv_work(S, n, nv):
    """The views ``Wd = (Dc (n, 12), Y, Z, E, R, T, WQ, WV (nv, 6))`` of the scratch ``S`` (followed by 72 unused
    doubles, an ``(nv, nv)``, an ``(nv,)`` and an ``(nv, 3 nv)`` block, :func:`deriv_extra`).

    Carved once per kernel call and passed to the passes as one tuple: a reshape is a call into numba's
    runtime (about 160 ns for these eight on xarm7's machine, 15 % of a whole xarm7 state's ``dtau`` when
    each pass carved them per state)."""
    Dc = S[0:12 * n].reshape((n, 12))
    s = 12 * n
    k = 6 * nv
    Y = S[s:s + k].reshape((nv, 6))
    Z = S[s + k:s + 2 * k].reshape((nv, 6))
    E = S[s + 2 * k:s + 3 * k].reshape((nv, 6))
    R = S[s + 3 * k:s + 4 * k].reshape((nv, 6))
    T = S[s + 4 * k:s + 5 * k].reshape((nv, 6))
    WQ = S[s + 5 * k:s + 6 * k].reshape((nv, 6))
    WV = S[s + 6 * k:s + 7 * k].reshape((nv, 6))
    return Dc, Y, Z, E, R, T, WQ, WV


@njit(**HELPER)
def deriv_extra(S, n, nv):
    """The ``(nv, nv)``, ``(nv,)`` and ``(nv, 3 nv)`` blocks after :func:`deriv_work`'s views."""
    s = 12 * n + 42 * nv + 72
    e = s + nv * nv + nv
    return S[s:s + nv * nv].reshape((nv, nv)), S[s + nv * nv:e], S[e:e + 3 * nv * nv].reshape((nv, 3 * nv))


@njit(**HELPER)
def _dot6(X, i, Y, k):
    return (X[i, 0] * Y[k, 0] + X[i, 1] * Y[k, 1] + X[i, 2] * Y[k, 2]
            + X[i, 3] * Y[k, 3] + X[i, 4] * Y[k, 4] + X[i, 5] * Y[k, 5])


@njit(**HELPER)
def _set6(X, c, t):
    X[c, 0], X[c, 1], X[c, 2], X[c, 3], X[c, 4], X[c, 5] = t[0], t[1], t[2], t[3], t[4], t[5]


@njit(**HELPER)
def twist_in_locals(sw, v, vi, nvj, l0, l1, l2, l3, l4, l5):
    """``V_j = V_parent + sum_c s_c v_c`` over the columns ``vi .. vi + nvj - 1`` (eq. 27), ``V_parent = (l0..l5)``,
    returned as six locals (:func:`._passes.twist`'s sums in its order, not stored: the fused passes keep the
    twist in registers while they use it)."""
    V0, V1, V2, V3, V4, V5 = l0, l1, l2, l3, l4, l5
    for c in range(vi, vi + nvj):
        vc = v[c]
        V0 += sw[c, 0] * vc
        V1 += sw[c, 1] * vc
        V2 += sw[c, 2] * vc
        V3 += sw[c, 3] * vc
        V4 += sw[c, 4] * vc
        V5 += sw[c, 5] * vc
    return V0, V1, V2, V3, V4, V5


@njit(**HELPER)
def inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, w0, w1, w2, v0, v1, v2):
    """:func:`._state.apply_inertia` on an inertia held in locals: ``N x = (I w + h x v; m v - h x w)``."""
    return (Ixx * w0 + Ixy * w1 + Ixz * w2 + h1 * v2 - h2 * v1,
            Ixy * w0 + Iyy * w1 + Iyz * w2 + h2 * v0 - h0 * v2,
            Ixz * w0 + Iyz * w1 + Izz * w2 + h0 * v1 - h1 * v0,
            v0 * m - h1 * w2 + h2 * w1,
            v1 * m - h2 * w0 + h0 * w2,
            v2 * m - h0 * w1 + h1 * w0)


@njit(**HELPER)
def _d_apply(Dc, j, x0, x1, x2):
    """``D^c_j x = (D11 x_w; d x x_w)`` (``D`` has no linear-part columns, see :func:`derivative_state`)."""
    return (Dc[j, 0] * x0 + Dc[j, 1] * x1 + Dc[j, 2] * x2,
            Dc[j, 3] * x0 + Dc[j, 4] * x1 + Dc[j, 5] * x2,
            Dc[j, 6] * x0 + Dc[j, 7] * x1 + Dc[j, 8] * x2,
            Dc[j, 10] * x2 - Dc[j, 11] * x1,
            Dc[j, 11] * x0 - Dc[j, 9] * x2,
            Dc[j, 9] * x1 - Dc[j, 10] * x0)


@njit(**HELPER)
def d_matrix(Dc, j, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, h0, h1, h2, V0, V1, V2, V3, V4, V5, P):
    """``D_j`` into ``Dc[j]`` (12 numbers: ``D11`` row-major, ``d``) from the body inertia, ``V_j`` and
    ``P = N_j V_j``."""
    # D_j = -N ad(V) - ad(V)^T N + X(P) = [[D11, 0], [[d], 0]] with (N = [[I, [h]], [-[h], m 1]],
    # ad(V) = [[[w], 0], [[v], [w]]], X(P) = [[-[P_n], -[P_f]], [-[P_f], 0]], [a][b] = b a^T - (a.b) 1)
    # D11 = -(I [w] + (I [w])^T) - (v h^T + h v^T) + 2 (h.v) 1 - [P_n], d = -2 P_f; the linear-part
    # columns cancel: -[h][w] + [w][h] + m [v] - [P_f] = [m v - h x w - P_f] = 0.
    # a = I [w], row r = I_r x w (I rows (xx, xy, xz), (xy, yy, yz), (xz, yz, zz))
    a00, a01, a02 = Ixy * V2 - Ixz * V1, Ixz * V0 - Ixx * V2, Ixx * V1 - Ixy * V0
    a10, a11, a12 = Iyy * V2 - Iyz * V1, Iyz * V0 - Ixy * V2, Ixy * V1 - Iyy * V0
    a20, a21, a22 = Iyz * V2 - Izz * V1, Izz * V0 - Ixz * V2, Ixz * V1 - Iyz * V0
    hv = 2.0 * (h0 * V3 + h1 * V4 + h2 * V5)
    Dc[j, 0] = (-(a00 + a00) - (V3 * h0 + h0 * V3)) + hv
    Dc[j, 1] = (-(a01 + a10) - (V3 * h1 + h0 * V4)) + P[2]
    Dc[j, 2] = (-(a02 + a20) - (V3 * h2 + h0 * V5)) - P[1]
    Dc[j, 3] = (-(a10 + a01) - (V4 * h0 + h1 * V3)) - P[2]
    Dc[j, 4] = (-(a11 + a11) - (V4 * h1 + h1 * V4)) + hv
    Dc[j, 5] = (-(a12 + a21) - (V4 * h2 + h1 * V5)) + P[0]
    Dc[j, 6] = (-(a20 + a02) - (V5 * h0 + h2 * V3)) + P[1]
    Dc[j, 7] = (-(a21 + a12) - (V5 * h1 + h2 * V4)) - P[0]
    Dc[j, 8] = (-(a22 + a22) - (V5 * h2 + h2 * V5)) + hv
    Dc[j, 9], Dc[j, 10], Dc[j, 11] = -2.0 * P[3], -2.0 * P[4], -2.0 * P[5]


@njit(**PASS)
def derivative_state(jint, jflt, colj, lam, grav, use_grav, sw, bi, bc, Vb, Ab, Fb, v, a, Wd, dq, oq, dv, ov):
    """``dtau/dq`` and ``dtau/dv`` (eq. 41 differentiated) of one state on computed kinematics into the blocks
    ``dq[:, oq:oq + nv]`` and ``dv[:, ov:ov + nv]`` (two matrices, or two blocks of one: the solve of
    :func:`.derivative_kernels.solve_block` runs over whole rows of ``[dq | dv | 1]``).

    Only the entries of related columns are written (the blocks must hold zeros elsewhere). Each joint's
    inertia, composite inertia and ``D^c`` are read once into locals (every store into the per-column arrays
    could alias them for the compiler, which would otherwise reload them per use); the arithmetic is that of
    the module docstring, in the order written there.
    """
    n = jint.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    g0 = grav[0] if use_grav else 0.0
    g1 = grav[1] if use_grav else 0.0
    g2 = grav[2] if use_grav else 0.0
    for j in range(n):
        par = jint[j, PARENT]
        if par >= 0:
            l0, l1, l2, l3, l4, l5 = Vb[par, 0], Vb[par, 1], Vb[par, 2], Vb[par, 3], Vb[par, 4], Vb[par, 5]
            b0, b1, b2, b3, b4, b5 = Ab[par, 0], Ab[par, 1], Ab[par, 2], Ab[par, 3], Ab[par, 4], Ab[par, 5]
        else:
            l0 = l1 = l2 = l3 = l4 = l5 = 0.0
            b0, b1, b2, b3, b4, b5 = 0.0, 0.0, 0.0, -g0, -g1, -g2
        vi, nvj = jint[j, VI], jint[j, NV]
        V0, V1, V2, V3, V4, V5 = twist_in_locals(sw, v, vi, nvj, l0, l1, l2, l3, l4, l5)
        A0, A1, A2, A3, A4, A5 = b0, b1, b2, b3, b4, b5
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            vc, ac = v[c], a[c]
            d = bracket(V0, V1, V2, V3, V4, V5, s0, s1, s2, s3, s4, s5)
            A0 += d[0] * vc + s0 * ac
            A1 += d[1] * vc + s1 * ac
            A2 += d[2] * vc + s2 * ac
            A3 += d[3] * vc + s3 * ac
            A4 += d[4] * vc + s4 * ac
            A5 += d[5] * vc + s5 * ac
            z = bracket(s0, s1, s2, s3, s4, s5, l0, l1, l2, l3, l4, l5)
            y = bracket(s0, s1, s2, s3, s4, s5, b0, b1, b2, b3, b4, b5)
            zz = bracket(z[0], z[1], z[2], z[3], z[4], z[5], l0, l1, l2, l3, l4, l5)
            Z[c, 0], Z[c, 1], Z[c, 2], Z[c, 3], Z[c, 4], Z[c, 5] = z[0], z[1], z[2], z[3], z[4], z[5]
            Y[c, 0], Y[c, 1], Y[c, 2] = y[0] - zz[0], y[1] - zz[1], y[2] - zz[2]
            Y[c, 3], Y[c, 4], Y[c, 5] = y[3] - zz[3], y[4] - zz[4], y[5] - zz[5]
            E[c, 0], E[c, 1], E[c, 2] = d[0] - z[0], d[1] - z[1], d[2] - z[2]
            E[c, 3], E[c, 4], E[c, 5] = d[3] - z[3], d[4] - z[4], d[5] - z[5]
        Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5] = V0, V1, V2, V3, V4, V5
        Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5] = A0, A1, A2, A3, A4, A5
        m = jflt[j, MASS]
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        Ixx, Iyy, Izz, Ixy, Ixz, Iyz = bi[j, 3], bi[j, 4], bi[j, 5], bi[j, 6], bi[j, 7], bi[j, 8]
        P = inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, V0, V1, V2, V3, V4, V5)
        NA = inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, A0, A1, A2, A3, A4, A5)
        Q = cobracket(V0, V1, V2, V3, V4, V5, P[0], P[1], P[2], P[3], P[4], P[5])
        Fb[j, 0], Fb[j, 1], Fb[j, 2] = NA[0] + Q[0], NA[1] + Q[1], NA[2] + Q[2]
        Fb[j, 3], Fb[j, 4], Fb[j, 5] = NA[3] + Q[3], NA[4] + Q[4], NA[5] + Q[5]
        d_matrix(Dc, j, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, h0, h1, h2, V0, V1, V2, V3, V4, V5, P)
    derivative_backward(jint, jflt, sw, bc, Fb, Dc, Y, Z, E, R, T, WQ, WV, False)
    derivative_pairs(jint, colj, lam, sw, Y, Z, E, R, T, WQ, WV, dq, oq, dv, ov)


@njit(**HELPER)
def derivative_backward(jint, jflt, sw, bc, Fb, Dc, Y, Z, E, R, T, WQ, WV, has_r):
    """The backward pass of :func:`derivative_state` (children first): ``r_c`` (unless ``has_r``: stored
    already), ``t_c``, ``wq_c``, ``wv_c`` per column, ``D^c`` and ``F`` summed into the parent."""
    n = jint.shape[0]
    for j in range(n - 1, -1, -1):
        mc = jflt[j, MC]
        vi, nvj = jint[j, VI], jint[j, NV]
        F0, F1, F2, F3, F4, F5 = Fb[j, 0], Fb[j, 1], Fb[j, 2], Fb[j, 3], Fb[j, 4], Fb[j, 5]
        c0, c1, c2 = bc[j, 0], bc[j, 1], bc[j, 2]
        Cxx, Cyy, Czz, Cxy, Cxz, Cyz = bc[j, 3], bc[j, 4], bc[j, 5], bc[j, 6], bc[j, 7], bc[j, 8]
        D0, D1, D2, D3, D4, D5 = Dc[j, 0], Dc[j, 1], Dc[j, 2], Dc[j, 3], Dc[j, 4], Dc[j, 5]
        D6, D7, D8, d0, d1, d2 = Dc[j, 6], Dc[j, 7], Dc[j, 8], Dc[j, 9], Dc[j, 10], Dc[j, 11]
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            if not has_r:
                r = inertia_times(mc, c0, c1, c2, Cxx, Cyy, Czz, Cxy, Cxz, Cyz, s0, s1, s2, s3, s4, s5)
                R[c, 0], R[c, 1], R[c, 2], R[c, 3], R[c, 4], R[c, 5] = r[0], r[1], r[2], r[3], r[4], r[5]
            T[c, 0] = D0 * s0 + D3 * s1 + D6 * s2 - (d1 * s5 - d2 * s4)
            T[c, 1] = D1 * s0 + D4 * s1 + D7 * s2 - (d2 * s3 - d0 * s5)
            T[c, 2] = D2 * s0 + D5 * s1 + D8 * s2 - (d0 * s4 - d1 * s3)
            sF = cobracket(s0, s1, s2, s3, s4, s5, F0, F1, F2, F3, F4, F5)
            y0, y1, y2, y3, y4, y5 = Y[c, 0], Y[c, 1], Y[c, 2], Y[c, 3], Y[c, 4], Y[c, 5]
            Ny = inertia_times(mc, c0, c1, c2, Cxx, Cyy, Czz, Cxy, Cxz, Cyz, y0, y1, y2, y3, y4, y5)
            z0, z1, z2 = Z[c, 0], Z[c, 1], Z[c, 2]
            e0, e1, e2, e3, e4, e5 = E[c, 0], E[c, 1], E[c, 2], E[c, 3], E[c, 4], E[c, 5]
            Ne = inertia_times(mc, c0, c1, c2, Cxx, Cyy, Czz, Cxy, Cxz, Cyz, e0, e1, e2, e3, e4, e5)
            WQ[c, 0] = Ny[0] + (D0 * z0 + D1 * z1 + D2 * z2) - sF[0]
            WQ[c, 1] = Ny[1] + (D3 * z0 + D4 * z1 + D5 * z2) - sF[1]
            WQ[c, 2] = Ny[2] + (D6 * z0 + D7 * z1 + D8 * z2) - sF[2]
            WQ[c, 3] = Ny[3] + (d1 * z2 - d2 * z1) - sF[3]
            WQ[c, 4] = Ny[4] + (d2 * z0 - d0 * z2) - sF[4]
            WQ[c, 5] = Ny[5] + (d0 * z1 - d1 * z0) - sF[5]
            WV[c, 0] = Ne[0] + (D0 * s0 + D1 * s1 + D2 * s2)
            WV[c, 1] = Ne[1] + (D3 * s0 + D4 * s1 + D5 * s2)
            WV[c, 2] = Ne[2] + (D6 * s0 + D7 * s1 + D8 * s2)
            WV[c, 3] = Ne[3] + (d1 * s2 - d2 * s1)
            WV[c, 4] = Ne[4] + (d2 * s0 - d0 * s2)
            WV[c, 5] = Ne[5] + (d0 * s1 - d1 * s0)
        par = jint[j, PARENT]
        if par >= 0:
            Dc[par, 0] += D0
            Dc[par, 1] += D1
            Dc[par, 2] += D2
            Dc[par, 3] += D3
            Dc[par, 4] += D4
            Dc[par, 5] += D5
            Dc[par, 6] += D6
            Dc[par, 7] += D7
            Dc[par, 8] += D8
            Dc[par, 9] += d0
            Dc[par, 10] += d1
            Dc[par, 11] += d2
            Fb[par, 0] += F0
            Fb[par, 1] += F1
            Fb[par, 2] += F2
            Fb[par, 3] += F3
            Fb[par, 4] += F4
            Fb[par, 5] += F5


@njit(**HELPER)
def derivative_pairs(jint, colj, lam, sw, Y, Z, E, R, T, WQ, WV, dq, oq, dv, ov):
    """The pairs of related columns of :func:`derivative_state` into ``dq[:, oq:]``, ``dv[:, ov:]``: for column
    ``i``, first the columns ``k`` of its own joint (``dq[i, k]``, ``dv[i, k]``), then those strictly above, the
    column tree ``lam`` walked up from the joint's first column (the four entries, no test per pair)."""
    nv = sw.shape[0]
    for i in range(nv):
        # column i's vectors held in locals (likewise: the stores into dq, dv)
        r0, r1, r2, r3, r4, r5 = R[i, 0], R[i, 1], R[i, 2], R[i, 3], R[i, 4], R[i, 5]
        t0, t1, t2 = T[i, 0], T[i, 1], T[i, 2]
        ji = colj[i]
        vj = jint[ji, VI]
        for k in range(vj, vj + jint[ji, NV]):
            dq[i, oq + k] = -((r0 * Y[k, 0] + r1 * Y[k, 1] + r2 * Y[k, 2] + r3 * Y[k, 3] + r4 * Y[k, 4]
                              + r5 * Y[k, 5]) + (t0 * Z[k, 0] + t1 * Z[k, 1] + t2 * Z[k, 2]))
            dv[i, ov + k] = ((r0 * E[k, 0] + r1 * E[k, 1] + r2 * E[k, 2] + r3 * E[k, 3] + r4 * E[k, 4]
                             + r5 * E[k, 5]) + (t0 * sw[k, 0] + t1 * sw[k, 1] + t2 * sw[k, 2]))
        q0, q1, q2, q3, q4, q5 = WQ[i, 0], WQ[i, 1], WQ[i, 2], WQ[i, 3], WQ[i, 4], WQ[i, 5]
        w0, w1, w2, w3, w4, w5 = WV[i, 0], WV[i, 1], WV[i, 2], WV[i, 3], WV[i, 4], WV[i, 5]
        k = lam[vj]
        while k >= 0:
            k0, k1, k2, k3, k4, k5 = sw[k, 0], sw[k, 1], sw[k, 2], sw[k, 3], sw[k, 4], sw[k, 5]
            dq[i, oq + k] = -((r0 * Y[k, 0] + r1 * Y[k, 1] + r2 * Y[k, 2] + r3 * Y[k, 3] + r4 * Y[k, 4]
                              + r5 * Y[k, 5]) + (t0 * Z[k, 0] + t1 * Z[k, 1] + t2 * Z[k, 2]))
            dv[i, ov + k] = ((r0 * E[k, 0] + r1 * E[k, 1] + r2 * E[k, 2] + r3 * E[k, 3] + r4 * E[k, 4]
                             + r5 * E[k, 5]) + (t0 * k0 + t1 * k1 + t2 * k2))
            dq[k, oq + i] = -(k0 * q0 + k1 * q1 + k2 * q2 + k3 * q3 + k4 * q4 + k5 * q5)
            dv[k, ov + i] = k0 * w0 + k1 * w1 + k2 * w2 + k3 * w3 + k4 * w4 + k5 * w5
            k = lam[k]


@njit(**HELPER)
def fd_velocity_state(jint, jflt, grav, sw, bi, bc, Vb, Ab, Fb, K, v, Wd):
    """The first forward pass of ``forward_dynamics_derivatives`` (parents first): what does not depend on the
    acceleration ``a`` that the forward dynamics is still to give.

    ``V_j``, the bias acceleration ``A^0_j`` (``A_j`` at ``a = 0``, ``A^0_root = -a_g``) into ``Vb``, ``Ab``;
    per column ``z_c``, ``e_c`` and ``-[z_c, V_l]`` (:func:`fd_derivative_state` adds ``[s_c, A_l]``: ``y_c``);
    the bias force ``F^0_j = N_j A^0_j + {V_j, N_j V_j}`` into ``Fb`` and ``K[j, 6:12]``; ``D_j``; ``bc_j = bi_j``
    (:func:`fd_bias_state` sums the composites). The arithmetic of :func:`derivative_state`'s forward pass.
    """
    n = jint.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    for j in range(n):
        par = jint[j, PARENT]
        if par >= 0:
            l0, l1, l2, l3, l4, l5 = Vb[par, 0], Vb[par, 1], Vb[par, 2], Vb[par, 3], Vb[par, 4], Vb[par, 5]
            A0, A1, A2, A3, A4, A5 = Ab[par, 0], Ab[par, 1], Ab[par, 2], Ab[par, 3], Ab[par, 4], Ab[par, 5]
        else:
            l0 = l1 = l2 = l3 = l4 = l5 = 0.0
            A0, A1, A2, A3, A4, A5 = 0.0, 0.0, 0.0, -grav[0], -grav[1], -grav[2]
        vi, nvj = jint[j, VI], jint[j, NV]
        V0, V1, V2, V3, V4, V5 = twist_in_locals(sw, v, vi, nvj, l0, l1, l2, l3, l4, l5)
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            vc = v[c]
            d = bracket(V0, V1, V2, V3, V4, V5, s0, s1, s2, s3, s4, s5)
            A0 += d[0] * vc
            A1 += d[1] * vc
            A2 += d[2] * vc
            A3 += d[3] * vc
            A4 += d[4] * vc
            A5 += d[5] * vc
            z = bracket(s0, s1, s2, s3, s4, s5, l0, l1, l2, l3, l4, l5)
            zz = bracket(z[0], z[1], z[2], z[3], z[4], z[5], l0, l1, l2, l3, l4, l5)
            Z[c, 0], Z[c, 1], Z[c, 2], Z[c, 3], Z[c, 4], Z[c, 5] = z[0], z[1], z[2], z[3], z[4], z[5]
            Y[c, 0], Y[c, 1], Y[c, 2], Y[c, 3], Y[c, 4], Y[c, 5] = -zz[0], -zz[1], -zz[2], -zz[3], -zz[4], -zz[5]
            E[c, 0], E[c, 1], E[c, 2] = d[0] - z[0], d[1] - z[1], d[2] - z[2]
            E[c, 3], E[c, 4], E[c, 5] = d[3] - z[3], d[4] - z[4], d[5] - z[5]
        Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5] = V0, V1, V2, V3, V4, V5
        Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5] = A0, A1, A2, A3, A4, A5
        m = jflt[j, MASS]
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        Ixx, Iyy, Izz, Ixy, Ixz, Iyz = bi[j, 3], bi[j, 4], bi[j, 5], bi[j, 6], bi[j, 7], bi[j, 8]
        for k in range(9):
            bc[j, k] = bi[j, k]
        P = inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, V0, V1, V2, V3, V4, V5)
        NA = inertia_times(m, h0, h1, h2, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, A0, A1, A2, A3, A4, A5)
        Q = cobracket(V0, V1, V2, V3, V4, V5, P[0], P[1], P[2], P[3], P[4], P[5])
        for k in range(6):
            Fb[j, k] = NA[k] + Q[k]
            K[j, 6 + k] = NA[k] + Q[k]
        d_matrix(Dc, j, Ixx, Iyy, Izz, Ixy, Ixz, Iyz, h0, h1, h2, V0, V1, V2, V3, V4, V5, P)


@njit(**HELPER)
def fd_bias_state(jint, jflt, colj, lam, sw, bc, K, Wd, M, x):
    """The first backward pass of ``forward_dynamics_derivatives`` (children first) after
    :func:`fd_velocity_state`: the composites ``bc``, the bias ``x_c = s_c . F^0c`` (eq. 41 at ``a = 0``),
    ``r_c = N^c s_c`` (stored for :func:`fd_derivative_state`) and the lower triangle of ``M``,
    ``M_ca = s_a . r_c`` for ``a`` ancestor-or-self of ``c`` (:func:`._passes.mass_lower`'s products)."""
    n = jint.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    for j in range(n - 1, -1, -1):
        mc = jflt[j, MC]
        c0, c1, c2 = bc[j, 0], bc[j, 1], bc[j, 2]
        Cxx, Cyy, Czz, Cxy, Cxz, Cyz = bc[j, 3], bc[j, 4], bc[j, 5], bc[j, 6], bc[j, 7], bc[j, 8]
        F0, F1, F2, F3, F4, F5 = K[j, 6], K[j, 7], K[j, 8], K[j, 9], K[j, 10], K[j, 11]
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            x[c] = s0 * F0 + s1 * F1 + s2 * F2 + s3 * F3 + s4 * F4 + s5 * F5
            r = inertia_times(mc, c0, c1, c2, Cxx, Cyy, Czz, Cxy, Cxz, Cyz, s0, s1, s2, s3, s4, s5)
            R[c, 0], R[c, 1], R[c, 2], R[c, 3], R[c, 4], R[c, 5] = r[0], r[1], r[2], r[3], r[4], r[5]
            a = c
            while a >= 0:
                M[c, a] = (sw[a, 0] * r[0] + sw[a, 1] * r[1] + sw[a, 2] * r[2]
                           + sw[a, 3] * r[3] + sw[a, 4] * r[4] + sw[a, 5] * r[5])
                a = lam[a]
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(9):
                bc[par, k] += bc[j, k]
            K[par, 6], K[par, 7], K[par, 8] = K[par, 6] + F0, K[par, 7] + F1, K[par, 8] + F2
            K[par, 9], K[par, 10], K[par, 11] = K[par, 9] + F3, K[par, 10] + F4, K[par, 11] + F5


@njit(**HELPER)
def fd_derivative_state(jint, jflt, colj, lam, grav, sw, bi, bc, Vb, Ab, Fb, K, a, Wd, dq, oq, dv, ov):
    """``dtau/dq``, ``dtau/dv`` at the forward dynamics' ``a`` after :func:`fd_velocity_state` and
    :func:`fd_bias_state`: a second forward pass adds the acceleration's part, ``A_j = A^0_j + U_j`` with
    ``U_j = U_parent + sum_c s_c a_c``, ``y_c += [s_c, A_l]`` and ``F_j = F^0_j + N_j U_j``; then the backward
    pass and the pairs of :func:`derivative_state` (``r_c`` stored already). Blocks as in
    :func:`derivative_state` (related columns only)."""
    n = jint.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    for j in range(n):
        par = jint[j, PARENT]
        if par >= 0:
            b0, b1, b2, b3, b4, b5 = Ab[par, 0], Ab[par, 1], Ab[par, 2], Ab[par, 3], Ab[par, 4], Ab[par, 5]
            u0, u1, u2, u3, u4, u5 = K[par, 0], K[par, 1], K[par, 2], K[par, 3], K[par, 4], K[par, 5]
        else:
            b0, b1, b2, b3, b4, b5 = 0.0, 0.0, 0.0, -grav[0], -grav[1], -grav[2]
            u0 = u1 = u2 = u3 = u4 = u5 = 0.0
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            y = bracket(s0, s1, s2, s3, s4, s5, b0, b1, b2, b3, b4, b5)
            Y[c, 0], Y[c, 1], Y[c, 2] = Y[c, 0] + y[0], Y[c, 1] + y[1], Y[c, 2] + y[2]
            Y[c, 3], Y[c, 4], Y[c, 5] = Y[c, 3] + y[3], Y[c, 4] + y[4], Y[c, 5] + y[5]
            ac = a[c]
            u0 += s0 * ac
            u1 += s1 * ac
            u2 += s2 * ac
            u3 += s3 * ac
            u4 += s4 * ac
            u5 += s5 * ac
        K[j, 0], K[j, 1], K[j, 2], K[j, 3], K[j, 4], K[j, 5] = u0, u1, u2, u3, u4, u5
        Ab[j, 0], Ab[j, 1], Ab[j, 2] = Ab[j, 0] + u0, Ab[j, 1] + u1, Ab[j, 2] + u2
        Ab[j, 3], Ab[j, 4], Ab[j, 5] = Ab[j, 3] + u3, Ab[j, 4] + u4, Ab[j, 5] + u5
        Nu = apply_inertia(jflt[j, MASS], bi, j, u0, u1, u2, u3, u4, u5)
        Fb[j, 0], Fb[j, 1], Fb[j, 2] = Fb[j, 0] + Nu[0], Fb[j, 1] + Nu[1], Fb[j, 2] + Nu[2]
        Fb[j, 3], Fb[j, 4], Fb[j, 5] = Fb[j, 3] + Nu[3], Fb[j, 4] + Nu[4], Fb[j, 5] + Nu[5]
    derivative_backward(jint, jflt, sw, bc, Fb, Dc, Y, Z, E, R, T, WQ, WV, True)
    derivative_pairs(jint, colj, lam, sw, Y, Z, E, R, T, WQ, WV, dq, oq, dv, ov)


@njit(**PASS)
def gravity_derivative_state(jint, jflt, colj, grav, sw, bc, Wd, dg):
    """``dg/dq`` of one state (the static terms of :func:`derivative_state`) into ``dg`` (related columns only).

    Per column ``r_c = N^c s_c``, ``u_c = [s_c, a_g]`` and ``w_c = N^c u_c - {s_c, G^c}`` with
    ``G^c = N^c a_g = (h^c x g; m^c g)``; ``dg[i, k] = r_i . u_k`` for ``k`` in ``i``'s joint or above it,
    ``dg[k, i] = s_k . w_i`` for ``k`` strictly above.
    """
    n, nv = jint.shape[0], sw.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    g0, g1, g2 = grav[0], grav[1], grav[2]
    for j in range(n):
        mc = jflt[j, MC]
        h0, h1, h2 = bc[j, 0], bc[j, 1], bc[j, 2]
        G0, G1, G2 = h1 * g2 - h2 * g1, h2 * g0 - h0 * g2, h0 * g1 - h1 * g0
        G3, G4, G5 = mc * g0, mc * g1, mc * g2
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            _set6(R, c, apply_inertia(mc, bc, j, s0, s1, s2, s3, s4, s5))
            u = bracket(s0, s1, s2, s3, s4, s5, 0.0, 0.0, 0.0, g0, g1, g2)
            _set6(Y, c, u)
            Nu = apply_inertia(mc, bc, j, u[0], u[1], u[2], u[3], u[4], u[5])
            sG = cobracket(s0, s1, s2, s3, s4, s5, G0, G1, G2, G3, G4, G5)
            for x in range(6):
                WQ[c, x] = Nu[x] - sG[x]
    for i in range(nv):
        ji = colj[i]
        J = ji
        while J >= 0:
            vj = jint[J, VI]
            for k in range(vj, vj + jint[J, NV]):
                dg[i, k] = _dot6(R, i, Y, k)
                if J != ji:
                    dg[k, i] = _dot6(sw, k, WQ, i)
            J = jint[J, PARENT]


@njit(**PASS)
def psi_derivative_state(jint, jflt, colj, grav, sw, bi, bc, Vb, Fb, v, Wd, dq, dv):
    """``dpsi/dq`` and ``dpsi/dv`` at fixed ``v`` of ``psi = g - C^T v`` (eq. 47; one state, computed kinematics
    and composites ``bc``) into ``dq, dv`` (related columns only); see
    :func:`phasescrew.engine.numpy.derivatives.momentum_rate_derivatives` for the formulas.

    Per column: ``U = N^c sigma - rho``, ``R = N^c s``, ``SG = [s, a_g]``, ``Z = z``, ``SIG = sigma = [s, V_j]``,
    ``X = rho - N^c z`` and ``WG = {s, G^c} - N^c [s, a_g]``, with ``rho = {s, P^c}``, ``z = [s, V_l]``; pairs:
    ``dv[i, k] = U_i . s_k``, ``dq[i, k] = R_i . SG_k - U_i . z_k`` (``k`` in ``i``'s joint or above),
    ``dv[k, i] = SIG_k . R_i``, ``dq[k, i] = SIG_k . X_i - s_k . WG_i`` (``k`` strictly above).
    """
    n, nv = jint.shape[0], sw.shape[0]
    Dc, U, Z, SG, R, SIG, X, WG = Wd
    g0, g1, g2 = grav[0], grav[1], grav[2]
    for j in range(n):
        par = jint[j, PARENT]
        if par >= 0:
            l0, l1, l2, l3, l4, l5 = Vb[par, 0], Vb[par, 1], Vb[par, 2], Vb[par, 3], Vb[par, 4], Vb[par, 5]
        else:
            l0 = l1 = l2 = l3 = l4 = l5 = 0.0
        vi, nvj = jint[j, VI], jint[j, NV]
        V0, V1, V2, V3, V4, V5 = twist_in_locals(sw, v, vi, nvj, l0, l1, l2, l3, l4, l5)
        Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5] = V0, V1, V2, V3, V4, V5
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            _set6(Z, c, bracket(s0, s1, s2, s3, s4, s5, l0, l1, l2, l3, l4, l5))
            _set6(SIG, c, bracket(s0, s1, s2, s3, s4, s5, V0, V1, V2, V3, V4, V5))
            _set6(SG, c, bracket(s0, s1, s2, s3, s4, s5, 0.0, 0.0, 0.0, g0, g1, g2))
        P = apply_inertia(jflt[j, MASS], bi, j, V0, V1, V2, V3, V4, V5)
        for k in range(6):
            Fb[j, k] = P[k]
    for j in range(n - 1, -1, -1):
        mc = jflt[j, MC]
        h0, h1, h2 = bc[j, 0], bc[j, 1], bc[j, 2]
        G0, G1, G2 = h1 * g2 - h2 * g1, h2 * g0 - h0 * g2, h0 * g1 - h1 * g0
        G3, G4, G5 = mc * g0, mc * g1, mc * g2
        P0, P1, P2, P3, P4, P5 = Fb[j, 0], Fb[j, 1], Fb[j, 2], Fb[j, 3], Fb[j, 4], Fb[j, 5]
        vi, nvj = jint[j, VI], jint[j, NV]
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            _set6(R, c, apply_inertia(mc, bc, j, s0, s1, s2, s3, s4, s5))
            rho = cobracket(s0, s1, s2, s3, s4, s5, P0, P1, P2, P3, P4, P5)
            Ns = apply_inertia(mc, bc, j, SIG[c, 0], SIG[c, 1], SIG[c, 2], SIG[c, 3], SIG[c, 4], SIG[c, 5])
            Nz = apply_inertia(mc, bc, j, Z[c, 0], Z[c, 1], Z[c, 2], Z[c, 3], Z[c, 4], Z[c, 5])
            Ng = apply_inertia(mc, bc, j, SG[c, 0], SG[c, 1], SG[c, 2], SG[c, 3], SG[c, 4], SG[c, 5])
            sG = cobracket(s0, s1, s2, s3, s4, s5, G0, G1, G2, G3, G4, G5)
            for x in range(6):
                U[c, x] = Ns[x] - rho[x]
                X[c, x] = rho[x] - Nz[x]
                WG[c, x] = sG[x] - Ng[x]
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(6):
                Fb[par, k] += Fb[j, k]
    for i in range(nv):
        ji = colj[i]
        J = ji
        while J >= 0:
            vj = jint[J, VI]
            for k in range(vj, vj + jint[J, NV]):
                dv[i, k] = _dot6(U, i, sw, k)
                dq[i, k] = _dot6(R, i, SG, k) - _dot6(U, i, Z, k)
                if J != ji:
                    dv[k, i] = _dot6(SIG, k, R, i)
                    dq[k, i] = _dot6(SIG, k, X, i) - _dot6(sw, k, WG, i)
            J = jint[J, PARENT]


@njit(**HELPER)
def _bracket_dot(sw, j, k, Y, i):
    """``[s_j, s_k] . Y_i``."""
    b = bracket(sw[j, 0], sw[j, 1], sw[j, 2], sw[j, 3], sw[j, 4], sw[j, 5],
                sw[k, 0], sw[k, 1], sw[k, 2], sw[k, 3], sw[k, 4], sw[k, 5])
    return b[0] * Y[i, 0] + b[1] * Y[i, 1] + b[2] * Y[i, 2] + b[3] * Y[i, 3] + b[4] * Y[i, 4] + b[5] * Y[i, 5]


@njit(**PASS)
def mass_derivative_state(jint, jflt, colj, sw, bc, Wd, dM):
    """``dM[i, j, k] = dM_ij/dq_k`` of one state (computed kinematics and composites) into ``dM`` (zero first).

    For ``J <= I``: ``[s_j, s_k] . N^c_I s_i`` when ``J`` is strictly above ``K <= I``;
    ``[s_j, s_k] . N^c_K s_i + [s_i, s_k] . N^c_K s_j`` when ``I`` is strictly above ``K``; mirrored in ``(i, j)``.
    """
    nv = sw.shape[0]
    Dc, Y, Z, E, R, T, WQ, WV = Wd
    for c in range(nv):
        j = colj[c]
        _set6(R, c, apply_inertia(jflt[j, MC], bc, j, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]))
    for i in range(nv):                     # case J strictly above K <= I
        K = colj[i]
        while K >= 0:
            vk = jint[K, VI]
            J = jint[K, PARENT]
            while J >= 0:
                vj = jint[J, VI]
                for k in range(vk, vk + jint[K, NV]):
                    for j in range(vj, vj + jint[J, NV]):
                        x = _bracket_dot(sw, j, k, R, i)
                        dM[i, j, k] = x
                        dM[j, i, k] = x
                J = jint[J, PARENT]
            K = jint[K, PARENT]
    for k in range(nv):                     # case I strictly above K: N^c_K s_m for every m above K
        K = colj[k]
        mc = jflt[K, MC]
        I = jint[K, PARENT]
        while I >= 0:
            vi = jint[I, VI]
            for m in range(vi, vi + jint[I, NV]):
                _set6(Y, m, apply_inertia(mc, bc, K, sw[m, 0], sw[m, 1], sw[m, 2], sw[m, 3], sw[m, 4], sw[m, 5]))
            I = jint[I, PARENT]
        I = jint[K, PARENT]
        while I >= 0:
            vi = jint[I, VI]
            for i in range(vi, vi + jint[I, NV]):
                J = I
                while J >= 0:
                    vj = jint[J, VI]
                    for j in range(vj, vj + jint[J, NV]):
                        if J == I and j > i:
                            continue
                        x = _bracket_dot(sw, j, k, Y, i) + _bracket_dot(sw, i, k, Y, j)
                        dM[i, j, k] = x
                        dM[j, i, k] = x
                    J = jint[J, PARENT]
            I = jint[I, PARENT]
