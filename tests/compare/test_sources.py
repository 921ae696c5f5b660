"""Where a comparison's values come from (:mod:`phasescrew.compare.sources`): one source per run, one retry.

Oracles: the in-process, isolated and given sources return the same arrays on the same states (bit for bit);
the reference's retry runs the evaluation once more without the quantities that solve with ``M``, skips them with
the reason and notes it; the corpus computes through the same source.
"""

from __future__ import annotations

import numpy as np
import pytest

from phasescrew import engine
from phasescrew.compare.sources import (SINGULAR_REFERENCE, GivenValues, InProcess, Isolated, reference_values,
                                        value_source)
from phasescrew.reference.metrics import draw_states

NAMES = ["mass_matrix", "inverse_dynamics"]


def _inputs(chain, n=4):
    st = draw_states(chain, n, 2)
    return {"q": st["q"], "v": st["v"], "a": st["a"], "tau": st["tau"], "p": st["v"], "frames": ()}


def test_in_process_isolated_and_given_sources_give_the_same_values(paper_2dof):
    inputs = _inputs(paper_2dof)
    here = value_source(engine, paper_2dof)
    there = value_source(engine, paper_2dof, isolate=True, timeout=120)
    assert isinstance(here, InProcess)
    assert isinstance(there, Isolated)
    a, b = here.values(NAMES, inputs), there.values(NAMES, inputs)
    given = value_source(None, paper_2dof, values={k: a[k] for k in NAMES})
    assert isinstance(given, GivenValues)
    c = given.values(NAMES, inputs)
    for k in NAMES:
        np.testing.assert_array_equal(a[k], b[k])
        np.testing.assert_array_equal(a[k], c[k])
    assert given.values(NAMES, {k: v[:2] for k, v in inputs.items() if k != "frames"})["mass_matrix"].shape[0] == 2


def test_an_isolated_source_keeps_the_runs_time_limit_across_its_calls(paper_2dof):
    source = Isolated(engine, paper_2dof, timeout=60.0)
    source.values(["mass_matrix"], _inputs(paper_2dof))
    assert source.started
    assert source.deadline is not None
    assert 0 < source.deadline - __import__("time").monotonic() <= 60.0


def test_the_reference_retry_skips_the_solving_quantities_and_evaluates_once_more():
    calls = []

    def evaluate(names):
        calls.append(list(names))
        if len(calls) == 1:
            raise np.linalg.LinAlgError("singular")
        return {k: k for k in names}
    skipped, notes = {}, []
    ref, left = reference_values(evaluate, ["mass_matrix", "dH_dp", "hamiltonian"], ["dH_dp", "hamiltonian"],
                                 skipped=skipped, notes=notes, said=["dH_dp", "dH_dq", "hamiltonian"])
    assert calls == [["mass_matrix", "dH_dp", "hamiltonian"], ["mass_matrix"]]
    assert left == ["mass_matrix"]
    assert ref == {"mass_matrix": "mass_matrix"}
    assert skipped == {"dH_dp": SINGULAR_REFERENCE, "hamiltonian": SINGULAR_REFERENCE}
    assert notes == [SINGULAR_REFERENCE + ": dH_dp, dH_dq, hamiltonian are skipped"]
    calls.clear()
    calls.append("already failed once")                 # the next call succeeds: no retry, nothing skipped
    assert reference_values(evaluate, ["mass_matrix"], [], skipped={}, notes=[])[1] == ["mass_matrix"]


def test_the_corpus_gets_its_values_from_the_same_source(monkeypatch):
    import phasescrew.corpus as corpus
    from phasescrew.compare import sources
    used = []
    real = sources.value_source

    def spy(*args, **kwargs):
        used.append(kwargs.get("isolate"))
        return real(*args, **kwargs)
    monkeypatch.setattr(sources, "value_source", spy)
    results = corpus.check(engine, entries=[corpus.ENTRIES[0].name], isolate=False)
    results += corpus.check(engine, entries=[corpus.ENTRIES[0].name])        # isolated by default, where it can fork
    assert used == [False, True]
    assert all(r.passed for r in results)


@pytest.mark.parametrize("isolate", [False, True])
def test_a_source_that_cannot_bind_is_the_implementations_named_error(paper_2dof, isolate):
    from phasescrew.errors import ImplementationError

    class Refuses:
        def __init__(self, chain):
            raise RuntimeError("no model")

        def mass_matrix(self, chain, q):
            return q
    with pytest.raises(ImplementationError, match="constructing it with the chain failed.*no model"):
        value_source(Refuses, paper_2dof, isolate=isolate).values(["mass_matrix"], _inputs(paper_2dof))
