"""Per-state building blocks of the compiled kernels: one state, one joint at a time (numba).

Frames, screws, twists and inertias are world-aligned and taken about each
joint's reference point (:mod:`._table`: the current position of its moving
root, the constant ``o_r`` of a fixed root far from the origin, else the world
origin); ``p_j`` below is the frame origin relative to that point. A screw
``(w; v)`` about ``o`` is ``(w; v + o x w)`` about the world origin
(:func:`screw_to_origin`), a co-screw ``(n; f)`` is ``(n + o x f; f)``.

Per-state workspace (rows per joint or per motion column, carved once per
call from one flat buffer of :func:`._table.work_size` doubles by :func:`work`):

* ``fr`` ``(n, 12)``: ``R_j`` row-major and ``p_j``, the child frame ``T_j``;
* ``sw`` ``(nv, 6)``: the columns' world screws ``s_c`` (eq. 26); ``sd`` their rates ``[V_j, s_c]``;
* ``bi``, ``bc`` ``(n, 9)``: first moment ``h`` and packed rotational inertia ``I`` (eq. 32), body and composite;
* ``Vb``, ``Ab``, ``Fb`` ``(n, 6)``: twists, accelerations and co-screws; ``K`` ``(n, 12)`` Coriolis terms;
* ``M`` ``(nv, nv)`` (``(0, 0)`` in the kernels of :data:`.kernels.LIGHT_WORK`), ``x`` ``(nv,)``, ``o`` ``(n, 3)`` the reference points, ``tmp`` ``(12,)``;
* after them, in the workspace of the kernels that factor M, the articulated-body algorithm's per-column
  blocks (:func:`aba_work`).

Inertias are structured, ``N = [[I, [h]], [-[h], m 1]]`` (eq. 32), and every
6x6 product is written out for that structure, with the numpy engine's
order of operations where it has one (:mod:`phasescrew.engine.numpy._kernels`).

Every function is compiled without numba's reference counting (``_nrt=False``:
the kernels allocate nothing, the caller passes the workspace) and with
numpy's error model (a division by zero gives inf/nan, no exception).
"""

from __future__ import annotations

from numba import njit

from ._trig import cos_sin
from ._table import ALPHA, BETA, FLOATING, MASS, MOVING_ROOT, NV, PARENT, PLANAR, QI, REF, SCREW, TYPE, VI

__all__ = ["HELPER", "PASS", "flag", "work", "aba_work", "joint_cos_sin", "joint_frame_at", "joint_screws",
           "first_moment", "body_inertia",
           "apply_inertia", "bracket", "cobracket", "screw_to_origin", "ltdl", "ltdl_solve"]

#: Options of the small helpers: numba inlines them into their caller's IR.
HELPER = dict(cache=True, inline="always", _nrt=False, error_model="numpy", fastmath={"contract"})
#: Options of the per-state passes (:mod:`._passes`), called once or twice per state: compiled once and
#: called, not inlined into each of the kernels that use them. Inlining them too made the kernels 3-8 %
#: faster on 6-7-joint robots (no difference from 30 joints on) and doubled the cold compile time.
PASS = dict(cache=True, _nrt=False, error_model="numpy", fastmath={"contract"})
_HL0, _IL0, _OR0 = 15, 18, 25


@njit(**HELPER)
def flag(value, anchor):
    """``value`` (``True`` or ``False``, written as a constant) as a run-time ``bool``.

    numba types a constant argument as a literal (``Literal[bool](True)``) and compiles the called pass once
    more for it: every kernel passing its flags through this helper reaches the one ``bool`` specialisation of
    each pass, one compile instead of three for :func:`._passes.kinematics` (``anchor`` is any array: its
    length, never negative, is what the compiler cannot fold).
    """
    return (anchor.shape[0] >= 0) == value


