"""The compiled kernels of the derivatives (numba): one loop over a block of states, as :mod:`._kernels`.

Each kernel takes the joint table, the workspace ``W`` of :mod:`._state` and the states, computes them one
after the other with the same code (a state's result does not depend on the block it comes in, hence not on
the thread count: :mod:`._runtime` splits the batch), and allocates the derivative scratch
(:func:`._derivative_passes.deriv_size` doubles) once per call: unlike :mod:`._kernels` they are compiled with
numba's reference counting, which only the allocation uses (the passes they call are compiled without it).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._derivative_passes import deriv_extra, deriv_size, derivative_state, gravity_derivative_state, \
    mass_derivative_state, psi_derivative_state
from ._passes import composite, kinematics, mass_lower, rnea_pass
from ._state import PASS, ltdl, ltdl_solve, work

__all__ = ["KERNELS", "rnea_derivatives_kernel", "aba_derivatives_kernel", "gravity_derivative_kernel",
           "momentum_derivatives_kernel", "mass_derivative_kernel"]

#: Options of the derivative kernels: those of :mod:`._kernels` but with reference counting (one allocation).
KERNEL = dict(cache=True, nogil=True, error_model="numpy")


@njit(**PASS)
def _solve_rows(M, lam, X, Y, Z):
    """In place ``X, Y, Z <- (L^T D L)^-1 X, ...`` (:func:`._state.ltdl`'s factors), a row at a time (the
    column-by-column :func:`._state.ltdl_solve` on whole contiguous rows; the same operations per entry)."""
    nv = M.shape[0]
    for k in range(nv - 1, -1, -1):
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(nv):
                X[i, c] -= f * X[k, c]
                Y[i, c] -= f * Y[k, c]
                Z[i, c] -= f * Z[k, c]
            i = lam[i]
    for k in range(nv):
        d = M[k, k]
        for c in range(nv):
            X[k, c] /= d
            Y[k, c] /= d
            Z[k, c] /= d
    for k in range(nv):
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(nv):
                X[k, c] -= f * X[i, c]
                Y[k, c] -= f * Y[i, c]
                Z[k, c] -= f * Z[i, c]
            i = lam[i]


@njit(**KERNEL)
def rnea_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, DV, use_grav, zero, DQ):
    """``dtau/dq`` into ``DQ`` and ``dtau/dv`` into ``DV`` (``(B, nv, nv)``; eq. 41 differentiated) per state;
    ``zero``: set every entry to zero first (only related columns are written). ``DV`` comes with the states
    (the runtime splits it over the threads like them)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    for b in range(Q.shape[0]):
        if zero:
            DQ[b, :, :] = 0.0
            DV[b, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, True)
        composite(jint, bi, bc)
        derivative_state(jint, jflt, colj, grav, use_grav, sw, bi, bc, Vb, Ab, Fb, V[b], A[b], S, DQ[b], DV[b])


@njit(**KERNEL)
def aba_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, T, DV, MI, zero, DQ):
    """``dFD/dq, dFD/dv, M^-1`` per state into ``DQ, DV, MI`` ``(B, nv, nv)``: ``a = M^-1 (tau - h)`` by the RNEA
    bias and LTDL, the RNEA derivatives at ``a``, then ``-M^-1`` times them and ``M^-1`` (:func:`_solve_rows`)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    for b in range(Q.shape[0]):
        if zero:
            DQ[b, :, :] = 0.0
            DV[b, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, True)
        composite(jint, bi, bc)
        mass_lower(jflt, colj, lam, sw, bc, M)
        rnea_pass(jint, jflt, grav, sw, bi, V[b], V[b], False, Vb, Ab, Fb, x)
        for c in range(nv):
            x[c] = T[b, c] - x[c]
        ltdl(M, lam)
        ltdl_solve(M, lam, x)                      # a = FD(q, v, tau); bc still holds the composites
        derivative_state(jint, jflt, colj, grav, True, sw, bi, bc, Vb, Ab, Fb, V[b], x, S, DQ[b], DV[b])
        Mi = MI[b]
        for r in range(nv):
            for c in range(nv):
                Mi[r, c] = 0.0
            Mi[r, r] = 1.0
        _solve_rows(M, lam, DQ[b], DV[b], Mi)
        for r in range(nv):
            for c in range(nv):
                DQ[b, r, c] = -DQ[b, r, c]
                DV[b, r, c] = -DV[b, r, c]


@njit(**KERNEL)
def gravity_derivative_kernel(jint, jflt, cols, colj, lam, grav, W, Q, zero, DG):
    """``dg/dq`` per state into ``DG`` ``(B, nv, nv)`` (:func:`._derivative_passes.gravity_derivative_state`)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    for b in range(Q.shape[0]):
        if zero:
            DG[b, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, True)
        composite(jint, bi, bc)
        gravity_derivative_state(jint, jflt, colj, grav, sw, bc, S, DG[b])


