"""The peers' derivatives (CONTRACTS.md names) against central differences of the same peer's own values.

No phasescrew harness: the peer's dtau_dq / dtau_dv must be the derivative of the peer's inverse_dynamics.
"""

from __future__ import annotations

import numpy as np
import pytest

from peer_cases import adapter, load, relative_error, states

H = 1e-6


def _central(fn, x, h=H):
    cols = []
    for c in range(x.shape[-1]):
        e = np.zeros_like(x)
        e[:, c] = h
        cols.append((fn(x + e) - fn(x - e)) / (2 * h))
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("robot", ["ur5", "xarm7"])
def test_mujoco_mjd_inverse_fd_is_the_derivative_of_its_inverse_dynamics(robot):
    mujoco = adapter("mujoco")
    chain = load(robot)
    state = mujoco.prepare(chain)
    st = states(chain.dof, n=2)
    q, v, a = st["q"], st["v"], st["a"]
    assert mujoco.derivative_method == "finite_difference"
    fd_q = _central(lambda x: mujoco.inverse_dynamics(state, x, v, a), q)
    fd_v = _central(lambda x: mujoco.inverse_dynamics(state, q, x, a), v)
    assert relative_error(mujoco.dtau_dq(state, q, v, a), fd_q) <= 1e-5     # its forward differences, step 1e-6
    assert relative_error(mujoco.dtau_dv(state, q, v, a), fd_v) <= 1e-5
    # not transposed: the transposes differ (the matrices are not symmetric)
    assert relative_error(np.swapaxes(mujoco.dtau_dq(state, q, v, a), 1, 2), fd_q) > 1e-2


@pytest.mark.slow
def test_mjx64_jacfwd_is_the_derivative_of_its_inverse_dynamics():
    pytest.importorskip("mujoco.mjx")
    import importlib
    mjx64 = importlib.import_module("phasescrew.peers.mjx64")
    chain = load("double_pendulum")
    state = mjx64.prepare(chain)
    st = states(chain.dof, n=2)
    q, v, a = st["q"], st["v"], st["a"]
    assert mjx64.derivative_method == "autodiff"
    fd_q = _central(lambda x: mjx64.inverse_dynamics(state, x, v, a), q)
    fd_v = _central(lambda x: mjx64.inverse_dynamics(state, q, x, a), v)
    # The central differences' rounding is eps |tau| / H absolute, whatever the size of the derivative (this
    # robot's dtau_dv is ~1e-4 of its torques): judge the difference on the torques' scale.
    scale = np.max(np.abs(mjx64.inverse_dynamics(state, q, v, a)))
    assert np.max(np.abs(mjx64.dtau_dq(state, q, v, a) - fd_q)) <= 1e-8 * scale
    assert np.max(np.abs(mjx64.dtau_dv(state, q, v, a) - fd_v)) <= 1e-8 * scale


@pytest.mark.parametrize("robot", ["ur5", "xarm7"])
def test_drake_autodiff_is_the_derivative_of_its_inverse_dynamics(robot):
    drake = adapter("drake")
    chain = load(robot)
    state = drake.prepare(chain)
    st = states(chain.dof, n=2)
    q, v, a = st["q"], st["v"], st["a"]
    assert drake.derivative_method == "autodiff"
    fd_q = _central(lambda x: drake.inverse_dynamics(state, x, v, a), q)
    fd_v = _central(lambda x: drake.inverse_dynamics(state, q, x, a), v)
    assert relative_error(drake.dtau_dq(state, q, v, a), fd_q) <= 1e-8
    assert relative_error(drake.dtau_dv(state, q, v, a), fd_v) <= 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["ur5"])      # xarm7's rows against Pinocchio are in the committed matrix; its
def test_urdf2casadi_casadi_jacobian_is_the_derivative_of_its_inverse_dynamics(robot):   # differences cost 15 s
    u2c = adapter("urdf2casadi")
    chain = load(robot)
    state = u2c.prepare(chain)
    st = states(chain.dof, n=2)
    q, v, a = st["q"], st["v"], st["a"]
    assert u2c.derivative_method == "autodiff"
    fd_q = _central(lambda x: u2c.inverse_dynamics(state, x, v, a), q)
    fd_v = _central(lambda x: u2c.inverse_dynamics(state, q, x, a), v)
    assert relative_error(u2c.dtau_dq(state, q, v, a), fd_q) <= 1e-8
    assert relative_error(u2c.dtau_dv(state, q, v, a), fd_v) <= 1e-8
