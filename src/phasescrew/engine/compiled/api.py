"""The compiled backend's functions: the numpy engine's signatures and checks, batched over leading axes.

Each function takes a :class:`~phasescrew.Chain` and states as the numpy
engine does (:mod:`phasescrew.engine`: ``q`` ``(..., nq)``, ``v, a, p, tau``
``(..., nv)``, leading axes broadcast; the same shape checks and errors) and
returns the same shapes. ``out=`` (keyword) is a C-contiguous writeable
float64 array of the result's shape to write into instead of a fresh one
(reusing it saves the page faults of fresh memory, which dominate for large
outputs such as the 101 x 101 mass matrices of tiago_dual).

Choices, named:

* **Mimic joints** (``mimic=True``) as in the numpy engine: the kernels run on
  the uncoupled twin and the coupling matrix ``S`` maps the results
  (:mod:`phasescrew.engine._coupling`, the same code); the coupled mass matrix
  ``S^T M_u S`` no longer has the tree's sparsity, so the quantities that solve
  ``M x = y`` on such chains use numpy's LAPACK solve, like the numpy engine.
* **Solves** (``dH_dp``, ``dH_dq``, ``momentum_rate``, ``hamiltonian``,
  ``forward_dynamics``) factor ``M = L^T D L`` along the tree (Featherstone's
  LTDL, no fill-in, no pivoting: M is symmetric positive definite unless a
  joint moves a massless subtree, which raises
  :class:`~phasescrew.SingularMassMatrixError` as in the numpy engine; a
  numerically singular M gives inf or nan instead of numpy's ``LinAlgError``).
  ``forward_dynamics`` is the RNEA bias, M and the LTDL solve on shallow trees and the
  articulated-body algorithm on deep ones (:func:`forward_dynamics`, :func:`._table.prefers_aba`).
* **Kernels** are reached through :func:`._runtime.kernel` (by name, with
  this module's self-test): loaded from phasescrew's checked disk cache or
  compiled, and self-tested once per process (:mod:`._diskcache`,
  :mod:`._selftest`).
* **Inputs** are taken as read-only views when they already are C-contiguous
  float64 (copied otherwise), so that every call reaches the same compiled
  specialisation of a kernel.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from ..numpy._batch import flatten_states as _flatten
from .._coupling import coupling_of
from .._inputs import check_out as _check_out, into_out as _finish
from ..numpy._ops import solve_states
from ..numpy.hamiltonian import check_regular as _check_regular
from ...errors import PhasescrewError
from . import _announce, _catalog, _compile, _runtime, _selftest
from ._table import table_of

__all__ = ["mass_matrix", "gravity_torque", "coriolis_matrix", "inverse_dynamics", "bias_force",
           "forward_dynamics", "kinetic_energy", "potential_energy", "momentum", "total_momentum", "hamiltonian",
           "dH_dp", "dH_dq", "momentum_rate", "space_jacobian", "current_screws", "link_twists",
           "momentum_coscrews", "gravity_coscrews"]


#: Matrix outputs at least this large are allocated zeroed (glibc serves them from fresh pages, zero already).
FRESH_ZERO_BYTES = 32 * 2**20


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    v = a.view()
    v.flags.writeable = False
    return v


def _evaluate(chain, kernel: str, arrays, shape, *extra, unused=0, kshape=None, out=None,
              matrix=False) -> np.ndarray:
    """Run ``kernel`` on the (uncoupled) chain's flattened states; the result ``lead + shape``.

    ``unused``: that many ``(1, nv)`` placeholders follow the states (inputs
    the kernel's mode does not read); ``kshape`` is the kernel's view of one
    state's result (default ``shape``); ``matrix``: an ``(nv, nv)`` result of
    which the kernel writes the entries of related columns only (a tree's M
    and C): it zeroes each state's matrix first, unless the output is a fresh
    allocation of at least :data:`FRESH_ZERO_BYTES`, which comes zeroed from
    the operating system (``np.zeros`` of a smaller array may reuse memory and
    pay one more pass over it).
    """
    table = table_of(chain)
    lead, flat = _flatten(chain, *arrays)
    flat = [_frozen(a) for a in flat] + [_placeholder(chain.nv)] * unused
    B = flat[0].shape[0]
    kshape = shape if kshape is None else kshape
    zero = matrix and not table.related_all
    if out is not None:
        res = _check_out(chain, out, lead + shape, flat)
    elif zero and B * 8 * table.nv ** 2 >= FRESH_ZERO_BYTES:
        res, zero = np.zeros(lead + shape), False
    else:
        res = np.empty(lead + shape)
    if matrix:
        extra = extra + (zero,)
    _runtime.run(_runtime.kernel(kernel, self_test), table, flat, res.reshape((B,) + kshape), *extra)
    return res


def self_test(kernel: str) -> list[str]:
    """This module's functions of ``kernel``'s family against the stored values (:mod:`._selftest`)."""
    return _selftest.mismatches(kernel, sys.modules[__name__])


def _placeholder(nv: int) -> np.ndarray:
    p = np.zeros((1, nv))
    p.flags.writeable = False
    return p


def _k():
    return _runtime.kernels()


# --------------------------------------------------------------------------- dynamics (eqs. 34-41)

def mass_matrix(chain, q, *, out=None) -> np.ndarray:
    """M(q), ``(..., nv, nv)``: ``M_ik = s_i^T N^c_k s_k`` for ``i`` an ancestor of ``k`` (eqs. 34-35)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.matrix(mass_matrix(c.uncoupled, c.q(q))), out)
    n = chain.nv
    return _evaluate(chain, "mass_kernel", (q,), (n, n), out=out, matrix=True)


