"""Where a comparison run's chunks begin (:func:`phasescrew.compare.states.balanced_starts`) and the states drawn
on those chunks (:func:`phasescrew.compare.states.state_chunks` with ``starts``).

Oracles: the rule's own statement (its sizes, counted), a simulation of two workers that each take the next chunk
when free (the order :func:`phasescrew.compare.chunks.outcomes` hands chunks out in), and ``draw_states``'s
arrays, which the chunks concatenate to bit for bit.
"""

from __future__ import annotations

import heapq

import numpy as np
import pytest
from hypothesis import given, strategies as st

import phasescrew as ps
from phasescrew.compare.states import TAIL_PIECES, balanced_starts, state_chunks
from phasescrew.reference.metrics import draw_states


def _sizes(starts: list[int], samples: int) -> list[int]:
    return [b - a for a, b in zip(starts, starts[1:] + [samples])]


def _two_workers_finish(sizes: list[int]) -> tuple[int, int]:
    """The states each of two workers evaluates when each takes the next chunk as soon as it is free (a chunk
    costs its number of states; ties go to the first worker)."""
    free = [(0, 0), (0, 1)]
    done = [0, 0]
    for n in sizes:
        t, w = heapq.heappop(free)
        done[w] += n
        heapq.heappush(free, (t + n, w))
    return done[0], done[1]


@given(st.integers(1, 5000), st.integers(1, 400))
def test_balanced_starts_keep_the_chunk_size_and_leave_two_workers_within_two_states(samples, chunk):
    starts = balanced_starts(samples, chunk)
    sizes = _sizes(starts, samples)
    assert starts[0] == 0
    assert all(n >= 1 for n in sizes)
    assert sum(sizes) == samples
    assert max(sizes) <= chunk
    if samples <= 2 * chunk:
        assert starts == list(range(0, samples, chunk))       # one or two chunks: as range, nothing to balance
        return
    assert sizes[0] == chunk                                  # the first chunk (the diagnosis', the derivatives')
    m = max(x for x in range(0, samples // chunk + 1, 2) if x * chunk < samples)   # by search
    assert m >= 2
    assert sizes[:m] == [chunk] * m
    tail = sizes[m:]
    assert len(tail) == min(TAIL_PIECES, samples - m * chunk)
    assert max(tail) - min(tail) <= 1
    a, b = _two_workers_finish(sizes)
    assert abs(a - b) <= 2, (sizes, a, b)


def test_balanced_starts_split_an_odd_last_chunk_that_range_leaves_to_one_worker():
    # 31 chunks of 3226 states (the last 3220): one worker would evaluate 16 of them, the other 15
    plain = list(range(0, 100000, 3226))
    assert len(plain) == 31
    a, b = _two_workers_finish(_sizes(plain, 100000))
    assert abs(a - b) > 3000
    starts = balanced_starts(100000, 3226)
    assert starts[:30] == plain[:30]
    assert starts[30:] == [96780, 97585, 98390, 99195]
    assert _two_workers_finish(_sizes(starts, 100000)) == (50000, 50000)


@pytest.mark.parametrize("which", ["ur5", "solo12:floating"])
@pytest.mark.parametrize(("samples", "chunk"), [(37, 5), (37, 12), (40, 7), (25, 12)])
def test_state_chunks_on_balanced_starts_concatenate_to_draw_states_bit_for_bit(which, samples, chunk):
    name, _, base = which.partition(":")
    chain = ps.load_robot(name, floating_base=base == "floating")
    want = draw_states(chain, samples, 5)
    starts = balanced_starts(samples, chunk)
    parts = list(state_chunks(chain, samples, 5, chunk, starts))
    assert [s for s, _ in parts] == starts
    assert [p["q"].shape[0] for _, p in parts] == _sizes(starts, samples)
    for k in want:
        np.testing.assert_array_equal(np.concatenate([p[k] for _, p in parts]), want[k], err_msg=k)


@pytest.mark.parametrize("starts", [[1, 5], [0, 5, 5], [0, 9, 3], [0, 40]])
def test_state_chunks_refuse_starts_that_do_not_increase_from_zero_below_samples(starts):
    with pytest.raises(ValueError, match="chunk starts must increase from 0"):
        list(state_chunks(ps.load_robot("ur5"), 40, 0, 7, starts))
