"""The compiled kernels of the frames and the centroidal momentum (numba): :mod:`phasescrew.engine.numpy.frames` and
:mod:`phasescrew.engine.numpy.centroidal`, one state at a time, as the other kernels (:mod:`.kernels`).

Frames come as a table (:func:`.frame_api.frame_table_of`): ``fint`` ``(n_f, 2)`` the joint whose body carries
each frame (``-1``: fixed to the world) and its reference point (``-1``: the world origin), ``fflt`` ``(n_f, 12)``
the placement ``X_f`` in the body's frame, ``R_x`` row-major then ``p_x`` (a world frame's pose). The body
frame is the kernels' ``T_j`` (``fr[j]``, world-aligned, about the reference point ``o``): ``R_f = R_j R_x``,
``p_f = p_j + R_j p_x``. A screw ``(w; v)`` about ``o`` is, in ``WORLD``, ``(w; v + o x w)``; in
``LOCAL_WORLD_ALIGNED`` ``(w; v + w x p_f)``; in ``LOCAL`` ``R_f^T`` times that. Twists ``V_j`` and spatial
accelerations ``A_j = sum_c (s_c a_c + [V_j, s_c] v_c)`` (eqs. 27, 39) come from :func:`motion`.

The centroidal quantities move co-screws about each joint's reference point to the centre of mass ``c``:
``(n + (o - c) x f; f)``; the positions ``o - c`` are taken relative to the first reference point, so a robot
far from the origin keeps its digits. Kernel options as :mod:`.kernels` (the frame and value kernels allocate
nothing); the derivative kernel allocates its scratch once per call, as :mod:`.derivative_kernels`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._passes import composite, twist
from ._state import (HELPER, PASS, apply_inertia, body_inertia, bracket, cobracket, first_moment, joint_cos_sin,
                     joint_frame_at, joint_screws, work)
from ._table import MASS, MC, NV, PARENT, REF, VI

__all__ = ["KERNELS", "frames_kernel", "centroidal_kernel", "centroidal_derivatives_kernel",
           "POSE", "TWIST", "JACOBIAN", "JDOT_V", "ACCELERATION", "LOCAL", "WORLD", "LOCAL_WORLD_ALIGNED",
           "COM", "COM_JACOBIAN", "AG", "HG", "HG_DOT"]

KERNEL = dict(cache=True, nogil=True, _nrt=False, error_model="numpy", fastmath={"contract"})
KERNEL_ALLOC = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})

# what frames_kernel computes, and where
POSE, TWIST, JACOBIAN, JDOT_V, ACCELERATION = 0, 1, 2, 3, 4
LOCAL, WORLD, LOCAL_WORLD_ALIGNED = 0, 1, 2
# what centroidal_kernel computes
COM, COM_JACOBIAN, AG, HG, HG_DOT = 0, 1, 2, 3, 4
# what placements computes besides the frames (a bit mask)
SCREWS, MOMENTS, INERTIAS = 1, 2, 4


@njit(**PASS)
def motion(jint, sw, v, a, acc, Vb, Ab, joints):
    """``V_j`` (eq. 27) and, as ``acc`` asks, ``A_j = A_parent + sum_c ([V_j, s_c] v_c + s_c a_c)`` (eq. 39; ``acc``
    0: no ``A_j``, 1: at ``a = 0``, 2: ``a`` read) for the ``joints`` (ascending, each one's parent among them)."""
    for j in joints:
        twist(jint, sw, v, j, Vb)
        if acc == 0:
            continue
        par = jint[j, PARENT]
        for k in range(6):
            Ab[j, k] = Ab[par, k] if par >= 0 else 0.0
        vi = jint[j, VI]
        for c in range(vi, vi + jint[j, NV]):
            d = bracket(Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5],
                        sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            ac = a[c] if acc == 2 else 0.0
            for k in range(6):
                Ab[j, k] += d[k] * v[c] + sw[c, k] * ac


@njit(**HELPER)
def frame_pose(fint, fflt, f, fr, tmp):
    """``R_f`` row-major into ``tmp[0:9]``, ``p_f`` (about the reference point) into ``tmp[9:12]``."""
    j = fint[f, 0]
    if j < 0:
        for k in range(12):
            tmp[k] = fflt[f, k]
        return
    for a in range(3):
        r0, r1, r2 = fr[j, 3 * a], fr[j, 3 * a + 1], fr[j, 3 * a + 2]
        for b in range(3):
            tmp[3 * a + b] = r0 * fflt[f, b] + r1 * fflt[f, 3 + b] + r2 * fflt[f, 6 + b]
        tmp[9 + a] = fr[j, 9 + a] + (r0 * fflt[f, 9] + r1 * fflt[f, 10] + r2 * fflt[f, 11])


@njit(**HELPER)
def express(reference, o, r, tmp, w0, w1, w2, v0, v1, v2):
    """A screw ``(w; v)`` about reference point ``r`` in ``reference``, the frame's pose in ``tmp`` (module docstring)."""
    if reference == WORLD:
        if r >= 0:
            o0, o1, o2 = o[r, 0], o[r, 1], o[r, 2]
            v0, v1, v2 = v0 + (o1 * w2 - o2 * w1), v1 + (o2 * w0 - o0 * w2), v2 + (o0 * w1 - o1 * w0)
        return w0, w1, w2, v0, v1, v2
    p0, p1, p2 = tmp[9], tmp[10], tmp[11]
    v0, v1, v2 = v0 + (w1 * p2 - w2 * p1), v1 + (w2 * p0 - w0 * p2), v2 + (w0 * p1 - w1 * p0)
    if reference == LOCAL_WORLD_ALIGNED:
        return w0, w1, w2, v0, v1, v2
    return (tmp[0] * w0 + tmp[3] * w1 + tmp[6] * w2, tmp[1] * w0 + tmp[4] * w1 + tmp[7] * w2,
            tmp[2] * w0 + tmp[5] * w1 + tmp[8] * w2, tmp[0] * v0 + tmp[3] * v1 + tmp[6] * v2,
            tmp[1] * v0 + tmp[4] * v1 + tmp[7] * v2, tmp[2] * v0 + tmp[5] * v1 + tmp[8] * v2)


@njit(**HELPER)
def parts_of(what, centroidal):
    """What :func:`placements` computes for ``what`` (a :func:`frames_kernel` mode, or a :func:`centroidal_kernel`
    mode if ``centroidal``): the poses need the joint frames alone, ``J_com`` the screws and first moments, the
    centre of mass the first moments, the rest of the centroidal quantities the body inertias."""
    if not centroidal:
        return 0 if what == POSE else SCREWS
    if what == COM:
        return MOMENTS
    return SCREWS | MOMENTS if what == COM_JACOBIAN else SCREWS | INERTIAS


@njit(**PASS)
def placements(jint, jflt, cols, q, fr, sw, bi, o, tmp, cs, parts, joints):
    """Frames ``T_j``, and as ``parts`` asks (:func:`parts_of`) the screws ``s_c`` (eq. 26), the first moments or the
    body inertias (eq. 32), of the ``joints`` (ascending, each one's parent among them: every joint, or the
    joints that move the frames asked for): :func:`._passes.kinematics` without what a quantity does not read.

    Every joint's ``(cos, sin)`` first, into ``cs`` ``(n, >= 2)``, then the frames: the sines and cosines do
    not depend on each other, and taken out of the chain of frames (each one waiting on its parent's) they
    overlap instead of adding their latency to it (a fifth of the pass on 32- and 101-joint trees)."""
    for j in joints:
        cs[j, 0], cs[j, 1] = joint_cos_sin(jint, jflt, q, j)
    for j in joints:
        joint_frame_at(jint, jflt, q, j, fr, o, tmp, cs[j, 0], cs[j, 1])
        if parts & SCREWS:
            joint_screws(jint, jflt, cols, j, fr, sw)
        if parts & INERTIAS:
            body_inertia(jflt, j, fr, bi)
        elif parts & MOMENTS:
            first_moment(jflt, j, fr, bi)


@njit(**PASS)
def poses_state(fint, fflt, fr, o, out):
    """Every frame's pose (16 numbers row-major each, frame after frame) of one state into ``out``: ``R_f = R_j R_x``,
    ``p_f = p_j + R_j p_x`` plus the reference point (:func:`frame_pose`'s products, written straight out)."""
    for f in range(fint.shape[0]):
        j, r = fint[f, 0], fint[f, 1]
        base = 16 * f
        if j < 0:
            for a in range(3):
                for b in range(3):
                    out[base + 4 * a + b] = fflt[f, 3 * a + b]
                out[base + 4 * a + 3] = fflt[f, 9 + a] + (o[r, a] if r >= 0 else 0.0)
        else:
            for a in range(3):
                r0, r1, r2 = fr[j, 3 * a], fr[j, 3 * a + 1], fr[j, 3 * a + 2]
                for b in range(3):
                    out[base + 4 * a + b] = r0 * fflt[f, b] + r1 * fflt[f, 3 + b] + r2 * fflt[f, 6 + b]
                p = fr[j, 9 + a] + (r0 * fflt[f, 9] + r1 * fflt[f, 10] + r2 * fflt[f, 11])
                out[base + 4 * a + 3] = p + (o[r, a] if r >= 0 else 0.0)
        out[base + 12], out[base + 13], out[base + 14], out[base + 15] = 0.0, 0.0, 0.0, 1.0


@njit(**HELPER)
def frame_state(jint, lam, fint, fflt, what, reference, classical, f, fr, sw, Vb, Ab, o, tmp, out, base, size):
    """Frame ``f``'s ``what`` (TWIST, JACOBIAN, JDOT_V, ACCELERATION) into ``out[base:base + size]`` (``6 nv``
    Jacobian entries, or 6)."""
    frame_pose(fint, fflt, f, fr, tmp)
    j, r = fint[f, 0], fint[f, 1]
    for k in range(base, base + size):
        out[k] = 0.0
    if j < 0:
        return
    if what == JACOBIAN:
        nv = sw.shape[0]
        c = jint[j, VI] + jint[j, NV] - 1
        while c >= 0:
            e = express(reference, o, r, tmp, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            for k in range(6):
                out[base + k * nv + c] = e[k]
            c = lam[c]
        return
    V = express(reference, o, r, tmp, Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5])
    if what == TWIST:
        for k in range(6):
            out[base + k] = V[k]
        return
    A = express(reference, o, r, tmp, Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5])
    for k in range(6):
        out[base + k] = A[k]
    if classical:                                   # the origin's acceleration: + (0; omega x v)
        out[base + 3] += V[1] * V[5] - V[2] * V[4]
        out[base + 4] += V[2] * V[3] - V[0] * V[5]
        out[base + 5] += V[0] * V[4] - V[1] * V[3]