@njit(**HELPER)
def work(W, n, nv):
    """The views ``fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K`` of the flat workspace ``W``.

    ``M`` is ``(nv, nv)`` in a workspace of ``work_size(n, nv, dense=True)`` doubles, else ``(0, 0)``: the
    kernels of O(n) quantities run in O(n) memory (:data:`.kernels.LIGHT_WORK`)."""
    m = nv if W.shape[0] >= 63 * n + nv * (13 + nv) + 12 else 0
    sizes = (12 * n, 6 * nv, 9 * n, 9 * n, 6 * n, 6 * n, 6 * n, 6 * nv, m * m, nv, 3 * n, 12, 12 * n)
    s = 0
    fr = W[s:s + sizes[0]].reshape((n, 12))
    s += sizes[0]
    sw = W[s:s + sizes[1]].reshape((nv, 6))
    s += sizes[1]
    bi = W[s:s + sizes[2]].reshape((n, 9))
    s += sizes[2]
    bc = W[s:s + sizes[3]].reshape((n, 9))
    s += sizes[3]
    Vb = W[s:s + sizes[4]].reshape((n, 6))
    s += sizes[4]
    Ab = W[s:s + sizes[5]].reshape((n, 6))
    s += sizes[5]
    Fb = W[s:s + sizes[6]].reshape((n, 6))
    s += sizes[6]
    sd = W[s:s + sizes[7]].reshape((nv, 6))
    s += sizes[7]
    M = W[s:s + sizes[8]].reshape((m, m))
    s += sizes[8]
    x = W[s:s + sizes[9]]
    s += sizes[9]
    o = W[s:s + sizes[10]].reshape((n, 3))
    s += sizes[10]
    tmp = W[s:s + sizes[11]]
    s += sizes[11]
    K = W[s:s + sizes[12]].reshape((n, 12))
    return fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K


@njit(**HELPER)
def aba_work(W, n, nv):
    """The views ``IA (nv, 21), pA (nv, 6), U (nv, 6), A (nv, 6), Du (nv, 2)`` of :func:`._passes.aba_pass`,
    after the views of :func:`work` in a workspace of ``work_size(n, nv, dense=True)`` doubles."""
    s = 63 * n + nv * (13 + nv) + 12
    IA = W[s:s + 21 * nv].reshape((nv, 21))
    s += 21 * nv
    pA = W[s:s + 6 * nv].reshape((nv, 6))
    s += 6 * nv
    U = W[s:s + 6 * nv].reshape((nv, 6))
    s += 6 * nv
    A = W[s:s + 6 * nv].reshape((nv, 6))
    s += 6 * nv
    Du = W[s:s + 2 * nv].reshape((nv, 2))
    return IA, pA, U, A, Du


@njit(**HELPER)
def joint_cos_sin(jint, jflt, q, j):
    """``(cos, sin)`` of joint j's angle: ``alpha q`` (SCREW with ``alpha != 0``), ``theta`` (PLANAR); else ``(1, 0)``,
    unread (:func:`._trig.cos_sin`). Independent of every other joint: a pass may take them all first
    (:func:`joint_frame_at`)."""
    typ = jint[j, TYPE]
    qi = jint[j, QI]
    if typ == SCREW:
        al = jflt[j, ALPHA]
        if al != 0.0:
            return cos_sin(q[qi] * al)
    elif typ == PLANAR:
        return cos_sin(q[qi + 2])
    return 1.0, 0.0


