"""``validate`` names the states where an implementation's output is not finite."""

from __future__ import annotations

import types

import numpy as np

import phasescrew as ps
from phasescrew import engine


def _nan_at(*states):
    def gravity_torque(chain, q):
        g = engine.gravity_torque(chain, q).copy()
        g[list(states), 0] = np.nan
        return g
    return types.SimpleNamespace(gravity_torque=gravity_torque)


def test_non_finite_states_are_counted_and_named():
    r = ps.validate("paper_2dof", samples=10, implementation=_nan_at(3, 7))
    e = r.quantities["gravity_torque"]
    assert e.status.value == "failed"
    assert e.non_finite_states == 2
    assert e.reason == "non-finite in 2 of 10 states (states 3 and 7)"
    assert e.worst_state.index == 3


def test_many_non_finite_states_are_named_up_to_five():
    r = ps.validate("paper_2dof", samples=10, implementation=_nan_at(0, 1, 2, 4, 5, 6, 9))
    assert r.quantities["gravity_torque"].reason == "non-finite in 7 of 10 states (states 0, 1, 2, 4, 5 and 2 more)"


def test_all_states_non_finite_lists_none():
    r = ps.validate("paper_2dof", samples=4, implementation=_nan_at(0, 1, 2, 3))
    assert r.quantities["gravity_torque"].reason == "non-finite in 4 of 4 states"