@njit(**PASS)
def frames_state(jint, lam, fint, fflt, what, reference, classical, fr, sw, Vb, Ab, o, tmp, out):
    """:func:`frame_state` for every frame of the table, one state, ``out`` frame after frame."""
    nf = fint.shape[0]
    size = out.shape[0] // nf if nf else 0
    for f in range(nf):
        frame_state(jint, lam, fint, fflt, what, reference, classical, f, fr, sw, Vb, Ab, o, tmp, out, f * size, size)


@njit(**KERNEL)
def frames_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, fint, fflt, joints, what, reference, kind, out):
    """Frame ``what`` (POSE, TWIST, JACOBIAN, JDOT_V, ACCELERATION) in ``reference`` for every frame of the table
    per state into ``out`` ``(B, n_f * size)``; ``kind`` 1: classical accelerations (``JDOT_V`` in
    ``LOCAL_WORLD_ALIGNED`` is the classical one at ``a = 0``, :mod:`phasescrew.engine.numpy.frames`).

    ``joints``: those that move the frames (their supports' union, ascending). One forward pass per state over
    them serves every frame asked for (the poses: the joint frames alone); the per-state
    work runs in the passes (called, not inlined: numba's code for the same loops written out in the kernel's
    body, on views of the one workspace, runs 2-3 times slower)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    classical = kind == 1 or (what == JDOT_V and reference == LOCAL_WORLD_ALIGNED)
    parts = parts_of(what, False)
    acc = 0 if what == TWIST else 2 if what == ACCELERATION else 1
    lv, la = V.shape[0] - 1, A.shape[0] - 1         # one placeholder row where the mode does not read them
    for b in range(Q.shape[0]):
        placements(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, K, parts, joints)
        if what == POSE:
            poses_state(fint, fflt, fr, o, out[b])
            continue
        if what != JACOBIAN:
            motion(jint, sw, V[min(b, lv)], A[min(b, la)], acc, Vb, Ab, joints)
        frames_state(jint, lam, fint, fflt, what, reference, classical, fr, sw, Vb, Ab, o, tmp, out[b])


@njit(**HELPER)
def com_offsets(jint, jflt, bi, o, nref, Fb):
    """The centre of mass: ``(c0, c1, c2, m)``, and per joint ``o_j - c`` into ``Fb[j, 0:3]`` (module docstring)."""
    n = jint.shape[0]
    m = s0 = s1 = s2 = 0.0
    for j in range(n):
        r = jint[j, REF]
        d0 = d1 = d2 = 0.0
        if nref > 0:
            if r >= 0:
                d0, d1, d2 = o[r, 0] - o[0, 0], o[r, 1] - o[0, 1], o[r, 2] - o[0, 2]
            else:
                d0, d1, d2 = -o[0, 0], -o[0, 1], -o[0, 2]
        Fb[j, 0], Fb[j, 1], Fb[j, 2] = d0, d1, d2
        mj = jflt[j, MASS]
        m += mj
        s0 += bi[j, 0] + mj * d0
        s1 += bi[j, 1] + mj * d1
        s2 += bi[j, 2] + mj * d2
    c0, c1, c2 = s0 / m, s1 / m, s2 / m
    for j in range(n):
        Fb[j, 0] -= c0
        Fb[j, 1] -= c1
        Fb[j, 2] -= c2
    if nref > 0:
        c0, c1, c2 = c0 + o[0, 0], c1 + o[0, 1], c2 + o[0, 2]
    return c0, c1, c2, m


@njit(**HELPER)
def shift(D, j, n0, n1, n2, f0, f1, f2):
    """A co-screw ``(n; f)`` about joint ``j``'s reference point moved to the centre of mass: ``n + d_j x f``."""
    d0, d1, d2 = D[j, 0], D[j, 1], D[j, 2]
    return n0 + (d1 * f2 - d2 * f1), n1 + (d2 * f0 - d0 * f2), n2 + (d0 * f1 - d1 * f0), f0, f1, f2