@njit(**HELPER)
def joint_frame_at(jint, jflt, q, j, fr, o, tmp, c, s):
    """``T_j = T_parent L_j J_j(q_j)`` into ``fr[j]``, ``(c, s)`` from :func:`joint_cos_sin`; a root with a
    reference point writes it into ``o[REF]`` (a moving root: its position plus the constant ``OR``, then its own
    position is zero; a fixed root: ``OR``).

    First ``Q = R_parent RL`` and ``t = p_parent + R_parent pL`` (``tmp``; ``RL``, ``pL`` for a root),
    then the joint motion: SCREW ``R = Q Rz(alpha q)``, ``p = t + Q e_z beta q``; PLANAR
    ``R = Q Rz(theta)``, ``p = t + Q (x, y, 0)``; FLOATING ``R = Q R(quat)`` with
    ``R(quat)`` built with ``2 / |quat|^2`` (so any non-zero quaternion is normalised),
    ``p = t + Q (x, y, z)``; SPHERICAL ``R = Q R(quat)``, ``p = t``.
    """
    par = jint[j, PARENT]
    if par < 0:
        for a in range(12):
            tmp[a] = jflt[j, a]
    else:
        for a in range(3):
            pa0 = fr[par, 3 * a]
            pa1 = fr[par, 3 * a + 1]
            pa2 = fr[par, 3 * a + 2]
            for b in range(3):
                tmp[3 * a + b] = pa0 * jflt[j, b] + pa1 * jflt[j, 3 + b] + pa2 * jflt[j, 6 + b]
            tmp[9 + a] = pa0 * jflt[j, 9] + pa1 * jflt[j, 10] + pa2 * jflt[j, 11] + fr[par, 9 + a]
    typ = jint[j, TYPE]
    qi = jint[j, QI]
    if typ == SCREW:
        if jflt[j, ALPHA] != 0.0:
            for a in range(3):
                fr[j, 3 * a] = tmp[3 * a] * c + tmp[3 * a + 1] * s
                fr[j, 3 * a + 1] = tmp[3 * a + 1] * c - tmp[3 * a] * s
                fr[j, 3 * a + 2] = tmp[3 * a + 2]
        else:
            for a in range(9):
                fr[j, a] = tmp[a]
        be = jflt[j, BETA]
        for a in range(3):
            fr[j, 9 + a] = tmp[9 + a] + tmp[3 * a + 2] * (be * q[qi]) if be != 0.0 else tmp[9 + a]
    elif typ == PLANAR:
        for a in range(3):
            fr[j, 3 * a] = tmp[3 * a] * c + tmp[3 * a + 1] * s
            fr[j, 3 * a + 1] = tmp[3 * a + 1] * c - tmp[3 * a] * s
            fr[j, 3 * a + 2] = tmp[3 * a + 2]
            fr[j, 9 + a] = tmp[9 + a] + (tmp[3 * a] * q[qi] + tmp[3 * a + 1] * q[qi + 1])
    else:  # FLOATING, SPHERICAL (the quaternion first, no translation)
        k = 3 if typ == FLOATING else 0
        x, y, z, w = q[qi + k], q[qi + k + 1], q[qi + k + 2], q[qi + k + 3]
        u = 2.0 / (x * x + y * y + z * z + w * w)
        xx, yy, zz = u * x * x, u * y * y, u * z * z
        xy, xz, yz, wx, wy, wz = u * x * y, u * x * z, u * y * z, u * w * x, u * w * y, u * w * z
        r00, r01, r02 = 1.0 - (yy + zz), xy - wz, xz + wy
        r10, r11, r12 = xy + wz, 1.0 - (xx + zz), yz - wx
        r20, r21, r22 = xz - wy, yz + wx, 1.0 - (xx + yy)
        for a in range(3):
            q0, q1, q2 = tmp[3 * a], tmp[3 * a + 1], tmp[3 * a + 2]
            fr[j, 3 * a] = q0 * r00 + q1 * r10 + q2 * r20
            fr[j, 3 * a + 1] = q0 * r01 + q1 * r11 + q2 * r21
            fr[j, 3 * a + 2] = q0 * r02 + q1 * r12 + q2 * r22
            if typ == FLOATING:
                fr[j, 9 + a] = tmp[9 + a] + (q0 * q[qi] + q1 * q[qi + 1] + q2 * q[qi + 2])
            else:
                fr[j, 9 + a] = tmp[9 + a]
    r = jint[j, REF]
    if par < 0 and r >= 0:
        if jint[j, MOVING_ROOT]:
            for a in range(3):
                o[r, a] = fr[j, 9 + a] + jflt[j, _OR0 + a]
                fr[j, 9 + a] = 0.0
        else:
            for a in range(3):
                o[r, a] = jflt[j, _OR0 + a]


@njit(**HELPER)
def joint_screws(jint, jflt, cols, j, fr, sw):
    """World screws of joint j's columns, ``s_c = (R w_c; R v_c + p x R w_c)`` (eq. 26), into ``sw``.

    SCREW joints: ``s = (alpha z; p x alpha z + beta z)`` with ``z = R e_z``.
    """
    vi = jint[j, VI]
    p0, p1, p2 = fr[j, 9], fr[j, 10], fr[j, 11]
    if jint[j, TYPE] == SCREW:
        al = jflt[j, ALPHA]
        be = jflt[j, BETA]
        z0, z1, z2 = fr[j, 2], fr[j, 5], fr[j, 8]
        w0, w1, w2 = z0 * al, z1 * al, z2 * al
        sw[vi, 0], sw[vi, 1], sw[vi, 2] = w0, w1, w2
        sw[vi, 3] = p1 * w2 - p2 * w1 + z0 * be
        sw[vi, 4] = p2 * w0 - p0 * w2 + z1 * be
        sw[vi, 5] = p0 * w1 - p1 * w0 + z2 * be
        return
    for c in range(vi, vi + jint[j, NV]):
        w0 = fr[j, 0] * cols[c, 0] + fr[j, 1] * cols[c, 1] + fr[j, 2] * cols[c, 2]
        w1 = fr[j, 3] * cols[c, 0] + fr[j, 4] * cols[c, 1] + fr[j, 5] * cols[c, 2]
        w2 = fr[j, 6] * cols[c, 0] + fr[j, 7] * cols[c, 1] + fr[j, 8] * cols[c, 2]
        sw[c, 0], sw[c, 1], sw[c, 2] = w0, w1, w2
        sw[c, 3] = p1 * w2 - p2 * w1 + (fr[j, 0] * cols[c, 3] + fr[j, 1] * cols[c, 4] + fr[j, 2] * cols[c, 5])
        sw[c, 4] = p2 * w0 - p0 * w2 + (fr[j, 3] * cols[c, 3] + fr[j, 4] * cols[c, 4] + fr[j, 5] * cols[c, 5])
        sw[c, 5] = p0 * w1 - p1 * w0 + (fr[j, 6] * cols[c, 3] + fr[j, 7] * cols[c, 4] + fr[j, 8] * cols[c, 5])