@njit(**PASS)
def _solve_rows2(M, lam, X, Y):
    """:func:`_solve_rows` on two matrices."""
    nv = M.shape[0]
    for k in range(nv - 1, -1, -1):
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(nv):
                X[i, c] -= f * X[k, c]
                Y[i, c] -= f * Y[k, c]
            i = lam[i]
    for k in range(nv):
        d = M[k, k]
        for c in range(nv):
            X[k, c] /= d
            Y[k, c] /= d
    for k in range(nv):
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(nv):
                X[k, c] -= f * X[i, c]
                Y[k, c] -= f * Y[i, c]
            i = lam[i]


@njit(**KERNEL)
def momentum_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, P, DPP, DVQ, MI, zero, DPQ):
    """Hamilton's equations linearised per state (eqs. 46-48) into ``DPQ = dpdot/dq`` (fixed ``p``),
    ``DPP = dpdot/dp``, ``DVQ = dv/dq`` (fixed ``p``) and ``MI = M^-1``, each ``(B, nv, nv)``.

    ``v = M^-1 p`` (LTDL); ``dpsi/dq``, ``dpsi/dv`` (:func:`._derivative_passes.psi_derivative_state`);
    ``d(M v)/dq`` = the RNEA derivatives at zero velocity and gravity, acceleration ``v``;
    ``dv/dq = -M^-1 d(M v)/dq``; ``dpdot/dq = -(dpsi/dq + dpsi/dv dv/dq)``, ``dpdot/dp = -dpsi/dv M^-1``.
    """
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    T2, zv = deriv_extra(S, n, nv)
    for c in range(nv):
        zv[c] = 0.0
    for b in range(Q.shape[0]):
        A1, A2, Dq, Dp = DVQ[b], MI[b], DPQ[b], DPP[b]
        if zero:
            Dq[:, :] = 0.0
            Dp[:, :] = 0.0
            A1[:, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, True)
        composite(jint, bi, bc)
        mass_lower(jflt, colj, lam, sw, bc, M)
        ltdl(M, lam)
        for c in range(nv):
            x[c] = P[b, c]
        ltdl_solve(M, lam, x)
        psi_derivative_state(jint, jflt, colj, grav, sw, bi, bc, Vb, Fb, x, S, Dq, Dp)
        derivative_state(jint, jflt, colj, grav, False, sw, bi, bc, Vb, Ab, Fb, zv, x, S, A1, T2)
        for r in range(nv):
            for c in range(nv):
                A2[r, c] = 0.0
            A2[r, r] = 1.0
        _solve_rows2(M, lam, A1, A2)                  # A1 = M^-1 d(M v)/dq = -dv/dq, A2 = M^-1
        for r in range(nv):
            for c in range(nv):
                acc = -Dq[r, c]
                for k in range(nv):
                    acc += Dp[r, k] * A1[k, c]
                T2[r, c] = acc
        for r in range(nv):
            for c in range(nv):
                Dq[r, c] = T2[r, c]
        for r in range(nv):
            for c in range(nv):
                acc = 0.0
                for k in range(nv):
                    acc -= Dp[r, k] * A2[k, c]
                T2[r, c] = acc
        for r in range(nv):
            for c in range(nv):
                Dp[r, c] = T2[r, c]
                A1[r, c] = -A1[r, c]


@njit(**KERNEL)
def mass_derivative_kernel(jint, jflt, cols, colj, lam, grav, W, Q, DM):
    """``dM/dq`` per state into ``DM`` ``(B, nv, nv, nv)``, ``DM[b, i, j, k] = dM_ij/dq_k``
    (:func:`._derivative_passes.mass_derivative_state`)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    for b in range(Q.shape[0]):
        DM[b, :, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, True)
        composite(jint, bi, bc)
        mass_derivative_state(jint, jflt, colj, sw, bc, S, DM[b])


#: Every derivative kernel (the cache guard walks them).
KERNELS = (rnea_derivatives_kernel, aba_derivatives_kernel, gravity_derivative_kernel, momentum_derivatives_kernel,
           mass_derivative_kernel)
#: The passes defined here (cached on their own, checked with the kernels).
PASSES = (_solve_rows, _solve_rows2)
