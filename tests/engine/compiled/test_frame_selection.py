"""The frame kernels visit only the joints that move the frames asked for (:class:`FrameSelection`): the
selection is exactly the union of the frames' supports, and a call for some frames gives, bit for bit, the
rows of the call for every frame, whatever was called before it (the workspace's other joints are stale)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.engine.compiled.frame_api import frame_table_of
from phasescrew.reference.metrics import draw_states

CALLS = (("frame_poses", ("q",), {}), ("frame_jacobian", ("q",), {"reference": "LOCAL"}),
         ("frame_velocity", ("q", "v"), {"reference": "WORLD"}),
         ("frame_jacobian_dot_v", ("q", "v"), {"reference": "LOCAL_WORLD_ALIGNED"}),
         ("frame_acceleration", ("q", "v", "a"), {"reference": "LOCAL", "kind": "classical"}))


@pytest.fixture(scope="module")
def case():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.URDFWarning)
        chain = ps.load_robot("solo12", floating_base=True)     # a free base and four legs
    return chain, draw_states(chain, 5, 3)


def _ancestors(chain, j):
    out = set()
    while j >= 0:
        out.add(j)
        j = chain.parents[j]
    return out


def test_a_selection_is_the_union_of_its_frames_supports_in_ascending_order(case):
    chain, _ = case
    table = frame_table_of(chain)
    feet = [chain.frame_index(f) for f in chain.default_frames if f != "world"][-2:]
    for idx in ([f] for f in range(chain.n_frames)), [feet], [[]]:
        for rows in idx:
            sel = table.select(rows)
            expected = set().union(*(_ancestors(chain, int(table.fint[f, 0])) for f in rows))
            assert list(sel.joints) == sorted(expected)
            assert np.array_equal(sel.fint, table.fint[rows])
            assert np.array_equal(sel.fflt, table.fflt[rows])
            assert not sel.joints.flags.writeable
    assert len(expected) < chain.n_joints                   # two feet: not every joint
    assert table.select(feet) is table.select(np.array(feet))


def test_some_frames_give_the_rows_of_every_frame_bit_for_bit_and_agree_with_numpy(case):
    chain, s = case
    names = list(chain.frame_names)
    picks = [[n] for n in names[::3]] + [[names[-1], names[1]]]
    for fn, arguments, kw in CALLS:
        args = [s[k] for k in arguments]
        key = "frames" if fn == "frame_poses" else "frame"
        every = getattr(ps, fn)(chain, *args, **{key: names}, **kw, backend="compiled")
        for pick in picks:
            some = getattr(ps, fn)(chain, *args, **{key: pick}, **kw, backend="compiled")
            rows = every[:, [names.index(n) for n in pick]]
            assert np.array_equal(some, rows), (fn, pick)
            ref = getattr(ps, fn)(chain, *args, **{key: pick}, **kw, backend="numpy")
            assert np.abs(some - ref).max() <= 1e-13 * max(1.0, np.abs(ref).max()), (fn, pick)
        again = getattr(ps, fn)(chain, *args, **{key: names}, **kw, backend="compiled")
        assert np.array_equal(again, every), fn