@njit(**HELPER)
def first_moment(jflt, j, fr, bi):
    """``h_j = m p + R h_l`` into ``bi[j, 0:3]``; returns ``R h_l`` (the first moment about ``p``)."""
    m = jflt[j, MASS]
    hl0, hl1, hl2 = jflt[j, _HL0], jflt[j, _HL0 + 1], jflt[j, _HL0 + 2]
    a0 = fr[j, 0] * hl0 + fr[j, 1] * hl1 + fr[j, 2] * hl2
    a1 = fr[j, 3] * hl0 + fr[j, 4] * hl1 + fr[j, 5] * hl2
    a2 = fr[j, 6] * hl0 + fr[j, 7] * hl1 + fr[j, 8] * hl2
    bi[j, 0] = fr[j, 9] * m + a0
    bi[j, 1] = fr[j, 10] * m + a1
    bi[j, 2] = fr[j, 11] * m + a2
    return a0, a1, a2


@njit(**HELPER)
def body_inertia(jflt, j, fr, bi):
    """World ``h_j`` and ``I_j`` about the reference point into ``bi[j]`` (eq. 32's ``N_j``, structured).

    ``I = R I_l R^T + 2 (u.p) 1 - p u^T - u p^T`` with ``u = R h_l + m p / 2``
    (the parallel-axis move from the frame origin ``p``), written as the numpy
    engine writes it: diagonal ``+ 2 (p_b u_b + p_c u_c)``, off-diagonal ``- (p_a u_b + u_a p_b)``.
    """
    a0, a1, a2 = first_moment(jflt, j, fr, bi)
    hm = 0.5 * jflt[j, MASS]
    p0, p1, p2 = fr[j, 9], fr[j, 10], fr[j, 11]
    u0, u1, u2 = p0 * hm + a0, p1 * hm + a1, p2 * hm + a2
    Ixx, Iyy, Izz = jflt[j, _IL0], jflt[j, _IL0 + 1], jflt[j, _IL0 + 2]
    Ixy, Ixz, Iyz = jflt[j, _IL0 + 3], jflt[j, _IL0 + 4], jflt[j, _IL0 + 5]
    X00 = fr[j, 0] * Ixx + fr[j, 1] * Ixy + fr[j, 2] * Ixz          # X = R I_l
    X01 = fr[j, 0] * Ixy + fr[j, 1] * Iyy + fr[j, 2] * Iyz
    X02 = fr[j, 0] * Ixz + fr[j, 1] * Iyz + fr[j, 2] * Izz
    X10 = fr[j, 3] * Ixx + fr[j, 4] * Ixy + fr[j, 5] * Ixz
    X11 = fr[j, 3] * Ixy + fr[j, 4] * Iyy + fr[j, 5] * Iyz
    X12 = fr[j, 3] * Ixz + fr[j, 4] * Iyz + fr[j, 5] * Izz
    X20 = fr[j, 6] * Ixx + fr[j, 7] * Ixy + fr[j, 8] * Ixz
    X21 = fr[j, 6] * Ixy + fr[j, 7] * Iyy + fr[j, 8] * Iyz
    X22 = fr[j, 6] * Ixz + fr[j, 7] * Iyz + fr[j, 8] * Izz
    pu0, pu1, pu2 = p0 * u0, p1 * u1, p2 * u2
    bi[j, 3] = X00 * fr[j, 0] + X01 * fr[j, 1] + X02 * fr[j, 2] + (pu1 + pu2) * 2.0
    bi[j, 4] = X10 * fr[j, 3] + X11 * fr[j, 4] + X12 * fr[j, 5] + (pu0 + pu2) * 2.0
    bi[j, 5] = X20 * fr[j, 6] + X21 * fr[j, 7] + X22 * fr[j, 8] + (pu0 + pu1) * 2.0
    bi[j, 6] = X00 * fr[j, 3] + X01 * fr[j, 4] + X02 * fr[j, 5] - (p0 * u1 + u0 * p1)
    bi[j, 7] = X00 * fr[j, 6] + X01 * fr[j, 7] + X02 * fr[j, 8] - (p0 * u2 + u0 * p2)
    bi[j, 8] = X10 * fr[j, 6] + X11 * fr[j, 7] + X12 * fr[j, 8] - (p1 * u2 + u1 * p2)