def gravity_torque(chain, q, *, out=None) -> np.ndarray:
    """g(q), ``(..., nv)``: ``g_i = -sum_{j >= i} G_j^T s_i`` (eqs. 40-41), ``= dE_p/dq``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.force(gravity_torque(c.uncoupled, c.q(q))), out)
    return _evaluate(chain, "gravity_kernel", (q,), (chain.nv,), out=out)


def coriolis_matrix(chain, q, v, *, out=None) -> np.ndarray:
    """C(q, v), ``(..., nv, nv)``, with ``dM/dt = C + C^T`` (Pinocchio's ``computeCoriolisMatrix``)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.matrix(coriolis_matrix(c.uncoupled, c.q(q), c.v(v))), out)
    n = chain.nv
    return _evaluate(chain, "coriolis_kernel", (q, v), (n, n), out=out, matrix=True)


def inverse_dynamics(chain, q, v, a, *, out=None) -> np.ndarray:
    """``tau = M a + C v + g``, ``(..., nv)`` (eq. 41, recursive Newton-Euler)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.force(inverse_dynamics(c.uncoupled, c.q(q), c.v(v), c.v(a))), out)
    return _evaluate(chain, "rnea_kernel", (q, v, a), (chain.nv,), True, out=out)


def bias_force(chain, q, v, *, out=None) -> np.ndarray:
    """``h(q, v) = C(q, v) v + g(q)``, ``(..., nv)``: eq. 41 at zero acceleration."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.force(bias_force(c.uncoupled, c.q(q), c.v(v))), out)
    return _evaluate(chain, "rnea_kernel", (q, v, v), (chain.nv,), False, out=out)


def kinetic_energy(chain, q, v, *, out=None) -> np.ndarray:
    """``E_k = sum_j 1/2 V_j^T N_j V_j`` (eq. 35), ``(...)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, kinetic_energy(c.uncoupled, c.q(q), c.v(v)), out)
    return _evaluate(chain, "lagrangian_kernel", (q, v), (), _k().EK, kshape=(1,), out=out)


def potential_energy(chain, q, *, out=None) -> np.ndarray:
    """``E_p = -sum_j m_j g . c_j`` (eq. 36 with the sign fixed; Pinocchio's zero), ``(...)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, potential_energy(c.uncoupled, c.q(q)), out)
    return _evaluate(chain, "lagrangian_kernel", (q,), (), _k().EP, unused=1, kshape=(1,), out=out)


def momentum(chain, q, v, *, out=None) -> np.ndarray:
    """``p = M v``, ``p_i = sum_{j >= i} s_i^T N_j V_j`` (eqs. 33, A4), ``(..., nv)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.force(momentum(c.uncoupled, c.q(q), c.v(v))), out)
    return _evaluate(chain, "lagrangian_kernel", (q, v), (chain.nv,), _k().MOMENTUM, out=out)


def total_momentum(chain, q, v, *, out=None) -> np.ndarray:
    """The momentum co-screw ``sum_j P_j`` at the world origin (eq. 33 summed), ``(..., 6)`` (angular; linear)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, total_momentum(c.uncoupled, c.q(q), c.v(v)), out)
    return _evaluate(chain, "lagrangian_kernel", (q, v), (6,), _k().TOTAL, out=out)


def momentum_coscrews(chain, q, v, *, out=None) -> np.ndarray:
    """``P_j = N_j V_j`` (eq. 33), ``(..., n_joints, 6)`` (angular; linear) at the world origin."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, momentum_coscrews(c.uncoupled, c.q(q), c.v(v)), out)
    n = chain.n_joints
    return _evaluate(chain, "lagrangian_kernel", (q, v), (n, 6), _k().COSCREWS, kshape=(6 * n,), out=out)


# --------------------------------------------------------------------------- Hamilton's equations (eqs. 42-48)

def _coupled_velocity(chain, q, p):
    """``v = M^-1 p`` on a chain with coupled mimic joints (``M = S^T M_u S``, numpy's solve)."""
    M = mass_matrix(chain, q)
    return solve_states(M, p)


def _zeros(nv: int) -> np.ndarray:
    """``max(nv, 3)`` read-only zeros: the still velocity and the absent gravity of the kernels' ABA solve."""
    z = np.zeros(max(nv, 3))
    z.flags.writeable = False
    return z


def _hamilton(chain, q, p, tau, mode_name, shape, kshape, out, aba):
    """Hamilton's equations on an uncoupled chain; ``v = M^-1 p`` by the articulated-body algorithm on a deep
    tree (``aba=None``: :func:`._table.prefers_aba`, as :func:`forward_dynamics`), else by the LTDL solve."""
    _check_regular(chain)
    arrays = (q, p) if tau is None else (q, p, tau)
    use_aba = table_of(chain).aba if aba is None else bool(aba)
    solve = _k().SOLVE_ABA if use_aba else _k().SOLVE_LTDL
    return _evaluate(chain, "hamiltonian_kernel", arrays, shape, getattr(_k(), mode_name), solve,
                     _zeros(chain.nv), unused=int(tau is None), kshape=kshape, out=out)


def hamiltonian(chain, q, p, *, out=None, aba: bool | None = None) -> np.ndarray:
    """``H = 1/2 p^T M^-1 p + E_p`` (eq. 42), ``(...)``; raises :class:`~phasescrew.SingularMassMatrixError`.

    ``aba``: how ``v = M^-1 p`` is solved, as :func:`forward_dynamics` (the same for :func:`dH_dp`,
    :func:`dH_dq` and :func:`momentum_rate`)."""
    if chain.has_mimic:
        _check_regular(chain)
        v = _coupled_velocity(chain, q, p)
        return _finish(chain, 0.5 * np.sum(np.asarray(p, dtype=float) * v, axis=-1) + potential_energy(chain, q), out)
    return _hamilton(chain, q, p, None, "HAMILTONIAN", (), (1,), out, aba)


def dH_dp(chain, q, p, *, out=None, aba: bool | None = None) -> np.ndarray:
    """``dH/dp = v = M(q)^-1 p`` (eqs. 43, 46), ``(..., nv)``."""
    if chain.has_mimic:
        _check_regular(chain)
        return _finish(chain, _coupled_velocity(chain, q, p), out)
    return _hamilton(chain, q, p, None, "DH_DP", (chain.nv,), None, out, aba)


def _coupled_dH_dq(chain, q, p):
    """``S^T (g_u - C_u^T v_u)`` at ``v_u = S M^-1 p``: eq. 47 on the uncoupled twin."""
    _check_regular(chain)
    c = coupling_of(chain)
    v_u = c.v(_coupled_velocity(chain, q, p))
    u = c.uncoupled
    d = _evaluate(u, "hamiltonian_kernel", (c.q(q), v_u), (u.nv,), _k().DH_DQ, _k().SOLVE_NONE, _zeros(u.nv),
                  unused=1)
    return c.force(d)


def dH_dq(chain, q, p, *, out=None, aba: bool | None = None) -> np.ndarray:
    """``dH/dq = g - C^T v`` at fixed p, ``v = M^-1 p`` (eq. 47), ``(..., nv)`` (see :mod:`phasescrew.engine.numpy.hamiltonian`)."""
    if chain.has_mimic:
        return _finish(chain, _coupled_dH_dq(chain, q, p), out)
    return _hamilton(chain, q, p, None, "DH_DQ", (chain.nv,), None, out, aba)


def momentum_rate(chain, q, p, tau, *, out=None, aba: bool | None = None) -> np.ndarray:
    """``dp/dt = tau - dH/dq`` (eq. 48), ``(..., nv)``."""
    if chain.has_mimic:
        return _finish(chain, np.asarray(tau, dtype=float) - _coupled_dH_dq(chain, q, p), out)
    return _hamilton(chain, q, p, tau, "MOMENTUM_RATE", (chain.nv,), None, out, aba)


def forward_dynamics(chain, q, v, tau, *, out=None, aba: bool | None = None) -> np.ndarray:
    """``a = M^-1 (tau - C v - g)`` (eq. 41 solved for the acceleration), ``(..., nv)``.

    ``aba=None`` (the default) chooses by the tree (:func:`._table.prefers_aba`): on a deep tree the
    articulated-body algorithm (:func:`._passes.aba_pass`), else the RNEA bias (eq. 41 at ``a = 0``), M and
    the LTDL solve; ``True`` / ``False`` force one (the self-test, the tests and the benchmarks run both).
    Coupled mimic chains use the coupled M and bias and numpy's solve whatever ``aba`` says.
    """
    _check_regular(chain)
    if chain.has_mimic:
        M = mass_matrix(chain, q)
        rhs = np.asarray(tau, dtype=float) - bias_force(chain, q, v)
        return _finish(chain, solve_states(M, rhs), out)
    use_aba = table_of(chain).aba if aba is None else bool(aba)
    return _evaluate(chain, "forward_dynamics_kernel", (q, v, tau), (chain.nv,), use_aba, out=out)


# --------------------------------------------------------------------------- kinematics at the world origin

def current_screws(chain, q, *, out=None) -> np.ndarray:
    """``s_c(q)`` at the world origin (eq. 26), ``(..., n_columns, 6)``, ``(w; v)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, current_screws(c.uncoupled, c.q(q)), out)
    n = chain.nv
    return _evaluate(chain, "screws_kernel", (q,), (n, 6), _k().SCREWS, unused=1, kshape=(6 * n,), out=out)


def space_jacobian(chain, q, *, out=None) -> np.ndarray:
    """Space Jacobian ``(..., 6, nv)``: columns the world-origin screws of the motion directions (eq. 27)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, c.force(space_jacobian(c.uncoupled, c.q(q)), axis=-1), out)
    n = chain.nv
    return _evaluate(chain, "screws_kernel", (q,), (6, n), _k().JACOBIAN, unused=1, kshape=(6 * n,), out=out)


def link_twists(chain, q, v, *, out=None) -> np.ndarray:
    """``V_j = sum_{c ancestor of j} s_c v_c`` at the world origin (eq. 27), ``(..., n_joints, 6)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, link_twists(c.uncoupled, c.q(q), c.v(v)), out)
    n = chain.n_joints
    return _evaluate(chain, "screws_kernel", (q, v), (n, 6), _k().TWISTS, kshape=(6 * n,), out=out)


def gravity_coscrews(chain, q, *, out=None) -> np.ndarray:
    """``G_j = (c_j x m_j g; m_j g)``, the gravity wrench on body j at the world origin, ``(..., n_joints, 6)``."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return _finish(chain, gravity_coscrews(c.uncoupled, c.q(q)), out)
    n = chain.n_joints
    return _evaluate(chain, "screws_kernel", (q,), (n, 6), _k().GRAVITY, unused=1, kshape=(6 * n,), out=out)


# --------------------------------------------------------------------------- loading

def self_test_of(kernel: str):
    """The self-test of ``kernel``'s family (:func:`self_test`, :func:`.derivative_api.self_test` or
    :func:`.frame_api.self_test`): what :func:`._runtime.kernel` runs at its first use."""
    if kernel in _catalog.DERIVATIVE_KERNELS:
        from . import derivative_api
        return derivative_api.self_test
    if kernel in _catalog.FRAME_KERNELS:
        from . import frame_api
        return frame_api.self_test
    return self_test


def load_kernels(names, jobs: int | None = None) -> list[str]:
    """Load (or compile) and self-test the kernels ``names`` in this process; returns those that were compiled.

    The kernels the disk cache lacks are compiled first, in up to ``jobs`` worker processes (default: the
    free cores, :func:`._compile.default_jobs`; :func:`._compile.compile_kernels`) with one line on stderr
    saying so; one kernel, or one job, compiles here. A worker that fails leaves its kernels to be compiled
    here.
    """
    names = [k for k in dict.fromkeys(names) if not _runtime.loaded(k)]
    todo = _announce.missing(names)
    jobs = _compile.default_jobs() if jobs is None else int(jobs)
    if len(todo) > 1 and jobs > 1:
        try:
            _compile.compile_kernels(todo, jobs)
        except PhasescrewError:                   # the line said it; this process compiles what is left
            pass
    left = _announce.missing(todo)
    with _announce.Compiling(left) as shown, _announce.quiet():
        for k in names:
            _runtime.kernel(k, self_test_of(k))
            if k in left:
                shown.done(k)
    return todo


def warm_up(jobs: int | None = None) -> float:
    """Load (or compile) and self-test every kernel, the derivative kernels included; returns the seconds it took.

    The kernels the cache lacks compile in up to ``jobs`` worker processes (:func:`load_kernels`). Each
    kernel family runs once on the self-test chain of :mod:`._selftest` (no robot registry). A process that
    only computes values never needs the derivative kernels (they load at the first derivative call); this
    loads them too, so that processes started after it (``--jobs`` workers, the test suite's subprocesses, a
    container built with ``phasescrew warm-up``) find every kernel in the cache."""
    t0 = time.perf_counter()
    load_kernels(_catalog.ALL_KERNELS, jobs)
    return time.perf_counter() - t0


# --------------------------------------------------------------------------- derivatives (registered from derivative_api)

from .derivative_api import (forward_dynamics_derivatives, gravity_torque_derivative,  # noqa: E402
                             inverse_dynamics_derivatives, mass_matrix_derivative, momentum_rate_derivatives,
                             phase_flow_jacobian)

__all__ += ["inverse_dynamics_derivatives", "gravity_torque_derivative", "forward_dynamics_derivatives",
            "momentum_rate_derivatives", "phase_flow_jacobian", "mass_matrix_derivative"]

from .frame_api import (center_of_mass, centroidal_derivatives, centroidal_momentum,  # noqa: E402
                        centroidal_momentum_matrix, centroidal_momentum_rate, com_jacobian, frame_acceleration,
                        frame_jacobian, frame_jacobian_dot_v, frame_poses, frame_velocity)

__all__ += ["frame_poses", "frame_velocity", "frame_jacobian", "frame_jacobian_dot_v", "frame_acceleration",
            "center_of_mass", "com_jacobian", "centroidal_momentum_matrix", "centroidal_momentum",
            "centroidal_momentum_rate", "centroidal_derivatives"]
