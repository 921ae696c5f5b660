"""The compiled kernels: one loop over a block of states per quantity family (numba, float64, FMA contraction only).

Every kernel takes the joint table (``jint, jflt, cols, colj, lam, grav``,
:mod:`._table`), a flat workspace ``W`` (:func:`._table.work_size` doubles),
C-contiguous ``(B, nq)`` / ``(B, nv)`` states and the output ``(B, ...)``, and
computes the states one after the other, each by the same code and
independently of the others: a state's result does not depend on the block it
comes in, hence not on the thread count or the chunking (:mod:`._runtime` splits the batch over threads).

Floating point: every kernel, pass and helper is compiled with ``fastmath={"contract"}`` and nothing else of
fastmath: a product followed by a sum may become one fused multiply-add (one rounding instead of two, where
the CPU has FMA), but nothing is reassociated, no NaN or infinity is assumed away and no reciprocal is
approximated. Per state the code, hence the rounding, is the same at every thread count and chunking (tested
bit for bit). Measured in one process against the same code without it, best of 30, 1 thread: xarm7
``inverse_dynamics`` and ``inverse_dynamics_derivatives`` 0.88-0.89 x, ``forward_dynamics_derivatives``
0.95 x; tiago_dual ``mass_matrix`` 0.94 x, ``inverse_dynamics_derivatives`` 0.96 x. The values move in the last
bits (the numpy engine's products are rounded twice): the two backends agree as before, to about 1e-15 of
their scale on well-conditioned robots.

Kernels are compiled once (``cache=True``: on disk, then loaded by every
process) and serve every robot: they see only arrays. They release the GIL
(``nogil``), allocate nothing and do no reference counting (``_nrt=False``;
with it, each array passed to an inlined helper cost an atomic increment and
decrement per joint, which made the kernels 2-4 times slower).

numba internal (justified): ``_nrt=False`` is an undocumented option of
``@njit``. It is safe here because no kernel, pass or helper allocates (every
array is a view of the caller's workspace or an argument);
``tests/engine/compiled/test_kernel_cache_numba.py`` checks that numba still accepts
it and that it still removes the reference counting, so a numba that drops
or changes it fails the suite, not the kernels.

Adding a kernel (for example a derivative kernel in a new file of this
package): decorate it with ``@njit(**KERNEL)``, import it here and add it to
:data:`KERNELS`; reach it through :func:`._runtime.kernel` (by name, as
:mod:`.api` does), never by calling the dispatcher directly before that;
give it a :data:`._selftest.SELF_TESTS` entry and regenerate
:mod:`._selftest_values`; list it in :data:`LIGHT_WORK` if it never uses the
workspace's ``M``. Every ``@njit`` function of a module the loader passes to
:func:`._runtime._relocate` is cached in phasescrew's folder: a new module of
njit functions joins the tuple there.
"""

from __future__ import annotations

from numba import njit

from ._passes import (aba_pass, composite, coriolis_state, gravity_state, hamilton_pass, kinematics, mass_lower,
                      mass_state, momenta, potential, rnea_pass, twist)
from ._state import aba_work, flag, ltdl, ltdl_solve, screw_to_origin, work
from ._table import MASS, NV, PARENT, VI

__all__ = ["KERNELS", "gravity_kernel", "rnea_kernel", "mass_kernel", "coriolis_kernel", "lagrangian_kernel",
           "hamiltonian_kernel", "forward_dynamics_kernel", "screws_kernel"]

#: Options of every kernel (see the module docstring).
KERNEL = dict(cache=True, nogil=True, _nrt=False, error_model="numpy", fastmath={"contract"})

# modes of the kernels that serve several quantities
EK, EP, MOMENTUM, TOTAL, COSCREWS = 0, 1, 2, 3, 4
DH_DP, HAMILTONIAN, DH_DQ, MOMENTUM_RATE = 0, 1, 2, 3
SOLVE_NONE, SOLVE_LTDL, SOLVE_ABA = 0, 1, 2     # how the Hamiltonian kernel gets v = M^-1 p
SCREWS, JACOBIAN, TWISTS, GRAVITY = 0, 1, 2, 3


@njit(**KERNEL)
def gravity_kernel(jint, jflt, cols, colj, lam, grav, W, Q, out):
    """``g(q)`` per state into ``out`` ``(B, nv)`` (eqs. 40-41, see :func:`._passes.gravity_state`)."""
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], cols.shape[0])
    for b in range(Q.shape[0]):
        gravity_state(jint, jflt, cols, grav, Q[b], out[b], fr, sw, bi, o, tmp)


@njit(**KERNEL)
def rnea_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, A, has_a, out):
    """``tau = M a + C v + g`` (eq. 41) per state into ``out`` ``(B, nv)``; ``has_a=False``: the bias ``C v + g``."""
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], cols.shape[0])
    for b in range(Q.shape[0]):
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        rnea_pass(jint, jflt, grav, sw, bi, V[b], A[b], has_a, Vb, Ab, Fb, out[b])


