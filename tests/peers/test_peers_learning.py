"""The adapters of the robot-learning engines (phasescrew.peers.mjx, mjx64, newton, genesis, jaxsim, dart).

Each skips when its peer is not installed (the extra ``peers-learning``; Genesis and jaxsim by hand, see
docs/peers-learning.md). Reference values: Pinocchio on seeded states (peer_cases). The float32 peers are
judged by the band of phasescrew.reference.precision: over the 1e-9 tolerance, within 10 dof eps(float32).
"""

from __future__ import annotations

import importlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import phasescrew as ps
from peer_cases import load, reference_of, relative_error, states
from phasescrew.peers import LEARNING_PEERS, PeerUnsupported
from phasescrew.reference.precision import precision_band

ENGINES = ("jax", "jaxlib", "mujoco.mjx", "warp", "newton", "genesis", "torch", "dartpy", "jaxsim")


def test_learning_adapters_are_modules_named_like_their_peer():
    for name in LEARNING_PEERS:
        module = importlib.import_module(f"phasescrew.peers.{name}")
        assert module.PEER == name
        assert callable(module.peer_version)
        assert callable(module.prepare)


def test_importing_the_adapters_and_reading_versions_imports_no_engine():
    code = ("import sys, phasescrew.peers as p, importlib\n"
            "for n in ('mjx', 'mjx64', 'newton', 'genesis', 'jaxsim'):\n"
            "    m = importlib.import_module('phasescrew.peers.' + n)\n"
            "    try: m.peer_version()\n"
            "    except ImportError: pass\n"
            f"print(sorted(k for k in {ENGINES!r} if k in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def _values(module, robot, quantities, n=4):
    chain = load(robot)
    st = states(chain.dof, n=n)
    ref = reference_of(chain, st)
    state = module.prepare(chain)
    args = {"mass_matrix": ("q",), "gravity_torque": ("q",), "bias_force": ("q", "v"),
            "inverse_dynamics": ("q", "v", "a"), "forward_dynamics": ("q", "v", "t"), "kinetic_energy": ("q", "v"),
            "potential_energy": ("q",), "space_jacobian": ("q",)}
    return chain, state, {k: relative_error(getattr(module, k)(state, *(st[a] for a in args[k])), ref[k])
                          for k in quantities}


DART = ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics", "forward_dynamics", "kinetic_energy",
        "potential_energy", "space_jacobian")


@pytest.mark.parametrize("robot", ["ur5", "solo12"])
def test_dart_agrees_with_pinocchio_in_float64(robot):
    pytest.importorskip("dartpy")
    dart = importlib.import_module("phasescrew.peers.dart")
    _, _, errors = _values(dart, robot, DART)
    assert max(errors.values()) <= 1e-12, errors


def test_dart_refuses_a_free_base_with_the_reason():
    pytest.importorskip("dartpy")
    dart = importlib.import_module("phasescrew.peers.dart")
    with pytest.raises(PeerUnsupported, match="fixed-base"):
        dart.prepare(ps.load_robot("ur5", floating_base=True))


@pytest.mark.slow
def test_newton_agrees_within_the_float32_band_not_the_tolerance():
    pytest.importorskip("newton")
    newton = importlib.import_module("phasescrew.peers.newton")
    chain, _, errors = _values(newton, "ur5", ("mass_matrix", "gravity_torque", "bias_force", "inverse_dynamics"))
    for k, e in errors.items():
        assert 1e-9 < e <= precision_band("float32", k, chain.dof), (k, e)


@pytest.mark.slow
def test_mjx_float32_and_mjx64_float64_in_one_process_in_either_order():
    pytest.importorskip("mujoco.mjx")
    mjx, mjx64 = (importlib.import_module(f"phasescrew.peers.{n}") for n in ("mjx", "mjx64"))
    quantities = ("mass_matrix", "gravity_torque", "inverse_dynamics", "forward_dynamics")
    chain, single, first = _values(mjx, "double_pendulum", quantities)
    _, double, errors64 = _values(mjx64, "double_pendulum", quantities)
    _, _, again = _values(mjx, "double_pendulum", quantities)        # float32 again, after x64 was enabled
    assert str(single.dtype) == "float32"
    assert str(double.dtype) == "float64"
    assert max(errors64.values()) <= 1e-12, errors64
    for errors in (first, again):
        for k, e in errors.items():
            assert 1e-9 < e <= precision_band("float32", k, chain.dof, 1e3), (k, e)


@pytest.mark.slow
def test_genesis_energies_agree_at_float32_and_its_mass_matrix_is_the_same_at_every_state():
    pytest.importorskip("genesis")
    genesis = importlib.import_module("phasescrew.peers.genesis")
    chain, state, errors = _values(genesis, "ur5", ("kinetic_energy", "potential_energy"))
    for k, e in errors.items():
        assert e <= precision_band("float32", k, chain.dof), (k, e)
    M = genesis.mass_matrix(state, states(chain.dof, n=2)["q"])
    assert np.array_equal(M[0], M[1])                  # genesis-world 1.4.5: not updated by set_dofs_position


def test_jaxsim_is_unavailable_without_gazebo_and_says_why():
    pytest.importorskip("jaxsim")
    if shutil.which("gz") or shutil.which("ign"):
        pytest.skip("Gazebo is installed here")
    jaxsim = importlib.import_module("phasescrew.peers.jaxsim")
    with pytest.raises(ImportError, match="gz sdf"):
        jaxsim.peer_version()


def test_peers_all_stays_the_classical_set_and_learning_selects_the_new_engines():
    from phasescrew.conformance.matrix import selected_peers
    from phasescrew.peers import PEERS
    assert selected_peers("all") == list(PEERS)
    assert selected_peers("learning") == list(LEARNING_PEERS)
    assert selected_peers("mjx,dart,mjx") == ["mjx", "dart"]
