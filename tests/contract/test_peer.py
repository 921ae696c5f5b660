"""The peer adapters' contract (:mod:`phasescrew.contract.peer`): one version function, one per-state decorator.

Oracles: a function of one state, decorated, equals the loop over the states written by hand, bit for bit;
the decorator checks the input sizes against the chain (``q`` has ``nq``, the others ``nv``); a missing module
is an ImportError naming the PyPI package, found without importing it when asked.
"""

from __future__ import annotations

import importlib.metadata
import types

import numpy as np
import pytest

from phasescrew import engine
from phasescrew.contract import peer_version, per_state
from phasescrew.reference.metrics import draw_states


@per_state
def inverse_dynamics(state, q, v, a):
    """``(B, dof)``: the engine, one state at a time."""
    assert q.shape == (state.chain.nq,)
    assert v.shape == a.shape == (state.chain.nv,)
    return engine.inverse_dynamics(state.chain, q, v, a)


@per_state
def mass_matrix(state, q):
    return engine.mass_matrix(state.chain, q).reshape(-1)           # any shape that reshapes to (nv, nv)


def test_the_decorated_function_is_the_loop_over_the_states(paper_2dof):
    state = types.SimpleNamespace(chain=paper_2dof)
    st = draw_states(paper_2dof, 5, 1)
    out = inverse_dynamics(state, st["q"], st["v"], st["a"])
    loop = np.stack([engine.inverse_dynamics(paper_2dof, st["q"][b], st["v"][b], st["a"][b]) for b in range(5)])
    np.testing.assert_array_equal(out, loop)
    assert out.dtype == np.float64
    assert mass_matrix(state, st["q"]).shape == (5, 2, 2)
    assert inverse_dynamics(state, st["q"][0], st["v"][0], st["a"][0]).shape == (1, 2)     # one state
    assert inverse_dynamics.one is inverse_dynamics.__wrapped__
    assert inverse_dynamics.__doc__.startswith("``(B, dof)``")


def test_the_decorator_checks_each_input_against_the_chain(paper_2dof):
    state = types.SimpleNamespace(chain=paper_2dof)
    q = np.zeros((3, 2))
    with pytest.raises(ValueError, match=r"v must have shape \(B, 2\), got \(3, 5\)"):
        inverse_dynamics(state, q, np.zeros((3, 5)), q)


def test_a_missing_module_names_the_package_to_install(monkeypatch):
    with pytest.raises(ImportError, match="no_such_engine_xyz is not importable.*install the PyPI package 'xyz-engine'"):
        peer_version("xyz-engine", "no_such_engine_xyz")
    with pytest.raises(ImportError, match="not importable; install the PyPI package 'xyz-engine' \\(see here\\)"):
        peer_version("xyz-engine", "no_such_engine_xyz", find_only=True, hint=" (see here)")
    with pytest.raises(ImportError, match="the PyPI package 'no-such-dist-xyz' is not installed"):
        peer_version("no-such-dist-xyz", ("numpy", "numpy"))
    assert peer_version("numpy", "numpy") == importlib.metadata.version("numpy")
