"""pytest-benchmark timings of the engine's hot functions (not run by default; see conftest.py)."""
from __future__ import annotations

import warnings

import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.reference.metrics import draw_states

pytestmark = pytest.mark.benchmark

ROBOTS = ["ur5", "xarm7", "solo12", "talos_reduced", "tiago_dual"]
BATCH = {"ur5": 10_000, "xarm7": 10_000, "solo12": 4000, "talos_reduced": 2000, "tiago_dual": 500}


@pytest.fixture(scope="module", params=ROBOTS)
def setup(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ps.load_robot(request.param)
    s = draw_states(chain.dof, BATCH[request.param], seed=0)
    s["p"] = ps.momentum(chain, s["q"], s["v"])
    return chain, s


@pytest.mark.parametrize(("fn", "keys"), [
    ("mass_matrix", "q"), ("gravity_torque", "q"), ("coriolis_matrix", "qv"),
    ("inverse_dynamics", "qva"), ("momentum_rate", "qpt"),
])
def test_engine(benchmark, setup, fn, keys):
    chain, s = setup
    names = {"q": "q", "v": "v", "a": "a", "p": "p", "t": "tau"}
    args = [s[names[k]] for k in keys]
    benchmark.extra_info.update(robot=chain.name, dof=chain.dof, batch=args[0].shape[0])
    benchmark(getattr(ps, fn), chain, *args)


@pytest.mark.parametrize(("fn", "keys"), [
    ("inverse_dynamics_derivatives", "qva"), ("forward_dynamics_derivatives", "qvt"), ("gravity_torque_derivative", "q"),
])
def test_engine_derivatives(benchmark, setup, fn, keys):
    """The analytical derivatives (``phasescrew.engine``), on at most 2000 states (their outputs are nv x nv)."""
    chain, s = setup
    names = {"q": "q", "v": "v", "a": "a", "t": "tau"}
    args = [s[names[k]][:2000] for k in keys]
    benchmark.extra_info.update(robot=chain.name, dof=chain.dof, batch=args[0].shape[0])
    benchmark(getattr(engine, fn), chain, *args)