@njit(**PASS)
def centroidal_state(jint, jflt, cols, colj, q, v, a, what, nref, fr, sw, bi, bc, Vb, Ab, Fb, o, tmp, K, joints, out):
    """One state of :func:`centroidal_kernel` into ``out``, each quantity from the least it needs: the centre of
    mass from the joint frames and first moments alone; ``J_com`` from the composite first moments (its column
    ``c`` is the linear part of ``N^c_j s_c`` over ``m``, ``(m^c v_c - h^c x w_c) / m``); ``A_G`` from the
    composite inertias (column ``c``: ``N^c_j s_c`` moved to the centre of mass); ``h_G = A_G v`` from them too,
    a joint at a time (``sum_j N^c_j (sum_{c of j} s_c v_c)`` moved to the centre of mass: the bodies' momenta
    ``sum_j N_j V_j`` with ``V_j`` the sum of its ancestors' ``s_c v_c``, the sums swapped, so neither the twists
    nor a product per column); its rate from the bodies' ``N_j A_j + {V_j, N_j V_j}``, summed at the centre of
    mass."""
    n, nv = jint.shape[0], sw.shape[0]
    placements(jint, jflt, cols, q, fr, sw, bi, o, tmp, K, parts_of(what, True), joints)
    c0, c1, c2, m = com_offsets(jint, jflt, bi, o, nref, Fb)
    if what == COM:
        out[0], out[1], out[2] = c0, c1, c2
        return
    if what == COM_JACOBIAN:                        # composite first moments (bc[:, 0:3]), children first
        for j in range(n):
            bc[j, 0], bc[j, 1], bc[j, 2] = bi[j, 0], bi[j, 1], bi[j, 2]
        for j in range(n - 1, -1, -1):
            par = jint[j, PARENT]
            if par >= 0:
                bc[par, 0] += bc[j, 0]
                bc[par, 1] += bc[j, 1]
                bc[par, 2] += bc[j, 2]
        for c in range(nv):
            j = colj[c]
            mc, h0, h1, h2 = jflt[j, MC], bc[j, 0], bc[j, 1], bc[j, 2]
            w0, w1, w2 = sw[c, 0], sw[c, 1], sw[c, 2]
            out[c] = (sw[c, 3] * mc - h1 * w2 + h2 * w1) / m
            out[nv + c] = (sw[c, 4] * mc - h2 * w0 + h0 * w2) / m
            out[2 * nv + c] = (sw[c, 5] * mc - h0 * w1 + h1 * w0) / m
        return
    if what == AG:
        composite(jint, bi, bc)
        for c in range(nv):
            j = colj[c]
            Y = apply_inertia(jflt[j, MC], bc, j, sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5])
            Z = shift(Fb, j, Y[0], Y[1], Y[2], Y[3], Y[4], Y[5])
            for k in range(6):
                out[k * nv + c] = Z[k]
        return
    for k in range(6):
        out[k] = 0.0
    if what == HG:                                  # A_G v, joint by joint: N^c_j (sum_c s_c v_c), moved to c
        composite(jint, bi, bc)
        for j in range(n):
            vi = jint[j, VI]
            u0 = u1 = u2 = u3 = u4 = u5 = 0.0
            for c in range(vi, vi + jint[j, NV]):
                vc = v[c]
                u0, u1, u2 = u0 + sw[c, 0] * vc, u1 + sw[c, 1] * vc, u2 + sw[c, 2] * vc
                u3, u4, u5 = u3 + sw[c, 3] * vc, u4 + sw[c, 4] * vc, u5 + sw[c, 5] * vc
            Y = apply_inertia(jflt[j, MC], bc, j, u0, u1, u2, u3, u4, u5)
            Z = shift(Fb, j, Y[0], Y[1], Y[2], Y[3], Y[4], Y[5])
            for k in range(6):
                out[k] += Z[k]
        return
    motion(jint, sw, v, a, 2, Vb, Ab, joints)
    for j in range(n):
        mj = jflt[j, MASS]
        P = apply_inertia(mj, bi, j, Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5])
        NA = apply_inertia(mj, bi, j, Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5])
        X = cobracket(Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5], P[0], P[1], P[2], P[3], P[4], P[5])
        Z = shift(Fb, j, NA[0] + X[0], NA[1] + X[1], NA[2] + X[2], NA[3] + X[3], NA[4] + X[4], NA[5] + X[5])
        for k in range(6):
            out[k] += Z[k]


