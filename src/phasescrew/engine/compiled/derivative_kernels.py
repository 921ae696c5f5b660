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

from ._derivative_passes import deriv_extra, deriv_size, deriv_work, derivative_state, fd_bias_state, \
    fd_derivative_state, fd_velocity_state, gravity_derivative_state, mass_derivative_state, psi_derivative_state
from ._passes import composite, kinematics, mass_lower
from ._state import HELPER, PASS, flag, ltdl, ltdl_solve, work

__all__ = ["KERNELS", "ZERO_NONE", "ZERO_DENSE", "ZERO_SPARSE", "all_related", "solve_block", "rnea_derivatives_kernel", "aba_derivatives_kernel", "gravity_derivative_kernel",
           "momentum_derivatives_kernel", "mass_derivative_kernel"]

#: Options of the derivative kernels: those of :mod:`._kernels` but with reference counting (one allocation).
KERNEL = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})

#: ``zero`` argument of the kernels: the outputs hold zeros already (a fresh ``np.zeros``); the dense-initialised
#: ones (``M^-1``) must be zeroed; every output must be (a reused ``out=`` on a tree: only related columns are
#: written).
ZERO_NONE, ZERO_DENSE, ZERO_SPARSE = 0, 1, 2


@njit(**PASS)
def all_related(lam):
    """Whether every pair of columns is related (ancestor or descendant) in the column tree ``lam``: a chain."""
    nv = lam.shape[0]
    pairs = 0
    for c in range(nv):
        pairs += 1
        a = lam[c]
        while a >= 0:
            pairs += 2
            a = lam[a]
    return pairs == nv * nv


@njit(**HELPER)
def solve_block(M, lam, Z, X, Y, Mi):
    """``[X | Y | Mi] <- (L^T D L)^-1 Z`` for ``Z = [dq | dv | 1]`` ``(nv, 3 nv)`` (solved in place in ``Z``),
    with the factors of :func:`._state.ltdl` and ``-D^-1`` on the first two blocks (a sign flip is exact: no
    pass negates the results).

    The three right-hand sides side by side make rows of ``3 nv`` contiguous entries, one vectorised loop
    per row operation, whole rows also where a tree's right-hand sides hold structural zeros: three loops
    of ``nv`` vectorise poorly for a small ``nv``, and the tree-sparse solve on the related entries only
    (index lists) was slower still (per state, solves alone: xarm7 0.45 against 0.34 µs, talos_reduced 6.2-7.1
    against 4.2-4.3 µs, tiago_dual 82 against 70 µs). ``D^-1``, ``L`` and the copy out of row ``k`` run in one
    loop, parents first (row ``k`` is final once its ancestors' rows are); per entry the operations of
    :func:`._state.ltdl_solve`, column by column.
    """
    nv = M.shape[0]
    w = 3 * nv
    for k in range(nv - 1, -1, -1):            # L^T y = x
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(w):
                Z[i, c] -= f * Z[k, c]
            i = lam[i]
    for k in range(nv):                        # z = D^-1 y (-D^-1 on dq, dv), L x = z, row k out
        r = 1.0 / M[k, k]
        nr = -r
        for c in range(2 * nv):
            Z[k, c] *= nr
        for c in range(2 * nv, w):
            Z[k, c] *= r
        i = lam[k]
        while i >= 0:
            f = M[k, i]
            for c in range(w):
                Z[k, c] -= f * Z[i, c]
            i = lam[i]
        for c in range(nv):
            X[k, c] = Z[k, c]
        for c in range(nv):
            Y[k, c] = Z[k, nv + c]
        for c in range(nv):
            Mi[k, c] = Z[k, 2 * nv + c]


@njit(**PASS)
def _copy_out(Z, oz, X):
    """``X <- Z[:, oz:oz + nv]``."""
    for r in range(X.shape[0]):
        for c in range(X.shape[1]):
            X[r, c] = Z[r, oz + c]