@njit(**KERNEL)
def mass_kernel(jint, jflt, cols, colj, lam, grav, W, Q, zero, out):
    """``M(q)`` per state into ``out`` ``(B, nv, nv)`` (eqs. 34-35); ``zero``: set every entry to zero first
    (the kernel writes the entries of related columns only)."""
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], cols.shape[0])
    for b in range(Q.shape[0]):
        if zero:
            out[b, :, :] = 0.0
        mass_state(jint, jflt, cols, colj, lam, Q[b], fr, sw, bi, bc, o, tmp, out[b])


@njit(**KERNEL)
def coriolis_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, zero, out):
    """``C(q, v)`` per state into ``out`` ``(B, nv, nv)`` (see :func:`._passes.coriolis_state`); ``zero`` as
    in :func:`mass_kernel`."""
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], cols.shape[0])
    for b in range(Q.shape[0]):
        if zero:
            out[b, :, :] = 0.0
        coriolis_state(jint, jflt, cols, colj, lam, Q[b], V[b], out[b], fr, sw, bi, Vb, sd, K, o, tmp)


@njit(**KERNEL)
def lagrangian_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, mode, out):
    """The Lagrangian side per state, by ``mode``:

    * ``EK``: ``E_k = 1/2 sum_j V_j^T N_j V_j`` (eq. 35) into ``out[b, 0]``;
    * ``EP`` (``V`` unused): ``E_p = -g . sum_j h_j`` (eq. 36, sign fixed) into ``out[b, 0]``;
    * ``MOMENTUM``: ``p = M v``, ``p_c = s_c . P^c_j`` with ``P_j = N_j V_j`` (eqs. 33, A4) into ``out[b]``;
    * ``TOTAL``: the momentum co-screw ``sum_j P_j`` at the world origin, ``(angular; linear)`` (eq. 33
      summed), into ``out[b, 0:6]``;
    * ``COSCREWS``: each ``P_j`` at the world origin (eq. 33) into ``out[b, 6 j:6 j + 6]``.
    """
    n = jint.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, cols.shape[0])
    for b in range(Q.shape[0]):
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, mode != EP)
        if mode == EP:
            out[b, 0] = potential(jint, jflt, grav, bi, o)
            continue
        for c in range(cols.shape[0]):          # a writable copy: momenta's one specialisation (hamilton_pass's)
            x[c] = V[b, c]
        ek = momenta(jint, jflt, sw, bi, x, Vb, Fb)
        if mode == EK:
            out[b, 0] = ek
        elif mode == TOTAL:
            for k in range(6):
                out[b, k] = 0.0
            for j in range(n):
                screw_to_origin(jint, o, j, Fb[j], tmp, True)
                for k in range(6):
                    out[b, k] += tmp[k]
        elif mode == COSCREWS:
            for j in range(n):
                screw_to_origin(jint, o, j, Fb[j], out[b, 6 * j:6 * j + 6], True)
        else:
            for j in range(n - 1, -1, -1):
                vi = jint[j, VI]
                for c in range(vi, vi + jint[j, NV]):
                    out[b, c] = (sw[c, 0] * Fb[j, 0] + sw[c, 1] * Fb[j, 1] + sw[c, 2] * Fb[j, 2]
                                 + sw[c, 3] * Fb[j, 3] + sw[c, 4] * Fb[j, 4] + sw[c, 5] * Fb[j, 5])
                par = jint[j, PARENT]
                if par >= 0:
                    for k in range(6):
                        Fb[par, k] += Fb[j, k]


@njit(**KERNEL)
def hamiltonian_kernel(jint, jflt, cols, colj, lam, grav, W, Q, P, T, mode, solve, Z, out):
    """Hamilton's equations per state, with ``v = M^-1 p`` (eqs. 42-48):

    ``DH_DP``: ``v`` (eqs. 43, 46) into ``out[b]``; ``HAMILTONIAN``: ``H = 1/2 p.v + E_p`` (eq. 42) into
    ``out[b, 0]``; ``DH_DQ``: ``g - C^T v`` (eq. 47); ``MOMENTUM_RATE``: ``tau - dH/dq`` (eqs. 45, 48;
    ``T`` = tau). ``solve``: ``SOLVE_LTDL`` solves ``M v = p`` by the LTDL factorisation of M,
    ``SOLVE_ABA`` by the articulated-body algorithm at zero velocity and gravity (:func:`._passes.aba_pass`:
    ``M^-1 (p - C 0 - 0) = M^-1 p``, O(nv) per state; the deep trees' choice, :func:`._table.prefers_aba`),
    ``SOLVE_NONE`` takes ``P`` as the velocity ``v`` itself (``DH_DQ`` only: the coupled chains solve with
    their coupled M, see :mod:`.api`). ``Z``: at least ``max(nv, 3)`` zeros (the velocity and gravity of
    the ``SOLVE_ABA`` pass; the kernels allocate nothing).
    """
    nv = cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], nv)
    IA, pA, U, A, Du = aba_work(W, jint.shape[0], nv)
    still, no_gravity = Z[:nv], Z[:3]
    for b in range(Q.shape[0]):
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        for c in range(nv):
            x[c] = P[b, c]
        if solve == SOLVE_ABA:
            aba_pass(jint, jflt, no_gravity, colj, lam, sw, bi, still, P[b], Vb, sd, IA, pA, U, A, Du, x)
        elif solve == SOLVE_LTDL:
            composite(jint, bi, bc)
            mass_lower(jflt, colj, lam, sw, bc, M)
            ltdl(M, lam)
            ltdl_solve(M, lam, x)
        if mode == DH_DP:
            for c in range(nv):
                out[b, c] = x[c]
        elif mode == HAMILTONIAN:
            pv = 0.0
            for c in range(nv):
                pv += P[b, c] * x[c]
            out[b, 0] = 0.5 * pv + potential(jint, jflt, grav, bi, o)
        else:
            hamilton_pass(jint, jflt, grav, sw, bi, x, Vb, Fb, out[b])
            if mode == MOMENTUM_RATE:
                for c in range(nv):
                    out[b, c] = T[b, c] - out[b, c]


