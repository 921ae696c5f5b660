"""The bench's timing loop (:func:`phasescrew.bench.pairs.interleaved`): which call follows which (no timings
checked)."""

from __future__ import annotations

from phasescrew.bench.pairs import interleaved


def _recording(n):
    calls: list = []
    return calls, [lambda i=i: calls.append(i) for i in range(n)]


def test_every_other_run_takes_each_pair_in_the_opposite_order():
    calls, fns = _recording(4)
    times = interleaved(fns, 3)
    assert calls == [0, 1, 2, 3] + [0, 1, 2, 3] + [1, 0, 3, 2] + [0, 1, 2, 3]     # warm-up, then three runs
    assert len(times) == 4
    assert all(t["best"] <= t["median"] for t in times)


def test_each_side_of_a_pair_follows_the_other_neighbours_equally_often_and_an_unpaired_last_stays_last():
    calls, fns = _recording(5)
    interleaved(fns, 4)
    runs = [calls[i:i + 5] for i in range(5, len(calls), 5)]
    assert runs == [[0, 1, 2, 3, 4], [1, 0, 3, 2, 4]] * 2
    before = {i: sorted(r[r.index(i) - 1] for r in runs) for i in (2, 3)}
    assert before[2] == [1, 1, 3, 3]          # ours: after the pair before it half the time, after its peer half
    assert before[3] == [0, 0, 2, 2]          # Pinocchio's: likewise