@njit(**KERNEL)
def centroidal_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, joints, what, nref, out):
    """The centre of mass (COM, 3), its Jacobian (COM_JACOBIAN, ``3 x nv``), ``A_G`` (AG, ``6 x nv``), ``h_G`` (HG, 6)
    or ``dh_G/dt`` (HG_DOT, 6; ``A`` read) per state into ``out`` ``(B, size)`` (``joints``: every joint,
    ascending; :func:`centroidal_state`;
    :mod:`phasescrew.engine.numpy.centroidal`)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    lv, la = V.shape[0] - 1, A.shape[0] - 1         # one placeholder row where the mode does not read them
    for b in range(Q.shape[0]):
        centroidal_state(jint, jflt, cols, colj, Q[b], V[min(b, lv)], A[min(b, la)], what, nref, fr, sw,
                         bi, bc, Vb, Ab, Fb, o, tmp, K, joints, out[b])


@njit(**HELPER)
def d_apply(Dc, j, x0, x1, x2):
    """``D^c_j x = (D11 x_w; d x x_w)`` (``D`` has no linear-part columns: :func:`centroidal_derivative_state`)."""
    return (Dc[j, 0] * x0 + Dc[j, 1] * x1 + Dc[j, 2] * x2,
            Dc[j, 3] * x0 + Dc[j, 4] * x1 + Dc[j, 5] * x2,
            Dc[j, 6] * x0 + Dc[j, 7] * x1 + Dc[j, 8] * x2,
            Dc[j, 10] * x2 - Dc[j, 11] * x1,
            Dc[j, 11] * x0 - Dc[j, 9] * x2,
            Dc[j, 9] * x1 - Dc[j, 10] * x0)


@njit(**HELPER)
def _put(out, row0, nv, c, X):
    for k in range(6):
        out[(row0 + k) * nv + c] = X[k]


@njit(**PASS)
def centroidal_derivative_state(jint, jflt, colj, sw, bi, bc, Vb, Ab, Fb, v, a, nref, o, S, out):
    """``dh_dq, dhdot_dq, dhdot_dv, dhdot_da`` (each ``6 x nv``, in that order) of one state into ``out``
    (:func:`phasescrew.engine.numpy.centroidal.centroidal_derivatives`; kinematics and the composite inertias ``bc``
    computed). Scratch ``S``: per joint ``D^c`` (12), ``P^c`` (6), ``F^c`` (6), ``o - c`` (3); per column
    ``z, y, e`` (18)."""
    n, nv = jint.shape[0], sw.shape[0]
    Dc = S[0:12 * n].reshape((n, 12))
    Pc = S[12 * n:18 * n].reshape((n, 6))
    Cm = S[18 * n:21 * n].reshape((n, 3))
    ZYE = S[21 * n:21 * n + 18 * nv].reshape((nv, 18))
    c0, c1, c2, m = com_offsets(jint, jflt, bi, o, nref, Cm)
    l0 = l1 = l2 = r0 = r1 = r2 = 0.0
    for j in range(n):
        par = jint[j, PARENT]
        if par >= 0:
            p0, p1, p2, p3, p4, p5 = Vb[par, 0], Vb[par, 1], Vb[par, 2], Vb[par, 3], Vb[par, 4], Vb[par, 5]
            b0, b1, b2, b3, b4, b5 = Ab[par, 0], Ab[par, 1], Ab[par, 2], Ab[par, 3], Ab[par, 4], Ab[par, 5]
        else:
            p0 = p1 = p2 = p3 = p4 = p5 = 0.0
            b0 = b1 = b2 = b3 = b4 = b5 = 0.0
        twist(jint, sw, v, j, Vb)
        V0, V1, V2, V3, V4, V5 = Vb[j, 0], Vb[j, 1], Vb[j, 2], Vb[j, 3], Vb[j, 4], Vb[j, 5]
        A0, A1, A2, A3, A4, A5 = b0, b1, b2, b3, b4, b5
        vi, nvj = jint[j, VI], jint[j, NV]
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            d = bracket(V0, V1, V2, V3, V4, V5, s0, s1, s2, s3, s4, s5)
            vc, ac = v[c], a[c]
            A0 += d[0] * vc + s0 * ac
            A1 += d[1] * vc + s1 * ac
            A2 += d[2] * vc + s2 * ac
            A3 += d[3] * vc + s3 * ac
            A4 += d[4] * vc + s4 * ac
            A5 += d[5] * vc + s5 * ac
            z = bracket(s0, s1, s2, s3, s4, s5, p0, p1, p2, p3, p4, p5)
            y = bracket(s0, s1, s2, s3, s4, s5, b0, b1, b2, b3, b4, b5)
            zz = bracket(z[0], z[1], z[2], z[3], z[4], z[5], p0, p1, p2, p3, p4, p5)
            e = bracket(V0 + p0, V1 + p1, V2 + p2, V3 + p3, V4 + p4, V5 + p5, s0, s1, s2, s3, s4, s5)
            for k in range(6):
                ZYE[c, k] = z[k]
                ZYE[c, 6 + k] = y[k] - zz[k]
                ZYE[c, 12 + k] = e[k]
        Ab[j, 0], Ab[j, 1], Ab[j, 2], Ab[j, 3], Ab[j, 4], Ab[j, 5] = A0, A1, A2, A3, A4, A5
        mj = jflt[j, MASS]
        P = apply_inertia(mj, bi, j, V0, V1, V2, V3, V4, V5)
        NA = apply_inertia(mj, bi, j, A0, A1, A2, A3, A4, A5)
        Q = cobracket(V0, V1, V2, V3, V4, V5, P[0], P[1], P[2], P[3], P[4], P[5])
        for k in range(6):
            Pc[j, k] = P[k]
            Fb[j, k] = NA[k] + Q[k]
        l0, l1, l2 = l0 + P[3], l1 + P[4], l2 + P[5]
        r0, r1, r2 = r0 + Fb[j, 3], r1 + Fb[j, 4], r2 + Fb[j, 5]
        # D_j = -N ad(V) - ad(V)^T N + X(P) = [[D11, 0], [[d], 0]], d = -2 P_f (as the RNEA derivatives' kernel)
        h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
        I00, I11, I22, I01, I02, I12 = bi[j, 3], bi[j, 4], bi[j, 5], bi[j, 6], bi[j, 7], bi[j, 8]
        a00, a01, a02 = I01 * V2 - I02 * V1, I02 * V0 - I00 * V2, I00 * V1 - I01 * V0      # I [w], row r = I_r x w
        a10, a11, a12 = I11 * V2 - I12 * V1, I12 * V0 - I01 * V2, I01 * V1 - I11 * V0
        a20, a21, a22 = I12 * V2 - I22 * V1, I22 * V0 - I02 * V2, I02 * V1 - I12 * V0
        hv = 2.0 * (h0 * V3 + h1 * V4 + h2 * V5)
        Dc[j, 0] = -2.0 * a00 - 2.0 * V3 * h0 + hv
        Dc[j, 1] = -(a01 + a10) - (V3 * h1 + h0 * V4)
        Dc[j, 2] = -(a02 + a20) - (V3 * h2 + h0 * V5)
        Dc[j, 3] = -(a10 + a01) - (V4 * h0 + h1 * V3)
        Dc[j, 4] = -2.0 * a11 - 2.0 * V4 * h1 + hv
        Dc[j, 5] = -(a12 + a21) - (V4 * h2 + h1 * V5)
        Dc[j, 6] = -(a20 + a02) - (V5 * h0 + h2 * V3)
        Dc[j, 7] = -(a21 + a12) - (V5 * h1 + h2 * V4)
        Dc[j, 8] = -2.0 * a22 - 2.0 * V5 * h2 + hv
        Dc[j, 1] += P[2]
        Dc[j, 2] -= P[1]
        Dc[j, 3] -= P[2]
        Dc[j, 5] += P[0]
        Dc[j, 6] += P[1]
        Dc[j, 7] -= P[0]
        Dc[j, 9], Dc[j, 10], Dc[j, 11] = -2.0 * P[3], -2.0 * P[4], -2.0 * P[5]
    for j in range(n - 1, -1, -1):
        mc = jflt[j, MC]
        vi, nvj = jint[j, VI], jint[j, NV]
        for c in range(vi, vi + nvj):
            s0, s1, s2, s3, s4, s5 = sw[c, 0], sw[c, 1], sw[c, 2], sw[c, 3], sw[c, 4], sw[c, 5]
            Y = apply_inertia(mc, bc, j, s0, s1, s2, s3, s4, s5)
            jc0, jc1, jc2 = Y[3] / m, Y[4] / m, Y[5] / m
            Nz = apply_inertia(mc, bc, j, ZYE[c, 0], ZYE[c, 1], ZYE[c, 2], ZYE[c, 3], ZYE[c, 4], ZYE[c, 5])
            sP = cobracket(s0, s1, s2, s3, s4, s5, Pc[j, 0], Pc[j, 1], Pc[j, 2], Pc[j, 3], Pc[j, 4], Pc[j, 5])
            X = shift(Cm, j, sP[0] - Nz[0], sP[1] - Nz[1], sP[2] - Nz[2], sP[3] - Nz[3], sP[4] - Nz[4], sP[5] - Nz[5])
            _put(out, 0, nv, c, (X[0] + (l1 * jc2 - l2 * jc1), X[1] + (l2 * jc0 - l0 * jc2),
                                 X[2] + (l0 * jc1 - l1 * jc0), X[3], X[4], X[5]))
            Ny = apply_inertia(mc, bc, j, ZYE[c, 6], ZYE[c, 7], ZYE[c, 8], ZYE[c, 9], ZYE[c, 10], ZYE[c, 11])
            Dz = d_apply(Dc, j, ZYE[c, 0], ZYE[c, 1], ZYE[c, 2])
            sF = cobracket(s0, s1, s2, s3, s4, s5, Fb[j, 0], Fb[j, 1], Fb[j, 2], Fb[j, 3], Fb[j, 4], Fb[j, 5])
            X = shift(Cm, j, sF[0] - Ny[0] - Dz[0], sF[1] - Ny[1] - Dz[1], sF[2] - Ny[2] - Dz[2],
                      sF[3] - Ny[3] - Dz[3], sF[4] - Ny[4] - Dz[4], sF[5] - Ny[5] - Dz[5])
            _put(out, 6, nv, c, (X[0] + (r1 * jc2 - r2 * jc1), X[1] + (r2 * jc0 - r0 * jc2),
                                 X[2] + (r0 * jc1 - r1 * jc0), X[3], X[4], X[5]))
            Ne = apply_inertia(mc, bc, j, ZYE[c, 12], ZYE[c, 13], ZYE[c, 14], ZYE[c, 15], ZYE[c, 16], ZYE[c, 17])
            Ds = d_apply(Dc, j, s0, s1, s2)
            _put(out, 12, nv, c, shift(Cm, j, Ne[0] + Ds[0], Ne[1] + Ds[1], Ne[2] + Ds[2], Ne[3] + Ds[3],
                                       Ne[4] + Ds[4], Ne[5] + Ds[5]))
            _put(out, 18, nv, c, shift(Cm, j, Y[0], Y[1], Y[2], Y[3], Y[4], Y[5]))
        par = jint[j, PARENT]
        if par >= 0:
            for k in range(12):
                Dc[par, k] += Dc[j, k]
            for k in range(6):
                Pc[par, k] += Pc[j, k]
                Fb[par, k] += Fb[j, k]


@njit(**KERNEL_ALLOC)
def centroidal_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, joints, nref, out):
    """``(dh_dq, dhdot_dq, dhdot_dv, dhdot_da)`` per state into ``out`` ``(B, 24 nv)`` (each ``6 x nv``, rows
    ``(angular; linear)``); the scratch of :func:`centroidal_derivative_state` allocated once per call."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(21 * n + 18 * nv)
    for b in range(Q.shape[0]):
        placements(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, K, parts_of(AG, True), joints)
        composite(jint, bi, bc)
        centroidal_derivative_state(jint, jflt, colj, sw, bi, bc, Vb, Ab, Fb, V[b], A[b], nref, o, S, out[b])


#: Every kernel of this module (the warm-up walks them; :data:`.frame_api.SELF_TESTS` has an entry for each).
KERNELS = (frames_kernel, centroidal_kernel, centroidal_derivatives_kernel)
