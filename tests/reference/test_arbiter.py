"""The arbiter beyond float64, against an independent oracle, on a robot where float64 Pinocchio is measurably off.

The robot: two parallel joint axes 1e-5 m apart (a light first link, a 1 kg second link), moving in the horizontal
plane. Its mass matrix is intrinsically ill-conditioned (``det M ~ m2 d^2``: cond(M) ~ 1e9): the solution of
``M x = b`` is determined to ``cond(M) eps``, whichever way it is computed. Its ``M`` and ``h`` are written in closed
form (``tests/precision_cases.py``) and evaluated in mpmath at 50 digits: the oracle, independent of both
Pinocchio and phasescrew.

Measured (6 states): Pinocchio's ``aba`` is exact here (1e-16: its articulated inertias cancel the coincident axes
exactly), but its ``computeABADerivatives`` (``M_inv``, ``dFD_dq``, ``dFD_dv``) and the reference's ``dH_dp``
(numpy's solve of Pinocchio's ``M``) are off by 2e-8 .. 1.3e-7 of their scale; the arbiter (longdouble) is within
6e-11 of the oracle. An implementation that evaluates the closed form in mpmath and rounds to float64 is within
1e-16 of the oracle: validate judges it against Pinocchio, passes it at precision, and its report says that
Pinocchio is the less accurate side.
"""

from __future__ import annotations

import numpy as np
import pytest
from precision_cases import CHECKED, OFF, STATES, ClosedForm, oracle, twin_axes

import phasescrew as ps
from phasescrew.reference import PinocchioReference
from phasescrew.reference.arbiter import arbitrate, extended_values
from phasescrew.reference.metrics import draw_states
from phasescrew.reference.solve_bounds import state_coefficients
from phasescrew.report import render


@pytest.fixture(scope="module")
def twin():
    chain = twin_axes()
    states = draw_states(chain, STATES, seed=5)
    ref = PinocchioReference(chain).evaluate(states["q"], states["v"], states["a"], states["tau"],
                                             quantities=("mass_matrix",) + CHECKED)
    inputs = {**states, "p": ref["p"]}
    return chain, inputs, ref


def _error(x, exact) -> np.ndarray:
    """Per state, the largest deviation relative to the quantity's largest exact value over the states."""
    d = np.abs(np.asarray(x, dtype=np.longdouble) - exact).reshape(exact.shape[0], -1).astype(float)
    return np.max(d, axis=1) / float(np.max(np.abs(exact)))


def test_the_robot_is_ill_conditioned_and_the_closed_form_is_pinocchios_robot(twin):
    chain, inputs, ref = twin
    assert np.min(np.linalg.cond(ref["mass_matrix"])) > 1e8
    M = oracle("mass_matrix", inputs)
    assert np.max(_error(ref["mass_matrix"], M)) < 1e-15
    assert np.max(_error(ref["forward_dynamics"], oracle("forward_dynamics", inputs))) < 1e-14


@pytest.mark.parametrize("name", CHECKED)
def test_the_arbiter_agrees_with_a_50_digit_oracle_to_within_its_own_precision(twin, name):
    chain, inputs, ref = twin
    exact = oracle(name, inputs)
    assert np.max(_error(extended_values(chain, name, inputs), exact)) < 2e-10     # cond(M) eps(longdouble) 1e-10


@pytest.mark.parametrize("name", OFF)
def test_float64_pinocchio_is_measurably_off_where_the_arbiter_is_not(twin, name):
    chain, inputs, ref = twin
    exact = oracle(name, inputs)
    pin, arb = np.max(_error(ref[name], exact)), np.max(_error(extended_values(chain, name, inputs), exact))
    assert pin > 1e-8
    assert pin > 100 * arb


@pytest.mark.parametrize("name", OFF)
def test_the_arbiter_names_pinocchio_the_less_accurate_against_a_more_accurate_implementation(twin, name):
    chain, inputs, ref = twin
    ours = oracle(name, inputs, digits=30)                # the closed form in extended precision, then float64
    verdict = arbitrate(chain, name, inputs, ours, ref[name], float(np.max(np.abs(ref[name]))), range(STATES))
    assert verdict.closer == "implementation"
    assert verdict.implementation_error < verdict.pinocchio_error / 100
    assert "Pinocchio is the less accurate" in verdict.sentence


def test_the_report_says_pinocchio_is_the_less_accurate_side_where_it_is(twin):
    chain = twin[0]
    r = ps.validate(chain, implementation=ClosedForm, samples=STATES, derivative_samples=STATES, diagnose=False,
                    quantities=("forward_dynamics",) + OFF)
    text = render.report_texts(r)["md"]
    for name in OFF:
        e = r.quantities[name]
        assert e.max_rel_error > 1e-9, name                # beyond the flat tolerance ...
        assert e.status.value == "passed", name          # ... within each state's bound
        assert e.agrees_at_precision, name
        assert e.arbiter["closer"] == "implementation", (name, e.arbiter)
        assert f"{name}: arbiter: computed in extended precision" in text
    assert r.quantities["forward_dynamics"].arbiter is None          # within the tolerance: nothing to arbitrate
    assert text.count("Pinocchio is the less accurate") == len(OFF)
    assert r.to_dict()["quantities"]["dFD_dq"]["arbiter"]["closer"] == "implementation"


@pytest.mark.parametrize("name", OFF)
def test_the_arbiters_stated_precision_covers_its_own_error_and_it_names_no_side_within_it(twin, name):
    chain, inputs, ref = twin
    coefficients = state_coefficients(chain, PinocchioReference(chain), name, inputs, ref, np.arange(STATES))
    scale = float(np.max(np.abs(ref[name])))
    ours = oracle(name, inputs, digits=30)
    verdict = arbitrate(chain, name, inputs, ours, ref[name], scale, range(STATES), coefficients)
    own = np.max(np.abs(np.asarray(extended_values(chain, name, inputs), dtype=float) - oracle(name, inputs))) / scale
    assert own <= verdict.precision
    assert verdict.closer == "implementation"
    assert f"itself good to {verdict.precision:.1e}" in verdict.sentence
    blunt = arbitrate(chain, name, inputs, ours, ref[name], scale, range(STATES), coefficients * 1e3)
    assert blunt.closer == "neither"                   # the two distances differ by less than its precision
