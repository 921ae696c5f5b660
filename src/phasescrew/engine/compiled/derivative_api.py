"""The compiled backend's derivatives: :mod:`phasescrew.engine.numpy.derivatives`' signatures, run by numba kernels.

``inverse_dynamics_derivatives``, ``gravity_torque_derivative`` (the static terms alone) and
``forward_dynamics_derivatives``, ``momentum_rate_derivatives`` and ``phase_flow_jacobian`` run
:mod:`._deriv_core` over threads (:mod:`._runtime`, bitwise
identical results at any thread count); chains with coupled mimic joints map the uncoupled twin's RNEA
derivatives by ``S`` (``forward_dynamics_derivatives`` then composes them with the numpy engine's coupled
``M`` and ``FD``, numpy's solve, as the numpy engine does; the phase-space derivatives of such chains are the numpy engine's), and
``mass_matrix_derivative`` (``(..., nv, nv, nv)``) too.

Large fresh outputs are recycled blocks of a small pool (:mod:`._outputs`: a loop of calls does not pay the
page faults of fresh memory at every call). The kernels' cache is the compiled backend's (:mod:`._diskcache`: a folder per fingerprint of every source
of this package, checksums verified before numba loads a file); each derivative kernel is reached through
:func:`._runtime.kernel`, which self-tests it at its first use in a process (:func:`self_test`: against the
numpy engine's derivatives on the self-test chain).
"""

from __future__ import annotations

import numpy as np

from ...errors import InvalidInputError
from ..numpy._batch import flatten_states as _flatten
from .._coupling import coupling_of
from .._inputs import check_out, into_out, real_states
from ..numpy import derivatives as numpy_derivatives
from ..numpy.dynamics import mass_matrix
from ..numpy.hamiltonian import check_regular as _check_regular, forward_dynamics
from . import _outputs, _runtime, _selftest
from ._table import table_of

__all__ = ["inverse_dynamics_derivatives", "gravity_torque_derivative", "forward_dynamics_derivatives",
           "momentum_rate_derivatives", "phase_flow_jacobian", "mass_matrix_derivative"]

#: kernel -> the functions of this module that exercise it, with their arguments among ``q, v, a, p, tau`` of
#: the self-test's fixed state (:mod:`._selftest`); each is compared with the numpy engine's function.
SELF_TESTS = {
    "rnea_derivatives_kernel": (("inverse_dynamics_derivatives", "q v a"),),
    "aba_derivatives_kernel": (("forward_dynamics_derivatives", "q v tau"),),
    "gravity_derivative_kernel": (("gravity_torque_derivative", "q"),),
    "momentum_derivatives_kernel": (("momentum_rate_derivatives", "q p tau"),),
    "mass_derivative_kernel": (("mass_matrix_derivative", "q"),),
}


def self_test(kernel: str) -> list[str]:
    """``kernel``'s functions on the self-test chain against the numpy engine's, computed here (the
    derivatives have no stored values: the numpy engine's derivatives of that 9-coordinate chain take
    milliseconds); the names of those that differ by more than :data:`._selftest.RTOL` of their scale."""
    chain = _selftest.selftest_chain()
    state = _selftest.selftest_state(chain)
    bad = []
    for name, args in SELF_TESTS.get(kernel, ()):
        xs = [state[k] for k in args.split()]
        got, want = globals()[name](chain, *xs), getattr(numpy_derivatives, name)(chain, *xs)
        for i, (g, w) in enumerate(zip(got if isinstance(got, tuple) else (got,),
                                       want if isinstance(want, tuple) else (want,))):
            scale = max(1.0, float(np.max(np.abs(w))))
            err = float(np.max(np.abs(g - w), initial=0.0)) if np.all(np.isfinite(g)) else float("nan")
            if not err <= _selftest.RTOL * scale:
                bad.append(f"{name}[{i}] (off by {err:.3g})")
    return bad


def _frozen(a) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    v = a.view()
    v.flags.writeable = False
    return v


#: The kernels that write every entry of their outputs (no ``zero`` argument).
_WRITE_ALL = frozenset({"aba_derivatives_kernel"})


def _run(chain, kernel, arrays, count, out, *extra):
    """``count`` results ``lead + (nv, nv)`` per call: the first is the kernel's ``out``, the others ride with
    the states (split over the threads like them).

    Fresh results come from :func:`._outputs.fresh`: large ones are recycled blocks (no page faults), which
    the kernel zeroes where it needs zeros, as it does reused ``out=`` arrays (``zero``,
    :data:`.derivative_kernels.ZERO_SPARSE`); smaller ones are ``np.zeros``, of which the kernel writes only
    what is non-zero (``ZERO_NONE``). The kernels of :data:`_WRITE_ALL` write every entry and take no
    ``zero``."""
    table = table_of(chain)
    lead, flat = _flatten(chain, *arrays)
    flat = [_frozen(a) for a in flat]
    n = table.nv
    shape = lead + (n, n)
    if out is None:
        res, zeroed = _outputs.fresh(shape, count)
        zero = 0 if zeroed else 1 if table.related_all else 2
    else:
        if not isinstance(out, tuple) or len(out) != count:
            raise InvalidInputError(f"robot {chain.name!r}: out must be a tuple of {count} arrays, one per result")
        res = tuple(check_out(chain, o, shape, flat) for o in out)
        if any(np.may_share_memory(x, y) for i, x in enumerate(res) for y in res[i + 1:]):
            raise InvalidInputError(f"robot {chain.name!r}: the out arrays must not overlap each other")
        zero = 1 if table.related_all else 2
    B = flat[0].shape[0]
    views = [r.reshape((B, n, n)) for r in res]
    tail = () if kernel in _WRITE_ALL else (zero,)
    _runtime.run(_runtime.kernel(kernel, self_test), table, flat + views[1:], views[0], *extra, *tail)
    return res


