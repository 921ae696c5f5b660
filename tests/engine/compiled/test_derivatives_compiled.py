"""The compiled derivative kernels against the numpy engine's derivatives, and bitwise at any thread count.

The numpy engine (:mod:`phasescrew.engine.numpy.derivatives`) builds the full 6x6 ``D_j`` and takes its own
products; the kernels use the structured ``D_j`` and the LTDL solves: two codes of one recursion. Robots: a
101-dof tree (tiago_dual), a seeded free-base random tree with planar and floating joints inside, coupled
mimic joints (panda; its phase-space derivatives are the numpy engine's on both backends).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine as E
from phasescrew.engine.compiled import _runtime
from phasescrew.model.random_urdf import NumpyDraw, random_urdf
from phasescrew.reference.metrics import draw_states

B = 13
FUNCTIONS = {"inverse_dynamics_derivatives": ("q", "v", "a"), "forward_dynamics_derivatives": ("q", "v", "tau"),
             "gravity_torque_derivative": ("q",), "momentum_rate_derivatives": ("q", "p", "tau"),
             "phase_flow_jacobian": ("q", "p", "tau"), "mass_matrix_derivative": ("q",)}
SOLVES = ("forward_dynamics_derivatives", "momentum_rate_derivatives", "phase_flow_jacobian")


@pytest.fixture(scope="module")
def robots():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        tiago = ps.load_robot("tiago_dual")
        panda = ps.load_robot("panda", mimic=True)
    text = random_urdf(NumpyDraw(np.random.default_rng(0)), 9, serial=False, massive_root=True,
                       joint_types=("revolute", "prismatic", "continuous", "planar", "floating"))
    tree = ps.load_urdf(text, floating_base=True)
    assert {"planar", "floating"} <= set(tree.joint_types[1:])
    assert panda.has_mimic
    out = []
    for chain in (tiago, tree, panda):
        s = draw_states(chain, B, seed=3)
        s["p"] = E.momentum(chain, s["q"], s["v"], backend="numpy")
        out.append((chain, s))
    return out


def _tuple(x):
    return x if isinstance(x, tuple) else (x,)


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_compiled_derivatives_equal_the_numpy_engine(robots, name):
    """Within 1e-12 of the largest entry (the solves: times cond(M))."""
    f = getattr(E, name)
    for chain, s in robots:
        args = [s[a] for a in FUNCTIONS[name]]
        ours = _tuple(f(chain, *args, backend="compiled"))
        ref = _tuple(f(chain, *args, backend="numpy"))
        cond = float(np.linalg.cond(E.mass_matrix(chain, s["q"])).max()) if name in SOLVES else 1.0
        for x, r in zip(ours, ref, strict=True):
            assert x.shape == r.shape
            err = np.abs(x - r).max() / np.abs(r).max()
            assert err <= 1e-12 * max(1.0, cond / 1e3), f"{chain.name}: {name} {err:.1e}"


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_compiled_derivatives_bitwise_identical_for_any_thread_count_and_split(robots, name, monkeypatch):
    monkeypatch.setattr(_runtime, "MIN_JOINT_STATES_PER_THREAD", 1)
    previous = _runtime.num_threads()
    f = getattr(E, name)
    try:
        for chain, s in robots:
            args = [s[a] for a in FUNCTIONS[name]]
            _runtime.set_num_threads(1)
            one = _tuple(f(chain, *args, backend="compiled"))
            for threads, chunks in ((2, 4), (3, 1)):
                _runtime.set_num_threads(threads)
                monkeypatch.setattr(_runtime, "CHUNKS_PER_THREAD", chunks)
                for x, r in zip(_tuple(f(chain, *args, backend="compiled")), one):
                    assert x.tobytes() == r.tobytes(), f"{chain.name}: {name} depends on the threads"
            single = _tuple(f(chain, *(a[5] for a in args), backend="compiled"))
            for x, r in zip(single, one):
                assert x.tobytes() == r[5].tobytes(), f"{chain.name}: {name} of one state differs from its row"
    finally:
        _runtime.set_num_threads(previous)


def test_compiled_out_tuple_is_written_in_place_and_checked(robots):
    chain, s = robots[1]
    n = chain.nv
    outs = (np.empty((B, n, n)), np.empty((B, n, n)), np.empty((B, n, n)))
    got = E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"], out=outs, backend="compiled")
    assert all(g is o for g, o in zip(got, outs))
    ref = E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"], backend="compiled")
    for g, r in zip(got, ref):
        assert g.tobytes() == r.tobytes()
    with pytest.raises(ps.PhasescrewError, match="tuple of 3"):
        E.forward_dynamics_derivatives(chain, s["q"], s["v"], s["tau"], out=outs[:2], backend="compiled")
    with pytest.raises(ps.PhasescrewError, match="overlap"):
        E.inverse_dynamics_derivatives(chain, s["q"], s["v"], s["a"], out=(outs[0], outs[0]), backend="compiled")
