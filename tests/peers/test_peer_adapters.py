"""Each peer adapter loads three robots, returns the documented shapes and agrees with Pinocchio where the peer is right.

A test skips when its peer is not installed. The robots where a peer
disagrees, and why, are in ``test_peer_findings.py``.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

import phasescrew
from peer_cases import PEERS, TOLERANCE, adapter, call, case, expected_shape, relative_error, states

LOADS = [(peer, robot) for peer, spec in PEERS.items() for robot in spec["robots"]]
AGREES = [(peer, quantity) for peer, spec in PEERS.items() for quantity in spec["quantities"]]


@pytest.mark.parametrize(("peer", "robot"), LOADS)
def test_adapter_loads_robot_and_returns_batched_shapes(prepared, peer, robot):
    module, state = prepared(peer, robot)
    n = state.chain.dof
    assert state.chain.name == case(robot)[0].name
    st = states(n, n=2, seed=3)
    for quantity in ("mass_matrix", "gravity_torque", "bias_force"):
        out = call(module, state, quantity, st)
        assert out.shape == expected_shape(quantity, 2, n), quantity
        assert np.all(np.isfinite(out)), quantity


@pytest.mark.parametrize(("peer", "quantity"), AGREES)
def test_adapter_agrees_with_pinocchio_to_1e9(prepared, peer, quantity):
    robot = PEERS[peer]["agree"]
    module, state = prepared(peer, robot)
    chain, st, ref = case(robot)
    out = call(module, state, quantity, st)
    assert out.shape == ref[quantity].shape
    err = relative_error(out, ref[quantity])
    assert err <= TOLERANCE, f"{peer} {quantity} on {robot}: relative error {err:.3e}"


def test_pybullet_jacobian_agrees_to_single_precision_only(prepared):
    # getLinkState returns float32 poses, which enter the Jacobian's reference point (see the adapter).
    module, state = prepared("pybullet", "ur5")
    chain, st, ref = case("ur5")
    err = relative_error(call(module, state, "space_jacobian", st), ref["space_jacobian"])
    assert err <= 1e-6, err


@pytest.mark.parametrize("peer", list(PEERS))
def test_peer_version_names_the_installed_distribution(peer):
    module = adapter(peer)
    version = module.peer_version()
    assert isinstance(version, str)
    assert version[0].isdigit()
    assert module.PEER == peer
    assert module.batched is True


@pytest.mark.parametrize(("peer", "robot", "words"), [
    ("urdf2casadi", "panda", "not all on one path"),
    ("urdf2casadi", "kinova", "links with mass off that chain"),
    ("modern_robotics", "panda", "serial chains only"),
])
def test_what_a_serial_only_peer_cannot_represent_raises_peer_unsupported(peer, robot, words):
    from phasescrew.peers import PeerUnsupported
    module = adapter(peer)
    with pytest.raises(PeerUnsupported, match=words) as info:
        module.prepare(case(robot)[0])
    assert isinstance(info.value, phasescrew.PhasescrewError)
    assert words in info.value.reason


def test_importing_the_peers_package_imports_no_peer():
    code = ("import sys, phasescrew.peers as p; "
            "mods = ['pydrake', 'mujoco', 'pybullet', 'idyntree', 'adam', 'roboticstoolbox', 'urdf2casadi', "
            "'modern_robotics', 'casadi']; "
            "loaded = [m for m in mods if m in sys.modules]; assert not loaded, loaded; "
            "assert p.PEERS == ('drake', 'mujoco', 'pybullet', 'idyntree', 'adam', 'rtb', 'urdf2casadi', "
            "'modern_robotics')")
    subprocess.run([sys.executable, "-c", code], check=True)
