"""Verdicts at an implementation's precision: the band of reference/precision.py, on a float32 implementation.

The float32 implementation is phasescrew's engine with every output rounded to float32 (what a correct
single-precision engine gives, up to its own rounding); a wrong one adds 1e-3 to the mass matrix.
"""

from __future__ import annotations

import types

import numpy as np
import pytest

import phasescrew as ps
from phasescrew import engine
from phasescrew.conformance import render
from phasescrew.reference.precision import SAFETY, SOLVES_M, agrees_at_precision, machine_epsilon, precision_band

ROBOT = "ur5"
QUANTITIES = ["mass_matrix", "gravity_torque", "inverse_dynamics", "forward_dynamics"]


def _single(offset: float = 0.0, dtype: str | None = "float32"):
    def rounded(fn, extra=0.0):
        return lambda chain, *x: (np.asarray(fn(chain, *x), dtype=np.float32) + extra).astype(float)
    impl = types.SimpleNamespace(mass_matrix=rounded(engine.mass_matrix, offset),
                                 gravity_torque=rounded(engine.gravity_torque),
                                 inverse_dynamics=rounded(engine.inverse_dynamics),
                                 forward_dynamics=rounded(engine.forward_dynamics))
    if dtype is not None:
        impl.DTYPE = dtype
    return impl


@pytest.fixture(scope="module")
def reports():
    run = lambda impl: ps.validate(ROBOT, implementation=impl, samples=20, quantities=QUANTITIES,  # noqa: E731
                                   diagnose=False)
    return {"float32": run(_single()), "wrong": run(_single(1e-3)), "undeclared": run(_single(dtype=None))}


def test_band_is_ten_dof_eps_and_scales_with_cond_for_solves():
    assert precision_band("float32", "mass_matrix", 6) == SAFETY * 6 * np.finfo(np.float32).eps
    assert precision_band("float64", "gravity_torque", 7) == SAFETY * 7 * np.finfo(np.float64).eps
    assert "forward_dynamics" in SOLVES_M
    assert "mass_matrix" not in SOLVES_M
    assert precision_band("float32", "forward_dynamics", 6, 1e3) == pytest.approx(
        1e3 * precision_band("float32", "mass_matrix", 6))


def test_non_finite_errors_never_agree_and_bad_dtypes_are_named():
    assert not agrees_at_precision(float("nan"), 1.0)
    assert not agrees_at_precision(float("inf"), 1.0)
    with pytest.raises(ValueError, match="int32"):
        machine_epsilon("int32")


def test_float32_implementation_agrees_at_its_precision_recursions_failing_solves_passing(reports):
    for k in QUANTITIES:
        r = reports["float32"].quantities[k]
        # the recursions keep the flat tolerance; a quantity that solves with M passes within each state's bound
        assert r.status.value == ("passed" if k in SOLVES_M else "failed"), k
        assert r.dtype == "float32", (k, r.max_rel_error, r.precision_tolerance)
        assert r.agrees_at_precision, (k, r.max_rel_error, r.precision_tolerance)
        assert r.max_rel_error <= r.precision_tolerance


def test_a_wrong_float32_mass_matrix_is_not_excused(reports):
    r = reports["wrong"].quantities["mass_matrix"]
    assert r.status.value == "failed"
    assert not r.agrees_at_precision
    assert r.max_rel_error > r.precision_tolerance


def test_undeclared_dtype_is_float64_and_gets_no_float32_excuse(reports):
    r = reports["undeclared"].quantities["mass_matrix"]
    assert r.dtype == "float64"
    assert r.status.value == "failed"
    assert not r.agrees_at_precision


def test_report_json_carries_the_fields_and_matches_its_schema(reports):
    jsonschema = pytest.importorskip("jsonschema")
    from phasescrew import schemas
    doc = reports["float32"].to_dict()
    entry = doc["quantities"]["mass_matrix"]
    assert entry["dtype"] == "float32"
    assert entry["agrees_at_precision"] is True
    assert entry["precision_tolerance"] > 0
    jsonschema.validate(doc, schemas.schema(schemas.VALIDATE))


def _row(q, status, err, at_precision, dtype="float32"):
    return {"peer": "p", "robot": "r", "quantity": q, "status": status, "max_rel_error": err, "median_rel_error": err,
            "reason": None, "worst_state": None, "diagnosis": [], "dtype": dtype, "precision_tolerance": 7e-6,
            "agrees_at_precision": at_precision}


def test_matrix_marks_a_cell_within_its_precision_apart_from_a_disagreement():
    within = render.cell_summary([_row("mass_matrix", "failed", 6e-7, True), _row("gravity_torque", "passed", 0, False)])
    assert within["kind"] == "precision"
    assert within["at_precision"] == ["mass_matrix"]
    wrong = render.cell_summary([_row("mass_matrix", "failed", 6e-7, True), _row("gravity_torque", "failed", 0.3, False)])
    assert wrong["kind"] == "disagrees"
    assert wrong["failed"] == ["gravity_torque"]
    assert render._cell_text(within).startswith("≈ 6.0e-07 at float32")
