"""The frame kernels visit only the joints that move the frames asked for (:class:`FrameSelection`): the
selection is exactly the union of the frames' supports, and a call for some frames gives, bit for bit, the
rows of the call for every frame, whatever was called before it (the workspace's other joints are stale)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import phasescrew as ps
from phasescrew.errors import InvalidInputError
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


def test_kept_call_plans_give_the_values_of_a_first_call_whatever_the_options_called_before(case):
    """A call's parsed frame and options are kept per chain (``FrameTable.plans``): interleaving frames,
    references (strings, members, lower case) and kinds, and an unknown frame in between, changes no bit of
    any result, and the unknown frame is refused every time."""
    chain, s = case
    names = list(chain.frame_names)
    frame_table_of(chain).plans.clear()
    calls = [(fn, frame, reference) for fn in ("frame_jacobian", "frame_velocity")
             for frame in (names[-1], names[1]) for reference in ("LOCAL", "WORLD", ps.LOCAL_WORLD_ALIGNED)]
    args = {"frame_jacobian": (s["q"],), "frame_velocity": (s["q"], s["v"])}
    first = {}
    for c in calls:                                                     # each computed with nothing kept
        frame_table_of(chain).plans.clear()
        first[c] = getattr(ps, c[0])(chain, *args[c[0]], c[1], c[2], backend="compiled")
    assert frame_table_of(chain).plans                                  # the last call was kept
    for c in calls[::-1] + calls:
        with pytest.raises(InvalidInputError, match="no frame"):
            getattr(ps, c[0])(chain, *args[c[0]], "no such frame", c[2], backend="compiled")
        assert np.array_equal(getattr(ps, c[0])(chain, *args[c[0]], c[1], c[2], backend="compiled"), first[c])
    lower = ps.frame_jacobian(chain, s["q"], names[-1], "world", backend="compiled")
    assert np.array_equal(lower, first[("frame_jacobian", names[-1], "WORLD")])
    for kind in ("classical", "spatial", "classical"):
        got = ps.frame_acceleration(chain, s["q"], s["v"], s["a"], names[-1], "LOCAL", kind, backend="compiled")
        want = ps.frame_acceleration(chain, s["q"], s["v"], s["a"], names[-1], "LOCAL", kind, backend="numpy")
        assert np.abs(got - want).max() <= 1e-13 * max(1.0, np.abs(want).max()), kind