def _finish(chain, results, out):
    if out is None:
        return results
    if not isinstance(out, tuple) or len(out) != len(results):
        raise InvalidInputError(f"robot {chain.name!r}: out must be a tuple of {len(results)} arrays, one per result")
    return tuple(into_out(chain, r, o) for r, o in zip(results, out))


def inverse_dynamics_derivatives(chain, q, v, a, *, out=None):
    """``(dtau/dq, dtau/dv)``, ``(..., nv, nv)`` each (:func:`phasescrew.engine.numpy.derivatives.inverse_dynamics_derivatives`)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        dq, dv = inverse_dynamics_derivatives(c.uncoupled, c.q(q), c.v(v), c.v(a))
        return _finish(chain, (c.matrix(dq), c.matrix(dv)), out)
    return _run(chain, "rnea_derivatives_kernel", (q, v, a), 2, out, True)


def gravity_torque_derivative(chain, q, *, out=None):
    """``dg/dq``, ``(..., nv, nv)``: the static terms of the RNEA derivatives (their value at ``v = a = 0``)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        return into_out(chain, c.matrix(gravity_torque_derivative(c.uncoupled, c.q(q))), out)
    return _run(chain, "gravity_derivative_kernel", (q,), 1, None if out is None else (out,))[0]


def forward_dynamics_derivatives(chain, q, v, tau, *, out=None):
    """``(dFD/dq, dFD/dv, M^-1)``, ``(..., nv, nv)`` each (:func:`phasescrew.engine.numpy.derivatives.forward_dynamics_derivatives`)."""
    _check_regular(chain)
    if chain.has_mimic:
        a = forward_dynamics(chain, q, v, tau)                      # the coupled M: numpy's solve, as in .api
        dq, dv = inverse_dynamics_derivatives(chain, q, v, a)
        Minv = np.linalg.inv(np.broadcast_to(mass_matrix(chain, q), dq.shape))
        return _finish(chain, (-(Minv @ dq), -(Minv @ dv), Minv), out)
    return _run(chain, "aba_derivatives_kernel", (q, v, tau), 3, out)


def _phase_space(chain, q, p, tau):
    """``(dpdot/dq, dpdot/dp, dv/dq, M^-1)`` of an uncoupled chain by the momentum kernel."""
    _check_regular(chain)
    q, p, tau = (np.asarray(real_states(x, name)) for x, name in ((q, "q"), (p, "p"), (tau, "tau")))
    if tau.ndim == 0 or tau.shape[-1] != chain.nv:
        raise InvalidInputError(f"robot {chain.name!r}: tau must have shape (..., {chain.nv}), got {tau.shape}")
    if q.ndim and p.ndim:
        lead = np.broadcast_shapes(q.shape[:-1], p.shape[:-1], tau.shape[:-1])
        q, p = np.broadcast_to(q, lead + q.shape[-1:]), np.broadcast_to(p, lead + p.shape[-1:])
    return _run(chain, "momentum_derivatives_kernel", (q, p), 4, None)


def momentum_rate_derivatives(chain, q, p, tau, *, out=None):
    """``(dpdot/dq at fixed p, dpdot/dp at fixed q)`` (:func:`phasescrew.engine.numpy.derivatives.momentum_rate_derivatives`)."""
    if chain.has_mimic:
        return _finish(chain, numpy_derivatives.momentum_rate_derivatives(chain, q, p, tau), out)
    dq, dp, _, _ = _phase_space(chain, q, p, tau)
    return _finish(chain, (dq, dp), out)


def phase_flow_jacobian(chain, q, p, tau, *, out=None):
    """``[[dv/dq, M^-1], [dpdot/dq, dpdot/dp]]`` (:func:`phasescrew.engine.numpy.derivatives.phase_flow_jacobian`)."""
    if chain.has_mimic:
        return into_out(chain, numpy_derivatives.phase_flow_jacobian(chain, q, p, tau), out)
    dq, dp, dvq, minv = _phase_space(chain, q, p, tau)
    A = np.concatenate([np.concatenate([dvq, minv], axis=-1), np.concatenate([dq, dp], axis=-1)], axis=-2)
    return into_out(chain, A, out)


def mass_matrix_derivative(chain, q, *, out=None):
    """``dM/dq``, ``dM_dq[..., i, j, k] = dM_ij/dq_k`` (:func:`phasescrew.engine.numpy.derivatives.mass_matrix_derivative`)."""
    if chain.has_mimic:
        c = coupling_of(chain)
        X = mass_matrix_derivative(c.uncoupled, c.q(q))
        for axis in (-1, -2, -3):
            X = c.force(X, axis=axis)
        return into_out(chain, X, out)
    table = table_of(chain)
    lead, flat = _flatten(chain, q)
    flat = [_frozen(a) for a in flat]
    n = table.nv
    shape = lead + (n, n, n)
    res = np.empty(shape) if out is None else check_out(chain, out, shape, flat)
    _runtime.run(_runtime.kernel("mass_derivative_kernel", self_test), table, flat, res.reshape((flat[0].shape[0], n, n, n)))
    return res