@njit(**KERNEL)
def forward_dynamics_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, T, aba, out):
    """``dv/dt = M^-1 (tau - C v - g)`` per state (eq. 41 solved for the acceleration), by ``aba``:

    * ``True``: the articulated-body algorithm (:func:`._passes.aba_pass`), O(nv) per state;
    * ``False``: the RNEA bias (eq. 41 at ``a = 0``), M (eqs. 34-35) and the LTDL solve, O(sum of the
      columns' depths squared) per state.
    """
    nv = cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, jint.shape[0], nv)
    IA, pA, U, A, Du = aba_work(W, jint.shape[0], nv)
    for b in range(Q.shape[0]):
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(True, Q))
        if aba:
            aba_pass(jint, jflt, grav, colj, lam, sw, bi, V[b], T[b], Vb, sd, IA, pA, U, A, Du, out[b])
            continue
        composite(jint, bi, bc)
        mass_lower(jflt, colj, lam, sw, bc, M)
        rnea_pass(jint, jflt, grav, sw, bi, V[b], V[b], flag(False, Q), Vb, Ab, Fb, x)
        for c in range(nv):
            x[c] = T[b, c] - x[c]
        ltdl(M, lam)
        ltdl_solve(M, lam, x)
        for c in range(nv):
            out[b, c] = x[c]


@njit(**KERNEL)
def screws_kernel(jint, jflt, cols, colj, lam, grav, W, Q, V, mode, out):
    """World-origin outputs per state, by ``mode``: ``SCREWS`` the current screws ``s_c`` ``(nv, 6)`` (eq. 26),
    ``JACOBIAN`` the space Jacobian ``(6, nv)`` (eq. 27's columns), ``TWISTS`` the body twists ``V_j``
    ``(n, 6)`` (eq. 27), ``GRAVITY`` the gravity co-screws ``G_j = (h_j x g; m_j g)`` ``(n, 6)``; each
    moved from its reference point to the world origin, flattened into ``out[b]``."""
    n, nv = jint.shape[0], cols.shape[0]
    fr, sw, bi, bc, Vb, Ab, Fb, sd, M, x, o, tmp, K = work(W, n, nv)
    for b in range(Q.shape[0]):
        kinematics(jint, jflt, cols, Q[b], fr, sw, bi, o, tmp, flag(False, Q))
        if mode == SCREWS or mode == JACOBIAN:
            for c in range(nv):
                screw_to_origin(jint, o, colj[c], sw[c], tmp, False)
                for k in range(6):
                    if mode == SCREWS:
                        out[b, 6 * c + k] = tmp[k]
                    else:
                        out[b, k * nv + c] = tmp[k]
        elif mode == TWISTS:
            for j in range(n):
                twist(jint, sw, V[b], j, Vb)
                screw_to_origin(jint, o, j, Vb[j], out[b, 6 * j:6 * j + 6], False)
        else:
            for j in range(n):
                m = jflt[j, MASS]
                h0, h1, h2 = bi[j, 0], bi[j, 1], bi[j, 2]
                Fb[j, 0] = h1 * grav[2] - h2 * grav[1]
                Fb[j, 1] = h2 * grav[0] - h0 * grav[2]
                Fb[j, 2] = h0 * grav[1] - h1 * grav[0]
                Fb[j, 3], Fb[j, 4], Fb[j, 5] = grav[0] * m, grav[1] * m, grav[2] * m
                screw_to_origin(jint, o, j, Fb[j], out[b, 6 * j:6 * j + 6], True)


#: The kernels that never use the workspace's ``nv x nv`` block ``M`` (:func:`._state.work`): their workspace is
#: O(n), so O(n) quantities run in O(n) memory. A kernel not listed gets the block.
LIGHT_WORK = frozenset({"gravity_kernel", "rnea_kernel", "mass_kernel", "coriolis_kernel", "lagrangian_kernel",
                        "screws_kernel"})

#: Every kernel (the warm-up and the self-test walk them; each has its entry in :data:`._selftest.SELF_TESTS`).
KERNELS = (gravity_kernel, rnea_kernel, mass_kernel, coriolis_kernel, lagrangian_kernel, hamiltonian_kernel,
           forward_dynamics_kernel, screws_kernel)
