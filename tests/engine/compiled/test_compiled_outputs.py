"""Fresh derivative outputs from the pool of recycled blocks (:mod:`phasescrew.engine.compiled._outputs`): a loop
of calls reuses the memory of the results it dropped, a result still in use is never written over, and nothing
of an earlier result shows in a later one (the zeros of unrelated columns included).

Oracles: the numpy engine's derivatives on the same states; the data pointers of the arrays; a copy of a
result taken before later calls.
"""

from __future__ import annotations

import warnings

import numpy as np

import phasescrew as ps
from phasescrew.engine.compiled import _outputs
from phasescrew.reference.metrics import draw_states


def _solo12():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ps.load_robot("solo12")          # a tree: four legs, unrelated columns are zeros


def test_a_loop_of_calls_reuses_the_dropped_results_and_never_the_ones_in_use():
    chain = _solo12()
    n = 1200                                     # 12 x 12 doubles per state: 1.4 MiB per matrix, pooled
    s1, s2 = draw_states(chain, n, 1), draw_states(chain, n, 2)
    f = ps.engine.inverse_dynamics_derivatives
    dq, dv = f(chain, s1["q"], s1["v"], s1["a"], backend="compiled")
    assert dq.nbytes >= _outputs.POOL_MIN_BYTES
    assert not dq.flags.owndata
    held = dq[7]                                 # a view keeps its block from the pool
    kept = held.copy()
    first = dv.__array_interface__["data"][0]
    del dq, dv
    dq2, dv2 = f(chain, s2["q"], s2["v"], s2["a"], backend="compiled")
    assert first in (dq2.__array_interface__["data"][0], dv2.__array_interface__["data"][0])   # dv's block again
    np.testing.assert_array_equal(held, kept)
    ref = ps.engine.inverse_dynamics_derivatives(chain, s2["q"], s2["v"], s2["a"], backend="numpy")
    for ours, theirs in zip((dq2, dv2), ref):
        assert np.max(np.abs(ours - theirs)) <= 1e-13 * np.max(np.abs(theirs))
    # bit for bit the kernel's values into fresh zeros (small batches: never pooled), zeros of unrelated columns
    # included: nothing of the first call's results shows
    small = [f(chain, s2["q"][i:i + 10], s2["v"][i:i + 10], s2["a"][i:i + 10], backend="compiled")
             for i in range(0, n, 10)]
    np.testing.assert_array_equal(dq2, np.concatenate([x[0] for x in small]))
    np.testing.assert_array_equal(dv2, np.concatenate([x[1] for x in small]))


def test_forward_dynamics_derivatives_from_recycled_blocks_match_the_numpy_engine():
    chain = _solo12()
    s = draw_states(chain, 1000, 5)
    f = ps.engine.forward_dynamics_derivatives
    for _ in range(3):
        out = f(chain, s["q"], s["v"], s["tau"], backend="compiled")
    ref = f(chain, s["q"], s["v"], s["tau"], backend="numpy")
    for ours, theirs in zip(out, ref):
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs))
    assert _outputs.pooled_bytes() <= _outputs.POOL_MAX_BYTES


def test_small_and_huge_outputs_are_ordinary_arrays():
    (small,), zeroed = _outputs.fresh((10, 6, 6))
    assert zeroed
    assert small.flags.owndata
    assert not small.any()
    (huge,), zeroed = _outputs.fresh((_outputs.POOL_BLOCK_MAX_BYTES // 8 + 1,))
    assert zeroed
    assert huge.flags.owndata
