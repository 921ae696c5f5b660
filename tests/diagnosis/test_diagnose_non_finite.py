"""An implementation that returns NaN or inf at some states: the diagnosis names it (``non_finite``) first.

Each implementation is phasescrew's engine with its ``com_jacobian`` spoiled at the states chosen here (by the
sign of the first joint's coordinate, a rule of the test's own); the diagnosis, run by :func:`phasescrew.validate`,
must say how many states are not finite and that the others agree, and must not say so when the others
disagree too.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.diagnosis.non_finite import NON_FINITE, non_finite_finding
from phasescrew.reference.quantities import VALUE_FUNCTIONS

SAMPLES = 8
SEED = 5


@pytest.fixture(scope="module")
def paper_2dof():
    return ps.load_robot("paper_2dof")


def _with_com_jacobian(fn):
    return types.SimpleNamespace(**{**{k: getattr(engine, k) for k in VALUE_FUNCTIONS}, "com_jacobian": fn})


def _validate(chain, fn):
    return ps.validate(chain, implementation=_with_com_jacobian(fn), quantities=["com_jacobian"], samples=SAMPLES,
                       seed=SEED).quantities["com_jacobian"]


def _spoiled(q, J, value):
    J = np.array(J, dtype=float)
    J[np.asarray(q)[:, 0] > 0, 0, 0] = value
    return J


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_nan_or_inf_at_some_states_with_the_others_agreeing_is_named_non_finite_first(paper_2dof, value):
    r = _validate(paper_2dof, lambda chain, q: _spoiled(q, engine.com_jacobian(chain, q), value))
    assert r.status.value == "failed"
    top = r.diagnosis[0]
    assert (top["hypothesis"], top["explains"]) == (NON_FINITE, True), r.diagnosis
    assert not any(e["hypothesis"] == "unexplained" for e in r.diagnosis)
    k = int(r.reason.split("non-finite in ")[1].split(" of")[0])
    assert 0 < k < SAMPLES
    assert f"at {k} of {SAMPLES} states" in top["evidence"]
    assert top["residual_max_rel_error"] <= 1e-12


def test_no_finite_state_at_all_is_named_non_finite(paper_2dof):
    r = _validate(paper_2dof, lambda chain, q: np.full_like(engine.com_jacobian(chain, q), np.nan))
    top = r.diagnosis[0]
    assert (top["hypothesis"], top["explains"], top["residual_max_rel_error"]) == (NON_FINITE, True, 0.0)
    assert f"at {SAMPLES} of {SAMPLES} states" in top["evidence"]
    assert "no state is finite" in top["evidence"]


def test_non_finite_states_with_the_others_disagreeing_are_not_explained_by_it(paper_2dof):
    r = _validate(paper_2dof, lambda chain, q: _spoiled(q, 1.01 * engine.com_jacobian(chain, q), np.nan))
    assert r.status.value == "failed"
    assert r.diagnosis[0]["hypothesis"] != NON_FINITE
    assert not any(e["hypothesis"] == NON_FINITE
                                                                  for e in r.diagnosis)


def test_the_finding_measures_the_finite_states_with_the_quantitys_scale():
    ref = np.ones((4, 2, 3))
    ours = ref.copy()
    ours[1, 0, 0] = np.nan
    ours[3, 1, 2] = -np.inf
    ours[0, 0, 1] += 3e-10                       # on scale 2: 1.5e-10, within 1e-9
    f = non_finite_finding(ours, ref, 2.0, 1e-9)
    assert f is not None
    assert f.explains
    assert f.residual_max_rel_error == pytest.approx(1.5e-10, rel=1e-6)
    assert "at 2 of 4 states (states 1, 3; 1 NaN and 1 inf entries)" in f.evidence
    assert non_finite_finding(ours, ref, 2.0, 1e-10) is None           # the finite states over the tolerance
    assert non_finite_finding(ref, ref, 2.0, 1e-9) is None             # nothing to say: every value finite
    bad_ref = ref.copy()
    bad_ref[2, 0, 0] = np.nan
    assert non_finite_finding(ours, bad_ref, 2.0, 1e-9) is None        # Pinocchio's own values not finite