@njit(**HELPER)
def apply_inertia(m, H, j, w0, w1, w2, v0, v1, v2):
    """``N x = (I w + h x v; m v - h x w)`` for ``x = (w; v)``, ``(m, H[j] = [h; I])`` structured (eq. 33)."""
    h0, h1, h2 = H[j, 0], H[j, 1], H[j, 2]
    return (H[j, 3] * w0 + H[j, 6] * w1 + H[j, 7] * w2 + h1 * v2 - h2 * v1,
            H[j, 6] * w0 + H[j, 4] * w1 + H[j, 8] * w2 + h2 * v0 - h0 * v2,
            H[j, 7] * w0 + H[j, 8] * w1 + H[j, 5] * w2 + h0 * v1 - h1 * v0,
            v0 * m - h1 * w2 + h2 * w1,
            v1 * m - h2 * w0 + h0 * w2,
            v2 * m - h0 * w1 + h1 * w0)


@njit(**HELPER)
def bracket(a0, a1, a2, a3, a4, a5, b0, b1, b2, b3, b4, b5):
    """Lie bracket ``[a, b] = (wa x wb; wa x vb + va x wb)`` (eqs. 39-41)."""
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0,
            a1 * b5 - a2 * b4 + a4 * b2 - a5 * b1,
            a2 * b3 - a0 * b5 + a5 * b0 - a3 * b2,
            a0 * b4 - a1 * b3 + a3 * b1 - a4 * b0)


@njit(**HELPER)
def cobracket(w0, w1, w2, v0, v1, v2, P0, P1, P2, P3, P4, P5):
    """Co-bracket ``{V, P} = -ad(V)^T P = (w x P_ang + v x P_lin; w x P_lin)``: ``{V, P}^T s = P^T [s, V]``."""
    return (w1 * P2 - w2 * P1 + v1 * P5 - v2 * P4,
            w2 * P0 - w0 * P2 + v2 * P3 - v0 * P5,
            w0 * P1 - w1 * P0 + v0 * P4 - v1 * P3,
            w1 * P5 - w2 * P4,
            w2 * P3 - w0 * P5,
            w0 * P4 - w1 * P3)


@njit(**HELPER)
def screw_to_origin(jint, o, j, s, out, coscrew):
    """Joint j's screw ``s = (w; v)`` about its reference point moved to the world origin into ``out`` (6,):
    ``(w; v + o x w)``; a co-screw (``coscrew``) ``(n; f)`` becomes ``(n + o x f; f)``."""
    for k in range(6):
        out[k] = s[k]
    r = jint[j, REF]
    if r < 0:
        return
    a = 3 if coscrew else 0
    b = 0 if coscrew else 3
    out[b] += o[r, 1] * s[a + 2] - o[r, 2] * s[a + 1]
    out[b + 1] += o[r, 2] * s[a] - o[r, 0] * s[a + 2]
    out[b + 2] += o[r, 0] * s[a + 1] - o[r, 1] * s[a]


@njit(**HELPER)
def ltdl(M, lam):
    """In place: ``M = L^T D L`` on the lower triangle (Featherstone's LTDL, branch-induced sparsity).

    ``lam`` is the column tree (``M[k, i] != 0`` only for ``i`` an ancestor of
    ``k``): no fill-in, cost ``sum_k depth_k^2``, no pivoting (M is symmetric
    positive definite). Afterwards ``M[k, k] = D_k`` and ``M[k, i] = L_ki``
    for ``i`` a strict ancestor of ``k`` (unit diagonal).
    """
    for k in range(M.shape[0] - 1, -1, -1):
        i = lam[k]
        while i >= 0:
            a = M[k, i] / M[k, k]
            jj = i
            while jj >= 0:
                M[i, jj] -= a * M[k, jj]
                jj = lam[jj]
            M[k, i] = a
            i = lam[i]


@njit(**HELPER)
def ltdl_solve(M, lam, x):
    """In place ``x <- (L^T D L)^-1 x`` with the factors of :func:`ltdl`."""
    nv = M.shape[0]
    for k in range(nv - 1, -1, -1):      # L^T y = x
        xk = x[k]
        i = lam[k]
        while i >= 0:
            x[i] -= M[k, i] * xk
            i = lam[i]
    for k in range(nv):                  # z = D^-1 y, then L x = z
        x[k] /= M[k, k]
    for k in range(nv):
        i = lam[k]
        acc = x[k]
        while i >= 0:
            acc -= M[k, i] * x[i]
            i = lam[i]
        x[k] = acc
