"""One run's chunks over worker processes (:mod:`phasescrew.compare.chunks`): the results of one process, bit
for bit, and the merge of chunk tallies equal to adding the chunks to one tally.

Oracles: the same run with ``jobs=1`` (every field of every result, the per-state errors, the first chunk's
arrays); for the tally, one tally fed chunk by chunk (the order of additions the run had before chunks could be
evaluated apart), on deviations drawn with many ties and a few NaN.
"""

from __future__ import annotations

import json
import threading
import time
import types

import numpy as np
import pytest
from hypothesis import given, strategies as st

import phasescrew as ps
from phasescrew import engine
from phasescrew._io import jsonable
from phasescrew.compare.chunks import Tally
from phasescrew.compare.comparison import run_comparison
from phasescrew.reference.metrics import draw_states

_Q = draw_states(6, 40, 3)["q"]


def _planted():
    """phasescrew's engine with planted faults spread over the chunks: a gravity sign error from state 20 on,
    NaN kinetic energy at states 9 and 33, and a potential energy that raises once it sees state 25."""
    def gravity_torque(chain, q):
        g = engine.gravity_torque(chain, q)
        late = np.isin(q[:, 0], _Q[20:, 0])[:, None]
        return np.where(late, -g, g)

    def kinetic_energy(chain, q, v):
        out = engine.kinetic_energy(chain, q, v)
        return np.where(np.isin(q[:, 0], _Q[[9, 33], 0]), np.nan, out)

    def potential_energy(chain, q):
        if np.isin(q[:, 0], _Q[25, 0]).any():
            raise RuntimeError("state 25")
        return engine.potential_energy(chain, q)
    return types.SimpleNamespace(mass_matrix=engine.mass_matrix, gravity_torque=gravity_torque,
                                 kinetic_energy=kinetic_energy, potential_energy=potential_energy,
                                 inverse_dynamics=engine.inverse_dynamics, dH_dp=engine.dH_dp,
                                 dtau_dq=engine.dtau_dq, dtau_dv=engine.dtau_dv)


def _same(one, other) -> None:
    as_json = lambda c: json.dumps(jsonable({k: r.to_dict() for k, r in c.results.items()}))  # noqa: E731
    assert as_json(one) == as_json(other)
    assert one.errors.keys() == other.errors.keys()
    for k in one.errors:
        np.testing.assert_array_equal(one.errors[k], other.errors[k], err_msg=k)
    for part in ("inputs", "reference"):
        a, b = getattr(one, part), getattr(other, part)
        assert a.keys() == b.keys()
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"{part}[{k}]")
    assert (one.max_condition_number, one.notes, one.chunks, one.backends) == \
        (other.max_condition_number, other.notes, other.chunks, other.backends)


@pytest.mark.parametrize("backend", engine.BACKENDS)
def test_jobs_give_the_results_of_one_process_bit_for_bit(backend):
    chain = ps.load_robot("ur5")
    with engine.use_backend(backend):
        runs = [run_comparison(chain, _planted(), samples=40, seed=3, chunk=7, jobs=j, derivative_samples=5)
                for j in (1, 2, 3)]
    r = runs[0].results
    assert runs[0].chunks == 8             # 4 chunks of 7 states, then the 12 left in 4 (states.balanced_starts)
    assert r["gravity_torque"].status == "failed"
    assert r["gravity_torque"].worst_state.index >= 20
    assert r["kinetic_energy"].reason == "non-finite in 2 of 40 states (states 9 and 33)"
    assert r["potential_energy"].status == "error"
    assert "state 25" in r["potential_energy"].reason
    assert r["mass_matrix"].status == "passed"
    assert r["dtau_dq"].status == "passed"
    for other in runs[1:]:
        _same(runs[0], other)


def test_the_engine_run_on_chunks_over_workers_says_which_engine_computed():
    chain = ps.load_robot("paper_2dof")
    with engine.use_backend("compiled"):
        one = run_comparison(chain, engine, samples=30, chunk=8, jobs=1)
        two = run_comparison(chain, engine, samples=30, chunk=8, jobs=2)
    _same(one, two)
    assert one.passed
    assert set(one.backends.values()) == {"compiled"}
    assert "mass_matrix" in one.backends


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_parents_work_meanwhile_runs_in_a_thread_while_workers_run_and_is_over_when_the_run_returns(jobs):
    chain = ps.load_robot("paper_2dof")
    seen: list[tuple[str, bool]] = []

    def meanwhile():
        time.sleep(0.2)          # longer than the workers' chunks: the run must still wait for it
        seen.append((threading.current_thread().name, True))

    def failing():
        raise RuntimeError("optional work")
    with engine.use_backend("numpy"):
        runs = [run_comparison(chain, engine, samples=30, chunk=8, jobs=jobs, meanwhile=work)
                for work in (meanwhile, failing)]
        plain = run_comparison(chain, engine, samples=30, chunk=8, jobs=1)
    assert seen == ([("phasescrew-meanwhile", True)] if jobs > 1 else [])
    for run in runs:
        _same(plain, run)


def _tally_by_additions(dev_rows, bounds):
    whole = Tally(len(dev_rows))
    parts = Tally(len(dev_rows))
    for lo, hi in zip(bounds[:-1], bounds[1:]):
        ours = dev_rows[lo:hi]
        ref = np.zeros_like(ours)
        inputs = {a: np.arange(lo, hi, dtype=float)[:, None] for a in ("q", "v", "a", "tau", "p")}
        whole.add(lo, ours, ref, inputs)
        part = Tally(hi - lo, offset=lo)
        part.add(lo, ours, ref, inputs)
        parts.merge(part)
    return whole, parts


@given(st.lists(st.sampled_from([0.0, 1.0, 2.0, 2.0 * (1 - 2e-16), 3.0, 3.0, np.nan]), min_size=1, max_size=40),
       st.lists(st.integers(1, 9), min_size=1, max_size=12))
def test_merging_chunk_tallies_equals_adding_the_chunks_to_one_tally(devs, sizes):
    rows = np.array(devs, dtype=float)[:, None] * np.array([[1.0, -0.5]])
    bounds = [0]
    for s in sizes:
        if bounds[-1] < len(rows):
            bounds.append(min(len(rows), bounds[-1] + s))
    if bounds[-1] < len(rows):
        bounds.append(len(rows))
    whole, parts = _tally_by_additions(rows, bounds)
    np.testing.assert_array_equal(whole.deviation, parts.deviation)
    assert (whole.ref_max, whole.ref_nan, whole.dev_max, whole.first_nonzero) == \
        (parts.ref_max, parts.ref_nan, parts.dev_max, parts.first_nonzero)
    assert [(c[0], c[1]) for c in whole.candidates] == [(c[0], c[1]) for c in parts.candidates]
    assert sorted(whole.extra) == sorted(parts.extra)
    assert [list(b) for b in whole.bad] == [list(b) for b in parts.bad]
    assert (whole.first_bad or (None,))[0] == (parts.first_bad or (None,))[0]
    a, _ = whole.finish("mass_matrix", 1.0, 1e-9, len(rows))
    b, _ = parts.finish("mass_matrix", 1.0, 1e-9, len(rows))
    assert json.dumps(jsonable(a.to_dict())) == json.dumps(jsonable(b.to_dict()))