@njit(**KERNEL)
def rnea_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, DV, use_grav, zero, DQ):
    """``dtau/dq`` into ``DQ`` and ``dtau/dv`` into ``DV`` (``(B, nv, nv)``; eq. 41 differentiated) per state;
    ``zero`` (:data:`ZERO_SPARSE`): set every entry to zero first (only related columns are written). ``DV``
    comes with the states (the runtime splits it over the threads like them)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    Wd = deriv_work(S, n, nv)
    T2, vb, Z = deriv_extra(S, n, nv)
    for b in range(Q.shape[0]):
        if zero == ZERO_SPARSE:
            DQ[b, :, :] = 0.0
            DV[b, :, :] = 0.0
        for c in range(nv):                    # writable copies: derivative_state's one specialisation
            vb[c] = V[b, c]
            x[c] = A[b, c]
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        composite(jint, bi, bc)
        derivative_state(jint, jflt, colj, lam, grav, use_grav, sw, bi, bc, Vb, Ab, Fb, vb, x, Wd, DQ[b], 0, DV[b], 0)


@njit(**KERNEL)
def aba_derivatives_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, T, DV, MI, DQ):
    """``dFD/dq, dFD/dv, M^-1`` per state into ``DQ, DV, MI`` ``(B, nv, nv)``, every entry written: one forward
    pass of what does not depend on ``a`` (:func:`._derivative_passes.fd_velocity_state`), one backward pass for
    the composites, ``M`` and the bias ``h`` (:func:`._derivative_passes.fd_bias_state`), ``a = M^-1 (tau - h)``
    by LTDL, the RNEA derivatives at ``a`` (:func:`._derivative_passes.fd_derivative_state`: the acceleration's
    part, then the backward pass and the pairs) into a scratch ``[dq | dv | 1]``, then ``-M^-1`` times them and
    ``M^-1`` by one solve (:func:`solve_block`), copied out whole, row by row.

    The scratch's unrelated entries are zeroed per state on a tree (the solve fills them in), never on a chain
    (the pairs write every entry)."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    Wd = deriv_work(S, n, nv)
    T2, vb, Z = deriv_extra(S, n, nv)
    chain = all_related(lam)
    for b in range(Q.shape[0]):
        if chain:
            Z[:, 2 * nv:] = 0.0
        else:
            Z[:, :] = 0.0
        for r in range(nv):
            Z[r, 2 * nv + r] = 1.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        fd_velocity_state(jint, jflt, grav, sw, bi, bc, Vb, Ab, Fb, K, V[b], Wd)
        fd_bias_state(jint, jflt, colj, lam, sw, bc, K, Wd, M, x)
        for c in range(nv):
            x[c] = T[b, c] - x[c]
        ltdl(M, lam)
        ltdl_solve(M, lam, x)                  # a = FD(q, v, tau)
        fd_derivative_state(jint, jflt, colj, lam, grav, sw, bi, bc, Vb, Ab, Fb, K, x, Wd, Z, 0, Z, nv)
        solve_block(M, lam, Z, DQ[b], DV[b], MI[b])


@njit(**KERNEL)
def gravity_derivative_kernel(jint, jflt, cols, colj, lam, grav, W, Q, zero, DG):
    """``dg/dq`` per state into ``DG`` ``(B, nv, nv)`` (:func:`._derivative_passes.gravity_derivative_state`);
    ``zero`` as in :func:`rnea_derivatives_kernel`."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    S = np.empty(deriv_size(n, nv))
    Wd = deriv_work(S, n, nv)
    for b in range(Q.shape[0]):
        if zero == ZERO_SPARSE:
            DG[b, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        composite(jint, bi, bc)
        gravity_derivative_state(jint, jflt, colj, grav, sw, bc, Wd, DG[b])


@njit(**PASS)
def _solve_rows2(M, lam, X, Y):
    """In place ``X, Y <- (L^T D L)^-1 X, ...`` (:func:`._state.ltdl`'s factors), a row at a time (the
    column-by-column :func:`._state.ltdl_solve` on whole contiguous rows; the same operations per entry)."""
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
    Wd = deriv_work(S, n, nv)
    T2, zv, Z = deriv_extra(S, n, nv)
    Z[:, :] = 0.0
    for c in range(nv):
        zv[c] = 0.0
    for b in range(Q.shape[0]):
        A1, A2, Dq, Dp = DVQ[b], MI[b], DPQ[b], DPP[b]
        if zero == ZERO_SPARSE:
            Dq[:, :] = 0.0
            Dp[:, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        composite(jint, bi, bc)
        mass_lower(jflt, colj, lam, sw, bc, M)
        ltdl(M, lam)
        for c in range(nv):
            x[c] = P[b, c]
        ltdl_solve(M, lam, x)
        psi_derivative_state(jint, jflt, colj, grav, sw, bi, bc, Vb, Fb, x, Wd, Dq, Dp)
        derivative_state(jint, jflt, colj, lam, grav, flag(False, Q), sw, bi, bc, Vb, Ab, Fb, zv, x, Wd, Z, 0, Z, nv)
        _copy_out(Z, 0, A1)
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
    Wd = deriv_work(S, n, nv)
    for b in range(Q.shape[0]):
        DM[b, :, :, :] = 0.0
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        composite(jint, bi, bc)
        mass_derivative_state(jint, jflt, colj, sw, bc, Wd, DM[b])


#: Every derivative kernel (the cache guard walks them).
KERNELS = (rnea_derivatives_kernel, aba_derivatives_kernel, gravity_derivative_kernel, momentum_derivatives_kernel,
           mass_derivative_kernel)
#: The passes defined here (cached on their own, checked with the kernels).
PASSES = (all_related, _copy_out, _solve_rows2)
