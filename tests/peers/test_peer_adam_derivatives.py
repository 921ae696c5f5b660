"""adam's derivatives (its CasADi backend, ``casadi.jacobian``) are the derivatives of adam's own values.

No phasescrew harness and no Pinocchio: central differences of the adapter's own ``inverse_dynamics``,
``forward_dynamics``, ``gravity_torque`` and ``mass_matrix`` (adam's numpy backend) are the oracle; on a free base
along phasescrew's ``integrate`` (the tangent coordinates of CONTRACTS.md). The agreement
with Pinocchio is the conformance matrix's (``phasescrew conformance ur5 xarm7 --peers adam``).
"""

from __future__ import annotations

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.reference import draw_states

pytest.importorskip("adam.numpy")
pytest.importorskip("liecasadi")

from phasescrew.peers import adam

H = 1e-6


@pytest.fixture(scope="module")
def ur5():
    chain = ps.load_robot("ur5")
    return chain, adam.prepare(chain)


@pytest.fixture(scope="module")
def states(ur5):
    rng = np.random.default_rng(21)
    n = ur5[0].dof
    return {k: rng.uniform(-1.0, 1.0, (1, n)) for k in ("q", "v", "a", "tau")}


def _central(fn, x):
    cols = []
    for c in range(x.shape[-1]):
        e = np.zeros_like(x)
        e[:, c] = H
        cols.append((fn(x + e) - fn(x - e)) / (2 * H))
    return np.stack(cols, axis=-1)


def _close(a, b, rtol=1e-6):
    return np.max(np.abs(a - b)) <= rtol * max(1.0, float(np.max(np.abs(b))))


def test_adam_declares_autodiff():
    assert adam.derivative_method == "autodiff"


def test_dtau_is_the_derivative_of_adams_inverse_dynamics(ur5, states):
    chain, st = ur5
    q, v, a = states["q"], states["v"], states["a"]
    assert _close(adam.dtau_dq(st, q, v, a), _central(lambda x: adam.inverse_dynamics(st, x, v, a), q))
    assert _close(adam.dtau_dv(st, q, v, a), _central(lambda x: adam.inverse_dynamics(st, q, x, a), v))


def test_dFD_and_M_inv_are_the_derivatives_of_adams_forward_dynamics(ur5, states):
    chain, st = ur5
    q, v, tau = states["q"], states["v"], states["tau"]
    assert _close(adam.dFD_dq(st, q, v, tau), _central(lambda x: adam.forward_dynamics(st, x, v, tau), q))
    assert _close(adam.dFD_dv(st, q, v, tau), _central(lambda x: adam.forward_dynamics(st, q, x, tau), v))
    Minv = adam.M_inv(st, q)
    assert _close(Minv @ adam.mass_matrix(st, q), np.broadcast_to(np.eye(chain.dof), Minv.shape), 1e-12)


def test_dg_and_dM_are_the_derivatives_of_adams_g_and_M(ur5, states):
    chain, st = ur5
    q = states["q"]
    assert _close(adam.dg_dq(st, q), _central(lambda x: adam.gravity_torque(st, x), q))
    # dM_dq[b, i, j, k] = dM_ij / dq_k: the last axis is the coordinate
    assert _close(adam.dM_dq(st, q), _central(lambda x: adam.mass_matrix(st, x), q))


@pytest.mark.slow
def test_on_a_free_base_dtau_dq_is_taken_along_phasescrews_tangent_coordinates():
    """Columns of the base: d/d eps of adam's tau at integrate(q, eps e_c) (the body twist, angular first)."""
    chain = ps.load_robot("solo12", floating_base=True)
    st = adam.prepare(chain)
    x = draw_states(chain, 1, 3)
    q, v, a = x["q"], x["v"], x["a"]
    cols = []
    for c in range(chain.nv):
        e = np.zeros((1, chain.nv))
        e[0, c] = H
        plus, minus = (adam.inverse_dynamics(st, engine.integrate(chain, q, s * e), v, a) for s in (1, -1))
        cols.append((plus - minus) / (2 * H))
    assert _close(adam.dtau_dq(st, q, v, a), np.stack(cols, axis=-1))
    assert _close(adam.dtau_dv(st, q, v, a), _central(lambda y: adam.inverse_dynamics(st, q, y, a), v))
